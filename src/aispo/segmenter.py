"""Which pixels are transparent and which specular, from RGB and raw depth: the mask for completion without one.

Both inputs carry evidence: a depth camera loses or corrupts depth on glass and metal (holes, depth that
jumps to the table behind), and RGB shows refraction and highlights. A small U-Net (BatchNorm, channels-last
convolutions) sees RGB, the per-image normalised raw depth and its validity,
and predicts two logits per pixel: transparent, specular. The mask a completion uses is their union.

The numpy-side predictor is `aispo.segment.MaskPredictor`.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from .validation import check_image, check_metric_depth

CLASSES = ("transparent", "specular")


def _stage(cin: int, cout: int, stride: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride=stride, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
    )


class MaterialSegmenter(nn.Module):
    """`forward(rgb (B, 3, H, W) in [0, 1], raw_depth (B, 1, H, W) metres)` -> logits `(B, 2, H, W)`
    (transparent, specular). H and W must be multiples of 2 ** len(channels)."""

    def __init__(self, channels: tuple[int, ...] = (24, 48, 96, 192), max_depth: float = 3.0):
        super().__init__()
        self.max_depth = max_depth
        self.stride = 2 ** len(channels)
        cin = 3 + 1 + 1  # rgb, normalised depth, validity
        # Every stage halves the resolution, the first too: the logits come at 1/2 and are upsampled once
        # (masks are smooth at that scale; a full-resolution first stage would be half the cost alone).
        self.down = nn.ModuleList(_stage(cin if i == 0 else channels[i - 1], c, 2) for i, c in enumerate(channels))
        self.up = nn.ModuleList(_stage(channels[i + 1] + channels[i], channels[i], 1)
                                for i in reversed(range(len(channels) - 1)))
        self.head = nn.Conv2d(channels[0], len(CLASSES), 1)
        self.to(memory_format=torch.channels_last)

    def _inputs(self, rgb: torch.Tensor, raw_depth: torch.Tensor) -> torch.Tensor:
        valid = (raw_depth > 0).float()
        # Depth relative to the frame's mean valid depth: the cue is a hole or a step, not the distance.
        mean = (raw_depth * valid).sum(dim=(1, 2, 3)) / valid.sum(dim=(1, 2, 3)).clamp_min(1)
        scale = torch.where(mean > 0, mean, torch.ones_like(mean)).view(-1, 1, 1, 1)
        depth = torch.where(valid > 0, raw_depth / scale - 1, torch.zeros_like(raw_depth))
        return torch.cat([rgb * 2 - 1, depth.clamp(-1, 1), valid], dim=1).contiguous(memory_format=torch.channels_last)

    def forward(self, rgb: torch.Tensor, raw_depth: torch.Tensor) -> torch.Tensor:
        check_image("rgb", rgb, channels=3, multiple=self.stride)
        check_image("raw_depth", raw_depth, channels=1, size=rgb.shape[-2:], batch=rgb.shape[0])
        check_metric_depth("raw_depth", raw_depth)
        x = self._inputs(rgb, raw_depth)
        skips = []
        for stage in self.down:
            x = stage(x)
            skips.append(x)
        for stage, skip in zip(self.up, reversed(skips[:-1])):
            x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
            x = stage(torch.cat([x, skip], dim=1))
        logits = self.head(x).float()
        return F.interpolate(logits, size=rgb.shape[-2:], mode="bilinear", align_corners=False)

    output_names = ("logits",)

    def inference(self, rgb: torch.Tensor, raw_depth: torch.Tensor) -> tuple[torch.Tensor]:
        """The outputs `output_names` names (the backends' and the ONNX export's one interface)."""
        return (self(rgb, raw_depth),)

    @classmethod
    def from_config(cls, cfg) -> MaterialSegmenter:
        """From a `SegmenterConfig`."""
        return cls(tuple(cfg.channels), cfg.max_depth)

    def count_parameters(self) -> dict[str, int]:
        total = sum(p.numel() for p in self.parameters())
        return {"total": total, "trainable": total}


def material_targets(instances: torch.Tensor, materials: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """`(B, 1, H, W)` instance ids, `(B, K)` material codes per id (`data.loader`: DREDS's codes, 2 transparent,
    3 specular) and the `(B, 1, H, W)` mask -> `(B, 2, H, W)` float {0, 1} targets (transparent, specular).
    A frame without material codes (a format with a mask only) has its mask as transparent."""
    ids = instances.flatten(1).clamp(0, materials.shape[1] - 1)
    codes = torch.gather(materials, 1, ids).view_as(instances)
    targets = torch.cat([codes == 2, codes == 3], dim=1).float()
    unlabelled = (materials.amax(dim=1) == 0).view(-1, 1, 1, 1)
    mask_only = torch.cat([mask.float(), torch.zeros_like(mask, dtype=torch.float32)], dim=1)
    return torch.where(unlabelled, mask_only, targets)


def segmentation_loss(logits: torch.Tensor, target: torch.Tensor) -> dict[str, torch.Tensor]:
    """Binary cross-entropy plus soft Dice per class: the Dice term keeps small objects from vanishing in a
    frame that is mostly background."""
    bce = F.binary_cross_entropy_with_logits(logits, target)
    prob = torch.sigmoid(logits)
    inter = (prob * target).sum(dim=(2, 3))
    dice = 1 - (2 * inter + 1) / (prob.sum(dim=(2, 3)) + target.sum(dim=(2, 3)) + 1)
    return {"loss": bce + dice.mean(), "bce": bce.detach(), "dice": dice.mean().detach()}
