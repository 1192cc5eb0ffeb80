"""Collision geometry for the simulator: convex parts of each mesh, cached by content.

Thin-walled glassware needs a real convex decomposition (CoACD): a single hull fills the cup, and coarse
decompositions thicken the wall by millimetres, which is the size of the effects being measured. Parts are
written into one OBJ with one `o partN` per hull, which pybullet loads as a compound shape.

Modes: "coacd" (always decompose), "hull" (one convex hull: fast, only right for convex solids), "auto"
(hull when the mesh fills >= 95 % of its hull, i.e. is already nearly convex, else CoACD).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import trimesh

from .. import atomic
from .options import MODES, default_cache_dir  # noqa: F401 - part of this module's interface

COACD_THRESHOLD = 0.02  # concavity threshold; 0.02 gave IoU 0.96 on a thin-walled cup
# Fewer tree-search iterations/nodes than CoACD's defaults (150/20): on the engine's 2000-face tumblers the
# same 68 parts (summed hull volume 1.02 x the mesh's) in half the time (13 s instead of 27 s).
COACD_SEARCH = {"mcts_iterations": 50, "mcts_nodes": 10}
CONVEX_FILL = 0.95


def mesh_key(mesh: trimesh.Trimesh, mode: str) -> str:
    """Content hash of the geometry and of everything that changes the decomposition."""
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    digest.update(f"{mode}|{COACD_THRESHOLD}|{sorted(COACD_SEARCH.items())}|coacd-1.0.14".encode())
    return digest.hexdigest()[:24]


def resolve_mode(mesh: trimesh.Trimesh, mode: str) -> str:
    if mode not in MODES:
        raise ValueError(f"collision mode must be one of {MODES}, got {mode!r}")
    if mode != "auto":
        return mode
    hull_volume = mesh.convex_hull.volume
    nearly_convex = mesh.is_watertight and hull_volume > 0 and mesh.volume / hull_volume >= CONVEX_FILL
    return "hull" if nearly_convex else "coacd"


def collision_obj(mesh: trimesh.Trimesh, cache_dir: Path, mode: str = "auto") -> tuple[Path, int]:
    """Path of a compound OBJ (object frame, metres) for `mesh` and its number of parts; computed once."""
    mode = resolve_mode(mesh, mode)
    cache_dir = Path(cache_dir)
    path = cache_dir / f"{mesh_key(mesh, mode)}.obj"
    if path.is_file():
        return path, len(read_compound(path))
    parts = _convex_parts(mesh, mode)
    _write_compound(path, parts)
    return path, len(parts)


def _convex_parts(mesh: trimesh.Trimesh, mode: str) -> list[tuple[np.ndarray, np.ndarray]]:
    if mode == "hull":
        hull = mesh.convex_hull
        return [(np.asarray(hull.vertices), np.asarray(hull.faces))]
    import coacd  # imported here: only decomposition needs it

    coacd.set_log_level("error")
    result = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
                             threshold=COACD_THRESHOLD, seed=0, **COACD_SEARCH)
    return [(np.asarray(v), np.asarray(f)) for v, f in result]


def read_compound(path: Path) -> list[tuple[np.ndarray, np.ndarray]]:
    """The parts of a compound OBJ written by `_write_compound`: [(vertices (V, 3), faces (F, 3) 0-based)]."""
    parts: list[tuple[list, list]] = []
    offset = 0
    for line in Path(path).read_text().splitlines():
        if line.startswith("o "):
            if parts:
                offset += len(parts[-1][0])
            parts.append(([], []))
        elif line.startswith("v "):
            parts[-1][0].append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            parts[-1][1].append([int(x) - 1 - offset for x in line.split()[1:4]])
    return [(np.array(v, dtype=np.float64), np.array(f, dtype=np.int64)) for v, f in parts]


def _write_compound(path: Path, parts: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """One OBJ, one `o partN` per hull; written to a temporary name and renamed (safe under concurrency)."""
    lines, offset = [], 1
    for index, (vertices, faces) in enumerate(parts):
        lines.append(f"o part{index}")
        lines.extend(f"v {x:.7f} {y:.7f} {z:.7f}" for x, y, z in vertices)
        lines.extend(f"f {a + offset} {b + offset} {c + offset}" for a, b, c in faces)
        offset += len(vertices)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(path, "\n".join(lines) + "\n")
