"""`aispo data check` and `aispo data stats`: a dataset folder summarised, and its raw-depth failures per
material class."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path


def add_dataset_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments every `aispo data ...` command takes to name a dataset."""
    from ..data.datasets import FORMATS

    parser.add_argument("path", type=Path, help="dataset folder")
    parser.add_argument("--format", required=True, choices=sorted(FORMATS), help="on-disk layout")
    parser.add_argument("--split", default=None, help="split (folder, train/test, or ClearPose sets/scenes)")
    parser.add_argument("--limit", type=int, default=None, help="look at the first N frames only")
    parser.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                        help="format option, e.g. camera=d435 (transcg), kind=real (cleargrasp)")


def open_from_arguments(args: argparse.Namespace, strict: bool = False):
    """`open_dataset` from the arguments of `add_dataset_arguments`."""
    options = {}
    for item in args.option:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--option expects KEY=VALUE, got {item!r}")
        options[key] = {"true": True, "false": False}.get(value.lower(), value)
    if args.limit is not None and args.limit < 1:
        raise ValueError(f"--limit must be >= 1, got {args.limit}")
    from ..data import open_dataset

    return open_dataset(args.path, args.format, split=args.split, strict=strict, **options)




def add_check_arguments(parser: argparse.ArgumentParser) -> None:
    add_dataset_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def run_check(args: argparse.Namespace) -> int:
    from ..data.check import check

    report = check(open_from_arguments(args), args.limit, progress=sys.stderr.isatty())
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(_check_text(report))
    return 1 if report["first_problem"] else 0


def _check_text(report: dict) -> str:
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


def add_stats_arguments(parser: argparse.ArgumentParser) -> None:
    add_dataset_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the statistics as JSON")
    parser.add_argument("--per-frame", action="store_true", help="add each frame's statistics ('frames')")


def run_stats(args: argparse.Namespace) -> int:
    from ..data.stats import CLASSES, Counts, frame_counts, summarise, total_pixels

    dataset = open_from_arguments(args)
    total = {name: Counts() for name in CLASSES}
    frames, failures = [], []
    for entry, frame in dataset.scan(args.limit, progress=sys.stderr.isatty(), desc="stats"):
        if isinstance(frame, Exception):
            failures.append(f"{entry.id}: {frame}")
            continue
        counts = frame_counts(frame)
        for name in CLASSES:
            total[name].merge(counts[name])
        if args.per_frame:
            frames.append({"id": entry.id, **summarise(counts)})
    result: dict = summarise(total)
    if args.per_frame:
        result["frames"] = frames
    for failure in failures + [str(p) for p in dataset.problems]:
        print(f"warning: skipped {failure}", file=sys.stderr)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        shown = len(dataset) if args.limit is None else min(args.limit, len(dataset))
        print(_stats_table(result, shown, len(failures)))
    return 0 if total_pixels(total) else 1


def _stats_table(result: dict, n_frames: int, n_failed: int) -> str:
    def pct(value: float | None) -> str:
        return "-" if value is None else f"{100 * value:6.1f} %"

    def mm(value: float | None) -> str:
        return "-" if value is None or math.isnan(value) else f"{1000 * value:7.1f} mm"

    from ..data.stats import CLASSES

    lines = [f"{n_frames - n_failed} frames ({n_failed} unreadable); pixels with valid GT per class",
             f"{'class':<12} {'pixels':>10} {'missing':>9} {'MAE present':>12} {'median':>10} {'within 1 cm':>11}"]
    for name in CLASSES:
        row = result[name]
        lines.append(f"{name:<12} {row['n_pixels']:>10} {pct(row['missing_fraction']):>9} "
                     f"{mm(row['mae_present_m']):>12} {mm(row['median_present_m']):>10} "
                     f"{pct(row['within_1cm_fraction']):>11}")
    return "\n".join(lines)


def register(commands, common) -> None:
    group = commands.add_parser("data", parents=[common], help="dataset tools: check, stats",
                                description="dataset tools")
    tools = group.add_subparsers(dest="subcommand", required=True, metavar="TOOL")
    check = tools.add_parser("check", parents=[common], help="summarise a dataset folder and report the first "
                             "problem found", description="summarise a dataset folder and report the first problem")
    add_check_arguments(check)
    check.set_defaults(run=run_check)
    stats = tools.add_parser("stats", parents=[common], help="raw-depth failure statistics per material class",
                             description="raw-depth failure statistics per material class")
    add_stats_arguments(stats)
    stats.set_defaults(run=run_stats)
