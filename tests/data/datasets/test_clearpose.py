"""ClearPose: uint16 depth at factor_depth, per-frame intrinsics and poses from metadata.mat."""

from __future__ import annotations

import numpy as np
import pytest

from aispo.data import open_dataset
from aispo.data.io import FileFormatError

from ..layouts import CLEARPOSE_K, write_clearpose


def test_clearpose_reads_depth_labels_and_metadata(tmp_path):
    expected = write_clearpose(tmp_path)
    data = open_dataset(tmp_path, "clearpose")
    assert len(data) == 2 and data[1].source["id"] == "set1/scene1/000001"
    frame = data[0]
    np.testing.assert_allclose(frame.raw_depth, expected["raw"], atol=1e-6)
    np.testing.assert_allclose(frame.gt_depth, expected["gt"], atol=1e-6)
    np.testing.assert_array_equal(frame.instances, expected["label"])
    np.testing.assert_array_equal(frame.mask, expected["mask"])
    np.testing.assert_array_equal(frame.K, CLEARPOSE_K)
    assert sorted(frame.extra["object_poses"]) == [5, 17]
    np.testing.assert_allclose(frame.extra["object_poses"][17][:3, 3], [0.0, 0.1, 0.5])
    assert len(open_dataset(tmp_path, "clearpose", split="set1/scene1")) == 2
    assert len(open_dataset(tmp_path, "clearpose", split="set1")) == 2
    with pytest.raises(FileNotFoundError, match="set9"):
        open_dataset(tmp_path, "clearpose", split="set9")


def test_clearpose_errors(tmp_path):
    write_clearpose(tmp_path)
    scene = tmp_path / "set1" / "scene1"
    (scene / "metadata.mat").write_bytes(b"not a mat file at all")
    with pytest.raises(FileFormatError, match="metadata.mat"):
        open_dataset(tmp_path, "clearpose")[0]
    (scene / "metadata.mat").unlink()
    with pytest.raises(FileNotFoundError, match="no metadata.mat"):
        open_dataset(tmp_path, "clearpose")
    (scene / "000001-depth_true.png").unlink()
    problems = open_dataset(tmp_path, "clearpose", strict=False).problems
    assert any("000001-depth_true.png" in str(p) for p in problems)
