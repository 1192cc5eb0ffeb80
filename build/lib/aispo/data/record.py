"""The one frame record every loader returns and every consumer (training, evaluation, completion) reads."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

# Material classes per instance, with DREDS's codes (its _meta.txt uses 0 raw, 1 diffuse, 2 transparent,
# 3 specular). "raw" means the object kept its texture: treated as diffuse for statistics.
MATERIALS = {0: "raw", 1: "diffuse", 2: "transparent", 3: "specular"}


@dataclass
class Frame:
    """One RGB-D frame at one resolution.

    rgb:       (H, W, 3) uint8
    raw_depth: (H, W) float32 metres, 0 = missing (the sensor's depth)
    gt_depth:  (H, W) float32 metres, 0 = missing; None where the format has no ground truth
    mask:      (H, W) bool, the non-Lambertian (transparent or specular) objects
    K:         (3, 3) float64 intrinsics at this resolution
    instances: (H, W) int32 instance ids, 0 = background; None where the format has none
    material:  {instance id: material name ("diffuse" | "transparent" | "specular" | "raw")}
    category:  {instance id: category name}
    source:    {"path": ..., "id": ..., "format": ...}
    extra:     anything else a format holds (camera pose, object poses, IR images ...)
    """

    rgb: np.ndarray
    raw_depth: np.ndarray
    gt_depth: np.ndarray | None
    mask: np.ndarray
    K: np.ndarray
    instances: np.ndarray | None = None
    material: dict[int, str] = field(default_factory=dict)
    category: dict[int, str] = field(default_factory=dict)
    source: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def size(self) -> tuple[int, int]:
        """(H, W)"""
        return self.raw_depth.shape[0], self.raw_depth.shape[1]

    def validate(self) -> Frame:
        """Check dtypes and that every image has the same (H, W); raise ValueError naming the field."""
        h, w = self.rgb.shape[:2]
        where = self.source.get("path", "<frame>")
        if self.rgb.dtype != np.uint8 or self.rgb.ndim != 3 or self.rgb.shape[2] != 3:
            raise ValueError(f"{where}: rgb must be (H, W, 3) uint8, got {self.rgb.shape} {self.rgb.dtype}")
        for name in ("raw_depth", "gt_depth", "mask", "instances"):
            value = getattr(self, name)
            if value is None:
                continue
            if value.shape != (h, w):
                raise ValueError(f"{where}: {name} has shape {value.shape}, rgb is {(h, w)}")
        for name in ("raw_depth", "gt_depth"):
            value = getattr(self, name)
            if value is not None and value.dtype != np.float32:
                raise ValueError(f"{where}: {name} must be float32 metres, got {value.dtype}")
        if self.mask.dtype != np.bool_:
            raise ValueError(f"{where}: mask must be bool, got {self.mask.dtype}")
        if self.K.shape != (3, 3):
            raise ValueError(f"{where}: K must be 3x3, got {self.K.shape}")
        return self
