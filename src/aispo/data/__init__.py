"""Frame record, file I/O, dataset loaders and transforms."""

from .datasets import FORMATS, ConcatFrames, FrameDataset, data_sources, open_data_spec, open_dataset
from .record import MATERIALS, Frame

__all__ = ["FORMATS", "MATERIALS", "ConcatFrames", "Frame", "FrameDataset", "data_sources", "open_data_spec",
           "open_dataset"]
