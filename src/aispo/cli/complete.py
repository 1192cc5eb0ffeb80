"""`aispo complete`: completed depth, a preview, a point cloud and ROS-friendly files for one RGB-D frame.

    aispo complete --rgb color.png --depth depth.png [--depth-scale 0.001 | --depth-unit mm] [--mask mask.png]
                   [--intrinsics camera.yaml] [--checkpoint DIR] --out DIR

Every argument, input file and the output folder is checked before the model is loaded; the outputs are
written as one set (`aispo.outputs`), so --out holds this run's complete set or the previous one's.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of metres per unit (0.001 = mm), got {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..inputs import UNITS

    parser.add_argument("--rgb", required=True, type=Path, help="colour image (PNG/JPEG, 8 or 16 bit)")
    parser.add_argument("--depth", required=True, type=Path,
                        help="raw depth aligned to the colour image: 16-bit PNG (millimetres unless --depth-scale), "
                             "EXR or NPY (metres)")
    parser.add_argument("--depth-scale", type=_positive_float, default=None,
                        help="metres per unit of an integer depth image (default 0.001: millimetres, RealSense)")
    parser.add_argument("--depth-unit", choices=sorted(UNITS), default=None,
                        help="the unit the depth file holds, stated: skips the plausibility check of its values")
    parser.add_argument("--mask", type=Path,
                        help="mask of the transparent / specular objects: any channel, 0/1, 0/255 or two levels "
                             "(the higher is object); a soft mask is thresholded at 0.5")
    parser.add_argument("--intrinsics", type=Path,
                        help="camera intrinsics: ClearGrasp/OpenCV/ROS camera_info YAML, rs-enumerate-devices txt, "
                             "npy or json")
    parser.add_argument("--checkpoint", default=None,
                        help="checkpoint folder or Hugging Face Hub id (default: the bundled model)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--out", required=True, type=Path, help="output folder (new, empty, or a previous output)")


def run(args: argparse.Namespace) -> int:
    from .. import inputs
    from ..bundled import bundled
    from ..data.intrinsics import read_intrinsics
    from ..outputs import check_output_folder, write_output_set

    notes = inputs.Notes([])
    out = check_output_folder(args.out)
    rgb = inputs.read_rgb(args.rgb)
    raw = inputs.read_depth(args.depth, args.depth_scale, args.depth_unit)
    if raw.shape != rgb.shape[:2]:
        raise inputs.InputError(f"{args.depth} is {raw.shape[1]}x{raw.shape[0]} but {args.rgb} is "
                                f"{rgb.shape[1]}x{rgb.shape[0]}; align the depth to the colour image first")
    mask = None
    if args.mask is not None:
        mask = inputs.read_mask(args.mask, raw.shape, notes)
    else:
        notes.add("note: no --mask given: only the sensor's holes are filled (glass that returns the table's "
                  "depth is not corrected)")
    K = read_intrinsics(args.intrinsics, raw.shape) if args.intrinsics is not None else None
    checkpoint = args.checkpoint or str(bundled("aispo-tiny-synth"))
    for line in notes.lines:
        print(line, file=sys.stderr)

    from ..infer import DepthCompleter

    completer = DepthCompleter.from_pretrained(checkpoint, device=args.device)
    result = completer.complete(rgb, raw, mask, K=K)
    summary = {"rgb": str(args.rgb), "depth": str(args.depth), "mask": str(args.mask) if args.mask else None,
               "intrinsics": str(args.intrinsics) if args.intrinsics else None, "checkpoint": str(checkpoint),
               "size": list(raw.shape), "mask_fraction": float(mask.mean()) if mask is not None else 0.0,
               "raw_missing_fraction": float((raw == 0).mean())}
    written = write_output_set(out, rgb, raw, result.depth, mask, K, summary)
    print(f"wrote {out}: " + ", ".join(written))
    return 0


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "complete", add_arguments=add_arguments, run=run,
                help_text="complete the depth of one RGB-D frame (PNG/EXR/NPY) with a trained model")
