"""The fastest each preset's forward can run on this machine: its FLOPs over the machine's own dense-GEMM rate.

    python benchmarks/roofline.py [--presets tiny,small,paper] [--size 256] [--gemm 2048] [--runs 10]

FLOPs are counted by PyTorch (`torch.utils.flop_counter.FlopCounterMode`: matrix products, convolutions and
attention, two per multiply-add) over one batch-1 forward at `--size` squared; what it does not count (norms,
activations, resizes) only adds time. The rate is the median of `--runs` square matrix products of side `--gemm`
per dtype on all of PyTorch's threads: the most favourable kernel this CPU has, which a network's small
matrices, convolutions and attention run below. So FLOPs / rate is a floor no implementation of the same network
goes under here, and a latency target below it cannot be met on this machine by engineering alone.
Writes benchmarks/results/roofline.json (machine, load average, commit) and the `roofline` section of
docs/status.md.
"""

from __future__ import annotations

import argparse
import os
import sys
from functools import partial
from pathlib import Path

import torch
from torch.utils.flop_counter import FlopCounterMode

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from latency import inputs_for, median_ms  # noqa: E402

from aispo.config import load_config  # noqa: E402
from aispo.registry import create_model  # noqa: E402

RESULTS = REPO / "benchmarks" / "results"
TARGET_MS = {"tiny": 25.0, "paper": 200.0}  # issue #16, 256² batch 1 on the project's 2-core CPU
DTYPES = {"fp32": torch.float32, "bf16": torch.bfloat16}


def gemm_gflops(side: int, dtype: torch.dtype, runs: int) -> float:
    """Median GFLOP/s of `side` x `side` matrix products (2 side³ FLOPs each) after two warm-up products."""
    g = torch.Generator().manual_seed(0)
    a, b = (torch.randn(side, side, generator=g).to(dtype) for _ in range(2))
    median, _ = median_ms(partial(torch.mm, a, b), runs, warmup=2, sync=lambda: None)
    return 2 * side**3 / (median / 1000) / 1e9


def forward_gflop(preset: str, size: int) -> tuple[float, dict[str, float]]:
    """One batch-1 forward's GFLOP at size x size, and its share per operator (the largest first)."""
    torch.manual_seed(0)
    model = create_model(preset).eval()
    named = inputs_for(model, (size, size), "cpu", load_config(preset).model.input.takes_fill)
    counter = FlopCounterMode(display=False)
    with torch.inference_mode(), counter:
        model.inference(**named)
    per_op = {str(op): n / 1e9 for op, n in counter.get_flop_counts()["Global"].items()}
    return counter.get_total_flops() / 1e9, dict(sorted(per_op.items(), key=lambda kv: -kv[1]))


def markdown(result: dict) -> str:
    rates = result["gemm_gflops"]
    lines = [f"Floors from `python benchmarks/roofline.py` on {result['machine'].get('cpu', 'this machine')} "
             f"({result['machine'].get('cores', '?')} cores): dense GEMM ({result['gemm_side']}²) "
             + ", ".join(f"{rates[d]:.0f} GFLOP/s {d}" for d in rates)
             + f"; load average {result['load_before'][0]:.2f} before, commit {result['commit'][:7]}, "
             f"{result['date'][:10]}. Floor = the forward's FLOPs at {result['size']}² / that rate.", "",
             "| preset | GFLOP | floor fp32 ms | floor bf16 ms | target ms |", "|---|---|---|---|---|"]
    for row in result["rows"]:
        target = f"{row['target_ms']:.0f}" if row["target_ms"] else "—"
        lines.append(f"| {row['preset']} | {row['gflop']:.1f} | {row['floor_ms']['fp32']:.1f} | "
                     f"{row['floor_ms']['bf16']:.1f} | {target} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--presets", default="tiny,small,paper")
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--gemm", type=int, default=2048, help="side of the timed square matrix products")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--json", type=Path, default=RESULTS / "roofline.json")
    parser.add_argument("--no-doc", action="store_true", help="do not update docs/status.md")
    args = parser.parse_args(argv)
    if args.runs < 5:
        parser.error("--runs must be >= 5 (the median of fewer products is noise)")
    load_before = os.getloadavg()
    rates = {name: gemm_gflops(args.gemm, dtype, args.runs) for name, dtype in DTYPES.items()}
    print("GEMM " + ", ".join(f"{name} {rate:.0f} GFLOP/s" for name, rate in rates.items()), flush=True)
    rows = []
    for preset in args.presets.split(","):
        gflop, per_op = forward_gflop(preset, args.size)
        floors = {name: 1000 * gflop / rate for name, rate in rates.items()}
        rows.append({"preset": preset, "gflop": round(gflop, 2),
                     "floor_ms": {k: round(v, 1) for k, v in floors.items()}, "target_ms": TARGET_MS.get(preset),
                     "gflop_per_op": {k: round(v, 3) for k, v in per_op.items()}})
        print(f"{preset:>8}: {gflop:6.1f} GFLOP -> floor " + ", ".join(f"{k} {v:.1f} ms" for k, v in floors.items()),
              flush=True)
    result = record("roofline", load_before, size=args.size, gemm_side=args.gemm, runs=args.runs,
                    gemm_gflops={k: round(v, 1) for k, v in rates.items()}, rows=rows)
    publish(result, args.json, None if args.no_doc else "roofline", markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
