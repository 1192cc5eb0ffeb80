"""Cross-attention fusion: the paper's residual wiring, token grid, ablation wiring."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from aispo.model import CrossAttention, FusionBlock, HierarchicalFusion
from aispo.model.fusion import average_pool_to


def test_cross_attention_matches_a_hand_computation():
    torch.manual_seed(0)
    attn = CrossAttention(8, num_heads=1)
    q, ctx = torch.randn(1, 3, 8), torch.randn(1, 5, 8)
    out = attn(q, ctx)
    k, v = attn.kv(ctx).split(8, dim=-1)
    weights = torch.softmax(attn.q(q) @ k.transpose(1, 2) / 8**0.5, dim=-1)
    assert torch.allclose(out, attn.proj(weights @ v), atol=1e-6)


def test_second_residual_adds_the_depth_stream():
    # With the attention output forced to zero, H' = LN(F_d): the paper's residual uses the depth features.
    torch.manual_seed(0)
    block = FusionBlock(16, 2)
    with torch.no_grad():
        block.attn_depth.proj.weight.zero_()
        block.attn_depth.proj.bias.zero_()
        block.ffn[-1].weight.zero_()
        block.ffn[-1].bias.zero_()
    d, c, s = torch.randn(2, 4, 16), torch.randn(2, 4, 16), torch.randn(2, 4, 16)
    out = block(d, rgb=c, shape=s)
    expected = block.norm_ffn(block.norm_depth(d))
    assert torch.allclose(out, expected, atol=1e-5)


def test_fusion_resamples_every_stream_to_the_grid():
    fusion = HierarchicalFusion([8, 16, 32, 64], rgb_channels=[12] * 4, shape_channels=[10] * 4, dim=16,
                                num_heads=2, stride=16)
    depth = [torch.randn(1, c, s, 2 * s) for c, s in zip([8, 16, 32, 64], [16, 8, 4, 2])]
    rgb = [torch.randn(1, 12, 5, 9) for _ in range(4)]
    shape = [torch.randn(1, 10, 4, 8) for _ in range(4)]
    out = fusion(depth, (64, 128), rgb=rgb, shape=shape)
    assert [tuple(o.shape) for o in out] == [(1, 16, 4, 8)] * 4  # one token per 16 px of a 64 x 128 input


def test_ablation_blocks_have_only_the_attention_they_use():
    assert hasattr(FusionBlock(8, 2, use_rgb=True, use_shape_prior=True), "attn_rgb")
    for use_rgb, use_shape in [(False, True), (True, False), (False, False)]:
        assert not hasattr(FusionBlock(8, 2, use_rgb=use_rgb, use_shape_prior=use_shape), "attn_rgb")


@pytest.mark.parametrize(("size", "grid"), [((19, 19), (16, 16)), ((64, 80), (16, 20)), ((17, 31), (15, 27)),
                                            ((12, 30), (15, 20)), ((5, 7), (3, 2))])
def test_average_pooling_to_the_grid_is_adaptive_average_pooling(size, grid):
    # (12, 30) -> (15, 20): one side shrinks, the other grows, as adaptive pooling allows.
    torch.manual_seed(0)
    x = torch.randn(2, 6, *size, requires_grad=True)
    got = average_pool_to(x, grid)
    expected = F.adaptive_avg_pool2d(x, grid)
    assert got.shape == (2, 6, *grid)
    assert torch.allclose(got, expected, atol=1e-6)
    weights = torch.randn_like(expected)
    (grad_got,) = torch.autograd.grad((got * weights).sum(), x)
    (grad_expected,) = torch.autograd.grad((expected * weights).sum(), x)
    assert torch.allclose(grad_got, grad_expected, atol=1e-6)
