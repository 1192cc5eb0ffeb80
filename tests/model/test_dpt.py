"""DPT decoder: reassembly resolutions and the metric output range."""

from __future__ import annotations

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
