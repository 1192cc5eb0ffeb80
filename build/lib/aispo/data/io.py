"""Image and depth file I/O through OpenCV, with errors that name the file.

Depth at this boundary is always float32 metres with 0 = missing. PNG depth is uint16 in `1/scale` units
(RealSense: millimetres, scale 0.001); EXR is float metres (first channel); NPY is float metres.
"""

from __future__ import annotations

import os

# OpenCV reads EXR only when this is set before cv2 is first imported.
os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")

from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from .. import atomic


class FileFormatError(ValueError):
    """A file that is missing, unreadable or holds something other than what was expected."""


def _require(path: str | Path) -> Path:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"file not found: {path}")
    return path


def _imread(path: str | Path, flags: int) -> np.ndarray:
    path = _require(path)
    image = cv2.imread(str(path), flags)
    if image is None:
        hint = ""
        if path.suffix.lower() == ".exr" and "OpenEXR:" in cv2.getBuildInformation() and \
                "OpenEXR: NO" in cv2.getBuildInformation():
            hint = " (this OpenCV build has no OpenEXR support; install opencv-python-headless 4.x)"
        raise FileFormatError(f"cannot read image {path}: unreadable, truncated or not an image{hint}")
    return image


def read_rgb(path: str | Path) -> np.ndarray:
    """An 8-bit colour image as (H, W, 3) uint8 RGB."""
    image = _imread(path, cv2.IMREAD_COLOR)
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def write_rgb(path: str | Path, rgb: np.ndarray) -> None:
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"{path}: rgb must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
    write_image(path, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))


def read_depth(path: str | Path, scale: float | None = None) -> np.ndarray:
    """Depth in metres, (H, W) float32, 0 = missing (NaN/inf and negatives become 0).

    scale: metres per unit of an integer PNG (0.001 for millimetres); required for integer images.
    """
    path = _require(path)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        try:
            depth = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as err:
            raise FileFormatError(f"cannot read depth {path}: {err}") from None
    else:
        depth = _imread(path, cv2.IMREAD_UNCHANGED | cv2.IMREAD_ANYDEPTH)
    if depth.ndim == 3:
        depth = depth[..., 0]  # EXR depth stores three equal channels
    if depth.ndim != 2:
        raise FileFormatError(f"{path}: expected a single-channel depth image, got shape {depth.shape}")
    if np.issubdtype(depth.dtype, np.integer):
        if scale is None:
            raise FileFormatError(f"{path}: integer depth ({depth.dtype}) needs a scale (e.g. 0.001 for mm)")
        depth = depth.astype(np.float32) * np.float32(scale)
    else:
        depth = depth.astype(np.float32)
        if scale is not None:
            depth = depth * np.float32(scale)
    depth[~np.isfinite(depth) | (depth < 0)] = 0.0
    return depth


def write_depth(path: str | Path, depth: np.ndarray, scale: float = 0.001) -> None:
    """Write metres as EXR (float32), NPY (float32) or PNG (uint16, `1/scale` units per metre)."""
    path = Path(path)
    depth = np.asarray(depth, dtype=np.float32)
    if depth.ndim != 2:
        raise ValueError(f"{path}: depth must be (H, W), got {depth.shape}")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        with atomic.writing(path) as tmp:
            np.save(tmp, depth)
    elif suffix == ".exr":
        write_image(path, depth, [cv2.IMWRITE_EXR_TYPE, cv2.IMWRITE_EXR_TYPE_FLOAT])
    elif suffix == ".png":
        units = np.round(np.nan_to_num(depth) / scale)
        if units.max(initial=0) > 65535:
            raise ValueError(f"{path}: depth {depth.max():.3f} m does not fit uint16 at scale {scale}")
        write_image(path, units.astype(np.uint16))
    else:
        raise ValueError(f"{path}: depth files must be .exr, .png or .npy")


def read_image(path: str | Path) -> np.ndarray:
    """An image as stored (any bit depth, EXR float included): (H, W) or (H, W, C) with the colour channels
    in R, G, B(, A) order, for formats that put meaning in one named channel (DREDS masks: R = id / 255)."""
    image = _imread(path, cv2.IMREAD_UNCHANGED)
    if image.ndim == 3 and image.shape[2] == 3:
        return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    if image.ndim == 3 and image.shape[2] == 4:
        return cv2.cvtColor(image, cv2.COLOR_BGRA2RGBA)
    return image


def read_mask(path: str | Path) -> np.ndarray:
    """A mask image as bool (any non-zero pixel of the first channel is set)."""
    mask = _imread(path, cv2.IMREAD_UNCHANGED)
    if mask.ndim == 3:
        mask = mask[..., 0]
    return mask > 0


def write_image(path: str | Path, image: np.ndarray, params: list[int] | None = None) -> None:
    """Write an image as OpenCV stores it (BGR channel order), to a temporary name in the same folder,
    then rename: a crash never leaves half a file."""
    path = Path(path)
    with atomic.writing(path) as tmp:
        if not cv2.imwrite(str(tmp), image, params or []):
            raise OSError(f"cannot write {path}")
