"""Pinhole geometry: depth to points (OpenCV camera axes: x right, y down, z forward) and PLY output."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .data.intrinsics import check_intrinsics


def _checked(K: np.ndarray) -> np.ndarray:
    K = np.asarray(K, dtype=np.float64)
    if K.shape != (3, 3):
        raise ValueError(f"K: expected a 3x3 intrinsics matrix, got shape {K.shape}")
    return check_intrinsics(K, None, "K")[0]


def backproject(depth: np.ndarray, K: np.ndarray, rgb: np.ndarray | None = None,
                mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """(H, W) metres -> (N, 3) float32 camera-frame points of the pixels with depth > 0 (and in `mask`),
    with their (N, 3) uint8 colours when `rgb` is given. Pixel (u, v) is the centre of column u, row v."""
    K = _checked(K)
    depth = np.asarray(depth, dtype=np.float32)
    keep = depth > 0
    if mask is not None:
        keep &= np.asarray(mask, dtype=bool)
    v, u = np.nonzero(keep)
    z = depth[v, u].astype(np.float64)
    x = (u - K[0, 2]) * z / K[0, 0]
    y = (v - K[1, 2]) * z / K[1, 1]
    points = np.stack([x, y, z], axis=1).astype(np.float32)
    colors = rgb[v, u].astype(np.uint8) if rgb is not None else None
    return points, colors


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
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        f.write(record.tobytes())
    os.replace(tmp, path)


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
