"""`aispo data check PATH --format X`: what a dataset folder holds, and the first problem in it.

Reports the frame count, the resolutions, the range of raw and GT depth (present pixels), the fraction of
missing raw and GT depth, the mask coverage, and the first problem found: a frame whose files do not pair
up, a file that cannot be read or holds the wrong unit, a frame with no raw depth, no valid GT or a principal
point off the image. Exit status 0 when nothing is wrong, 1 when a problem was found, 2 when the folder
cannot be opened as that format at all.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter

import numpy as np

from .datasets import add_dataset_arguments, open_from_arguments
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


def check(args: argparse.Namespace) -> dict:
    """Check the dataset named by `args`; the report as a dict ("first_problem" is None when all is well)."""
    dataset = open_from_arguments(args)
    problems = [str(p) for p in dataset.problems]
    summary = Summary()
    checked = 0
    for entry, frame in dataset.scan(args.limit, progress=sys.stderr.isatty(), desc="check"):
        checked += 1
        if isinstance(frame, Exception):
            problems.append(f"{entry.id}: {frame}")
            continue
        summary.add(frame)
        issue = frame_problem(frame)
        if issue:
            problems.append(f"{entry.id}: {issue}")
    return {"path": str(args.path), "format": args.format, "split": args.split, "frames": len(dataset),
            "checked": checked, **summary.report(), "problems": len(problems),
            "first_problem": problems[0] if problems else None}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_dataset_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args: argparse.Namespace) -> int:
    try:
        report = check(args)
    except (OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(_text(report))
    return 1 if report["first_problem"] else 0


def _text(report: dict) -> str:
    def pct(value: float | None) -> str:
        return "-" if value is None else f"{100 * value:.1f} %"

    return "\n".join([
        f"{report['path']} ({report['format']}{', split ' + report['split'] if report['split'] else ''})",
        f"  frames:            {report['frames']} ({report['checked']} checked)",
        f"  resolutions:       {', '.join(f'{k} x{v}' for k, v in report['resolutions'].items()) or '-'}",
        f"  raw depth range:   {report['raw_depth_range_m'] or '-'} m",
        f"  GT depth range:    {report['gt_depth_range_m'] or '-'} m",
        f"  raw missing:       {pct(report['raw_missing_fraction'])}",
        f"  GT missing:        {pct(report['gt_missing_fraction'])}",
        (f"  mask coverage:     {pct(report['mask_coverage'])} ({report['frames_with_empty_mask']} frames with an "
         f"empty mask)"),
        f"  problems:          {report['problems']}",
        f"  first problem:     {report['first_problem'] or 'none'}",
    ])
