"""Every real frame the project has, through raw depth, inpainting, the U-Net baseline and AISPO.

    python benchmarks/real_eval.py [--aispo checkpoints/aispo-tiny-synth] [--unet checkpoints/baseline-unet-synth]

Frames with ground truth: the two ClearGrasp D435 captures (real sensor depth, GT from painted replicas) and
the three ClearGrasp synthetic frames (raw = GT with the mask deleted, ClearGrasp's own protocol), each set
per frame and as a mean; object pixels and whole image, at the frame's native resolution (protocol `native`).
Frames without ground truth (the Kinect v1 glasses; there is no mask either, so the network only fills the
sensor's holes) are shown as preview panels in docs/img/real_eval.png, to be judged by eye.
Writes benchmarks/results/real_eval.json and the `real-frames` section of docs/results.md.
"""

from __future__ import annotations

import argparse
import gzip
import sys
from datetime import UTC, datetime
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import replace_section  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.data import Frame, io, open_dataset  # noqa: E402
from aispo.evaluate import evaluate  # noqa: E402
from aispo.methods import get_method  # noqa: E402
from aispo.runtime import git_commit, machine_info  # noqa: E402
from aispo.visualize import preview  # noqa: E402

SHARED = REPO.parent / "shared" / "realdata"
TESTDATA = REPO / "tests" / "testdata"
SETS = {  # name -> (format, folder, option)
    "ClearGrasp real D435": ("cleargrasp", TESTDATA / "cleargrasp-real-d435", {"kind": "real"}),
    "ClearGrasp synthetic": ("cleargrasp", TESTDATA / "cleargrasp-synthetic", {"kind": "synthetic"}),
}


def kinect_frame(folder: Path) -> Frame:
    """The Kinect v1 sample: RGB, float metres depth in an OpenCV FileStorage node (NaN = missing), K."""
    with gzip.open(folder / "depth.xml.gz", "rt") as f:
        storage = cv2.FileStorage(f.read(), cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    depth = np.nan_to_num(storage.getNode("depth_image").mat().astype(np.float32), nan=0.0)
    camera = cv2.FileStorage(str(folder / "camera.yml"), cv2.FILE_STORAGE_READ)
    K = camera.getNode("camera").getNode("K").mat().astype(np.float64)
    rgb = io.read_rgb(folder / "image.png")
    return Frame(rgb=rgb, raw_depth=depth, gt_depth=None, mask=np.zeros(depth.shape, bool), K=K,
                 source={"id": "kinect-glasses", "path": str(folder)})


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--aispo", type=Path, default=REPO / "checkpoints" / "aispo-tiny-synth")
    parser.add_argument("--unet", type=Path, default=REPO / "checkpoints" / "baseline-unet-synth")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "real_eval.json")
    parser.add_argument("--doc", type=Path, default=REPO / "docs" / "results.md")
    parser.add_argument("--figure", type=Path, default=REPO / "docs" / "img" / "real_eval.png")
    args = parser.parse_args(argv)

    methods = {"raw depth": get_method("raw"), "OpenCV inpainting": get_method("inpaint"),
               "U-Net baseline": get_method("unet", args.unet), "AISPO": get_method("aispo", args.aispo)}
    results = {}
    for name, (fmt, folder, options) in SETS.items():
        frames = open_dataset(folder, format=fmt, **options)
        results[name] = [evaluate(frames, method, label, "native", progress=False) | {"frames": len(frames)}
                         for label, method in methods.items()]
    figure_rows = []
    for frame in [open_dataset(TESTDATA / "cleargrasp-real-d435", format="cleargrasp")[0],
                  kinect_frame(TESTDATA / "kinect-glasses")]:
        panels = {label: method(frame) for label, method in methods.items() if label != "raw depth"}
        panels = {"raw": frame.raw_depth, **panels}
        row = preview(frame.rgb, panels, frame.mask if frame.mask.any() else None, gt=frame.gt_depth, height=200)
        figure_rows.append(row)
    width = max(r.shape[1] for r in figure_rows)
    figure = np.concatenate([np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0))) for r in figure_rows])
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    with atomic.writing(args.figure) as tmp:
        cv2.imwrite(str(tmp), cv2.cvtColor(figure, cv2.COLOR_RGB2BGR))

    stamp = {"machine": machine_info(), "commit": git_commit(),
             "date": datetime.now(UTC).isoformat(timespec="seconds"),
             "aispo": str(args.aispo), "unet": str(args.unet)}
    atomic.write_json(args.json, {**stamp, "results": results}, indent=2)
    replace_section(args.doc, "real-frames", render(results, stamp), header="# Results on this project's data\n")
    print(render(results, stamp))
    return 0


def _row(label: str, scores: dict | None) -> str:
    if scores is None:
        return f"| {label} | - | - | - |"
    return f"| {label} | {1000 * scores['mae']:.1f} | {1000 * scores['rmse']:.1f} | {scores['delta_105']:.1f} |"


def render(results: dict, stamp: dict) -> str:
    lines = [f"Regenerated by `python benchmarks/real_eval.py` on {stamp['date']} (commit {stamp['commit']}); "
             f"AISPO checkpoint `{Path(stamp['aispo']).name}`. Object pixels, native resolution (protocol "
             "`native`), MAE and RMSE in mm, δ1.05 in %. Per frame, then the mean over frames.", ""]
    for name, rows in results.items():
        lines += [f"### {name} ({rows[0]['frames']} frames)", "",
                  "| frame / method | MAE mm | RMSE mm | δ1.05 % |", "|---|---:|---:|---:|"]
        for r in rows:
            for f in r["per_frame"]:
                lines.append(_row(f"{f['frame']}: {r['method']}", f["object"]))
        for r in rows:
            lines.append(_row(f"**mean: {r['method']}**", r["object"]))
        lines.append("")
    lines += ["Frames without ground truth (Kinect v1 glasses, no mask: only the sensor's holes are filled) and "
              "the first ClearGrasp frame: `docs/img/real_eval.png`.", "", "![real frames](img/real_eval.png)"]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
