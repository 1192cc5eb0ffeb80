"""`aispo eval`: the paper's depth table for one method on one dataset, with the metric protocol named."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", required=True,
                        help="FORMAT:PATH, e.g. cleargrasp:tests/testdata/cleargrasp-real-d435")
    parser.add_argument("--split", default=None, help="split of the format (e.g. test); default: everything")
    parser.add_argument("--method", default="aispo",
                        help="a registered method (gt, raw, inpaint, inpaint-near, aispo, aispo-flip, unet, ...: "
                             "aispo.methods.available()) or module:factory")
    parser.add_argument("--checkpoint", type=Path, default=None,
                        help="model folder or bundled model name for learned methods (default for aispo: "
                             "aispo-tiny-synth)")
    parser.add_argument("--protocol", required=True,
                        help="metric protocol: transcg, cleargrasp, dreds or native (see aispo.metrics)")
    parser.add_argument("--json", type=Path, default=None, help="also write the result as JSON here")
    parser.add_argument("--limit", type=int, default=None, help="evaluate the first N frames only")


def run(args: argparse.Namespace) -> int:
    from .. import atomic
    from ..data import open_data_spec
    from ..evaluate import evaluate, markdown_table
    from ..methods import get_method
    from ..metrics import get_protocol

    get_protocol(args.protocol)  # fail before loading anything
    if args.limit is not None and args.limit < 1:
        raise ValueError(f"--limit must be >= 1, got {args.limit}")
    frames = open_data_spec(args.data, split=args.split)
    if len(frames) == 0:
        raise ValueError(f"no frames in {args.data} (split {args.split})")
    method = get_method(args.method, args.checkpoint)
    result = evaluate(frames, method, args.method, args.protocol, args.limit)
    result.update({"data": args.data, "split": args.split, "checkpoint": str(args.checkpoint or "")})
    print(f"\n{args.data} (split {args.split or 'all'}), protocol '{result['protocol']}': "
          f"{result['protocol_description']}\n")
    for group, title in (("object", "object pixels"), ("all", "whole image")):
        print(f"{title}:\n{markdown_table([result], group)}\n")
    if result["silhouette"] is not None:
        sil = result["silhouette"]
        print(f"object outlines (frame resolution, 2 px either side, 1 cm tolerance; {sil['n_images']} images): "
              f"bleed {sil['bleed']:.1f} % of the pixels just outside (objects look wider), erosion "
              f"{sil['erosion']:.1f} % of those just inside (objects look narrower)\n")
    if args.json is not None:
        atomic.write_json(args.json, result, indent=2)
    return 0


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "eval", add_arguments=add_arguments, run=run,
                help_text="the paper's depth table for one method on one dataset, with the protocol named")
