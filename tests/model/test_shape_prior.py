"""Stage-1 autoencoder: shapes, encode() levels, paper-size encoder."""

from __future__ import annotations

import pytest
import torch

import aispo


def test_tiny_autoencoder_shapes():
    model = aispo.create_shape_prior("tiny")
    rgb, mask = torch.rand(2, 3, 256, 256), torch.zeros(2, 1, 256, 256, dtype=torch.bool)
    out = model(rgb, mask)
    assert out.shape == (2, 1, 256, 256) and torch.isfinite(out).all()
    levels = model.encode(rgb, mask)
    assert len(levels) == 4 and all(f.shape == (2, 96, 16, 16) for f in levels)
    assert model.forward_features(rgb, mask).shape == (2, 256, 96)


def test_paper_encoder_size():
    model = aispo.create_shape_prior("paper")  # the paper's epsilon and D
    n_enc = sum(p.numel() for p in model.encoder.parameters())
    n_dec = sum(p.numel() for p in model.decoder.parameters())
    print(f"epsilon {n_enc / 1e6:.2f} M, D {n_dec / 1e6:.2f} M")
    assert n_enc == pytest.approx(57.7e6, rel=0.01)
    assert len(model.encoder.vit.blocks) == 8 and len(model.decoder.blocks) == 8


def test_unpatchify_places_each_token_on_its_patch():
    model = aispo.create_shape_prior("tiny")
    dec = model.decoder
    gh, gw = dec.grid
    tokens = torch.zeros(1, gh * gw, dec.unembed.in_features)
    with torch.no_grad():
        dec.unembed.weight.zero_()
        dec.unembed.bias.zero_()
        # make the output equal to a per-token constant: token index via the first feature
        dec.blocks = torch.nn.Identity()
        dec.norm = torch.nn.Identity()
        dec.pos_embed.zero_()
        dec.unembed.weight[:, 0] = 1.0
        tokens[0, :, 0] = torch.arange(gh * gw, dtype=torch.float32)
        out = dec(tokens, (gh, gw))[0, 0]
    p = dec.patch_size
    assert out.shape == (gh * p, gw * p)
    assert out[0, 0] == 0 and out[0, p] == 1 and out[p, 0] == gw and out[p - 1, p - 1] == 0


def test_mask_must_match_rgb():
    model = aispo.create_shape_prior("tiny")
    with pytest.raises(ValueError, match=r"mask: expected 1 channel"):
        model(torch.rand(1, 3, 256, 256), torch.zeros(1, 2, 256, 256))
    with pytest.raises(ValueError, match=r"rgb: height and width must be multiples of 16"):
        model(torch.rand(1, 3, 200, 256), torch.zeros(1, 1, 200, 256))
    with pytest.raises(ValueError, match=r"mask: expected spatial size \(240, 320\)"):
        model(torch.rand(1, 3, 240, 320), torch.zeros(1, 1, 240, 336))
