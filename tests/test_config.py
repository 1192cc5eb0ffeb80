"""Presets load, every paper number is there, bad keys and types are named."""

from __future__ import annotations

import pytest

from aispo.config import ConfigError, load_config


def test_paper_preset_numbers():
    cfg = load_config("paper")
    m, t = cfg.model, cfg.train
    assert m.input.size == (256, 256) and m.fusion.stride == 16 and m.decoder.output == "metric"
    assert (m.shape_encoder.depth, m.shape_encoder.patch_size, m.shape_encoder.num_heads,
            m.shape_encoder.embed_dim, m.shape_decoder_depth) == (8, 16, 8, 768, 8)
    assert m.rgb_encoder.out_indices == (2, 5, 8, 11)
    sw = m.depth_encoder
    assert (sw.patch_size, sw.embed_dim, sw.depths, sw.num_heads, sw.window_size) == (
        4, 128, (2, 2, 18, 2), (4, 8, 16, 32), 16)
    assert (m.fusion.dim, m.fusion.num_heads) == (1024, 8)
    assert m.decoder.branch_channels == (256, 512, 1024, 1024)
    assert (t.lr, t.batch_size, t.prior_batch_size, t.epochs, t.prior_epochs) == (8e-5, 64, 128, 300, 300)
    assert (t.alpha_full, t.alpha_masked, t.alpha_sobel, t.beta_full, t.beta_masked) == (1.0, 0.8, 0.5, 1.0, 0.8)
    assert m.freeze_rgb


def test_tiny_has_the_same_structure():
    paper, tiny = load_config("paper").to_dict(), load_config("tiny").to_dict()

    def keys(d, prefix=""):
        return {prefix + k for k, v in d.items()} | {
            x for k, v in d.items() if isinstance(v, dict) for x in keys(v, prefix + k + ".")}

    assert keys(paper) == keys(tiny)


def test_ablation_presets_inherit_from_tiny():
    cfg = load_config("ablation-no-rgb")
    assert not cfg.model.use_rgb and cfg.model.use_shape_prior
    assert cfg.model.fusion.dim == load_config("tiny").model.fusion.dim


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("model:\n  fusion:\n    dimm: 3\n", r"unknown config key 'model.fusion.dimm'"),
        ("model:\n  resolution: '256'\n", r"unknown config key 'model.resolution'"),
        ("model:\n  input:\n    size: [250, 320]\n", r"'model.input.size': 250x320 must be multiples of"),
        ("model:\n  input:\n    fit: letterbox\n", r"'model.input.fit': expected one of"),
        ("model:\n  decoder:\n    output: log\n", r"'model.decoder.output': expected one of"),
        ("model:\n  decoder:\n    confidence_resolution: quarter\n", r"'model.decoder.confidence_resolution'"),
        ("model:\n  use_rgb: 1\n", r"'model.use_rgb': expected bool"),
        ("train:\n  lr: fast\n", r"'train.lr': expected a number"),
        ("model:\n  depth_encoder:\n    depths: [2, 2]\n    num_heads: 4\n", r"'model.depth_encoder.num_heads'"),
        ("model:\n  decoder:\n    branch_channels: [1, 2, 3]\n", r"expected 4 values"),
        ("colour: red\n", r"unknown config key 'colour'"),
        ("train:\n  colour_jitter:\n    hue: 0.7\n", r"'train.colour_jitter.hue': expected turns in \[0, 0.5\]"),
        ("train:\n  colour_jitter:\n    brightness: 1.0\n", r"'train.colour_jitter.brightness'"),
        ("train:\n  depth_dropout: 1.0\n", r"'train.depth_dropout': expected a chance in \[0, 1\)"),
        ("model:\n  depth_encoder:\n    inputs: [fill, raw]\n", r"'model.depth_encoder.inputs': expected 'raw' first"),
        ("model:\n  depth_encoder:\n    inputs: [raw, normals]\n", r"got \['raw', 'normals'\]"),
        ("model:\n  depth_encoder:\n    inputs: [raw, mask, mask]\n", r"'mask' once each"),
    ],
)
def test_bad_config_files_name_the_key(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_config(path)


def test_partial_file_keeps_other_defaults(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("base: paper\nmodel:\n  fusion:\n    num_heads: 4\n")
    cfg = load_config(path)
    assert cfg.model.fusion.num_heads == 4 and cfg.model.fusion.dim == 1024


def test_unknown_preset():
    with pytest.raises(ConfigError, match="unknown preset 'huge'"):
        load_config("huge")
