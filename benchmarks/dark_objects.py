"""What the segmenter's false positives on the real frames look like, next to the engine's dark objects.

    python benchmarks/dark_objects.py --segmenter src/aispo/checkpoints/segmenter-tiny-synth \
        --data synthetic:data/vivid --data synthetic:data/dark [--json benchmarks/results/dark_objects.json]

Real side: every connected region of the segmenter's mask outside the true mask on the two ClearGrasp D435 frames
(at least `--min-pixels` pixels, native resolution): its size, the share of its pixels with raw depth, its mean
sRGB grey and the mean class probabilities there, and the transparent probability again with the region's colour
(dilated by 7 px) scaled by each of `DARKENED` (0.15 takes a grey of 55 to the engine's black) and painted one flat
grey of each of `FLAT_GREYS` (no texture, no colour: what is left is the region's place and depth), and with its
raw depth replaced by the table plane fitted around it (the object as a stain on the table), and with the raw
depth's holes filled in its rim (5 pixels either side of its outline, at 320 wide) or inside it. Engine side, per
data set (`--frames` frames, evenly spaced): the same share and grey for its dark objects (`"dark": true` in the
frame's appearance), its plain ones (`"plain": true`), its other diffuse objects and its transparent ones, with
the quartiles of the share. Which look the engine never drew is then a number, not a guess.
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
from rim_holes import bands  # noqa: E402

from aispo.baselines.inpaint import inpaint_depth  # noqa: E402
from aispo.data import open_data_spec  # noqa: E402
from aispo.segment import MaskPredictor  # noqa: E402

REAL = "cleargrasp:tests/testdata/cleargrasp-real-d435"
DARKENED = (0.15, 0.3, 0.6)
FLAT_GREYS = (20, 35, 55, 90, 140)


def false_positive_regions(predictor: MaskPredictor, frame, min_pixels: int) -> list[dict]:
    """The connected regions of the predicted mask outside the true one, largest first."""
    prediction = predictor.predict(frame.rgb, frame.raw_depth)
    outside = (prediction.mask & ~frame.mask).astype(np.uint8)
    count, labels = cv2.connectedComponents(outside)
    grey = frame.rgb.mean(axis=-1)
    regions = []
    for k in range(1, count):
        region = labels == k
        if region.sum() < min_pixels:
            continue
        ys, xs = np.nonzero(region)
        regions.append({"pixels": int(region.sum()), "centre_xy": [int(xs.mean()), int(ys.mean())],
                        "with_depth": float((frame.raw_depth[region] > 0).mean()),
                        "grey": float(grey[region].mean()),
                        "transparent_probability": float(prediction.transparent[region].mean()),
                        "specular_probability": float(prediction.specular[region].mean()),
                        "transparent_probability_darkened": repainted(predictor, frame, region, DARKENED, False),
                        "transparent_probability_flat_grey": repainted(predictor, frame, region, FLAT_GREYS, True),
                        "transparent_probability_depth_flattened": flattened(predictor, frame, region),
                        **{f"transparent_probability_{part}_holes_filled": holes_filled(predictor, frame, region, part)
                           for part in ("rim", "interior")}})
    return sorted(regions, key=lambda r: -r["pixels"])


def dilated(region: np.ndarray, size: int) -> np.ndarray:
    """(H, W) bool `region` grown by a square of `size` pixels (the edge pixels belong to the object too)."""
    return cv2.dilate(region.astype(np.uint8), np.ones((size, size), np.uint8)) > 0


def repainted(predictor: MaskPredictor, frame, region: np.ndarray, values, flat: bool) -> dict[str, float]:
    """{value: mean transparent probability over `region`} with the region's colour (dilated by 7 px) scaled by
    each value, or with `flat` painted that grey (the depth unchanged)."""
    around = dilated(region, 15)
    out = {}
    for value in values:
        rgb = frame.rgb.copy()
        rgb[around] = value if flat else (rgb[around] * value).astype(np.uint8)
        out[str(value)] = float(predictor.predict(rgb, frame.raw_depth).transparent[region].mean())
    return out


def flattened(predictor: MaskPredictor, frame, region: np.ndarray) -> float:
    """Mean transparent probability over `region` with its raw depth (dilated by 7 px) replaced by the plane fitted
    to the measured depth in a 30-pixel ring around it."""
    around = dilated(region, 15)
    ring = dilated(around, 61) & ~around & (frame.raw_depth > 0)
    ys, xs = np.nonzero(ring)
    a, b, c = np.linalg.lstsq(np.c_[xs, ys, np.ones_like(xs)], frame.raw_depth[ring], rcond=None)[0]
    ys, xs = np.nonzero(around)
    raw = frame.raw_depth.copy()
    raw[ys, xs] = np.maximum(a * xs + b * ys + c, 0)
    return float(predictor.predict(frame.rgb, raw).transparent[region].mean())


def holes_filled(predictor: MaskPredictor, frame, region: np.ndarray, part: str) -> float:
    """Mean transparent probability over `region` with the raw depth's holes filled (`inpaint_depth`, OpenCV's
    Navier-Stokes inpainting) in one part of it: "rim", the bands 5 pixels (at 320 wide) either side
    of its outline, or "interior", the rest of it."""
    width = max(1, round(5 * frame.rgb.shape[1] / 320))
    inner, outer, interior = bands(region, frame.mask, width)
    holes = (inner | outer if part == "rim" else interior) & (frame.raw_depth <= 0)
    # every hole filled from the measured depth (the other holes are no source of zeros), then only this part's kept
    raw = np.where(holes, inpaint_depth(frame.raw_depth), frame.raw_depth)
    return float(predictor.predict(frame.rgb, raw).transparent[region].mean())


def object_kind(frame, instance: int) -> str | None:
    params = frame.extra["params"][instance]
    for kind in ("dark", "plain"):
        if params.get(kind):
            return kind
    return {"diffuse": "other diffuse", "transparent": "transparent"}.get(frame.material[instance])


def engine_objects(spec: str, frames: int, min_pixels: int) -> dict[str, dict]:
    """Per kind of object: count, mean and quartiles of the share with raw depth, mean sRGB grey."""
    data = open_data_spec(spec, split="train")
    rows: dict[str, list[tuple[float, float]]] = {"dark": [], "plain": [], "other diffuse": [], "transparent": []}
    for index in np.linspace(0, len(data) - 1, min(frames, len(data))).astype(int):
        frame = data[int(index)]
        grey = frame.rgb.mean(axis=-1)
        for instance in frame.material:
            region = frame.instances == instance
            kind = object_kind(frame, instance)
            if kind is not None and region.sum() >= min_pixels:
                rows[kind].append(((frame.raw_depth[region] > 0).mean(), grey[region].mean()))
    summary = {}
    for kind, values in rows.items():
        values = np.array(values).reshape(-1, 2)
        summary[kind] = {"objects": len(values)}
        if len(values):
            summary[kind].update(with_depth_mean=float(values[:, 0].mean()),
                                 with_depth_quartiles=np.percentile(values[:, 0], [25, 50, 75]).round(3).tolist(),
                                 grey=float(values[:, 1].mean()))
    return summary


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--segmenter", default=str(REPO / "src/aispo/checkpoints/segmenter-tiny-synth"))
    parser.add_argument("--real", default=REAL, help="FORMAT:PATH of real frames with masks")
    parser.add_argument("--data", action="append", default=[], help="FORMAT:PATH of engine frames (repeatable)")
    parser.add_argument("--frames", type=int, default=100, help="engine frames per data set")
    parser.add_argument("--min-pixels", type=int, default=2000, help="smallest real region (native resolution)")
    parser.add_argument("--min-object-pixels", type=int, default=50, help="smallest engine object (240x320)")
    parser.add_argument("--flip-average", action=argparse.BooleanOptionalAction, default=True)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks/results/dark_objects.json")
    args = parser.parse_args(argv)
    load = os.getloadavg()
    predictor = MaskPredictor.from_pretrained(args.segmenter, flip_average=args.flip_average)
    real = open_data_spec(args.real)
    regions = {frame.source["id"]: false_positive_regions(predictor, frame, args.min_pixels)
               for frame in (real[i] for i in range(len(real)))}
    engine = {spec: engine_objects(spec, args.frames, args.min_object_pixels) for spec in args.data}
    for frame_id, found in regions.items():
        for r in found:
            print(f"{frame_id}: {r['pixels']} px at {r['centre_xy']}, {r['with_depth']:.0%} with depth, grey "
                  f"{r['grey']:.0f}, transparent {r['transparent_probability']:.2f}, darkened "
                  + ", ".join(f"x{k} {v:.2f}" for k, v in r["transparent_probability_darkened"].items()) + "; flat "
                  + ", ".join(f"{k} {v:.2f}" for k, v in r["transparent_probability_flat_grey"].items())
                  + f"; depth flattened {r['transparent_probability_depth_flattened']:.2f}; holes filled in the "
                  f"rim {r['transparent_probability_rim_holes_filled']:.2f}, inside "
                  f"{r['transparent_probability_interior_holes_filled']:.2f}")
    for spec, kinds in engine.items():
        for kind, s in kinds.items():
            if s["objects"]:
                print(f"{spec} {kind}: {s['objects']} objects, {s['with_depth_mean']:.0%} with depth, "
                      f"grey {s['grey']:.0f}")
    publish(record("dark_objects", load, segmenter=args.segmenter, flip_average=args.flip_average, real=args.real,
                   false_positive_regions=regions, engine=engine, frames=args.frames), args.json)


if __name__ == "__main__":
    main()
