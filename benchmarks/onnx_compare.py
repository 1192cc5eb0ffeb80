"""Two or more ONNX exports of one network, timed against each other and scored on the real frames.

    python benchmarks/onnx_compare.py --model before=OLD.onnx --model after=NEW.onnx
        [--config src/aispo/checkpoints/aispo-tiny-synth] [--processes 6] [--runs 30]
        [--json benchmarks/results/onnx_compare.json]

For a change of how a network exports (the weights stay): each model runs in turn within every timing round of
`onnx_int8.timings` (256² and 240x320, batch 1, 2 threads), in `--processes` fresh processes one after another,
because on some 2-core hosts one process is fast and the next slow by 20-30 % for the same file (session 32): a
comparison is only fair within one process, so the result keeps each process's medians and the ratio of every
model to the first one there. The real D435 frames are then completed with each (`DepthCompleter(backend=
"onnxruntime")`): object MAE / δ1.05 and the largest depth difference from the first model.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import record  # noqa: E402
from method_runs import named_path  # noqa: E402
from onnx_int8 import real_scores, timings, variant_folders  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.checkpoint import read_checkpoint_config  # noqa: E402


def named_models(specs: list[tuple[str, Path]]) -> dict[str, Path]:
    models = dict(specs)
    for name, path in models.items():
        if not path.is_file():
            raise SystemExit(f"--model {name}={path}: no such .onnx file")
    if len(models) < 2:
        raise SystemExit("give at least two --model NAME=PATH with different names")
    return models


def timed_in_fresh_processes(args: argparse.Namespace, processes: int) -> list[dict]:
    """One `--child` run of this script per process, each timing every model; their parsed results."""
    command = [sys.executable, __file__, "--child", "--config", str(args.config), "--runs", str(args.runs)]
    command += [arg for name, path in args.model for arg in ("--model", f"{name}={path}")]
    runs = []
    for i in range(processes):
        done = subprocess.run(command, check=True, capture_output=True, text=True)
        runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
        first = next(iter(runs[-1]))
        print(f"process {i + 1}/{processes}: " + "  ".join(
            f"{name} {t['256x256']['median_ms']:.1f} ms" for name, t in runs[-1].items()) + f" (256², first {first})")
    return runs


def summary(runs: list[dict]) -> dict[str, dict]:
    """Per model and size: the median over processes of its median, and of its ratio to the first model."""
    first = next(iter(runs[0]))
    out = {}
    for name in runs[0]:
        for size in runs[0][name]:
            medians = [run[name][size]["median_ms"] for run in runs]
            ratios = [run[name][size]["median_ms"] / run[first][size]["median_ms"] for run in runs]
            out.setdefault(name, {})[size] = {"median_ms": round(statistics.median(medians), 2),
                                              f"ratio_to_{first}": round(statistics.median(ratios), 3),
                                              "per_process_ms": medians}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", type=named_path, action="append", required=True,
                        help="NAME=PATH of an .onnx file (repeat)")
    parser.add_argument("--config", type=Path, default=REPO / "src" / "aispo" / "checkpoints" / "aispo-tiny-synth",
                        help="checkpoint folder whose config.json the models run with")
    parser.add_argument("--processes", type=int, default=6)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "onnx_compare.json")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    models = named_models(args.model)
    _, config, _ = read_checkpoint_config(args.config)
    with tempfile.TemporaryDirectory() as tmp:
        folders = variant_folders(models, args.config, Path(tmp))
        if args.child:
            print(json.dumps(timings(folders, args.runs, config.model.input.takes_fill)))
            return 0
        load_before = os.getloadavg()
        runs = timed_in_fresh_processes(args, args.processes)
        scored = real_scores(folders, reference=next(iter(models)))
    timed = summary(runs)
    rows = [{"model": name, "file": str(path), **timed[name], **scored[name]} for name, path in models.items()]
    for row in rows:
        o = row["object"]
        print(f"{row['model']:12s} " + "  ".join(
            f"{s} {row[s]['median_ms']:6.1f} ms (x{row[s][next(k for k in row[s] if k.startswith('ratio'))]:.3f})"
            for s in ("256x256", "240x320")) + f"  real D435 {1000 * o['mae']:.1f} mm / {o['delta_105']:.1f} %")
    result = record("onnx_compare", load_before, config=str(args.config), processes=args.processes, runs=args.runs,
                    rows=rows)
    atomic.write_json(args.json, result, indent=2)
    print(f"-> {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
