"""A hole fill of the raw depth: what the decoder's `fill_residual` output corrects.

Push-pull interpolation (Gortler et al., "The Lumigraph", 1996): average the measured pixels down an image
pyramid, weighted by how many of them each cell holds ("pull"), then fill every hole from the next coarser
level, blending where a cell is only partly measured ("push"). Measured pixels keep their value; a hole takes
a smooth blend of the depth around it, much as OpenCV's inpainting does, but in a few pooling steps of plain
tensor code (batched, on any device, exportable to ONNX).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F


def push_pull_fill(depth: torch.Tensor, known: torch.Tensor) -> torch.Tensor:
    """depth `(B, 1, H, W)` metres, known `(B, 1, H, W)` bool (the pixels to trust) -> `(B, 1, H, W)` with
    every other pixel filled from its surroundings. An image with no known pixel stays 0."""
    if depth.ndim != 4 or depth.shape[1] != 1 or known.shape != depth.shape:
        raise ValueError(f"push_pull_fill: expected depth and known of one shape (B, 1, H, W), got "
                         f"{tuple(depth.shape)} and {tuple(known.shape)}")
    weight = known.to(depth.dtype)
    levels = [(depth * weight, weight)]
    while min(levels[-1][1].shape[-2:]) > 1:
        value, weight = levels[-1]
        # Sums over 2 x 2 cells (ceil: odd sizes keep their last row/column).
        levels.append((F.avg_pool2d(value, 2, ceil_mode=True) * 4, F.avg_pool2d(weight, 2, ceil_mode=True) * 4))
    value, weight = levels[-1]
    filled = value / weight.clamp_min(1e-6)
    for value, weight in reversed(levels[:-1]):
        coarse = F.interpolate(filled, size=value.shape[-2:], mode="bilinear", align_corners=False)
        trust = weight.clamp(max=1.0)  # a cell with one or more measured pixels is its own average
        filled = trust * (value / weight.clamp_min(1e-6)) + (1 - trust) * coarse
    return filled


def fill_of_raw_depth(raw_depth: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """The fill a `fill_residual` head corrects: glass and metal pixels of the raw depth are wrong more often
    than not, so only the measured pixels outside the mask are trusted."""
    known = raw_depth > 0
    if mask is not None:
        known = known & ~(mask > 0.5)
    return push_pull_fill(raw_depth.float(), known)


def base_of_correction(raw_depth: torch.Tensor, mask: torch.Tensor | None, fill: torch.Tensor | None,
                       kind: str) -> torch.Tensor:
    """What a `fill_residual` output adds its correction to: the given `fill` `(B, 1, H, W)` (a model whose
    `input.fill` is one of the inpaintings gets it from the input pipeline), or for "push_pull" the fill
    computed here."""
    if fill is not None:
        if fill.shape != raw_depth.shape:
            raise ValueError(f"fill: expected the raw depth's shape {tuple(raw_depth.shape)}, got {tuple(fill.shape)}")
        return fill
    if kind != "push_pull":
        raise ValueError(f"fill: this model corrects an inpainting of the raw depth (model.input.fill: {kind}); "
                         "pass fill= as aispo.preprocess.to_network or the data loader computes it")
    return fill_of_raw_depth(raw_depth, mask)


def start_near_zero(layer: torch.nn.Conv2d) -> None:
    """Initialise a head's last layer so the correction starts within ~1 mm of the fill: tiny weights rather
    than zeros, so that gradients reach every layer from the first step."""
    torch.nn.init.normal_(layer.weight, std=1e-4)
    torch.nn.init.zeros_(layer.bias)


def corrected(fill: torch.Tensor, correction: torch.Tensor, max_depth: float) -> torch.Tensor:
    return (fill.float() + correction).clamp(0.0, max_depth)
