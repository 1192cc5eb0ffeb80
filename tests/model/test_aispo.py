"""The full network: presets build, shapes, frozen parts, gradients, input errors."""

from __future__ import annotations

import dataclasses

import pytest
import torch

import aispo
from aispo.baselines import inpaint_depth
from aispo.config import load_config

SIZE = 256
VARIANTS = ["tiny", "small", "ablation-no-rgb", "ablation-no-shape-prior", "ablation-depth-only"]


def _inputs(batch: int = 2, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    rgb = torch.rand(batch, 3, SIZE, SIZE, generator=g)
    raw = 0.4 + 0.6 * torch.rand(batch, 1, SIZE, SIZE, generator=g)
    raw[:, :, 100:140, 90:160] = 0.0  # a hole where the glass is
    mask = torch.zeros(batch, 1, SIZE, SIZE)
    mask[:, :, 96:144, 86:164] = 1.0
    return rgb, raw, mask


def _fill(raw: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """The hole fill an `input.fill: inpaint` model corrects, as the input pipeline computes it."""
    return torch.stack([torch.from_numpy(inpaint_depth(r[0].numpy(), m[0].numpy() > 0))[None]
                        for r, m in zip(raw, mask)])


@pytest.fixture(scope="module")
def paper_model():
    torch.manual_seed(0)
    return aispo.create_model("paper").eval()


def test_paper_preset_parameter_counts(paper_model):
    counts = paper_model.count_parameters()
    print({k: f"{v / 1e6:.2f} M" for k, v in counts.items()})
    # DINOv2-B: 12 blocks x 7.08 M + embeddings ~ 86 M (timm's ViT-B/14 without head)
    assert counts["rgb_encoder"] == pytest.approx(86.0e6, rel=0.01)
    # Swin-B layout with 1 input channel and window 16 (timm reports 86.99 M)
    assert counts["depth_encoder"] == pytest.approx(87.0e6, rel=0.01)
    # epsilon: 8 ViT-B blocks (8 x 7.08 M) + 4-channel patch embedding + position embedding ~ 57.7 M
    assert counts["shape_encoder"] == pytest.approx(57.7e6, rel=0.01)
    # Gamma: per level 2 cross-attentions (4 d^2 each) + FFN (8 d^2) at d = 1024, plus 1x1 projections
    d = 1024
    blocks = 4 * (2 * 4 * d * d + 8 * d * d)
    assert blocks < counts["fusion"] < blocks * 1.25
    assert counts["trainable"] == counts["depth_encoder"] + counts["fusion"] + counts["decoder"]


def test_paper_preset_forward(paper_model):
    rgb, raw, mask = _inputs(batch=1)
    with torch.no_grad():
        depth = paper_model(rgb, raw, mask)
    assert depth.shape == (1, 1, SIZE, SIZE)
    assert torch.isfinite(depth).all() and (depth >= 0).all()
    assert depth.max() <= paper_model.cfg.max_depth


def test_paper_intermediate_shapes(paper_model):
    rgb, raw, mask = _inputs(batch=1)
    with torch.no_grad():
        feats = paper_model.forward_intermediates(rgb, raw, mask)
    assert [tuple(f.shape) for f in feats["rgb"]] == [(1, 768, 19, 19)] * 4  # 256 padded to 266 = 19 x 14
    assert [tuple(f.shape) for f in feats["shape"]] == [(1, 768, 16, 16)] * 4
    assert [tuple(f.shape) for f in feats["depth"]] == [
        (1, 128, 64, 64), (1, 256, 32, 32), (1, 512, 16, 16), (1, 1024, 8, 8)]
    assert [tuple(f.shape) for f in feats["fused"]] == [(1, 1024, 16, 16)] * 4


def test_small_preset_is_in_its_size_class_and_serves_a_tiny_prior():
    """`small`: 15-40 M parameters, with tiny's shape encoder, so a tiny stage-1 run can be its --prior."""
    counts = aispo.create_model("small").count_parameters()
    assert 15e6 <= counts["total"] <= 40e6
    assert counts["shape_encoder"] == aispo.create_model("tiny").count_parameters()["shape_encoder"]
    assert load_config("small").model.shape_encoder == load_config("tiny").model.shape_encoder


@pytest.mark.parametrize("variant", VARIANTS)
def test_backward_reaches_exactly_the_trainable_parameters(variant):
    torch.manual_seed(0)
    model = aispo.create_model(variant, freeze_rgb=True).train()
    rgb, raw, mask = _inputs()
    has_confidence = model.decoder.confidence_head is not None
    outputs = model(rgb, raw, mask, fill=_fill(raw, mask), with_confidence=has_confidence)
    sum(out.mean() for out in (outputs if has_confidence else (outputs,))).backward()
    frozen = {id(p) for m in model.frozen_modules() for p in m.parameters()}
    for name, p in model.named_parameters():
        if id(p) in frozen:
            assert not p.requires_grad and p.grad is None, name
        else:
            assert p.grad is not None and torch.isfinite(p.grad).all(), f"{name} got no gradient"
            assert p.grad.abs().sum() > 0, f"{name} got a zero gradient"


def test_confidence_head_learns_without_bending_the_depth():
    torch.manual_seed(0)
    model = aispo.create_model("tiny").train()
    rgb, raw, mask = _inputs()
    depth, logits = model(rgb, raw, mask, fill=_fill(raw, mask), with_confidence=True)
    assert logits.shape == depth.shape and logits.dtype == torch.float32
    logits.mean().backward()  # the confidence alone: only its own head may move
    for name, p in model.named_parameters():
        if name.startswith("decoder.confidence_head."):
            assert p.grad is not None and p.grad.abs().sum() > 0, name
        else:
            assert p.grad is None, f"{name} got a gradient from the confidence"
    model.eval()
    with torch.no_grad():
        names = model.output_names
        values = model.inference(rgb, raw, mask, fill=_fill(raw, mask))
    assert names == ("depth", "confidence") and len(values) == 2
    assert torch.equal(values[0], model(rgb, raw, mask, fill=_fill(raw, mask)))
    assert values[1].min() >= 0 and values[1].max() <= 1


def test_confidence_is_refused_by_a_model_without_its_head():
    decoder = dataclasses.replace(load_config("tiny").model.decoder, confidence=False)
    model = aispo.create_model("tiny", decoder=decoder)
    assert model.output_names == ("depth",) and model.decoder.confidence_head is None
    rgb, raw, mask = _inputs(batch=1)
    with pytest.raises(ValueError, match="without a confidence head"):
        model(rgb, raw, mask, fill=_fill(raw, mask), with_confidence=True)


@pytest.mark.parametrize("variant", VARIANTS)
def test_ablation_switches_change_the_wiring(variant):
    cfg = load_config(variant).model
    model = aispo.create_model(variant)
    assert (model.rgb_encoder is not None) == cfg.use_rgb
    assert (model.shape_encoder is not None) == cfg.use_shape_prior
    rgb, raw, mask = _inputs(batch=1)
    with torch.no_grad():
        out = model(rgb, raw, mask, fill=_fill(raw, mask))
    assert out.shape == (1, 1, SIZE, SIZE)


def test_output_depends_on_each_input():
    torch.manual_seed(0)
    model = aispo.create_model("tiny").eval()
    rgb, raw, mask = _inputs(batch=1)
    with torch.no_grad():
        fill = _fill(raw, mask)
        base = model(rgb, raw, mask, fill=fill)
        assert not torch.equal(base, model(rgb.flip(-1), raw, mask, fill=fill))
        assert not torch.equal(base, model(rgb, raw * 0.5, mask, fill=fill))
        assert not torch.equal(base, model(rgb, raw, torch.zeros_like(mask), fill=fill))
        assert not torch.equal(base, model(rgb, raw, mask, fill=fill * 0.9))


@pytest.mark.parametrize("preset", ["tiny", "small", "baseline-unet"])
def test_an_untrained_fill_residual_model_starts_at_its_fill(preset):
    torch.manual_seed(0)
    model = aispo.create_model(preset).eval()
    rgb, raw, mask = _inputs(batch=1)
    fill = _fill(raw, mask)
    with torch.no_grad():
        out = model(rgb, raw, mask, fill=fill)
    assert float((out - fill).abs().max()) < 0.005  # within 5 mm: the correction starts near zero


@pytest.mark.parametrize("preset", ["tiny", "baseline-unet"])
def test_an_inpaint_model_asks_for_its_fill(preset):
    model = aispo.create_model(preset).eval()
    rgb, raw, mask = _inputs(batch=1)
    with pytest.raises(ValueError, match="fill: this model corrects an inpainting"):
        model(rgb, raw, mask)
    with pytest.raises(ValueError, match=r"fill: expected the raw depth's shape \(1, 1, 256, 256\)"):
        model(rgb, raw, mask, fill=torch.zeros(1, 1, 128, 128))


def test_frozen_encoders_stay_in_eval_mode():
    model = aispo.create_model("tiny", freeze_rgb=True).train()
    assert not model.shape_encoder.training and not model.rgb_encoder.training
    assert model.depth_encoder.training and model.decoder.training


def test_load_shape_prior_copies_the_stage1_encoder():
    prior = aispo.create_shape_prior("tiny")
    model = aispo.create_model("tiny")
    model.load_shape_prior(prior)
    for (name, a), (_, b) in zip(prior.encoder.state_dict().items(), model.shape_encoder.state_dict().items()):
        assert torch.equal(a, b), name
    with pytest.raises(ValueError, match="encoder"):
        model.load_shape_prior({"decoder.x": torch.zeros(1)})


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ({"rgb": torch.rand(1, 4, SIZE, SIZE)}, r"rgb: expected 3 channel"),
        ({"rgb": torch.rand(3, SIZE, SIZE)}, r"rgb: expected shape"),
        ({"raw": torch.rand(1, 1, 128, 128)}, r"raw_depth: expected spatial size \(256, 256\)"),
        ({"raw": torch.randint(0, 5, (1, 1, SIZE, SIZE))}, r"raw_depth: expected a floating-point"),
        ({"raw": torch.full((1, 1, SIZE, SIZE), float("nan"))}, r"raw_depth: contains 65536 NaN"),
        ({"raw": torch.full((1, 1, SIZE, SIZE), 650.0)}, r"raw_depth: .*millimetres"),
        ({"raw": torch.full((1, 1, SIZE, SIZE), -1.0)}, r"raw_depth: depth must be >= 0"),
        ({"mask": torch.rand(1, 1, SIZE, SIZE)}, r"mask: a mask must be bool or hold only 0 and 1"),
        ({"mask": torch.zeros(2, 1, SIZE, SIZE)}, r"mask: expected batch size 1"),
        ({"mask": None}, r"mask: this model uses the shape prior"),
    ],
)
def test_bad_inputs_raise_naming_the_argument(args, message):
    model = aispo.create_model("tiny").eval()
    rgb, raw, mask = _inputs(batch=1)
    rgb = args.get("rgb", rgb)
    raw = args.get("raw", raw)
    mask = args.get("mask", mask)
    with pytest.raises(ValueError, match=message):
        model(rgb, raw, mask, fill=torch.zeros_like(raw))


def test_depth_only_model_needs_no_mask():
    model = aispo.create_model("ablation-depth-only").eval()
    rgb, raw, _ = _inputs(batch=1)
    with torch.no_grad():
        assert model(rgb, raw, None, fill=_fill(raw, torch.zeros_like(raw))).shape == (1, 1, SIZE, SIZE)


def test_unet_baseline_shares_the_interface():
    model = aispo.create_model("baseline-unet")
    rgb, raw, mask = _inputs(batch=2)
    out = model(rgb, raw, mask, fill=_fill(raw, mask))
    assert out.shape == (2, 1, SIZE, SIZE) and (out >= 0).all()
    out.mean().backward()
    assert all(p.grad is not None for p in model.parameters())
    with pytest.raises(ValueError, match="raw_depth: .*millimetres"):
        model(rgb, raw * 1000, mask, fill=_fill(raw, mask))


def test_unknown_arch_names_the_key(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("base: tiny\nmodel:\n  arch: resnet\n")
    with pytest.raises(ValueError, match="model.arch"):
        aispo.create_model(path)
