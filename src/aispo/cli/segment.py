"""`aispo segment`: the transparent/specular mask of one RGB-D frame, from the segmenter alone.

    aispo segment --rgb color.png --depth depth.png [--depth-scale 0.001] [--checkpoint DIR] [--no-flip-average]
                  --out mask.png

Writes a 0/255 PNG mask (transparent or specular) and, with --probabilities, a two-channel float32 .npy of the
per-class probabilities (transparent, specular) next to it.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..inputs import UNITS
    from . import positive_float
    from .options import add_sam2_arguments

    parser.add_argument("--rgb", required=True, type=Path, help="colour image (PNG/JPEG)")
    parser.add_argument("--depth", required=True, type=Path,
                        help="raw depth aligned to the colour image: 16-bit PNG (millimetres unless --depth-scale), "
                             "EXR or NPY (metres)")
    parser.add_argument("--depth-scale", type=positive_float, default=None,
                        help="metres per unit of an integer depth image (default 0.001: millimetres)")
    parser.add_argument("--depth-unit", choices=sorted(UNITS), default=None, help="the unit the depth file holds")
    parser.add_argument("--checkpoint", type=Path, default=None, help="segmenter folder (default: the bundled one)")
    parser.add_argument("--backend", choices=("torch", "onnxruntime"), default="torch")
    parser.add_argument("--flip-average", action=argparse.BooleanOptionalAction, default=True,
                        help="also segment the mirrored frame and average the two's probabilities: twice the "
                             "segmenter's time, a higher IoU on the real and synthetic frames measured "
                             "(docs/results.md; default: %(default)s)")
    parser.add_argument("--probabilities", action="store_true", help="also write OUT.npy: (2, H, W) float32")
    add_sam2_arguments(parser)
    parser.add_argument("--out", required=True, type=Path, help="mask PNG to write")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from .. import atomic, inputs
    from ..bundled import bundled
    from ..data.io import write_image
    from ..infer import BUNDLED_SEGMENTER
    from ..segment import MaskPredictor

    if args.out.suffix.lower() != ".png":
        raise inputs.InputError(f"--out {args.out}: expected a .png file name for the mask")
    rgb = inputs.read_rgb(args.rgb)
    raw = inputs.read_depth(args.depth, args.depth_scale, args.depth_unit)
    if raw.shape != rgb.shape[:2]:
        raise inputs.InputError(f"{args.depth} is {raw.shape[1]}x{raw.shape[0]} but {args.rgb} is "
                                f"{rgb.shape[1]}x{rgb.shape[0]}; align the depth to the colour image first")
    folder = args.checkpoint or bundled(BUNDLED_SEGMENTER)
    predictor = MaskPredictor.from_pretrained(folder, backend=args.backend, flip_average=args.flip_average)
    if args.sam2 is not None:
        from ..sam2_adapter import Sam2MaskRefiner

        predictor = Sam2MaskRefiner.from_files(args.sam2, predictor, args.sam2_config)
    prediction = predictor.predict(rgb, raw)
    write_image(args.out, prediction.mask.astype(np.uint8) * 255)
    if args.probabilities:
        with atomic.writing(args.out.with_suffix(".npy")) as tmp, open(tmp, "wb") as f:
            np.save(f, np.stack([prediction.transparent, prediction.specular]).astype(np.float32))
    print(f"wrote {args.out} ({prediction.mask.mean():.1%} of the frame transparent or specular) from {folder}")
    return 0


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "segment", add_arguments=add_arguments, run=run,
                help_text="predict the transparent/specular mask of an RGB-D frame")
