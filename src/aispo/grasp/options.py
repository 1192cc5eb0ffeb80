"""The grasp benchmark's named choices, importable without pybullet (the command line lists them)."""

from __future__ import annotations

from pathlib import Path

from ..cache import cache_root

MODES = ("auto", "coacd", "hull")  # collision geometry
PROPOSERS = ("top-down", "antipodal", "6dof")  # 6dof: aispo.grasp.planner, with retries
APPROACH_POLICIES = ("stop-and-close", "abort")  # what the hand does on contact while approaching


def default_cache_dir() -> Path:
    """Where convex decompositions are cached."""
    return cache_root() / "coacd"
