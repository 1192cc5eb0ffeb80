"""Time to first depth: `aispo complete` on one 1280x720 RealSense D435 frame, start to finish, and its peak memory.

    python benchmarks/startup.py [--runs 5] [--checkpoint DIR] [--onnx DIR] [--complete-args=--no-support-plane]

Each run is a fresh process (`python -m aispo.cli complete ...`: imports, model load, reading the frame,
completion, writing the whole output set), timed from outside; peak memory is the child's maximum resident
set size. The children run as an installed package does: Python caches bytecode (PYTHONDONTWRITEBYTECODE, set
on some build machines, is removed for them) and AISPO its ONNX Runtime graphs, in a fresh AISPO_CACHE_DIR per
row; the row's first run, with that cache empty, is reported as `first_s` (the file cache warm), the median
over the next `--runs`. Rows: `--backend auto` (the default: ONNX Runtime for a checkpoint with a
model.onnx) and `--backend torch`, each with and without preview.png. With --onnx, the same for `--backend
onnxruntime` on that export.
Records the load average, machine and commit; writes benchmarks/results/startup.json and the `startup` section
of docs/status.md.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))


from frames import REAL_D435  # noqa: E402

RESULTS = REPO / "benchmarks" / "results"


def one_run(checkpoint: Path | None, backend: str, preview: bool = True,
            extra: tuple[str, ...] = (), env: dict | None = None) -> tuple[float, float]:
    """(seconds, peak MB) of one `aispo complete` process."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "aispo.cli", "complete",
                   "--rgb", str(REAL_D435 / "000000080-transparent-rgb-img.jpg"),
                   "--depth", str(REAL_D435 / "000000080-transparent-depth-img.exr"),
                   "--mask", str(REAL_D435 / "000000080-mask.png"),
                   "--intrinsics", str(REAL_D435 / "camera_intrinsics.yaml"),
                   "--backend", backend, "--out", str(Path(out) / "set"), *extra]
        command += [] if preview else ["--no-preview"]
        if checkpoint is not None:
            command += ["--checkpoint", str(checkpoint)]
        start = time.perf_counter()
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
        _, _, usage = os.wait4(process.pid, 0)
        seconds = time.perf_counter() - start
        if process.stderr.read().strip() and not (Path(out) / "set" / "depth.png").is_file():
            raise RuntimeError(f"aispo complete failed: {' '.join(command)}")
        return seconds, usage.ru_maxrss / 1024  # kB on Linux


def measure(checkpoint: Path | None, backend: str, runs: int, preview: bool = True,
            extra: tuple[str, ...] = ()) -> dict:
    installed = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as warm_up, tempfile.TemporaryDirectory() as cache:
        # the first run reads the libraries from disk and writes the bytecode; its AISPO cache is thrown away
        one_run(checkpoint, backend, preview, extra, installed | {"AISPO_CACHE_DIR": warm_up})
        env = installed | {"AISPO_CACHE_DIR": cache}
        first, _ = one_run(checkpoint, backend, preview, extra, env)
        results = [one_run(checkpoint, backend, preview, extra, env) for _ in range(runs)]
    seconds = [s for s, _ in results]
    row = {"backend": backend, "checkpoint": str(checkpoint or "bundled"), "runs": runs, "preview": preview,
           "first_s": round(first, 3), "median_s": round(statistics.median(seconds), 3),
           "min_s": round(min(seconds), 3),
           "peak_mb": round(max(m for _, m in results), 1), "complete_args": list(extra)}
    print(f"{backend} (preview {preview}): first {first:.2f} s, median {row['median_s']:.2f} s, "
          f"peak {row['peak_mb']:.0f} MB over {runs} runs", flush=True)
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--checkpoint", type=Path, default=None, help="default: the bundled model")
    parser.add_argument("--onnx", type=Path, default=None, help="an `aispo export` folder to time as well")
    parser.add_argument("--json", type=Path, default=RESULTS / "startup.json")
    parser.add_argument("--no-doc", action="store_true")
    parser.add_argument("--complete-args", default="", help="more options for every `aispo complete` run")
    args = parser.parse_args(argv)
    extra = tuple(args.complete_args.split())
    load_before = os.getloadavg()
    # "auto" is what a user gets (ONNX Runtime when the checkpoint has a model.onnx, as the bundled one does);
    # preview.png is the slowest output; without it the run ends right after the depth and cloud are written.
    rows = [measure(args.checkpoint, backend, args.runs, preview, extra) for backend in ("auto", "torch")
            for preview in (True, False)]
    if args.onnx is not None:
        rows += [measure(args.onnx, "onnxruntime", args.runs, preview, extra) for preview in (True, False)]
    # Imported only now: it imports PyTorch (machine facts), and a child forked from a process that holds PyTorch
    # reports that process's resident set as its own peak (Linux keeps ru_maxrss across fork and exec).
    from doc_sections import publish, record

    result = record("startup", load_before, frame="ClearGrasp D435 000000080, 1280x720", rows=rows)
    lines = [f"`aispo complete` on a 1280x720 D435 frame, fresh process each run, "
             f"`python benchmarks/startup.py` on {result['machine'].get('cpu', 'this machine')} (load average "
             f"{load_before[0]:.2f} before, commit {result['commit']}, {result['date'][:10]}"
             + (f"; every run with `{' '.join(extra)}`" if extra else "") + "):", "",
             "| backend | checkpoint | preview.png | first run s (empty cache) | median s | peak MB |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {r['backend']} | {Path(r['checkpoint']).name} | {'yes' if r.get('preview', True) else 'no'} | "
              f"{r['first_s']:.2f} | {r['median_s']:.2f} | {r['peak_mb']:.0f} |" for r in rows]
    publish(result, args.json, None if args.no_doc else "startup", "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
