"""How bright glass looks against what lies around it: the real D435 frames against the engine's.

    python benchmarks/glass_brightness.py --data synthetic:data/plain [--data synthetic:data/plainclear ...]
        [--split train] [--frames 60] [--json benchmarks/results/glass_brightness.json]

Per object region (the real frames' masks; each synthetic frame's transparent instances together, 400 pixels or
more): the mean CIELAB L* inside (eroded by a pixel) minus the mean in a ring around it (about 4 % of the width),
and the distance between the two mean colours in a*b*. A segmenter learns what glass looks like from the
engine's frames; if the engine's glass is darker than its surroundings and a real camera's brighter, it learns a
cue that real glass does not have. Synthetic sets: up to `--frames` frames spread over each.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from frames import REAL_D435  # noqa: E402

from aispo.data import Frame, open_data_spec, open_dataset  # noqa: E402

MIN_PIXELS = 400


def contrast(frame: Frame) -> dict[str, float]:
    """L* inside `frame.mask` minus L* around it, and the a*b* distance of their means."""
    mask = frame.mask.astype(np.uint8)
    ring_px = max(3, round(0.02 * frame.rgb.shape[1]))
    around = cv2.dilate(mask, np.ones((ring_px, ring_px), np.uint8), iterations=2).astype(bool) & ~frame.mask
    inside = cv2.erode(mask, np.ones((3, 3), np.uint8)).astype(bool)
    lab = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2LAB).astype(np.float32)
    lab[..., 0] *= 100 / 255  # OpenCV's 8-bit L is 0-255
    return {"delta_l": float(lab[inside, 0].mean() - lab[around, 0].mean()),
            "delta_ab": float(np.linalg.norm(lab[inside, 1:].mean(0) - lab[around, 1:].mean(0)))}


def transparent_only(frame: Frame) -> Frame | None:
    """The frame with its mask cut to the transparent instances (None when they cover too few pixels)."""
    ids = [i for i, m in frame.material.items() if m == "transparent"]
    mask = np.isin(frame.instances, ids) if frame.instances is not None else np.zeros(frame.size, bool)
    return replace(frame, mask=mask) if mask.sum() >= MIN_PIXELS else None


def summary(rows: list[dict]) -> dict:
    values = np.array([r["delta_l"] for r in rows])
    return {"n": len(rows), "delta_l_median": round(float(np.median(values)), 1),
            "delta_l_quartiles": np.round(np.percentile(values, [25, 75]), 1).tolist(),
            "delta_ab_median": round(float(np.median([r["delta_ab"] for r in rows])), 1)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", action="append", default=[], help="FORMAT:PATH of engine frames (repeatable)")
    parser.add_argument("--split", default="train")
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "glass_brightness.json")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    real = open_dataset(REAL_D435, format="cleargrasp")
    sets = {"ClearGrasp real D435": {"per_frame": [contrast(real[i]) | {"frame": str(real[i].source.get("id", i))}
                                                   for i in range(len(real))]}}
    for spec in args.data:
        frames = open_data_spec(spec, split=args.split)
        step = max(1, len(frames) // args.frames)
        rows = [contrast(f) for f in (transparent_only(frames[i]) for i in range(0, len(frames), step)) if f]
        sets[f"{spec} ({args.split})"] = summary(rows)
    for name, result in sets.items():
        shown = result.get("per_frame") or [result]
        print(name, "; ".join(f"L* {r.get('delta_l', r.get('delta_l_median')):+.1f}" for r in shown))
    publish(record("glass_brightness", load_before, sets=sets), args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
