"""ClearGrasp real and synthetic, on fixtures and on the real frames in tests/testdata."""

from __future__ import annotations

import numpy as np
import pytest

from aispo.data import open_dataset
from aispo.data.intrinsics import intrinsics_from_fov
from aispo.data.io import FileFormatError

from ..layouts import H, W, write_cleargrasp_real, write_cleargrasp_synthetic


def test_cleargrasp_real_fixture(tmp_path):
    expected = write_cleargrasp_real(tmp_path / "real-val" / "d435")
    data = open_dataset(tmp_path, "cleargrasp", split="real-val")
    frame = data[0]
    assert frame.source["id"] == "real-val/d435/000000001" and frame.extra["kind"] == "real"
    np.testing.assert_allclose(frame.raw_depth, expected["raw"], atol=5e-4)  # half-float EXR, like the originals
    np.testing.assert_allclose(frame.gt_depth, expected["gt"], atol=1e-3)  # NaN hole -> 0
    assert frame.gt_depth[0, 0] == 0
    np.testing.assert_array_equal(frame.mask, expected["mask"])
    np.testing.assert_array_equal(frame.K, [[23, 0, 16], [0, 24, 9], [0, 0, 1]])
    assert frame.rgb.shape == (H, W, 3)


def test_cleargrasp_synthetic_fixture_builds_raw_by_deleting_objects(tmp_path):
    expected = write_cleargrasp_synthetic(tmp_path / "cup-val")
    write_cleargrasp_real(tmp_path / "real" / "d415")
    assert len(open_dataset(tmp_path, "cleargrasp")) == 2
    data = open_dataset(tmp_path, "cleargrasp", kind="synthetic")
    assert len(data) == 1
    frame = data[0]
    np.testing.assert_array_equal(frame.gt_depth, expected["gt"])
    np.testing.assert_array_equal(frame.raw_depth, expected["raw"])
    assert (frame.raw_depth[frame.mask] == 0).all() and (frame.raw_depth[~frame.mask] > 0).all()
    np.testing.assert_allclose(frame.K, intrinsics_from_fov(1.2, 0.75, (H, W)))
    np.testing.assert_allclose(frame.K[0, 0], (W / 2) / np.tan(0.6))
    assert frame.extra["camera_pose"].shape == (4, 4)


def test_cleargrasp_errors(tmp_path):
    folder = tmp_path / "d435"
    write_cleargrasp_real(folder)
    (folder / "camera_intrinsics.yaml").write_text("xres: 32\nyres: 18\nfx: 23\n")
    with pytest.raises(FileFormatError, match=r"camera_intrinsics.yaml: camera intrinsics lack.*'fy'"):
        open_dataset(tmp_path, "cleargrasp")[0]
    (folder / "camera_intrinsics.yaml").unlink()
    with pytest.raises(FileNotFoundError, match="has no camera_intrinsics.yaml"):
        open_dataset(tmp_path, "cleargrasp")
    with pytest.raises(ValueError, match="kind must be one of"):
        open_dataset(tmp_path, "cleargrasp", kind="sim")


def test_real_cleargrasp_d435_frames(testdata_dir):
    data = open_dataset(testdata_dir / "cleargrasp-real-d435", "cleargrasp")
    assert len(data) == 2
    for frame in data:
        np.testing.assert_array_equal(frame.K, [[921, 0, 642], [0, 921, 359], [0, 0, 1]])
        assert frame.rgb.shape == (720, 1280, 3)
        for depth in (frame.raw_depth, frame.gt_depth):
            present = depth[depth > 0]
            assert present.min() >= 0.3 and present.max() <= 1.5
        assert 0.01 < frame.mask.mean() < 0.2
        missing = (frame.raw_depth[frame.mask & (frame.gt_depth > 0)] == 0).mean()
        assert 0.22 <= missing <= 0.75


def test_real_cleargrasp_synthetic_frames(testdata_dir):
    data = open_dataset(testdata_dir / "cleargrasp-synthetic", "cleargrasp")
    assert len(data) == 3
    frame = data[1]
    assert frame.rgb.shape == (1080, 1920, 3) and frame.mask.any()
    assert (frame.raw_depth[frame.mask] == 0).all()
    np.testing.assert_allclose(frame.K[0, 2], 959.5)
    assert 1300 < frame.K[0, 0] < 1450  # 1.21 rad horizontal field of view at 1920 px
    present = frame.gt_depth[frame.gt_depth > 0]
    assert 0.3 < np.median(present) < 2.0
