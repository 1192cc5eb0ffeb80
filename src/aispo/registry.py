"""Networks by architecture, in the manner of timm: `create_model(name_or_config)` for the completion network
(stage 2) and `create_shape_prior(name_or_config)` for the stage-1 autoencoder, the only two builders.

`name_or_config` is a preset name (`paper`, `tiny`, `ablation-*`, `baseline-unet`), a YAML/JSON path, a
`Config` or a model config. An architecture is a `model.arch` value with a builder `config -> nn.Module`;
`register_model("name")` adds one (the config type comes with it in `aispo.config.MODEL_CONFIGS`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

from torch import nn

from .baselines.unet import DepthUNet
from .config import AISPOConfig, Config, ModelConfig, load_config
from .model.aispo import AISPO
from .model.shape_prior import ShapePriorAutoencoder
from .segmenter import MaterialSegmenter

Builder = Callable[[Any], nn.Module]
_BUILDERS: dict[str, Builder] = {}


def register_model(arch: str) -> Callable[[Builder], Builder]:
    """Decorator: `@register_model("arch") def build(cfg) -> nn.Module`. Registering a name twice is an error."""
    def decorate(builder: Builder) -> Builder:
        if arch in _BUILDERS:
            raise ValueError(f"model architecture {arch!r} is already registered")
        _BUILDERS[arch] = builder
        return builder
    return decorate


def available_models() -> list[str]:
    return sorted(_BUILDERS)


def model_config(name_or_config: str | Path | Config | ModelConfig, **overrides: Any) -> ModelConfig:
    """The model config a preset, file, `Config` or model config names, with `overrides` applied."""
    cfg = name_or_config if isinstance(name_or_config, ModelConfig) else load_config(name_or_config).model
    return dataclasses.replace(cfg, **overrides) if overrides else cfg


def create_model(name_or_config: str | Path | Config | ModelConfig = "tiny", **overrides: Any) -> nn.Module:
    """The completion network (stage 2) of a preset, config file or config."""
    cfg = model_config(name_or_config, **overrides)
    if cfg.arch not in _BUILDERS:
        raise ValueError(f"model.arch {cfg.arch!r} has no builder; registered: {', '.join(available_models())}")
    return _BUILDERS[cfg.arch](cfg)


def create_shape_prior(name_or_config: str | Path | Config | ModelConfig = "tiny") -> ShapePriorAutoencoder:
    """The stage-1 shape-prior autoencoder of an AISPO preset, config file or config."""
    cfg = model_config(name_or_config)
    if not isinstance(cfg, AISPOConfig):
        raise ValueError(f"model.arch {cfg.arch!r} has no shape prior (only 'aispo' does)")
    return ShapePriorAutoencoder(cfg.shape_encoder, cfg.shape_decoder_depth, cfg.input.size)


register_model("aispo")(AISPO)
register_model("unet")(DepthUNet.from_config)
register_model("segmenter")(MaterialSegmenter.from_config)
