"""End-to-end frames per second of `aispo complete` on a folder of 640x480 RealSense-style frames.

    python benchmarks/batch_fps.py [--frames 40] [--checkpoint DIR] [--onnx DIR]

Writes N copies of the real Kinect v1 glasses frame (640x480: 8-bit colour PNG, 16-bit millimetre depth PNG,
as a RealSense recorder writes them) into a temporary folder, then times `aispo complete --rgb DIR --depth DIR`
from a fresh process to the last output set, with and without previews, for each backend. The steady rate
is (N - N/4 frames) / (time(N) - time(N/4)): start-up and the first frames cancel out. Records the load
average, machine and commit; writes benchmarks/results/batch_fps.json and the `batch-fps` section of
docs/status.md.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from frames import KINECT_GLASSES  # noqa: E402

from aispo.data import open_dataset  # noqa: E402

RESULTS = REPO / "benchmarks" / "results"


def write_frames(folder: Path, n: int) -> tuple[Path, Path]:
    frame = open_dataset(KINECT_GLASSES, format="transparent_objects")[0]
    colour, depth = folder / "color", folder / "depth"
    colour.mkdir(parents=True)
    depth.mkdir(parents=True)
    bgr = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR)
    mm = np.round(frame.raw_depth * 1000).astype(np.uint16)
    for i in range(n):
        cv2.imwrite(str(colour / f"{i:05d}.png"), bgr)
        cv2.imwrite(str(depth / f"{i:05d}.png"), mm)
    return colour, depth


def seconds(colour: Path, depth: Path, out: Path, checkpoint: Path | None, backend: str, preview: bool) -> float:
    command = [sys.executable, "-m", "aispo.cli", "complete", "--rgb", str(colour), "--depth", str(depth),
               "--backend", backend, "--segmenter", "none", "--out", str(out)]
    command += [] if preview else ["--no-preview"]
    command += ["--checkpoint", str(checkpoint)] if checkpoint is not None else []
    env = {**os.environ, "TQDM_DISABLE": "1"}
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - start


def measure(n: int, checkpoint: Path | None, backend: str, preview: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        few = max(2, n // 4)
        short, full = write_frames(tmp / "short", few), write_frames(tmp / "full", n)
        t_few = seconds(*short, tmp / "out_short", checkpoint, backend, preview)
        t_all = seconds(*full, tmp / "out_full", checkpoint, backend, preview)
    steady = (n - few) / max(t_all - t_few, 1e-6)
    row = {"backend": backend, "preview": preview, "frames": n, "total_s": round(t_all, 2),
           "end_to_end_fps": round(n / t_all, 2), "steady_fps": round(steady, 2)}
    print(f"{backend:>11} preview={preview!s:5}: {n} frames in {t_all:.1f} s ({row['end_to_end_fps']:.2f} fps "
          f"end to end, {steady:.2f} fps steady)", flush=True)
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--checkpoint", type=Path, default=None, help="default: the bundled model")
    parser.add_argument("--onnx", type=Path, default=None, help="an `aispo export` folder for the ORT rows")
    parser.add_argument("--json", type=Path, default=RESULTS / "batch_fps.json")
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    rows = [measure(args.frames, args.checkpoint, "torch", preview) for preview in (False, True)]
    if args.onnx is not None:
        rows += [measure(args.frames, args.onnx, "onnxruntime", preview) for preview in (False, True)]
    result = record("batch_fps", load_before, frame="Kinect v1 glasses 640x480, PNG colour + 16-bit mm depth",
                    rows=rows)
    lines = [f"`aispo complete` on a folder of {args.frames} 640x480 frames (`python benchmarks/batch_fps.py`, "
             f"load average {load_before[0]:.2f} before, commit {result['commit'][:7]}, {result['date'][:10]}):",
             "", "| backend | preview.png | end to end fps | steady fps |", "|---|---|---:|---:|"]
    lines += [f"| {r['backend']} | {'yes' if r['preview'] else 'no'} | {r['end_to_end_fps']:.2f} | "
              f"{r['steady_fps']:.2f} |" for r in rows]
    publish(result, args.json, None if args.no_doc else "batch-fps", "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
