"""Frame files: DREDS mask convention, exact OBJ round trip."""

from __future__ import annotations

import numpy as np

from aispo.data.datasets.dreds import read_instance_ids, write_instance_mask
from aispo.synth import meshes, writer


def test_mask_exr_follows_the_dreds_convention(tmp_path):
    ids = np.array([[0, 1, 2], [3, 0, 254]], np.int32)
    write_instance_mask(tmp_path / "m.exr", ids)
    back = read_instance_ids(tmp_path / "m.exr")
    assert back.tolist() == [[255, 1, 2], [3, 255, 254]]  # background is 1.0 -> 255


def test_obj_round_trip_is_exact(tmp_path):
    v, f = meshes.revolve(meshes.solid(np.array([[0.031, 0.0], [0.0312345, 0.1234567]])), 17)
    v, f = meshes.merge_duplicates(v, f)
    writer.write_obj(tmp_path / "a.obj", v, f)
    v2, f2 = writer.read_obj(tmp_path / "a.obj")
    assert np.array_equal(v, v2) and np.array_equal(f, f2)
