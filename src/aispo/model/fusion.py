"""Γ: cross-attention fusion of the shape, RGB and depth features, one block per level.

Per level i (paper Sec. "Cross-Attention based Feature Fusion"):
    H  = LayerNorm(Attn(Q = F_s, K = V = F_c) + F_s)
    H' = LayerNorm(Attn(Q = H,   K = V = F_d) + F_d)
    Hi = LayerNorm(FFN(H') + H')
The residuals add tensors from different streams, so every stream is first projected to the fusion width and
resampled to one token grid, one token per `stride` input pixels (the shape-prior grid: 16 x 16 at 256 px,
15 x 20 at 240 x 320).

Ablations change the wiring, not the class: without RGB the first attention is skipped; without the shape prior
the RGB tokens are the queries; with raw depth alone the depth tokens attend to themselves.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def average_pool_to(feature: torch.Tensor, grid: tuple[int, int]) -> torch.Tensor:
    """`(B, C, h, w)` -> `(B, C, gh, gw)`: `F.adaptive_avg_pool2d(feature, grid)` written as two products with
    averaging matrices, the same numbers to float rounding. The ONNX exporter writes adaptive pooling whose sizes
    need not divide (the RGB encoder's 19 x 19 patches onto a 16 x 16 grid; any size with a dynamic input) as
    per-cell index arithmetic (GatherND, Where, Gather) that ONNX Runtime runs slowly; this form exports as
    two MatMuls."""
    rows = _averaging_matrix(feature.shape[-2], grid[0], feature)
    cols = _averaging_matrix(feature.shape[-1], grid[1], feature)
    return rows @ feature @ cols.transpose(0, 1)


def _averaging_matrix(size: int, cells: int, like: torch.Tensor) -> torch.Tensor:
    """`(cells, size)`: row i averages the inputs adaptive pooling gives cell i, [floor(i * size / cells),
    ceil((i + 1) * size / cells))."""
    i = torch.arange(cells, device=like.device)
    start = torch.div(i * size, cells, rounding_mode="floor")
    end = torch.div((i + 1) * size + cells - 1, cells, rounding_mode="floor")
    j = torch.arange(size, device=like.device)
    inside = (j[None, :] >= start[:, None]) & (j[None, :] < end[:, None])
    return inside.to(like.dtype) / (end - start)[:, None].to(like.dtype)


class CrossAttention(nn.Module):
    """Multi-head attention of `query` tokens over `context` tokens, both `(B, N, C)`."""

    def __init__(self, dim: int, num_heads: int):
        super().__init__()
        if dim % num_heads:
            raise ValueError(f"fusion dim {dim} is not divisible by num_heads {num_heads}")
        self.num_heads = num_heads
        self.q = nn.Linear(dim, dim)
        self.kv = nn.Linear(dim, 2 * dim)
        self.proj = nn.Linear(dim, dim)

    def forward(self, query: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        b, n, c = query.shape
        h = self.num_heads
        q = self.q(query).view(b, n, h, c // h).transpose(1, 2)
        k, v = self.kv(context).view(b, context.shape[1], 2, h, c // h).permute(2, 0, 3, 1, 4)
        out = F.scaled_dot_product_attention(q, k, v)
        return self.proj(out.transpose(1, 2).reshape(b, n, c))


class FusionBlock(nn.Module):
    """One level of Γ: (shape -> RGB) cross-attention, (-> depth) cross-attention, FFN."""

    def __init__(self, dim: int, num_heads: int, mlp_ratio: float = 4.0, use_rgb: bool = True,
                 use_shape_prior: bool = True):
        super().__init__()
        self.use_rgb = use_rgb
        self.use_shape_prior = use_shape_prior
        # The RGB attention exists only when both RGB and shape are used (otherwise RGB, if any, is the query).
        if use_rgb and use_shape_prior:
            self.attn_rgb = CrossAttention(dim, num_heads)
            self.norm_rgb = nn.LayerNorm(dim)
        self.attn_depth = CrossAttention(dim, num_heads)
        self.norm_depth = nn.LayerNorm(dim)
        hidden = int(dim * mlp_ratio)
        self.ffn = nn.Sequential(nn.Linear(dim, hidden), nn.GELU(), nn.Linear(hidden, dim))
        self.norm_ffn = nn.LayerNorm(dim)

    def forward(self, depth: torch.Tensor, rgb: torch.Tensor | None = None,
                shape: torch.Tensor | None = None) -> torch.Tensor:
        """Token tensors `(B, N, C)` on one grid -> fused tokens `(B, N, C)`."""
        if self.use_shape_prior:
            query = shape
            if self.use_rgb:
                query = self.norm_rgb(self.attn_rgb(query, rgb) + shape)
        elif self.use_rgb:
            query = rgb
        else:
            query = depth
        x = self.norm_depth(self.attn_depth(query, depth) + depth)
        return self.norm_ffn(self.ffn(x) + x)


class HierarchicalFusion(nn.Module):
    """Γ over four levels: project + resample each stream, then one `FusionBlock` per level."""

    def __init__(self, depth_channels: list[int], rgb_channels: list[int] | None,
                 shape_channels: list[int] | None, dim: int = 1024, num_heads: int = 8,
                 mlp_ratio: float = 4.0, stride: int = 16):
        super().__init__()
        self.stride = stride
        self.use_rgb = rgb_channels is not None
        self.use_shape_prior = shape_channels is not None
        self.proj_depth = nn.ModuleList(nn.Conv2d(c, dim, 1) for c in depth_channels)
        if self.use_rgb:
            self.proj_rgb = nn.ModuleList(nn.Conv2d(c, dim, 1) for c in rgb_channels)
        if self.use_shape_prior:
            self.proj_shape = nn.ModuleList(nn.Conv2d(c, dim, 1) for c in shape_channels)
        self.blocks = nn.ModuleList(
            FusionBlock(dim, num_heads, mlp_ratio, self.use_rgb, self.use_shape_prior)
            for _ in depth_channels
        )

    def grid(self, input_size: tuple[int, int]) -> tuple[int, int]:
        """The token grid (gh, gw) for an input of (H, W) pixels."""
        return input_size[0] // self.stride, input_size[1] // self.stride

    @staticmethod
    def _tokens(proj: nn.Module, feature: torch.Tensor, grid: tuple[int, int]) -> torch.Tensor:
        """`(B, C, h, w)` -> `(B, gh*gw, dim)`: resample to the fusion grid, then project.

        Resampling first keeps the 1x1 projection cheap on the finest Swin stage; finer maps are
        average-pooled (no aliasing), coarser ones upsampled bilinearly.
        """
        if feature.shape[-2] > grid[0] or feature.shape[-1] > grid[1]:
            feature = average_pool_to(feature, grid)
        if tuple(feature.shape[-2:]) != grid:
            feature = F.interpolate(feature, size=grid, mode="bilinear", align_corners=False)
        return proj(feature).flatten(2).transpose(1, 2)

    def forward(self, depth: list[torch.Tensor], input_size: tuple[int, int], rgb: list[torch.Tensor] | None = None,
                shape: list[torch.Tensor] | None = None) -> list[torch.Tensor]:
        """Four feature maps per stream, for an input of `input_size` (H, W) -> four fused maps
        `(B, dim, H/stride, W/stride)`."""
        grid = self.grid(input_size)
        fused = []
        for level, block in enumerate(self.blocks):
            d = self._tokens(self.proj_depth[level], depth[level], grid)
            c = self._tokens(self.proj_rgb[level], rgb[level], grid) if self.use_rgb else None
            s = self._tokens(self.proj_shape[level], shape[level], grid) if self.use_shape_prior else None
            h = block(d, rgb=c, shape=s)
            fused.append(h.transpose(1, 2).reshape(h.shape[0], -1, *grid))
        return fused
