"""`open_dataset` at `aispo.data.open_dataset`: the registry lives with the loaders in `datasets/`."""

from .datasets import FORMATS, open_dataset

__all__ = ["FORMATS", "open_dataset"]
