"""Reading intrinsics from the files cameras and datasets ship, and keeping K right through resizes."""

from __future__ import annotations

import numpy as np
import pytest

from aispo.data.intrinsics import (
    centred_intrinsics,
    crop_intrinsics,
    flip_intrinsics,
    intrinsics_from_fov,
    intrinsics_matrix,
    read_cleargrasp_yaml,
    read_npy_intrinsics,
    read_opencv_yaml,
    read_realsense_txt,
    scale_intrinsics,
)
from aispo.data.io import FileFormatError


def test_cleargrasp_yaml_from_testdata(testdata_dir):
    K, size = read_cleargrasp_yaml(testdata_dir / "cleargrasp-real-d435" / "camera_intrinsics.yaml")
    np.testing.assert_array_equal(K, [[921, 0, 642], [0, 921, 359], [0, 0, 1]])
    assert size == (720, 1280)


def test_opencv_yaml_kinect_camera(testdata_dir):
    K, size = read_opencv_yaml(testdata_dir / "kinect-glasses" / "camera.yml")
    np.testing.assert_allclose(K, [[525, 0, 320.5], [0, 525, 240.5], [0, 0, 1]])
    assert size == (480, 640)


def test_realsense_enumerate_devices_text(shared_dir):
    path = shared_dir / "realdata" / "d3roma-d415" / "intrinsics.txt"
    if not path.is_file():
        pytest.skip(f"{path} (CC BY-NC, not copied into the project) is absent")
    K = read_realsense_txt(path, "Color", (360, 640))
    np.testing.assert_allclose(K, [[454.445556640625, 0, 312.513153076172], [0, 453.388824462891, 173.245956420898],
                                   [0, 0, 1]])
    depth = read_realsense_txt(path, "Depth", (720, 1280))
    assert depth[0, 0] == pytest.approx(887.829284667969)
    with pytest.raises(FileFormatError, match="no intrinsics for stream 'Color' at 1x1; found"):
        read_realsense_txt(path, "Color", (1, 1))


def test_scaling_crop_flip_and_fov():
    K = centred_intrinsics(446.31, 446.31, (360, 640))
    assert K[0, 2] == 319.5 and K[1, 2] == 179.5
    half = scale_intrinsics(K, (360, 640), (180, 320))
    np.testing.assert_allclose(half, [[223.155, 0, 159.5], [0, 223.155, 89.5], [0, 0, 1]])
    np.testing.assert_allclose(scale_intrinsics(half, (180, 320), (360, 640)), K)
    np.testing.assert_allclose(crop_intrinsics(K, 10, 20)[:2, 2], [299.5, 169.5])
    np.testing.assert_allclose(flip_intrinsics(intrinsics_matrix(500, 500, 300, 200), 640)[0, 2], 339.0)
    fov = intrinsics_from_fov(np.deg2rad(90), np.deg2rad(60), (100, 200))
    np.testing.assert_allclose([fov[0, 0], fov[1, 1]], [100.0, 50 / np.tan(np.deg2rad(30))])
    with pytest.raises(ValueError, match="field of view"):
        intrinsics_from_fov(4.0, 1.0, (10, 10))


def test_intrinsics_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.yaml"):
        read_cleargrasp_yaml(tmp_path / "nope.yaml")
    bad = tmp_path / "camera_intrinsics.yaml"
    bad.write_text("xres: 640\nyres: 480\nfx: 0\nfy: 500\ncx: 320\ncy: 240\n")
    with pytest.raises(FileFormatError, match="camera_intrinsics.yaml: implausible intrinsics"):
        read_cleargrasp_yaml(bad)
    bad.write_text("fx: [unclosed\n")
    with pytest.raises(FileFormatError, match="not valid YAML"):
        read_cleargrasp_yaml(bad)
    np.save(tmp_path / "k.npy", np.eye(4))
    with pytest.raises(FileFormatError, match="k.npy: intrinsics must be a 3x3"):
        read_npy_intrinsics(tmp_path / "k.npy")
    (tmp_path / "cam.yml").write_text("%YAML:1.0\nwidth: 640\n")
    with pytest.raises(FileFormatError, match="cam.yml: no K"):
        read_opencv_yaml(tmp_path / "cam.yml")
