"""The training-time redraw of a sensor's returns on glass: heights above the table, dropped read-through
returns, rims returned, what it leaves alone, and that the training transform applies it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aispo.config import ConfigError, GlassReturnsConfig, config_from_dict, load_config
from aispo.data.glass_returns import height_above_table, randomise_glass_returns
from aispo.data.intrinsics import intrinsics_matrix
from aispo.data.record import Frame
from aispo.data.transforms import FrameTransform

TOP_DOWN = np.array([[1.0, 0, 0, 0], [0, -1.0, 0, 0], [0, 0, -1.0, 0.5], [0, 0, 0, 1.0]])  # 0.5 m above the table
ALL = GlassReturnsConfig(drop_wrong_p=1.0, rim_p=1.0, rim_fraction=(1.0, 1.0), rim_noise=0.0)


def cup_from_above(category: str = "cup", lying: bool = False) -> Frame:
    """A 10 cm cup seen straight down from 0.5 m: its rim (a ring at depth 0.4) reads the table through the
    glass (0.5, wrong), its floor (0.49) is read right; a diffuse box (id 2) beside it."""
    h, w = 60, 80
    K = intrinsics_matrix(80.0, 80.0, 39.5, 29.5)
    v, u = np.mgrid[0:h, 0:w]
    r = np.hypot(u - 30, v - 30)
    gt = np.full((h, w), 0.5, np.float32)
    instances = np.zeros((h, w), np.int32)
    instances[r < 14] = 1
    gt[r < 14] = 0.49
    gt[(r >= 11) & (r < 14)] = 0.4
    instances[10:20, 60:75], gt[10:20, 60:75] = 2, 0.45
    raw = gt.copy()
    raw[(r >= 11) & (r < 14)] = 0.5
    return Frame(rgb=np.zeros((h, w, 3), np.uint8), raw_depth=raw, gt_depth=gt, mask=instances == 1, K=K,
                 instances=instances, material={1: "transparent", 2: "diffuse"}, category={1: category, 2: "box"},
                 extra={"camera_pose": TOP_DOWN, "params": {1: {"lying": lying}, 2: {}}})


def test_height_above_table_is_zero_on_the_table_seen_obliquely():
    K = intrinsics_matrix(100.0, 100.0, 49.5, 39.5)
    pitch = np.radians(50.0)
    # camera 0.6 m up, looking down at 50 degrees: z forward = (0, cos, -sin), y down = (0, -sin, -cos)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1] = [1, 0, 0], [0, -np.sin(pitch), -np.cos(pitch)]
    pose[:3, 2], pose[:3, 3] = [0, np.cos(pitch), -np.sin(pitch)], [0, 0, 0.6]
    v, u = np.mgrid[0:80, 0:100].astype(np.float64)
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], -1) @ pose[:3, :3].T
    depth = (0.6 / -rays[..., 2]).astype(np.float32)  # where each ray meets z = 0, along the optical axis
    depth[0, 0] = 0.0
    height = height_above_table(depth, K, pose)
    assert np.isneginf(height[0, 0])
    np.testing.assert_allclose(height.ravel()[1:], 0.0, atol=1e-6)
    np.testing.assert_allclose(height_above_table(np.full((4, 4), 0.2, np.float32), K, TOP_DOWN), 0.3, atol=1e-7)


def test_wrong_returns_are_dropped_and_right_ones_kept():
    frame = cup_from_above()
    out = randomise_glass_returns(frame, np.random.default_rng(0), dataclasses.replace(ALL, rim_p=0.0))
    ring = (frame.gt_depth == np.float32(0.4)) & (frame.instances == 1)
    assert (out.raw_depth[ring] == 0).all()  # 10 cm off: read through the glass
    kept = ~ring
    np.testing.assert_array_equal(out.raw_depth[kept], frame.raw_depth[kept])  # the floor, the box, the table
    assert (frame.raw_depth[ring] == np.float32(0.5)).all()  # the input frame is not modified


def test_an_upright_vessel_returns_its_rim_and_nothing_else_changes():
    frame = cup_from_above()
    out = randomise_glass_returns(frame, np.random.default_rng(0), dataclasses.replace(ALL, drop_wrong_p=0.0))
    ring = (frame.gt_depth == np.float32(0.4)) & (frame.instances == 1)
    np.testing.assert_array_equal(out.raw_depth[ring], frame.gt_depth[ring])
    np.testing.assert_array_equal(out.raw_depth[~ring], frame.raw_depth[~ring])
    noisy = randomise_glass_returns(frame, np.random.default_rng(1), dataclasses.replace(
        ALL, drop_wrong_p=0.0, rim_fraction=(0.5, 0.5), rim_noise=0.01))
    returned = ring & (noisy.raw_depth != frame.raw_depth)
    assert 0.3 < returned.sum() / ring.sum() < 0.7
    assert 0.001 < np.abs(noisy.raw_depth[returned] / 0.4 - 1).mean() < 0.02


@pytest.mark.parametrize("change", [{"category": "plate"}, {"lying": True}])
def test_no_rim_on_objects_without_one(change):
    frame = cup_from_above(**change)
    out = randomise_glass_returns(frame, np.random.default_rng(0), dataclasses.replace(ALL, drop_wrong_p=0.0))
    np.testing.assert_array_equal(out.raw_depth, frame.raw_depth)


def test_frames_it_cannot_reason_about_come_back_unchanged():
    frame = cup_from_above()
    assert randomise_glass_returns(frame, np.random.default_rng(0), GlassReturnsConfig()) is frame
    mirrored = dataclasses.replace(frame, extra={**frame.extra, "hflip": True})
    assert randomise_glass_returns(mirrored, np.random.default_rng(0), ALL) is mirrored
    real = dataclasses.replace(frame, instances=None)
    assert randomise_glass_returns(real, np.random.default_rng(0), ALL) is real


def test_the_training_transform_applies_it_reproducibly_and_evaluation_never():
    frame = cup_from_above()
    config = GlassReturnsConfig(drop_wrong_p=0.5, rim_p=0.5)
    train = FrameTransform(size=None, train=True, flip_p=0.0, crop_min=1.0, brightness=0, contrast=0,
                           saturation=0, hue=0, glass_returns=config)
    draws = [train(frame, np.random.default_rng(seed)).raw_depth for seed in range(12)]
    np.testing.assert_array_equal(draws[3], train(frame, np.random.default_rng(3)).raw_depth)
    assert len({d.tobytes() for d in draws}) > 1  # the regime is drawn, not fixed
    evaluation = dataclasses.replace(train, train=False)
    np.testing.assert_array_equal(evaluation(frame).raw_depth, frame.raw_depth)


def test_config_section():
    assert load_config("tiny").train.glass_returns == GlassReturnsConfig()  # off: it cost real accuracy
    config = config_from_dict({"base": "tiny", "train": {"glass_returns": {"rim_p": 0.5}}})
    assert config.train.glass_returns.rim_p == 0.5 and config.train.glass_returns.rim_height_m == (0.004, 0.015)
    with pytest.raises(ConfigError, match="train.glass_returns.rim_pp"):
        config_from_dict({"base": "tiny", "train": {"glass_returns": {"rim_pp": 0.5}}})
