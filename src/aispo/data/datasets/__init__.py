"""Dataset loaders: one class per on-disk format, all returning `aispo.data.Frame`, chosen by name."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .base import ConcatFrames, FrameDataset, FrameFiles
from .cleargrasp import ClearGraspDataset
from .clearpose import ClearPoseDataset
from .dreds import DredsDataset, StdDataset
from .synthetic import SyntheticDataset
from .transcg import TransCGDataset
from .transparent_objects import TransparentObjectsDataset

FORMATS: dict[str, type[FrameDataset]] = {
    "dreds": DredsDataset,
    "std": StdDataset,
    "transcg": TransCGDataset,
    "cleargrasp": ClearGraspDataset,
    "clearpose": ClearPoseDataset,
    "synthetic": SyntheticDataset,
    "transparent_objects": TransparentObjectsDataset,
}


def open_dataset(path: str | Path, format: str, split: str | None = None, strict: bool = True,
                 **options: Any) -> FrameDataset:
    """Open the dataset at `path` in `format` (see FORMATS); `len()` and indexing give Frames.

    split: the format's split (a folder for DREDS/synthetic/ClearGrasp, "train"/"test" for TransCG,
           sets/scenes for ClearPose); None takes everything under `path`.
    strict: raise the first problem found while indexing (a frame whose files do not pair up); with
            False, incomplete frames are skipped and listed in `.problems`.
    options: per format, e.g. camera="d435" (TransCG), kind="real" (ClearGrasp), load_ir=True (synthetic).
    """
    key = format.lower()
    if key not in FORMATS:
        raise ValueError(f"unknown dataset format {format!r}; known formats: {', '.join(FORMATS)}")
    return FORMATS[key](path, split=split, strict=strict, **options)


def data_sources(spec: str) -> list[str]:
    """The "FORMAT:PATH" parts of a command line's --data ("synthetic:data/a,dreds:/data/DREDS" has two)."""
    parts = [part.strip() for part in spec.split(",")]
    for part in parts:
        fmt, sep, path = part.partition(":")
        if not sep or not fmt or not path:
            raise ValueError(f"--data must be FORMAT:PATH[,FORMAT:PATH...] (e.g. synthetic:data/synth), got {spec!r}")
    return parts


def open_data_spec(spec: str, split: str | None = None, **options: Any) -> FrameDataset | ConcatFrames:
    """`open_dataset` from the command lines' "FORMAT:PATH" (e.g. "synthetic:data/synth"); several, separated by
    commas, are opened in order as one `ConcatFrames` (each must have `split`)."""
    datasets = []
    for part in data_sources(spec):
        fmt, _, path = part.partition(":")
        datasets.append(open_dataset(path, format=fmt, split=split, **options))
    return datasets[0] if len(datasets) == 1 else ConcatFrames(datasets)


__all__ = [
    "FORMATS",
    "ClearGraspDataset",
    "ClearPoseDataset",
    "ConcatFrames",
    "DredsDataset",
    "FrameDataset",
    "FrameFiles",
    "StdDataset",
    "SyntheticDataset",
    "TransCGDataset",
    "TransparentObjectsDataset",
    "data_sources",
    "open_data_spec",
    "open_dataset",
]
