"""Options that several commands share (`aispo complete`, `live`, `segment`): the output set, the backend,
SAM 2. Kept apart from the commands so none of them imports another."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of the written output set (`aispo complete` and `aispo live`)."""
    from . import positive_float

    parser.add_argument("--max-depth", type=positive_float, default=None, metavar="M",
                        help="workspace limit in metres: farther depth is written as 0 and left out of the cloud")
    parser.add_argument("--min-confidence", type=probability, default=None, metavar="P",
                        help="leave pixels whose confidence is below P (0..1) out of the point cloud (models "
                             "with a confidence head; the depth maps keep every pixel)")
    parser.add_argument("--no-preview", action="store_true",
                        help="skip preview.png (the slowest output, ~0.4 s a frame): for long batches")


def add_flip_average_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--flip-average", action="store_true",
                        help="also complete the mirrored frame and average the two (twice the network time; "
                             "a few %% lower error, docs/results.md)")


def probability(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {value}")
    return value


def output_options(args: argparse.Namespace) -> dict:
    return {"max_depth": args.max_depth, "min_confidence": args.min_confidence, "with_preview": not args.no_preview}


def resolve_backend(requested: str, checkpoint: str | Path, device: str = "cpu") -> str:
    """The backend `--backend auto` stands for: ONNX Runtime on the CPU when the checkpoint folder has a
    model.onnx and onnxruntime is installed (both run float32 on a CPU, and ONNX Runtime is the faster of the two
    there: `benchmarks/batch_fps.py`; a single frame also skips PyTorch's ~4 s import), else PyTorch."""
    import importlib.util

    from ..backends import ONNX_NAME

    if requested != "auto":
        return requested
    exported = (Path(checkpoint) / ONNX_NAME).is_file() and importlib.util.find_spec("onnxruntime") is not None
    return "onnxruntime" if exported and device == "cpu" else "torch"


def add_sam2_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sam2", type=Path, metavar="WEIGHTS",
                        help="outline the segmenter's objects again with SAM 2 from these weights (.pt as Meta "
                             "publishes them, or .safetensors; the sam2 extra), one box prompt per object")
    parser.add_argument("--sam2-config", default=None, help="SAM 2 size (tiny, small, base_plus, large) or config "
                                                            "path in the sam2 package (default: from the file name)")
