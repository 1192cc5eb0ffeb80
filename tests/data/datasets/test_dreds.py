"""DREDS and STD loaders on fixtures written in their exact layouts."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from aispo.data import open_dataset
from aispo.data.io import FileFormatError

from ..layouts import H, W, write_dreds_frame, write_std_frame


def test_dreds_reads_metres_mask_materials_and_scaled_K(tmp_path):
    expected = write_dreds_frame(tmp_path / "DREDS-CatKnown" / "train" / "00001")
    write_dreds_frame(tmp_path / "DREDS-CatKnown" / "train" / "00001", prefix="0001", seed=1)
    write_dreds_frame(tmp_path / "DREDS-CatKnown" / "val" / "00002")
    data = open_dataset(tmp_path / "DREDS-CatKnown", format="dreds", split="train")
    assert len(data) == 2
    frame = data[0]
    assert frame.source["id"] == "train/00001/0000" and frame.source["format"] == "dreds"
    np.testing.assert_array_equal(frame.rgb, expected["rgb"])
    np.testing.assert_array_equal(frame.gt_depth, expected["gt"])
    np.testing.assert_array_equal(frame.raw_depth, expected["raw"])
    np.testing.assert_array_equal(frame.instances, expected["instances"])
    np.testing.assert_array_equal(frame.mask, expected["mask"])  # transparent (1) and specular (3), not diffuse
    assert frame.material == {1: "transparent", 2: "diffuse", 3: "specular"}
    assert frame.category == {1: "bottle", 2: "can", 3: "mug"}
    # 446.31 at 640x360 scaled to 32x18, principal point stays centred
    np.testing.assert_allclose(frame.K, [[446.31 * W / 640, 0, (W - 1) / 2], [0, 446.31 * H / 360, (H - 1) / 2],
                                         [0, 0, 1]])
    assert len(open_dataset(tmp_path / "DREDS-CatKnown", format="dreds")) == 3  # no split: every split
    assert data[-1].source["id"] == "train/00001/0001"
    with pytest.raises(IndexError, match="out of range"):
        data[2]


def test_dreds_long_meta_and_instance_zero(tmp_path):
    folder = tmp_path / "test" / "00000"
    write_dreds_frame(folder, long_meta=True)
    frame = open_dataset(tmp_path, "dreds", split="test")[0]
    assert frame.material[1] == "transparent" and frame.extra["meta"][1]["synset"] == "02876657"
    # an instance written as id 0 must not vanish into the background: ids shift by one
    (folder / "0000_meta.txt").write_text("0 1 2\n2 4 1\n3 6 3\n")
    ids = np.where(frame.instances == 1, 0, np.where(frame.instances == 0, 255, frame.instances))
    r = (ids / 255.0).astype(np.float32)
    cv2.imwrite(str(folder / "0000_mask.exr"), np.dstack([r, r, r]))
    shifted = open_dataset(tmp_path, "dreds", split="test")[0]
    assert shifted.extra["instance_id_offset"] == 1
    assert shifted.material == {1: "transparent", 3: "diffuse", 4: "specular"}
    np.testing.assert_array_equal(shifted.mask, frame.mask)


def test_dreds_missing_gt_unknown_split_and_bad_meta(tmp_path):
    folder = tmp_path / "train" / "00000"
    write_dreds_frame(folder)
    write_dreds_frame(folder, prefix="0001")
    (folder / "0001_depth_120.exr").unlink()
    with pytest.raises(FileNotFoundError, match="0001_depth_120.exr"):
        open_dataset(tmp_path, "dreds", split="train")
    lenient = open_dataset(tmp_path, "dreds", split="train", strict=False)
    assert len(lenient) == 1 and "0001_depth_120.exr" in str(lenient.problems[0])
    with pytest.raises(FileNotFoundError, match="split folder not found.*'train'"):
        open_dataset(tmp_path, "dreds", split="val")
    (folder / "0000_meta.txt").write_text("1 1 9\n")
    with pytest.raises(FileFormatError, match=r"0000_meta.txt:1: material code 9"):
        lenient[0]


def test_dreds_millimetres_in_exr_is_an_error(tmp_path):
    from ..layouts import write_exr
    folder = tmp_path / "train" / "00000"
    expected = write_dreds_frame(folder)
    write_exr(folder / "0000_depth_120.exr", expected["gt"] * 1000)
    with pytest.raises(FileFormatError, match=r"0000_depth_120.exr: depth reaches 800 m.*millimetres"):
        open_dataset(tmp_path, "dreds")[0]


def test_std_gt_names_png_mask_and_intrinsics(tmp_path):
    expected = write_std_frame(tmp_path / "STD-CatKnown" / "test_0")
    write_std_frame(tmp_path / "STD-CatKnown" / "test_0", prefix="0001", gt_name="_depth_0.exr", with_meta=False)
    data = open_dataset(tmp_path / "STD-CatKnown", "std")
    assert len(data) == 2
    first, second = data[0], data[1]
    np.testing.assert_array_equal(first.gt_depth, expected["gt"])
    np.testing.assert_array_equal(second.gt_depth, expected["gt"])
    np.testing.assert_array_equal(first.raw_depth, expected["raw"])
    np.testing.assert_array_equal(first.mask, expected["mask"])
    assert second.mask.sum() == (expected["instances"] > 0).sum()  # no meta: every object counts
    np.testing.assert_allclose(first.K[0, 0], 918.295 * W / 1280)
    np.testing.assert_allclose(first.K[1, 1], 917.544 * H / 720)
    (tmp_path / "STD-CatKnown" / "test_0" / "0001_depth_0.exr").unlink()
    with pytest.raises(FileNotFoundError, match="0001_gt_depth.exr"):
        open_dataset(tmp_path / "STD-CatKnown", "std")
