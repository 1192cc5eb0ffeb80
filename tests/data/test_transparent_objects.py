"""The wg-perception/transparent_objects sample layout: the shipped Kinect v1 frame, and a broken depth file."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from aispo.data import open_dataset
from aispo.data.io import FileFormatError


def test_the_shipped_kinect_frame_reads_in_metres_with_its_intrinsics(testdata_dir):
    frames = open_dataset(testdata_dir / "kinect-glasses", format="transparent_objects")
    assert len(frames) == 1
    frame = frames[0]
    assert frame.rgb.shape == (480, 640, 3) and frame.raw_depth.dtype == np.float32
    valid = frame.raw_depth[frame.raw_depth > 0]
    assert 0.3 < np.median(valid) < 3.0 and (frame.raw_depth == 0).mean() > 0.01  # NaN became 0
    np.testing.assert_allclose(frame.K, [[525, 0, 320.5], [0, 525, 240.5], [0, 0, 1]])
    assert frame.gt_depth is None and not frame.mask.any()


def test_a_truncated_depth_file_names_itself(testdata_dir, tmp_path):
    folder = tmp_path / "glasses"
    shutil.copytree(testdata_dir / "kinect-glasses", folder)
    data = (folder / "depth.xml.gz").read_bytes()
    (folder / "depth.xml.gz").write_bytes(data[: len(data) // 3])
    with pytest.raises(FileFormatError, match="depth.xml.gz: not a readable gzip file"):
        open_dataset(tmp_path, format="transparent_objects")[0]
