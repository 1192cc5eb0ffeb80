"""Depth heads give float32 under bf16 autocast: bf16 would round 1-2 m depths to 4-8 mm steps."""

from __future__ import annotations

import inspect

import pytest
import torch

from aispo.config import load_config
from aispo.model.precision import cast_for_bf16
from aispo.registry import create_model, create_shape_prior


def _not_bf16_representable(x: torch.Tensor) -> bool:
    return bool((x != x.bfloat16().float()).any())


@pytest.mark.parametrize("preset", ["tiny", "baseline-unet"])
def test_completion_heads_are_float32_under_bf16_autocast(preset):
    cfg = load_config(preset)
    torch.manual_seed(0)
    net = create_model(cfg.model).eval()
    size = cfg.model.input.size
    rgb, mask = torch.rand(1, 3, *size), torch.zeros(1, 1, *size)
    raw = 0.5 + torch.rand(1, 1, *size)
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16):
        depth = net(rgb, raw, mask, fill=raw)  # no hole, no mask: the inpainting fill is the raw depth itself
    assert depth.dtype == torch.float32
    assert _not_bf16_representable(depth)


def test_shape_prior_output_is_float32_under_bf16_autocast():
    cfg = load_config("tiny")
    torch.manual_seed(0)
    prior = create_shape_prior(cfg.model).eval()
    rgb, mask = torch.rand(2, 3, 256, 256), torch.zeros(2, 1, 256, 256)
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16):
        shape = prior(rgb, mask)
    assert shape.dtype == torch.float32 and _not_bf16_representable(shape)


@pytest.mark.parametrize("preset", ["tiny", "baseline-unet", "segmenter"])
def test_weights_cast_once_give_the_outputs_of_autocast(preset):
    """`cast_for_bf16` stores the weights autocast would round on every call: the same outputs, bit for bit,
    and the float32 output layers keep float32 weights."""
    cfg = load_config(preset)
    torch.manual_seed(0)
    net = create_model(cfg.model).eval()
    size = cfg.model.input.size
    inputs = {"rgb": torch.rand(1, 3, *size), "raw_depth": 0.5 + torch.rand(1, 1, *size),
              "mask": (torch.rand(1, 1, *size) > 0.7).float()}
    inputs["fill"] = inputs["raw_depth"]
    takes = inspect.signature(net.inference).parameters
    inputs = {k: v for k, v in inputs.items() if k in takes}
    with torch.inference_mode(), torch.autocast("cpu", dtype=torch.bfloat16):
        before = net.inference(**inputs)
        cast_for_bf16(net)
        after = net.inference(**inputs)
    for a, b in zip(before, after):
        assert a.dtype == b.dtype and torch.equal(a, b)
    dtypes = {False: set(), True: set()}
    for layer in net.modules():
        if isinstance(layer, (torch.nn.Linear, torch.nn.Conv2d)):
            dtypes[getattr(layer, "keeps_float32", False)] |= {p.dtype for p in layer.parameters()}
    assert dtypes[False] == {torch.bfloat16}
    assert dtypes[True] == (set() if preset == "segmenter" else {torch.float32})
