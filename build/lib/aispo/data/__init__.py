"""Frame record, file I/O, dataset loaders and transforms."""

from .datasets import FORMATS, FrameDataset, open_data_spec, open_dataset
from .record import MATERIALS, Frame

__all__ = ["FORMATS", "MATERIALS", "Frame", "FrameDataset", "open_data_spec", "open_dataset"]
