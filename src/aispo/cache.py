"""Where AISPO keeps what it can rebuild: `$AISPO_CACHE_DIR`, else `$XDG_CACHE_HOME/aispo`, else `~/.cache/aispo`.

One sub-folder per user of it: `drjit` (Mitsuba's compiled kernels), `coacd` (convex decompositions of the grasp
benchmark's meshes), `onnxruntime` (ONNX Runtime's optimised graphs of the exported models). Deleting any of them
costs only the time to rebuild it.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_root() -> Path:
    if os.environ.get("AISPO_CACHE_DIR"):
        return Path(os.environ["AISPO_CACHE_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "aispo"
