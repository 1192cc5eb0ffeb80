"""Where on a real object the depth goes wrong: each object of the ClearGrasp D435 frames cut into horizontal
bands (top of the object to bottom), with the ground truth, the models' and inpainting's depth and how much
raw depth the sensor returned in each band.

    python benchmarks/real_error_bands.py [--model v6=checkpoints/aispo-tiny-synth --model v7=runs/v7-aispo/model]

Objects are the connected parts of the frame's mask (at least 500 pixels with ground truth). Writes
benchmarks/results/real_error_bands.json and prints one table per object.
"""

from __future__ import annotations

import argparse
from datetime import UTC, datetime
from pathlib import Path

import cv2
import numpy as np

from aispo import atomic
from aispo.data import open_dataset
from aispo.methods import get_method
from aispo.runtime import git_commit, machine_info

REPO = Path(__file__).resolve().parents[1]
FRAMES = REPO / "tests" / "testdata" / "cleargrasp-real-d435"
MIN_PIXELS = 500


def _named_path(text: str) -> tuple[str, Path]:
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"expected NAME=PATH such as v6=checkpoints/aispo-tiny-synth, got {text!r}")
    return name, Path(path)


def object_bands(gt: np.ndarray, mask: np.ndarray, bands: int) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """Per object (connected part of `mask` with enough ground truth): its pixels and `bands` row bands of them
    with equal pixel counts, top first."""
    count, labels = cv2.connectedComponents(mask.astype(np.uint8))
    objects = []
    for label in range(1, count):
        pixels = (labels == label) & (gt > 0)
        if pixels.sum() < MIN_PIXELS:
            continue
        rows = np.nonzero(pixels)[0]
        edges = np.quantile(rows, np.linspace(0.0, 1.0, bands + 1))
        row_of = np.arange(gt.shape[0])[:, None]
        parts = [pixels & (row_of >= lo) & ((row_of < hi) if k < bands - 1 else (row_of <= hi))
                 for k, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True))]
        objects.append((pixels, parts))
    return objects


def band_row(part: np.ndarray, gt: np.ndarray, raw: np.ndarray, depths: dict[str, np.ndarray]) -> dict:
    rows = np.nonzero(part)[0]
    row = {"rows": [int(rows.min()), int(rows.max())], "pixels": int(part.sum()),
           "raw_present": round(float((raw[part] > 0).mean()), 3), "gt_median_m": round(float(np.median(gt[part])), 3)}
    for name, depth in depths.items():
        error = depth[part] - gt[part]
        row[name] = {"median_m": round(float(np.median(depth[part])), 3),
                     "mae_mm": round(float(np.abs(error).mean() * 1000), 1),
                     "signed_mm": round(float(error.mean() * 1000), 1)}
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", type=_named_path, action="append",
                        help="NAME=PATH of an AISPO checkpoint or run model (repeatable; default the bundled one)")
    parser.add_argument("--bands", type=int, default=8)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "real_error_bands.json")
    args = parser.parse_args(argv)
    models = args.model or [("bundled", REPO / "checkpoints" / "aispo-tiny-synth")]
    methods = {"inpainting": get_method("inpaint")} | {name: get_method("aispo", path) for name, path in models}

    frames = open_dataset(FRAMES, format="cleargrasp", kind="real")
    result = {"benchmark": "real_error_bands", "models": {n: str(p) for n, p in models}, "bands": args.bands,
              "frames": {}, "machine": machine_info(), "commit": git_commit(),
              "date": datetime.now(UTC).isoformat(timespec="seconds")}
    for index in range(len(frames)):
        frame, name = frames[index], frames.entries[index].id
        depths = {label: method(frame) for label, method in methods.items()}
        objects = []
        for number, (pixels, parts) in enumerate(object_bands(frame.gt_depth, frame.mask, args.bands), start=1):
            rows = [band_row(part, frame.gt_depth, frame.raw_depth, depths) for part in parts]
            objects.append({"object": number, "pixels": int(pixels.sum()), "bands": rows})
            print(f"\n{name} object {number} ({int(pixels.sum())} px): band rows, raw present, GT m, "
                  + ", ".join(f"{label} m / MAE mm" for label in depths))
            for row in rows:
                cells = "  ".join(f"{row[label]['median_m']:.3f} / {row[label]['mae_mm']:5.0f}" for label in depths)
                print(f"  {row['rows'][0]:4d}-{row['rows'][1]:4d}  {row['raw_present']:.2f}  {row['gt_median_m']:.3f}"
                      f"  {cells}")
        result["frames"][name] = objects
    atomic.write_json(args.json, result)
    print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
