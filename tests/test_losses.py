"""Losses: the affine-invariant target, the alignment, invariance, the stage-2 loss and the confidence loss by hand."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from aispo.losses import (
    affine_invariant_target,
    align_scale_shift,
    align_scale_shift_per_instance,
    completion_loss,
    confidence_loss,
    confidence_targets,
    error_gradient_l1,
    shape_prior_loss,
    silhouette_band,
    sobel_magnitude,
)


def _scene(seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    gt = 0.8 + 0.05 * torch.rand(2, 1, 32, 32, generator=g)
    inst = torch.zeros(2, 1, 32, 32, dtype=torch.long)
    inst[:, :, 4:14, 4:14] = 1
    inst[:, :, 18:30, 16:28] = 2
    gt[:, :, 18:30, 16:28] -= 0.1 + 0.02 * torch.arange(12.0).view(1, 1, 1, 12)  # a sloped object
    return gt, inst


def test_target_is_zero_median_unit_mad_per_instance():
    gt, inst = _scene()
    target, valid = affine_invariant_target(gt, inst)
    assert valid.all()
    assert (target[inst == 0] == 0).all()
    for k in (1, 2):
        values = target[0][inst[0] == k]
        assert values.median().abs() < 1e-6
        assert (values - values.median()).abs().mean() == pytest.approx(1.0, abs=1e-5)


def test_missing_gt_inside_an_object_has_no_target():
    gt, inst = _scene()
    gt[0, 0, 5, 5] = 0.0
    gt[0, 0, 6, 6] = float("nan")
    _, valid = affine_invariant_target(gt, inst)
    assert not valid[0, 0, 5, 5] and not valid[0, 0, 6, 6] and valid[0, 0, 7, 7]


def test_alignment_recovers_scale_and_shift():
    target = torch.randn(1, 1, 8, 8)
    pred = (target - 0.3) / 2.5
    mask = torch.ones_like(target, dtype=torch.bool)
    assert torch.allclose(align_scale_shift(pred, target, mask), target, atol=1e-5)


def test_alignment_with_an_empty_mask_is_identity():
    pred = torch.randn(1, 1, 8, 8)
    out = align_scale_shift(pred, torch.randn(1, 1, 8, 8), torch.zeros(1, 1, 8, 8, dtype=torch.bool))
    assert torch.equal(out, pred)


def test_stage1_loss_is_invariant_to_scaling_and_shifting_an_instance():
    gt, inst = _scene()
    pred = torch.randn(2, 1, 32, 32, generator=torch.Generator().manual_seed(1))
    base = shape_prior_loss(pred, gt, inst)
    moved = gt.clone()
    moved[inst == 2] = moved[inst == 2] * 1.7 + 0.25
    moved[inst == 1] = moved[inst == 1] * 0.6 - 0.1
    again = shape_prior_loss(pred, moved, inst)
    for key in ("loss", "full", "masked", "sobel"):
        assert again[key].item() == pytest.approx(base[key].item(), abs=1e-5), key


def test_stage1_loss_weights_are_the_papers():
    gt, inst = _scene()
    pred = torch.randn(2, 1, 32, 32)
    out = shape_prior_loss(pred, gt, inst)
    assert out["loss"] == pytest.approx((1.0 * out["full"] + 0.8 * out["masked"] + 0.5 * out["sobel"]).item())


def test_stage1_loss_is_zero_for_a_perfect_prediction_and_has_gradients():
    gt, inst = _scene()
    target, _ = affine_invariant_target(gt, inst)
    # any scale and shift on the objects; the background (target 0) is not aligned
    pred = torch.where(inst > 0, 3.0 * target + 1.0, target).requires_grad_(True)
    out = shape_prior_loss(pred, gt, inst)
    assert out["full"].item() < 1e-4 and out["masked"].item() < 1e-4
    noisy = (pred.detach() + 0.1 * torch.randn_like(pred)).requires_grad_(True)
    shape_prior_loss(noisy, gt, inst)["loss"].backward()
    assert torch.isfinite(noisy.grad).all() and noisy.grad.abs().sum() > 0


def test_sobel_magnitude_of_a_ramp():
    ramp = torch.arange(8.0).view(1, 1, 1, 8).expand(1, 1, 8, 8)
    mag = sobel_magnitude(ramp, eps=0.0)
    assert torch.allclose(mag[..., 1:-1, 1:-1], torch.full((1, 1, 6, 6), 8.0))  # 1 per pixel x Sobel gain 8


def test_completion_loss_by_hand():
    pred = torch.tensor([[[[1.0, 1.0], [1.0, 1.0]]]])
    gt = torch.tensor([[[[1.5, 0.0], [0.5, float("nan")]]]])
    mask = torch.tensor([[[[1.0, 1.0], [0.0, 0.0]]]])
    out = completion_loss(pred, gt, mask)
    assert out["full"].item() == pytest.approx(0.5)  # two valid pixels, both 0.5 off
    assert out["masked"].item() == pytest.approx(0.5)  # the only masked pixel with valid GT
    assert out["loss"].item() == pytest.approx(0.5 + 0.8 * 0.5)


def test_silhouette_band_is_the_ring_either_side_of_the_outline():
    mask = torch.zeros(1, 1, 12, 12)
    mask[..., 4:8, 4:8] = 1  # a 4x4 square
    band = silhouette_band(mask, radius=1)[0, 0]
    expected = torch.zeros(12, 12, dtype=torch.bool)
    expected[3:9, 3:9] = True  # dilated by 1
    expected[5:7, 5:7] = False  # minus eroded by 1
    assert torch.equal(band, expected)
    # A mask that runs off the image edge is not outlined along the edge.
    edge = torch.zeros(1, 1, 6, 6)
    edge[..., :, :3] = 1
    assert torch.equal(silhouette_band(edge, radius=1)[0, 0].any(dim=0),
                       torch.tensor([False, False, True, True, False, False]))
    assert not silhouette_band(torch.ones(1, 1, 6, 6)).any()
    assert not silhouette_band(torch.zeros(1, 1, 6, 6)).any()
    assert torch.equal(silhouette_band(mask.bool(), radius=1)[0, 0], expected)  # bool masks as well
    with pytest.raises(ValueError, match="radius"):
        silhouette_band(mask, radius=0)
    with pytest.raises(ValueError, match="mask"):
        silhouette_band(torch.zeros(12, 12))  # no batch and channel axes
    with pytest.raises(ValueError, match="mask"):
        silhouette_band(mask * 0.5)  # a soft mask


def test_silhouette_term_penalises_a_smoothed_step_and_only_when_weighted():
    gt = torch.full((1, 1, 16, 16), 1.0)
    gt[..., 6:10, 6:10] = 0.8  # an object 20 cm in front of the table
    mask = (gt < 0.9).float()
    sharp, smooth = gt.clone(), torch.nn.functional.avg_pool2d(gt, 3, stride=1, padding=1, count_include_pad=False)
    plain = completion_loss(smooth, gt, mask)
    assert "silhouette" not in plain
    weighted = completion_loss(smooth, gt, mask, beta_silhouette=2.0, silhouette_radius=1)
    assert weighted["silhouette"].item() > 0.05  # the smoothed step is off by ~7-9 cm across the outline
    assert weighted["loss"].item() == pytest.approx(plain["loss"].item() + 2.0 * weighted["silhouette"].item())
    assert completion_loss(sharp, gt, mask, beta_silhouette=2.0)["loss"].item() == 0.0
    # Its gradient reaches only the band's pixels.
    pred = smooth.clone().requires_grad_(True)
    completion_loss(pred, gt, mask, beta_full=0.0, beta_masked=0.0, beta_silhouette=1.0,
                    silhouette_radius=1)["loss"].backward()
    assert torch.equal(pred.grad[0, 0] != 0, silhouette_band(mask, 1)[0, 0])


def test_error_gradient_ignores_an_offset_and_charges_a_tilt_by_hand():
    gt = torch.full((1, 1, 8, 8), 1.0)
    region = torch.zeros(1, 1, 8, 8, dtype=torch.bool)
    region[..., 0:4, 0:4] = True
    assert error_gradient_l1(gt + 0.05, gt, region).item() == pytest.approx(0.0, abs=1e-7)
    # Error rising 1 cm a row: scale 1 has 12 vertical pairs of 1 cm and 12 horizontal pairs of 0 -> 0.5 cm;
    # scale 2 (rows 0 and 2, columns 0 and 2) 2 vertical pairs of 2 cm, 2 horizontal of 0 -> 1 cm;
    # scales 4 and 8 keep one pixel of the region: no pair, 0. Mean over four scales: 0.375 cm.
    tilted = gt + 0.01 * torch.arange(8.0).view(1, 1, 8, 1)
    assert error_gradient_l1(tilted, gt, region).item() == pytest.approx(0.00375, rel=1e-5)
    assert error_gradient_l1(tilted, gt, region, scales=1).item() == pytest.approx(0.005, rel=1e-5)
    # No two neighbouring region pixels at all: nothing to compare, 0 (not NaN).
    lone = torch.zeros_like(region)
    lone[..., 3, 3] = True
    assert error_gradient_l1(tilted, gt, lone).item() == 0.0


def test_gradient_term_weighs_in_only_when_weighted_and_reaches_only_the_objects():
    gt = torch.full((2, 1, 16, 16), 1.0)
    gt[..., 4:12, 4:10] = 0.7 + 0.01 * torch.arange(8.0).view(8, 1)  # a standing object, nearer at the top
    mask = (gt < 0.9).float()
    upright = torch.where(mask > 0, torch.full_like(gt, 0.735), gt)  # the object's mean depth, no tilt
    plain = completion_loss(upright, gt, mask)
    assert "gradient" not in plain
    weighted = completion_loss(upright, gt, mask, beta_gradient=3.0)
    assert weighted["gradient"].item() > 0.005
    assert weighted["loss"].item() == pytest.approx(plain["loss"].item() + 3.0 * weighted["gradient"].item())
    assert completion_loss(gt + 0.02, gt, mask, beta_gradient=3.0)["gradient"].item() == pytest.approx(0, abs=1e-6)
    pred = upright.clone().requires_grad_(True)
    completion_loss(pred, gt, mask, beta_full=0.0, beta_masked=0.0, beta_gradient=1.0)["loss"].backward()
    assert (pred.grad[mask == 0] == 0).all() and (pred.grad[mask > 0] != 0).any()
    with pytest.raises(ValueError, match="scales"):
        error_gradient_l1(gt, gt, mask > 0, scales=0)
    with pytest.raises(ValueError, match="region"):
        error_gradient_l1(gt, gt, (mask > 0)[..., :8])


def test_loss_shape_errors_name_the_argument():
    with pytest.raises(ValueError, match="pred"):
        completion_loss(torch.zeros(1, 2, 4, 4), torch.zeros(1, 1, 4, 4), torch.zeros(1, 1, 4, 4))
    with pytest.raises(ValueError, match="instances"):
        affine_invariant_target(torch.zeros(1, 1, 4, 4), torch.zeros(1, 1, 4, 5))


def test_losses_are_per_image_means_averaged_over_the_batch():
    # image 0: 1 valid pixel off by 1.0; image 1: 3 valid pixels exact -> (1.0 + 0.0) / 2, not 1/4
    pred = torch.ones(2, 1, 2, 2)
    gt = torch.ones(2, 1, 2, 2)
    gt[0] = torch.tensor([[2.0, 0.0], [0.0, 0.0]])
    gt[1, 0, 0, 0] = 0.0
    mask = torch.zeros(2, 1, 2, 2)
    assert completion_loss(pred, gt, mask)["full"].item() == pytest.approx(0.5)


def test_per_instance_alignment_recovers_each_instances_own_scale_and_shift():
    _, inst = _scene()
    target = torch.randn(2, 1, 32, 32, generator=torch.Generator().manual_seed(2))
    pred = target.clone()
    pred[inst == 1] = (target[inst == 1] - 0.3) / 2.5
    pred[inst == 2] = 4.0 * target[inst == 2] + 1.0
    valid = torch.ones_like(inst, dtype=torch.bool)
    aligned = align_scale_shift_per_instance(pred, target, inst, valid)
    assert torch.allclose(aligned[inst > 0], target[inst > 0], atol=1e-4)
    assert torch.equal(aligned[inst == 0], pred[inst == 0])  # the background is left as predicted
    # one (s, t) for the whole image cannot fit both instances
    assert not torch.allclose(align_scale_shift(pred, target, inst > 0)[inst > 0], target[inst > 0], atol=1e-2)


def test_stage1_loss_ignores_a_different_scale_and_shift_per_instance_in_the_prediction():
    gt, inst = _scene()
    target, _ = affine_invariant_target(gt, inst)
    pred = target.clone()
    pred[inst == 1] = 0.2 * pred[inst == 1] + 3.0
    pred[inst == 2] = -1.5 * pred[inst == 2] - 2.0  # even a flipped sign is an affine map
    out = shape_prior_loss(pred, gt, inst)
    assert out["full"].item() < 1e-4 and out["masked"].item() < 1e-4


def test_per_instance_alignment_under_bf16_is_computed_in_float32():
    gt, inst = _scene()
    target, valid = affine_invariant_target(gt, inst)
    pred = (2.0 * target + 0.5).bfloat16()
    aligned = align_scale_shift_per_instance(pred, target, inst, valid)
    assert aligned.dtype == torch.float32
    assert torch.allclose(aligned[inst > 0], target[inst > 0], atol=0.05)


def test_confidence_targets_follow_the_delta_105_rule():
    gt = torch.tensor([1.0, 1.0, 1.0, 0.0]).view(1, 1, 1, 4)
    pred = torch.tensor([1.04, 0.96, 1.06, 1.0]).view(1, 1, 1, 4)
    right, valid = confidence_targets(pred, gt)
    assert right.flatten().tolist() == [1.0, 1.0, 0.0, 0.0] and valid.flatten().tolist() == [True] * 3 + [False]


def test_confidence_loss_is_low_when_the_logits_say_where_the_depth_is_right():
    g = torch.Generator().manual_seed(0)
    gt = 0.5 + torch.rand(2, 1, 16, 16, generator=g)
    pred = gt * torch.where(torch.rand(2, 1, 16, 16, generator=g) > 0.5, 1.0, 1.2)
    mask = torch.zeros(2, 1, 16, 16)
    mask[..., 4:12, 4:12] = 1
    right, _ = confidence_targets(pred, gt)
    knowing = confidence_loss((right * 2 - 1) * 8, pred, gt, mask)
    unsure = confidence_loss(torch.zeros_like(gt), pred, gt, mask)
    wrong = confidence_loss((1 - right * 2) * 8, pred, gt, mask)
    assert knowing < 0.01 and abs(float(unsure) - 1.8 * np.log(2)) < 1e-4 and wrong > 10
    logits = torch.zeros_like(gt, requires_grad=True)
    confidence_loss(logits, pred, gt, mask).backward()
    assert torch.isfinite(logits.grad).all() and logits.grad.abs().sum() > 0
