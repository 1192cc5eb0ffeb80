"""The files a completed frame becomes, written as one set: a folder holds one run's complete set or the
previous one's, never a mix (`atomic.output_set`).

    depth.png        uint16 millimetres (ROS 16UC1, RealSense convention), 0 = no depth
    depth.npy        float32 metres
    changed.png      255 where the depth is not the sensor's (filled holes, corrected mask pixels), else 0
    confidence.png   uint8, 255 x the probability that the depth is within 5 % (a model with a confidence head)
    preview.png      RGB | raw | completed (| ground truth) on one colour scale, the mask overlaid
    cloud.ply        the completed point cloud in the camera frame (when K is known)
    camera_info.yaml the intrinsics as ROS camera_info (when K is known)
    summary.json     the inputs, the checkpoint, what was written
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from . import atomic
from .data.io import write_depth, write_image, write_rgb
from .geometry import backproject, write_ply
from .visualize import preview

SUMMARY = "summary.json"
BATCH = "batch.json"  # marks a folder of output sets (`aispo complete` on a folder or glob)


class OutputError(ValueError):
    """An output folder that cannot take a result set."""


def check_output_folder(folder: str | Path, marker: str = SUMMARY) -> Path:
    """Before any work: `folder` must be new, empty, or what a previous run wrote there (its `marker` file:
    an output set is replaced whole); its parent must be a writable folder."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"--out {folder}: is a file; expected a folder for the outputs")
    if folder.is_dir() and any(folder.iterdir()) and not (folder / marker).is_file():
        raise OutputError(f"--out {folder}: the folder holds other files; give a new or empty folder, or one "
                          f"that a previous run wrote (it is replaced as a whole)")
    parent = folder.resolve().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"--out {folder}: {parent} is not a folder")
    probe = parent if not folder.exists() else folder
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputError(f"--out {folder}: permission denied ({probe} is not writable)")
    return folder


def camera_info_yaml(K: np.ndarray, size: tuple[int, int]) -> str:
    """The ROS camera_info calibration file for an undistorted pinhole camera."""
    h, w = size
    k = ", ".join(f"{v:.6f}" for v in K.ravel())
    p = ", ".join(f"{v:.6f}" for v in np.hstack([K, np.zeros((3, 1))]).ravel())
    return (f"image_width: {w}\nimage_height: {h}\ncamera_name: aispo\n"
            f"camera_matrix:\n  rows: 3\n  cols: 3\n  data: [{k}]\n"
            f"distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
            f"  data: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
            f"rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
            f"projection_matrix:\n  rows: 3\n  cols: 4\n  data: [{p}]\n")


def write_output_set(folder: str | Path, rgb: np.ndarray, raw: np.ndarray, depth: np.ndarray,
                     mask: np.ndarray | None, K: np.ndarray | None, summary: dict[str, Any],
                     gt: np.ndarray | None = None, max_depth: float | None = None,
                     mask_source: str = "given", with_preview: bool = True, confidence: np.ndarray | None = None,
                     min_confidence: float | None = None) -> list[str]:
    """Write every output of one frame into `folder` as a set; returns the names written. `max_depth`: the
    workspace limit in metres; farther depth is written as 0 (no depth) and left out of the cloud. A mask the
    segmenter predicted (`mask_source` "predicted") is written as mask.png (0/255), so it can be checked.
    `confidence` (H, W) in [0, 1] is written as confidence.png; `min_confidence` drops the points below it
    from the cloud (the depth maps keep every pixel)."""
    written = []
    if max_depth is not None:
        depth = np.where(depth <= max_depth, depth, np.float32(0.0)).astype(np.float32)
    changed = (depth != raw) & (depth > 0)
    cloud_depth = depth if min_confidence is None or confidence is None else \
        np.where(confidence >= min_confidence, depth, np.float32(0.0)).astype(np.float32)
    with atomic.output_set(folder) as tmp:
        write_depth(tmp / "depth.png", depth, scale=0.001)
        write_depth(tmp / "depth.npy", depth)
        write_image(tmp / "changed.png", changed.astype(np.uint8) * 255)
        written += ["depth.png (uint16 mm)", "depth.npy (float32 m)", f"changed.png ({changed.mean():.1%} filled)"]
        if confidence is not None:
            write_image(tmp / "confidence.png", np.round(np.clip(confidence, 0, 1) * 255).astype(np.uint8))
            written.append(f"confidence.png (mean {confidence.mean():.2f})")
        if with_preview:  # the slowest file of a set (~0.4 s): batches of many frames may go without
            shown_mask = mask if mask is not None and mask.any() else None
            write_rgb(tmp / "preview.png", preview(rgb, {"raw": raw, "completed": depth}, shown_mask, gt=gt,
                                                   changed=changed, mask_label=f"mask ({mask_source})",
                                                   confidence=confidence))
            written.append("preview.png")
        if mask is not None and mask_source == "predicted":
            write_image(tmp / "mask.png", mask.astype(np.uint8) * 255)
            written.append(f"mask.png (predicted, {mask.mean():.1%} of the frame)")
        if K is not None:
            points, colours = backproject(cloud_depth, K, rgb)
            write_ply(tmp / "cloud.ply", points, colours)
            (tmp / "camera_info.yaml").write_text(camera_info_yaml(K, depth.shape))
            written += [f"cloud.ply ({len(points)} points)", "camera_info.yaml"]
        record = {**summary, "mask_source": mask_source, "max_depth_m": max_depth, "min_confidence": min_confidence,
                  "changed_fraction": float(changed.mean()), "written": written}
        (tmp / SUMMARY).write_text(json.dumps(record, indent=2) + "\n")
    return written


def write_completion(folder: str | Path, rgb: np.ndarray, raw: np.ndarray, result, K: np.ndarray | None,
                     summary: dict[str, Any], **options: Any) -> list[str]:
    """`write_output_set` for an `aispo.infer.Completion`: its depth, mask, the mask's source and confidence.
    summary.json also gets the share of the frame the mask covers and the share the sensor left empty."""
    summary = {**summary, "mask_fraction": float(result.mask.mean()), "raw_missing_fraction": float((raw == 0).mean())}
    return write_output_set(folder, rgb, raw, result.depth, result.mask, K, summary, mask_source=result.mask_source,
                            confidence=result.confidence, **options)
