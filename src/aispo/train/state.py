"""Resumable training state without pickle.

A run folder holds `checkpoints/step-XXXXXXXX/` folders, each with
    model.safetensors       the weights
    optimizer.safetensors   AdamW moments, keyed by parameter name
    state.json              step, epoch, scheduler, optimizer hyper-parameters, python/numpy RNG, stage
    rng.safetensors         torch's CPU (and CUDA) generator state
    ema.safetensors         the moving average of the weights, when the run keeps one (`train.ema_decay`)
and a file `checkpoints/latest` naming the newest complete one. A folder is written fully before `latest` is
renamed onto it, so a kill at any moment leaves `latest` pointing at a checkpoint that loads.
"""

from __future__ import annotations

import json
import random
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from .. import atomic
from ..checkpoint import CheckpointError, load_state, load_tensors, save_tensors

KEEP = 2  # complete checkpoints kept on disk
EMA_NAME = "ema.safetensors"


def _optimizer_tensors(optimizer: torch.optim.Optimizer, names: dict[int, str]) -> dict[str, torch.Tensor]:
    tensors = {}
    for group in optimizer.param_groups:
        for p in group["params"]:
            for key, value in optimizer.state.get(p, {}).items():
                value = value if isinstance(value, torch.Tensor) else torch.tensor(value)
                tensors[f"{names[id(p)]}::{key}"] = value
    return tensors


def _load_optimizer_tensors(optimizer: torch.optim.Optimizer, names: dict[int, str],
                            tensors: dict[str, torch.Tensor]) -> None:
    for group in optimizer.param_groups:
        for p in group["params"]:
            prefix = f"{names[id(p)]}::"
            state = {k[len(prefix):]: v.to(p.device) for k, v in tensors.items() if k.startswith(prefix)}
            if state:
                optimizer.state[p] = state


def save_training_state(run: Path, model: nn.Module, optimizer: torch.optim.Optimizer,
                        scheduler: torch.optim.lr_scheduler.LRScheduler, info: dict[str, Any],
                        ema: nn.Module | None = None) -> Path:
    """Write a complete checkpoint of the training state (with the weights' moving average `ema`, if any);
    return its folder."""
    root = run / "checkpoints"
    root.mkdir(parents=True, exist_ok=True)
    folder = root / f"step-{info['step']:08d}"
    with atomic.output_set(folder) as tmp:
        _write_state(tmp, model, optimizer, scheduler, info)
        if ema is not None:
            save_tensors(tmp / EMA_NAME, ema.state_dict())
    atomic.write_text(root / "latest", folder.name + "\n")
    for old in sorted(root.glob("step-*"))[:-KEEP]:
        shutil.rmtree(old, ignore_errors=True)
    return folder


def _write_state(tmp: Path, model: nn.Module, optimizer: torch.optim.Optimizer,
                 scheduler: torch.optim.lr_scheduler.LRScheduler, info: dict[str, Any]) -> None:
    names = {id(p): n for n, p in model.named_parameters()}
    save_tensors(tmp / "model.safetensors", model.state_dict())
    save_tensors(tmp / "optimizer.safetensors", _optimizer_tensors(optimizer, names))
    rng = {"torch_cpu": torch.get_rng_state()}
    if torch.cuda.is_available():
        rng.update({f"torch_cuda_{i}": s for i, s in enumerate(torch.cuda.get_rng_state_all())})
    save_tensors(tmp / "rng.safetensors", rng)
    np_state = np.random.get_state(legacy=False)
    py_state = random.getstate()
    state = dict(info)
    state.update({
        "scheduler": scheduler.state_dict(),
        "param_groups": [{k: v for k, v in g.items() if k != "params"} for g in optimizer.param_groups],
        "numpy_rng": np_state,
        "python_rng": [py_state[0], list(py_state[1]), py_state[2]],
    })
    (tmp / "state.json").write_text(json.dumps(state, indent=1, default=_json_default))


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.integer | np.floating):
        return value.item()
    raise TypeError(f"cannot store {type(value).__name__} in state.json")


def latest_checkpoint(run: Path) -> Path | None:
    pointer = run / "checkpoints" / "latest"
    if not pointer.is_file():
        return None
    folder = run / "checkpoints" / pointer.read_text().strip()
    if not (folder / "state.json").is_file():
        raise CheckpointError(f"{pointer} names {folder.name}, which is incomplete or missing")
    return folder


def checkpoint_at(run: Path, step: int | None = None) -> Path:
    """The run's checkpoint folder of `step` (None: the newest complete one), with an error that lists the steps
    on disk (only the last few are kept)."""
    if step is None:
        folder = latest_checkpoint(run)
        if folder is None:
            raise CheckpointError(f"{run}: no checkpoint yet (expected {run / 'checkpoints' / 'latest'})")
        return folder
    folder = run / "checkpoints" / f"step-{step:08d}"
    if not (folder / "state.json").is_file():
        kept = sorted(int(f.name.removeprefix("step-")) for f in (run / "checkpoints").glob("step-*")
                      if (f / "state.json").is_file())
        raise CheckpointError(f"{run}: no complete checkpoint of step {step}; on disk: {kept or 'none'}")
    return folder


def snapshot_weights(folder: Path) -> tuple[dict[str, torch.Tensor], str]:
    """The weights a run exports, as its checkpoint `folder` holds them: the moving average when the run keeps
    one, else the trained weights; and which of the two."""
    if (folder / EMA_NAME).is_file():
        return load_tensors(folder / EMA_NAME), "moving average"
    return load_tensors(folder / "model.safetensors"), "trained"


def load_training_state(folder: Path, model: nn.Module, optimizer: torch.optim.Optimizer,
                        scheduler: torch.optim.lr_scheduler.LRScheduler,
                        ema: nn.Module | None = None) -> dict[str, Any]:
    """Restore everything `save_training_state` wrote (into `ema` too, when the run keeps a moving average);
    return the info dict (step, epoch, ...)."""
    try:
        state = json.loads((folder / "state.json").read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise CheckpointError(f"{folder / 'state.json'}: unreadable: {err}") from None
    load_state(model, load_tensors(folder / "model.safetensors"), str(folder / "model.safetensors"))
    if ema is not None:
        if not (folder / EMA_NAME).is_file():
            raise CheckpointError(f"{folder}: no {EMA_NAME}, but the run's config keeps a moving average of the "
                                  f"weights (train.ema_decay); this checkpoint was not written by this run")
        load_state(ema, load_tensors(folder / EMA_NAME), str(folder / EMA_NAME))
    names = {id(p): n for n, p in model.named_parameters()}
    _load_optimizer_tensors(optimizer, names, load_tensors(folder / "optimizer.safetensors"))
    for group, saved in zip(optimizer.param_groups, state["param_groups"]):
        group.update(saved)
    scheduler.load_state_dict(state["scheduler"])
    rng = load_tensors(folder / "rng.safetensors")
    torch.set_rng_state(rng["torch_cpu"])
    if torch.cuda.is_available():
        cuda = [rng[k] for k in sorted(rng) if k.startswith("torch_cuda_")]
        if len(cuda) == torch.cuda.device_count():
            torch.cuda.set_rng_state_all(cuda)
    np_state = state["numpy_rng"]
    np_state["state"]["key"] = np.asarray(np_state["state"]["key"], dtype=np.uint32)
    np.random.set_state(np_state)
    py = state["python_rng"]
    random.setstate((py[0], tuple(py[1]), py[2]))
    return state
