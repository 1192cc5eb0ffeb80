"""Output layers in float32 under bf16 autocast.

bf16 keeps 8 bits of mantissa: a depth of 1-2 m is representable only in steps of 4-8 mm, the size of the
errors this project measures, and the shape prior's small within-object variations vanish in the rounding.
The last layer of every depth head therefore runs in float32 (a small conv; the rest stays in bf16).

For inference, `cast_for_bf16` stores the other layers' weights in bf16 once: autocast otherwise casts every
float32 weight to bf16 again on every call (on this CPU 16-27 % of the paper preset's forward, 4-6 % of the
tiny one's: `benchmarks/weight_cast.py`). The numbers are the same, since autocast would run those layers on the
same rounded weights.
"""

from __future__ import annotations

import torch
from torch import nn

_CAST_LAYERS = (nn.Linear, nn.Conv2d, nn.ConvTranspose2d)


def keep_float32(module: nn.Module) -> nn.Module:
    """Mark `module` and its children as layers that `run_in_float32` runs: `cast_for_bf16` leaves them float32."""
    for layer in module.modules():
        layer.keeps_float32 = True
    return module


def cast_for_bf16(model: nn.Module) -> nn.Module:
    """Store the weights of `model`'s linear and convolution layers in bf16, in place, except those marked by
    `keep_float32`; returns `model`. For inference under bf16 autocast only: the model can no longer run
    without autocast, nor be trained."""
    for layer in model.modules():
        if isinstance(layer, _CAST_LAYERS) and not getattr(layer, "keeps_float32", False):
            layer.to(torch.bfloat16)
    return model


def run_in_float32(layer: nn.Module, x: torch.Tensor) -> torch.Tensor:
    """`layer(x)` with autocast off and `x` cast to float32: the result is float32 on every device. `layer` must
    be marked by `keep_float32` where it is built."""
    with torch.autocast(device_type=x.device.type, enabled=False):
        return layer(x.float())
