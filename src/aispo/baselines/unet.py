"""The learned baseline of the comparison tables: a small RGB-D U-Net in the spirit of DFNet (TransCG).

Like DFNet it sees RGB + depth, normalises the depth per image and re-injects the (downsampled) depth at
every encoder scale; unlike DFNet it uses plain conv blocks. It also sees the object mask, as AISPO does,
so the comparison is about the architecture. Same `forward(rgb, raw_depth, mask)` as `AISPO`, trained by the
same loop, loss and data.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from ..model.hole_fill import base_of_correction, corrected, start_near_zero
from ..model.precision import keep_float32, run_in_float32
from ..validation import check_image, check_metric_depth


def _block(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=1), nn.GroupNorm(8 if cout % 8 == 0 else 1, cout), nn.GELU(),
        nn.Conv2d(cout, cout, 3, padding=1), nn.GroupNorm(8 if cout % 8 == 0 else 1, cout), nn.GELU(),
    )


class DepthUNet(nn.Module):
    def __init__(self, channels: tuple[int, ...] = (24, 48, 96, 192, 256), max_depth: float = 3.0,
                 output: str = "metric", fill: str = "push_pull"):
        super().__init__()
        self.max_depth = max_depth
        self.output = output
        self.fill = fill  # the config's input.fill: where a fill_residual output's base comes from
        self.down = nn.ModuleList()
        cin = 3 + 1 + 1 + 1  # rgb, normalised depth, validity, mask
        for i, c in enumerate(channels):
            self.down.append(_block(cin if i == 0 else channels[i - 1] + 1, c))  # +1: depth re-injected
        self.up = nn.ModuleList(_block(channels[i + 1] + channels[i], channels[i])
                                for i in reversed(range(len(channels) - 1)))
        self.head = keep_float32(nn.Conv2d(channels[0], 1, 1))
        if output == "fill_residual":  # as AISPO's decoder: start at the hole fill
            start_near_zero(self.head)
        self.to(memory_format=torch.channels_last)  # as the DPT head: oneDNN's convolutions are faster so

    def forward(self, rgb: torch.Tensor, raw_depth: torch.Tensor, mask: torch.Tensor | None = None,
                fill: torch.Tensor | None = None) -> torch.Tensor:
        """(B, 3, H, W) RGB in [0, 1], (B, 1, H, W) metres, (B, 1, H, W) mask [, (B, 1, H, W) hole fill where
        the input pipeline computes it] -> (B, 1, H, W) metres."""
        check_image("rgb", rgb, channels=3)
        check_image("raw_depth", raw_depth, channels=1, size=rgb.shape[-2:], batch=rgb.shape[0])
        check_metric_depth("raw_depth", raw_depth)
        mask = torch.zeros_like(raw_depth) if mask is None else mask.float()
        valid = (raw_depth > 0).float()
        # DFNet's per-image min-max normalisation of the valid depth
        big = torch.where(valid > 0, raw_depth, torch.full_like(raw_depth, float("inf")))
        lo = big.flatten(1).amin(dim=1).clamp(max=self.max_depth).view(-1, 1, 1, 1)
        hi = raw_depth.flatten(1).amax(dim=1).view(-1, 1, 1, 1)
        depth = torch.where(valid > 0, (raw_depth - lo) / (hi - lo).clamp_min(1e-3), torch.zeros_like(raw_depth))
        x = torch.cat([rgb * 2 - 1, depth, valid, mask * 2 - 1], dim=1).contiguous(memory_format=torch.channels_last)
        skips = []
        for i, block in enumerate(self.down):
            if i > 0:
                x = F.max_pool2d(x, 2)
                x = torch.cat([x, F.interpolate(depth, size=x.shape[-2:], mode="nearest")], dim=1)
            x = block(x)
            skips.append(x)
        for block, skip in zip(self.up, reversed(skips[:-1])):
            x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
            x = block(torch.cat([x, skip], dim=1))
        out = run_in_float32(self.head, x)
        if self.output == "fill_residual":
            return corrected(base_of_correction(raw_depth, mask, fill, self.fill), out, self.max_depth)
        return torch.sigmoid(out) * self.max_depth

    output_names = ("depth",)

    def inference(self, rgb: torch.Tensor, raw_depth: torch.Tensor, mask: torch.Tensor | None = None,
                  fill: torch.Tensor | None = None) -> tuple[torch.Tensor]:
        """The outputs `output_names` names (the backends' and the ONNX export's one interface)."""
        return (self(rgb, raw_depth, mask, fill),)

    @classmethod
    def from_config(cls, cfg) -> DepthUNet:
        """From a `UNetConfig`."""
        return cls(cfg.channels, cfg.max_depth, cfg.output, cfg.input.fill)

    def count_parameters(self) -> dict[str, int]:
        total = sum(p.numel() for p in self.parameters())
        return {"total": total, "trainable": total}
