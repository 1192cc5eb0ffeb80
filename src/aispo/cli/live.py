"""`aispo live`: completion on a RealSense camera's stream (or a recording, played as if live).

    aispo live --out DIR [--width 640 --height 480 --fps 30] [--serial S] [--record session.db3]
               [--frames N] [--every K] [--checkpoint DIR] [--backend onnxruntime] [--no-preview]
    aispo live --playback session.db3 --out DIR        # the same loop on a recording (no camera needed)

Depth is aligned to colour on the device's own calibration and scaled by its depth units; K is the colour
camera's. Every K-th frame's output set goes to OUT/<frame number>/ (OUT/batch.json lists them); Ctrl-C
stops after the current frame and keeps what was written. Needs the `realsense` extra.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from .options import add_inference_arguments, add_output_arguments

    parser.add_argument("--out", required=True, type=Path, help="folder for one output set per saved frame")
    parser.add_argument("--playback", type=Path, help="a recording (.db3 or .bag) instead of a camera")
    parser.add_argument("--serial", help="the camera's serial number (default: the first one found)")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--fps", type=int, default=30, help="the camera's frame rate (completion runs slower)")
    parser.add_argument("--record", type=Path, help="also record the raw streams to this .db3 file")
    parser.add_argument("--frames", type=int, help="stop after this many frames (default: until Ctrl-C)")
    parser.add_argument("--every", type=int, default=1, help="save every K-th completed frame (default 1)")
    # the model and output options of `aispo complete`
    parser.add_argument("--checkpoint", default=None, help="checkpoint folder (default: the bundled model)")
    parser.add_argument("--backend", choices=("auto", "torch", "onnxruntime"), default="auto",
                        help="as for aispo complete: auto is onnxruntime on the CPU when the folder has model.onnx")
    parser.add_argument("--segmenter", default="bundled", help="bundled, a segmenter folder, or none")
    add_inference_arguments(parser)
    add_output_arguments(parser)
    parser.add_argument("--device", default="cpu")


def complete_stream(source, args: argparse.Namespace, every: int = 1, name: str | None = None) -> int:
    """Complete every frame of an open `RealSenseSource` (or `aispo.video.VideoPairSource`); one output set per
    `every`-th frame in args.out. `name`: what the summaries call the source (default: the recording or
    "camera")."""
    from tqdm import tqdm

    from .. import atomic
    from ..outputs import BATCH, check_output_folder, write_completion
    from .options import open_completer, output_options, segmenter_option

    out = check_output_folder(args.out, marker=BATCH)
    completer, checkpoint = open_completer(args, segmenter_option(args))
    out.mkdir(parents=True, exist_ok=True)
    saved = []
    bar = tqdm(desc="complete", unit="frame", dynamic_ncols=True, total=source.max_frames)
    try:
        for frame in source:
            result = completer.complete(frame.rgb, frame.depth)  # write_completion back-projects
            bar.update(1)
            if frame.index % every:
                continue
            name = f"{frame.index:06d}"
            summary = {"source": name or str(getattr(args, "playback", None) or getattr(args, "bag", None)
                                             or "camera"),
                       "frame": frame.index, "timestamp_ms": frame.timestamp_ms, "depth_scale": source.depth_scale,
                       "checkpoint": str(checkpoint), "size": list(frame.depth.shape), **completer.settings()}
            write_completion(out / name, frame.rgb, frame.depth, result, frame.K, summary, **output_options(args))
            saved.append(name)
    except KeyboardInterrupt:
        print("\naispo: stopped; the frames completed so far are kept", file=sys.stderr)
    finally:
        bar.close()
        atomic.write_json(out / BATCH, {"checkpoint": str(checkpoint), "frames": saved, "failed": []}, indent=2)
    print(f"wrote {len(saved)} output set(s) to {out}")
    return 0


def run(args: argparse.Namespace) -> int:
    from ..realsense import RealSenseSource

    for name in ("frames", "every", "width", "height", "fps"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise ValueError(f"--{name} must be >= 1, got {value}")
    if args.playback is not None:
        source = RealSenseSource.playback(args.playback, max_frames=args.frames)
    else:
        source = RealSenseSource.live(args.width, args.height, args.fps, args.serial, args.record, args.frames)
    with source:
        return complete_stream(source, args, args.every)


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "live", add_arguments=add_arguments, run=run,
                help_text="complete a RealSense camera's stream (or a .db3/.bag recording) frame by frame")
