"""What a stream of frames yields, whatever its source: a RealSense camera or recording (`aispo.realsense`) or
a colour + depth video pair (`aispo.video`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class CapturedFrame:
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 metres, 0 = missing, aligned to the colour image
    K: np.ndarray | None  # (3, 3) float64, the colour camera's; None when the source has no intrinsics
    index: int
    timestamp_ms: float
