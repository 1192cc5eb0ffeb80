"""Training-time true returns on glass and metal: a measured depth is not evidence of an opaque surface.

The segmenter learns mostly from the raw depth's holes (session 27: IoU 0.407 on the two masked real D435 frames
as is, 0.191 with the holes filled), and on those frames it misses the clear PET bodies where the real camera did
return a depth (session 23: 5.7 % of frame 080 missed). The engine's sensor reads through or loses most of its
glass; a real one returns the glass itself on much of an upright object (session 10, `aispo.data.glass_returns`).
Here, per transparent or specular object of a training frame, a patch-shaped share of its pixels returns its true
depth (with a little relative noise), whatever the engine's sensor measured there, so that the network has to
find such objects in the colour image as well. Labels and ground truth stay; only the raw depth changes.
`aispo.data.opaque_holes` is the converse (holes on opaque objects).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..config import TrueReturnsConfig
from .opaque_holes import blob_field, blob_patches
from .record import Frame

NON_LAMBERTIAN = frozenset({"transparent", "specular"})


def return_true_depth(frame: Frame, rng: np.random.Generator, config: TrueReturnsConfig) -> Frame:
    """The frame with true returns on its transparent and specular instances, as the module docstring says: each
    such instance, with chance `config.p`, gets the ground truth times (1 + `config.noise` * N(0, 1)) as raw depth
    on a share drawn from `config.fraction` of its pixels with ground truth, in patches about `config.blob_px`
    pixels across. Frames without instances or ground truth come back unchanged."""
    if config.p <= 0 or frame.instances is None or frame.gt_depth is None:
        return frame
    objects = sorted(i for i, m in frame.material.items() if m in NON_LAMBERTIAN)
    chosen = [i for i in objects if rng.random() < config.p]
    if not chosen:
        return frame
    gt, raw = frame.gt_depth, frame.raw_depth.copy()
    field = blob_field(raw.shape, config.blob_px, rng)
    for instance in chosen:
        pixels = (frame.instances == instance) & (gt > 0)
        if not pixels.any():
            continue
        returned = blob_patches(pixels, field, rng.uniform(*config.fraction))
        noise = 1.0 + config.noise * rng.standard_normal(int(returned.sum()))
        raw[returned] = gt[returned] * noise.astype(np.float32)
    return replace(frame, raw_depth=raw)
