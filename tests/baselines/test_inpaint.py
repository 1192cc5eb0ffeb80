"""The inpainting baseline on synthetic planes and on the real ClearGrasp frames."""

from __future__ import annotations

import numpy as np
import pytest

from aispo.baselines import inpaint_depth
from aispo.data.io import read_depth, read_mask
from aispo.metrics import frame_metrics


def test_fills_a_hole_in_a_slanted_plane():
    yy, xx = np.mgrid[0:64, 0:64]
    plane = (0.5 + 0.004 * xx + 0.002 * yy).astype(np.float32)
    raw = plane.copy()
    raw[20:40, 20:40] = 0
    filled = inpaint_depth(raw)
    assert filled.dtype == np.float32 and filled.shape == raw.shape
    assert np.abs(filled - plane)[20:40, 20:40].max() < 0.03
    assert np.array_equal(filled[raw > 0].round(4), raw[raw > 0].round(4))  # 0.1 mm units


@pytest.mark.parametrize("method", ["ns", "telea"])
def test_masked_pixels_are_replaced_and_stay_in_range(method):
    raw = np.full((32, 32), 0.8, np.float32)
    raw[10:20, 10:20] = 1.6  # glass showing the far floor
    mask = np.zeros((32, 32), bool)
    mask[10:20, 10:20] = True
    filled = inpaint_depth(raw, mask, method=method)
    assert np.allclose(filled[mask], 0.8, atol=1e-3)


def test_bad_inputs():
    with pytest.raises(ValueError, match="NaN"):
        inpaint_depth(np.full((4, 4), np.nan, np.float32))
    with pytest.raises(ValueError, match="mask: shape"):
        inpaint_depth(np.ones((4, 4), np.float32), np.ones((4, 5), bool))
    with pytest.raises(ValueError, match="method"):
        inpaint_depth(np.ones((4, 4), np.float32), method="magic")
    assert (inpaint_depth(np.zeros((4, 4), np.float32)) == 0).all()


def test_real_cleargrasp_frames_improve_on_raw(shared_dir):
    root = shared_dir / "realdata" / "cleargrasp-real-d435"
    for frame in ("000000080", "000000123"):
        raw = read_depth(root / f"{frame}-transparent-depth-img.exr")
        gt = read_depth(root / f"{frame}-opaque-depth-img.exr")
        mask = read_mask(root / f"{frame}-mask.png")
        filled = inpaint_depth(raw, mask)
        assert filled[mask].min() > 0.3 and filled[mask].max() < 1.5
        raw_mae = frame_metrics(raw, gt, mask, "cleargrasp")["object"]["mae"]
        fill_mae = frame_metrics(filled, gt, mask, "cleargrasp")["object"]["mae"]
        assert fill_mae < raw_mae
