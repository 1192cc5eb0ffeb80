"""Training-time holes in the raw depth of opaque objects: a hole alone is not evidence of glass.

Real stereo cameras lose depth on opaque surfaces too (dark and glossy plastics, oblique faces, thin parts).
On the two masked real D435 frames the segmenter's false positives are opaque plastics whose raw depth is
missing on 29-38 % of their pixels and right within 2 mm elsewhere (session 24, docs/training-log.md), while the
engine's sensor leaves holes on 6-34 % of its opaque objects' pixels (near-black ones aside): a network trained on
the engine can learn "hole, so glass". Here, per opaque object of a training frame, a blob-shaped share of its
raw depth is removed, so that holes without refraction or highlights are seen as a negative. Labels and ground
truth stay as they are; only the raw depth loses pixels.
"""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np

from ..config import OpaqueHolesConfig
from .record import Frame


def blob_field(shape: tuple[int, int], blob_px: float, rng: np.random.Generator) -> np.ndarray:
    """(H, W) float32 smooth noise whose blobs are about `blob_px` pixels across: white noise on a grid of that
    pitch, upsampled bicubically. Thresholding it at a quantile cuts connected patches, as a stereo matcher's
    holes are, rather than salt-and-pepper pixels."""
    h, w = shape
    grid = (max(2, round(h / blob_px) + 1), max(2, round(w / blob_px) + 1))
    coarse = rng.standard_normal(grid).astype(np.float32)
    return cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)


def punch_opaque_holes(frame: Frame, rng: np.random.Generator, config: OpaqueHolesConfig) -> Frame:
    """The frame with holes in the raw depth of its opaque ("diffuse") instances, as the module docstring says:
    each such instance, with chance `config.p`, loses a share drawn from `config.fraction` of its measured pixels,
    in blobs about `config.blob_px` pixels across. Frames without instances come back unchanged."""
    if config.p <= 0 or frame.instances is None:
        return frame
    opaque = sorted(i for i, m in frame.material.items() if m == "diffuse")
    chosen = [i for i in opaque if rng.random() < config.p]
    if not chosen:
        return frame
    raw = frame.raw_depth.copy()
    field = blob_field(raw.shape, config.blob_px, rng)
    for instance in chosen:
        measured = (frame.instances == instance) & (raw > 0)
        if measured.any():
            raw[blob_patches(measured, field, rng.uniform(*config.fraction))] = 0.0
    return replace(frame, raw_depth=raw)


def blob_patches(pixels: np.ndarray, field: np.ndarray, share: float) -> np.ndarray:
    """(H, W) bool: the `share` of the (H, W) bool `pixels` where the `blob_field` is highest, connected patches.
    The field is drawn once per frame, so neighbouring objects get independent patches from different parts of it."""
    cut = np.quantile(field[pixels], 1.0 - share)
    return pixels & (field >= cut)
