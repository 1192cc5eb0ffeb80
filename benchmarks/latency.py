"""Batch-1 forward latency of every network preset, per backend and dtype, in one run: one table.

    python benchmarks/latency.py [--presets tiny,segmenter,baseline-unet,paper] [--backends torch,onnxruntime]
                                 [--size 256] [--runs 20] [--device cpu|cuda] [--compile tiny] [--dtypes fp32]

Each row: preset x backend x dtype at `--size` squared (the size the issue's targets name) and, for the
torch backend, at the preset's own training size. Weights are the presets' initial ones (latency does not
depend on their values). ONNX Runtime rows export the preset first (`aispo.export`, float32, CPU provider);
the paper preset is skipped there unless named in --onnx-presets (its export takes minutes and ~1.3 GB).
`--compile` adds a row per dtype through `torch.compile` (`aispo.backends.compiled_inference`, as `aispo complete
--compile` runs it) for the presets it names, at `--size`, with the first call's compile time.
A preset's rows of one backend are timed in rotation, one call of each per round after each was built, exported
or compiled: these 2-core hosts change speed by up to 2x within minutes, which rows timed one block after
another mistook for differences between them (session 38). Records the machine, the load average before and after,
torch/onnxruntime versions and the commit, and writes benchmarks/results/latency.json and the `latency` section
of docs/status.md.
"""

from __future__ import annotations

import argparse
import copy
import inspect
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402

from aispo.backends import compiled_inference  # noqa: E402
from aispo.checkpoint import save_model  # noqa: E402
from aispo.config import load_config  # noqa: E402
from aispo.model.precision import cast_for_bf16  # noqa: E402
from aispo.registry import create_model  # noqa: E402

RESULTS = REPO / "benchmarks" / "results"


def inputs(size: tuple[int, int], device: str, with_fill: bool) -> dict[str, torch.Tensor]:
    """The named inputs of a network (`inference` takes the ones it reads)."""
    h, w = size
    g = torch.Generator().manual_seed(0)
    rgb = torch.rand(1, 3, h, w, generator=g)
    raw = 0.4 + 0.6 * torch.rand(1, 1, h, w, generator=g)
    mask = torch.zeros(1, 1, h, w)
    mask[..., h // 3: h // 2, w // 3: w // 2] = 1
    named = {"rgb": rgb, "raw_depth": raw, "mask": mask} | ({"fill": raw.clone()} if with_fill else {})
    return {name: t.to(device) for name, t in named.items()}


def inputs_for(model, size: tuple[int, int], device: str, with_fill: bool) -> dict[str, torch.Tensor]:
    """`inputs`, only those `model.inference` reads."""
    takes = inspect.signature(model.inference).parameters
    return {name: t for name, t in inputs(size, device, with_fill).items() if name in takes}


def median_ms(call, runs: int, warmup: int, sync) -> tuple[float, float]:
    """Median and best of `runs` timed calls after `warmup` (one call at a time: for the probes that time one
    thing; the table itself times its rows in rotation, `time_in_rotation`)."""
    times = []
    for i in range(warmup + runs):
        sync()
        start = time.perf_counter()
        call()
        sync()
        if i >= warmup:
            times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times), 1000 * min(times)


@dataclass
class Variant:
    """One row of the table: what it is (preset, backend, dtype, size, any compile or export time) and a call
    that runs one forward, ready (compiled or exported) before the timing starts."""

    row: dict
    call: Callable[[], object]


def torch_call(forward, named: dict[str, torch.Tensor], device: str, dtype: str) -> Callable[[], object]:
    sync = torch.cuda.synchronize if device == "cuda" else (lambda: None)

    def call():
        with torch.inference_mode(), torch.autocast(device_type=device, dtype=torch.bfloat16,
                                                    enabled=dtype == "bf16"):
            out = forward(**named)
        sync()
        return out

    return call


def torch_variants(preset: str, sizes: list[tuple[int, int]], device: str, compile_: bool = False,
                   dtypes: tuple[str, ...] = ("fp32", "bf16")) -> list[Variant]:
    torch.manual_seed(0)
    base = create_model(preset).eval().to(device)
    with_fill = load_config(preset).model.input.takes_fill
    variants = []
    for dtype in dtypes:
        # as DepthCompleter runs it: bf16 weights stored once (a copy, cast in place), autocast around
        model = cast_for_bf16(copy.deepcopy(base)) if dtype == "bf16" else base
        row = {"preset": preset, "backend": "torch", "device": device, "dtype": dtype}
        variants += [Variant(row | {"size": list(size)},
                             torch_call(model.inference, inputs_for(model, size, device, with_fill), device, dtype))
                     for size in sizes]
        if compile_:
            # At --size only: each size compiles anew, a minute or more. The first call is the compile.
            call = torch_call(compiled_inference(model), inputs_for(model, sizes[0], device, with_fill), device, dtype)
            start = time.perf_counter()
            call()
            compile_s = time.perf_counter() - start
            print(f"{preset:>14} torch       {dtype}+compile: compiled in {compile_s:.0f} s", flush=True)
            variants.append(Variant(row | {"dtype": f"{dtype}+compile", "size": list(sizes[0]),
                                           "compile_s": round(compile_s, 1)}, call))
    return variants


def onnx_variant(preset: str, size: tuple[int, int]) -> Variant:
    from aispo.backends import ONNX_NAME, OnnxNetwork
    from aispo.export import export_onnx

    config = load_config(preset)
    torch.manual_seed(0)
    with tempfile.TemporaryDirectory() as tmp:
        kind = "segmenter" if config.model.arch == "segmenter" else "aispo"
        checkpoint = save_model(Path(tmp) / "ckpt", create_model(config.model), config, kind=kind)
        start = time.perf_counter()
        export_onnx(checkpoint, Path(tmp) / "onnx")
        export_s = time.perf_counter() - start
        network = OnnxNetwork(Path(tmp) / "onnx" / ONNX_NAME)  # the session holds the graph once built
    print(f"{preset:>14} onnxruntime fp32: exported in {export_s:.0f} s", flush=True)
    arrays = {name: t.numpy() for name, t in inputs(size, "cpu", config.model.input.takes_fill).items()}
    return Variant({"preset": preset, "backend": "onnxruntime", "device": "cpu", "dtype": "fp32", "size": list(size),
                    "export_s": round(export_s, 1)}, partial(network, arrays))


def time_in_rotation(variants: list[Variant], runs: int, warmup: int) -> list[dict]:
    """Each variant's latency, one call of each per round: these hosts change speed by up to 2x within minutes
    (session 38), and a variant timed in a block of its own measured the host as much as itself. One backend's
    variants only: ONNX Runtime's threads spin on after a run, and with both backends in one rotation the PyTorch
    call after it was slowed by them (session 38)."""
    if not variants:
        return []
    times: list[list[float]] = [[] for _ in variants]
    for i in range(warmup + runs):
        for variant, samples in zip(variants, times):
            start = time.perf_counter()
            variant.call()
            if i >= warmup:
                samples.append(1000 * (time.perf_counter() - start))
    return [variant.row | {"median_ms": round(statistics.median(samples), 2), "min_ms": round(min(samples), 2)}
            for variant, samples in zip(variants, times)]


def markdown(result: dict) -> str:
    lines = [f"Batch 1, median of {result['runs']} runs, `python benchmarks/latency.py` on "
             f"{result['machine'].get('cpu', 'this machine')} ({result['machine'].get('cores', '?')} cores), "
             f"load average {result['load_before'][0]:.2f} before / {result['load_after'][0]:.2f} after, "
             f"commit {result['commit'][:7]}, {result['date'][:10]}:", "",
             "| preset | backend | dtype | input | median ms |", "|---|---|---|---|---|"]
    for row in result["rows"]:
        lines.append(f"| {row['preset']} | {row['backend']} | {row['dtype']} | {row['size'][0]}x{row['size'][1]} "
                     f"| {row['median_ms']:.1f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--presets", default="tiny,segmenter,baseline-unet,paper")
    parser.add_argument("--backends", default="torch,onnxruntime")
    parser.add_argument("--onnx-presets", default="tiny,segmenter,baseline-unet")
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--device", default="cpu", choices=["cpu", "cuda"])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--dtypes", default="fp32,bf16",
                        help="torch rows' dtypes (a CPU without amx_bf16 or avx512_bf16 emulates bf16 ~10x slower: "
                             "fp32 there)")
    parser.add_argument("--compile", default="", metavar="PRESETS",
                        help="also time these presets through torch.compile in each dtype "
                             "(comma-separated; the compile time is reported)")
    parser.add_argument("--json", type=Path, default=RESULTS / "latency.json")
    parser.add_argument("--no-doc", action="store_true", help="do not update docs/status.md")
    args = parser.parse_args(argv)
    if args.runs < 10:
        parser.error("--runs must be >= 10 (the median of fewer runs is noise)")
    if args.device == "cuda" and not torch.cuda.is_available():
        parser.error("--device cuda: no CUDA device is available here")
    presets, backends = args.presets.split(","), args.backends.split(",")
    dtypes = tuple(args.dtypes.split(","))
    if not set(dtypes) <= {"fp32", "bf16"}:
        parser.error(f"--dtypes {args.dtypes}: expected fp32 and/or bf16")
    load_before = os.getloadavg()
    rows = []
    for preset in presets:
        own = tuple(load_config(preset).model.input.size)
        sizes = [(args.size, args.size)] + ([own] if own != (args.size, args.size) else [])
        variants = []
        if "torch" in backends:
            variants += torch_variants(preset, sizes, args.device, compile_=preset in args.compile.split(","),
                                       dtypes=dtypes)
        if "onnxruntime" in backends and preset in args.onnx_presets.split(","):
            variants.append(onnx_variant(preset, (args.size, args.size)))
        for backend in backends:  # one backend's rows in rotation, then the next's (`time_in_rotation`)
            timed = time_in_rotation([v for v in variants if v.row["backend"] == backend], args.runs, args.warmup)
            for row in timed:
                print(f"{row['preset']:>14} {row['backend']:<11} {row['dtype']} {row['size'][0]}x{row['size'][1]}: "
                      f"{row['median_ms']:7.1f} ms", flush=True)
            rows += timed
        del variants  # the paper preset's copies (~2 GB) go before the next preset's
    import importlib.metadata as md

    versions = {name: md.version(name) for name in ("torch", "timm", "onnxruntime")
                if name == "torch" or "onnxruntime" in backends}
    result = record("latency", load_before, runs=args.runs, rows=rows, versions=versions)
    publish(result, args.json, None if args.no_doc else "latency", markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
