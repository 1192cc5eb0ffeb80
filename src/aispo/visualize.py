"""Previews a person can read: RGB, the depth maps on one colour scale with a colour bar in metres, the error
against ground truth (when there is one) with its own bar in millimetres, the pixels the completion changed,
the network's confidence (when it has a confidence head), and the mask with where it came from. Drawn with
OpenCV into one RGB image: a matplotlib figure looked the same and cost a second per frame (its import and its
layout), most of `aispo complete`'s time on a 1280x720 frame.
"""

from __future__ import annotations

import numpy as np

MASK_COLOUR = np.array([0, 200, 255])
CHANGED_COLOUR = np.array([255, 60, 200])


def depth_range(*depths: np.ndarray | None) -> tuple[float, float]:
    """A shared range from the 1st to 99th percentile of all valid pixels."""
    values = np.concatenate([d[d > 0].ravel() for d in depths if d is not None] or [np.zeros(0)])
    if values.size == 0:
        return 0.0, 1.0
    lo, hi = float(np.percentile(values, 1)), float(np.percentile(values, 99))
    return lo, max(hi, lo + 1e-3)


def colour_depth(depth: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """(H, W) metres -> (H, W, 3) uint8 RGB on the previews' scale (turbo, near = red), no depth in magenta: for
    picture grids of many frames, where a matplotlib figure per tile would cost more than the frames."""
    import cv2

    scaled = np.clip((hi - depth) / max(hi - lo, 1e-6) * 255, 0, 255).astype(np.uint8)
    image = cv2.cvtColor(cv2.applyColorMap(scaled, cv2.COLORMAP_TURBO), cv2.COLOR_BGR2RGB)
    image[~(depth > 0)] = (255, 0, 255)
    return image


def _tint(rgb: np.ndarray, where: np.ndarray, colour: np.ndarray) -> np.ndarray:
    out = rgb.copy()
    out[where] = (0.4 * out[where] + 0.6 * colour).astype(np.uint8)
    return out


def preview(rgb: np.ndarray, panels: dict[str, np.ndarray], mask: np.ndarray | None = None,
            gt: np.ndarray | None = None, changed: np.ndarray | None = None, mask_label: str = "mask",
            confidence: np.ndarray | None = None, height: int = 360) -> np.ndarray:
    """rgb (H, W, 3) uint8 and named (H, W) depth maps in metres (0 = missing, drawn magenta) -> one
    `(height, W', 3)` uint8 image: RGB | depth panels [| ground truth | |error| vs the last panel] [| changed]
    [| confidence (H, W) in [0, 1]] [| mask], then the colour bars. Depth panels share one scale (near = red)."""
    depths = dict(panels)
    if gt is not None:
        depths["ground truth"] = gt
    lo, hi = depth_range(*depths.values())
    tiles = [("rgb", rgb, False)] + [(name, colour_depth(d, lo, hi), True) for name, d in depths.items()]
    bars = [("m", lo, hi, colour_depth(np.linspace(hi, lo, 256, dtype=np.float32)[:, None], lo, hi))]
    if gt is not None and panels:
        last_name, last = list(panels.items())[-1]
        error = np.where((gt > 0) & (last > 0), np.abs(last - gt) * 1000, np.nan)
        top = max(float(np.nanpercentile(error, 99)) if np.isfinite(error).any() else 1.0, 1.0)
        tiles.append((f"|{last_name} - gt| mm", _colour_map(error, 0.0, top, "MAGMA"), True))
        bars.append(("mm", 0.0, top, _colour_map(np.linspace(top, 0, 256)[:, None], 0.0, top, "MAGMA")))
    if changed is not None:
        tiles.append((f"changed ({changed.mean():.0%})", _tint(rgb, changed, CHANGED_COLOUR), False))
    if confidence is not None:
        tiles.append(("confidence (dark 0, yellow 1)", _colour_map(confidence, 0.0, 1.0, "VIRIDIS"), True))
    if mask is not None:
        tiles.append((mask_label, _tint(rgb, mask, MASK_COLOUR), False))
    return _compose(tiles, bars, rgb.shape[:2], height)


def _colour_map(values: np.ndarray, lo: float, hi: float, name: str) -> np.ndarray:
    """(H, W) values -> (H, W, 3) uint8 RGB on OpenCV's colour map `name`, lo dark; NaN black."""
    import cv2

    finite = np.isfinite(values)
    scaled = np.clip((np.where(finite, values, lo) - lo) / max(hi - lo, 1e-6) * 255, 0, 255).astype(np.uint8)
    image = cv2.cvtColor(cv2.applyColorMap(scaled, getattr(cv2, f"COLORMAP_{name}")), cv2.COLOR_BGR2RGB)
    image[~finite] = 0
    return image


def _compose(tiles: list[tuple[str, np.ndarray, bool]], bars: list[tuple[str, float, float, np.ndarray]],
             frame: tuple[int, int], height: int) -> np.ndarray:
    """Tiles (title, RGB image, is a coloured map) side by side under their titles, every one at the frame's
    aspect, then each colour bar with its ticks, on white."""
    import cv2

    unit = height / 360  # sizes below are pixels of a 360-pixel-high preview
    title_h, margin, gap = round(26 * unit), max(1, round(6 * unit)), max(1, round(4 * unit))
    tile_h = height - title_h - margin
    tile_w = max(1, round(tile_h * frame[1] / frame[0]))
    bar_w, tick_w = max(2, round(12 * unit)), round(44 * unit)
    width = len(tiles) * (tile_w + gap) + len(bars) * (bar_w + tick_w + gap) + gap
    canvas = np.full((height, width, 3), 255, np.uint8)
    font, scale = cv2.FONT_HERSHEY_SIMPLEX, 0.45 * unit
    x = gap
    for title, image, is_map in tiles:
        # Pictures are area-averaged; a coloured map is sampled (nearest), so that a hole never blends into
        # its neighbours' colours.
        interpolation = cv2.INTER_NEAREST if is_map else cv2.INTER_AREA
        canvas[title_h:title_h + tile_h, x:x + tile_w] = cv2.resize(image, (tile_w, tile_h),
                                                                    interpolation=interpolation)
        _text(canvas, title, x + tile_w / 2, title_h - round(8 * unit), scale, tile_w)
        x += tile_w + gap
    for label, lo, hi, strip in bars:
        canvas[title_h:title_h + tile_h, x:x + bar_w] = cv2.resize(strip, (bar_w, tile_h),
                                                                   interpolation=cv2.INTER_LINEAR)
        _text(canvas, label, x + bar_w / 2, title_h - round(8 * unit), scale, bar_w + tick_w)
        for value in np.linspace(lo, hi, 5):
            y = title_h + round((hi - value) / max(hi - lo, 1e-9) * (tile_h - 1))
            canvas[y, x + bar_w:x + bar_w + round(3 * unit) + 1] = 0
            tick = f"{value:.2f}" if label == "m" else f"{value:.0f}"
            cv2.putText(canvas, tick, (x + bar_w + round(5 * unit), min(max(y + round(4 * unit), title_h + 8),
                                                                       height - 2)),
                        font, 0.8 * scale, (0, 0, 0), 1, cv2.LINE_AA)
        x += bar_w + tick_w + gap
    return canvas


def _text(canvas: np.ndarray, text: str, centre_x: float, baseline: int, scale: float, room: int) -> None:
    """Black text centred at centre_x, made smaller until it fits `room` pixels."""
    import cv2

    font = cv2.FONT_HERSHEY_SIMPLEX
    (w, _), _ = cv2.getTextSize(text, font, scale, 1)
    if w > room:
        scale *= room / w
        (w, _), _ = cv2.getTextSize(text, font, scale, 1)
    cv2.putText(canvas, text, (round(centre_x - w / 2), baseline), font, scale, (0, 0, 0), 1, cv2.LINE_AA)
