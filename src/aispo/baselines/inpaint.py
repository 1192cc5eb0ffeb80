"""The classical baseline: OpenCV inpainting of the object mask and the sensor's holes."""

from __future__ import annotations

from functools import partial

import cv2
import numpy as np

# Inpainting runs on uint16 in units of 0.1 mm (up to 6.5 m): OpenCV's Telea on float32 overshoots wildly
# (values of -1.3 m and 2.7 m in a 0.4-0.9 m scene, seen with opencv 4.14); on 16-bit it behaves.
_UNITS_PER_M = 10_000.0


def inpaint_depth(raw_depth: np.ndarray, mask: np.ndarray | None = None, radius: int = 5,
                  method: str = "ns") -> np.ndarray:
    """Fill `mask` and every missing pixel (raw == 0) of an (H, W) float32 metre depth from its surroundings.

    The object pixels are replaced even where the sensor reported something, because on glass that value is
    usually the table behind it. Works at the input's own resolution (inpainting at a lower one and upsampling
    is measurably worse). Returns (H, W) float32 metres; all zeros if the image has no valid pixel at all.
    """
    methods = {"telea": cv2.INPAINT_TELEA, "ns": cv2.INPAINT_NS}
    if method not in methods:
        raise ValueError(f"method: expected one of {sorted(methods)}, got {method!r}")
    raw = np.asarray(raw_depth, dtype=np.float32)
    if raw.ndim != 2:
        raise ValueError(f"raw_depth: expected (H, W), got shape {raw.shape}")
    if not np.isfinite(raw).all():
        raise ValueError("raw_depth: contains NaN/inf; use 0 for missing depth")
    holes = raw <= 0
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != raw.shape:
            raise ValueError(f"mask: shape {mask.shape} does not match raw_depth {raw.shape}")
        holes |= mask
    if holes.all():
        return np.zeros_like(raw)
    if not holes.any():
        return raw.copy()
    return _inpaint(raw, holes, radius, methods[method])


def _inpaint(raw: np.ndarray, holes: np.ndarray, radius: int, method: int) -> np.ndarray:
    units = np.round(np.clip(np.where(holes, 0, raw), 0, 65535 / _UNITS_PER_M) * _UNITS_PER_M).astype(np.uint16)
    filled = cv2.inpaint(units, holes.astype(np.uint8), radius, method)
    return (filled.astype(np.float32) / np.float32(_UNITS_PER_M)).astype(np.float32)


def inpaint_near_side(raw_depth: np.ndarray, mask: np.ndarray | None, near_percentile: float = 30.0,
                      behind: float = 0.08, ring_px: int | None = None) -> np.ndarray:
    """`inpaint_depth`, except that each object of `mask` is filled from the near side of its surroundings.

    An object stands in front of what is seen around its outline: the wall beyond a bottle's neck, or the far
    end of the table, can be metres behind it, and plain inpainting carries that depth into the object (a
    synthetic bottle against a wall 2 m behind it got 2.6 m at its neck). Here each object (a connected
    component of `mask`) is inpainted on its own, from the measured pixels near it that lie no more than
    `behind` (relative) beyond the `near_percentile` of the measured depth on a ring of `ring_px` pixels
    around it (default 1/60 of the image's short side); sources are taken from three rings out. Everything
    outside the mask is `inpaint_depth`'s. raw_depth (H, W) float32 metres, mask (H, W) bool -> (H, W) float32.
    """
    plain = inpaint_depth(raw_depth, mask)
    if mask is None or not np.any(mask):
        return plain
    raw, mask = np.asarray(raw_depth, dtype=np.float32), np.asarray(mask, dtype=bool)
    ring_px = ring_px or max(2, round(min(raw.shape) / 60))
    ring_kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * ring_px + 1,) * 2)
    count, labels, boxes, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    out = plain.copy()
    for i in range(1, count):
        window = _around(boxes[i], 3 * ring_px, raw.shape)
        obj = labels[window] == i
        measured = (raw[window] > 0) & ~mask[window]
        ring = measured & (cv2.dilate(obj.astype(np.uint8), ring_kernel) > 0)
        if ring.sum() < 5:  # nothing measured around it: the plain fill it is
            continue
        limit = np.percentile(raw[window][ring], near_percentile) * (1 + behind)
        sources = measured & (raw[window] <= limit)
        out[window][obj] = _inpaint(raw[window], ~sources, 5, cv2.INPAINT_NS)[obj]
    return out


# The hole fills the input pipeline hands a network whose `model.input.fill` names one of them (config.INPUT_FILLS
# other than "push_pull", which the network computes itself); the two near-side fills differ in `behind`.
PIPELINE_FILLS = {
    "inpaint": inpaint_depth,
    "inpaint_near": partial(inpaint_near_side, behind=0.08),
    "inpaint_near_tight": partial(inpaint_near_side, behind=0.04),
}


def pipeline_fill(kind: str, raw_depth: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The fill `PIPELINE_FILLS[kind]` of an (H, W) float32 metre depth and (H, W) bool mask."""
    if kind not in PIPELINE_FILLS:
        raise ValueError(f"fill: the input pipeline computes one of {sorted(PIPELINE_FILLS)}, got {kind!r}")
    return PIPELINE_FILLS[kind](raw_depth, mask)


def _around(box: np.ndarray, margin: int, shape: tuple[int, int]) -> tuple[slice, slice]:
    """The slices of a connected component's box (x, y, w, h, area) grown by `margin`, inside the image."""
    x, y, w, h = (int(v) for v in box[:4])
    return (slice(max(0, y - margin), min(shape[0], y + h + margin)),
            slice(max(0, x - margin), min(shape[1], x + w + margin)))
