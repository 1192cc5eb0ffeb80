"""The two timm encoders of the full model: φ (DINOv2 ViT on RGB) and ψ (Swin on raw depth).

Both are created through `timm.create_model`, so `pretrained=True` fetches the public weights and a local
`.safetensors` file goes through timm's own loader (position-embedding resampling, 3 -> 1 input channel
folding) exactly like a hub download.
"""

from __future__ import annotations

from pathlib import Path

import timm
import torch
from torch import nn

from ..config import SwinConfig, ViTConfig

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def normalize_rgb(rgb: torch.Tensor) -> torch.Tensor:
    """`(B, 3, H, W)` in [0, 1] -> ImageNet-normalised."""
    mean = rgb.new_tensor(IMAGENET_MEAN).view(1, 3, 1, 1)
    std = rgb.new_tensor(IMAGENET_STD).view(1, 3, 1, 1)
    return (rgb - mean) / std


def set_fused_window_attention(model: nn.Module, fused: bool) -> list[nn.Module]:
    """Switch every timm Swin window attention in `model` to PyTorch's fused kernel (`fused=True`:
    `scaled_dot_product_attention` with the relative-position bias and shift mask as its `attn_mask`) or to timm's
    explicit softmax path (the same attention; the ONNX exporter needs it). Returns the modules switched."""
    switched = [m for m in model.modules()
                if type(m).__name__ == "WindowAttention" and hasattr(m, "fused_attn") and m.fused_attn != fused]
    for module in switched:
        module.fused_attn = fused
    return switched


def _pretrained_kwargs(pretrained: bool, weights: str | None) -> dict:
    """timm's pretrained loader, pointed at a local file instead of the hub when `weights` is given."""
    if weights is None:
        return {"pretrained": pretrained}
    path = Path(weights)
    if not path.is_file():
        raise FileNotFoundError(f"encoder weights file not found: {path}")
    if path.suffix != ".safetensors":
        raise ValueError(f"encoder weights must be a .safetensors file (no pickles), got {path}")
    return {"pretrained": True, "pretrained_cfg_overlay": {"file": str(path)}}


class RGBEncoder(nn.Module):
    """φ: DINOv2 (timm `vit_base_patch14_dinov2`), features of blocks `out_indices` as `(B, C, h, w)`."""

    timm_name = "vit_base_patch14_dinov2.lvd142m"

    def __init__(self, cfg: ViTConfig, input_size: tuple[int, int] = (256, 256), pretrained: bool = False,
                 weights: str | None = None):
        super().__init__()
        self.out_indices = tuple(cfg.out_indices)
        # Patch 14 divides neither 240, 256 nor 320: timm pads the image to the next multiple of 14
        # (dynamic_img_pad) rather than resizing it a second time, and resamples the position embeddings
        # (made for the input_size // 14 grid) to the grid of each input.
        kwargs = _pretrained_kwargs(pretrained, weights)
        self.vit = timm.create_model(
            self.timm_name,
            img_size=tuple(input_size),
            dynamic_img_size=True,
            dynamic_img_pad=True,
            patch_size=cfg.patch_size,
            embed_dim=cfg.embed_dim,
            depth=cfg.depth,
            num_heads=cfg.num_heads,
            num_classes=0,
            **kwargs,
        )
        self.embed_dim = cfg.embed_dim

    def forward_intermediates(self, rgb: torch.Tensor) -> list[torch.Tensor]:
        return self.vit.forward_intermediates(
            normalize_rgb(rgb), indices=list(self.out_indices), norm=True, output_fmt="NCHW",
            intermediates_only=True,
        )

    def forward(self, rgb: torch.Tensor) -> list[torch.Tensor]:
        return self.forward_intermediates(rgb)


class DepthEncoder(nn.Module):
    """ψ: Swin on the raw depth (and, as `cfg.inputs` lists, the hole fill and the object mask); the outputs of
    its four stages as `(B, C_i, H/4/2^i, W/4/2^i)`."""

    timm_name = "swin_base_patch4_window7_224.ms_in22k_ft_in1k"

    def __init__(self, cfg: SwinConfig, input_size: tuple[int, int] = (256, 256), max_depth: float = 3.0,
                 pretrained: bool = False, weights: str | None = None):
        super().__init__()
        self.max_depth = max_depth
        kwargs = _pretrained_kwargs(pretrained, weights)
        self.swin = timm.create_model(
            self.timm_name,
            in_chans=len(cfg.inputs),
            img_size=tuple(input_size),
            strict_img_size=False,  # any size: timm pads windows and odd stages
            patch_size=cfg.patch_size,
            window_size=cfg.window_size,
            embed_dim=cfg.embed_dim,
            depths=tuple(cfg.depths),
            num_heads=tuple(cfg.num_heads),
            drop_path_rate=cfg.drop_path_rate,
            num_classes=0,
            **kwargs,
        )
        # Swin's window attention stays on timm's explicit path (its default unless TIMM_FUSED_ATTN=2): with
        # 7 x 7 windows and a float mask, PyTorch's fused kernel was no faster on a 2-core CPU, the paper preset
        # slower in bf16 (benchmarks/window_attention.py, session 35).
        self.channels = [cfg.embed_dim * 2**i for i in range(len(cfg.depths))]
        self.inputs = tuple(cfg.inputs)

    def _inputs(self, raw_depth: torch.Tensor, fill: torch.Tensor | None,
                mask: torch.Tensor | None) -> torch.Tensor:
        # Metres scaled to about [0, 1]; missing pixels stay exactly 0.
        channels = {"raw": lambda: raw_depth / self.max_depth,
                    "fill": lambda: _required(fill, "fill") / self.max_depth,
                    "mask": lambda: _required(mask, "mask").to(raw_depth.dtype)}
        return torch.cat([channels[name]() for name in self.inputs], dim=1)

    def forward_intermediates(self, raw_depth: torch.Tensor, fill: torch.Tensor | None = None,
                              mask: torch.Tensor | None = None) -> list[torch.Tensor]:
        """raw_depth `(B, 1, H, W)` metres; fill `(B, 1, H, W)` metres and mask `(B, 1, H, W)` when `inputs`
        names them."""
        return self.swin.forward_intermediates(
            # norm=True applies Swin's final LayerNorm to the last stage, as its classifier would see it.
            self._inputs(raw_depth, fill, mask), indices=len(self.channels), norm=True, output_fmt="NCHW",
            intermediates_only=True,
        )

    def forward(self, raw_depth: torch.Tensor, fill: torch.Tensor | None = None,
                mask: torch.Tensor | None = None) -> list[torch.Tensor]:
        return self.forward_intermediates(raw_depth, fill, mask)


def _required(x: torch.Tensor | None, name: str) -> torch.Tensor:
    if x is None:
        raise ValueError(f"DepthEncoder: this encoder reads the {name} (depth_encoder.inputs), none was given")
    return x
