"""The one way into the network and back: sizes, padding, no aspect change, the crop/full-frame identity."""

from __future__ import annotations

import numpy as np
import pytest

from aispo import preprocess
from aispo.baselines import inpaint_depth
from aispo.baselines.inpaint import inpaint_near_side
from aispo.config import InputConfig, load_config

TINY = load_config("tiny").model.input


@pytest.mark.parametrize(("frame", "scaled", "padded"), [
    ((720, 1280), (240, 427), (240, 432)),  # RealSense 16:9: short side to 240, width padded to 16
    ((480, 640), (240, 320), (240, 320)),  # 4:3: the training size itself
    ((240, 320), (240, 320), (240, 320)),
    ((640, 480), (320, 240), (320, 240)),  # portrait keeps its aspect too
    ((1080, 1920), (240, 427), (240, 432)),
])
def test_plan_keeps_the_aspect_and_pads_to_the_multiple(frame, scaled, padded):
    layout = preprocess.plan(frame, TINY)
    assert layout.scaled == scaled and layout.padded == padded
    assert abs(scaled[1] / scaled[0] - frame[1] / frame[0]) < 0.01


def test_squeeze_fit_is_the_legacy_square_resize():
    spec = InputConfig(size=(256, 256), fit="squeeze")
    assert preprocess.plan((720, 1280), spec).padded == (256, 256)


def _frame(h, w, seed=0):
    rng = np.random.default_rng(seed)
    rgb = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    raw = rng.uniform(0.4, 1.2, (h, w)).astype(np.float32)
    raw[rng.uniform(size=(h, w)) < 0.2] = 0
    mask = np.zeros((h, w), bool)
    mask[h // 3: h // 2, w // 3: w // 2] = True
    return rgb, raw, mask


def test_network_inputs_have_the_padded_size_and_zero_depth_in_the_padding():
    rgb, raw, mask = _frame(720, 1280)
    x = preprocess.to_network(rgb, raw, mask, TINY)
    assert x.rgb.shape == (1, 3, 240, 432) and x.raw_depth.shape == (1, 1, 240, 432)
    assert x.mask.shape == (1, 1, 240, 432) and x.rgb.dtype == np.float32
    assert float(x.rgb.min()) >= 0 and float(x.rgb.max()) <= 1
    assert np.all(x.raw_depth[..., 427:] == 0) and np.all(x.mask[..., 427:] == 0)
    # RGB padding repeats the last column
    np.testing.assert_array_equal(x.rgb[..., 431], x.rgb[..., 426])


def test_output_comes_back_at_the_frame_size_from_the_unpadded_part():
    rgb, raw, mask = _frame(720, 1280)
    x = preprocess.to_network(rgb, raw, mask, TINY)
    fake = np.zeros((1, 1, 240, 432), np.float32)
    fake[..., :427] = 1.0
    fake[..., 427:] = 99.0  # padding must never reach the output
    out = preprocess.from_network(fake, x.layout)
    assert out.shape == (720, 1280) and out.dtype == np.float32
    np.testing.assert_array_equal(out, np.ones((720, 1280), np.float32))


def test_a_4_3_centre_crop_reaches_the_network_at_the_same_pixel_scale_as_its_16_9_frame():
    """No distortion: the crop's network input is exactly the matching window of the full frame's input."""
    rgb, raw, mask = _frame(480, 864, seed=3)  # 16:9; its 4:3 centre crop is 480 x 640 at column 112
    crop = (slice(None), slice(112, 112 + 640))
    full = preprocess.to_network(rgb, raw, mask, TINY)
    part = preprocess.to_network(rgb[crop], raw[crop], mask[crop], TINY)
    assert part.layout.scaled == (240, 320) and full.layout.scaled == (240, 432)
    window = (..., slice(None), slice(56, 56 + 320))
    np.testing.assert_array_equal(part.raw_depth, full.raw_depth[window])
    np.testing.assert_array_equal(part.mask, full.mask[window])
    np.testing.assert_allclose(part.rgb, full.rgb[window], atol=1 / 255)


def test_an_inpaint_model_gets_the_inpainting_of_the_scaled_frame_padded_by_its_edge():
    rgb, raw, mask = _frame(720, 1280)
    x = preprocess.to_network(rgb, raw, mask, TINY)
    assert TINY.fill == "inpaint" and x.fill.shape == (1, 1, 240, 432)
    scaled_raw = x.raw_depth[0, 0, :, :427]
    scaled_mask = x.mask[0, 0, :, :427] > 0
    np.testing.assert_array_equal(x.fill[0, 0, :, :427], inpaint_depth(scaled_raw, scaled_mask))
    np.testing.assert_array_equal(x.fill[..., 431], x.fill[..., 426])  # no zero depth for the network to correct
    assert list(x.arrays()) == ["rgb", "raw_depth", "mask", "fill"] and x.arrays()["fill"] is x.fill
    push_pull = preprocess.to_network(rgb, raw, mask, InputConfig(size=(240, 320)))
    assert push_pull.fill is None and list(push_pull.arrays()) == ["rgb", "raw_depth", "mask"]
    near = preprocess.to_network(rgb, raw, mask, InputConfig(size=(240, 320), fill="inpaint_near"))
    np.testing.assert_array_equal(near.fill[0, 0, :, :427], inpaint_near_side(scaled_raw, scaled_mask))
