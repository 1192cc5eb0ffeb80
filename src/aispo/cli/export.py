"""`aispo export`: a checkpoint as ONNX (dynamic height and width) for ONNX Runtime and other runtimes.

    aispo export --checkpoint DIR --out ONNX_DIR
    aispo complete ... --checkpoint ONNX_DIR --backend onnxruntime
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--checkpoint", default=None,
                        help="model folder, bundled model name or Hugging Face Hub id (default: aispo-tiny-synth)")
    parser.add_argument("--out", required=True, type=Path, help="folder for model.onnx and its config.json")
    parser.add_argument("--opset", type=int, default=18, help="ONNX opset (default 18)")


def run(args: argparse.Namespace) -> int:
    import time

    from ..bundled import bundled
    from ..export import export_onnx
    from ..infer import resolve_checkpoint

    checkpoint = resolve_checkpoint(args.checkpoint) if args.checkpoint else bundled("aispo-tiny-synth")
    start = time.perf_counter()
    path = export_onnx(checkpoint, args.out, opset=args.opset)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB) from {checkpoint} in {time.perf_counter() - start:.0f} s")
    return 0


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "export", add_arguments=add_arguments, run=run,
                help_text="export a checkpoint to ONNX (dynamic input size) for --backend onnxruntime")
