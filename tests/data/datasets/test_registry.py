"""`open_dataset` picks the loader by name and fails clearly on a wrong name or folder."""

from __future__ import annotations

import numpy as np
import pytest

from aispo.data import FORMATS, open_dataset
from aispo.data.io import read_image

from ..layouts import write_dreds_frame, write_exr


def test_formats_registered():
    assert set(FORMATS) == {"dreds", "std", "transcg", "cleargrasp", "clearpose", "synthetic", "transparent_objects"}


def test_unknown_format_missing_folder_and_empty_folder(tmp_path):
    with pytest.raises(ValueError, match="unknown dataset format 'nyu'; known formats: dreds"):
        open_dataset(tmp_path, "nyu")
    with pytest.raises(FileNotFoundError, match="dataset folder not found: .*absent"):
        open_dataset(tmp_path / "absent", "dreds")
    with pytest.raises(FileNotFoundError, match="no clearpose frames found under"):
        open_dataset(tmp_path, "clearpose")
    write_dreds_frame(tmp_path / "train" / "00000")
    with pytest.raises(TypeError, match="indices must be integers"):
        open_dataset(tmp_path, "DREDS")["0"]


def test_read_image_keeps_rgb_channel_order(tmp_path):
    import cv2
    bgr = np.zeros((2, 3, 3), np.float32)
    bgr[..., 0], bgr[..., 1], bgr[..., 2] = 0.25, 0.5, 0.75  # OpenCV writes B, G, R
    cv2.imwrite(str(tmp_path / "m.exr"), bgr)
    np.testing.assert_array_equal(read_image(tmp_path / "m.exr")[0, 0], [0.75, 0.5, 0.25])
    write_exr(tmp_path / "d.exr", np.ones((2, 3), np.float32), channels=1)
    assert read_image(tmp_path / "d.exr").shape == (2, 3)


def test_several_sources_open_as_one_sequence_in_order(tmp_path):
    from aispo.data import ConcatFrames, data_sources, open_data_spec

    for name, count in (("a", 2), ("b", 3)):
        for index in range(count):
            write_dreds_frame(tmp_path / name / "train" / f"{index:05d}")
    single = open_data_spec(f"dreds:{tmp_path / 'a'}", "train")
    both = open_data_spec(f"dreds:{tmp_path / 'a'}, dreds:{tmp_path / 'b'}", "train")
    assert isinstance(both, ConcatFrames) and len(single) == 2 and len(both) == 5
    assert [str(tmp_path / "b") in both[i].source["path"] for i in range(5)] == [False, False, True, True, True]
    assert both[-1].source["path"] == both[4].source["path"]
    with pytest.raises(IndexError, match="frame 5 out of range: 5 frames in 2 datasets"):
        both[5]
    assert data_sources("dreds:/x,synthetic:y") == ["dreds:/x", "synthetic:y"]
    with pytest.raises(ValueError, match="FORMAT:PATH"):
        data_sources("dreds:/x,/data/y")
