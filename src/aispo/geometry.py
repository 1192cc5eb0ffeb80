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
    pose = np.asarray(camera_pose, dtype=np.float64)
    if pose.shape != (4, 4):
        raise ValueError(f"camera_pose: expected a 4x4 camera-to-world matrix, got shape {pose.shape}")
    _, _, points = _camera_points(depth, K, mask)
    return points @ pose[:3, :3].T + pose[:3, 3]


def write_ply(path: str | Path, points: np.ndarray, colors: np.ndarray | None = None) -> None:
    """Binary little-endian PLY, written under a temporary name and renamed."""
    path = Path(path)
    points = np.asarray(points, dtype="<f4")
    n = len(points)
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {n}",
              "property float x", "property float y", "property float z"]
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if colors is not None:
        header += ["property uchar red", "property uchar green", "property uchar blue"]
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    header.append("end_header")
    record = np.empty(n, dtype=fields)
    record["x"], record["y"], record["z"] = points[:, 0], points[:, 1], points[:, 2]
    if colors is not None:
        record["red"], record["green"], record["blue"] = colors[:, 0], colors[:, 1], colors[:, 2]
    atomic.write_bytes(path, ("\n".join(header) + "\n").encode("ascii") + record.tobytes())


def read_ply(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Read back a PLY written by `write_ply` (points, colours)."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    n = int(next(line.split()[2] for line in header if line.startswith("element vertex")))
    has_color = any("red" in line for line in header)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")] + (
        [("red", "u1"), ("green", "u1"), ("blue", "u1")] if has_color else [])
    record = np.frombuffer(data[end:], dtype=fields, count=n)
    points = np.stack([record["x"], record["y"], record["z"]], axis=1)
    colors = np.stack([record["red"], record["green"], record["blue"]], axis=1) if has_color else None
    return points, colors
