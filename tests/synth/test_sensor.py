"""The stereo stage on images with a known disparity (real OpenCV SGBM, no renderer)."""

from __future__ import annotations

import numpy as np

from aispo.synth import scene, sensor


def _rig(width=64, height=48, depth=0.8):
    fx = width / 2 / np.tan(np.radians(68) / 2)
    cam = scene.Camera(scene.look_at(np.array([0, 0, depth]), np.array([0, 0.001, 0])),
                       np.array([[fx, 0, width / 2], [0, fx, height / 2], [0, 0, 1]]), (height, width))
    return cam, sensor.ir_rig(cam, sensor.StereoConfig())


def test_rig_geometry():
    cam, rig = _rig()
    config = sensor.StereoConfig()
    assert rig.size == (96, 128 + rig.pad)
    assert np.allclose(rig.right_pose[:3, 3] - rig.left_pose[:3, 3], cam.pose[:3, 0] * 0.05)
    assert np.allclose(rig.projector_pose[:3, 3], cam.pose[:3, 3] + cam.pose[:3, 0] * 0.025)
    lo, count = rig.min_disparity, rig.num_disparities
    fx = rig.K[0, 0]
    assert lo <= fx * 0.05 / config.max_depth_m and lo + count >= fx * 0.05 / config.min_depth_m
    assert count % 16 == 0
    # the band SGBM cannot match, widened to a multiple of PAD_STEP so that few IR film sizes occur
    band = lo + count + config.block_size
    assert rig.pad % sensor.PAD_STEP == 0 and band <= rig.pad < band + sensor.PAD_STEP


def test_fronto_parallel_plane_gives_its_depth():
    """A dot image and its copy shifted by the disparity of a plane at 0.8 m: the matcher recovers 0.8 m."""
    cam, rig = _rig()
    config = sensor.StereoConfig()
    rng = np.random.default_rng(0)
    h, w = rig.size
    pattern = sensor.projector_pattern(0, 2 * w, int(0.15 * w * w))
    left = (pattern[:h, :w] * 200 + 20).astype(np.float32)
    disparity = rig.K[0, 0] * 0.05 / 0.8
    xs = np.arange(w, dtype=np.float32) + disparity  # right(x) = left(x + d)
    right = np.stack([np.interp(xs, np.arange(w), row) for row in left])
    left8 = np.clip(left + rng.normal(scale=1, size=left.shape), 0, 255).astype(np.uint8)
    right8 = np.clip(right + rng.normal(scale=1, size=right.shape), 0, 255).astype(np.uint8)
    depth = sensor.stereo_depth(left8, right8, rig, config, cam.size)
    valid = depth > 0
    assert depth.shape == cam.size and depth.dtype == np.float32
    assert valid[:, 4:-4].mean() > 0.9
    assert abs(np.median(depth[valid]) - 0.8) < 0.004


def test_block_median_ignores_missing_pixels():
    depth = np.array([[1, 0, 2, 2], [3, 0, 2, 0]], np.float32)
    out = sensor.block_median(depth, 2, 2, (1, 2))
    assert out.dtype == np.float32
    assert np.allclose(out, [[2.0, 2.0]])
    assert sensor.block_median(depth, 2, 4, (1, 2)).tolist() == [[0.0, 0.0]]


def test_exposure_is_shared_and_8_bit():
    rng = np.random.default_rng(0)
    left = rng.uniform(0, 1, (20, 30)).astype(np.float32)
    a, b = sensor.expose(left, left * 0.5, rng, gain=1.0, read_noise=0.0, config=sensor.StereoConfig())
    assert a.dtype == b.dtype == np.uint8
    assert 200 < np.percentile(a, 99.5) < 256
    assert abs(b.mean() / a.mean() - 0.5) < 0.05  # one exposure for both images


def test_exposure_is_metered_on_what_is_not_a_lamp():
    """A lamp seen directly on 5 % of the image, 100 times brighter than the projector's dots: metered with it,
    the dots fall to a few DN (no match anywhere, a frame without depth); metered without it, the dots sit near
    the top of the range and the lamp saturates, as on a real sensor."""
    rng = np.random.default_rng(0)
    left = (rng.uniform(0, 1, (40, 50)) < 0.3).astype(np.float32)  # dots of 1, dark between
    lamps = np.zeros(left.shape, bool)
    lamps[:10, :10] = True
    left[lamps] = 100.0
    config = sensor.StereoConfig()
    blind, _ = sensor.expose(left, left, np.random.default_rng(1), 1.0, 0.0, config)
    metered, _ = sensor.expose(left, left, np.random.default_rng(1), 1.0, 0.0, config, lamps)
    dots = (left == 1.0) & ~lamps
    assert blind[dots].mean() < 5
    assert 200 < metered[dots].mean() < 256 and (metered[lamps] == 255).all()
    everything = np.ones(left.shape, bool)  # nothing left to meter on: the whole image as before
    np.testing.assert_array_equal(sensor.expose(left, left, np.random.default_rng(1), 1.0, 0.0, config,
                                                everything)[0], blind)


def test_edge_holes_follow_depth_steps_only():
    """`discontinuity` marks a band `radius` wide along a disparity step larger than `jump`, nothing on the planes
    either side, nothing at a step below `jump`."""
    disparity = np.full((20, 40), 10.0, np.float32)
    disparity[:, 20:] = 11.5  # a 1.5-pixel step between columns 19 and 20
    valid = np.ones_like(disparity, bool)
    band = sensor.discontinuity(disparity, valid, jump=1.0, radius=8)
    columns = np.flatnonzero(band.any(axis=0))
    assert band.all(axis=0)[columns].all()  # whole columns: the step runs top to bottom
    assert columns.min() >= 19 - 4 and columns.max() <= 20 + 4 and len(columns) >= 8
    assert not sensor.discontinuity(disparity, valid, jump=2.0, radius=8).any()  # the step is below that jump
    assert not sensor.discontinuity(np.full_like(disparity, 10.0), valid, jump=1.0, radius=8).any()


def test_stereo_depth_drops_a_band_at_a_depth_edge():
    """A box edge (0.6 m against a 0.8 m wall behind: a 2-pixel step in IR disparity) matched by real SGBM: with
    edge holes on, the pixels next to the edge go missing and the planes keep their depth."""
    cam, rig = _rig()
    h, w = rig.size
    pattern = sensor.projector_pattern(0, 2 * w, int(0.15 * w * w))
    left = (pattern[:h, :w] * 200 + 20).astype(np.float32)
    edge = rig.pad + (w - rig.pad) // 2  # in IR columns of the padded image
    far, near = rig.K[0, 0] * 0.05 / 0.8, rig.K[0, 0] * 0.05 / 0.6
    # right(u) = left(u + d): the box (columns >= edge on the left image) hides the wall from u = edge - near on
    columns = np.arange(w, dtype=np.float32)
    xs = columns + np.where(columns < edge - near, far, near)
    right = np.stack([np.interp(xs, columns, row) for row in left])
    left8, right8 = (np.clip(image, 0, 255).astype(np.uint8) for image in (left, right))
    plain = sensor.stereo_depth(left8, right8, rig, sensor.StereoConfig(), cam.size)
    holed = sensor.stereo_depth(left8, right8, rig, sensor.StereoConfig(edge_px=8, edge_jump=1.0), cam.size)
    column = (edge - rig.pad) // sensor.StereoConfig().ir_scale  # the edge in output columns
    at_edge, away = slice(column - 2, column + 2), np.r_[4:column - 6, column + 6:cam.size[1] - 4]
    assert (plain[:, at_edge] > 0).mean() > 0.9
    assert (holed[:, at_edge] > 0).mean() < 0.5  # measured 0.33: the step is found on most rows
    assert (holed[:, away] > 0).mean() > 0.85 and (holed[:, away] > 0).mean() >= (plain[:, away] > 0).mean() - 0.02
