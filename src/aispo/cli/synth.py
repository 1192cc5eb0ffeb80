"""`aispo synth`: render synthetic RGB-D frames with a simulated active-stereo depth camera."""

from __future__ import annotations

import argparse
import dataclasses
import sys

from ..synth.objects import SPLITS
from ..synth.scene import RECIPES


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


def _albedo_range(text: str) -> tuple[float, float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (1, 2) or not 0 <= values[0] <= values[-1] <= 1:
        raise argparse.ArgumentTypeError(f"expected LO or LO,HI with 0 <= LO <= HI <= 1, got {text!r}")
    return values[0], values[-1]


def _edge_holes(text: str) -> tuple[int, float]:
    from ..synth.sensor import StereoConfig

    width, _, jump = text.partition(",")
    try:
        px, step = int(width), float(jump) if jump else StereoConfig().edge_jump
    except ValueError:
        px, step = -1, 0.0
    if px < 0 or not step > 0:
        raise argparse.ArgumentTypeError(f"expected PX or PX,JUMP with PX >= 0 IR pixels and JUMP > 0, got {text!r}")
    return px, step


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..synth.generate import RunSettings
    from ..synth.sensor import StereoConfig

    run, stereo = RunSettings(seed=0, split="train", size=(240, 320)), StereoConfig()
    parser.add_argument("--out", required=True, help="output folder (frames go to OUT/<split>/<scene>/)")
    parser.add_argument("--n", required=True, type=_positive_int, help="number of frames")
    parser.add_argument("--seed", type=int, default=0, help="run seed (default 0): same seed, same frames")
    parser.add_argument("--resolution", type=_resolution, default=(240, 320),
                        help="image size HxW such as 240x320 (4:3, default) or 240x428 (16:9); 256 = square")
    parser.add_argument("--split", choices=SPLITS, default="train",
                        help="train/val share object shapes; test shapes never occur in train (default train)")
    parser.add_argument("--workers", type=_positive_int, default=1,
                        help="processes (default 1; 2 on a 2-core machine is ~10%% faster: numpy stages overlap)")
    parser.add_argument("--views", type=_positive_int, default=run.views,
                        help=f"camera views per scene (default {run.views})")
    parser.add_argument("--rgb-spp", type=_positive_int, default=run.rgb_spp,
                        help=f"RGB samples per pixel before the denoiser (default {run.rgb_spp})")
    parser.add_argument("--ir-spp", type=_positive_int, default=stereo.ir_spp,
                        help=f"IR samples per pixel (default {stereo.ir_spp})")
    parser.add_argument("--shard", default="0/1", metavar="I/N",
                        help="render only part I of N of the run (scenes with id = I mod N), e.g. one task of a "
                             "Slurm array; the parts can go to one folder or be copied together (default 0/1)")
    parser.add_argument("--merge", type=_positive_int, metavar="N",
                        help="render nothing: check that all N shards of the run are here and complete, then "
                             "write OUT/<split>/manifest.json")
    parser.add_argument("--denoise", choices=("high", "balanced", "fast"), default=run.denoise,
                        help=f"OIDN quality of the RGB denoiser (default {run.denoise})")
    parser.add_argument("--sgbm", choices=("sgbm", "3way"), default=stereo.sgbm_mode,
                        help=f"OpenCV SGBM mode of the simulated sensor (default {stereo.sgbm_mode}; 3way is ~2.5x "
                             "faster than sgbm with the same failure statistics)")
    parser.add_argument("--glass-scatter", type=_albedo_range, default=stereo.glass_scatter, metavar="LO[,HI]",
                        help="Lambertian albedo of glass surfaces for the projector's dots, drawn per frame "
                             "(default 0: glass only refracts and reflects them)")
    parser.add_argument("--thin-plastic-scatter", type=_albedo_range, default=None, metavar="LO[,HI]",
                        help="the same for glassware with clear plastic's thin walls (default: as --glass-scatter)")
    parser.add_argument("--neck-scatter", type=_albedo_range, default=None, metavar="LO[,HI]",
                        help="the same for the thick neck finishes of --scenes varied-pet-finish bottles (default: as "
                             "--glass-scatter)")
    parser.add_argument("--edge-holes", type=_edge_holes, default=(stereo.edge_px, stereo.edge_jump),
                        metavar="PX[,JUMP]",
                        help="holes PX IR pixels wide along depth edges (disparity steps of more than JUMP IR pixels, "
                             f"default {stereo.edge_jump:g}), as camera firmware drops matches whose window straddles "
                             "an edge; at 8,1 opaque rims lose as much depth as on the real D435 frames or more "
                             "(docs/data-engine.md, Rim holes; default 0: off)")
    parser.add_argument("--ir", action="store_true", help="also save the 8-bit IR stereo pair")
    parser.add_argument("--scenes", choices=sorted(RECIPES), default=run.scenes,
                        help="scene recipe: varied (training, default: 1-12 objects, 0.25-1.5 m, 25-90 degrees, "
                             "several camera models, camera-like colour), tabletop (the first training recipe) or "
                             "grasp (3-6 objects, >= 1 glass and 1 metal, each <= 6.5 cm across, for grasp-bench) or "
                             "grasp-hard (5-10 of them, packed, half touching, half of the bottles and cans lying)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from ..synth.generate import RunSettings, Shard, generate, merge
    from ..synth.mitsuba_setup import RendererUnavailable
    from ..synth.sensor import StereoConfig

    settings = RunSettings(seed=args.seed, split=args.split, size=tuple(args.resolution), views=args.views,
                           rgb_spp=args.rgb_spp, save_ir=args.ir, scenes=args.scenes, denoise=args.denoise,
                           stereo=dataclasses.replace(StereoConfig(), ir_spp=args.ir_spp, sgbm_mode=args.sgbm,
                                                      glass_scatter=args.glass_scatter,
                                                      thin_plastic_scatter=args.thin_plastic_scatter,
                                                      neck_scatter=args.neck_scatter,
                                                      edge_px=args.edge_holes[0], edge_jump=args.edge_holes[1]))
    try:
        if args.merge:
            path = merge(args.out, args.n, settings, args.merge)
            print(f"aispo synth: {args.merge} shard(s) complete, {args.n} frames; wrote {path}")
            return 0
        shard = Shard.parse(args.shard)
        made = generate(args.out, args.n, settings, workers=args.workers, show_progress=not args.no_progress,
                        shard=shard)
    except (ValueError, OSError, RendererUnavailable, RuntimeError) as err:
        print(f"aispo synth: error: {err}", file=sys.stderr)
        return 2
    part = "" if args.shard == "0/1" else f" (shard {args.shard})"
    print(f"aispo synth: {made} new frame(s){part}, {args.n} in {args.out}/{args.split}")
    return 0


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "synth", add_arguments=add_arguments, run=run,
                help_text="render synthetic RGB-D frames with a simulated active-stereo camera")
