"""Output layers in float32 under bf16 autocast.

bf16 keeps 8 bits of mantissa: a depth of 1-2 m is representable only in steps of 4-8 mm, the size of the
errors this project measures, and the shape prior's small within-object variations vanish in the rounding.
The last layer of every depth head therefore runs in float32 (a small conv; the rest stays in bf16).
"""

from __future__ import annotations

import torch
from torch import nn


def run_in_float32(layer: nn.Module, x: torch.Tensor) -> torch.Tensor:
    """`layer(x)` with autocast off and `x` cast to float32: the result is float32 on every device."""
    with torch.autocast(device_type=x.device.type, enabled=False):
        return layer(x.float())
