"""Resize, crop, flip keep every pixel's back-projected 3D point consistent with K; jitter and clipping."""

from __future__ import annotations

import numpy as np
import pytest

from aispo.data.intrinsics import intrinsics_matrix
from aispo.data.record import Frame
from aispo.data.transforms import FrameTransform, clip_depth, crop, hflip, jitter_colour, resize


def backproject(frame: Frame) -> np.ndarray:
    """(H, W, 3) camera-frame points of every pixel."""
    h, w = frame.size
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    z = frame.gt_depth.astype(np.float64)
    K = frame.K
    return np.dstack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z])


def tilted_plane_frame(h: int = 90, w: int = 120, slope: float = 0.3) -> Frame:
    """A plane Z = 1 + slope * X seen through K, with an object mask and instances on part of it."""
    K = intrinsics_matrix(100.0, 105.0, 61.3, 43.7)
    _, u = np.mgrid[0:h, 0:w].astype(np.float64)
    x_over_z = (u - K[0, 2]) / K[0, 0]
    z = (1.0 / (1.0 - slope * x_over_z)).astype(np.float32)
    instances = np.zeros((h, w), np.int32)
    instances[20:50, 30:70] = 4
    rgb = np.random.default_rng(0).integers(0, 256, (h, w, 3), dtype=np.uint8)
    return Frame(rgb=rgb, raw_depth=z.copy(), gt_depth=z, mask=instances > 0, K=K, instances=instances,
                 material={4: "transparent"})


def test_resize_by_three_maps_pixel_centres_exactly():
    frame = tilted_plane_frame()
    small = resize(frame, (30, 40))
    assert small.rgb.shape == (30, 40, 3) and small.mask.dtype == bool and small.instances.dtype == np.int32
    # each output pixel samples source pixel 3j + 1, whose centre is the output pixel's centre
    np.testing.assert_allclose(backproject(small), backproject(frame)[1::3, 1::3], atol=1e-9)
    np.testing.assert_array_equal(small.instances, frame.instances[1::3, 1::3])
    block = frame.rgb.copy()
    block[:] = 0
    block[3:6, 6:9] = 255
    area = resize(Frame(rgb=block, raw_depth=frame.raw_depth, gt_depth=None, mask=frame.mask, K=frame.K), (30, 40))
    assert area.rgb[1, 2].min() == 255 and area.rgb.sum() == 255 * 3  # area filtering, no blur beyond the block


def test_crop_and_flip_keep_points():
    frame = tilted_plane_frame()
    cut = crop(frame, 10, 25, 40, 50)
    np.testing.assert_allclose(backproject(cut), backproject(frame)[10:50, 25:75], atol=1e-12)
    flipped = hflip(frame)
    mirrored = backproject(frame)[:, ::-1] * np.array([-1.0, 1.0, 1.0])  # a flipped image is a mirrored world
    np.testing.assert_allclose(backproject(flipped), mirrored, atol=1e-12)
    assert flipped.extra["hflip"] and not hflip(flipped).extra["hflip"]
    np.testing.assert_array_equal(hflip(flipped).rgb, frame.rgb)
    with pytest.raises(ValueError, match="does not fit"):
        crop(frame, 80, 0, 20, 10)


@pytest.mark.parametrize("seed", range(6))
def test_training_transform_points_stay_on_the_plane(seed):
    """Crop + resize + flip at arbitrary scales: every pixel's 3D point (with the new K) stays on the plane
    (mirrored when flipped), up to the half-pixel of nearest sampling."""
    slope = 0.3
    frame = tilted_plane_frame(slope=slope)
    out = FrameTransform(size=(64, 64), train=True, crop_min=0.5, flip_p=0.5)(frame, np.random.default_rng(seed))
    assert out.rgb.shape == (64, 64, 3) and out.gt_depth.shape == (64, 64)
    p = backproject(out)
    x = -p[..., 0] if out.extra.get("hflip") else p[..., 0]
    residual = np.abs(p[..., 2] - (1.0 + slope * x))
    half_source_pixel = 0.5 / frame.K[0, 0] * p[..., 2] * slope * 1.5
    assert (residual <= half_source_pixel + 1e-6).all(), residual.max()


def test_eval_transform_is_deterministic_and_train_needs_rng():
    frame = tilted_plane_frame()
    evaluate = FrameTransform(size=(45, 60), train=False, depth_range=(0.3, 1.05))
    a, b = evaluate(frame), evaluate(frame, np.random.default_rng(5))
    np.testing.assert_array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(a.gt_depth, b.gt_depth)
    assert a.gt_depth.max() <= 1.05 and (a.gt_depth == 0).any()
    with pytest.raises(ValueError, match="needs a numpy Generator"):
        FrameTransform(train=True)(frame)


def test_clip_and_jitter():
    frame = tilted_plane_frame()
    clipped = clip_depth(frame, 0.9, 1.1)
    inside = (frame.gt_depth >= 0.9) & (frame.gt_depth <= 1.1)
    np.testing.assert_array_equal(clipped.gt_depth > 0, inside)
    np.testing.assert_array_equal(clipped.gt_depth[inside], frame.gt_depth[inside])
    with pytest.raises(ValueError, match="depth range"):
        clip_depth(frame, 1.0, 0.5)
    j1 = jitter_colour(frame, np.random.default_rng(3), brightness=0.5, hue=0.05)
    j2 = jitter_colour(frame, np.random.default_rng(3), brightness=0.5, hue=0.05)
    np.testing.assert_array_equal(j1.rgb, j2.rgb)
    assert j1.rgb.dtype == np.uint8 and not np.array_equal(j1.rgb, frame.rgb)
    np.testing.assert_array_equal(j1.gt_depth, frame.gt_depth)
    dark = jitter_colour(frame, np.random.default_rng(0), brightness=0.0, contrast=0.0, saturation=0.0, hue=0.0)
    np.testing.assert_array_equal(dark.rgb, frame.rgb)  # zero strengths change nothing


def test_depth_dropout_drops_the_raw_depth_whole_and_only_in_training():
    frame = tilted_plane_frame()
    dropping = FrameTransform(size=(45, 60), train=True, crop_min=1.0, flip_p=0.0, depth_dropout=0.5)
    outs = [dropping(frame, np.random.default_rng(seed)) for seed in range(40)]
    dropped = [not (out.raw_depth > 0).any() for out in outs]
    assert 8 <= sum(dropped) <= 32  # about half of 40 draws
    kept = next(out for out, gone in zip(outs, dropped) if not gone)
    assert (kept.raw_depth > 0).all()  # a frame it keeps keeps every measured pixel
    for out in outs:  # the labels stay
        np.testing.assert_array_equal(out.mask, resize(frame, (45, 60)).mask)
        assert (out.gt_depth > 0).all()
    evaluating = FrameTransform(size=(45, 60), train=False, depth_dropout=0.99)
    assert (evaluating(frame).raw_depth > 0).all()
