"""`aispo serve`: the web page (gradio, the `web` extra) on http://HOST:PORT.

    aispo serve [--port 7860] [--host 127.0.0.1] [--checkpoint DIR] [--backend onnxruntime]
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (0.0.0.0: every interface)")
    parser.add_argument("--port", type=int, default=7860)
    parser.add_argument("--checkpoint", default=None, help="checkpoint folder (default: the bundled model)")
    parser.add_argument("--backend", choices=("torch", "onnxruntime"), default="torch")
    parser.add_argument("--segmenter", default="bundled", help="bundled, a segmenter folder, or none")


def make_app(args: argparse.Namespace):
    from ..bundled import bundled
    from ..infer import DepthCompleter
    from ..web import build_app

    checkpoint = args.checkpoint or str(bundled("aispo-tiny-synth"))
    segmenter = None if args.segmenter == "none" else args.segmenter
    return build_app(DepthCompleter.from_pretrained(checkpoint, backend=args.backend, segmenter=segmenter))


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
