"""Metrics against hand-computed values, threshold edges, empty masks, NaN GT, protocols."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from aispo.metrics import PROTOCOLS, depth_metrics, frame_metrics, get_protocol, mean_over_images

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
