"""The inpainting baseline on synthetic planes and on the real ClearGrasp frames."""

from __future__ import annotations

import numpy as np
import pytest

from aispo.baselines import inpaint_depth
from aispo.baselines.inpaint import PIPELINE_FILLS, inpaint_near_side, pipeline_fill
from aispo.config import INPUT_FILLS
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


def _bottle_against_a_wall():
    """A table at 0.6 m with a wall at 2.5 m above row 20, and a tall object from row 10 to 50 whose pixels the
    sensor read as the table or the wall behind it."""
    raw = np.full((64, 64), 0.6, np.float32)
    raw[:20] = 2.5
    mask = np.zeros((64, 64), bool)
    mask[10:50, 28:36] = True
    return raw, mask


def test_near_side_fill_keeps_the_wall_out_of_the_object():
    raw, mask = _bottle_against_a_wall()
    plain, near = inpaint_depth(raw, mask), inpaint_near_side(raw, mask)
    top = mask & (np.arange(64)[:, None] < 20)  # the rows seen against the wall
    assert plain[top].max() > 2.0  # plain inpainting carries the wall 1.9 m into the object
    assert np.abs(near[mask] - 0.6).max() < 0.02  # the near side's depth, the table it stands on
    assert np.array_equal(near[~mask], plain[~mask])  # outside the mask it is inpainting's


def test_near_side_fill_treats_each_object_on_its_own():
    raw = np.full((64, 96), 0.6, np.float32)
    raw[:, 48:] = 1.2  # the right half a farther surface
    mask = np.zeros((64, 96), bool)
    mask[20:40, 10:20] = mask[20:40, 70:80] = True
    near = inpaint_near_side(raw, mask)
    assert np.allclose(near[20:40, 10:20], 0.6, atol=1e-3) and np.allclose(near[20:40, 70:80], 1.2, atol=1e-3)


def test_tighter_near_side_keeps_the_far_table_out_of_a_tall_objects_top():
    # A table receding from 0.60 m at the bottom row to 0.85 m at the top, a standing object on rows 10-50.
    raw = np.repeat(np.linspace(0.85, 0.60, 64, dtype=np.float32)[:, None], 64, axis=1)
    mask = np.zeros((64, 64), bool)
    mask[10:50, 28:36] = True
    top = mask & (np.arange(64)[:, None] < 24)
    plain, near = inpaint_depth(raw, mask), pipeline_fill("inpaint_near", raw, mask)
    tight = pipeline_fill("inpaint_near_tight", raw, mask)
    assert plain[top].mean() > near[top].mean() + 0.01 > tight[top].mean() + 0.02
    assert tight[mask].max() < near[mask].max() - 0.02  # no source more than 4 % (not 8 %) behind the near side


def test_near_side_fill_without_surroundings_is_plain_inpainting():
    raw, mask = _bottle_against_a_wall()
    assert np.array_equal(inpaint_near_side(raw, None), inpaint_depth(raw))
    assert np.array_equal(inpaint_near_side(raw, np.zeros_like(mask)), inpaint_depth(raw))
    raw[:] = 0  # nothing measured anywhere
    assert (inpaint_near_side(raw, mask) == 0).all()
    with pytest.raises(ValueError, match="mask: shape"):
        inpaint_near_side(raw, mask[:, :10])


def test_pipeline_fill_names_the_fills_it_computes():
    raw, mask = _bottle_against_a_wall()
    assert np.array_equal(pipeline_fill("inpaint_near", raw, mask), inpaint_near_side(raw, mask))
    assert np.array_equal(pipeline_fill("inpaint", raw, mask), inpaint_depth(raw, mask))
    assert np.array_equal(pipeline_fill("inpaint_near_tight", raw, mask), inpaint_near_side(raw, mask, behind=0.04))
    with pytest.raises(ValueError, match="push_pull"):
        pipeline_fill("push_pull", raw, mask)
    assert set(PIPELINE_FILLS) == set(INPUT_FILLS) - {"push_pull"}  # every fill a config may name is computed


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
        # The bottles stand in front of the table seen through them: the near side's fill is closer to the truth
        # (object MAE 113 -> 59 mm on frame 080, 34 -> 23 mm on 123 at 1280x720).
        near_mae = frame_metrics(inpaint_near_side(raw, mask), gt, mask, "cleargrasp")["object"]["mae"]
        assert near_mae < 0.8 * fill_mae
