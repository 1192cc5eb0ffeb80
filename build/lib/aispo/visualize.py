"""Side-by-side previews of depth maps: one colour scale for every panel, missing depth marked."""

from __future__ import annotations

import cv2
import numpy as np

HOLE_COLOUR = (255, 0, 255)  # magenta: no depth
MASK_COLOUR = (0, 200, 255)


def colourise(depth: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """(H, W) metres -> (H, W, 3) uint8 RGB (turbo, near = red), pixels without depth in magenta."""
    scaled = np.clip((depth - lo) / max(hi - lo, 1e-6), 0, 1)
    colour = cv2.applyColorMap(((1 - scaled) * 255).astype(np.uint8), cv2.COLORMAP_TURBO)
    colour = cv2.cvtColor(colour, cv2.COLOR_BGR2RGB)
    colour[~(depth > 0)] = HOLE_COLOUR
    return colour


def depth_range(*depths: np.ndarray) -> tuple[float, float]:
    """A shared range from the 1st to 99th percentile of all valid pixels."""
    values = np.concatenate([d[d > 0].ravel() for d in depths if d is not None])
    if values.size == 0:
        return 0.0, 1.0
    return float(np.percentile(values, 1)), float(np.percentile(values, 99))


def preview(rgb: np.ndarray, panels: dict[str, np.ndarray], mask: np.ndarray | None = None,
            height: int = 360) -> np.ndarray:
    """RGB | each depth panel | mask, resized to `height` rows, labelled, on one depth colour scale."""
    lo, hi = depth_range(*panels.values())
    h, w = rgb.shape[:2]
    width = int(round(w * height / h))
    tiles = [("rgb", rgb)] + [(name, colourise(d, lo, hi)) for name, d in panels.items()]
    if mask is not None:
        overlay = rgb.copy()
        overlay[mask] = (0.4 * overlay[mask] + 0.6 * np.array(MASK_COLOUR)).astype(np.uint8)
        tiles.append(("mask", overlay))
    out = []
    for name, tile in tiles:
        tile = cv2.resize(tile, (width, height), interpolation=cv2.INTER_AREA)
        cv2.putText(tile, name, (8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (255, 255, 255), 2, cv2.LINE_AA)
        out.append(tile)
    strip = np.concatenate(out, axis=1)
    cv2.putText(strip, f"depth {lo:.2f}-{hi:.2f} m (red near, magenta missing)", (8, height - 10),
                cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1, cv2.LINE_AA)
    return strip
