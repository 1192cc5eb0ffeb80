"""The checks at the boundary: a user's frame, read from files or given as arrays, becomes the one thing the
inner layers assume (RGB (H, W, 3) uint8, depth (H, W) float32 metres with 0 = missing, mask (H, W) bool,
K (3, 3) at the frame's size), or an `InputError` that names the file or argument, the value found and what
was expected. Inner layers (`aispo.preprocess`, the networks) check shapes only.

Units: integer depth images are scaled (`depth_scale`, default millimetres); float files hold metres. A
depth whose valid median lies outside 0.1-10 m is refused with the unit it most likely is, unless the unit is
stated (`unit="m" | "cm" | "mm"`, `--depth-unit`).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")
import cv2  # noqa: E402

from .config import MAX_PLAUSIBLE_DEPTH_M  # noqa: E402 - no tabletop RGB-D camera reports more

MIN_MEDIAN_DEPTH_M = 0.1
MAX_MEDIAN_DEPTH_M = 10.0
TYPICAL_DEPTH_M = 0.8  # what a tabletop camera sees most: picks the likely unit of an implausible file
LARGE_MASK_FRACTION = 0.6
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
DEPTH_SUFFIXES = (".png", ".tif", ".tiff", ".exr", ".npy")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


class InputError(ValueError):
    """A bad input: which file or argument, which value, what was expected."""


@dataclass
class Notes:
    """What the readers changed or noticed, for the user to see (not errors)."""

    lines: list[str]

    def add(self, text: str) -> None:
        self.lines.append(text)


# -- files ---------------------------------------------------------------------------------------------------
def readable_file(path: str | Path, what: str, suffixes: tuple[str, ...] | None = None) -> Path:
    """`path` as a readable file, or an InputError saying what is wrong with it."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: is a folder; expected the {what} file")
    if not path.exists():
        raise InputError(f"{path}: no such file (the {what})")
    if not os.access(path, os.R_OK):
        raise InputError(f"{path}: permission denied (the {what} cannot be read)")
    if path.stat().st_size == 0:
        raise InputError(f"{path}: the {what} file is empty (0 bytes)")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise InputError(f"{path}: unknown {what} format '{path.suffix}'; expected one of {', '.join(suffixes)}")
    return path


def _decode(path: Path, what: str) -> np.ndarray:
    data = np.fromfile(path, np.uint8)
    if path.suffix.lower() in (".jpg", ".jpeg"):
        _check_jpeg_complete(path, data, what)
    with warnings.catch_warnings():
        image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    if image is None:
        raise InputError(f"{path}: cannot decode the {what} (truncated, corrupt or not an image)")
    return image


def _load(path: Path, what: str) -> np.ndarray:
    """An image file decoded as stored, or a `.npy` array (never unpickled)."""
    if path.suffix.lower() != ".npy":
        return _decode(path, what)
    try:
        return np.load(path, allow_pickle=False)
    except (ValueError, OSError) as err:
        raise InputError(f"{path}: cannot read the {what.split()[0]} array ({err})") from None


def _check_jpeg_complete(path: Path, data: np.ndarray, what: str) -> None:
    """OpenCV decodes a truncated JPEG without an error, greying the missing rows: the file must start with
    the SOI marker and end with EOI (trailing padding allowed)."""
    body = data.tobytes().rstrip(b"\x00")
    if not body.startswith(b"\xff\xd8") or not body.endswith(b"\xff\xd9"):
        raise InputError(f"{path}: the {what} JPEG is truncated or corrupt (no end-of-image marker)")


def read_rgb(path: str | Path) -> np.ndarray:
    """A colour image file -> (H, W, 3) uint8 RGB. 16-bit images are scaled to 8 bits (or taken as they are
    when they hold 0-255); grey is repeated to three channels; alpha is dropped."""
    path = readable_file(path, "colour image", IMAGE_SUFFIXES)
    image = _decode(path, "colour image")
    if image.ndim == 2:
        image = np.repeat(image[..., None], 3, axis=2)
    if image.ndim != 3 or image.shape[2] not in (3, 4):
        raise InputError(f"{path}: expected a colour image with 3 channels, got shape {image.shape}")
    image = image[..., :3]
    if image.dtype == np.uint16:
        image = image if image.max() <= 255 else np.round(image / 257.0)
        image = image.astype(np.uint8)
    elif image.dtype != np.uint8:
        raise InputError(f"{path}: colour image of type {image.dtype}; expected 8- or 16-bit integers")
    return np.ascontiguousarray(image[..., ::-1])  # OpenCV gives BGR


def integer_depth_scale(depth_scale: float | None = None, unit: str | None = None) -> float:
    """Metres per unit of integer depth from `--depth-scale` or `--depth-unit` (one of them; default 0.001,
    millimetres), checked."""
    if depth_scale is not None and unit is not None:
        raise InputError(f"--depth-scale {depth_scale} and --depth-unit {unit}: give one of them")
    if unit is not None and unit not in UNITS:
        raise InputError(f"--depth-unit {unit!r}: expected one of {', '.join(UNITS)}")
    if depth_scale is not None and not (np.isfinite(depth_scale) and depth_scale > 0):
        raise InputError(f"--depth-scale {depth_scale}: expected a positive number of metres per unit "
                         f"(0.001 for millimetres)")
    return depth_scale if depth_scale is not None else UNITS[unit] if unit else 0.001


def read_depth(path: str | Path, depth_scale: float | None = None, unit: str | None = None) -> np.ndarray:
    """A depth file -> (H, W) float32 metres, 0 = missing (NaN and inf in float files mean missing).

    Integer PNG/TIFF (16 or 32 bit): `depth_scale` metres per unit, default 0.001 (millimetres), or `unit`.
    Float EXR/TIFF/NPY: metres, or `unit`; `depth_scale` is refused (it would rescale metres).
    """
    path = readable_file(path, "depth", DEPTH_SUFFIXES)
    integer_scale = integer_depth_scale(depth_scale, unit)
    depth = _load(path, "depth image")
    if depth.ndim == 3 and depth.shape[2] in (3, 4) and np.all(depth[..., 0:1] == depth[..., :3]):
        depth = depth[..., 0]  # EXR depth often stores three equal channels
    if depth.ndim != 2:
        raise InputError(f"{path}: expected a single-channel depth image, got shape {depth.shape}")
    if depth.dtype == np.uint8 or depth.dtype == np.int8:
        raise InputError(f"{path}: 8-bit depth ({depth.dtype}) cannot hold metric depth; expected a 16-bit PNG "
                         f"in millimetres, or EXR/NPY in metres")
    stated = unit is not None  # --depth-scale says how to read integers, not that the result is right
    if np.issubdtype(depth.dtype, np.integer):
        scale = integer_scale
        metres = depth.astype(np.float64) * scale
    elif np.issubdtype(depth.dtype, np.floating):
        if depth_scale is not None:
            raise InputError(f"{path}: --depth-scale applies to integer images only; this file holds floats "
                             f"(metres); use --depth-unit if they are not metres")
        scale = UNITS[unit] if unit else 1.0
        metres = depth.astype(np.float64) * scale
        metres[~np.isfinite(metres)] = 0.0
    else:
        raise InputError(f"{path}: depth of type {depth.dtype}; expected 16-bit integers or floats")
    return check_depth(metres.astype(np.float32), str(path), unit_stated=stated, assumed_scale=scale)


def check_depth(depth: np.ndarray, where: str, unit_stated: bool = False, assumed_scale: float = 1.0) -> np.ndarray:
    """Metres, finite, >= 0, some valid pixel, and (unless the unit was stated) a median of 0.1-10 m."""
    if not np.isfinite(depth).all():
        raise InputError(f"{where}: depth holds {int((~np.isfinite(depth)).sum())} NaN/inf value(s); "
                         f"use 0 for missing depth")
    negative = int((depth < 0).sum())
    if negative:
        raise InputError(f"{where}: {negative} negative depth value(s) (min {depth.min():.4g}); depth must be "
                         f">= 0 metres, 0 = missing")
    valid = depth[depth > 0]
    if valid.size == 0:
        raise InputError(f"{where}: no valid depth pixel (every value is 0 or missing)")
    median, top = float(np.median(valid)), float(valid.max())
    if not unit_stated and not MIN_MEDIAN_DEPTH_M <= median <= MAX_MEDIAN_DEPTH_M:
        raise InputError(f"{where}: median depth {median:.4g} m is outside {MIN_MEDIAN_DEPTH_M}-"
                         f"{MAX_MEDIAN_DEPTH_M:g} m; {_unit_hint(median, assumed_scale)}")
    if top > MAX_PLAUSIBLE_DEPTH_M and not unit_stated:
        raise InputError(f"{where}: depth reaches {top:.1f} m; expected metres up to {MAX_PLAUSIBLE_DEPTH_M:g} "
                         f"(state the unit with --depth-unit if this is right)")
    return depth


def _unit_hint(median_m: float, assumed_scale: float) -> str:
    """Which unit the file's values most likely are, given the scale they were read with."""
    stored = median_m / assumed_scale
    fits = [(abs(np.log(stored * f / TYPICAL_DEPTH_M)), unit) for unit, f in UNITS.items()
            if f != assumed_scale and MIN_MEDIAN_DEPTH_M <= stored * f <= MAX_MEDIAN_DEPTH_M]
    if fits:
        unit = min(fits)[1]
        return f"the values look like {unit}: state the unit with --depth-unit {unit} (API: unit='{unit}')"
    return "check the file's unit (state it with --depth-unit m|cm|mm)"


def read_mask(path: str | Path, size: tuple[int, int], notes: Notes | None = None) -> np.ndarray:
    """A mask file -> (H, W) bool: any channel of a colour mask, 0/1, 0/255, any two levels (the higher one
    is the object), a soft mask thresholded at 0.5 of its range."""
    path = readable_file(path, "mask", IMAGE_SUFFIXES + (".npy",))
    mask = _load(path, "mask")
    return check_mask(mask, size, str(path), notes)


def check_mask(mask: np.ndarray, size: tuple[int, int], where: str, notes: Notes | None = None) -> np.ndarray:
    """The rules of `read_mask` for an array (API): (H, W) or (H, W, C), bool, integer or float."""
    mask = np.asarray(mask)
    if mask.ndim == 3:
        mask = mask.max(axis=2)  # any channel: a red-on-black mask has its object in R only
    if mask.ndim != 2:
        raise InputError(f"{where}: expected an (H, W) mask, got shape {mask.shape}")
    if mask.shape != tuple(size):
        raise InputError(f"{where}: mask is {mask.shape[1]}x{mask.shape[0]} but the frame is {size[1]}x{size[0]}")
    out = mask if mask.dtype == bool else _mask_from_levels(mask, where, notes)
    if not out.any():
        raise InputError(f"{where}: the mask marks no pixel; expected the transparent / specular objects "
                         f"(non-zero = object)")
    if out.mean() > LARGE_MASK_FRACTION and notes is not None:
        notes.add(f"warning: {where}: the mask covers {out.mean():.0%} of the frame (more than "
                  f"{LARGE_MASK_FRACTION:.0%}); is it inverted?")
    return out


def _mask_from_levels(mask: np.ndarray, where: str, notes: Notes | None) -> np.ndarray:
    values = mask.astype(np.float64)
    if not np.isfinite(values).all():
        raise InputError(f"{where}: mask holds NaN/inf")
    levels = np.unique(values)
    soft = np.issubdtype(mask.dtype, np.floating) and levels[-1] <= 1.0
    if not soft and levels.size <= 2:  # 0/1, 0/255, 1/255 (background 1): the higher level is the object
        return values == levels[-1] if levels.size == 2 else np.full(mask.shape, levels[0] > 0)
    full = 1.0 if soft else 255.0 if mask.dtype == np.uint8 else 65535.0 if mask.dtype == np.uint16 \
        else float(levels[-1])
    out = values >= 0.5 * full
    if notes is not None and not np.isin(levels, (0.0, full)).all():
        notes.add(f"note: {where}: soft mask ({levels.size} levels), thresholded at 0.5: {out.mean():.1%} of the "
                  f"frame is object")
    return out


def check_rgb(rgb: np.ndarray, where: str = "rgb") -> np.ndarray:
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise InputError(f"{where}: expected (H, W, 3), got shape {rgb.shape}")
    if rgb.dtype != np.uint8:
        raise InputError(f"{where}: expected uint8 (0-255), got {rgb.dtype}")
    return rgb


def check_frame(rgb, raw_depth, mask=None, notes: Notes | None = None) -> tuple[np.ndarray, np.ndarray,
                                                                                 np.ndarray | None]:
    """Arrays given to the Python API: the same rules as the files (rgb uint8, depth metres, mask rules);
    mask None stays None."""
    rgb = check_rgb(rgb)
    raw = np.asarray(raw_depth)
    if raw.ndim != 2:
        raise InputError(f"raw_depth: expected (H, W), got shape {raw.shape}")
    if raw.shape != rgb.shape[:2]:
        raise InputError(f"raw_depth is {raw.shape[1]}x{raw.shape[0]} but rgb is {rgb.shape[1]}x{rgb.shape[0]}; "
                         f"align the depth to the colour image first")
    if not np.issubdtype(raw.dtype, np.floating):
        raise InputError(f"raw_depth: expected float metres, got {raw.dtype} (divide a millimetre image by "
                         f"1000)")
    raw = check_depth(raw.astype(np.float32), "raw_depth")
    if mask is not None:
        mask = check_mask(mask, raw.shape, "mask", notes)
    return rgb, raw, mask
