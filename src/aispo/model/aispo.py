"""The full AISPO network (paper Fig. "Framework Overview", stage 2).

    rgb ──> rgb_encoder (φ, DINOv2, frozen) ──────────┐
    rgb + mask ──> shape_encoder (ε, stage 1, frozen) ─┼─> fusion (Γ) ──> decoder (φ', DPT) ──> depth
    raw depth ──> depth_encoder (ψ, Swin) ────────────┘

`use_rgb` / `use_shape_prior` switch the paper's ablations on the same class: the unused encoders are not
built at all, and the fusion re-wires its queries (see `fusion.py`).
"""

from __future__ import annotations

from pathlib import Path

import torch
from safetensors.torch import load_file
from torch import nn

from ..config import AISPOConfig
from ..validation import check_image, check_metric_depth
from .dpt import DPTHead
from .encoders import DepthEncoder, RGBEncoder
from .fusion import HierarchicalFusion
from .hole_fill import base_of_correction
from .shape_prior import ShapePriorAutoencoder, ShapePriorEncoder


class AISPO(nn.Module):
    def __init__(self, cfg: AISPOConfig):
        super().__init__()
        self.cfg = cfg
        size = cfg.input.size
        self.depth_encoder = DepthEncoder(cfg.depth_encoder, size, cfg.max_depth, cfg.pretrained,
                                          cfg.depth_weights)
        self.rgb_encoder = (RGBEncoder(cfg.rgb_encoder, size, cfg.pretrained, cfg.rgb_weights)
                            if cfg.use_rgb else None)
        self.shape_encoder = (ShapePriorEncoder(cfg.shape_encoder, size) if cfg.use_shape_prior else None)
        n_levels = len(self.depth_encoder.channels)
        self.fusion = HierarchicalFusion(
            depth_channels=self.depth_encoder.channels,
            rgb_channels=[cfg.rgb_encoder.embed_dim] * n_levels if cfg.use_rgb else None,
            shape_channels=[cfg.shape_encoder.embed_dim] * n_levels if cfg.use_shape_prior else None,
            dim=cfg.fusion.dim,
            num_heads=cfg.fusion.num_heads,
            mlp_ratio=cfg.fusion.mlp_ratio,
            stride=cfg.fusion.stride,
        )
        self.decoder = DPTHead(cfg.fusion.dim, cfg.decoder.branch_channels, cfg.decoder.features,
                               cfg.max_depth, cfg.decoder.output, cfg.decoder.confidence,
                               cfg.decoder.confidence_resolution)
        # What `inference` returns, by name: the backends and the ONNX export name the outputs so.
        self.output_names = ("depth", "confidence") if cfg.decoder.confidence else ("depth",)
        self._freeze()

    # -- frozen parts ---------------------------------------------------------------------------------
    def frozen_modules(self) -> list[nn.Module]:
        """The shape-prior encoder always (it is trained in stage 1); the RGB encoder when `freeze_rgb`."""
        frozen = [self.shape_encoder] if self.shape_encoder is not None else []
        if self.rgb_encoder is not None and self.cfg.freeze_rgb:
            frozen.append(self.rgb_encoder)
        return frozen

    def _freeze(self) -> None:
        for module in self.frozen_modules():
            module.requires_grad_(False)

    def train(self, mode: bool = True) -> AISPO:
        super().train(mode)
        for module in self.frozen_modules():
            module.eval()  # frozen encoders keep inference behaviour (no drop-path) while the rest trains
        return self

    def load_shape_prior(self, prior: ShapePriorAutoencoder | dict[str, torch.Tensor] | str | Path) -> None:
        """Copy the stage-1 encoder ε into `shape_encoder` (an autoencoder, its state dict or a file)."""
        if self.shape_encoder is None:
            raise ValueError("this model was built with use_shape_prior=False; it has no shape encoder")
        if isinstance(prior, str | Path):
            prior = load_file(str(prior))
        state = prior.state_dict() if isinstance(prior, nn.Module) else prior
        encoder_state = {k.removeprefix("encoder."): v for k, v in state.items() if k.startswith("encoder.")}
        if not encoder_state:
            raise ValueError("the shape prior holds no 'encoder.*' weights: is it a stage-1 checkpoint?")
        self.shape_encoder.load_state_dict(encoder_state, strict=True)

    # -- forward --------------------------------------------------------------------------------------
    def _check_inputs(self, rgb: torch.Tensor, raw_depth: torch.Tensor,
                      mask: torch.Tensor | None) -> torch.Tensor:
        check_image("rgb", rgb, channels=3, multiple=self.cfg.input.multiple)
        check_image("raw_depth", raw_depth, channels=1, size=rgb.shape[-2:], batch=rgb.shape[0])
        check_metric_depth("raw_depth", raw_depth)
        if mask is None:
            if self.shape_encoder is not None:
                raise ValueError("mask: this model uses the shape prior and needs a (B, 1, H, W) object mask "
                                 "(pass zeros when no object is known)")
            mask = torch.zeros_like(raw_depth)
        check_image("mask", mask, channels=1, size=rgb.shape[-2:], batch=rgb.shape[0], allow_bool=True)
        return mask

    def forward_intermediates(self, rgb: torch.Tensor, raw_depth: torch.Tensor,
                              mask: torch.Tensor | None = None,
                              fill: torch.Tensor | None = None) -> dict[str, list[torch.Tensor]]:
        """The four-level features of every stream and of the fusion, each `(B, C, h, w)`."""
        mask = self._check_inputs(rgb, raw_depth, mask)
        if "fill" in self.depth_encoder.inputs:
            fill = base_of_correction(raw_depth, mask, fill, self.cfg.input.fill)
        out = {"depth": self.depth_encoder(raw_depth, fill, mask)}
        if self.rgb_encoder is not None:
            out["rgb"] = self.rgb_encoder(rgb)
        if self.shape_encoder is not None:
            out["shape"] = self.shape_encoder(rgb, mask)
        out["fused"] = self.fusion(out["depth"], tuple(rgb.shape[-2:]), rgb=out.get("rgb"), shape=out.get("shape"))
        return out

    def forward_features(self, rgb: torch.Tensor, raw_depth: torch.Tensor, mask: torch.Tensor | None = None,
                         fill: torch.Tensor | None = None) -> list[torch.Tensor]:
        return self.forward_intermediates(rgb, raw_depth, mask, fill)["fused"]

    def forward(self, rgb: torch.Tensor, raw_depth: torch.Tensor, mask: torch.Tensor | None = None,
                fill: torch.Tensor | None = None,
                with_confidence: bool = False) -> torch.Tensor | tuple[torch.Tensor, torch.Tensor]:
        """RGB `(B, 3, H, W)` in [0, 1], raw depth `(B, 1, H, W)` metres (0 = missing), mask `(B, 1, H, W)`,
        and where `input.takes_fill` the hole fill `(B, 1, H, W)` metres -> completed depth `(B, 1, H, W)`
        in metres, in [0, max_depth]; with `with_confidence` (a model with `decoder.confidence`) also the
        `(B, 1, H, W)` confidence logits (training uses them; `inference` turns them into probabilities)."""
        if self.cfg.decoder.output == "fill_residual" or "fill" in self.depth_encoder.inputs:
            fill = base_of_correction(raw_depth, mask, fill, self.cfg.input.fill)
        fused = self.forward_features(rgb, raw_depth, mask, fill)
        return self.decoder(fused, out_size=tuple(raw_depth.shape[-2:]), fill=fill, with_confidence=with_confidence)

    def inference(self, rgb: torch.Tensor, raw_depth: torch.Tensor, mask: torch.Tensor | None = None,
                  fill: torch.Tensor | None = None) -> tuple[torch.Tensor, ...]:
        """The outputs `output_names` names: the depth, and with a confidence head the calibrated probability
        `(B, 1, H, W)` in [0, 1] that each pixel's depth is within 5 % of the truth."""
        if self.decoder.confidence_head is None:
            return (self(rgb, raw_depth, mask, fill),)
        depth, logits = self(rgb, raw_depth, mask, fill, with_confidence=True)
        return depth, torch.sigmoid(logits / self.cfg.decoder.confidence_temperature)

    def count_parameters(self) -> dict[str, int]:
        """Parameters per submodule (the names of the paper's figure) and in total."""
        counts = {name: sum(p.numel() for p in module.parameters())
                  for name, module in self.named_children()}
        counts["total"] = sum(p.numel() for p in self.parameters())
        counts["trainable"] = sum(p.numel() for p in self.parameters() if p.requires_grad)
        return counts
