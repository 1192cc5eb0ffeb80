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


def add_inference_arguments(parser: argparse.ArgumentParser, single_frames: bool = False) -> None:
    """How the network runs: test-time flip averaging and the support-plane cap, and PyTorch's faster paths for
    streams. `single_frames`: a command whose user waits for each frame's result (`aispo complete`, `aispo
    serve`), where both are on by default; off for camera streams, where flipping would halve the frame rate."""
    parser.add_argument("--flip-average", action=argparse.BooleanOptionalAction, default=single_frames,
                        help="also complete the mirrored frame and average the two (and, without --mask, the "
                             "two masks' probabilities): twice the network time, a lower mean MAE on every real "
                             "and synthetic set measured (docs/results.md; default: %(default)s)")
    parser.add_argument("--support-plane", action=argparse.BooleanOptionalAction, default=single_frames,
                        help="cap each object that touches the dominant plane of the measured depth (the table) "
                             "at that plane; 10-50 ms a frame, lower object MAE on the real and synthetic sets "
                             "measured (docs/results.md; default: %(default)s)")
    parser.add_argument("--compile", action="store_true",
                        help="PyTorch through torch.compile: one to two minutes of compiling on the first frame, "
                             "then ~10-15 %% faster per frame on a 2-core CPU (benchmarks/compile_modes.py); for "
                             "streams of one frame size (implies --backend torch)")
    parser.add_argument("--bf16", action="store_true",
                        help="PyTorch in bf16: ~1.4x faster on a CPU with native bf16 (amx_bf16, avx512_bf16), "
                             "~10x slower on one without; outputs differ by bf16 rounding (implies --backend torch)")


def open_completer(args: argparse.Namespace, segmenter):
    """The `DepthCompleter` a command's options name (--checkpoint, default the bundled model; --backend,
    --device, and those of `add_inference_arguments`) with `segmenter` for frames without a mask.
    Returns (completer, checkpoint)."""
    import sys

    from ..bundled import bundled
    from ..infer import DepthCompleter

    checkpoint = args.checkpoint or str(bundled("aispo-tiny-synth"))
    torch_only = [name for name in ("compile", "bf16") if getattr(args, name)]
    if torch_only and args.backend == "onnxruntime":
        raise ValueError(f"--{torch_only[0]} runs PyTorch; it cannot be combined with --backend onnxruntime")
    backend = "torch" if torch_only else resolve_backend(args.backend, checkpoint, args.device)
    if args.bf16 and args.device == "cpu":
        from ..runtime import cpu_bf16_instructions

        if not cpu_bf16_instructions():
            print("aispo: note: this CPU has no native bf16 (amx_bf16 or avx512_bf16): --bf16 is emulated and "
                  "slower than float32 here", file=sys.stderr)
    completer = DepthCompleter.from_pretrained(checkpoint, device=args.device, backend=backend,
                                               bf16=True if args.bf16 else None,
                                               segmenter=segmenter, flip_average=args.flip_average,
                                               compile=args.compile, support_plane=args.support_plane)
    return completer, checkpoint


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


def segmenter_option(args: argparse.Namespace):
    """The mask predictor `--segmenter` (and `--sam2`) name for DepthCompleter.from_pretrained: "bundled", a
    folder, a SAM 2 refiner of one, or None for "none"."""
    segmenter = None if args.segmenter == "none" else args.segmenter
    if getattr(args, "sam2", None) is None:
        return segmenter
    from ..infer import load_segmenter
    from ..sam2_adapter import Sam2Error, Sam2MaskRefiner

    base = load_segmenter(segmenter, args.device, flip_average=args.flip_average)
    if base is None:
        raise Sam2Error("--sam2 takes its box prompts from the segmenter's mask; this install has no segmenter "
                        "(or --segmenter none was given)")
    return Sam2MaskRefiner.from_files(args.sam2, base, args.sam2_config, args.device)
