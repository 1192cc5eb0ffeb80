"""Dataset loaders: one class per on-disk format, all returning `aispo.data.Frame`, chosen by name."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .base import FrameDataset, FrameFiles
from .cleargrasp import ClearGraspDataset
from .clearpose import ClearPoseDataset
from .dreds import DredsDataset, StdDataset
from .synthetic import SyntheticDataset
from .transcg import TransCGDataset

FORMATS: dict[str, type[FrameDataset]] = {
    "dreds": DredsDataset,
    "std": StdDataset,
    "transcg": TransCGDataset,
    "cleargrasp": ClearGraspDataset,
    "clearpose": ClearPoseDataset,
    "synthetic": SyntheticDataset,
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


def open_data_spec(spec: str, split: str | None = None, **options: Any) -> FrameDataset:
    """`open_dataset` from the command lines' "FORMAT:PATH" (e.g. "synthetic:data/synth")."""
    fmt, sep, path = spec.partition(":")
    if not sep or not fmt or not path:
        raise ValueError(f"--data must be FORMAT:PATH (e.g. synthetic:data/synth), got {spec!r}")
    return open_dataset(path, format=fmt, split=split, **options)


def add_dataset_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments every `aispo data ...` command takes to name a dataset."""
    parser.add_argument("path", type=Path, help="dataset folder")
    parser.add_argument("--format", required=True, choices=sorted(FORMATS), help="on-disk layout")
    parser.add_argument("--split", default=None, help="split (folder, train/test, or ClearPose sets/scenes)")
    parser.add_argument("--limit", type=int, default=None, help="look at the first N frames only")
    parser.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                        help="format option, e.g. camera=d435 (transcg), kind=real (cleargrasp)")


def open_from_arguments(args: argparse.Namespace, strict: bool = False) -> FrameDataset:
    """`open_dataset` from the arguments of `add_dataset_arguments`."""
    options = {}
    for item in args.option:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--option expects KEY=VALUE, got {item!r}")
        options[key] = {"true": True, "false": False}.get(value.lower(), value)
    if args.limit is not None and args.limit < 1:
        raise ValueError(f"--limit must be >= 1, got {args.limit}")
    return open_dataset(args.path, args.format, split=args.split, strict=strict, **options)


__all__ = [
    "FORMATS",
    "ClearGraspDataset",
    "ClearPoseDataset",
    "DredsDataset",
    "FrameDataset",
    "FrameFiles",
    "StdDataset",
    "SyntheticDataset",
    "TransCGDataset",
    "add_dataset_arguments",
    "open_dataset",
    "open_from_arguments",
]
