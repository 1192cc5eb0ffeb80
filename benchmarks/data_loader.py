"""Throughput of the training data pipeline: frames on disk -> augmented tensors, batched.

    python benchmarks/data_loader.py [--frames 64] [--size 256] [--batch 8] [--workers 2] [--epochs 3]

Writes N frames of the synthetic layout (8-bit PNG RGB, float32 EXR depths and mask, meta.txt, frame.json) at
size x size into a temporary folder, then times the training loader (FrameTensorDataset + ShardSampler:
random crop, resize, flip, colour jitter) over several epochs, for the given worker count and for 0 workers.
The first epoch includes starting the workers; the steady rate is over the later ones. Writes
benchmarks/results/data_loader.json with the machine, date and commit.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader

from aispo import atomic  # noqa: E402
from aispo.data import open_dataset
from aispo.data.intrinsics import centred_intrinsics
from aispo.data.io import write_depth, write_rgb
from aispo.data.loader import FrameTensorDataset, ShardSampler
from aispo.data.transforms import FrameTransform
from aispo.runtime import git_commit, machine_info

RESULTS = Path(__file__).resolve().parent / "results"


def write_frames(root: Path, n: int, size: int) -> None:
    """n frames of a table with two boxes (one glass, one diffuse) in the synthetic layout."""
    rng = np.random.default_rng(0)
    K = centred_intrinsics(0.9 * size, 0.9 * size, (size, size))
    folder = root / "train" / "00000"
    folder.mkdir(parents=True)
    for i in range(n):
        p = f"{i:04d}"
        gt = np.full((size, size), 0.8, np.float32) + rng.normal(0, 0.002, (size, size)).astype(np.float32)
        ids = np.zeros((size, size), np.int32)
        for inst, depth in ((1, 0.6), (2, 0.7)):
            r, c = rng.integers(0, size // 2, 2)
            ids[r:r + size // 4, c:c + size // 4] = inst
            gt[ids == inst] = depth
        raw = np.where(ids == 1, 0.0, gt).astype(np.float32)
        write_rgb(folder / f"{p}_color.png", rng.integers(0, 256, (size, size, 3), dtype=np.uint8))
        write_depth(folder / f"{p}_simDepthImage.exr", raw)
        write_depth(folder / f"{p}_depth_120.exr", gt)
        write_depth(folder / f"{p}_mask.exr", np.where(ids == 0, 1.0, ids / 255.0).astype(np.float32))
        (folder / f"{p}_meta.txt").write_text("1 1 2\n2 4 1\n")
        meta = {"format": "aispo-synth", "version": 1, "K": K.tolist(), "resolution": [size, size],
                "camera_pose": np.eye(4).tolist(), "baseline_m": 0.05, "seed": i, "split": "train",
                "instances": [{"id": 1, "material": "transparent", "category": "cup", "pose": np.eye(4).tolist()},
                              {"id": 2, "material": "diffuse", "category": "box", "pose": np.eye(4).tolist()}]}
        (folder / f"{p}_frame.json").write_text(json.dumps(meta))


def time_loader(dataset, size: int, batch: int, workers: int, epochs: int) -> dict:
    data = FrameTensorDataset(dataset, FrameTransform(size=(size, size), train=True), seed=0)
    per_epoch = []
    for epoch in range(epochs):
        loader = DataLoader(data, batch_size=batch, num_workers=workers,
                            sampler=ShardSampler(len(data), seed=0, epoch=epoch, per_rank=batch))
        start, frames = time.perf_counter(), 0
        for item in loader:
            frames += item["rgb"].shape[0]
        per_epoch.append((frames, time.perf_counter() - start))
    steady = per_epoch[1:] or per_epoch
    return {"workers": workers, "epochs": epochs,
            "first_epoch_frames_per_s": per_epoch[0][0] / per_epoch[0][1],
            "steady_frames_per_s": sum(f for f, _ in steady) / sum(t for _, t in steady),
            "epoch_seconds": [round(t, 3) for _, t in per_epoch]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=64)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--epochs", type=int, default=3)
    parser.add_argument("--out", type=Path, default=RESULTS / "data_loader.json")
    args = parser.parse_args(argv)
    if args.frames < args.batch or args.epochs < 2:
        parser.error("need --frames >= --batch and --epochs >= 2 (the first epoch starts the workers)")
    torch.set_num_threads(1)  # the workers' per-frame work is numpy/OpenCV; keep the main process light
    with tempfile.TemporaryDirectory() as tmp:
        write_frames(Path(tmp), args.frames, args.size)
        dataset = open_dataset(tmp, "synthetic", split="train")
        runs = [time_loader(dataset, args.size, args.batch, w, args.epochs) for w in (args.workers, 0)]
    result = {"benchmark": "data_loader", "format": "synthetic", "frames": args.frames,
              "frame_size": [args.size, args.size], "output_size": [args.size, args.size], "batch": args.batch,
              "transform": "train: random crop (0.7-1.0), resize, flip, colour jitter", "runs": runs,
              "machine": machine_info(), "commit": git_commit(),
              "date": datetime.now(UTC).isoformat(timespec="seconds")}
    atomic.write_json(args.out, result, indent=2)
    for run in runs:
        print(f"{run['workers']} workers: {run['steady_frames_per_s']:.1f} frames/s steady, "
              f"{run['first_epoch_frames_per_s']:.1f} frames/s in the first epoch")
    print(f"-> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
