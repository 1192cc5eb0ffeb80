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
from .checkpoint import CheckpointError, load_model
from .config import InputConfig
from .geometry import backproject
from .runtime import cpu_has_amx
from .validation import MAX_PLAUSIBLE_DEPTH_M


@dataclass
class Completion:
    depth: np.ndarray  # (H, W) float32 metres
    points: np.ndarray | None = None  # (N, 3) float32 camera-frame metres, for pixels with depth > 0
    colors: np.ndarray | None = None  # (N, 3) uint8
    network_depth: np.ndarray | None = None  # (H, W) float32: the network's own output, upsampled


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
        return Path(snapshot_download(text, allow_patterns=["config.json", "model.safetensors", "*.md"]))
    except (LocalEntryNotFoundError, HfHubHTTPError, OSError) as err:
        raise CheckpointError(
            f"'{text}' is not a local folder and could not be fetched from the Hugging Face Hub "
            f"(offline or unknown repo?): {err}") from None


class DepthCompleter:
    def __init__(self, model: nn.Module, input_spec: InputConfig, device: str = "cpu", bf16: bool | None = None):
        self.model = model.eval().to(device)
        self.device = device
        self.input_spec = input_spec
        # bf16 autocast is ~2-3x faster on CPUs with AMX and on recent GPUs; off elsewhere.
        if bf16 is None:
            bf16 = device.startswith("cuda") or cpu_has_amx()
        self.bf16 = bf16

    @classmethod
    def from_pretrained(cls, dir_or_hub_id: str | Path, device: str = "cpu", bf16: bool | None = None):
        model, config = load_model(_resolve(dir_or_hub_id), kind="aispo")
        return cls(model, config.model.input, device, bf16)

    @torch.inference_mode()
    def predict(self, rgb: np.ndarray, raw_depth: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """The network's depth at the input resolution, (H, W) float32 metres."""
        inputs = preprocess.to_network(rgb, raw_depth, mask, self.input_spec)
        args = [t.to(self.device) for t in (inputs.rgb, inputs.raw_depth, inputs.mask)]
        with torch.autocast(device_type=self.device.split(":")[0], dtype=torch.bfloat16, enabled=self.bf16):
            out = self.model(*args)
        return preprocess.from_network(out, inputs.layout)

    def complete(self, rgb: np.ndarray, raw_depth: np.ndarray, mask: np.ndarray | None = None,
                 K: np.ndarray | None = None, keep_measured: bool = True) -> Completion:
        """rgb (H, W, 3) uint8; raw_depth (H, W) float metres, 0 = missing; mask (H, W) bool of the glass or
        metal objects (None: an empty mask); K (3, 3) at this resolution -> `Completion`."""
        rgb, raw, mask = check_frame(rgb, raw_depth, mask)
        network = self.predict(rgb, raw, mask)
        depth = np.where((raw > 0) & ~mask, raw, network).astype(np.float32) if keep_measured else network
        result = Completion(depth=depth, network_depth=network)
        if K is not None:
            result.points, result.colors = backproject(depth, K, rgb)
        return result


def check_frame(rgb, raw_depth, mask) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate one frame's arrays; returns (rgb uint8, raw float32 metres, mask bool)."""
    rgb = np.asarray(rgb)
    raw = np.asarray(raw_depth)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"rgb: expected (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
    if raw.ndim != 2:
        raise ValueError(f"raw_depth: expected (H, W), got shape {raw.shape}")
    if raw.shape != rgb.shape[:2]:
        raise ValueError(f"raw_depth is {raw.shape[1]}x{raw.shape[0]} but rgb is {rgb.shape[1]}x{rgb.shape[0]}; "
                         f"align the depth to the colour image first")
    raw = raw.astype(np.float32)
    if not np.isfinite(raw).all():
        raise ValueError("raw_depth: contains NaN/inf; use 0 for missing depth")
    if raw.max(initial=0) > MAX_PLAUSIBLE_DEPTH_M:
        raise ValueError(f"raw_depth: max {raw.max():.1f} looks like millimetres; depth must be in metres "
                         f"(pass --depth-scale 0.001 for a RealSense uint16 PNG)")
    if (raw < 0).any():
        raise ValueError("raw_depth: negative values; depth must be >= 0 metres (0 = missing)")
    if mask is None:
        mask = np.zeros(raw.shape, bool)
    mask = np.asarray(mask)
    if mask.shape != raw.shape:
        raise ValueError(f"mask is {mask.shape[1]}x{mask.shape[0]} but the depth is {raw.shape[1]}x{raw.shape[0]}")
    return rgb, raw, mask.astype(bool)

