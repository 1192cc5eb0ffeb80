"""`aispo complete`: completed depth, a preview and a point cloud for one RGB-D frame on disk.

    aispo complete --rgb color.png --depth depth.png [--depth-scale 0.001] [--mask mask.png]
                   [--intrinsics camera.yaml] [--checkpoint DIR] --out DIR

Everything is read and checked before anything is written, and every file is written under a temporary name
and renamed, so a bad input leaves --out untouched and an interrupted run leaves no half-written file.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .data.intrinsics import read_intrinsics
from .data.io import read_depth, read_mask, read_rgb, write_depth, write_rgb
from .geometry import write_ply
from .infer import DepthCompleter, check_frame
from .validation import MAX_PLAUSIBLE_DEPTH_M
from .visualize import preview

DEFAULT_CHECKPOINT = Path(__file__).resolve().parents[2] / "checkpoints" / "aispo-tiny-synth"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--rgb", required=True, type=Path, help="colour image (PNG/JPEG)")
    parser.add_argument("--depth", required=True, type=Path,
                        help="raw depth aligned to the colour image: uint16 PNG, EXR (metres) or NPY (metres)")
    parser.add_argument("--depth-scale", type=float, default=None,
                        help="metres per unit of an integer PNG (default 0.001: millimetres, RealSense)")
    parser.add_argument("--mask", type=Path, help="mask of the transparent / specular objects (non-zero = object)")
    parser.add_argument("--intrinsics", type=Path,
                        help="camera intrinsics (ClearGrasp/OpenCV YAML, rs-enumerate-devices txt, npy, json)")
    parser.add_argument("--checkpoint", default=str(DEFAULT_CHECKPOINT),
                        help="checkpoint folder or Hugging Face Hub id (default: the bundled model)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--out", required=True, type=Path)


def load_depth(path: Path, scale: float | None) -> np.ndarray:
    """Raw depth in metres, with the unit checked: an integer PNG needs a scale (default mm); float files are
    metres, and a float file whose values look like millimetres is an error rather than a silent 1000x."""
    is_integer_png = path.suffix.lower() == ".png"
    depth = read_depth(path, scale=(0.001 if scale is None else scale) if is_integer_png else scale)
    top = float(depth.max(initial=0))
    if top > MAX_PLAUSIBLE_DEPTH_M:
        hint = ("pass --depth-scale 0.001 if the file holds millimetres" if not is_integer_png or scale
                else "check --depth-scale")
        raise ValueError(f"{path}: depth reaches {top:.1f} m, which looks like millimetres read as metres; {hint}")
    if top == 0:
        raise ValueError(f"{path}: the depth image has no valid pixel (all zero / NaN)")
    return depth


def run(args: argparse.Namespace) -> int:
    rgb = read_rgb(args.rgb)
    raw = load_depth(args.depth, args.depth_scale)
    if args.mask is not None:
        mask = read_mask(args.mask)
        if mask.shape != raw.shape:
            raise SystemExit(f"error: {args.mask} is {mask.shape[1]}x{mask.shape[0]} but the depth is "
                             f"{raw.shape[1]}x{raw.shape[0]}")
        if not mask.any():
            print(f"warning: {args.mask} is empty: no object is marked, so only the sensor's holes are filled",
                  file=sys.stderr)
    else:
        mask = np.zeros(raw.shape, bool)
        print("note: no --mask given: running with an empty mask (only the sensor's holes are filled; "
              "glass that returns the table's depth is not corrected)", file=sys.stderr)
    try:
        rgb, raw, mask = check_frame(rgb, raw, mask)
    except ValueError as err:
        raise SystemExit(f"error: {err}") from None
    K = read_intrinsics(args.intrinsics, raw.shape) if args.intrinsics is not None else None

    completer = DepthCompleter.from_pretrained(args.checkpoint, device=args.device)
    result = completer.complete(rgb, raw, mask, K=K)

    args.out.mkdir(parents=True, exist_ok=True)
    write_depth(args.out / "depth.png", result.depth, scale=0.001)
    write_depth(args.out / "depth.npy", result.depth)
    write_rgb(args.out / "preview.png", preview(rgb, {"raw": raw, "completed": result.depth}, mask))
    written = ["depth.png (uint16 mm)", "depth.npy (float32 m)", "preview.png"]
    if K is not None:
        write_ply(args.out / "cloud.ply", result.points, result.colors)
        written.append(f"cloud.ply ({len(result.points)} points)")
    summary = {"rgb": str(args.rgb), "depth": str(args.depth), "mask": str(args.mask) if args.mask else None,
               "checkpoint": str(args.checkpoint), "size": list(raw.shape),
               "mask_fraction": float(mask.mean()), "raw_missing_fraction": float((raw == 0).mean())}
    tmp = args.out / ".summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    tmp.replace(args.out / "summary.json")
    print(f"wrote {args.out}: " + ", ".join(written))
    return 0
