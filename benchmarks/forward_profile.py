"""Where one preset's forward spends its time: PyTorch's profiler per operator, and attention's two CPU kernels.

    python benchmarks/forward_profile.py [--preset tiny] [--dtype bf16] [--size 256] [--forwards 10]

Profiles `--forwards` batch-1 forwards (after five unprofiled ones) as `benchmarks/latency.py` runs them (bf16:
weights stored once in bf16, autocast around) and keeps each operator's share of the self CPU time, its calls
per forward, and the largest operator-and-shape rows. Then times `scaled_dot_product_attention` on every
attention shape the forward used, PyTorch's flash kernel for CPU against its math path, to say whether the
kernel choice costs. Shares, not absolute times, are what to read on a shared machine.
Writes benchmarks/results/forward_profile.json (machine, load average, commit).
"""

from __future__ import annotations

import argparse
import os
import sys
from functools import partial
from pathlib import Path

import torch
import torch.nn.functional as F
from torch.nn.attention import SDPBackend, sdpa_kernel
from torch.profiler import ProfilerActivity, profile

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from latency import inputs_for, median_ms  # noqa: E402

from aispo.config import load_config  # noqa: E402
from aispo.model.precision import cast_for_bf16  # noqa: E402
from aispo.registry import create_model  # noqa: E402

RESULTS = REPO / "benchmarks" / "results"
ATTENTION = "aten::_scaled_dot_product_flash_attention_for_cpu"


def profiled(preset: str, dtype: str, size: int, forwards: int):
    torch.manual_seed(0)
    model = create_model(preset).eval()
    if dtype == "bf16":
        cast_for_bf16(model)
    named = inputs_for(model, (size, size), "cpu", load_config(preset).model.input.takes_fill)
    with torch.inference_mode(), torch.autocast("cpu", dtype=torch.bfloat16, enabled=dtype == "bf16"):
        for _ in range(5):
            model.inference(**named)
        with profile(activities=[ProfilerActivity.CPU], record_shapes=True) as prof:
            for _ in range(forwards):
                model.inference(**named)
    return prof


def operator_rows(prof, forwards: int, by_shape: bool, top: int) -> list[dict]:
    events = prof.key_averages(group_by_input_shape=by_shape)
    total = sum(e.self_cpu_time_total for e in events)
    rows = sorted(events, key=lambda e: -e.self_cpu_time_total)[:top]
    return [{"op": e.key, **({"shapes": str(e.input_shapes)} if by_shape else {}),
             "share": round(e.self_cpu_time_total / total, 4), "calls_per_forward": e.count / forwards,
             "ms_per_forward": round(e.self_cpu_time_total / 1000 / forwards, 3)} for e in rows]


def attention_shapes(prof) -> list[tuple[int, ...]]:
    shapes = {tuple(e.input_shapes[0]) for e in prof.key_averages(group_by_input_shape=True) if e.key == ATTENTION}
    return sorted(shapes)


def attention_kernels(shapes: list[tuple[int, ...]], dtype: str, runs: int) -> list[dict]:
    """Median µs of one attention call per shape (q = k = v), flash kernel against the math path."""
    torch_dtype = torch.bfloat16 if dtype == "bf16" else torch.float32
    g = torch.Generator().manual_seed(0)
    rows = []
    for shape in shapes:
        q, k, v = (torch.randn(*shape, generator=g).to(torch_dtype) for _ in range(3))
        row = {"shape": list(shape)}
        for name, backend in (("flash_us", SDPBackend.FLASH_ATTENTION), ("math_us", SDPBackend.MATH)):
            with sdpa_kernel(backend), torch.inference_mode():
                median, _ = median_ms(partial(F.scaled_dot_product_attention, q, k, v), runs, 10, lambda: None)
            row[name] = round(1000 * median, 1)
        rows.append(row)
        print(f"attention {shape}: flash {row['flash_us']:.0f} µs, math {row['math_us']:.0f} µs", flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--preset", default="tiny")
    parser.add_argument("--dtype", default="bf16", choices=["fp32", "bf16"])
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--forwards", type=int, default=10)
    parser.add_argument("--json", type=Path, default=RESULTS / "forward_profile.json")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    prof = profiled(args.preset, args.dtype, args.size, args.forwards)
    operators = operator_rows(prof, args.forwards, by_shape=False, top=20)
    for row in operators:
        print(f"{row['share']:6.1%} {row['calls_per_forward']:6.1f}/forward  {row['op']}", flush=True)
    result = record("forward_profile", load_before, preset=args.preset, dtype=args.dtype, size=args.size,
                    forwards=args.forwards, operators=operators,
                    operator_shapes=operator_rows(prof, args.forwards, by_shape=True, top=15),
                    attention=attention_kernels(attention_shapes(prof), args.dtype, runs=50))
    publish(result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
