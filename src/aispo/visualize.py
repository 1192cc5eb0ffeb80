"""Previews a person can read: RGB, the depth maps on one colour scale with a colour bar in metres, the error
against ground truth (when there is one) with its own bar in millimetres, the pixels the completion changed,
the network's confidence (when it has a confidence head), and the mask with where it came from. Drawn with
matplotlib (Agg, no display), returned as an RGB image.
"""

from __future__ import annotations

import numpy as np

HOLE_COLOUR = "magenta"  # no depth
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


def _shrink(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """An image (area average) or a depth/error map (nearest: no blend of a hole with its neighbours) at
    `size` (W, H) when it is larger."""
    import cv2

    if image.shape[1] <= size[0] and image.shape[0] <= size[1]:
        return image
    interpolation = cv2.INTER_AREA if image.ndim == 3 else cv2.INTER_NEAREST
    return cv2.resize(image, size, interpolation=interpolation)


def preview(rgb: np.ndarray, panels: dict[str, np.ndarray], mask: np.ndarray | None = None,
            gt: np.ndarray | None = None, changed: np.ndarray | None = None, mask_label: str = "mask",
            confidence: np.ndarray | None = None, height: int = 360) -> np.ndarray:
    """rgb (H, W, 3) uint8 and named (H, W) depth maps in metres (0 = missing, drawn magenta) -> one
    `(height, W', 3)` uint8 image: RGB | depth panels [| ground truth | |error| vs the last panel] [| changed]
    [| confidence (H, W) in [0, 1]] [| mask]. Depth panels share one scale (near = red)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    depths = dict(panels)
    if gt is not None:
        depths["ground truth"] = gt
    lo, hi = depth_range(*depths.values())
    h, w = rgb.shape[:2]
    tiles: list[tuple[str, str, np.ndarray]] = [("rgb", "image", rgb)]
    tiles += [(name, "depth", d) for name, d in depths.items()]
    if gt is not None and panels:
        last_name, last = list(panels.items())[-1]
        error = np.where((gt > 0) & (last > 0), np.abs(last - gt) * 1000, np.nan)
        tiles.append((f"|{last_name} - gt| mm", "error", error))
    if changed is not None:
        tiles.append((f"changed ({changed.mean():.0%})", "image", _tint(rgb, changed, CHANGED_COLOUR)))
    if confidence is not None:
        tiles.append(("confidence (dark 0, yellow 1)", "confidence", confidence))
    if mask is not None:
        tiles.append((mask_label, "image", _tint(rgb, mask, MASK_COLOUR)))

    dpi, top, bottom = 100, 0.90, 0.03
    panel_w = height * (top - bottom) / dpi * w / h  # inches: the panels fill the height under their titles
    bar, label = 0.12, 0.55  # inches of colour bar, and of its ticks and label
    scales = 1 + (gt is not None and bool(panels))
    width = panel_w * len(tiles) * 1.02 + (bar + label) * scales + 0.1
    figure = Figure(figsize=(width, height / dpi), dpi=dpi)
    FigureCanvasAgg(figure)
    ratios = [panel_w] * len(tiles) + [bar, label] * scales
    axes = figure.subplots(1, len(ratios), gridspec_kw={"width_ratios": ratios, "wspace": 0.02})
    figure.subplots_adjust(left=0.002, right=0.998, top=top, bottom=bottom)
    # Maps go to the figure at about the size they are drawn: matplotlib's own resampling of a 1280x720 map
    # into a 300-pixel panel costs more than the rest of the figure.
    size = (max(1, round(panel_w * dpi)), max(1, round(height * (top - bottom))))
    tiles = [(title, kind, _shrink(image, size)) for title, kind, image in tiles]
    cmap = matplotlib.colormaps["turbo_r"].with_extremes(bad=HOLE_COLOUR)
    depth_image = error_image = None
    for ax, (title, kind, image) in zip(axes, tiles):
        ax.set_axis_off()
        ax.set_title(title, fontsize=9)
        if kind == "image":
            ax.imshow(image)
        elif kind == "depth":
            depth_image = ax.imshow(np.ma.masked_less_equal(image, 0), cmap=cmap, vmin=lo, vmax=hi)
        elif kind == "confidence":
            ax.imshow(image, cmap="viridis", vmin=0.0, vmax=1.0)
        else:
            top = float(np.nanpercentile(error, 99)) if np.isfinite(error).any() else 1.0
            error_image = ax.imshow(error, cmap=matplotlib.colormaps["magma"].with_extremes(bad="black"), vmin=0,
                                    vmax=max(top, 1.0))
    extra = axes[len(tiles):]
    for ax in extra[1::2]:  # room for the bar's ticks and label
        ax.set_axis_off()
    if depth_image is not None:
        figure.colorbar(depth_image, cax=extra[0], label="depth (m)")
    if error_image is not None and scales == 2:
        figure.colorbar(error_image, cax=extra[2], label="error (mm)")
    for cax in extra[0::2]:
        cax.tick_params(labelsize=7)
        cax.yaxis.label.set_size(8)
    figure.canvas.draw()
    return np.asarray(figure.canvas.buffer_rgba())[..., :3].copy()
