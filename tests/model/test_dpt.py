"""DPT decoder: reassembly resolutions, the metric output range and the confidence head's resolution."""

from __future__ import annotations

import pytest
import torch

from aispo.model import DPTHead


def test_dpt_output_size_and_range():
    head = DPTHead(32, (8, 16, 32, 32), features=16, max_depth=2.0)
    levels = [torch.randn(2, 32, 16, 16) for _ in range(4)]
    out = head(levels, out_size=(256, 256))
    assert out.shape == (2, 1, 256, 256)
    assert (out >= 0).all() and (out <= 2.0).all()


def test_reassembly_goes_to_quarter_through_thirty_second():
    head = DPTHead(32, (8, 16, 32, 32), features=16)
    x = torch.randn(1, 32, 16, 16)
    sizes = [resample(proj(x)).shape[-1] for proj, resample in zip(head.project, head.reassemble)]
    assert sizes == [64, 32, 16, 8]  # 1/4, 1/8, 1/16, 1/32 of 256


def test_gradients_reach_the_inputs():
    head = DPTHead(8, (4, 4, 8, 8), features=8)
    levels = [torch.randn(1, 8, 4, 4, requires_grad=True) for _ in range(4)]
    head(levels, (32, 32)).sum().backward()
    assert all(level.grad is not None and level.grad.abs().sum() > 0 for level in levels)


@pytest.mark.parametrize("resolution", ["full", "half"])
def test_confidence_comes_at_the_output_size_and_leaves_the_depth_alone(resolution):
    head = DPTHead(8, (4, 4, 8, 8), features=8, confidence=True, confidence_resolution=resolution)
    levels = [torch.randn(1, 8, 4, 4) for _ in range(4)]
    depth, logits = head(levels, (40, 56), with_confidence=True)
    assert depth.shape == logits.shape == (1, 1, 40, 56)
    torch.testing.assert_close(depth, head(levels, (40, 56)))  # the same depth with or without the head
    logits.sum().backward()
    moved = {name for name, p in head.named_parameters() if p.grad is not None and p.grad.abs().sum() > 0}
    assert moved and all(name.startswith("confidence_head.") for name in moved)


def test_a_half_resolution_confidence_runs_on_a_quarter_of_the_pixels():
    seen = {}
    for resolution in ("full", "half"):
        head = DPTHead(8, (4, 4, 8, 8), features=8, confidence=True, confidence_resolution=resolution)
        head.confidence_head[0].register_forward_hook(lambda m, i, o, r=resolution: seen.update({r: o.shape[-2:]}))
        head([torch.randn(1, 8, 8, 8) for _ in range(4)], (128, 128), with_confidence=True)  # features at 64 x 64
    assert tuple(seen["full"]) == (128, 128) and tuple(seen["half"]) == (64, 64)
