"""Cheap things one might do to the bundled model at inference instead of training it further, measured.

    python benchmarks/test_time_variants.py [--aispo DIR] [--ensemble DIR] [--synthetic synthetic:data/varied2]
        [--synthetic-frames 40] [--json benchmarks/results/test_time_variants.json]

Each variant runs one pass and flip-averaged (`aispo complete`'s default) on the real D435 frames and on
evenly spaced frames of the synthetic test split, object pixels of the true mask, native resolution:
- `trained size`: the checkpoint as it is (the reference);
- `short side N`: the frame scaled to another short side than the one it was trained at (test-time scale);
- `raw depth removed in the mask`: what the sensor measured on the objects withheld (on real glass it is mostly
  the background seen through it, on which the network leans);
- `support-plane clamp`: the dominant plane of the measured depth outside the mask (RANSAC, the table or a
  wall) bounds the objects' depth, since they stand in front of it;
- `ensemble with DIR`: the mean of this model's completion and another checkpoint's (`--ensemble`).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import record  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.bundled import bundled  # noqa: E402
from aispo.data import Frame, open_data_spec, open_dataset  # noqa: E402
from aispo.evaluate import evaluate  # noqa: E402
from aispo.infer import DepthCompleter  # noqa: E402

REAL = REPO / "tests" / "testdata" / "cleargrasp-real-d435"


def support_plane(raw_depth: np.ndarray, mask: np.ndarray, K: np.ndarray, rng: np.random.Generator,
                  iterations: int = 300, tolerance_m: float = 0.008) -> tuple[np.ndarray, float] | None:
    """(n, d) of the plane n·X + d = 0 holding most measured points outside the mask, camera on its positive side."""
    v, u = np.nonzero((raw_depth > 0) & ~mask)
    if len(u) < 100:
        return None
    pick = rng.choice(len(u), min(6000, len(u)), replace=False)
    z = raw_depth[v[pick], u[pick]]
    points = np.stack([(u[pick] - K[0, 2]) / K[0, 0] * z, (v[pick] - K[1, 2]) / K[1, 1] * z, z], axis=1)
    best = None
    for _ in range(iterations):
        a, b, c = points[rng.choice(len(points), 3, replace=False)]
        n = np.cross(b - a, c - a)
        if np.linalg.norm(n) < 1e-12:
            continue
        n /= np.linalg.norm(n)
        inliers = np.abs(points @ n - n @ a) < tolerance_m
        if best is None or inliers.sum() > best.sum():
            best = inliers
    centre = points[best].mean(axis=0)
    n = np.linalg.svd(points[best] - centre)[2][2]  # least-squares refit on the inliers
    d = -n @ centre
    return (-n, -d) if d < 0 else (n, d)


def clamp_to_plane(depth: np.ndarray, frame: Frame, rng: np.random.Generator) -> np.ndarray:
    plane = support_plane(frame.raw_depth, frame.mask, frame.K, rng)
    if plane is None:
        return depth
    n, d = plane
    h, w = depth.shape
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    along = n[0] * (u - frame.K[0, 2]) / frame.K[0, 0] + n[1] * (v - frame.K[1, 2]) / frame.K[1, 1] + n[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        meets = np.where(along < -1e-6, -d / along, np.inf)  # the depth at which each ray meets the plane
    return np.where(frame.mask, np.minimum(depth, meets), depth).astype(np.float32)


def completers(folder: Path, flip: bool, short_side: int | None = None) -> DepthCompleter:
    completer = DepthCompleter.from_pretrained(folder, segmenter=None, flip_average=flip)
    if short_side is not None:
        h, w = completer.input_spec.size
        completer.input_spec = dataclasses.replace(completer.input_spec,
                                                   size=(short_side, round(short_side * w / h / 16) * 16))
    return completer


def variant_methods(aispo: Path, ensemble: Path | None, flip: bool) -> dict[str, Callable[[Frame], np.ndarray]]:
    base = completers(aispo, flip)
    methods = {"trained size": lambda f: base.complete(f.rgb, f.raw_depth, f.mask).depth}
    for side in (208, 288):
        other = completers(aispo, flip, side)
        methods[f"short side {side}"] = lambda f, c=other: c.complete(f.rgb, f.raw_depth, f.mask).depth
    methods["raw depth removed in the mask"] = lambda f: base.complete(
        f.rgb, np.where(f.mask, 0, f.raw_depth).astype(np.float32), f.mask).depth
    rng = np.random.default_rng(0)
    methods["support-plane clamp"] = lambda f: clamp_to_plane(base.complete(f.rgb, f.raw_depth, f.mask).depth, f, rng)
    if ensemble is not None:
        second = completers(ensemble, flip)
        label = ensemble.parent.name if ensemble.name == "model" else ensemble.name  # a run's model/ folder
        methods[f"ensemble with {label}"] = lambda f: 0.5 * (
            base.complete(f.rgb, f.raw_depth, f.mask).depth + second.complete(f.rgb, f.raw_depth, f.mask).depth)
    return methods


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--aispo", type=Path, default=None)
    parser.add_argument("--ensemble", type=Path, default=None)
    parser.add_argument("--synthetic", default="synthetic:data/varied2")
    parser.add_argument("--synthetic-frames", type=int, default=40)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "test_time_variants.json")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    aispo = args.aispo or bundled("aispo-tiny-synth")
    real = open_dataset(REAL, format="cleargrasp")
    sets = {"ClearGrasp real D435": [real[i] for i in range(len(real))]}
    if args.synthetic_frames:
        test = open_data_spec(args.synthetic, split="test")
        picked = np.linspace(0, len(test) - 1, min(args.synthetic_frames, len(test))).astype(int)
        # Frames with objects and some measured depth: the variants need both (a frame without is no test of them).
        sets["engine test split"] = [f for f in (test[int(i)] for i in picked)
                                     if f.mask.any() and (f.raw_depth > 0).any()]
    rows = []
    for flip in (False, True):
        for name, method in variant_methods(aispo, args.ensemble, flip).items():
            row = {"variant": name, "flip_average": flip}
            for set_name, frames in sets.items():
                result = evaluate(frames, method, name, "native", progress=False)
                row[set_name] = {"object": result["object"],
                                 "per_frame": [{"frame": p["frame"], "object": p["object"]}
                                               for p in result["per_frame"]] if len(frames) <= 4 else None}
            rows.append(row)
            print(f"{'flip' if flip else 'one pass':8s} {name:32s} " + "  ".join(
                f"{s}: {1000 * row[s]['object']['mae']:.1f} mm / {row[s]['object']['delta_105']:.1f} %"
                for s in sets), flush=True)
    result = record("test_time_variants", load_before, aispo=str(aispo), ensemble=str(args.ensemble or ""),
                    synthetic=args.synthetic, synthetic_frames=len(sets.get("engine test split", [])), rows=rows)
    atomic.write_json(args.json, result, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
