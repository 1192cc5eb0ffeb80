"""How close the simulated raw depth is to a real sensor's: statistics and a side-by-side picture.

    python -m aispo.synth.realism --synthetic OUT --real ../shared/realdata/cleargrasp-real-d435 \\
        [--json results.json] [--figure picture.png]

Statistics are those of `aispo data stats` (pooled per material class), plus what the engine's targets are
stated in: the per-frame spread of the transparent numbers, diffuse surfaces at 0.5-1 m (objects alone,
and objects with the table and wall), and every class by GT distance.
"""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import cv2
import numpy as np

from aispo.data.io import write_image
from aispo.data.record import Frame
from aispo.data.stats import CLASSES, Counts, frame_counts, pixel_classes, summarise

BAND_M = (0.5, 1.0)
# A frame whose raw depth covers less than this share of the pixels with ground truth has, for a network, no
# depth at all: no real RealSense frame of a lit table does that (the engine's did, from a wall between the IR
# cameras or a lamp that set the IR exposure; docs/data-engine.md).
DEPTHLESS_BELOW = 0.1
DISTANCE_EDGES_M = (0.3, 0.5, 0.75, 1.0, 1.5, 3.0)


def dataset_statistics(frames: list[Frame]) -> dict:
    """Pooled per-class stats, per-frame transparent spread, diffuse stats inside BAND_M, and the frames whose
    raw depth covers less than DEPTHLESS_BELOW of their pixels with ground truth (`depthless_frames`, ids)."""
    total = {name: Counts() for name in CLASSES}
    per_frame = []
    depthless = []
    band = {"diffuse_objects": Counts(), "diffuse_objects_and_background": Counts()}
    edges = DISTANCE_EDGES_M
    ranges = [f"{lo}-{hi} m" for lo, hi in pairwise(edges)]
    by_distance = {name: {r: Counts() for r in ranges} for name in CLASSES}
    for index, frame in enumerate(frames):
        counts = frame_counts(frame)
        for name in CLASSES:
            total[name].merge(counts[name])
        if counts["transparent"].n:
            per_frame.append(counts["transparent"].summary())
        seen = frame.gt_depth > 0
        if seen.any() and (frame.raw_depth[seen] > 0).mean() < DEPTHLESS_BELOW:
            depthless.append(str(frame.source.get("id", index)))
        classes = pixel_classes(frame)
        for name, pixels in classes.items():
            for r, (lo, hi) in zip(ranges, pairwise(edges)):
                keep = pixels & (frame.gt_depth >= lo) & (frame.gt_depth < hi)
                by_distance[name][r].add(frame.raw_depth[keep], frame.gt_depth[keep])
        near = (frame.gt_depth >= BAND_M[0]) & (frame.gt_depth <= BAND_M[1])
        for key, pixels in (("diffuse_objects", classes["diffuse"]),
                            ("diffuse_objects_and_background", classes["diffuse"] | classes["background"])):
            keep = pixels & near
            band[key].add(frame.raw_depth[keep], frame.gt_depth[keep])
    spread = {}
    for key in ("missing_fraction", "mae_present_m"):
        values = np.array([f[key] for f in per_frame if f[key] is not None], float)
        if len(values):
            spread[key] = {"p10": float(np.percentile(values, 10)), "median": float(np.median(values)),
                           "p90": float(np.percentile(values, 90)), "min": float(values.min()),
                           "max": float(values.max())}
    return {"frames": len(frames), "depthless_frames": depthless, "pooled": summarise(total),
            "transparent_per_frame": {"frames_with_transparent": len(per_frame), **spread},
            "diffuse_0.5_to_1m": {k: v.summary() for k, v in band.items()},
            "by_distance": {name: {r: c.summary() for r, c in rows.items()} for name, rows in by_distance.items()}}


def _depth_colour(depth: np.ndarray, lo: float, hi: float) -> np.ndarray:
    scaled = np.clip((depth - lo) / max(hi - lo, 1e-6) * 255, 0, 255).astype(np.uint8)
    image = cv2.applyColorMap(scaled, cv2.COLORMAP_TURBO)[..., ::-1].copy()
    image[depth <= 0] = 0
    return image


def _error_colour(raw: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """|raw - GT| from 0 (black) to 5 cm (white-hot); missing raw depth in blue, no GT in grey."""
    error = np.clip(np.abs(raw - gt) / 0.05 * 255, 0, 255).astype(np.uint8)
    image = cv2.applyColorMap(error, cv2.COLORMAP_INFERNO)[..., ::-1].copy()
    image[raw <= 0] = (40, 90, 255)
    image[gt <= 0] = (128, 128, 128)
    return image


def frame_row(frame: Frame, height: int = 192) -> np.ndarray:
    """RGB | GT | raw | error for one frame, each `height` pixels tall, (height, 4*w, 3) uint8 RGB."""
    gt, raw = frame.gt_depth, frame.raw_depth
    valid = gt[gt > 0]
    lo, hi = (np.percentile(valid, 2), np.percentile(valid, 98)) if len(valid) else (0.0, 1.0)
    tiles = [frame.rgb, _depth_colour(gt, lo, hi), _depth_colour(raw, lo, hi), _error_colour(raw, gt)]
    h, w = gt.shape
    width = round(w * height / h)
    tiles = [cv2.resize(t, (width, height), interpolation=cv2.INTER_NEAREST) for t in tiles]
    row = np.concatenate(tiles, axis=1)
    outline = cv2.resize(frame.mask.astype(np.uint8), (width, height), interpolation=cv2.INTER_NEAREST)
    contours, _ = cv2.findContours(outline, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    for k in range(1, 4):  # the non-Lambertian outline on the depth tiles
        cv2.drawContours(row[:, k * width:(k + 1) * width], contours, -1, (255, 255, 255), 1)
    return row


def _label(text: str, width: int, height: int = 22) -> np.ndarray:
    strip = np.full((height, width, 3), 255, np.uint8)
    cv2.putText(strip, text, (4, height - 7), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return strip


def figure(synthetic: list[Frame], real: list[Frame], path: Path, height: int = 160) -> None:
    """Rows of RGB | GT | raw | error: the synthetic frames, then the real ones, each row labelled."""
    rows = [frame_row(f, height) for f in synthetic + real]
    width = max(r.shape[1] for r in rows)
    names = [f"synthetic (aispo synth), frame {f.source.get('id', '')}" for f in synthetic]
    names += [f"real RealSense D435 (ClearGrasp), frame {f.source.get('id', '')}" for f in real]
    header = _label("RGB | ground truth | raw depth (same colour scale) | |raw - GT|: black 0 .. white 5 cm, "
                    "blue = missing, grey = no GT; outline = transparent/specular", width)
    parts = [header]
    for name, row in zip(names, rows):
        parts += [_label(name, width), np.pad(row, ((0, 4), (0, width - row.shape[1]), (0, 0)), constant_values=255)]
    image = np.concatenate(parts, axis=0)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_image(path, image[..., ::-1], [cv2.IMWRITE_PNG_COMPRESSION, 9])


def pick_examples(frames: list[Frame], count: int) -> list[Frame]:
    """`count` frames spread over the ranking by non-Lambertian area (the largest, then typical ones)."""
    order = sorted(range(len(frames)), key=lambda i: -int(frames[i].mask.sum()))
    picks = [order[int(k * len(order) / (2 * count))] for k in range(count)]
    return [frames[i] for i in picks]
