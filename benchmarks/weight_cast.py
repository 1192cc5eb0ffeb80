"""bf16 inference with the weights cast once against autocast's per-call casts: one process, interleaved runs.

    python benchmarks/weight_cast.py [--runs 30]

`aispo.model.precision.cast_for_bf16` stores the linear and convolution weights in bf16 (as `DepthCompleter`
runs a network on a CPU with AMX); plain autocast casts the float32 weights again on every call. Both run the
same preset with the same weights on `latency.py`'s inputs, alternately, so load on the machine moves both alike. Writes
benchmarks/results/weight_cast.json.
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import sys
import time
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from latency import inputs_for  # noqa: E402

from aispo.config import load_config  # noqa: E402
from aispo.model.precision import cast_for_bf16  # noqa: E402
from aispo.registry import create_model  # noqa: E402

CASES = (("tiny", (240, 320)), ("tiny", (256, 256)), ("paper", (256, 256)))


def interleaved_ms(preset: str, size: tuple[int, int], runs: int) -> dict[str, float]:
    torch.manual_seed(0)
    autocast_only = create_model(preset).eval()
    cast_once = cast_for_bf16(copy.deepcopy(autocast_only))
    named = inputs_for(autocast_only, size, "cpu", load_config(preset).model.input.takes_fill)
    times: dict[str, list[float]] = {"autocast": [], "cast_once": []}
    with torch.inference_mode(), torch.autocast("cpu", dtype=torch.bfloat16):
        for model in (autocast_only, cast_once):
            for _ in range(3):
                model.inference(**named)
        for _ in range(runs):
            for name, model in (("autocast", autocast_only), ("cast_once", cast_once)):
                start = time.perf_counter()
                model.inference(**named)
                times[name].append(time.perf_counter() - start)
    return {name: round(1000 * statistics.median(values), 2) for name, values in times.items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=30, help="runs per variant (the paper preset: a fifth)")
    args = parser.parse_args()
    load_before = os.getloadavg()
    rows = []
    for preset, size in CASES:
        ms = interleaved_ms(preset, size, args.runs if preset != "paper" else max(5, args.runs // 5))
        rows.append({"preset": preset, "size": list(size), **ms})
        print(f"{preset:>6} {size[0]}x{size[1]}: autocast {ms['autocast']:.1f} ms, weights cast once "
              f"{ms['cast_once']:.1f} ms", flush=True)
    publish(record("weight_cast", load_before, rows=rows), REPO / "benchmarks" / "results" / "weight_cast.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
