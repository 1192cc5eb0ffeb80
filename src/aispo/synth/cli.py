"""`aispo synth`: render synthetic RGB-D frames with a simulated active-stereo depth camera."""

from __future__ import annotations

import argparse
import dataclasses
import sys

from .objects import SPLITS
from .scene import RECIPES


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _resolution(text: str) -> tuple[int, int]:
    """'256' (square) or 'HxW' such as '240x320'."""
    parts = text.lower().split("x")
    try:
        values = [int(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a size like 256 or 240x320, got {text!r}") from None
    if len(values) not in (1, 2) or min(values) < 32 or max(values) > 2048:
        raise argparse.ArgumentTypeError(f"expected a size of 32..2048 pixels like 256 or 240x320, got {text!r}")
    return (values[0], values[0]) if len(values) == 1 else (values[0], values[1])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, help="output folder (frames go to OUT/<split>/<scene>/)")
    parser.add_argument("--n", required=True, type=_positive_int, help="number of frames")
    parser.add_argument("--seed", type=int, default=0, help="run seed (default 0): same seed, same frames")
    parser.add_argument("--resolution", type=_resolution, default=(256, 256),
                        help="image size, 256 (square) or HxW (default 256)")
    parser.add_argument("--split", choices=SPLITS, default="train",
                        help="train/val share object shapes; test shapes never occur in train (default train)")
    parser.add_argument("--workers", type=_positive_int, default=1,
                        help="processes (default 1; one process already uses every core)")
    parser.add_argument("--views", type=_positive_int, default=1, help="camera views per scene (default 1)")
    parser.add_argument("--rgb-spp", type=_positive_int, default=16, help="RGB samples per pixel (default 16)")
    parser.add_argument("--ir-spp", type=_positive_int, default=4, help="IR samples per pixel (default 4)")
    parser.add_argument("--ir", action="store_true", help="also save the 8-bit IR stereo pair")
    parser.add_argument("--scenes", choices=RECIPES, default="tabletop",
                        help="scene recipe: tabletop (training, default) or grasp (3-6 objects, at least one glass "
                             "and one metal, each <= 6.5 cm across, for aispo grasp-bench)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from .generate import RunSettings, generate
    from .mitsuba_setup import RendererUnavailable
    from .sensor import StereoConfig

    settings = RunSettings(seed=args.seed, split=args.split, size=tuple(args.resolution), views=args.views,
                           rgb_spp=args.rgb_spp, save_ir=args.ir, scenes=args.scenes,
                           stereo=dataclasses.replace(StereoConfig(), ir_spp=args.ir_spp))
    try:
        made = generate(args.out, args.n, settings, workers=args.workers, show_progress=not args.no_progress)
    except (ValueError, OSError, RendererUnavailable, RuntimeError) as err:
        print(f"aispo synth: error: {err}", file=sys.stderr)
        return 2
    print(f"aispo synth: {made} new frame(s), {args.n} in {args.out}/{args.split}")
    return 0
