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



def test_aispo_segmented_completes_with_the_segmenters_mask(glass_root):
    import numpy as np

    from aispo.bundled import bundled
    from aispo.infer import DepthCompleter

    frame = open_dataset(glass_root, "synthetic")[0]
    depth = checked_depth("aispo-segmented", get_method("aispo-segmented")(frame), frame)
    expected = DepthCompleter.from_pretrained(bundled("aispo-tiny-synth")).complete(frame.rgb, frame.raw_depth, None)
    assert expected.mask_source == "predicted"
    np.testing.assert_allclose(depth, expected.depth, atol=1e-6)
