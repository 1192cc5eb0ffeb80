"""Throughput of the synthetic data engine: frames per hour, end to end (render + write).

    .venv/bin/python benchmarks/synth_throughput.py [--frames 30] [--resolution 240x320] [--out results.json]
    .venv/bin/python benchmarks/synth_throughput.py --workers 2 --frames 96    # `aispo synth` as it runs

With --workers 1 (the default) frames go through `generate.render_frames` in this process, with per-stage
times; with --workers W through `generate.generate` (W spawned processes, start-up included), the way
`aispo synth --workers W` renders, under the engine's default settings (varied recipe, 4 views per scene).

Renders one warm-up frame (kernel compilation, not counted), then `--frames` frames through the same code
path as `aispo synth` (`generate.render_frames`), and writes a JSON with the wall-clock rate, the CPU time
this process got, per-stage times and the machine's load, so that a number measured on a shared machine can
be read for what it is. Default output: benchmarks/results/synth_throughput.json.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from aispo import atomic
from aispo.runtime import git_commit, machine_info
from aispo.synth.generate import RunSettings, render_frames

RESULTS = Path(__file__).resolve().parent / "results"


def _cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def measure_workers(frames: int, size: tuple[int, int], seed: int, workers: int) -> dict:
    from aispo.synth.generate import generate

    settings = RunSettings(seed=seed, split="train", size=size).validate()
    with tempfile.TemporaryDirectory(prefix="aispo-bench-") as tmp:
        load_before = os.getloadavg()
        start = time.perf_counter()
        generate(Path(tmp), frames, settings, workers=workers, show_progress=False)
        wall = time.perf_counter() - start
        load_after = os.getloadavg()
    return {
        "benchmark": "synth_throughput", "resolution": list(size), "frames": frames, "seed": seed,
        "workers": workers, "settings": settings.as_json(), "wall_s": round(wall, 3),
        "s_per_frame": round(wall / frames, 4), "frames_per_hour": round(3600 * frames / wall, 1),
        "commit": git_commit(),
        "machine": {"cores": os.cpu_count() or 1, "cpu": machine_info()["cpu"],
                    "load_avg_before": [round(x, 2) for x in load_before],
                    "load_avg_after": [round(x, 2) for x in load_after], "python": sys.version.split()[0]},
        "note": "wall time of `generate` incl. spawning the workers and their kernel loading",
    }


def measure(frames: int, size: tuple[int, int], seed: int) -> dict:
    settings = RunSettings(seed=seed, split="train", size=size).validate()
    stages: list[dict[str, float]] = []
    with tempfile.TemporaryDirectory(prefix="aispo-bench-") as tmp:
        start = time.perf_counter()
        render_frames(Path(tmp), settings, [0])  # warm-up: compiles (or loads) the kernels
        warmup = time.perf_counter() - start
        load_before = os.getloadavg()
        cpu0, wall0 = _cpu_seconds(), time.perf_counter()
        render_frames(Path(tmp), settings, list(range(1, frames + 1)),
                      progress=lambda i, timings: stages.append(dict(timings)))
        wall = time.perf_counter() - wall0
        cpu = _cpu_seconds() - cpu0
        load_after = os.getloadavg()
    per_stage = {k: float(np.mean([s[k] for s in stages])) for k in stages[0]}
    cores = os.cpu_count() or 1
    return {
        "benchmark": "synth_throughput", "resolution": list(size), "frames": frames, "seed": seed,
        "settings": {"rgb_spp": settings.rgb_spp, "ir_spp": settings.stereo.ir_spp,
                     "ir_scale": settings.stereo.ir_scale},
        "warmup_s": round(warmup, 3),
        "wall_s": round(wall, 3), "s_per_frame": round(wall / frames, 4),
        "frames_per_hour": round(3600 * frames / wall, 1),
        "cpu_s_per_frame": round(cpu / frames, 4),
        "cpu_share": round(cpu / wall / cores, 3),  # 1.0 = this process had every core to itself
        "frames_per_hour_if_all_cores": round(3600 * frames / cpu * cores, 1),
        "stage_s": {k: round(v, 4) for k, v in per_stage.items()},
        "commit": git_commit(),
        "machine": {"cores": cores, "cpu": machine_info()["cpu"], "load_avg_before": [round(x, 2) for x in load_before],
                    "load_avg_after": [round(x, 2) for x in load_after], "python": sys.version.split()[0]},
        "note": "other processes shared the CPU when load_avg exceeds the core count; cpu_share says how much "
                "of the machine this run got, frames_per_hour_if_all_cores extrapolates from CPU time",
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--resolution", default="240x320", help="HxW")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--seed", type=int, default=777)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.frames < 1 or args.workers < 1:
        parser.error("--frames and --workers must be >= 1")
    h, _, w = args.resolution.partition("x")
    size = (int(h), int(w or h))
    if args.workers == 1:
        result = measure(args.frames, size, args.seed)
    else:
        result = measure_workers(args.frames, size, args.seed, args.workers)
    out = args.out or RESULTS / f"synth_throughput_{size[0]}x{size[1]}_w{args.workers}.json"
    atomic.write_json(out, result, indent=2)
    print(json.dumps(result, indent=2))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
