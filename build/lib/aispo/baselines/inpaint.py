"""The classical baseline: OpenCV inpainting of the object mask and the sensor's holes."""

from __future__ import annotations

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
    units = np.round(np.clip(np.where(holes, 0, raw), 0, 65535 / _UNITS_PER_M) * _UNITS_PER_M).astype(np.uint16)
    filled = cv2.inpaint(units, holes.astype(np.uint8), radius, methods[method])
    return (filled.astype(np.float32) / np.float32(_UNITS_PER_M)).astype(np.float32)
