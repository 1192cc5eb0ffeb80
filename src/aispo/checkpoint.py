"""Model checkpoints without pickle: a folder with `config.json` (the resolved config) and `model.safetensors`.

Both files are written under temporary names and renamed, weights first and config last, so a folder whose
`config.json` exists is complete. Loading checks the config against the weights and names what does not fit.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import atomic
from .config import Config, ConfigError, config_from_dict

if TYPE_CHECKING:  # torch and safetensors are imported where tensors are read or written: reading a config
    import torch  # (the ONNX Runtime path) needs neither
    from torch import nn

CONFIG_NAME = "config.json"
WEIGHTS_NAME = "model.safetensors"
KINDS = ("aispo", "shape_prior", "segmenter")


class CheckpointError(ValueError):
    pass


def save_tensors(path: str | Path, tensors: dict[str, torch.Tensor], metadata: dict[str, str] | None = None):
    """safetensors file written atomically."""
    from safetensors.torch import save_file

    with atomic.writing(path) as tmp:
        save_file({k: v.detach().contiguous().cpu() for k, v in tensors.items()}, str(tmp), metadata=metadata)


def load_tensors(path: str | Path) -> dict[str, torch.Tensor]:
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"weights file not found: {path}")
    try:
        return load_file(str(path))
    except (SafetensorError, OSError, ValueError) as err:
        raise CheckpointError(f"{path}: not a readable safetensors file (truncated or corrupt?): {err}") from None


def save_model(folder: str | Path, model: nn.Module, config: Config, kind: str = "aispo",
               info: dict[str, Any] | None = None) -> Path:
    """Write `model`'s weights and the config that builds it into `folder`."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    save_tensors(folder / WEIGHTS_NAME, model.state_dict(), metadata={"kind": kind})
    record = {"kind": kind, "config": config.to_dict(), "info": info or {}}
    atomic.write_json(folder / CONFIG_NAME, record, indent=2)
    return folder


def read_checkpoint_config(folder: str | Path) -> tuple[str, Config, dict[str, Any]]:
    """(kind, config, info) of a checkpoint folder."""
    folder = Path(folder)
    path = folder / CONFIG_NAME
    if not path.is_file():
        raise CheckpointError(f"{folder}: no {CONFIG_NAME}; not a checkpoint folder (or an incomplete one)")
    try:
        record = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise CheckpointError(f"{path}: not valid JSON: {err}") from None
    kind = record.get("kind")
    if kind not in KINDS:
        raise CheckpointError(f"{path}: 'kind' must be one of {KINDS}, got {kind!r}")
    try:
        config = config_from_dict(record.get("config", {}), str(path))
    except ConfigError as err:
        raise CheckpointError(str(err)) from None
    return kind, config, record.get("info", {})


def load_state(model: nn.Module, state: dict[str, torch.Tensor], source: str,
               allow_missing: bool = False) -> list[str]:
    """`load_state_dict(strict=True)` with an error that lists what does not match. `allow_missing`: weights the
    model has and the file lacks keep their initial values (fine-tuning into a model with a new head); returns
    their names."""
    own = model.state_dict()
    missing = sorted(set(own) - set(state))
    fresh, missing = (missing, []) if allow_missing else ([], missing)
    unexpected = sorted(set(state) - set(own))
    wrong = sorted(k for k in set(own) & set(state) if own[k].shape != state[k].shape)
    if missing or unexpected or wrong:
        parts = []
        if missing:
            parts.append(f"{len(missing)} missing (e.g. {missing[:3]})")
        if unexpected:
            parts.append(f"{len(unexpected)} unexpected (e.g. {unexpected[:3]})")
        if wrong:
            k = wrong[0]
            parts.append(f"{len(wrong)} with another shape (e.g. {k}: file {tuple(state[k].shape)}, "
                         f"config {tuple(own[k].shape)})")
        raise CheckpointError(f"{source}: weights do not fit the config: " + "; ".join(parts))
    model.load_state_dict(state, strict=not fresh)
    return fresh


def build_untrained(kind: str, config: Config) -> nn.Module:
    """The network of a checkpoint `kind` and `config`, for weights that come from a file: timm is never asked for
    pretrained encoders (or a local file) on the way."""
    from .registry import (  # imported here: the networks import torch and timm
        create_model,
        create_shape_prior,
    )

    model_cfg = config.model
    if model_cfg.arch == "aispo":
        model_cfg = replace(model_cfg, pretrained=False, rgb_weights=None, depth_weights=None)
    return create_shape_prior(model_cfg) if kind == "shape_prior" else create_model(model_cfg)


def load_model(folder: str | Path, kind: str | None = None) -> tuple[nn.Module, Config]:
    """Build the network a checkpoint folder describes and load its weights (never unpickles)."""
    folder = Path(folder)
    found, config, _ = read_checkpoint_config(folder)
    if kind is not None and found != kind:
        raise CheckpointError(f"{folder}: expected a '{kind}' checkpoint, found '{found}'")
    model = build_untrained(found, config)
    load_state(model, load_tensors(folder / WEIGHTS_NAME), str(folder / WEIGHTS_NAME))
    return model, config
