"""The segmenter's masks, and completion with them against completion with the true masks.

    python benchmarks/segmentation_eval.py [--segmenter checkpoints/segmenter-tiny-synth]
                                           [--aispo checkpoints/aispo-tiny-synth] [--data data/varied2]
                                           [--flip-average]

1. Mask quality: IoU and boundary F (DAVIS) of the predicted mask (transparent or specular) on every real frame
   with a mask (the two ClearGrasp D435 captures) and on the engine's test split (novel shapes).
2. Depth with predicted masks: object-pixel MAE / δ1.05 (scored on the TRUE mask) of inpainting and AISPO run
   with the true mask and with the predicted one, and raw depth; the share of AISPO's MAE advantage over
   inpainting (both with the true mask) that the predicted mask keeps.
3. Overlays of the predicted mask on the frames without a mask (Kinect v1 glasses, RealSense D415) and on the
   D435 frames: docs/img/segmentation.png, to be judged by eye.
Writes benchmarks/results/segmentation_eval.json and the `segmentation` section of docs/results.md.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import replace_section  # noqa: E402
from frames import KINECT_GLASSES, REAL_D435  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.bundled import bundled  # noqa: E402
from aispo.data import Frame, io, open_dataset  # noqa: E402
from aispo.evaluate import evaluate  # noqa: E402
from aispo.infer import BUNDLED_SEGMENTER, DepthCompleter  # noqa: E402
from aispo.methods import get_method  # noqa: E402
from aispo.metrics import boundary_f_score, mask_iou  # noqa: E402
from aispo.runtime import git_commit, machine_info  # noqa: E402
from aispo.segment import MaskPredictor  # noqa: E402

SHARED = REPO.parent / "shared" / "realdata"
OVERLAY = (255, 60, 200)


def mask_scores(frames, predictor: MaskPredictor) -> dict:
    per_frame = []
    for i in range(len(frames)):
        frame = frames[i]
        prediction = predictor.predict(frame.rgb, frame.raw_depth)
        predicted = prediction.mask
        # Where the IoU goes: pixels marked that are not the object's, object pixels missed, and the transparent
        # class alone (the union can be right while the class is wrong).
        per_frame.append({"frame": str(frame.source.get("id", i)), "iou": mask_iou(predicted, frame.mask),
                          "boundary_f": boundary_f_score(predicted, frame.mask),
                          "true_fraction": float(frame.mask.mean()), "predicted_fraction": float(predicted.mean()),
                          "false_positive_fraction": float((predicted & ~frame.mask).mean()),
                          "missed_fraction": float((frame.mask & ~predicted).mean()),
                          "transparent_class_iou": mask_iou(prediction.transparent > predictor.threshold, frame.mask)})
    return {"n": len(per_frame), "iou": float(np.mean([f["iou"] for f in per_frame])),
            "boundary_f": float(np.mean([f["boundary_f"] for f in per_frame])), "per_frame": per_frame}


def with_predicted_mask(method, predictor: MaskPredictor):
    """`method` run on the frame with the segmenter's mask in place of the true one (scoring keeps the true)."""
    return lambda frame: method(replace(frame, mask=predictor.predict(frame.rgb, frame.raw_depth).mask))


def widened_where_seen_through(aispo: Path, predictor: MaskPredictor):
    """AISPO without a mask, its segmenter's mask widened where the sensor saw through (`see_through=True`)."""
    completer = DepthCompleter.from_pretrained(aispo, segmenter=predictor, see_through=True)
    return lambda frame: (completer.complete(frame.rgb, frame.raw_depth).depth if (frame.raw_depth > 0).any()
                          else np.zeros_like(frame.raw_depth))


def depth_rows(frames, predictor: MaskPredictor, aispo: Path) -> list[dict]:
    methods = {"raw depth": get_method("raw")}
    for name, method in (("inpainting", get_method("inpaint")), ("AISPO", get_method("aispo", aispo))):
        methods[f"{name}, true mask"] = method
        methods[f"{name}, predicted mask"] = with_predicted_mask(method, predictor)
    methods["AISPO, predicted mask widened where seen through"] = widened_where_seen_through(aispo, predictor)
    return [evaluate(frames, method, label, "native", progress=False) for label, method in methods.items()]


def kept_share(inpainting_true: float, aispo_true: float, aispo_predicted: float) -> float | None:
    """(MAE inpainting true - MAE AISPO predicted) / (MAE inpainting true - MAE AISPO true); None when AISPO
    has no advantage to keep."""
    gain = inpainting_true - aispo_true
    return (inpainting_true - aispo_predicted) / gain if gain > 0 else None


def kept_advantage(rows: list[dict]) -> float | None:
    """`kept_share` of the rows' object MAEs."""
    mae = {r["method"]: r["object"]["mae"] for r in rows if r["object"] is not None}
    return kept_share(mae["inpainting, true mask"], mae["AISPO, true mask"], mae["AISPO, predicted mask"])


def d415_frame() -> Frame | None:
    """The D415 frame's RGB with its raw depth resized onto it (the depth is in the left-IR frame; only for the
    overlay, where a few pixels of misregistration do not matter)."""
    folder = SHARED / "d3roma-d415"
    if not folder.is_dir():
        return None
    rgb = io.read_rgb(folder / "0000_rgb.png")
    depth = cv2.imread(str(folder / "0000_depth.png"), cv2.IMREAD_UNCHANGED).astype(np.float32) / 1000
    depth = cv2.resize(depth, (rgb.shape[1], rgb.shape[0]), interpolation=cv2.INTER_NEAREST)
    return Frame(rgb=rgb, raw_depth=depth, gt_depth=None, mask=np.zeros(depth.shape, bool), K=np.eye(3),
                 source={"id": "d3roma-d415"})


def overlay(frame: Frame, predicted: np.ndarray, height: int = 240) -> np.ndarray:
    """RGB with the predicted mask tinted and the true mask's outline (when there is one) in white."""
    image = frame.rgb.copy()
    image[predicted] = (0.45 * image[predicted] + 0.55 * np.array(OVERLAY)).astype(np.uint8)
    if frame.mask.any():
        contours, _ = cv2.findContours(frame.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(image, contours, -1, (255, 255, 255), max(1, frame.rgb.shape[0] // 240))
    width = round(image.shape[1] * height / image.shape[0])
    return cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)


def render(result: dict) -> str:
    lines = [f"Regenerated by `python benchmarks/segmentation_eval.py` on {result['date'][:10]} (commit "
             f"{result['commit'][:7]}); segmenter `{Path(result['segmenter']).name}`"
             + (" (masks averaged with the mirrored frame's, `--flip-average`)" if result.get("flip_average") else "")
             + f", AISPO `{Path(result['aispo']).name}`.", "",
             "Masks (transparent or specular), native resolution:", "",
             "| frames | n | IoU | boundary F |", "|---|---:|---:|---:|"]
    for name, scores in result["masks"].items():
        lines.append(f"| {name} | {scores['n']} | {scores['iou']:.3f} | {scores['boundary_f']:.3f} |")
    for name, rows in result["depth"].items():
        lines += ["", f"Depth on {name}, object pixels of the true mask (MAE mm, δ1.05 %):", "",
                  "| method | MAE | δ1.05 |", "|---|---:|---:|"]
        for r in rows:
            o = r["object"]
            lines.append(f"| {r['method']} | {1000 * o['mae']:.1f} | {o['delta_105']:.1f} |" if o else
                         f"| {r['method']} | - | - |")
        kept = result["kept_advantage"][name]
        lines.append("")
        lines.append(f"Share of AISPO's MAE advantage over inpainting kept with the predicted mask: "
                     f"{kept:.0%}." if kept is not None else
                     "AISPO with the true mask has no MAE advantage over inpainting here, so none can be kept.")
    lines += ["", "Predicted masks (tinted) and true outlines (white): `docs/img/segmentation.png`.", "",
              "![segmentation](img/segmentation.png)"]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--segmenter", type=Path, default=None)
    parser.add_argument("--aispo", type=Path, default=None)
    parser.add_argument("--data", type=Path, default=REPO / "data" / "varied2")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "segmentation_eval.json")
    parser.add_argument("--doc", type=Path, default=REPO / "docs" / "results.md")
    parser.add_argument("--figure", type=Path, default=REPO / "docs" / "img" / "segmentation.png")
    parser.add_argument("--flip-average", action="store_true",
                        help="masks averaged with the mirrored frame's (as `aispo complete` and `aispo segment` run "
                             "the segmenter); the depth rows stay one pass of AISPO")
    args = parser.parse_args(argv)
    segmenter = args.segmenter or bundled(BUNDLED_SEGMENTER)
    aispo = args.aispo or bundled("aispo-tiny-synth")
    predictor = MaskPredictor.from_pretrained(segmenter, flip_average=args.flip_average)

    real = open_dataset(REAL_D435, format="cleargrasp")
    sets = {"ClearGrasp real D435": real}
    if (args.data / "test").is_dir():
        sets["engine test split"] = open_dataset(args.data, format="synthetic", split="test")
    masks = {name: mask_scores(frames, predictor) for name, frames in sets.items()}
    depth = {name: depth_rows(frames, predictor, aispo) for name, frames in sets.items()}
    result = {"segmenter": str(segmenter), "flip_average": args.flip_average, "aispo": str(aispo), "masks": masks,
              "depth": depth,
              "kept_advantage": {name: kept_advantage(rows) for name, rows in depth.items()},
              "machine": machine_info(), "commit": git_commit(),
              "date": datetime.now(UTC).isoformat(timespec="seconds")}

    shown = [real[0], real[1], open_dataset(KINECT_GLASSES, format="transparent_objects")[0], d415_frame()]
    tiles = [overlay(f, predictor.predict(f.rgb, f.raw_depth).mask) for f in shown if f is not None]
    figure = np.concatenate(tiles, axis=1)
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    with atomic.writing(args.figure) as tmp:
        cv2.imwrite(str(tmp), cv2.cvtColor(figure, cv2.COLOR_RGB2BGR))
    atomic.write_json(args.json, result, indent=2)
    replace_section(args.doc, "segmentation", render(result))
    print(render(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
