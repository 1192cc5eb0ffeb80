from __future__ import annotations

import numpy as np
import pytest
import trimesh

from aispo.data import open_dataset
from aispo.geometry import backproject_world, backproject_world_labelled
from aispo.grasp.frames import GeometryMissingError, iter_frames, parse_data_spec, scene_objects
from aispo.grasp.scene import world_mesh


def _frame(root):
    count, frames = iter_frames(root)
    assert count == 1
    return next(frames)


def test_toy_frame_reads_through_the_synthetic_loader(glass_root):
    name, frame = _frame(glass_root)
    assert name == "test/00000/0000"
    assert frame.size == (240, 320)
    assert set(np.unique(frame.instances)) == {0, 1, 2}
    assert frame.material == {1: "transparent", 2: "specular"}
    assert frame.mask.sum() == (frame.instances > 0).sum()  # both objects are non-Lambertian
    objects = scene_objects(frame)
    assert [o.id for o in objects] == [1, 2] and all(o.mesh.is_file() for o in objects)
    # the glass cup's raw pixels show the table behind it (z ~ 0 in world), the can's are holes
    cup = backproject_world(frame.raw_depth, frame.K, frame.extra["camera_pose"], mask=frame.instances == 1)
    assert len(cup) == (frame.instances == 1).sum() and np.abs(cup[:, 2]).max() < 1e-3
    assert (frame.raw_depth[frame.instances == 2] == 0).all()


def test_gt_backprojection_lies_on_true_mesh(glass_root):
    _, frame = _frame(glass_root)
    for obj in scene_objects(frame):
        points = backproject_world(frame.gt_depth, frame.K, frame.extra["camera_pose"], mask=frame.instances == obj.id)
        assert len(points) > 200
        _, distance, _ = trimesh.proximity.closest_point(world_mesh(obj), points)
        assert distance.max() < 1e-3, f"object {obj.id}: max distance {distance.max() * 1000:.3f} mm"


def test_backproject_shapes_and_errors():
    K = np.array([[100.0, 0, 1.5], [0, 100.0, 1.5], [0, 0, 1]])
    depth = np.zeros((4, 4), np.float32)
    depth[1, 2] = 2.0
    points = backproject_world(depth, K, np.eye(4), mask=np.ones((4, 4), bool))
    np.testing.assert_allclose(points, [[(2 - 1.5) / 100 * 2, (1 - 1.5) / 100 * 2, 2.0]])
    with pytest.raises(ValueError, match="same"):
        backproject_world(depth, K, np.eye(4), mask=np.ones((3, 4), bool))


def test_one_labelled_cloud_splits_into_the_per_instance_clouds(glass_root):
    _, frame = _frame(glass_root)
    pose = frame.extra["camera_pose"]
    points, ids = backproject_world_labelled(frame.raw_depth, frame.K, pose, frame.instances)
    assert len(points) == len(ids) == int((np.isfinite(frame.raw_depth) & (frame.raw_depth > 0)).sum())
    for label in (0, 1, 2):
        np.testing.assert_array_equal(points[ids == label],
                                      backproject_world(frame.raw_depth, frame.K, pose, mask=frame.instances == label))
    with pytest.raises(ValueError, match="labels .* must be the same"):
        backproject_world_labelled(frame.raw_depth, frame.K, pose, frame.instances[1:])


def test_frame_without_geometry_is_a_clear_error(nogeom_root):
    _, frame = _frame(nogeom_root)
    with pytest.raises(GeometryMissingError, match=r"_frame.json: instance 1 has no 'mesh'.*cannot rebuild"):
        scene_objects(frame)


def test_missing_mesh_file_is_named(glass_root, tmp_path):
    frame = open_dataset(glass_root, "synthetic")[0]
    frame.extra["meshes"][1] = str(tmp_path / "gone.obj")
    with pytest.raises(GeometryMissingError, match="gone.obj does not exist"):
        scene_objects(frame)


def test_data_spec(tmp_path):
    with pytest.raises(ValueError, match="synthetic:DIR"):
        parse_data_spec(str(tmp_path))
    with pytest.raises(ValueError, match="only the 'synthetic' format"):
        parse_data_spec(f"dreds:{tmp_path}")
    with pytest.raises(FileNotFoundError, match="not a directory"):
        parse_data_spec(f"synthetic:{tmp_path / 'absent'}")
    assert parse_data_spec(f"synthetic:{tmp_path}") == tmp_path


def test_toy_frame_refuses_unknown_raw_mode(tmp_path):
    from aispo.grasp import toy_scene as ts

    with pytest.raises(ValueError, match="raw mode for 'transparent' must be one of"):
        ts.write_toy_frame(tmp_path, 0, [], raw={"transparent": "fog"})
