"""A checkpoint as an ONNX model, and an ONNX Runtime session that stands in for the PyTorch network.

    aispo export --checkpoint DIR --out ONNX_DIR            # ONNX_DIR/model.onnx + ONNX_DIR/config.json
    DepthCompleter.from_pretrained(ONNX_DIR, backend="onnxruntime")   # aispo.backends.OnnxNetwork

The graph takes the network's own inputs (`rgb`, `raw_depth`, `mask`, and `fill` for a model whose
`input.takes_fill`) at any height and width that are multiples of `input.multiple` (dynamic axes), so
`aispo.preprocess` feeds it exactly as it feeds the PyTorch model; batch 1. The folder keeps the checkpoint's
`config.json`, so an exported model is run the way it was trained. Needs the `onnx` extra.
"""

from __future__ import annotations

import shutil
from contextlib import contextmanager
from pathlib import Path

import torch
from torch import nn

from . import atomic
from .backends import ONNX_NAME
from .checkpoint import CONFIG_NAME, CheckpointError, load_model, read_checkpoint_config
from .model.encoders import set_fused_window_attention

EXPORTED_KINDS = ("aispo", "segmenter")


class _Inference(nn.Module):
    """The network's `inference` (its named outputs: depth [, confidence], or logits) as the graph's forward."""

    def __init__(self, model: nn.Module):
        super().__init__()
        self.model = model

    def forward(self, rgb: torch.Tensor, raw_depth: torch.Tensor, mask: torch.Tensor | None = None,
                fill: torch.Tensor | None = None) -> tuple[torch.Tensor, ...]:
        extra = {name: x for name, x in (("mask", mask), ("fill", fill)) if x is not None}
        return self.model.inference(rgb, raw_depth, **extra)

def _example_inputs(size: tuple[int, int], names: tuple[str, ...]) -> dict[str, torch.Tensor]:
    h, w = size
    g = torch.Generator().manual_seed(0)
    raw = 0.4 + 0.6 * torch.rand(1, 1, h, w, generator=g)
    mask = torch.zeros(1, 1, h, w)
    mask[..., h // 3: h // 2, w // 3: w // 2] = 1
    example = {"rgb": torch.rand(1, 3, h, w, generator=g), "raw_depth": raw, "mask": mask, "fill": raw.clone()}
    return {name: example[name] for name in names}


@contextmanager
def _unfused_window_attention(model: nn.Module):
    """timm's Swin window attention on the fused kernel (TIMM_FUSED_ATTN=2, or `set_fused_window_attention`)
    with a float mask does not decompose for ONNX; the explicit path computes the same attention."""
    changed = set_fused_window_attention(model, False)
    try:
        yield
    finally:
        for m in changed:
            m.fused_attn = True


def export_onnx(checkpoint: str | Path, out: str | Path, opset: int = 18) -> Path:
    """Export the checkpoint folder's network (a completion network or the segmenter) to `out`/model.onnx with
    dynamic height and width; copies the config next to it. Returns the .onnx path. Written atomically: `out`
    holds the old export or the new."""
    checkpoint, out = Path(checkpoint), Path(out)
    kind, _, _ = read_checkpoint_config(checkpoint)
    if kind not in EXPORTED_KINDS:
        raise CheckpointError(f"{checkpoint}: a '{kind}' checkpoint; only {list(EXPORTED_KINDS)} models are exported")
    model, config = load_model(checkpoint)
    model.eval()
    spec = config.model.input
    names = ("rgb", "raw_depth") if kind == "segmenter" else \
        ("rgb", "raw_depth", "mask") + (("fill",) if spec.takes_fill else ())
    side = torch.export.Dim
    h = spec.multiple * side("h_blocks", min=2, max=4096 // spec.multiple)
    w = spec.multiple * side("w_blocks", min=2, max=4096 // spec.multiple)
    dims = {2: h, 3: w}
    example = _example_inputs(tuple(spec.size), names)
    dynamic = dict.fromkeys(names, dims)
    out.mkdir(parents=True, exist_ok=True)
    path = out / ONNX_NAME
    with _unfused_window_attention(model), atomic.writing(path) as tmp:
        program = torch.onnx.export(_Inference(model).eval(), (), kwargs=example, dynamo=True, dynamic_shapes=dynamic,
                                    input_names=list(names), output_names=list(model.output_names),
                                    opset_version=opset,
                                    verbose=False)
        program.save(str(tmp))
    if out.resolve() != checkpoint.resolve():  # exported into the checkpoint folder itself: nothing to copy
        with atomic.writing(out / CONFIG_NAME) as tmp:
            shutil.copyfile(checkpoint / CONFIG_NAME, tmp)
    return path
