"""Does torch.compile pay on this CPU, with and without frozen weights? Eager, compiled and compiled-frozen, in one run.

    python benchmarks/compile_modes.py [--presets tiny,paper] [--dtypes fp32,bf16] [--size 256] [--runs 10]

Per preset and dtype, batch 1 at `--size` squared: the eager forward, `torch.compile` as it comes (inductor,
static shapes; `aispo.backends.compiled_inference`, as `aispo complete --compile` runs it) and the same with
inductor's `freezing` (weights folded in as constants, linear and convolution layers packed once for oneDNN),
timed in rotation (one call of each per round), so that a host whose speed changes during the run (this
project's do, by 2x) moves all three alike. Each row gives its first call's time (the compile) and the largest
difference of its depth (or logits) from the eager output. Writes benchmarks/results/compile_modes.json.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from latency import Variant, inputs_for, time_in_rotation, torch_call  # noqa: E402

from aispo.backends import compiled_inference  # noqa: E402
from aispo.config import load_config  # noqa: E402
from aispo.model.precision import cast_for_bf16  # noqa: E402
from aispo.registry import create_model  # noqa: E402

MODES = ("eager", "compile", "compile-frozen")


def forward_for(model, mode: str):
    if mode == "eager":
        return model.inference
    if mode == "compile":
        return compiled_inference(model)
    return torch.compile(model.inference, dynamic=False, options={"freezing": True})


def mode_rows(preset: str, dtype: str, size: int, runs: int, warmup: int) -> list[dict]:
    """Each mode's first call (the compile) in turn, then the modes timed in rotation (`latency.time_in_rotation`):
    a host that changes speed during the run moves all of them alike."""
    torch.manual_seed(0)
    model = create_model(preset).eval()
    if dtype == "bf16":
        cast_for_bf16(model)
    named = inputs_for(model, (size, size), "cpu", load_config(preset).model.input.takes_fill)
    variants, outputs = [], {}
    for mode in MODES:
        torch._dynamo.reset()  # each compiled mode compiles from scratch
        call = torch_call(forward_for(model, mode), named, "cpu", dtype)
        start = time.perf_counter()
        outputs[mode] = call()[0].float()
        first_s = time.perf_counter() - start
        variants.append(Variant({"preset": preset, "dtype": dtype, "mode": mode, "size": [size, size],
                                 "first_call_s": round(first_s, 1)}, call))
    rows = time_in_rotation(variants, runs, warmup)
    for row in rows:
        row["max_abs_diff"] = float((outputs[row["mode"]] - outputs["eager"]).abs().max())
        print(f"{preset:>10} {dtype} {row['mode']:>14}: {row['median_ms']:8.1f} ms (first call "
              f"{row['first_call_s']:.1f} s, max |diff| from eager {row['max_abs_diff']:.2e})", flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--presets", default="tiny,paper")
    parser.add_argument("--dtypes", default="fp32,bf16")
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--warmup", type=int, default=2)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "compile_modes.json")
    args = parser.parse_args(argv)
    if args.runs < 10:
        parser.error("--runs must be >= 10 (the median of fewer runs is noise)")
    dtypes = args.dtypes.split(",")
    if not set(dtypes) <= {"fp32", "bf16"}:
        parser.error(f"--dtypes {args.dtypes}: expected fp32 and/or bf16")
    load_before = os.getloadavg()
    rows = [row for preset in args.presets.split(",") for dtype in dtypes
            for row in mode_rows(preset, dtype, args.size, args.runs, args.warmup)]
    import importlib.metadata as md

    publish(record("compile_modes", load_before, runs=args.runs, rows=rows, versions={"torch": md.version("torch")}),
            args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
