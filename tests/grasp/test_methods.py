from __future__ import annotations

import pytest

from aispo.data import open_dataset
from aispo.methods import available, checked_depth, get_method


def test_registry(glass_root, tmp_path):
    frame = open_dataset(glass_root, "synthetic")[0]
    assert {"gt", "raw", "inpaint", "aispo"} <= set(available())
    assert get_method("gt")(frame) is frame.gt_depth
    filled = checked_depth("inpaint", get_method("inpaint")(frame), frame)
    assert filled.shape == frame.size and (filled[frame.mask] > 0).all()
    with pytest.raises(ValueError, match="unknown depth method 'nope'"):
        get_method("nope")
    with pytest.raises(ValueError, match="checkpoint folder not found"):
        get_method("aispo", tmp_path / "no-model")
    with pytest.raises(ValueError, match="no factory 'nothing'"):
        get_method("aispo.methods:nothing")
    with pytest.raises(ValueError, match="millimetres"):
        checked_depth("x", frame.gt_depth * 1000, frame)
    with pytest.raises(ValueError, match="expected \\(H, W\\)"):
        checked_depth("x", frame.gt_depth[:10], frame)
