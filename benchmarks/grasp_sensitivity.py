"""How much the grasp benchmark's numbers move with its fixed choices, on toy frames (no renderer needed).

Depth given to the planner: ground truth, and GT blended with what a see-through sensor reports on the
object's pixels (alpha * GT + (1 - alpha) * background) — "partly wrong" depth, where the choices matter.
Choices varied one at a time from the defaults: object friction (grid), approach-contact policy (abort
instead of stop-and-close), collision geometry (one convex hull instead of CoACD). Writes
benchmarks/results/grasp_sensitivity.json and prints a Markdown table.

    .venv/bin/python benchmarks/grasp_sensitivity.py [--frames 10] [--trials 2]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from grasp_throughput import machine, make_frames

from aispo import atomic  # noqa: E402
from aispo.grasp.bench import BenchConfig, run_bench
from aispo.grasp.stats import wilson_interval
from aispo.grasp.trial import PhysicsParams
from aispo.methods import register

REPO = Path(__file__).resolve().parents[1]
ALPHAS = (0.9, 0.8, 0.7)


def _blend(alpha: float):
    def factory(checkpoint):
        def method(frame):
            wrong = frame.mask & (frame.raw_depth > 0)
            return np.where(wrong, alpha * frame.gt_depth + (1 - alpha) * frame.raw_depth,
                            frame.gt_depth).astype(np.float32)
        return method
    return factory


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--trials", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "grasp_sensitivity.json")
    args = parser.parse_args()
    methods = ["gt"] + [f"blend-{a}" for a in ALPHAS]
    for alpha in ALPHAS:
        register(f"blend-{alpha}", _blend(alpha))
    variants = {"default": {}, "approach=abort": {"approach_policy": "abort"}, "collision=hull": {"collision": "hull"}}
    rates: dict = defaultdict(dict)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "frames"
        make_frames(root, args.frames, seed=1, raw={"transparent": "see-through", "specular": "see-through"})
        for variant, change in variants.items():
            physics = replace(PhysicsParams(), **{k: v for k, v in change.items() if k != "collision"})
            config = BenchConfig(root=root, methods=methods, trials=args.trials, workers=args.workers,
                                 cache_dir=Path(tmp) / "cache", collision=change.get("collision", "auto"),
                                 physics=physics, progress=True)
            counts: dict = defaultdict(lambda: [0, 0])
            for r in run_bench(config):
                for group in (f"{r['material']}@{r['friction']}", r["material"]):
                    counts[(r["method"], group)][0] += int(r["success"])
                    counts[(r["method"], group)][1] += 1
            for (method, group), (k, n) in sorted(counts.items()):
                rates[variant].setdefault(method, {})[group] = {"successes": k, "n": n, "rate": k / n,
                                                                "ci95": wilson_interval(k, n)}
    result = {"benchmark": "grasp_sensitivity", "machine": machine(), "frames": args.frames,
              "trials": args.trials, "alphas": ALPHAS, "rates": rates}
    atomic.write_json(args.out, result)
    print(markdown(rates))
    return 0


def markdown(rates: dict) -> str:
    groups = [f"{m}@{f}" for m in ("transparent", "specular") for f in (0.3, 0.5, 1.0)]
    lines = ["| variant | depth | " + " | ".join(groups) + " |", "|---|---|" + "---|" * len(groups)]
    for variant, by_method in rates.items():
        for method, cells in by_method.items():
            lines.append(f"| {variant} | {method} | "
                         + " | ".join(f"{cells[g]['rate']:.2f}" if g in cells else "–" for g in groups) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
