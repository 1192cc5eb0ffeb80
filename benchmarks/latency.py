"""Batch-1 forward latency of the AISPO network at its resolution, with parameter counts and GMACs.

    python benchmarks/latency.py --preset tiny|paper [--device cpu|cuda] [--dtype fp32|bf16] [--runs 20]

Writes benchmarks/results/latency_<preset>_<device>_<dtype>.json with the machine, torch version and commit.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

# timm's Swin uses PyTorch's fused attention (SDPA) only when asked.
os.environ.setdefault("TIMM_FUSED_ATTN", "2")

import torch  # noqa: E402
from torch.utils.flop_counter import FlopCounterMode  # noqa: E402

import aispo  # noqa: E402
from aispo import atomic  # noqa: E402
from aispo.runtime import git_commit, machine_info  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"


def inputs(size: tuple[int, int], device: str):
    h, w = size
    g = torch.Generator().manual_seed(0)
    rgb = torch.rand(1, 3, h, w, generator=g)
    raw = 0.4 + 0.6 * torch.rand(1, 1, h, w, generator=g)
    mask = torch.zeros(1, 1, h, w)
    mask[..., h // 3: h // 2, w // 3: w // 2] = 1
    return rgb.to(device), raw.to(device), mask.to(device)


def count_gmacs(model, args) -> float:
    with torch.no_grad(), FlopCounterMode(display=False) as counter:
        model(*args)
    return counter.get_total_flops() / 2e9  # FLOPs count a multiply-add as two


def time_forward(model, args, device: str, dtype: str, runs: int, warmup: int) -> list[float]:
    autocast = torch.autocast(device_type=device, dtype=torch.bfloat16, enabled=dtype == "bf16")
    times = []
    with torch.inference_mode(), autocast:
        for i in range(warmup + runs):
            if device == "cuda":
                torch.cuda.synchronize()
            start = time.perf_counter()
            model(*args)
            if device == "cuda":
                torch.cuda.synchronize()
            if i >= warmup:
                times.append(time.perf_counter() - start)
    return times


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--preset", default="tiny")
    parser.add_argument("--device", default="cpu", choices=["cpu", "cuda"])
    parser.add_argument("--dtype", default="bf16", choices=["fp32", "bf16"])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.runs < 10:
        parser.error("--runs must be >= 10 (the median of fewer runs is noise)")
    if args.device == "cuda" and not torch.cuda.is_available():
        parser.error("--device cuda: no CUDA device is available here")

    torch.manual_seed(0)
    model = aispo.create_model(args.preset).eval().to(args.device)
    cfg = model.cfg
    x = inputs(cfg.input.size, args.device)
    gmacs = count_gmacs(model, x)
    times = time_forward(model, x, args.device, args.dtype, args.runs, args.warmup)
    result = {
        "benchmark": "latency",
        "preset": args.preset,
        "device": args.device,
        "dtype": args.dtype,
        "resolution": list(cfg.input.size),
        "batch": 1,
        "runs": args.runs,
        "median_ms": 1000 * statistics.median(times),
        "min_ms": 1000 * min(times),
        "max_ms": 1000 * max(times),
        "gmacs": gmacs,
        "parameters": model.count_parameters(),
        "machine": machine_info(),
        "commit": git_commit(),
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    out = args.out or RESULTS / f"latency_{args.preset}_{args.device}_{args.dtype}.json"
    atomic.write_json(out, result, indent=2)
    print(f"{args.preset} {args.device} {args.dtype}: median {result['median_ms']:.1f} ms "
          f"over {args.runs} runs, {gmacs:.1f} GMAC, {result['parameters']['total'] / 1e6:.1f} M params -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
