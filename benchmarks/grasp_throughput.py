"""Grasp-benchmark throughput: trials per minute on this machine, written to benchmarks/results/.

Makes small toy frames (a thin-walled glass cup and a can, random placement), plans them once (CoACD runs
here, untimed, into a temporary cache), then times the simulation of ground-truth-depth trials, which all run
the full sequence (descend, close, lift, 1 s hold): the slowest kind of trial.

    .venv/bin/python benchmarks/grasp_throughput.py [--frames 8] [--trials 5] [--workers 2] [--proposer 6dof]
    .venv/bin/python benchmarks/grasp_throughput.py --data synthetic:data/grasp --max-frames 20 --trials 1

With `--data`, engine frames instead of toy ones (their meshes must be decomposed already, or the untimed
planning does it). Planning (depth, proposals) is timed separately from the simulation; both are reported,
and trials per minute end to end.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from aispo import atomic  # noqa: E402
from aispo.grasp import toy_scene as ts
from aispo.grasp.bench import BenchConfig, execute_trials, plan
from aispo.grasp.frames import mesh_paths, parse_data_spec
from aispo.grasp.scene import decompose_meshes
from aispo.runtime import git_commit, machine_info

REPO = Path(__file__).resolve().parents[1]


def machine() -> dict:
    """aispo.runtime's machine facts, plus pybullet's version, the date and the commit."""
    from importlib.metadata import version

    return {**machine_info(), "pybullet": version("pybullet"), "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "git_commit": git_commit()}


def make_frames(root: Path, count: int, seed: int, raw: dict[str, str] | None = None) -> None:
    """`count` toy frames: a thin-walled glass cup and a can, jittered, random yaw, camera azimuth +-30 deg."""
    rng = np.random.default_rng(seed)
    for i in range(count):
        objects = [ts.ToyObject(ts.cup_mesh(), "transparent", "cup", tuple(rng.uniform(-0.02, 0.02, 2)),
                                rng.uniform(0, 2 * np.pi)),
                   ts.ToyObject(ts.can_mesh(), "specular", "can",
                                (0.15 + rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02)),
                                rng.uniform(0, 2 * np.pi))]
        camera = ts.orbit_camera(azimuth_deg=-90 + rng.uniform(-30, 30), target=(0.075, 0.0, 0.05))
        ts.write_toy_frame(root / "test" / f"{i:05d}", 0, objects, camera_pose=camera, size=(240, 320),
                           focal=307.5, raw=raw)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--proposer", default="6dof")
    parser.add_argument("--data", help="FORMAT:PATH of engine frames (default: toy frames made here)")
    parser.add_argument("--max-frames", type=int, default=None)
    parser.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "grasp_throughput.json")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if args.data:
            root, extra = parse_data_spec(args.data), {}
        else:
            root, extra = Path(tmp) / "frames", {"cache_dir": Path(tmp) / "cache"}
            make_frames(root, args.frames, seed=0)
        config = BenchConfig(root=root, methods=["gt"], trials=args.trials, workers=args.workers,
                             proposer=args.proposer, max_frames=args.max_frames, progress=False, **extra)
        # CoACD first, untimed: plan() would otherwise time it (its own call then finds every mesh cached)
        decompose_meshes(mesh_paths(root, args.max_frames), config.cache_dir, config.collision, args.workers, False)
        start = time.perf_counter()
        specs, _ = plan(config)
        planning = time.perf_counter() - start
        start = time.perf_counter()
        records = list(execute_trials(specs, args.workers))
        seconds = time.perf_counter() - start
    frames = len({r["frame"] for r in records})
    result = {
        "benchmark": "grasp_throughput", "machine": machine(), "workers": args.workers, "trials": len(records),
        "data": args.data or "toy frames", "frames": frames, "proposer": args.proposer,
        "frictions": list(config.frictions), "seconds": round(seconds, 3), "planning_seconds": round(planning, 3),
        "trials_per_minute": round(60 * len(records) / seconds, 1),
        "trials_per_minute_with_planning": round(60 * len(records) / (seconds + planning), 1),
        "target_trials_per_minute": 300,
        "success_rate": sum(r["success"] for r in records) / len(records),
        "note": "simulation: wall time incl. worker start-up; planning: depth + proposals of every target in "
                f"{args.workers} processes, incl. their start-up (CoACD done beforehand, untimed)",
    }
    atomic.write_json(args.out, result)
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
