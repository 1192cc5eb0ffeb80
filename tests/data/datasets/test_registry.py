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
