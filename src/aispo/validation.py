"""Input checks shared by the model, the losses and the metrics: every error names the argument and its shape."""

from __future__ import annotations

import torch

from .config import MAX_PLAUSIBLE_DEPTH_M


def _tracing() -> bool:
    """True while torch.compile, torch.export or the ONNX exporter trace the model: a compiled or exported
    graph cannot branch on tensor values, so the value checks (finite, range, mask values) are left to the
    caller there (`aispo.inputs` checks every frame before it reaches any backend); shapes are still checked."""
    return torch.compiler.is_compiling() or torch.jit.is_tracing()


def check_image(
    name: str,
    x: object,
    channels: int | None = None,
    size: tuple[int, int] | None = None,
    batch: int | None = None,
    allow_bool: bool = False,
    multiple: int | None = None,
) -> torch.Tensor:
    """Check that `x` is a finite `(B, C, H, W)` tensor; return it unchanged."""
    if not isinstance(x, torch.Tensor):
        raise ValueError(f"{name}: expected a torch.Tensor of shape (B, C, H, W), got {type(x).__name__}")
    expected = f"(B, {channels if channels is not None else 'C'}, H, W)"
    if x.ndim != 4:
        raise ValueError(f"{name}: expected shape {expected}, got {tuple(x.shape)}")
    if channels is not None and x.shape[1] != channels:
        raise ValueError(f"{name}: expected {channels} channel(s) {expected}, got shape {tuple(x.shape)}")
    if size is not None and tuple(x.shape[-2:]) != tuple(size):
        raise ValueError(f"{name}: expected spatial size {tuple(size)}, got shape {tuple(x.shape)}")
    if multiple is not None and (x.shape[-2] % multiple or x.shape[-1] % multiple):
        raise ValueError(f"{name}: height and width must be multiples of {multiple} (pad the frame: "
                         f"aispo.preprocess.to_network), got shape {tuple(x.shape)}")
    if batch is not None and x.shape[0] != batch:
        raise ValueError(f"{name}: expected batch size {batch}, got shape {tuple(x.shape)}")
    if x.dtype == torch.bool:
        if not allow_bool:
            raise ValueError(f"{name}: expected a floating-point tensor, got dtype torch.bool")
        return x
    if not x.is_floating_point():
        raise ValueError(f"{name}: expected a floating-point tensor, got dtype {x.dtype}")
    if not _tracing() and not torch.isfinite(x).all():
        bad = int((~torch.isfinite(x)).sum())
        raise ValueError(f"{name}: contains {bad} NaN/inf value(s) in shape {tuple(x.shape)}")
    return x


def check_metric_depth(name: str, depth: torch.Tensor) -> torch.Tensor:
    """Depth must be metres, non-negative (0 = missing) and in a range a camera can report."""
    if _tracing():
        return depth
    if (depth < 0).any():
        raise ValueError(f"{name}: depth must be >= 0 metres (0 = missing), min is {float(depth.min()):.4g}")
    top = float(depth.max()) if depth.numel() else 0.0
    if top > MAX_PLAUSIBLE_DEPTH_M:
        raise ValueError(
            f"{name}: max depth {top:.4g} looks like millimetres; depth must be in metres "
            f"(divide a RealSense uint16 image by 1000)"
        )
    return depth


def as_float_mask(name: str, mask: torch.Tensor) -> torch.Tensor:
    """A bool or {0, 1} mask as float; other values are an error."""
    if mask.dtype == torch.bool:
        return mask.float()
    if not _tracing() and not ((mask == 0) | (mask == 1)).all():
        raise ValueError(f"{name}: a mask must be bool or hold only 0 and 1, got values in "
                         f"[{float(mask.min()):.4g}, {float(mask.max()):.4g}]")
    return mask.float()
