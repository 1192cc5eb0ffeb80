"""Training-time randomisation of what a stereo camera returns on glass, beyond what the engine's sensor does.

The engine's simulated D435 reads the table through a thin glass wall about half of the time, evenly over an
object's height (`benchmarks/real_error_bands.py --synthetic`). Drawing, per transparent object and per training
frame, whether its wrong (read-through) returns are removed and whether an upright vessel's rim returns its true
depth shows the network more than the engine's regime. Measured (session 10, docs/data-engine.md): the real D435
returns the glass itself on the upper half of upright objects and the table read through on the lower half, so
removing read-through returns teaches the wrong lesson; fine-tuning with both at 0.5 cost real-frame accuracy.
Off in every preset; kept for experiments such as rims alone.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..config import GlassReturnsConfig
from .record import Frame

# Upright open vessels: the categories whose top is a rim (a lid or plate has a top face, not a rim).
RIM_CATEGORIES = frozenset({"cup", "tumbler", "wine_glass", "bottle", "bowl", "dish", "jar"})


def height_above_table(depth: np.ndarray, K: np.ndarray, camera_pose: np.ndarray) -> np.ndarray:
    """World z (metres, table at 0) of each pixel's depth point, (H, W) float32; `depth` (H, W) metres along
    the optical axis, `K` (3, 3) with pixel centres at integer coordinates, `camera_pose` (4, 4)
    camera-to-world in OpenCV axes. Pixels without depth get -inf."""
    h, w = depth.shape
    u = (np.arange(w, dtype=np.float64) - K[0, 2]) / K[0, 0]
    v = (np.arange(h, dtype=np.float64) - K[1, 2]) / K[1, 1]
    row = camera_pose[2]
    z = depth * (row[0] * u[None, :] + row[1] * v[:, None] + row[2]) + row[3]
    return np.where(depth > 0, z, -np.inf).astype(np.float32)


def has_rim(frame: Frame, instance: int) -> bool:
    """Whether the instance is an open vessel standing upright (its top edge is a rim)."""
    params = frame.extra.get("params", {}).get(instance, {})
    return frame.category.get(instance) in RIM_CATEGORIES and not params.get("lying", False)


def randomise_glass_returns(frame: Frame, rng: np.random.Generator, config: GlassReturnsConfig) -> Frame:
    """The frame with its raw depth on transparent objects redrawn as described in the module docstring.

    Needs the frame's instances, materials and ground truth (engine frames); rims also need its camera pose
    and categories. Anything else, and a mirrored frame, comes back unchanged. Inner layer: the frame is valid.
    """
    if frame.instances is None or frame.gt_depth is None or frame.extra.get("hflip"):
        return frame
    glass = sorted(i for i, m in frame.material.items() if m == "transparent")
    if not glass or (config.drop_wrong_p <= 0 and config.rim_p <= 0):
        return frame
    gt, raw = frame.gt_depth, frame.raw_depth.copy()
    pose = frame.extra.get("camera_pose")
    height = None
    for instance in glass:
        drop, rim = rng.random() < config.drop_wrong_p, rng.random() < config.rim_p
        pixels = (frame.instances == instance) & (gt > 0)
        if not pixels.any():
            continue
        if drop:
            raw[pixels & (raw > 0) & (np.abs(raw - gt) > config.wrong_tolerance * gt)] = 0.0
        if rim and pose is not None and has_rim(frame, instance):
            if height is None:
                height = height_above_table(gt, frame.K, np.asarray(pose, np.float64))
            band = pixels & (height >= height[pixels].max() - rng.uniform(*config.rim_height_m))
            returned = band & (rng.random(band.shape) < rng.uniform(*config.rim_fraction))
            noise = 1.0 + config.rim_noise * rng.standard_normal(int(returned.sum()))
            raw[returned] = gt[returned] * noise.astype(np.float32)
    return replace(frame, raw_depth=raw.astype(np.float32))
