"""Point clouds of simple shapes as one camera sees them, shared by the proposer and planner tests."""

from __future__ import annotations

import numpy as np


def visible_cylinder(radius: float, height: float, center=(0.1, -0.05), n: int = 2000) -> np.ndarray:
    """(2n, 3) points on the visible (camera at -y) half of an upright cylinder's side plus its top disk."""
    rng = np.random.default_rng(0)
    angle = rng.uniform(np.pi, 2 * np.pi, n)
    side = np.stack([center[0] + radius * np.cos(angle), center[1] + radius * np.sin(angle),
                     rng.uniform(0, height, n)], axis=1)
    r, a = radius * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(0, 2 * np.pi, n)
    top = np.stack([center[0] + r * np.cos(a), center[1] + r * np.sin(a), np.full(n, height)], axis=1)
    return np.concatenate([side, top])
