"""What every dataset loader shares: an index of per-frame files built once, lazy loading by position,
file pairing by name prefix, and depth reading that rejects the wrong unit.

A loader indexes its folder when it is opened (listing only, no image is decoded) and records every problem
it sees (a frame whose files do not pair up, an unreadable metadata file). `strict=True` raises the first one;
`strict=False` keeps the frames that are complete and leaves the problems in `.problems` for `aispo data check`.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from itertools import accumulate
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ...config import MAX_PLAUSIBLE_DEPTH_M
from ..io import FileFormatError, read_depth
from ..record import Frame


@dataclass(frozen=True)
class FrameFiles:
    """The files of one frame: `id` is unique in the dataset (e.g. "train/00012/0003"), `files` maps a role
    ("rgb", "raw", "gt", "mask", "meta", ...) to its path, `info` holds what the index already knows."""

    id: str
    files: dict[str, Path]
    info: dict[str, Any] = field(default_factory=dict)


class FrameDataset(Sequence):
    """A dataset on disk as a sequence of `Frame`s; `len()` and indexing, frames decoded on access."""

    format: ClassVar[str] = ""

    def __init__(self, root: str | Path, split: str | None = None, strict: bool = True) -> None:
        self.root = Path(root)
        if not self.root.exists():
            raise FileNotFoundError(f"{self.format} dataset folder not found: {self.root}")
        self.split = split
        self.problems: list[Exception] = []
        self.entries: list[FrameFiles] = self._index()
        if strict and self.problems:
            raise self.problems[0]
        if not self.entries and not self.problems:
            raise FileNotFoundError(f"no {self.format} frames found under {self.root}"
                                    f"{f' (split {split!r})' if split else ''}: expected {self.expected_layout()}")

    # -- what each format provides ------------------------------------------------------------------------
    def _index(self) -> list[FrameFiles]:
        raise NotImplementedError

    def _load(self, entry: FrameFiles) -> Frame:
        raise NotImplementedError

    @classmethod
    def expected_layout(cls) -> str:
        return cls.__doc__.strip().splitlines()[0] if cls.__doc__ else "its documented layout"

    # -- sequence protocol -------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.entries)

    def __getitem__(self, index: int) -> Frame:  # type: ignore[override]
        if not isinstance(index, int | np.integer):
            raise TypeError(f"{type(self).__name__} indices must be integers, got {type(index).__name__}")
        if not -len(self) <= index < len(self):
            raise IndexError(f"frame {index} out of range: {self.root} has {len(self)} {self.format} frames")
        entry = self.entries[int(index)]
        frame = self._load(entry)
        frame.source = {"path": str(entry.files.get("rgb", self.root)), "id": entry.id, "format": self.format,
                        "files": {role: str(p) for role, p in entry.files.items()}, **frame.source}
        check_same_size(frame, entry)
        return frame.validate()

    def scan(self, limit: int | None = None, progress: bool = True,
             desc: str = "frames") -> Iterator[tuple[FrameFiles, Frame | Exception]]:
        """Load frames in order (the first `limit`), yielding each with its files, or the error it raised:
        what `aispo data check` and `aispo data stats` walk. Shows a progress bar with rate and ETA."""
        from tqdm import tqdm

        n = len(self) if limit is None else min(limit, len(self))
        for i in tqdm(range(n), desc=desc, unit="frame", disable=not progress, leave=False):
            try:
                yield self.entries[i], self[i]
            except (OSError, ValueError) as err:  # FileFormatError is a ValueError, FileNotFoundError an OSError
                yield self.entries[i], err

    def __repr__(self) -> str:
        return f"{type(self).__name__}({str(self.root)!r}, split={self.split!r}, frames={len(self)})"

    def split_folder(self) -> Path:
        """ROOT/<split> when a split is given (an error lists the splits present), else ROOT."""
        if self.split is None:
            return self.root
        folder = self.root / self.split
        if not folder.is_dir():
            present = sorted(p.name for p in self.root.iterdir() if p.is_dir()) if self.root.is_dir() else []
            raise FileNotFoundError(f"split folder not found: {folder} (folders present: {present})")
        return folder


def pair_files(folder: Path, roles: dict[str, str], required: Iterable[str], id_prefix: str = "",
               names: Iterable[str] | None = None) -> tuple[list[FrameFiles], list[Exception]]:
    """Group the files of `folder` into frames by the name part before each role's suffix.

    roles: role -> file-name suffix, e.g. {"rgb": "_color.png", "gt": "_depth_120.exr"}; the longest matching
    suffix wins. A frame missing a required role becomes a FileNotFoundError naming the absent file.
    names: the folder's file names when the caller already listed it.
    """
    ordered = sorted(roles.items(), key=lambda item: -len(item[1]))
    frames: dict[str, dict[str, Path]] = {}
    for name in sorted(names if names is not None else (p.name for p in folder.iterdir())):
        for role, suffix in ordered:
            if name.endswith(suffix) and len(name) > len(suffix):
                frames.setdefault(name[: -len(suffix)], {})[role] = folder / name
                break
    entries, problems = [], []
    for prefix, files in sorted(frames.items()):
        absent = [role for role in required if role not in files]
        if absent:
            missing = ", ".join(str(folder / f"{prefix}{roles[r]}") for r in absent)
            problems.append(FileNotFoundError(
                f"frame {prefix} in {folder}: missing {missing} (present: {sorted(p.name for p in files.values())})"))
            continue
        entries.append(FrameFiles(id=f"{id_prefix}{prefix}", files=files))
    return entries, problems


def read_metres(path: Path, scale: float | None = None) -> np.ndarray:
    """Depth in metres, (H, W) float32, 0 = missing; a value beyond any tabletop camera's range means the
    file holds another unit (millimetres in an EXR, or a PNG read with the wrong scale) and is an error."""
    depth = read_depth(path, scale)
    top = float(depth.max(initial=0.0))
    if top > MAX_PLAUSIBLE_DEPTH_M:
        unit = "float metres" if scale is None else f"uint16 at {scale:g} m per unit"
        raise FileFormatError(f"{path}: depth reaches {top:.4g} m, more than {MAX_PLAUSIBLE_DEPTH_M:g} m; this format "
                              f"stores {unit}, so the file is probably in another unit (millimetres?)")
    return depth


def check_same_size(frame: Frame, entry: FrameFiles) -> None:
    """Every image of a frame must have the RGB's (H, W); the error names the file that differs."""
    h, w = frame.rgb.shape[:2]
    for name, role in (("raw_depth", "raw"), ("gt_depth", "gt"), ("mask", "mask"), ("instances", "mask")):
        value = getattr(frame, name)
        if value is not None and value.shape[:2] != (h, w):
            where = entry.files.get(role, entry.files.get(name, entry.id))
            raise FileFormatError(f"{where}: {name} is {value.shape[1]}x{value.shape[0]} but the RGB image "
                                  f"{entry.files.get('rgb', '')} is {w}x{h}")


def list_dirs(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.is_dir())


class ConcatFrames(Sequence):
    """Several datasets as one sequence of Frames, in order (training on the engine's data and DREDS together)."""

    def __init__(self, parts: Sequence[Sequence[Frame]]) -> None:
        self.parts = list(parts)
        self.starts = list(accumulate((len(p) for p in self.parts), initial=0))

    def __len__(self) -> int:
        return self.starts[-1]

    def __getitem__(self, index: int) -> Frame:  # type: ignore[override]
        if not -len(self) <= index < len(self):
            raise IndexError(f"frame {index} out of range: {len(self)} frames in {len(self.parts)} datasets")
        index %= len(self)
        part = bisect_right(self.starts, index) - 1
        return self.parts[part][index - self.starts[part]]
