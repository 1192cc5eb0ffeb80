"""`aispo data stats PATH --format F [--json]`: how the raw depth fails, per material class.

For each class (transparent, specular, diffuse, background), over the pixels of that class whose GT is
valid (> 0), pooled over all frames:
  missing_fraction       raw depth is 0
  mae_present_m          mean |raw - GT| where raw is present
  median_present_m       median |raw - GT| where raw is present (0.1 mm bins)
  within_1cm_fraction    |raw - GT| <= 1 cm, a missing pixel counting as a failure
  n_pixels
Classes come from the per-instance materials where the format has them (DREDS/STD/synthetic; DREDS "raw"
counts as diffuse), otherwise the mask is the class the format says (`Frame.extra["mask_material"]`, e.g.
transparent for ClearGrasp and TransCG) and every other pixel is background.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .record import Frame

CLASSES = ("transparent", "specular", "diffuse", "background")
WITHIN_M = 0.01
BIN_M, N_BINS = 1e-4, 20000  # error histogram for medians: 0.1 mm bins up to 2 m, the rest in the last bin


def pixel_classes(frame: Frame) -> dict[str, np.ndarray]:
    """(H, W) bool per class; pixels of an instance with no known material belong to none."""
    if frame.instances is not None and frame.material:
        def of(*names: str) -> np.ndarray:
            return np.isin(frame.instances, [i for i, m in frame.material.items() if m in names])

        return {"transparent": of("transparent"), "specular": of("specular"), "diffuse": of("diffuse", "raw"),
                "background": frame.instances == 0}
    classes = {name: np.zeros(frame.size, bool) for name in CLASSES}
    kind = frame.extra.get("mask_material")
    if kind in classes:
        classes[kind] = frame.mask.copy()
    classes["background"] = ~frame.mask & (frame.instances == 0 if frame.instances is not None else True)
    return classes


@dataclass
class Counts:
    """Sums over the GT-valid pixels of one class, additive across frames."""

    n: int = 0
    missing: int = 0
    abs_error_sum: float = 0.0
    within: int = 0
    histogram: np.ndarray = field(default_factory=lambda: np.zeros(N_BINS, np.int64))

    def add(self, raw: np.ndarray, gt: np.ndarray) -> None:
        present = raw > 0
        error = np.abs(raw[present] - gt[present]).astype(np.float64)
        self.n += raw.size
        self.missing += int(raw.size - present.sum())
        self.abs_error_sum += float(error.sum())
        self.within += int((error <= WITHIN_M).sum())
        self.histogram += np.bincount(np.minimum((error / BIN_M).astype(np.int64), N_BINS - 1), minlength=N_BINS)

    def merge(self, other: Counts) -> None:
        self.n += other.n
        self.missing += other.missing
        self.abs_error_sum += other.abs_error_sum
        self.within += other.within
        self.histogram += other.histogram

    def summary(self) -> dict[str, float | int | None]:
        present = self.n - self.missing
        median = None
        if present:
            cumulative = np.cumsum(self.histogram)
            median = (int(np.searchsorted(cumulative, (present + 1) / 2)) + 0.5) * BIN_M
        return {"missing_fraction": self.missing / self.n if self.n else None,
                "mae_present_m": self.abs_error_sum / present if present else None,
                "median_present_m": median,
                "within_1cm_fraction": self.within / self.n if self.n else None,
                "n_pixels": self.n}


def frame_counts(frame: Frame) -> dict[str, Counts]:
    """Per-class counts of one frame (frames without GT count nothing)."""
    counts = {name: Counts() for name in CLASSES}
    if frame.gt_depth is None:
        return counts
    valid = frame.gt_depth > 0
    for name, pixels in pixel_classes(frame).items():
        keep = pixels & valid
        counts[name].add(frame.raw_depth[keep], frame.gt_depth[keep])
    return counts


def summarise(counts: dict[str, Counts]) -> dict[str, dict]:
    return {name: counts[name].summary() for name in CLASSES}


def total_pixels(counts: dict[str, Counts]) -> int:
    return sum(c.n for c in counts.values())
