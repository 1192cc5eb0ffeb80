"""`aispo complete`: completed depth, a preview, a point cloud and ROS-friendly files for one RGB-D frame.

    aispo complete --rgb color.png --depth depth.png [--depth-scale 0.001 | --depth-unit mm] [--mask mask.png]
                   [--intrinsics camera.yaml] [--checkpoint DIR] --out DIR
    aispo complete --rgb 'frames/*_color.png' --depth 'frames/*_depth.png' [--mask 'frames/*_mask.png'] --out DIR
    aispo complete --bag session.db3 --out DIR          # a RealSense recording, every frame
    aispo complete --rgb color.mp4 --depth depth.mkv [--intrinsics camera.yaml] --out DIR   # a video pair

Every argument, input file and the output folder is checked before the model is loaded; the outputs are
written as one set (`aispo.outputs`), so --out holds this run's complete set or the previous one's.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .options import (
    add_inference_arguments,
    add_output_arguments,
    add_sam2_arguments,
    open_completer,
    output_options,
    segmenter_option,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..inputs import UNITS
    from . import positive_float

    parser.add_argument("--rgb", type=Path,
                        help="colour image (PNG/JPEG, 8 or 16 bit), a folder / quoted glob of them (batch), or a "
                             "colour video (with a depth video as --depth)")
    parser.add_argument("--bag", type=Path,
                        help="a RealSense recording (.db3 or .bag) instead of --rgb/--depth: every frame, with the "
                             "device's depth scale, alignment and intrinsics (the realsense extra)")
    parser.add_argument("--depth", type=Path,
                        help="raw depth aligned to the colour image: 16-bit PNG (millimetres unless --depth-scale), "
                             "EXR or NPY (metres); a folder / glob for a batch, paired with --rgb in name order; or a "
                             "lossless 16-bit depth video (FFV1 .mkv, see aispo.video) paired frame by frame")
    parser.add_argument("--depth-scale", type=positive_float, default=None,
                        help="metres per unit of an integer depth image (default 0.001: millimetres, RealSense)")
    parser.add_argument("--depth-unit", choices=sorted(UNITS), default=None,
                        help="the unit the depth file holds, stated: skips the plausibility check of its values")
    parser.add_argument("--mask", type=Path,
                        help="mask of the transparent / specular objects: any channel, 0/1, 0/255 or two levels "
                             "(the higher is object); a soft mask is thresholded at 0.5")
    parser.add_argument("--intrinsics", type=Path,
                        help="camera intrinsics: ClearGrasp/OpenCV/ROS camera_info YAML, rs-enumerate-devices txt, "
                             "npy or json")
    parser.add_argument("--checkpoint", default=None,
                        help="checkpoint folder, a bundled model's name (aispo-small-synth: more accurate, "
                             "slower) or a Hugging Face Hub id (default: the bundled aispo-tiny-synth)")
    add_output_arguments(parser)
    parser.add_argument("--segmenter", default="bundled",
                        help="mask predictor for frames without --mask: bundled (default), a segmenter folder, "
                             "or none (only the sensor's holes are filled)")
    add_sam2_arguments(parser)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--backend", choices=("auto", "torch", "onnxruntime"), default="auto",
                        help="onnxruntime: the checkpoint folder's model.onnx (aispo export), CPU, float32; auto "
                             "(default): onnxruntime on the CPU when the folder has a model.onnx (faster per frame "
                             "than PyTorch's float32, and a start-up of ~1 s instead of ~4 s), else torch")
    add_inference_arguments(parser, single_frames=True)
    parser.add_argument("--out", required=True, type=Path, help="output folder (new, empty, or a previous output)")


GLOB_CHARS = "*?["


def is_batch(path: Path) -> bool:
    return path.is_dir() or any(c in str(path) for c in GLOB_CHARS)


def expand(path: Path, what: str) -> list[Path]:
    """The files a folder or glob names, in natural order (frame_2 before frame_10)."""
    import glob
    import re

    from ..inputs import DEPTH_SUFFIXES, IMAGE_SUFFIXES, InputError

    if path.is_dir():
        suffixes = set(IMAGE_SUFFIXES) | set(DEPTH_SUFFIXES) | {".npy"}
        files = [p for p in path.iterdir() if p.is_file() and p.suffix.lower() in suffixes]
    else:
        files = [Path(p) for p in glob.glob(str(path)) if Path(p).is_file()]
    if not files:
        raise InputError(f"{path}: no {what} files there")
    key = lambda p: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", p.name)]  # noqa: E731
    return sorted(files, key=key)


def frame_pairs(args: argparse.Namespace) -> list[tuple[str, Path, Path, Path | None]]:
    """(name, rgb, depth, mask) per frame of a batch: the n-th RGB with the n-th depth (and mask)."""
    from ..inputs import InputError

    rgbs, depths = expand(args.rgb, "colour image"), expand(args.depth, "depth")
    masks = expand(args.mask, "mask") if args.mask is not None and is_batch(args.mask) else None
    if len(rgbs) != len(depths) or (masks is not None and len(masks) != len(rgbs)):
        counts = f"{len(rgbs)} colour images, {len(depths)} depth files" + (
            f", {len(masks)} masks" if masks is not None else "")
        raise InputError(f"--rgb {args.rgb} / --depth {args.depth}: {counts}; expected one of each per frame")
    names = [p.stem for p in rgbs]
    if len(set(names)) != len(names):
        names = [f"{i:06d}_{p.stem}" for i, p in enumerate(rgbs)]
    return [(name, r, d, masks[i] if masks else args.mask) for i, (name, r, d) in enumerate(zip(names, rgbs, depths))]


def read_frame(rgb_path: Path, depth_path: Path, mask_path: Path | None, args: argparse.Namespace, notes):
    """One frame's files, checked: (rgb, raw depth, mask or None, K or None)."""
    from .. import inputs
    from ..data.intrinsics import read_intrinsics

    rgb = inputs.read_rgb(rgb_path)
    raw = inputs.read_depth(depth_path, args.depth_scale, args.depth_unit)
    if raw.shape != rgb.shape[:2]:
        raise inputs.InputError(f"{depth_path} is {raw.shape[1]}x{raw.shape[0]} but {rgb_path} is "
                                f"{rgb.shape[1]}x{rgb.shape[0]}; align the depth to the colour image first")
    mask = inputs.read_mask(mask_path, raw.shape, notes) if mask_path is not None else None
    K = read_intrinsics(args.intrinsics, raw.shape) if args.intrinsics is not None else None
    return rgb, raw, mask, K


def _no_mask_note(completer) -> str:
    if completer.segmenter is not None:
        return "note: no --mask given: the segmenter predicts the transparent/specular pixels (written as mask.png)"
    return ("note: no --mask given and no segmenter: only the sensor's holes are filled (glass that returns the "
            "table's depth is not corrected)")


def _summary(args, rgb_path, depth_path, mask_path, checkpoint, raw, completer) -> dict:
    return {"rgb": str(rgb_path), "depth": str(depth_path), "mask": str(mask_path) if mask_path else None,
            "intrinsics": str(args.intrinsics) if args.intrinsics else None, "checkpoint": str(checkpoint),
            "size": list(raw.shape), **completer.settings()}


def run(args: argparse.Namespace) -> int:
    from .. import inputs
    from ..outputs import check_output_folder, write_completion

    if args.bag is not None:
        if args.rgb or args.depth or args.mask or args.intrinsics:
            raise inputs.InputError("--bag carries colour, depth and intrinsics: give it without --rgb, --depth, "
                                    "--mask or --intrinsics")
        from ..realsense import RealSenseSource
        from .live import complete_stream

        with RealSenseSource.playback(args.bag) as source:
            return complete_stream(source, args)
    if args.rgb is None or args.depth is None:
        raise inputs.InputError("give --rgb and --depth (files, folders or globs), or --bag RECORDING")
    from ..video import is_video

    if is_video(args.rgb) or is_video(args.depth):
        return run_video(args)
    if is_batch(args.rgb) or is_batch(args.depth):
        return run_batch(args)
    notes = inputs.Notes([])
    out = check_output_folder(args.out)
    rgb, raw, mask, K = read_frame(args.rgb, args.depth, args.mask, args, notes)
    completer, checkpoint = open_completer(args, segmenter_option(args))
    if args.mask is None:
        notes.add(_no_mask_note(completer))
    for line in notes.lines:
        print(line, file=sys.stderr)
    result = completer.complete(rgb, raw, mask)  # the output set back-projects its own (filtered) cloud
    summary = _summary(args, args.rgb, args.depth, args.mask, checkpoint, raw, completer)
    written = write_completion(out, rgb, raw, result, K, summary, **output_options(args))
    print(f"wrote {out}: " + ", ".join(written))
    return 0


def run_batch(args: argparse.Namespace) -> int:
    """Every frame of a folder or glob pair: the model loaded once, one output set per frame in OUT/<name>/,
    OUT/batch.json listing them. A frame with a bad file is reported and skipped (exit status 2 at the end)."""
    from tqdm import tqdm

    from .. import atomic, inputs
    from ..outputs import BATCH, check_output_folder, write_completion

    pairs = frame_pairs(args)
    out = check_output_folder(args.out, marker=BATCH)
    completer, checkpoint = open_completer(args, segmenter_option(args))
    if args.mask is None:
        print(_no_mask_note(completer), file=sys.stderr)
    out.mkdir(parents=True, exist_ok=True)
    done, failed = [], []
    for name, rgb_path, depth_path, mask_path in tqdm(pairs, desc="complete", unit="frame", dynamic_ncols=True):
        notes = inputs.Notes([])
        try:
            rgb, raw, mask, K = read_frame(rgb_path, depth_path, mask_path, args, notes)
        except (inputs.InputError, ValueError) as err:
            print(f"aispo complete: skipped {name}: {err}", file=sys.stderr)
            failed.append({"frame": name, "error": str(err)})
            continue
        result = completer.complete(rgb, raw, mask)
        summary = _summary(args, rgb_path, depth_path, mask_path, checkpoint, raw, completer)
        write_completion(out / name, rgb, raw, result, K, summary, **output_options(args))
        done.append(name)
    atomic.write_json(out / BATCH, {"checkpoint": str(checkpoint), "frames": done, "failed": failed}, indent=2)
    print(f"wrote {len(done)} output set(s) to {out}" + (f"; {len(failed)} frame(s) skipped" if failed else ""))
    return 2 if failed else 0


def run_video(args: argparse.Namespace) -> int:
    """A colour video and a lossless 16-bit depth video (`aispo.video`), frame by frame: the model loaded once,
    one output set per frame in OUT/<frame number>/, OUT/batch.json listing them."""
    from .. import inputs
    from ..data.intrinsics import read_intrinsics
    from ..video import VideoPairSource, is_video
    from .live import complete_stream

    if not (is_video(args.rgb) and is_video(args.depth)):
        raise inputs.InputError(f"--rgb {args.rgb} / --depth {args.depth}: a video pair needs both as videos "
                                f"(colour: any codec; depth: 16-bit FFV1 .mkv)")
    if args.mask is not None:
        raise inputs.InputError("--mask with videos: one mask cannot fit every frame; leave it out and the "
                                "segmenter predicts each frame's mask")
    scale = inputs.integer_depth_scale(args.depth_scale, args.depth_unit)
    with VideoPairSource(args.rgb, args.depth, depth_scale=scale, unit_stated=args.depth_unit is not None) \
            as source:
        if args.intrinsics is not None:
            source.K = read_intrinsics(args.intrinsics, source.size)
        return complete_stream(source, args, name=f"{args.rgb} + {args.depth}")


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "complete", add_arguments=add_arguments, run=run,
                help_text="complete the depth of one RGB-D frame (PNG/EXR/NPY) with a trained model")
