"""`make demo`: the bundled model on a real RealSense D435 frame of clear plastic (ClearGrasp, Apache-2.0).

Prints the object-pixel metrics of the raw depth, OpenCV inpainting and AISPO against the frame's ground
truth (captured with painted replicas), and writes the preview and the completed point cloud to --out.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .baselines import inpaint_depth
from .data import open_dataset
from .data.io import write_depth, write_rgb
from .geometry import backproject, write_ply
from .metrics import METRIC_KEYS, frame_metrics
from .visualize import preview

REPO = Path(__file__).resolve().parents[2]
FRAMES = REPO / "tests" / "testdata" / "cleargrasp-real-d435"
BUNDLED = REPO / "checkpoints" / "aispo-tiny-synth"


def _row(name: str, scores: dict | None) -> str:
    if scores is None:
        return f"| {name} | " + " | ".join("-" for _ in METRIC_KEYS) + " |"
    return f"| {name} | " + " | ".join(f"{scores[k]:.3f}" if k in ("rmse", "mae", "rel") else f"{scores[k]:.1f}"
                                      for k in METRIC_KEYS) + " |"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("demo_out"))
    parser.add_argument("--checkpoint", type=Path, default=BUNDLED)
    parser.add_argument("--frame", type=int, default=0, help="which of the shipped frames (0 or 1)")
    args = parser.parse_args(argv)

    frames = open_dataset(FRAMES, format="cleargrasp")
    frame = frames[args.frame]
    gt, raw, mask = frame.gt_depth, frame.raw_depth, frame.mask
    methods = {"raw depth": raw, "inpainting (OpenCV NS)": inpaint_depth(raw, mask)}
    if (args.checkpoint / "config.json").is_file():
        from .infer import DepthCompleter

        start = time.perf_counter()
        completer = DepthCompleter.from_pretrained(args.checkpoint)
        result = completer.complete(frame.rgb, raw, mask, K=frame.K)
        print(f"AISPO ({args.checkpoint.name}): {1000 * (time.perf_counter() - start):.0f} ms incl. loading")
        methods["AISPO"] = result.depth
    else:
        print(f"No bundled model at {args.checkpoint} yet (it is trained by `aispo train`; see README): "
              f"showing raw depth and inpainting only.")
    print(f"\nframe {frame.source.get('id')} ({frame.size[1]}x{frame.size[0]}, "
          f"{mask.mean() * 100:.1f} % transparent pixels), object pixels, protocol 'cleargrasp':\n")
    print("| method | " + " | ".join(METRIC_KEYS) + " |")
    print("|---" * (len(METRIC_KEYS) + 1) + "|")
    for name, depth in methods.items():
        print(_row(name, frame_metrics(depth, gt, mask, "cleargrasp")["object"]))

    args.out.mkdir(parents=True, exist_ok=True)
    best_name, best = list(methods.items())[-1]
    panels = {"raw": raw, best_name.split(" ")[0]: best, "ground truth": gt}
    write_rgb(args.out / "preview.png", preview(frame.rgb, panels, mask))
    write_depth(args.out / "depth.png", best)
    np.save(args.out / "depth.npy", best)
    points, colours = backproject(best, frame.K, frame.rgb)
    write_ply(args.out / "cloud.ply", points, colours)
    print(f"\nwrote {args.out}/preview.png, depth.png (uint16 mm), depth.npy (m), cloud.ply "
          f"({len(points)} points) from '{best_name}'")
    return 0


if __name__ == "__main__":
    sys.exit(main())
