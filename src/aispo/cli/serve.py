"""`aispo serve`: the web page (gradio, the `web` extra) on http://HOST:PORT.

    aispo serve [--port 7860] [--host 127.0.0.1] [--checkpoint DIR] [--backend onnxruntime]

The model runs as `aispo complete` runs it (the same --backend, --flip-average, --support-plane, --compile and
--bf16 options and defaults), so a frame gives the page the depth the command line gives it.
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (0.0.0.0: every interface)")
    parser.add_argument("--port", type=int, default=7860)
    from .options import add_inference_arguments

    parser.add_argument("--checkpoint", default=None, help="checkpoint folder (default: the bundled model)")
    parser.add_argument("--backend", choices=("auto", "torch", "onnxruntime"), default="auto",
                        help="as for aispo complete: auto is onnxruntime on the CPU when the folder has model.onnx")
    parser.add_argument("--segmenter", default="bundled", help="bundled, a segmenter folder, or none")
    parser.add_argument("--device", default="cpu")
    add_inference_arguments(parser, single_frames=True)


def make_app(args: argparse.Namespace):
    from ..web import build_app
    from .options import open_completer, segmenter_option

    completer, _ = open_completer(args, segmenter_option(args))
    return build_app(completer)


def run(args: argparse.Namespace) -> int:
    try:
        import gradio  # noqa: F401
    except ImportError:
        raise ValueError("aispo serve needs the web extra: pip install 'aispo[web]'") from None
    if not 0 < args.port < 65536:
        raise ValueError(f"--port must be 1-65535, got {args.port}")
    make_app(args).launch(server_name=args.host, server_port=args.port, show_error=True)
    return 0


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "serve", add_arguments=add_arguments, run=run,
                help_text="serve the web page: upload a frame, see the completion and its point cloud")
