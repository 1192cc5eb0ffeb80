"""Cheap things one might do to the bundled model at inference instead of training it further, measured.

    python benchmarks/test_time_variants.py [--aispo DIR] [--ensemble DIR] [--synthetic synthetic:data/varied2]
        [--synthetic-frames 40] [--json benchmarks/results/test_time_variants.json]

Each variant runs one pass and flip-averaged (`aispo complete`'s default) on the real D435 frames and on
evenly spaced frames of the synthetic test split, object pixels of the true mask, native resolution:
- `trained size`: the checkpoint as it is (the reference);
- `short side N`: the frame scaled to another short side than the one it was trained at (test-time scale);
- `raw depth removed in the mask`: what the sensor measured on the objects withheld (on real glass it is mostly
  the background seen through it, on which the network leans);
- `support-plane clamp`: each object that stands on the dominant plane of the measured depth (the table) is
  capped at it (`DepthCompleter(support_plane=True)`, what `aispo complete` does);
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
from frames import REAL_D435  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.bundled import bundled  # noqa: E402
from aispo.data import Frame, open_data_spec, open_dataset  # noqa: E402
from aispo.evaluate import evaluate  # noqa: E402
from aispo.infer import DepthCompleter  # noqa: E402


def completers(folder: Path, flip: bool, short_side: int | None = None, plane: bool = False) -> DepthCompleter:
    completer = DepthCompleter.from_pretrained(folder, segmenter=None, flip_average=flip, support_plane=plane)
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
    capped = completers(aispo, flip, plane=True)
    methods["support-plane clamp"] = lambda f: capped.complete(f.rgb, f.raw_depth, f.mask).depth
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
    real = open_dataset(REAL_D435, format="cleargrasp")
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
