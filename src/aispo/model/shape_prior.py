"""Shape-prior autoencoder (paper Sec. "Affine-Invariant Shape Prior", stage 1).

Encoder ε: a ViT on RGB + object mask (4 channels). Decoder D: ViT blocks, then a linear patch un-embedding to
one channel, an affine-invariant depth of the objects only (background 0). After stage 1 the decoder is
dropped and ε's intermediate features feed the fusion of the full model.
"""

from __future__ import annotations

import torch
from timm.layers import resample_abs_pos_embed
from timm.models.vision_transformer import Block, VisionTransformer
from torch import nn

from ..config import ViTConfig
from ..validation import as_float_mask, check_image
from .encoders import normalize_rgb
from .precision import keep_float32, run_in_float32


class ShapePriorEncoder(nn.Module):
    """ε: RGB + mask -> ViT tokens on a (H/patch, W/patch) grid (any multiple of the patch)."""

    def __init__(self, cfg: ViTConfig, input_size: tuple[int, int] = (256, 256)):
        super().__init__()
        self.cfg = cfg
        self.out_indices = tuple(cfg.out_indices)
        self.vit = VisionTransformer(
            img_size=tuple(input_size),
            dynamic_img_size=True,
            patch_size=cfg.patch_size,
            in_chans=4,
            num_classes=0,
            global_pool="",
            class_token=False,
            embed_dim=cfg.embed_dim,
            depth=cfg.depth,
            num_heads=cfg.num_heads,
        )
        self.embed_dim = cfg.embed_dim
        self.grid = tuple(s // cfg.patch_size for s in input_size)  # at the training size

    def _inputs(self, rgb: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        check_image("rgb", rgb, channels=3, multiple=self.cfg.patch_size)
        check_image("mask", mask, channels=1, size=rgb.shape[-2:], batch=rgb.shape[0], allow_bool=True)
        # The mask enters centred on zero, like the normalised RGB channels.
        return torch.cat([normalize_rgb(rgb), as_float_mask("mask", mask) * 2 - 1], dim=1)

    def forward_features(self, rgb: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Tokens of the last block after the final norm, `(B, N, C)`."""
        return self.vit.forward_features(self._inputs(rgb, mask))

    def forward_intermediates(self, rgb: torch.Tensor, mask: torch.Tensor) -> list[torch.Tensor]:
        """The features of blocks `out_indices`, each `(B, C, H/patch, W/patch)`."""
        return self.vit.forward_intermediates(
            self._inputs(rgb, mask),
            indices=list(self.out_indices),
            norm=True,
            output_fmt="NCHW",
            intermediates_only=True,
        )

    def forward(self, rgb: torch.Tensor, mask: torch.Tensor) -> list[torch.Tensor]:
        return self.forward_intermediates(rgb, mask)


class ShapePriorDecoder(nn.Module):
    """D: ViT blocks on the encoder tokens, then a linear map from each token to its patch of depth."""

    def __init__(self, embed_dim: int, depth: int, num_heads: int, patch_size: int, grid: tuple[int, int]):
        super().__init__()
        self.patch_size = patch_size
        self.grid = tuple(grid)
        self.pos_embed = nn.Parameter(torch.zeros(1, self.grid[0] * self.grid[1], embed_dim))
        nn.init.trunc_normal_(self.pos_embed, std=0.02)
        self.blocks = nn.Sequential(*[Block(embed_dim, num_heads) for _ in range(depth)])
        self.norm = nn.LayerNorm(embed_dim)
        self.unembed = keep_float32(nn.Linear(embed_dim, patch_size * patch_size))

    def forward(self, tokens: torch.Tensor, grid: tuple[int, int]) -> torch.Tensor:
        """`(B, gh*gw, C)` tokens of a (gh, gw) grid -> `(B, 1, gh*patch, gw*patch)` affine-invariant depth."""
        gh, gw = grid
        pos = self.pos_embed
        if (gh, gw) != self.grid:
            pos = resample_abs_pos_embed(pos, (gh, gw), self.grid, num_prefix_tokens=0)
        x = run_in_float32(self.unembed, self.norm(self.blocks(tokens + pos)))
        b, p = x.shape[0], self.patch_size
        # (B, gh*gw, p*p) -> (B, 1, gh*p, gw*p)
        return x.reshape(b, gh, gw, p, p).permute(0, 1, 3, 2, 4).reshape(b, 1, gh * p, gw * p)


class ShapePriorAutoencoder(nn.Module):
    """Stage 1 of AISPO: ε and D. `encode()` gives the four feature maps that stage 2 uses."""

    def __init__(self, encoder: ViTConfig, decoder_depth: int, input_size: tuple[int, int]):
        super().__init__()
        cfg = encoder
        self.encoder = ShapePriorEncoder(cfg, input_size)
        self.decoder = ShapePriorDecoder(cfg.embed_dim, decoder_depth, cfg.num_heads, cfg.patch_size,
                                         self.encoder.grid)

    def encode(self, rgb: torch.Tensor, mask: torch.Tensor) -> list[torch.Tensor]:
        return self.encoder.forward_intermediates(rgb, mask)

    def forward_features(self, rgb: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        return self.encoder.forward_features(rgb, mask)

    def forward_intermediates(self, rgb: torch.Tensor, mask: torch.Tensor) -> list[torch.Tensor]:
        return self.encode(rgb, mask)

    def forward(self, rgb: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """`(B, 3, H, W)` RGB in [0, 1] and `(B, 1, H, W)` mask -> `(B, 1, H, W)` unaligned shape depth."""
        grid = (rgb.shape[-2] // self.encoder.cfg.patch_size, rgb.shape[-1] // self.encoder.cfg.patch_size)
        return self.decoder(self.forward_features(rgb, mask), grid)
