"""TransCG: D435 at 1 mm and L515 at 0.25 mm per unit, split lists, npy intrinsics."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from aispo.data import open_dataset
from aispo.data.intrinsics import scale_intrinsics
from aispo.data.io import FileFormatError

from ..layouts import TRANSCG_K, TRANSCG_K_L515, H, W, write_transcg


def test_transcg_scales_splits_and_cameras(tmp_path):
    expected = write_transcg(tmp_path)
    train = open_dataset(tmp_path, "transcg", split="train")  # the folder above data/ works too
    assert [f.source["id"] for f in (train[0], train[1])] == ["scene1/0/D435", "scene1/0/L515"]
    d435, l515 = train[0], train[1]
    for frame in (d435, l515):  # the same scene in metres through both depth scales
        np.testing.assert_allclose(frame.raw_depth, expected["raw"], atol=1e-6)
        np.testing.assert_allclose(frame.gt_depth, expected["gt"], atol=1e-6)
        np.testing.assert_array_equal(frame.mask, expected["mask"])
        assert frame.extra["mask_material"] == "transparent"
    assert d435.extra["depth_scale_m"] == 0.001 and l515.extra["depth_scale_m"] == 0.00025
    np.testing.assert_allclose(d435.K, scale_intrinsics(TRANSCG_K, (720, 1280), (H, W)))
    np.testing.assert_allclose(l515.K, scale_intrinsics(TRANSCG_K_L515, (720, 1280), (H, W)))
    test = open_dataset(expected["data"], "transcg", split="test")
    assert len(test) == 1 and test[0].source["id"] == "scene2/3/D435"
    assert len(open_dataset(tmp_path, "transcg", camera="l515")) == 1
    assert len(open_dataset(tmp_path, "transcg")) == 3


def test_transcg_errors(tmp_path):
    expected = write_transcg(tmp_path)
    data = expected["data"]
    with pytest.raises(ValueError, match="split must be one of"):
        open_dataset(tmp_path, "transcg", split="val")
    (data / "scene1" / "0" / "depth2-gt.png").unlink()
    with pytest.raises(FileNotFoundError, match="depth2-gt.png"):
        open_dataset(tmp_path, "transcg", split="train")
    # depth written at 0.01 mm per unit reads as 60 m through TransCG's 1 mm scale: refused, naming the file
    cv2.imwrite(str(data / "scene1" / "0" / "depth1.png"), np.full((H, W), 60000, np.uint16))
    with pytest.raises(FileFormatError, match=r"depth1.png: depth reaches 60 m"):
        open_dataset(tmp_path, "transcg", split="train", camera="d435")[0]
    (data / "camera_intrinsics" / "1-camIntrinsics-D435.npy").unlink()
    with pytest.raises(FileNotFoundError, match="1-camIntrinsics-D435.npy"):
        open_dataset(tmp_path, "transcg", split="test")
