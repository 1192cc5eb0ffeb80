"""Metrics against hand-computed values, threshold edges, empty masks, NaN GT, protocols."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from aispo.metrics import (
    PROTOCOLS,
    depth_metrics,
    frame_metrics,
    get_protocol,
    mean_over_images,
    silhouette_errors,
)

RANGE = {"min_depth": 0.1, "max_depth": 10.0}


def test_hand_computed_values():
    gt = np.array([[1.0, 2.0], [4.0, 1.0]])
    pred = np.array([[1.1, 2.0], [3.0, 1.0]])
    m = depth_metrics(pred, gt, **RANGE)
    assert m["mae"] == pytest.approx((0.1 + 0 + 1.0 + 0) / 4)
    assert m["rmse"] == pytest.approx(math.sqrt((0.01 + 1.0) / 4))
    assert m["rel"] == pytest.approx((0.1 + 0.25) / 4)
    # ratios: 1.1, 1, 4/3, 1
    assert m["delta_105"] == pytest.approx(50.0)
    assert m["delta_110"] == pytest.approx(50.0)  # 1.1 is not < 1.10 (to rounding: 1.1/1.0 == 1.1)
    assert m["delta_125"] == pytest.approx(75.0)


def test_threshold_is_strict_at_the_edge():
    gt = np.array([[1.0, 1.0]])
    at_edge = depth_metrics(np.array([[1.25, 0.8]]), gt, **RANGE)  # ratios 1.25 and 1.25
    assert at_edge["delta_125"] == 0.0
    inside = depth_metrics(np.array([[1.2499, 0.8001]]), gt, **RANGE)
    assert inside["delta_125"] == 100.0


def test_nan_and_out_of_range_gt_are_ignored():
    gt = np.array([[1.0, np.nan, 0.0, 20.0]])
    pred = np.array([[1.0, 5.0, 5.0, 5.0]])
    m = depth_metrics(pred, gt, **RANGE)
    assert m["mae"] == 0.0 and m["delta_105"] == 100.0


def test_mask_selects_pixels_and_empty_mask_gives_none():
    gt = np.ones((2, 2))
    pred = np.array([[1.0, 2.0], [1.0, 1.0]])
    mask = np.array([[False, True], [False, False]])
    assert depth_metrics(pred, gt, mask, **RANGE)["mae"] == 1.0
    assert depth_metrics(pred, gt, np.zeros((2, 2), bool), **RANGE) is None


def test_mean_over_images_skips_nones():
    a = {"rmse": 1.0, "mae": 1.0, "rel": 1.0, "delta_105": 0.0, "delta_110": 0.0, "delta_125": 0.0}
    b = {"rmse": 3.0, "mae": 3.0, "rel": 3.0, "delta_105": 100.0, "delta_110": 100.0, "delta_125": 100.0}
    mean = mean_over_images([a, None, b])
    assert mean["rmse"] == 2.0 and mean["delta_125"] == 50.0
    assert mean_over_images([None, None]) is None


def test_zero_prediction_counts_as_wrong_not_as_nan():
    m = depth_metrics(np.zeros((1, 2)), np.ones((1, 2)), **RANGE)
    assert m["delta_125"] == 0.0 and m["mae"] == 1.0


def test_torch_inputs_and_shape_errors():
    m = depth_metrics(torch.ones(1, 1, 3, 3), torch.ones(3, 3), **RANGE)
    assert m["rmse"] == 0.0
    with pytest.raises(ValueError, match="pred shape"):
        depth_metrics(np.ones((3, 3)), np.ones((3, 4)), **RANGE)
    with pytest.raises(ValueError, match="pred: contains 1 NaN"):
        depth_metrics(np.array([[np.nan, 1.0]]), np.ones((1, 2)), **RANGE)


def test_transcg_protocol_clips_range_and_resizes():
    proto = get_protocol("transcg")
    assert (proto.min_depth, proto.max_depth, proto.eval_size) == (0.3, 1.5, (320, 240))
    gt = np.full((480, 640), 1.0, np.float32)
    gt[:, :320] = 2.0  # outside 1.5 m: ignored by TransCG
    pred = np.full_like(gt, 1.1)
    mask = np.zeros_like(gt, bool)
    mask[100:200, 400:500] = True
    out = frame_metrics(pred, gt, mask, "transcg")
    assert out["all"]["mae"] == pytest.approx(0.1, abs=1e-6)
    assert out["object"]["mae"] == pytest.approx(0.1, abs=1e-6)


def test_presets_exist_and_unknown_is_an_error():
    assert {"transcg", "cleargrasp", "dreds"} <= set(PROTOCOLS)
    assert get_protocol("cleargrasp").eval_size == (256, 144)
    with pytest.raises(ValueError, match="unknown metric protocol 'kitti'"):
        get_protocol("kitti")


def _square_on_table(side: int = 10, size: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """A `side`-pixel square object at 0.5 m on a background at 0.8 m, centred in a size x size image."""
    gt = np.full((size, size), 0.8, np.float32)
    mask = np.zeros((size, size), bool)
    lo = (size - side) // 2
    mask[lo:lo + side, lo:lo + side] = True
    gt[mask] = 0.5
    return gt, mask


def _grown(mask: np.ndarray, px: int) -> np.ndarray:
    """The square mask grown (px > 0) or shrunk (px < 0) by |px| pixels on each side."""
    ys, xs = np.nonzero(mask)
    out = np.zeros_like(mask)
    out[ys.min() - px:ys.max() + 1 + px, xs.min() - px:xs.max() + 1 + px] = True
    return out


def test_silhouette_errors_are_zero_for_the_truth_and_none_without_a_band():
    gt, mask = _square_on_table()
    assert silhouette_errors(gt, gt, mask) == {"bleed": 0.0, "erosion": 0.0}
    assert silhouette_errors(gt, gt, np.zeros_like(mask)) is None
    assert silhouette_errors(gt, gt, np.ones_like(mask)) is None  # the image edge is no outline: no outer band


def test_silhouette_bleed_and_erosion_by_hand():
    gt, mask = _square_on_table(side=10)
    wider = np.where(_grown(mask, 2), 0.5, 0.8)  # the object spills 2 px onto the table
    # outer band 3 px: (16² - 10²) pixels, of which (14² - 10²) are pulled 0.3 m nearer
    assert silhouette_errors(wider, gt, mask, width=3) == pytest.approx({"bleed": 100 * 96 / 156, "erosion": 0.0})
    narrower = np.where(_grown(mask, -2), 0.5, 0.8)  # its outer 2 px fall to the table
    # inner band 3 px: (10² - 4²) pixels, of which (10² - 6²) are pushed 0.3 m away
    assert silhouette_errors(narrower, gt, mask, width=3) == pytest.approx({"bleed": 0.0, "erosion": 100 * 64 / 84})
    missing = np.where(mask, 0.0, gt)  # a hole where the object is: its rim is lost, nothing spills
    assert silhouette_errors(missing, gt, mask) == {"bleed": 0.0, "erosion": 100.0}


def test_silhouette_errors_tolerance_and_bad_inputs():
    gt, mask = _square_on_table()
    assert silhouette_errors(gt + 0.005, gt, mask, tolerance_m=0.01) == {"bleed": 0.0, "erosion": 0.0}
    assert silhouette_errors(gt + 0.02, gt, mask, tolerance_m=0.01) == {"bleed": 0.0, "erosion": 100.0}
    with pytest.raises(ValueError, match="one \\(H, W\\) shape"):
        silhouette_errors(gt[:-1], gt, mask)
    with pytest.raises(ValueError, match="width"):
        silhouette_errors(gt, gt, mask, width=0)
    with pytest.raises(ValueError, match="NaN"):
        silhouette_errors(np.where(mask, np.nan, gt), gt, mask)
