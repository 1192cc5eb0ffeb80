"""`aispo demo` (`make demo`): the bundled model on a real RealSense D435 frame of clear plastic (ClearGrasp,
Apache-2.0, in tests/testdata).

Prints the object-pixel metrics of the raw depth, OpenCV inpainting and AISPO against the frame's ground
truth (captured with painted replicas), and writes AISPO's output set (`aispo.outputs`) to --out.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

FRAMES = Path(__file__).resolve().parents[3] / "tests" / "testdata" / "cleargrasp-real-d435"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("demo_out"))
    parser.add_argument("--checkpoint", type=Path, default=None, help="default: the bundled model")
    parser.add_argument("--frame", type=int, default=0, choices=(0, 1), help="which of the shipped frames")
    parser.add_argument("--frames", type=Path, default=FRAMES, help="ClearGrasp real folder (default: shipped)")


def _row(name: str, scores: dict | None) -> str:
    from ..metrics import METRIC_KEYS

    if scores is None:
        return f"| {name} | " + " | ".join("-" for _ in METRIC_KEYS) + " |"
    return f"| {name} | " + " | ".join(f"{scores[k]:.3f}" if k in ("rmse", "mae", "rel") else f"{scores[k]:.1f}"
                                      for k in METRIC_KEYS) + " |"


def run(args: argparse.Namespace) -> int:
    from ..baselines import inpaint_depth
    from ..bundled import bundled
    from ..data import open_dataset
    from ..infer import DepthCompleter
    from ..metrics import METRIC_KEYS, frame_metrics
    from ..outputs import check_output_folder, write_output_set

    out = check_output_folder(args.out)
    checkpoint = args.checkpoint or bundled("aispo-tiny-synth")
    frame = open_dataset(args.frames, format="cleargrasp")[args.frame]
    gt, raw, mask = frame.gt_depth, frame.raw_depth, frame.mask
    start = time.perf_counter()
    completer = DepthCompleter.from_pretrained(checkpoint)
    result = completer.complete(frame.rgb, raw, mask)
    print(f"AISPO ({Path(checkpoint).name}): {1000 * (time.perf_counter() - start):.0f} ms incl. loading")
    methods = {"raw depth": raw, "inpainting (OpenCV NS)": inpaint_depth(raw, mask), "AISPO": result.depth}
    print(f"\nframe {frame.source.get('id')} ({frame.size[1]}x{frame.size[0]}, "
          f"{mask.mean() * 100:.1f} % transparent pixels), object pixels, protocol 'cleargrasp':\n")
    print("| method | " + " | ".join(METRIC_KEYS) + " |")
    print("|---" * (len(METRIC_KEYS) + 1) + "|")
    for name, depth in methods.items():
        print(_row(name, frame_metrics(depth, gt, mask, "cleargrasp")["object"]))
    summary = {"demo": str(frame.source.get("path")), "checkpoint": str(checkpoint), "size": list(raw.shape)}
    written = write_output_set(out, frame.rgb, raw, result.depth, mask, frame.K, summary, gt=gt,
                               confidence=result.confidence)
    print(f"\nwrote {out}: " + ", ".join(written))
    return 0


def register(commands, common) -> None:
    from . import add_command

    add_command(commands, common, "demo", add_arguments=add_arguments, run=run,
                help_text="the bundled model on a shipped real D435 frame: metrics and outputs")
