"""What a depth model reads: its object scores on the real ClearGrasp D435 frames when one input is changed.

    python benchmarks/input_sensitivity.py [--model v16=src/aispo/checkpoints/aispo-tiny-synth ...]
                                           [--json benchmarks/results/input_sensitivity.json]

Per frame and model, object MAE and δ1.05 (native resolution) for the frame as it is and for each variant:
the mirrored frame (its prediction mirrored back), the RGB replaced by flat grey or by its grey level (how much
the colour streams decide), the raw depth removed inside the mask (how much the network uses the sensor's
returns on the object), and the hole fill shifted by +-10 cm (a `fill_residual` model adds its correction to
that fill; a model that reads the fill can undo the shift, one that does not moves with it). The scores of a
shifted fill say how far the network depends on a fill it cannot see. Also the median depth on each object's
upper third, where the bundled models went wrong in session 18 (docs/status.md).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from frames import REAL_D435  # noqa: E402
from method_runs import named_path  # noqa: E402
from real_error_bands import object_bands  # noqa: E402

from aispo import preprocess  # noqa: E402
from aispo.data import open_dataset  # noqa: E402
from aispo.infer import DepthCompleter  # noqa: E402

FILL_SHIFT_M = 0.10


def _grey(rgb: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), cv2.COLOR_GRAY2RGB)


# name -> (rgb, raw, mask) -> (rgb, raw, mask), applied before the completer's own preprocessing
VARIANTS = {
    "as is": lambda rgb, raw, mask: (rgb, raw, mask),
    "rgb flat grey": lambda rgb, raw, mask: (np.full_like(rgb, 128), raw, mask),
    "rgb grey level": lambda rgb, raw, mask: (_grey(rgb), raw, mask),
    "no raw depth in the mask": lambda rgb, raw, mask: (rgb, np.where(mask, 0, raw).astype(np.float32), mask),
}


def scores(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray) -> dict[str, float]:
    """Object MAE (mm), δ1.05 (%) and the median depth (m) of each object's upper third."""
    valid = mask & (gt > 0)
    ratio = np.maximum(pred[valid] / gt[valid], gt[valid] / np.maximum(pred[valid], 1e-6))
    tops = [parts[0] | parts[1] | parts[2] for _, parts in object_bands(gt, mask, 9)]
    return {"mae_mm": round(1000 * float(np.abs(pred - gt)[valid].mean()), 1),
            "delta_105": round(100 * float((ratio < 1.05).mean()), 1),
            "upper_third_median_m": [round(float(np.median(pred[top])), 3) for top in tops]}


def predict(completer: DepthCompleter, rgb, raw, mask, mirrored: bool = False, fill_shift: float = 0.0):
    if mirrored:
        rgb, raw, mask = (np.ascontiguousarray(a[:, ::-1]) for a in (rgb, raw, mask))
    inputs = preprocess.to_network(rgb, raw, mask, completer.input_spec)
    if fill_shift and inputs.fill is not None:
        inputs.fill = inputs.fill + np.float32(fill_shift)
    depth = preprocess.from_network(completer.network(inputs.arrays())["depth"], inputs.layout)
    return depth[:, ::-1] if mirrored else depth


def measure(models: list[tuple[str, Path]]) -> dict:
    frames = open_dataset(REAL_D435, format="cleargrasp", kind="real")
    rows = []
    for name, folder in models:
        completer = DepthCompleter.from_pretrained(folder, segmenter=None, backend="torch")
        for i in range(len(frames)):
            frame, frame_id = frames[i], frames.entries[i].id
            mask = frame.mask > 0
            truth = [frame.gt_depth, mask]
            row = {"model": name, "frame": frame_id,
                   "truth_upper_third_median_m": [round(float(np.median(frame.gt_depth[p[0] | p[1] | p[2]])), 3)
                                                  for _, p in object_bands(frame.gt_depth, mask, 9)]}
            for variant, change in VARIANTS.items():
                row[variant] = scores(predict(completer, *change(frame.rgb, frame.raw_depth, mask)), *truth)
            row["mirrored"] = scores(predict(completer, frame.rgb, frame.raw_depth, mask, mirrored=True), *truth)
            for shift in (FILL_SHIFT_M, -FILL_SHIFT_M):
                row[f"fill {shift:+.2f} m"] = scores(
                    predict(completer, frame.rgb, frame.raw_depth, mask, fill_shift=shift), *truth)
            rows.append(row)
            print(f"{name} {frame_id}: " + "; ".join(f"{k} {v['mae_mm']:.1f} mm / {v['delta_105']:.1f} %"
                                                     for k, v in row.items() if isinstance(v, dict)), flush=True)
    return {"models": {name: str(folder) for name, folder in models}, "rows": rows}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", type=named_path, action="append", default=None,
                        help="NAME=DIR, repeatable (default: the bundled model)")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "input_sensitivity.json")
    args = parser.parse_args(argv)
    models = args.model or [("bundled", REPO / "src" / "aispo" / "checkpoints" / "aispo-tiny-synth")]
    load_before = os.getloadavg()
    result = record("input_sensitivity", load_before, **measure(models))
    publish(result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
