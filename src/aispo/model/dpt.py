"""φ: the DPT decoder (Ranftl et al.; the layout of Depth Anything V2's head), metric output.

Four fused token maps on one grid g are reassembled to g*4, g*2, g, g/2 (1/4 ... 1/32 of a 256 px input at
g = 16), refined coarse-to-fine by RefineNet fusion blocks, and a small conv head predicts at the input resolution
either `sigmoid(x) * max_depth` (output "metric", the paper's), or a correction added to a hole fill of the raw
depth (output "fill_residual", zero at initialisation), clamped to [0, max_depth] either way. With `confidence`, a
second small head on the same (detached) features gives each pixel the logit of "this depth is within 5 % of the
truth", at the input resolution or (`confidence_resolution="half"`) on the half-resolution map, upsampled.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from .hole_fill import corrected, start_near_zero
from .precision import keep_float32, run_in_float32


class ResidualConvUnit(nn.Module):
    def __init__(self, features: int):
        super().__init__()
        self.conv1 = nn.Conv2d(features, features, 3, padding=1)
        self.conv2 = nn.Conv2d(features, features, 3, padding=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.conv2(F.relu(self.conv1(F.relu(x))))


class FusionStage(nn.Module):
    """RefineNet fusion: add the skip (after a residual unit), refine, upsample to `size`, 1x1 conv."""

    def __init__(self, features: int, has_skip: bool = True):
        super().__init__()
        # The coarsest stage has nothing to fuse: it gets no skip unit (it would never see a gradient).
        self.skip_unit = ResidualConvUnit(features) if has_skip else None
        self.refine_unit = ResidualConvUnit(features)
        self.out_conv = nn.Conv2d(features, features, 1)

    def forward(self, x: torch.Tensor, skip: torch.Tensor | None, size: tuple[int, int]) -> torch.Tensor:
        if self.skip_unit is not None:
            x = x + self.skip_unit(skip)
        x = self.refine_unit(x)
        x = F.interpolate(x, size=size, mode="bilinear", align_corners=True)
        return self.out_conv(x)


def _reassemble(channels: int, level: int) -> nn.Module:
    """Resample level 0..3 of the token grid by x4, x2, x1, x1/2."""
    if level == 0:
        return nn.ConvTranspose2d(channels, channels, kernel_size=4, stride=4)
    if level == 1:
        return nn.ConvTranspose2d(channels, channels, kernel_size=2, stride=2)
    if level == 2:
        return nn.Identity()
    return nn.Conv2d(channels, channels, kernel_size=3, stride=2, padding=1)


class DPTHead(nn.Module):
    def __init__(self, in_dim: int, branch_channels: tuple[int, ...] = (256, 512, 1024, 1024),
                 features: int = 192, max_depth: float = 3.0, output: str = "metric", confidence: bool = False,
                 confidence_resolution: str = "full"):
        super().__init__()
        self.confidence_resolution = confidence_resolution
        self.max_depth = max_depth
        self.output = output
        self.project = nn.ModuleList(nn.Conv2d(in_dim, c, 1) for c in branch_channels)
        self.reassemble = nn.ModuleList(_reassemble(c, i) for i, c in enumerate(branch_channels))
        self.to_features = nn.ModuleList(nn.Conv2d(c, features, 3, padding=1, bias=False)
                                         for c in branch_channels)
        n = len(branch_channels)
        self.fusion = nn.ModuleList(FusionStage(features, has_skip=i < n - 1) for i in range(n))
        self.head_conv = nn.Conv2d(features, features // 2, 3, padding=1)
        self.head = nn.Sequential(
            nn.Conv2d(features // 2, 32, 3, padding=1), nn.ReLU(inplace=True), nn.Conv2d(32, 1, 1)
        )
        if output == "fill_residual":
            start_near_zero(keep_float32(self.head[-1]))
        else:
            keep_float32(self.head)
        self.confidence_head = nn.Sequential(
            nn.Conv2d(features // 2, 16, 3, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(16, 16, 3, padding=1), nn.ReLU(inplace=True), keep_float32(nn.Conv2d(16, 1, 1)),
        ) if confidence else None
        # Channels-last weights keep every conv output channels-last (PyTorch follows the weight's format):
        # oneDNN's convolutions run 3-4x faster so on CPU, and use tensor cores on GPU; the values are the same.
        self.to(memory_format=torch.channels_last)

    def forward(self, levels: list[torch.Tensor], out_size: tuple[int, int], fill: torch.Tensor | None = None,
                with_confidence: bool = False) -> torch.Tensor | tuple[torch.Tensor, torch.Tensor]:
        """Four `(B, C, gh, gw)` maps (and for "fill_residual" the `(B, 1, *out_size)` fill) -> `(B, 1,
        *out_size)` depth in metres; with `with_confidence` also the `(B, 1, *out_size)` confidence logits."""
        levels = [x.contiguous(memory_format=torch.channels_last) for x in levels]
        feats = [conv(resample(proj(x))) for x, proj, resample, conv
                 in zip(levels, self.project, self.reassemble, self.to_features)]
        # Coarse to fine: level 3 (1/32) up to level 0 (1/4), then x2 once more.
        x = self.fusion[3](feats[3], None, feats[2].shape[-2:])
        x = self.fusion[2](x, feats[2], feats[1].shape[-2:])
        x = self.fusion[1](x, feats[1], feats[0].shape[-2:])
        x = self.fusion[0](x, feats[0], tuple(2 * s for s in feats[0].shape[-2:]))
        half = self.head_conv(x)
        x = F.interpolate(half, size=out_size, mode="bilinear", align_corners=True)
        if self.output == "fill_residual":
            # A correction of a few centimetres needs no float32 before its last layer; the full-resolution
            # 3x3 conv is the decoder's largest, ~4x faster in bf16 on AMX. Its output adds to the fill in float32.
            depth = corrected(fill, run_in_float32(self.head[-1], self.head[:-1](x)), self.max_depth).contiguous()
        else:
            depth = (torch.sigmoid(run_in_float32(self.head, x)) * self.max_depth).contiguous()
        if not with_confidence:
            return depth
        if self.confidence_head is None:
            raise ValueError("with_confidence: this decoder was built without a confidence head "
                             "(model.decoder.confidence: false)")
        # Detached: the confidence learns to judge the depth, never to bend it.
        at = half if self.confidence_resolution == "half" else x
        logits = run_in_float32(self.confidence_head[-1], self.confidence_head[:-1](at.detach()))
        if self.confidence_resolution == "half":
            logits = F.interpolate(logits, size=out_size, mode="bilinear", align_corners=True)
        return depth, logits.contiguous()
