from __future__ import annotations

import subprocess
import sys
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


def write_meshes(folder) -> list:
    paths = []
    for name, mesh in (("cup", cup_mesh()), ("can", can_mesh())):
        paths.append(folder / f"{name}.obj")
        mesh.export(paths[-1])
    return paths


SCRIPT = """
import sys
from pathlib import Path
from aispo.grasp.scene import decompose_meshes
paths = [Path(p) for p in sys.argv[2:]]
{call}
"""


def run_script(tmp_path, call: str) -> subprocess.CompletedProcess:
    paths = write_meshes(tmp_path)
    script = tmp_path / "decompose.py"
    script.write_text(SCRIPT.format(call=call))
    return subprocess.run([sys.executable, str(script), str(tmp_path / "cache"), *map(str, paths)],
                          capture_output=True, text=True, timeout=240)


def test_two_workers_fill_the_cache_from_a_guarded_script(tmp_path):
    done = run_script(tmp_path, 'if __name__ == "__main__":\n'
                                '    decompose_meshes(paths, Path(sys.argv[1]), "auto", 2, progress=False)')
    assert done.returncode == 0, done.stderr[-2000:]
    assert len(list((tmp_path / "cache").glob("*.obj"))) == 2


def test_an_unguarded_script_gets_an_error_that_names_the_guard(tmp_path):
    done = run_script(tmp_path, 'decompose_meshes(paths, Path(sys.argv[1]), "auto", 2, progress=False)')
    assert done.returncode != 0
    assert 'if __name__ == "__main__":' in done.stderr and "decompose_meshes" in done.stderr


def test_a_bad_mesh_among_many_fails_the_run_by_name(tmp_path):
    huge = can_mesh()
    huge.apply_scale(100.0)  # metres read as centimetres: no tabletop object
    huge.export(tmp_path / "huge.obj")
    done = run_script(tmp_path, 'if __name__ == "__main__":\n'
                                '    paths.append(Path(sys.argv[1]).parent / "huge.obj")\n'
                                '    decompose_meshes(paths, Path(sys.argv[1]), "auto", 2, progress=False)')
    assert done.returncode != 0
    assert "huge.obj" in done.stderr and "not a tabletop object" in done.stderr
