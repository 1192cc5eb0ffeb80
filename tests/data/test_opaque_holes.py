"""Training-time holes in opaque objects' raw depth: only opaque objects lose depth, by the share drawn, in
patches; labels, ground truth and glass stay; the config and the training transform carry it."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from aispo.config import ConfigError, OpaqueHolesConfig, config_from_dict, load_config
from aispo.data.opaque_holes import blob_field, punch_opaque_holes
from aispo.data.record import Frame
from aispo.data.transforms import FrameTransform
from aispo.train.engine import train_transform

from .layouts import three_objects_on_a_table


def table_scene() -> Frame:
    """120 x 160: a glass (id 1), two opaque boxes (ids 2, 3), a table; raw depth everywhere but 5 holes in box 3."""
    frame = three_objects_on_a_table(("transparent", "diffuse", "diffuse"))
    frame.raw_depth[80, 120:125] = 0.0
    return frame


def test_every_opaque_object_loses_the_share_drawn_and_nothing_else_changes():
    frame = table_scene()
    out = punch_opaque_holes(frame, np.random.default_rng(3), OpaqueHolesConfig(p=1.0, fraction=(0.4, 0.4)))
    for instance in (2, 3):
        measured = (frame.instances == instance) & (frame.raw_depth > 0)
        lost = measured & (out.raw_depth == 0)
        assert lost.sum() / measured.sum() == pytest.approx(0.4, abs=0.01)
    untouched = ~np.isin(frame.instances, (2, 3))
    np.testing.assert_array_equal(out.raw_depth[untouched], frame.raw_depth[untouched])  # glass and table
    kept = out.raw_depth > 0
    np.testing.assert_array_equal(out.raw_depth[kept], frame.raw_depth[kept])  # removed, never moved
    assert out.gt_depth is frame.gt_depth and out.mask is frame.mask and out.instances is frame.instances
    assert np.count_nonzero(frame.raw_depth == 0) == 5  # the input frame is not written to


def test_holes_come_in_patches_not_single_pixels():
    frame = table_scene()
    out = punch_opaque_holes(frame, np.random.default_rng(0), OpaqueHolesConfig(p=1.0, fraction=(0.5, 0.5),
                                                                                blob_px=12.0))
    holes = ((frame.instances == 2) & (out.raw_depth == 0)).astype(np.uint8)
    patches = cv2.connectedComponents(holes, connectivity=8)[0] - 1
    # 50 x 50 pixels, half of them lost: a handful of patches (salt-and-pepper would give hundreds).
    assert 1 <= patches <= 12


def test_blob_field_is_smooth_at_the_pitch_asked():
    field = blob_field((96, 128), 16.0, np.random.default_rng(1))
    assert field.shape == (96, 128) and field.dtype == np.float32
    step = np.abs(np.diff(field, axis=1)).mean()
    assert step < 0.25 * field.std()  # neighbours are alike: a pixel moves a fraction of the field's spread


def test_chance_zero_and_frames_without_instances_come_back_unchanged():
    frame = table_scene()
    rng = np.random.default_rng(0)
    assert punch_opaque_holes(frame, rng, OpaqueHolesConfig(p=0.0)) is frame
    bare = Frame(rgb=frame.rgb, raw_depth=frame.raw_depth, gt_depth=None, mask=frame.mask, K=frame.K)
    assert punch_opaque_holes(bare, rng, OpaqueHolesConfig(p=1.0)) is bare


def test_the_chance_is_per_object():
    frame = table_scene()
    config = OpaqueHolesConfig(p=0.5, fraction=(0.3, 0.3))
    hit = np.zeros(2)
    for seed in range(200):
        out = punch_opaque_holes(frame, np.random.default_rng(seed), config)
        hit += [np.any((frame.instances == i) & (out.raw_depth == 0) & (frame.raw_depth > 0)) for i in (2, 3)]
    assert np.all(np.abs(hit / 200 - 0.5) < 0.1)


def test_config_and_training_transform_carry_it():
    base = load_config("segmenter")
    assert base.train.opaque_holes == OpaqueHolesConfig()  # off unless asked
    config = config_from_dict({"base": "segmenter", "train": {"opaque_holes": {"p": 0.5, "fraction": [0.1, 0.3]}}})
    assert config.train.opaque_holes == OpaqueHolesConfig(p=0.5, fraction=(0.1, 0.3))
    transform = train_transform(config)
    assert transform.opaque_holes == config.train.opaque_holes
    frame = table_scene()
    train = FrameTransform(size=None, train=True, flip_p=0.0, crop_min=1.0, brightness=0, contrast=0, saturation=0,
                           hue=0, opaque_holes=OpaqueHolesConfig(p=1.0))
    assert np.count_nonzero(train(frame, np.random.default_rng(0)).raw_depth == 0) > 5
    evaluation = FrameTransform(size=None, opaque_holes=OpaqueHolesConfig(p=1.0))
    np.testing.assert_array_equal(evaluation(frame).raw_depth, frame.raw_depth)  # never at evaluation


@pytest.mark.parametrize(("values", "named"), [({"p": 1.5}, "opaque_holes.p"),
                                               ({"fraction": [0.6, 0.2]}, "opaque_holes.fraction"),
                                               ({"fraction": [0.2, 1.2]}, "opaque_holes.fraction"),
                                               ({"blob_px": 0}, "opaque_holes.blob_px")])
def test_out_of_range_settings_are_refused_by_name(values, named):
    with pytest.raises(ConfigError, match=named):
        config_from_dict({"base": "segmenter", "train": {"opaque_holes": values}})
