"""The surface the objects stand on bounds their depth: a glass on a table is in front of the table.

    plane = fit_support_plane(raw_depth, mask)                  # the dominant plane of the measured depth
    depth = bound_by_support_plane(depth, raw_depth, mask)      # each touching object capped at the plane

For a pinhole camera a plane's inverse depth is affine in the pixel coordinates (1/z = a u + b v + c: from
n·X + d = 0 with X = z K⁻¹ (u, v, 1)), so the plane is found without intrinsics, by RANSAC on the measured
pixels outside the mask. An object is capped only where its surroundings lie on that plane and none of them lie
behind it: one that does not touch it (an object held up) or that stands beyond the plane's edge (a cup on the
floor seen past the table, whose surroundings include floor behind the table's extended plane) is left as the
network made it.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class SupportPlane:
    coefficients: tuple[float, float, float]  # a, b, c of 1/z = a u + b v + c (u right, v down, pixels)
    inlier_share: float  # of the measured pixels outside the mask within the tolerance

    def depth(self, shape: tuple[int, int], origin: tuple[int, int] = (0, 0)) -> np.ndarray:
        """(h, w) float32 metres at which each pixel's ray meets the plane, for the window of `shape` whose top-left
        pixel is `origin` (row, column); inf where the ray never does (the plane seen edge-on or behind)."""
        a, b, c = self.coefficients
        v, u = np.mgrid[origin[0]: origin[0] + shape[0], origin[1]: origin[1] + shape[1]]
        inverse = a * u + b * v + c
        with np.errstate(divide="ignore"):
            return np.where(inverse > 1e-6, 1 / inverse, np.inf).astype(np.float32)


def _checked(name: str, array: np.ndarray, shape: tuple[int, ...] | None = None) -> np.ndarray:
    array = np.asarray(array)
    if array.ndim != 2 or (shape is not None and array.shape != shape):
        raise ValueError(f"{name}: expected (H, W){f' = {shape}' if shape else ''}, got shape {array.shape}")
    return array


def fit_support_plane(raw_depth: np.ndarray, mask: np.ndarray, tolerance: float = 0.01, iterations: int = 200,
                      max_points: int = 6000, min_share: float = 0.3, seed: int = 0) -> SupportPlane | None:
    """raw_depth (H, W) metres (0 = missing), mask (H, W) bool -> the plane through the most measured pixels
    outside the mask, within `tolerance` of their depth (relative: 1 % is 5 mm at 0.5 m, as a stereo camera's
    error grows with distance); None when it holds fewer than `min_share` of them or too few are measured."""
    raw = _checked("raw_depth", raw_depth)
    mask = _checked("mask", mask, raw.shape).astype(bool)
    v, u = np.nonzero((raw > 0) & np.isfinite(raw) & ~mask)
    if len(u) < 50:
        return None
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(u), min(max_points, len(u)), replace=False)
    design = np.stack([u[pick], v[pick], np.ones(len(pick))], axis=1).astype(np.float64)
    z = raw[v[pick], u[pick]].astype(np.float64)
    best, best_count = None, 0
    for _ in range(iterations):
        three = rng.choice(len(z), 3, replace=False)
        try:
            coefficients = np.linalg.solve(design[three], 1 / z[three])
        except np.linalg.LinAlgError:  # three collinear pixels
            continue
        inliers = np.abs(z * (design @ coefficients) - 1) < tolerance  # |z / z_plane - 1|, to first order
        if inliers.sum() > best_count:
            best, best_count = inliers, int(inliers.sum())
    if best is None or best_count < max(3, min_share * len(z)):
        return None
    refit = np.linalg.lstsq(design[best], 1 / z[best], rcond=None)[0]  # least squares on the inliers
    return SupportPlane(tuple(float(x) for x in refit), best_count / len(z))


def bound_by_support_plane(depth: np.ndarray, raw_depth: np.ndarray, mask: np.ndarray,
                           plane: SupportPlane | None = None, tolerance: float = 0.01, min_contact: float = 0.3,
                           max_behind: float = 0.1, ring_px: int | None = None) -> np.ndarray:
    """depth (H, W) metres completed by a network, raw_depth (H, W), mask (H, W) bool -> depth with each
    connected object of the mask capped at the plane's depth, when at least `min_contact` of the measured pixels
    in a ring `ring_px` wide around it (default 1 % of the short side) lie on the plane and at most `max_behind`
    lie behind it. `plane`: fitted here when not given; without one the depth is returned unchanged."""
    depth = _checked("depth", depth)
    raw = _checked("raw_depth", raw_depth, depth.shape)
    mask = _checked("mask", mask, depth.shape).astype(bool)
    plane = plane or fit_support_plane(raw, mask, tolerance)
    if plane is None or not mask.any():
        return depth
    ring_px = ring_px or max(3, round(0.01 * min(depth.shape)))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * ring_px + 1, 2 * ring_px + 1))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    capped = depth.copy()
    for label in range(1, count):
        x, y, w, h = stats[label, :4]
        # Each object's box grown by the ring: the plane, the ring and the cap are computed on that crop only.
        y0, x0 = max(0, y - ring_px), max(0, x - ring_px)
        y1, x1 = min(depth.shape[0], y + h + ring_px), min(depth.shape[1], x + w + ring_px)
        inside = labels[y0:y1, x0:x1] == label
        raw_crop = raw[y0:y1, x0:x1]
        ring = (cv2.dilate(inside.astype(np.uint8), kernel) > 0) & (raw_crop > 0) & ~mask[y0:y1, x0:x1]
        if not ring.any():
            continue
        behind = plane.depth(inside.shape, (y0, x0))
        relative = raw_crop[ring] / behind[ring] - 1  # > 0: the measured pixel lies behind the plane
        if (np.abs(relative) < tolerance).mean() < min_contact or (relative > tolerance).mean() > max_behind:
            continue  # it does not stand on the plane, or it stands beyond the plane's edge
        crop = capped[y0:y1, x0:x1]
        crop[inside] = np.minimum(crop[inside], behind[inside])
    return capped
