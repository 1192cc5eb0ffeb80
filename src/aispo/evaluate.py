"""`aispo eval`: the paper's depth table (RMSE, MAE, REL, delta 1.05/1.10/1.25) for one method on one dataset.

    aispo eval --data FORMAT:PATH [--split test] [--method aispo|raw|inpaint|unet] [--checkpoint DIR]
               --preset transcg|cleargrasp|dreds|native [--json FILE] [--limit N]

Object pixels (the frame's non-Lambertian mask) and the whole image are scored per image under the named
protocol, then averaged over images; the output names the protocol and how many images counted.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .metrics import METRIC_KEYS, frame_metrics, get_protocol, mean_over_images
from .methods import available, checked_depth, get_method

LABELS = {"rmse": "RMSE", "mae": "MAE", "rel": "REL", "delta_105": "δ1.05", "delta_110": "δ1.10",
          "delta_125": "δ1.25"}


def evaluate(frames, method, method_name: str, protocol: str = "native", limit: int | None = None,
             progress: bool = True) -> dict[str, Any]:
    """Score `method` (Frame -> (H, W) metres) on every frame with ground truth."""
    proto = get_protocol(protocol)
    n = len(frames) if limit is None else min(limit, len(frames))
    objects, alls, per_frame, skipped = [], [], [], 0
    for i in tqdm(range(n), desc=f"eval {method_name}", unit="frame", disable=not progress):
        frame = frames[i]
        if frame.gt_depth is None:
            skipped += 1
            continue
        depth = checked_depth(method_name, method(frame), frame)
        scores = frame_metrics(depth, frame.gt_depth, frame.mask, proto)
        objects.append(scores["object"])
        alls.append(scores["all"])
        per_frame.append({"frame": str(frame.source.get("id", i)), **scores})
    return {
        "protocol": proto.name,
        "protocol_description": proto.description,
        "method": method_name,
        "n_images": len(alls),
        "n_images_with_objects": sum(o is not None for o in objects),
        "n_without_gt": skipped,
        "object": mean_over_images(objects),
        "all": mean_over_images(alls),
        "per_frame": per_frame,
    }


def _cells(scores: dict | None) -> list[str]:
    if scores is None:
        return ["-"] * len(METRIC_KEYS)
    return [f"{scores[k]:.3f}" if k in ("rmse", "mae", "rel") else f"{scores[k]:.2f}" for k in METRIC_KEYS]


def markdown_table(results: list[dict[str, Any]], group: str = "object") -> str:
    """One row per result: method, images, then the six metrics of `group` ("object" or "all")."""
    head = "| method | images | " + " | ".join(LABELS[k] for k in METRIC_KEYS) + " |"
    rule = "|---|---:|" + "---:|" * len(METRIC_KEYS)
    rows = [f"| {r['method']} | {r['n_images_with_objects'] if group == 'object' else r['n_images']} | "
            + " | ".join(_cells(r[group])) + " |" for r in results]
    return "\n".join([head, rule, *rows])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", required=True, help="FORMAT:PATH, e.g. cleargrasp:tests/testdata/cleargrasp-real-d435")
    parser.add_argument("--split", default=None, help="split of the format (e.g. test); default: everything")
    parser.add_argument("--method", default="aispo", help=f"one of {', '.join(available())} or module:factory")
    parser.add_argument("--checkpoint", type=Path, default=None,
                        help="model folder for learned methods (default for aispo: the bundled model)")
    parser.add_argument("--preset", required=True, help="metric protocol: transcg, cleargrasp, dreds or native")
    parser.add_argument("--json", type=Path, default=None, help="also write the result as JSON here")
    parser.add_argument("--limit", type=int, default=None, help="evaluate the first N frames only")


def run(args: argparse.Namespace) -> int:
    from .data import open_data_spec

    get_protocol(args.preset)  # fail before loading anything
    if args.limit is not None and args.limit < 1:
        raise SystemExit(f"--limit must be >= 1, got {args.limit}")
    frames = open_data_spec(args.data, split=args.split)
    if len(frames) == 0:
        raise SystemExit(f"error: no frames in {args.data} (split {args.split})")
    method = get_method(args.method, args.checkpoint)
    result = evaluate(frames, method, args.method, args.preset, args.limit)
    result.update({"data": args.data, "split": args.split, "checkpoint": str(args.checkpoint or "")})
    print(f"\n{args.data} (split {args.split or 'all'}), protocol '{result['protocol']}': "
          f"{result['protocol_description']}\n")
    for group, title in (("object", "object pixels"), ("all", "whole image")):
        print(f"{title}:\n{markdown_table([result], group)}\n")
    if args.json is not None:
        tmp = args.json.with_name(f".{args.json.name}.tmp")
        tmp.write_text(json.dumps(result, indent=2) + "\n")
        tmp.replace(args.json)
    return 0

