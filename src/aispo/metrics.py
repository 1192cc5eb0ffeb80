"""Depth-completion metrics with the field's protocol: per image, then the mean over images.

For one image, over the pixels whose GT is finite, > 0 and inside [min_depth, max_depth] (and inside the
mask when one is given):
    rmse = sqrt(mean((p - g)^2)), mae = mean|p - g|  (metres),  rel = mean(|p - g| / g),
    delta_t = 100 * fraction with max(p / g, g / p) < t, for t = 1.05, 1.10, 1.25.
An image without such a pixel scores None and is skipped by `mean_over_images` (TransCG's code counts it
as a perfect score; that is a bug this module does not copy).

The named protocols fix the range and the evaluation resolution of the public benchmarks, so a table can say
which it used.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

METRIC_KEYS = ("rmse", "mae", "rel", "delta_105", "delta_110", "delta_125")
SILHOUETTE_KEYS = ("bleed", "erosion")
_THRESHOLDS = {"delta_105": 1.05, "delta_110": 1.10, "delta_125": 1.25}


@dataclass(frozen=True)
class Protocol:
    name: str
    min_depth: float
    max_depth: float
    eval_size: tuple[int, int] | None  # (W, H) the images are resized to (nearest) before scoring
    description: str


PROTOCOLS = {
    "transcg": Protocol("transcg", 0.3, 1.5, (320, 240),
                        "TransCG/DFNet: 320x240 nearest, GT clipped to [0.3, 1.5] m"),
    "cleargrasp": Protocol("cleargrasp", 1e-3, np.inf, (256, 144),
                           "ClearGrasp/LIDF: 256x144 nearest, GT > 0 (inside the transparent mask)"),
    "dreds": Protocol("dreds", 1e-3, np.inf, (224, 126),
                      "DREDS/SwinDRNet: 224x126 nearest (their 16:9 grid), GT > 0, NaN GT ignored"),
    "native": Protocol("native", 1e-3, np.inf, None, "input resolution, GT > 0"),
}


def get_protocol(name: str) -> Protocol:
    try:
        return PROTOCOLS[name]
    except KeyError:
        raise ValueError(f"unknown metric protocol '{name}' (known: {', '.join(PROTOCOLS)})") from None


def _as_array(name: str, x) -> np.ndarray:
    if hasattr(x, "detach"):
        x = x.detach().float().cpu().numpy()
    x = np.asarray(x)
    while x.ndim > 2 and x.shape[0] == 1:  # (1, 1, H, W) or (1, H, W) from a batch of one
        x = x[0]
    if x.ndim != 2:
        raise ValueError(f"{name}: expected one (H, W) image, got shape {x.shape}")
    return x


def depth_metrics(pred, gt, mask=None, *, min_depth: float, max_depth: float) -> dict[str, float] | None:
    """Metrics of one image. pred, gt: (H, W) metres (numpy or torch); mask: (H, W) bool or None.

    Returns a dict with METRIC_KEYS (delta in percent), or None when no pixel qualifies.
    """
    p = _as_array("pred", pred).astype(np.float64)
    g = _as_array("gt", gt).astype(np.float64)
    if p.shape != g.shape:
        raise ValueError(f"pred shape {p.shape} != gt shape {g.shape}")
    if not np.isfinite(p).all():
        raise ValueError(f"pred: contains {int((~np.isfinite(p)).sum())} NaN/inf value(s)")
    with np.errstate(invalid="ignore"):
        use = np.isfinite(g) & (g > 0) & (g >= min_depth) & (g <= max_depth)
    if mask is not None:
        m = _as_array("mask", mask)
        if m.shape != g.shape:
            raise ValueError(f"mask shape {m.shape} != gt shape {g.shape}")
        use &= m.astype(bool)
    if not use.any():
        return None
    p, g = p[use], g[use]
    err = np.abs(p - g)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.maximum(p / g, np.where(p > 0, g / p, np.inf))
    out = {
        "rmse": float(np.sqrt(np.mean(err**2))),
        "mae": float(np.mean(err)),
        "rel": float(np.mean(err / g)),
    }
    for key, t in _THRESHOLDS.items():
        out[key] = float(100.0 * np.mean(ratio < t))
    return out


def mean_over_images(results: list[dict[str, float] | None],
                     keys: tuple[str, ...] = METRIC_KEYS) -> dict[str, float] | None:
    """The mean of per-image metrics (`keys` of each), skipping images that scored None; None if all did."""
    kept = [r for r in results if r is not None]
    if not kept:
        return None
    return {key: float(np.mean([r[key] for r in kept])) for key in keys}


def _resize_nearest(x: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    if x.shape[::-1] == tuple(size):
        return x
    dtype = x.dtype
    is_bool = dtype == np.bool_
    src = x.astype(np.uint8) if is_bool else x.astype(np.float32)
    out = cv2.resize(src, size, interpolation=cv2.INTER_NEAREST)
    return out.astype(bool) if is_bool else out


def frame_metrics(pred, gt, mask, protocol: str | Protocol = "native") -> dict[str, dict | None]:
    """Object-pixel and whole-image metrics of one frame under a named protocol: {"object": ..., "all": ...}."""
    proto = get_protocol(protocol) if isinstance(protocol, str) else protocol
    p, g = _as_array("pred", pred), _as_array("gt", gt)
    m = _as_array("mask", mask).astype(bool) if mask is not None else None
    if proto.eval_size is not None:
        p, g = _resize_nearest(p, proto.eval_size), _resize_nearest(g, proto.eval_size)
        m = _resize_nearest(m, proto.eval_size) if m is not None else None
    kw = {"min_depth": proto.min_depth, "max_depth": proto.max_depth}
    return {
        "object": depth_metrics(p, g, m, **kw) if m is not None else None,
        "all": depth_metrics(p, g, None, **kw),
    }


# -- masks -------------------------------------------------------------------------------------------------
def mask_iou(pred, gt) -> float:
    """Intersection over union of two (H, W) masks; 1.0 when both are empty (nothing to find, nothing found)."""
    p, g = _as_array("pred", pred).astype(bool), _as_array("gt", gt).astype(bool)
    if p.shape != g.shape:
        raise ValueError(f"pred: shape {p.shape} does not match gt {g.shape}")
    union = np.logical_or(p, g).sum()
    return 1.0 if union == 0 else float(np.logical_and(p, g).sum() / union)


def _boundary(mask: np.ndarray) -> np.ndarray:
    m = mask.astype(np.uint8)
    return (m - cv2.erode(m, np.ones((3, 3), np.uint8), borderType=cv2.BORDER_CONSTANT, borderValue=0)) > 0


def boundary_f_score(pred, gt, tolerance: float | None = None) -> float:
    """The boundary F-measure of DAVIS (Perazzi et al. 2016): precision and recall of the predicted mask's
    boundary pixels within `tolerance` pixels of the true boundary (default 0.8 % of the image diagonal, as
    DAVIS), and their harmonic mean. 1.0 when both masks are empty."""
    p, g = _as_array("pred", pred).astype(bool), _as_array("gt", gt).astype(bool)
    if p.shape != g.shape:
        raise ValueError(f"pred: shape {p.shape} does not match gt {g.shape}")
    if tolerance is None:
        tolerance = max(1.0, round(0.008 * float(np.hypot(*p.shape))))
    bp, bg = _boundary(p), _boundary(g)
    if not bp.any() and not bg.any():
        return 1.0
    if not bp.any() or not bg.any():
        return 0.0
    # distance of every pixel to the nearest boundary pixel of the other mask
    to_gt = cv2.distanceTransform((~bg).astype(np.uint8), cv2.DIST_L2, 5)
    to_pred = cv2.distanceTransform((~bp).astype(np.uint8), cv2.DIST_L2, 5)
    precision = float((to_gt[bp] <= tolerance).mean())
    recall = float((to_pred[bg] <= tolerance).mean())
    return 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)


def silhouette_errors(pred, gt, mask, *, width: int = 2, tolerance_m: float = 0.01, min_depth: float = 1e-3,
                      max_depth: float = np.inf) -> dict[str, float] | None:
    """Where the completed objects end against where they truly end: the two errors a grasp planner feels.

    pred, gt: (H, W) metres; mask: (H, W) bool, the objects. Two bands `width` pixels wide along the mask's
    outline (the image's own edge is not an outline: an object cut by it keeps its pixels there):
        bleed   = percent of the pixels just outside the mask whose depth is more than `tolerance_m` nearer the
                  camera than the truth: the object spills onto its background and looks wider;
        erosion = percent of the mask's pixels next to its edge whose depth is more than `tolerance_m` farther
                  than the truth, or missing: the object's rim falls to the background and looks narrower.
    Object MAE mixes both with the error inside; a planner that opens too wide needs the first to fall, one whose
    fingers land on the rim the second. Pixels with GT outside [min_depth, max_depth] do not count. None when
    either band has no such pixel.
    """
    p = _as_array("pred", pred).astype(np.float64)
    g = _as_array("gt", gt).astype(np.float64)
    m = _as_array("mask", mask).astype(bool)
    if p.shape != g.shape or m.shape != g.shape:
        raise ValueError(f"pred {p.shape}, gt {g.shape} and mask {m.shape} must be one (H, W) shape")
    if width < 1:
        raise ValueError(f"width: expected >= 1 pixel, got {width}")
    if not np.isfinite(p).all():
        raise ValueError(f"pred: contains {int((~np.isfinite(p)).sum())} NaN/inf value(s)")
    import torch  # imported here: the other metrics need numpy only

    from .losses import silhouette_band  # the training loss's band: one definition of "next to the outline"

    band = silhouette_band(torch.from_numpy(m)[None, None], width)[0, 0].numpy()
    outer, inner = band & ~m, band & m
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(g) & (g > 0) & (g >= min_depth) & (g <= max_depth)
    outer, inner = outer & valid, inner & valid
    if not outer.any() or not inner.any():
        return None
    nearer = (p > 0) & (g - p > tolerance_m)
    farther = (p <= 0) | (p - g > tolerance_m)
    return {"bleed": float(100.0 * nearer[outer].mean()), "erosion": float(100.0 * farther[inner].mean())}
