"""Depth completion on a user's own frame: `DepthCompleter.from_pretrained(...).complete(rgb, raw, mask, K)`.

The frame goes to the network the way the checkpoint was trained (`aispo.preprocess`, the `model.input` of its
config: one resize keeping the aspect, padding); the output is cropped and resized back to the input's
resolution once and composed there: pixels the sensor measured outside the object mask keep the sensor's
value, the mask and the holes take the network's depth.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from . import preprocess
from .checkpoint import CheckpointError, load_model, read_checkpoint_config
from .config import InputConfig
from .geometry import backproject
from .inputs import check_frame
from .runtime import cpu_has_amx


@dataclass
class Completion:
    depth: np.ndarray  # (H, W) float32 metres
    points: np.ndarray | None = None  # (N, 3) float32 camera-frame metres, for pixels with depth > 0
    colors: np.ndarray | None = None  # (N, 3) uint8


def _resolve(dir_or_hub_id: str | Path) -> Path:
    """A local checkpoint folder, or a Hugging Face Hub repo id downloaded through huggingface_hub."""
    path = Path(dir_or_hub_id)
    if path.is_dir():
        return path
    text = str(dir_or_hub_id)
    if path.exists() or text.startswith((".", "/")) or text.count("/") != 1:
        raise CheckpointError(f"checkpoint folder not found: {path}")
    from huggingface_hub import snapshot_download
    from huggingface_hub.errors import HfHubHTTPError, LocalEntryNotFoundError

    try:
        return Path(snapshot_download(text, allow_patterns=["config.json", "model.safetensors", "model.onnx", "*.md"]))
    except (LocalEntryNotFoundError, HfHubHTTPError, OSError) as err:
        raise CheckpointError(
            f"'{text}' is not a local folder and could not be fetched from the Hugging Face Hub "
            f"(offline or unknown repo?): {err}") from None


BACKENDS = ("torch", "onnxruntime")


class DepthCompleter:
    """`model`: the PyTorch network, or anything called like it (`aispo.export.OnnxNetwork`)."""

    def __init__(self, model: nn.Module, input_spec: InputConfig, device: str = "cpu", bf16: bool | None = None):
        self.model = model.eval().to(device) if isinstance(model, nn.Module) else model
        self.device = device
        self.input_spec = input_spec
        # bf16 autocast is ~2-3x faster on CPUs with AMX and on recent GPUs; off elsewhere.
        if bf16 is None:
            bf16 = device.startswith("cuda") or cpu_has_amx()
        self.bf16 = bf16

    @classmethod
    def from_pretrained(cls, dir_or_hub_id: str | Path, device: str = "cpu", bf16: bool | None = None,
                        backend: str = "torch") -> DepthCompleter:
        """A checkpoint folder or Hub id. backend "onnxruntime": the folder's model.onnx (`aispo export`) on
        ONNX Runtime's CPU provider, in float32, fed by the same preprocessing."""
        if backend not in BACKENDS:
            raise ValueError(f"backend: expected one of {BACKENDS}, got {backend!r}")
        folder = _resolve(dir_or_hub_id)
        if backend == "onnxruntime":
            from .export import ONNX_NAME, OnnxNetwork

            kind, config, _ = read_checkpoint_config(folder)
            if kind != "aispo":
                raise CheckpointError(f"{folder}: a '{kind}' checkpoint, not a depth-completion model")
            if device != "cpu":
                raise ValueError(f"backend 'onnxruntime' runs on the CPU here, got device {device!r}")
            return cls(OnnxNetwork(folder / ONNX_NAME), config.model.input, "cpu", bf16=False)
        model, config = load_model(folder, kind="aispo")
        return cls(model, config.model.input, device, bf16)

    @torch.inference_mode()
    def predict(self, rgb: np.ndarray, raw_depth: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """The network's depth at the input resolution, (H, W) float32 metres."""
        inputs = preprocess.to_network(rgb, raw_depth, mask, self.input_spec)
        args, kwargs = inputs.arguments()
        args = [t.to(self.device) for t in args]
        kwargs = {k: t.to(self.device) for k, t in kwargs.items()}
        with torch.autocast(device_type=self.device.split(":")[0], dtype=torch.bfloat16, enabled=self.bf16):
            out = self.model(*args, **kwargs)
        return preprocess.from_network(out, inputs.layout)

    def complete(self, rgb: np.ndarray, raw_depth: np.ndarray, mask: np.ndarray | None = None,
                 K: np.ndarray | None = None, keep_measured: bool = True) -> Completion:
        """rgb (H, W, 3) uint8; raw_depth (H, W) float metres, 0 = missing; mask (H, W) of the glass or metal
        objects (bool, 0/1, 0/255, soft: the rules of `aispo.inputs.check_mask`; None: an empty mask);
        K (3, 3) at this resolution -> `Completion`. Bad input raises `aispo.inputs.InputError`."""
        rgb, raw, mask = check_frame(rgb, raw_depth, mask)
        if mask is None:
            mask = np.zeros(raw.shape, bool)
        network = self.predict(rgb, raw, mask)
        depth = np.where((raw > 0) & ~mask, raw, network).astype(np.float32) if keep_measured else network
        result = Completion(depth=depth)
        if K is not None:
            result.points, result.colors = backproject(depth, K, rgb)
        return result
