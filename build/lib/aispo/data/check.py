"""`aispo data check PATH --format X`: what a dataset folder holds, and the first problem in it.

Reports the frame count, the resolutions, the range of raw and GT depth (present pixels), the fraction of
missing raw and GT depth, the mask coverage, and the first problem found: a frame whose files do not pair
up, a file that cannot be read or holds the wrong unit, a frame with no raw depth, no valid GT or a principal
point off the image. Exit status 0 when nothing is wrong, 1 when a problem was found, 2 when the folder
cannot be opened as that format at all.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from .record import Frame


def frame_problem(frame: Frame) -> str | None:
    """The first thing wrong with a frame that loaded, or None."""
    h, w = frame.size
    if not (frame.raw_depth > 0).any():
        return "raw depth is missing everywhere"
    if frame.gt_depth is not None and not (frame.gt_depth > 0).any():
        return "ground-truth depth is missing everywhere"
    cx, cy = frame.K[0, 2], frame.K[1, 2]
    if not (0 <= cx <= w and 0 <= cy <= h):
        return f"principal point ({cx:.1f}, {cy:.1f}) lies outside the {w}x{h} image"
    return None


class Summary:
    """Running totals over the frames checked."""

    def __init__(self) -> None:
        self.resolutions: Counter[str] = Counter()
        self.pixels = self.raw_missing = self.gt_pixels = self.gt_missing = self.mask_pixels = 0
        self.raw_range = [np.inf, -np.inf]
        self.gt_range = [np.inf, -np.inf]
        self.empty_masks = 0

    def add(self, frame: Frame) -> None:
        h, w = frame.size
        self.resolutions[f"{w}x{h}"] += 1
        self.pixels += h * w
        self.raw_missing += int((frame.raw_depth <= 0).sum())
        self.mask_pixels += int(frame.mask.sum())
        self.empty_masks += int(not frame.mask.any())
        _extend(self.raw_range, frame.raw_depth)
        if frame.gt_depth is not None:
            self.gt_pixels += h * w
            self.gt_missing += int((frame.gt_depth <= 0).sum())
            _extend(self.gt_range, frame.gt_depth)

    def report(self) -> dict:
        def ratio(a: int, b: int) -> float | None:
            return a / b if b else None

        def span(r: list[float]) -> list[float] | None:
            return [round(float(r[0]), 4), round(float(r[1]), 4)] if np.isfinite(r[0]) else None

        return {"resolutions": dict(self.resolutions), "raw_depth_range_m": span(self.raw_range),
                "gt_depth_range_m": span(self.gt_range), "raw_missing_fraction": ratio(self.raw_missing, self.pixels),
                "gt_missing_fraction": ratio(self.gt_missing, self.gt_pixels),
                "mask_coverage": ratio(self.mask_pixels, self.pixels), "frames_with_empty_mask": self.empty_masks}


def _extend(bounds: list[float], depth: np.ndarray) -> None:
    present = depth[depth > 0]
    if present.size:
        bounds[0] = min(bounds[0], float(present.min()))
        bounds[1] = max(bounds[1], float(present.max()))


def check(dataset, limit: int | None = None, progress: bool = False) -> dict:
    """Check an opened dataset; the report as a dict ("first_problem" is None when all is well)."""
    problems = [str(p) for p in dataset.problems]
    summary = Summary()
    checked = 0
    for entry, frame in dataset.scan(limit, progress=progress, desc="check"):
        checked += 1
        if isinstance(frame, Exception):
            problems.append(f"{entry.id}: {frame}")
            continue
        summary.add(frame)
        issue = frame_problem(frame)
        if issue:
            problems.append(f"{entry.id}: {issue}")
    return {"path": str(dataset.root), "format": dataset.format, "split": dataset.split, "frames": len(dataset),
            "checked": checked, **summary.report(), "problems": len(problems),
            "first_problem": problems[0] if problems else None}
