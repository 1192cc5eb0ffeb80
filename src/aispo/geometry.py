"""Pinhole geometry: depth to points (OpenCV camera axes: x right, y down, z forward) and PLY output."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import atomic
from .data.intrinsics import check_intrinsics


def _checked(K: np.ndarray) -> np.ndarray:
    K = np.asarray(K, dtype=np.float64)
    if K.shape != (3, 3):
        raise ValueError(f"K: expected a 3x3 intrinsics matrix, got shape {K.shape}")
    return check_intrinsics(K, None, "K")[0]


def _camera_points(depth: np.ndarray, K: np.ndarray, mask: np.ndarray | None):
    """Pixel rows, columns and float64 camera-frame points of the finite depth > 0 pixels (in `mask`)."""
    K = _checked(K)
    depth = np.asarray(depth)
    if depth.ndim != 2:
        raise ValueError(f"depth: expected (H, W), got shape {depth.shape}")
    keep = np.isfinite(depth) & (depth > 0)
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != depth.shape:
            raise ValueError(f"mask {mask.shape} and depth {depth.shape} must be the same (H, W)")
        keep &= mask
    v, u = np.nonzero(keep)
    z = depth[v, u].astype(np.float64)
    # pixel (u, v) is the ray through K^-1 (u, v, 1): pixel centres at integer coordinates, as in OpenCV
    y = (v - K[1, 2]) / K[1, 1] * z
    x = (u - K[0, 2] - K[0, 1] * (v - K[1, 2]) / K[1, 1]) / K[0, 0] * z
    return v, u, np.stack([x, y, z], axis=1)


def backproject(depth: np.ndarray, K: np.ndarray, rgb: np.ndarray | None = None,
                mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """(H, W) metres -> (N, 3) float32 camera-frame points of the pixels with depth > 0 (and in `mask`),
    with their (N, 3) uint8 colours when `rgb` is given. Depth is z in the camera frame, not the range."""
    v, u, points = _camera_points(depth, K, mask)
    colors = rgb[v, u].astype(np.uint8) if rgb is not None else None
    return points.astype(np.float32), colors


def backproject_world(depth: np.ndarray, K: np.ndarray, camera_pose: np.ndarray,
                      mask: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) float64 world points of the valid depth pixels (in `mask`); camera_pose is (4, 4)
    camera-to-world with OpenCV camera axes (x right, y down, z forward)."""
    pose = _checked_pose(camera_pose)
    _, _, points = _camera_points(depth, K, mask)
    return points @ pose[:3, :3].T + pose[:3, 3]


def _checked_pose(camera_pose: np.ndarray) -> np.ndarray:
    pose = np.asarray(camera_pose, dtype=np.float64)
    if pose.shape != (4, 4):
        raise ValueError(f"camera_pose: expected a 4x4 camera-to-world matrix, got shape {pose.shape}")
    return pose


def backproject_world_labelled(depth: np.ndarray, K: np.ndarray, camera_pose: np.ndarray,
                               labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`backproject_world` of every valid pixel once, with each point's value of the (H, W) `labels` image (e.g.
    instance ids): split one cloud by label instead of back-projecting it per label."""
    pose = _checked_pose(camera_pose)
    labels = np.asarray(labels)
    if labels.shape != np.shape(depth):
        raise ValueError(f"labels {labels.shape} and depth {np.shape(depth)} must be the same (H, W)")
    v, u, points = _camera_points(depth, K, None)
    return points @ pose[:3, :3].T + pose[:3, 3], labels[v, u]


PLY_FIELDS = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
PLY_COLOURS = [("red", "u1"), ("green", "u1"), ("blue", "u1")]


def write_ply(path: str | Path, points: np.ndarray, colors: np.ndarray | None = None) -> None:
    """A binary little-endian PLY point cloud (plyfile), written under a temporary name and renamed."""
    from plyfile import PlyData, PlyElement

    points = np.asarray(points, dtype=np.float32)
    record = np.empty(len(points), dtype=PLY_FIELDS + (PLY_COLOURS if colors is not None else []))
    record["x"], record["y"], record["z"] = points.T
    if colors is not None:
        record["red"], record["green"], record["blue"] = np.asarray(colors, dtype=np.uint8).T
    with atomic.writing(path) as tmp:
        PlyData([PlyElement.describe(record, "vertex")], byte_order="<").write(str(tmp))


def read_ply(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """A PLY point cloud -> (points (N, 3) float32, colours (N, 3) uint8 or None)."""
    from plyfile import PlyData

    vertex = PlyData.read(str(path), mmap=True)["vertex"].data
    points = np.stack([np.asarray(vertex[k], np.float32) for k in ("x", "y", "z")], axis=1)
    names = vertex.dtype.names
    colors = (np.stack([np.asarray(vertex[k], np.uint8) for k in ("red", "green", "blue")], axis=1)
              if "red" in names else None)
    return points, colors
