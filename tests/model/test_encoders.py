"""The timm encoders: local weight files go through timm's pretrained loader."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch
from safetensors.torch import save_file

import aispo
from aispo.config import load_config
from aispo.model import DepthEncoder, RGBEncoder
from aispo.model.encoders import set_fused_window_attention


def _tiny_cfg():
    return load_config("tiny").model


@pytest.mark.parametrize(("size", "grid"), [((256, 256), (19, 19)), ((240, 320), (18, 23)), ((240, 432), (18, 31))])
def test_rgb_encoder_pads_to_a_multiple_of_the_patch(size, grid):
    """No second resize inside the model: patch 14 gets the image padded (256 -> 266 = 19 x 14)."""
    enc = RGBEncoder(_tiny_cfg().rgb_encoder, (240, 320))
    feats = enc(torch.rand(1, 3, *size))
    assert [tuple(f.shape[-2:]) for f in feats] == [grid] * 4


def test_local_rgb_weights_are_loaded(tmp_path):
    cfg = _tiny_cfg()
    torch.manual_seed(1)
    source = RGBEncoder(cfg.rgb_encoder, cfg.input.size)
    path = tmp_path / "dinov2-tiny.safetensors"
    save_file({k: v.contiguous() for k, v in source.vit.state_dict().items()}, str(path))
    torch.manual_seed(2)
    model = aispo.create_model("tiny", rgb_weights=str(path))
    for key, value in source.vit.state_dict().items():
        assert torch.equal(model.rgb_encoder.vit.state_dict()[key], value), key
    # and a fresh build without the file differs
    assert not torch.equal(aispo.create_model("tiny").rgb_encoder.vit.pos_embed, source.vit.pos_embed)


def test_local_depth_weights_are_loaded(tmp_path):
    cfg = _tiny_cfg()
    torch.manual_seed(3)
    source = DepthEncoder(cfg.depth_encoder, cfg.input.size)
    path = tmp_path / "swin-tiny.safetensors"
    save_file({k: v.contiguous() for k, v in source.swin.state_dict().items()}, str(path))
    model = aispo.create_model("tiny", depth_weights=str(path))
    for key, value in source.swin.state_dict().items():
        assert torch.equal(model.depth_encoder.swin.state_dict()[key], value), key


def test_missing_or_pickled_weights_are_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.safetensors"):
        aispo.create_model("tiny", rgb_weights=str(tmp_path / "nowhere.safetensors"))
    pth = tmp_path / "weights.pth"
    pth.write_bytes(b"not a pickle we will open")
    with pytest.raises(ValueError, match="no pickles"):
        aispo.create_model("tiny", depth_weights=str(pth))


def test_depth_encoder_stage_shapes():
    enc = DepthEncoder(_tiny_cfg().depth_encoder, (256, 256))
    feats = enc(torch.rand(2, 1, 256, 256))
    assert [tuple(f.shape) for f in feats] == [(2, 32, 64, 64), (2, 64, 32, 32), (2, 128, 16, 16),
                                               (2, 256, 8, 8)]


def test_depth_encoder_reads_the_fill_and_mask_it_is_configured_for():
    cfg = replace(_tiny_cfg().depth_encoder, inputs=("raw", "fill", "mask"))
    torch.manual_seed(0)
    enc = DepthEncoder(cfg, (64, 64))
    assert enc.swin.patch_embed.proj.weight.shape[1] == 3
    raw, fill, mask = torch.rand(1, 1, 64, 64), torch.rand(1, 1, 64, 64), torch.rand(1, 1, 64, 64) > 0.5
    first = enc(raw, fill, mask)[0]
    assert first.shape == (1, 32, 16, 16)
    assert not torch.allclose(enc(raw, fill + 0.3, mask)[0], first)  # the fill reaches the features
    assert not torch.allclose(enc(raw, fill, ~mask)[0], first)  # and so does the mask
    with pytest.raises(ValueError, match="reads the fill"):
        enc(raw, None, mask)


def test_window_attention_switches_between_timms_explicit_path_and_the_fused_kernel():
    torch.manual_seed(0)
    encoder = DepthEncoder(load_config("tiny").model.depth_encoder, input_size=(96, 128)).eval()
    attention = [m for m in encoder.modules() if type(m).__name__ == "WindowAttention"]
    assert attention and not any(m.fused_attn for m in attention)  # timm's explicit path by default
    raw = 0.5 + torch.rand(1, 1, 96, 128)
    with torch.no_grad():
        explicit = encoder(raw, fill=raw, mask=torch.zeros_like(raw))
        assert set_fused_window_attention(encoder, True) == attention
        fused = encoder(raw, fill=raw, mask=torch.zeros_like(raw))
    assert all(m.fused_attn for m in attention) and set_fused_window_attention(encoder, True) == []
    for a, b in zip(explicit, fused):
        assert torch.allclose(a, b, atol=1e-5)
