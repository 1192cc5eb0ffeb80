"""Training-time true returns on glass and metal: only transparent and specular objects change, to their true
depth, by the share drawn, in patches; labels and ground truth stay; the config and the training transform carry
it and refuse bad settings by name."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from aispo.config import ConfigError, TrueReturnsConfig, config_from_dict, load_config
from aispo.data.record import Frame
from aispo.data.transforms import FrameTransform
from aispo.data.true_returns import return_true_depth
from aispo.train.engine import train_transform

from .layouts import three_objects_on_a_table


def glass_metal_box() -> Frame:
    """120 x 160 on a table at 0.8 m: a glass (id 1) whose raw depth reads the table through it or is missing,
    a metal can (id 2) with holes, an opaque box (id 3) measured right."""
    frame = three_objects_on_a_table(("transparent", "specular", "diffuse"))
    frame.raw_depth[20:45, 10:50] = 0.8  # read through
    frame.raw_depth[45:70, 10:50] = 0.0  # lost
    frame.raw_depth[30:90:3, 60:110] = 0.0
    return frame


def test_each_glass_and_metal_object_returns_its_true_depth_on_the_share_drawn():
    frame = glass_metal_box()
    config = TrueReturnsConfig(p=1.0, fraction=(0.6, 0.6), noise=0.001)
    out = return_true_depth(frame, np.random.default_rng(2), config)
    for instance in (1, 2):
        pixels = frame.instances == instance
        # With some noise every returned pixel changes, where the sensor was right too: the share drawn exactly.
        changed = pixels & (out.raw_depth != frame.raw_depth)
        assert changed.sum() / pixels.sum() == pytest.approx(0.6, abs=0.01)
        np.testing.assert_allclose(out.raw_depth[changed], frame.gt_depth[changed], rtol=0.006)
    opaque_or_table = ~np.isin(frame.instances, (1, 2))
    np.testing.assert_array_equal(out.raw_depth[opaque_or_table], frame.raw_depth[opaque_or_table])
    assert out.gt_depth is frame.gt_depth and out.mask is frame.mask and out.instances is frame.instances
    assert np.count_nonzero(frame.raw_depth == 0.0) == 25 * 40 + 20 * 50  # the input frame is not written to


def test_returns_carry_the_relative_noise_asked():
    frame = glass_metal_box()
    out = return_true_depth(frame, np.random.default_rng(0), TrueReturnsConfig(p=1.0, fraction=(1.0, 1.0),
                                                                              noise=0.01))
    glass = frame.instances == 1
    relative = out.raw_depth[glass] / frame.gt_depth[glass] - 1.0
    assert abs(relative.mean()) < 0.002 and relative.std() == pytest.approx(0.01, rel=0.1)


def test_returns_come_in_patches_not_single_pixels():
    frame = glass_metal_box()
    out = return_true_depth(frame, np.random.default_rng(0), TrueReturnsConfig(p=1.0, fraction=(0.5, 0.5),
                                                                              noise=0.0))
    lost_before = (frame.instances == 1) & (frame.raw_depth == 0)
    filled = (lost_before & (out.raw_depth > 0)).astype(np.uint8)
    patches = cv2.connectedComponents(filled, connectivity=8)[0] - 1
    assert 1 <= patches <= 10 and filled.sum() > 100  # 25 x 40 lost pixels, some patches of them filled


def test_the_chance_is_per_object_and_zero_or_no_labels_change_nothing():
    frame = glass_metal_box()
    config = TrueReturnsConfig(p=0.5, fraction=(1.0, 1.0))
    hit = np.zeros(2)
    for seed in range(200):
        out = return_true_depth(frame, np.random.default_rng(seed), config)
        hit += [np.any((frame.instances == i) & (out.raw_depth != frame.raw_depth)) for i in (1, 2)]
    assert np.all(np.abs(hit / 200 - 0.5) < 0.1)
    rng = np.random.default_rng(0)
    assert return_true_depth(frame, rng, TrueReturnsConfig(p=0.0)) is frame
    bare = Frame(rgb=frame.rgb, raw_depth=frame.raw_depth, gt_depth=None, mask=frame.mask, K=frame.K,
                 instances=frame.instances, material=frame.material)
    assert return_true_depth(bare, rng, TrueReturnsConfig(p=1.0)) is bare


def test_config_and_training_transform_carry_it():
    assert load_config("segmenter").train.true_returns == TrueReturnsConfig()  # off unless asked
    config = config_from_dict({"base": "segmenter", "train": {"true_returns": {"p": 0.5, "fraction": [0.2, 0.9]}}})
    assert config.train.true_returns == TrueReturnsConfig(p=0.5, fraction=(0.2, 0.9))
    assert train_transform(config).true_returns == config.train.true_returns
    frame = glass_metal_box()
    train = FrameTransform(size=None, train=True, flip_p=0.0, crop_min=1.0, brightness=0, contrast=0, saturation=0,
                           hue=0, true_returns=TrueReturnsConfig(p=1.0, fraction=(1.0, 1.0)))
    assert np.count_nonzero(train(frame, np.random.default_rng(0)).raw_depth == 0) == 0
    evaluation = FrameTransform(size=None, true_returns=TrueReturnsConfig(p=1.0))
    np.testing.assert_array_equal(evaluation(frame).raw_depth, frame.raw_depth)  # never at evaluation


@pytest.mark.parametrize(("values", "named"), [({"p": -0.1}, "true_returns.p"),
                                               ({"fraction": [0.9, 0.3]}, "true_returns.fraction"),
                                               ({"blob_px": -2}, "true_returns.blob_px"),
                                               ({"noise": 0.7}, "true_returns.noise")])
def test_out_of_range_settings_are_refused_by_name(values, named):
    with pytest.raises(ConfigError, match=named):
        config_from_dict({"base": "segmenter", "train": {"true_returns": values}})
