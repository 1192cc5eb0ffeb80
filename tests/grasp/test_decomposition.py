from __future__ import annotations

import time

import trimesh

from aispo.grasp.decomposition import collision_obj, read_compound, resolve_mode
from aispo.grasp.toy_scene import can_mesh, cup_mesh


def test_cup_gets_thin_walled_parts_and_is_cached(grasp_cache):
    cup = cup_mesh()
    assert resolve_mode(cup, "auto") == "coacd" and resolve_mode(can_mesh(), "auto") == "hull"
    path, parts = collision_obj(cup, grasp_cache)
    assert parts > 8
    hulls = read_compound(path)
    assert len(hulls) == parts
    filled = sum(trimesh.Trimesh(v, f).convex_hull.volume for v, f in hulls)
    # one hull would fill the cup (~6x its wall volume); the parts must keep it hollow
    assert filled < 2.0 * cup.volume < 0.5 * cup.convex_hull.volume
    start = time.perf_counter()
    assert collision_obj(cup, grasp_cache) == (path, parts)
    assert time.perf_counter() - start < 0.5
    assert not list(grasp_cache.glob(".*.tmp"))
