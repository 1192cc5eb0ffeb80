"""Swin window attention on timm's explicit softmax path against PyTorch's fused kernel: one process, interleaved.

    python benchmarks/window_attention.py [--runs 20] [--json benchmarks/results/window_attention.json]

`aispo.model.encoders.set_fused_window_attention` switches the raw-depth encoder's window attention between the
two paths (`DepthEncoder` keeps timm's default, the explicit path, unless TIMM_FUSED_ATTN=2 is set: session 35's
run of this script found the fused kernel no faster on a 2-core Zen 5). Each case runs one model with the same
weights on `latency.py`'s inputs, the two paths alternately (so load on the machine moves both alike), in float32
and in bf16 as `DepthCompleter` runs it (weights cast once, autocast around), and keeps the medians and the largest
depth difference between the paths.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from latency import inputs_for  # noqa: E402

from aispo.config import load_config  # noqa: E402
from aispo.model.encoders import set_fused_window_attention  # noqa: E402
from aispo.model.precision import cast_for_bf16  # noqa: E402
from aispo.registry import create_model  # noqa: E402

CASES = (("tiny", (240, 320)), ("tiny", (256, 256)), ("paper", (256, 256)))


def interleaved(model, named: dict, bf16: bool, runs: int) -> dict[str, float]:
    """Median ms of each path and the largest depth difference (mm) between them."""
    times: dict[str, list[float]] = {"explicit": [], "fused": []}
    depth = {}
    with torch.inference_mode(), torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        for _ in range(runs + 2):  # two warm-up rounds
            for name in times:
                set_fused_window_attention(model, name == "fused")
                start = time.perf_counter()
                depth[name] = model.inference(**named)[0].float()
                times[name].append(time.perf_counter() - start)
    diff = float((depth["fused"] - depth["explicit"]).abs().max())
    return {**{f"{name}_ms": round(1000 * statistics.median(t[2:]), 2) for name, t in times.items()},
            "max_abs_diff_mm": round(1000 * diff, 4)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=20, help="runs per path (the paper preset: a quarter)")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "window_attention.json")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    rows = []
    for preset, size in CASES:
        torch.manual_seed(0)
        model = create_model(preset).eval()
        named = inputs_for(model, size, "cpu", load_config(preset).model.input.takes_fill)
        runs = args.runs if preset != "paper" else max(4, args.runs // 4)
        for dtype in ("fp32", "bf16"):
            if dtype == "bf16":
                cast_for_bf16(model)
            row = {"preset": preset, "size": list(size), "dtype": dtype, "runs": runs,
                   **interleaved(model, named, dtype == "bf16", runs)}
            rows.append(row)
            print(f"{preset:>6} {size[0]}x{size[1]} {dtype}: explicit {row['explicit_ms']:.1f} ms, fused "
                  f"{row['fused_ms']:.1f} ms, depth differs by {row['max_abs_diff_mm']:.4f} mm at most", flush=True)
    publish(record("window_attention", load_before, rows=rows), args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
