"""The segmenter's mask threshold, chosen for completion on validation frames (and written into its config).

    python benchmarks/segmenter_threshold.py [--segmenter DIR] [--aispo DIR]
        [--data synthetic:data/varied2,synthetic:data/petg,...] [--split val] [--thresholds 0.1,0.2,...] [--write]

For each threshold the segmenter's mask (larger class probability above it) goes to AISPO in place of the true
mask, and the completion is scored on the true mask's pixels (object MAE, δ1.05) and on the whole image, next to
the mask's IoU. The threshold with the lowest whole-image MAE on the validation frames is chosen (within 0.1 mm
the one nearest the current threshold): IoU weighs a missed glass pixel and a false alarm alike, completion does
not (a missed pixel keeps the sensor's wrong depth; a false alarm on an opaque surface is completed from depth the
network mostly keeps), and the object pixels alone would not see what a false alarm costs outside the objects, so
they favour low thresholds (wide masks). The real D435 frames are scored too, for the record:
they are test frames and take no part in the choice. `--write` sets `model.threshold` in the segmenter folder's
config.json. Writes benchmarks/results/segmenter_threshold.json.

Depth is not the last word: run the grasp table's `aispo-segmented` row before keeping a new threshold. In session
26 this chose 0.1 by object MAE (down on the validation, real and synthetic test frames) and the grasp table then
had 0.1 grasping worse than 0.5 (0.32 against 0.35, McNemar p = 0.004: wider masks, more "too wide" grasps), so
the bundled segmenter keeps 0.5.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import record  # noqa: E402
from frames import REAL_D435  # noqa: E402
from segmentation_eval import kept_share  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.bundled import bundled  # noqa: E402
from aispo.checkpoint import CONFIG_NAME  # noqa: E402
from aispo.data import open_data_spec, open_dataset  # noqa: E402
from aispo.evaluate import evaluate  # noqa: E402
from aispo.infer import BUNDLED_SEGMENTER  # noqa: E402
from aispo.methods import get_method  # noqa: E402
from aispo.metrics import mask_iou  # noqa: E402
from aispo.segment import MaskPredictor  # noqa: E402

RESULT = REPO / "benchmarks" / "results" / "segmenter_threshold.json"
TIE_M = 0.0001  # 0.1 mm, 0.3 % of the validation frames' whole-image MAE: a tie
DEFAULT_DATA = "synthetic:data/varied2,synthetic:data/petg,synthetic:data/vivid"


def probabilities(frames, predictor: MaskPredictor) -> list[np.ndarray]:
    """Per frame, the larger of the two class probabilities (H, W)."""
    return [predictor.predict(frames[i].rgb, frames[i].raw_depth).probability for i in range(len(frames))]


def sweep(frames, probs: list[np.ndarray], thresholds: list[float], aispo: Path) -> list[dict]:
    """One row per threshold: mask IoU, and AISPO's depth given the predicted mask, on the true mask's pixels and
    on the whole image."""
    method = get_method("aispo", aispo)
    listed = [frames[i] for i in range(len(frames))]
    rows = []
    for t in thresholds:
        given = [replace(f, mask=p > t) for f, p in zip(listed, probs)]
        depth = {id(f): method(g) for f, g in zip(listed, given)}
        scored = evaluate(listed, lambda f, known=depth: known[id(f)], f"threshold {t}", "native", progress=False)
        scores, whole = scored["object"], scored["all"]
        iou = float(np.mean([mask_iou(g.mask, f.mask) for f, g in zip(listed, given)]))
        rows.append({"threshold": t, "iou": iou, "mae": scores["mae"], "delta_105": scores["delta_105"],
                     "whole_mae": whole["mae"], "whole_delta_105": whole["delta_105"]})
        print(f"  threshold {t:.2f}: IoU {iou:.3f}, AISPO with this mask {1000 * scores['mae']:.1f} mm / "
              f"{scores['delta_105']:.1f} % on the objects, {1000 * whole['mae']:.1f} mm on the whole image",
              flush=True)
    return rows


def references(frames, aispo: Path) -> dict:
    """AISPO and inpainting with the true mask: what a perfect mask would give."""
    return {name: evaluate(frames, get_method(method, aispo if method == "aispo" else None), name, "native",
                           progress=False)["object"] for name, method in (("AISPO, true mask", "aispo"),
                                                                          ("inpainting, true mask", "inpaint"))}


def kept(rows: list[dict], refs: dict) -> list[dict]:
    """Each row with the share of AISPO's MAE advantage over inpainting that its mask keeps."""
    inpainting, aispo = refs["inpainting, true mask"]["mae"], refs["AISPO, true mask"]["mae"]
    return [{**r, "kept": kept_share(inpainting, aispo, r["mae"])} for r in rows]


def choose(rows: list[dict], previous: float, tie_m: float = TIE_M) -> float:
    """The threshold of lowest whole-image MAE; thresholds within `tie_m` of it are ties, won by the one nearest
    `previous` (a difference the frames cannot tell apart is no reason to change the mask)."""
    best = min(r["whole_mae"] for r in rows)
    tied = [r["threshold"] for r in rows if r["whole_mae"] <= best + tie_m]
    return min(tied, key=lambda t: (abs(t - previous), t))


def write_threshold(folder: Path, threshold: float) -> None:
    path = folder / CONFIG_NAME
    config = json.loads(path.read_text())
    config["config"]["model"]["threshold"] = threshold
    atomic.write_json(path, config, indent=2)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--segmenter", type=Path, default=None)
    parser.add_argument("--aispo", type=Path, default=None)
    parser.add_argument("--data", default=DEFAULT_DATA, help="FORMAT:PATH[,FORMAT:PATH...]: the choosing frames")
    parser.add_argument("--split", default="val")
    parser.add_argument("--thresholds", default="0.1,0.2,0.3,0.4,0.5,0.6")
    parser.add_argument("--json", type=Path, default=RESULT)
    parser.add_argument("--write", action="store_true", help="set the chosen threshold in the segmenter's config")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    segmenter = args.segmenter or bundled(BUNDLED_SEGMENTER)
    aispo = args.aispo or bundled("aispo-tiny-synth")
    thresholds = [float(t) for t in args.thresholds.split(",")]
    predictor = MaskPredictor.from_pretrained(segmenter)

    choosing = open_data_spec(args.data, split=args.split)
    frames = [choosing[i] for i in range(len(choosing))]
    print(f"{len(frames)} {args.split} frames from {args.data}", flush=True)
    val_rows = kept(sweep(frames, probabilities(frames, predictor), thresholds, aispo), references(frames, aispo))
    chosen = choose(val_rows, previous=predictor.threshold)
    print(f"chosen on the {args.split} frames: {chosen}", flush=True)

    real = open_dataset(REAL_D435, format="cleargrasp")
    print("real D435 frames (test frames, not used for the choice):", flush=True)
    real_rows = kept(sweep(real, probabilities(real, predictor), thresholds, aispo), references(real, aispo))

    result = record("segmenter_threshold", load_before, segmenter=str(segmenter), aispo=str(aispo),
                    data=args.data, split=args.split, n_frames=len(frames), chosen=chosen,
                    previous=predictor.threshold, written=args.write, choosing_rows=val_rows,
                    real_d435_rows=real_rows)
    atomic.write_json(args.json, result, indent=2)
    if args.write:
        write_threshold(Path(segmenter), chosen)
        print(f"wrote model.threshold = {chosen} into {Path(segmenter) / CONFIG_NAME}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
