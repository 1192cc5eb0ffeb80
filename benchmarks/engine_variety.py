"""What the data engine's frames look like, measured: the sampled scene distributions and the colour statistics
of engine frames next to real RealSense / Kinect colour frames, and a picture grid.

    python benchmarks/engine_variety.py --data data/varied --split val [--frames 200]

Camera distance is the depth of the image centre (GT); pitch the angle of the optical axis below the horizon;
field of view from K. Colour statistics per image at 320 px width: luminance mean and standard deviation
(contrast), HSV saturation, Hasler-Suesstrunk colourfulness, variance of the Laplacian (sharpness).
Writes benchmarks/results/engine_variety.json and docs/img/engine_varied.png.
"""

from __future__ import annotations

import argparse
import json
import sys
from datetime import UTC, datetime
from pathlib import Path

import cv2
import numpy as np
from frames import KINECT_GLASSES, REAL_D435

from aispo import atomic
from aispo.data import io, open_dataset
from aispo.runtime import git_commit, machine_info
from aispo.visualize import colour_depth, depth_range

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "realdata"
REAL_COLOUR = [REAL_D435 / "000000080-transparent-rgb-img.jpg",
               REAL_D435 / "000000123-transparent-rgb-img.jpg",
               KINECT_GLASSES / "image.png",
               SHARED / "d3roma-d415/0000_rgb.png"]


def colour_stats(rgb: np.ndarray) -> dict[str, float]:
    scale = 320 / rgb.shape[1]
    small = cv2.resize(rgb, (320, round(rgb.shape[0] * scale)), interpolation=cv2.INTER_AREA)
    x = small.astype(np.float32) / 255
    lum = x @ np.array([0.2126, 0.7152, 0.0722], np.float32)
    hsv = cv2.cvtColor(small, cv2.COLOR_RGB2HSV)
    rg, yb = x[..., 0] - x[..., 1], 0.5 * (x[..., 0] + x[..., 1]) - x[..., 2]
    colourful = np.hypot(rg.std(), yb.std()) + 0.3 * np.hypot(rg.mean(), yb.mean())
    grey = cv2.cvtColor(small, cv2.COLOR_RGB2GRAY)
    return {"luminance": float(lum.mean()), "contrast": float(lum.std()), "saturation": float(hsv[..., 1].mean() / 255),
            "colourfulness": float(colourful), "sharpness": float(cv2.Laplacian(grey, cv2.CV_64F).var())}


def summarise(rows: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    return {k: {"mean": float(np.mean([r[k] for r in rows])), "std": float(np.std([r[k] for r in rows]))}
            for k in rows[0]}


def histogram(values: list[float], edges: list[float]) -> dict[str, int]:
    counts, _ = np.histogram(values, bins=edges)
    return {f"{lo:g}-{hi:g}": int(c) for lo, hi, c in zip(edges[:-1], edges[1:], counts)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path, default=REPO / "data" / "varied")
    parser.add_argument("--split", default="val")
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "engine_variety.json")
    parser.add_argument("--figure", type=Path, default=REPO / "docs" / "img" / "engine_varied.png")
    args = parser.parse_args(argv)

    dataset = open_dataset(args.data, format="synthetic", split=args.split)
    n = min(args.frames, len(dataset))
    distance, pitch, hfov, objects, categories, lying, engine_colour, tiles = [], [], [], [], {}, 0, [], []
    for i in range(n):
        frame = dataset[i]
        meta = json.loads(Path(frame.source["files"]["json"]).read_text())
        h, w = frame.size
        centre = frame.gt_depth[h // 2 - 2: h // 2 + 3, w // 2 - 2: w // 2 + 3]
        if (centre > 0).any():
            distance.append(float(np.median(centre[centre > 0])))
        axis = np.asarray(meta["camera_pose"])[:3, 2]
        pitch.append(float(np.degrees(np.arcsin(-axis[2]))))
        hfov.append(float(np.degrees(2 * np.arctan(w / (2 * frame.K[0, 0])))))
        objects.append(len(meta["instances"]))
        for inst in meta["instances"]:
            categories[f"{inst['material']}/{inst['category']}"] = categories.get(
                f"{inst['material']}/{inst['category']}", 0) + 1
            lying += bool(inst["params"].get("lying"))
        engine_colour.append(colour_stats(frame.rgb))
        if i < 24:
            lo, hi = depth_range(frame.gt_depth)
            tiles.append(np.concatenate([frame.rgb, colour_depth(frame.raw_depth, lo, hi)], axis=0))
    real_colour = [colour_stats(io.read_rgb(p)) for p in REAL_COLOUR if p.is_file()]
    result = {
        "benchmark": "engine_variety", "data": str(args.data), "split": args.split, "frames": n,
        "camera_distance_m": histogram(distance, [0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 3.0]),
        "camera_pitch_deg": histogram(pitch, [0, 30, 45, 60, 75, 85, 90.01]),
        "hfov_deg": histogram(hfov, [55, 60, 65, 70, 75, 80, 85, 91]),
        "objects_per_frame": histogram(objects, [0.5, 2.5, 4.5, 6.5, 8.5, 10.5, 12.5]),
        "categories": dict(sorted(categories.items(), key=lambda kv: -kv[1])),
        "lying_fraction": lying / max(1, sum(objects)),
        "colour": {"engine": summarise(engine_colour), "real": summarise(real_colour),
                   "real_frames": [str(p.relative_to(REPO.parent)) for p in REAL_COLOUR if p.is_file()]},
        "machine": machine_info(), "commit": git_commit(),
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    atomic.write_json(args.json, result, indent=2)
    rows = [np.concatenate(tiles[k:k + 8], axis=1) for k in range(0, len(tiles) - len(tiles) % 8, 8)]
    if rows:
        grid = cv2.resize(np.concatenate(rows, axis=0), None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA)
        args.figure.parent.mkdir(parents=True, exist_ok=True)
        with atomic.writing(args.figure) as tmp:
            cv2.imwrite(str(tmp), cv2.cvtColor(grid, cv2.COLOR_RGB2BGR))
    print(json.dumps({k: v for k, v in result.items() if k not in ("machine",)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
