"""Depth heads give float32 under bf16 autocast: bf16 would round 1-2 m depths to 4-8 mm steps."""

from __future__ import annotations

import pytest
import torch

from aispo.config import load_config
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
