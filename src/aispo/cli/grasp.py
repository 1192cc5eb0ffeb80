"""`aispo grasp-bench`: simulated grasp success from a depth method (see docs/grasp-benchmark.md)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from ..grasp.options import APPROACH_POLICIES, MODES, PROPOSERS, default_cache_dir


def _floats(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(x) for x in text.split(",") if x)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", required=True, help="synthetic:DIR, the data engine's output with saved geometry")
    parser.add_argument("--method", default="gt",
                        help="depth method(s), comma-separated: gt, raw, inpaint, aispo, <baseline> or "
                             "module:factory (default gt)")
    parser.add_argument("--checkpoint", type=Path, help="model folder for learned methods")
    parser.add_argument("--trials", type=int, default=1,
                        help="trial seeds per target and friction (execution noise, paired across methods)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="JSON lines output, one record per trial; rerun to resume")
    parser.add_argument("--friction", type=_floats, default=(0.3, 0.5, 1.0),
                        help="object friction grid (finger friction is 1.0; Bullet multiplies), default 0.3,0.5,1.0")
    parser.add_argument("--proposer", choices=PROPOSERS, default="top-down",
                        help="top-down (the heuristic of the committed table, default), antipodal (top-down "
                             "friction-cone pairs) or 6dof (the planner: inclined and side approaches, "
                             "collision-checked against the cloud, up to 3 candidates per trial)")
    parser.add_argument("--approach", choices=APPROACH_POLICIES, default="stop-and-close",
                        help="what the hand does when it touches something on the way in (> 20 N)")
    parser.add_argument("--noise", type=_floats, default=(2.0, 2.0), metavar="MM,DEG",
                        help="execution noise per trial seed: sigma of the hand's position (mm) and yaw (deg), "
                             "clipped at 3 sigma; default 2,2")
    parser.add_argument("--collision", choices=MODES, default="auto",
                        help="collision geometry: CoACD, convex hull, or auto (hull only for nearly convex meshes)")
    parser.add_argument("--cache", type=Path, default=None, help=f"decomposition cache (default {default_cache_dir()})")
    parser.add_argument("--workers", type=int, default=2, help="simulation processes (default 2)")
    parser.add_argument("--max-frames", type=int, default=None)
    parser.add_argument("--reference", default=None, help="method the others are tested against (McNemar); "
                        "default aispo when run, else the first method")
    parser.add_argument("--summary", type=Path, help="also write the summary as JSON here")
    parser.add_argument("--no-progress", action="store_true")


def _physics(args: argparse.Namespace):
    from ..grasp.trial import PhysicsParams

    if len(args.noise) != 2 or min(args.noise) < 0:
        raise ValueError(f"--noise expects MM,DEG (two numbers >= 0), got {args.noise}")
    return replace(PhysicsParams(), approach_policy=args.approach, noise_xy_m=args.noise[0] / 1000,
                   noise_yaw_deg=args.noise[1])


def run(args: argparse.Namespace) -> int:
    from .. import atomic
    from ..grasp.bench import BenchConfig, format_summary, run_bench, summarize
    from ..grasp.frames import GeometryMissingError, parse_data_spec

    methods = [m for m in args.method.split(",") if m]
    try:
        config = BenchConfig(
            root=parse_data_spec(args.data), methods=methods, checkpoint=args.checkpoint, trials=args.trials,
            seed=args.seed, frictions=args.friction, proposer=args.proposer, workers=args.workers,
            cache_dir=args.cache or default_cache_dir(), collision=args.collision,
            physics=_physics(args), max_frames=args.max_frames,
            json_path=args.json, progress=not args.no_progress)
        records = run_bench(config)
    except (GeometryMissingError, ValueError, FileNotFoundError) as err:
        print(f"aispo grasp-bench: error: {err}", file=sys.stderr)
        return 2
    reference = args.reference or ("aispo" if "aispo" in methods else methods[0])
    summary = summarize(records, reference)
    print(format_summary(summary))
    if args.summary:
        atomic.write_json(args.summary, summary)
    return 0


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "grasp-bench", add_arguments=add_arguments, run=run,
                help_text="simulated grasp success from a depth method")
