"""The mask predictor: shapes, gradients, targets from materials, the loss, IoU / boundary F, and the predictor
on numpy frames inside a completion."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from aispo.checkpoint import save_model
from aispo.config import load_config
from aispo.infer import DepthCompleter
from aispo.metrics import boundary_f_score, mask_iou
from aispo.registry import create_model
from aispo.segment import MaskPrediction, MaskPredictor, widen_where_seen_through
from aispo.segmenter import MaterialSegmenter, material_targets, segmentation_loss


def _frame(h=48, w=64, seed=0):
    g = torch.Generator().manual_seed(seed)
    raw = 0.5 + 0.3 * torch.rand(1, 1, h, w, generator=g)
    raw[..., 10:20, 10:30] = 0
    return torch.rand(1, 3, h, w, generator=g), raw


def test_logits_per_class_at_the_input_size_and_every_parameter_learns():
    model = create_model("segmenter").train()
    rgb, raw = _frame(64, 96)
    logits = model(rgb, raw)
    assert isinstance(model, MaterialSegmenter) and logits.shape == (1, 2, 64, 96) and logits.dtype == torch.float32
    logits.mean().backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in model.parameters())


def test_input_errors_name_the_argument():
    model = create_model("segmenter").eval()
    rgb, raw = _frame()
    with pytest.raises(ValueError, match="rgb: height and width must be multiples of 16"):
        model(rgb[..., :40], raw[..., :40])
    with pytest.raises(ValueError, match="raw_depth: .*millimetres"):
        model(rgb, raw * 1000)


def test_targets_come_from_the_instance_materials_or_from_the_mask():
    instances = torch.tensor([[[[0, 1, 2, 3]]]])
    codes = torch.zeros(1, 64, dtype=torch.int64)
    codes[0, 1], codes[0, 2], codes[0, 3] = 2, 1, 3  # transparent, diffuse, specular
    mask = torch.tensor([[[[0, 1, 0, 1]]]], dtype=torch.float32)
    targets = material_targets(instances, codes, mask)
    assert targets[0, 0, 0].tolist() == [0, 1, 0, 0] and targets[0, 1, 0].tolist() == [0, 0, 0, 1]
    unlabelled = material_targets(instances, torch.zeros_like(codes), mask)  # a format with a mask only
    assert unlabelled[0, 0, 0].tolist() == [0, 1, 0, 1] and unlabelled[0, 1].sum() == 0


def test_the_loss_is_low_for_right_logits_and_high_for_wrong_ones():
    target = torch.zeros(1, 2, 8, 8)
    target[:, 0, 2:5, 2:5] = 1
    right = segmentation_loss((target * 2 - 1) * 8, target)["loss"]
    wrong = segmentation_loss((1 - target * 2) * 8, target)["loss"]
    assert float(right) < 0.1 < 1.5 < float(wrong)


def test_mask_iou_and_boundary_f_score():
    a = np.zeros((40, 40), bool)
    a[10:20, 10:20] = True
    b = np.zeros_like(a)
    b[10:20, 15:25] = True
    assert mask_iou(a, a) == 1.0 and mask_iou(a, b) == pytest.approx(50 / 150)
    assert mask_iou(np.zeros_like(a), np.zeros_like(a)) == 1.0
    assert boundary_f_score(a, a) == 1.0 and boundary_f_score(a, np.zeros_like(a)) == 0.0
    shifted = np.roll(a, 1, axis=1)  # one pixel off: inside the tolerance
    assert boundary_f_score(a, shifted) == 1.0 > boundary_f_score(a, b)
    with pytest.raises(ValueError, match="does not match"):
        mask_iou(a, a[:10])


@pytest.fixture(scope="module")
def segmenter_folder(tmp_path_factory):
    torch.manual_seed(0)
    config = load_config("segmenter")
    return save_model(tmp_path_factory.mktemp("seg"), create_model(config.model), config, kind="segmenter")


def test_the_predictor_returns_masks_at_the_frame_size(segmenter_folder):
    predictor = MaskPredictor.from_pretrained(segmenter_folder)
    rgb = np.random.default_rng(0).integers(0, 256, (720, 1280, 3), dtype=np.uint8)
    raw = np.full((720, 1280), 0.7, np.float32)
    raw[200:400, 300:600] = 0
    prediction = predictor.predict(rgb, raw)
    assert prediction.mask.shape == (720, 1280) and prediction.mask.dtype == bool
    assert prediction.transparent.shape == (720, 1280) and 0 <= prediction.specular.min() <= 1
    np.testing.assert_array_equal(prediction.mask, np.maximum(prediction.transparent, prediction.specular) > 0.5)


def test_the_checkpoint_sets_the_threshold_and_a_wrong_one_is_refused(segmenter_folder, tmp_path):
    import dataclasses

    from aispo.config import ConfigError, config_from_dict

    config = load_config("segmenter")
    model = create_model(config.model)
    model.load_state_dict(MaskPredictor.from_pretrained(segmenter_folder).network.model.state_dict())
    strict = dataclasses.replace(config, model=dataclasses.replace(config.model, threshold=0.9))
    predictor = MaskPredictor.from_pretrained(save_model(tmp_path / "strict", model, strict, kind="segmenter"))
    assert predictor.threshold == 0.9
    rgb = np.random.default_rng(1).integers(0, 256, (240, 320, 3), dtype=np.uint8)
    raw = np.full((240, 320), 0.7, np.float32)
    raw[60:120, 80:200] = 0
    prediction = predictor.predict(rgb, raw)
    np.testing.assert_array_equal(prediction.mask, np.maximum(prediction.transparent, prediction.specular) > 0.9)
    with pytest.raises(ConfigError, match=r"model.threshold.*\(0, 1\), got 1.5"):
        config_from_dict({"base": "segmenter", "model": {"threshold": 1.5}})


def test_a_completion_without_a_mask_uses_the_segmenter_and_a_given_mask_wins(segmenter_folder, testdata_dir):
    from aispo.data import open_dataset

    frame = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")[0]
    config = load_config("tiny")
    torch.manual_seed(0)
    completer = DepthCompleter(create_model(config.model), config.model.input,
                               segmenter=MaskPredictor.from_pretrained(segmenter_folder))
    predicted = completer.complete(frame.rgb, frame.raw_depth)
    expected = completer.segmenter.predict(frame.rgb, frame.raw_depth).mask
    assert predicted.mask_source == "predicted"
    np.testing.assert_array_equal(predicted.mask, expected)
    given = completer.complete(frame.rgb, frame.raw_depth, frame.mask)
    assert given.mask_source == "given"
    np.testing.assert_array_equal(given.mask, frame.mask.astype(bool))
    alone = DepthCompleter(completer.model, config.model.input).complete(frame.rgb, frame.raw_depth)
    assert alone.mask_source == "none" and not alone.mask.any()


def test_the_mask_widens_only_where_it_is_half_suspected_and_the_sensor_saw_through():
    shape = (4, 4)
    transparent = np.zeros(shape, np.float32)
    transparent[0] = 0.9  # the mask
    transparent[1] = 0.3  # half-suspected
    transparent[2] = 0.05  # not suspected
    prediction = MaskPrediction(mask=transparent > 0.5, transparent=transparent, specular=np.zeros(shape, np.float32))
    completed = np.full(shape, 0.50, np.float32)
    raw = np.full(shape, 0.60, np.float32)  # 20 % behind the network everywhere...
    raw[1, :2] = 0.51  # ...except here: 2 %, within the margin, the sensor's depth agrees
    raw[1, 3] = 0  # and a hole (filled by the network anyway)
    wider = widen_where_seen_through(prediction, raw, completed, low=0.1, margin=0.05)
    expected = np.zeros(shape, bool)
    expected[0] = True
    expected[1, 2] = True
    np.testing.assert_array_equal(wider, expected)


def test_a_predicted_mask_is_widened_where_seen_through_and_completed_again(testdata_dir):
    """On the real D435 frame the bundled segmenter misses parts of the clear bottles, whose raw depth is the
    table behind them: those pixels join the mask, and the completion runs again with it."""
    from aispo.bundled import bundled
    from aispo.data import open_dataset

    frame = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")[0]
    segmenter = MaskPredictor.from_pretrained(bundled("segmenter-tiny-synth"))
    plain = DepthCompleter.from_pretrained(bundled("aispo-tiny-synth"), segmenter=segmenter)
    widened = DepthCompleter.from_pretrained(bundled("aispo-tiny-synth"), segmenter=segmenter, see_through=True)
    prediction = segmenter.predict(frame.rgb, frame.raw_depth)
    first = plain.predict(frame.rgb, frame.raw_depth, prediction.mask)["depth"]
    expected = widen_where_seen_through(prediction, frame.raw_depth, first)
    assert expected.sum() > prediction.mask.sum()
    result = widened.complete(frame.rgb, frame.raw_depth)
    assert result.mask_source == "predicted"
    np.testing.assert_array_equal(result.mask, expected)
    np.testing.assert_allclose(result.depth, plain.complete(frame.rgb, frame.raw_depth, expected).depth, atol=1e-6)
    added = expected & ~prediction.mask & frame.mask
    assert added.sum() > 0.5 * (expected & ~prediction.mask).sum()  # mostly glass the segmenter had missed


def test_flip_averaging_the_mask_averages_the_mirrored_frames_probabilities(testdata_dir):
    """The bundled segmenter on a real D435 frame: with `flip_average` each class probability is the mean of the
    frame's and the mirrored frame's (mirrored back), the mask is that mean cut at the threshold, and the result
    is mirror-symmetric: the mirrored frame's flip-averaged mask is the frame's, mirrored."""
    from aispo.bundled import bundled
    from aispo.data import open_dataset

    frame = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")[0]
    folder = bundled("segmenter-tiny-synth")
    one_pass = MaskPredictor.from_pretrained(folder)
    averaged = MaskPredictor.from_pretrained(folder, flip_average=True)
    rgb, raw = frame.rgb, frame.raw_depth
    mirrored_rgb, mirrored_raw = np.ascontiguousarray(rgb[:, ::-1]), np.ascontiguousarray(raw[:, ::-1])
    plain, mirrored = one_pass.predict(rgb, raw), one_pass.predict(mirrored_rgb, mirrored_raw)
    got = averaged.predict(rgb, raw)
    np.testing.assert_allclose(got.transparent, (plain.transparent + mirrored.transparent[:, ::-1]) / 2, atol=1e-6)
    np.testing.assert_allclose(got.specular, (plain.specular + mirrored.specular[:, ::-1]) / 2, atol=1e-6)
    np.testing.assert_array_equal(got.mask, got.probability > averaged.threshold)
    assert (got.mask != plain.mask).mean() > 0.001  # the two passes disagree somewhere on a real frame
    np.testing.assert_array_equal(averaged.predict(mirrored_rgb, mirrored_raw).mask[:, ::-1], got.mask)


def test_a_completer_that_flip_averages_flip_averages_its_segmenters_mask_too(testdata_dir):
    from aispo.bundled import bundled
    from aispo.data import open_dataset

    frame = open_dataset(testdata_dir / "cleargrasp-real-d435", format="cleargrasp")[0]
    completer = DepthCompleter.from_pretrained(bundled("aispo-tiny-synth"), flip_average=True)
    result = completer.complete(frame.rgb, frame.raw_depth)
    expected = MaskPredictor.from_pretrained(bundled("segmenter-tiny-synth"), flip_average=True)
    assert result.mask_source == "predicted"
    np.testing.assert_array_equal(result.mask, expected.predict(frame.rgb, frame.raw_depth).mask)
    assert not DepthCompleter.from_pretrained(bundled("aispo-tiny-synth")).segmenter.flip_average
