"""The grasp benchmark's named choices, importable without pybullet (the command line lists them)."""

from __future__ import annotations

import os
from pathlib import Path

MODES = ("auto", "coacd", "hull")  # collision geometry
PROPOSERS = ("top-down", "antipodal", "6dof")  # 6dof: aispo.grasp.planner, with retries
APPROACH_POLICIES = ("stop-and-close", "abort")  # what the hand does on contact while approaching


def default_cache_dir() -> Path:
    """Where convex decompositions are cached."""
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "aispo" / "coacd"
