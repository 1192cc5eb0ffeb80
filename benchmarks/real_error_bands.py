"""Where on a real object the depth goes wrong: each object of the ClearGrasp D435 frames cut into horizontal
bands (top of the object to bottom), with the ground truth, the models' and inpainting's depth and how much
raw depth the sensor returned in each band.

    python benchmarks/real_error_bands.py [--model v6=checkpoints/aispo-tiny-synth --model v7=runs/v7-aispo/model]
                                          [--synthetic data/varied2 [--synthetic-split val] [--glass-returns CONFIG]]

Objects are the connected parts of the frame's mask (at least 500 pixels with ground truth). With --synthetic,
the same band profile of the raw depth (how much the simulated sensor returns, and how far off) for the
transparent and specular objects of that engine data's val split, to compare with the real sensor's; with
--glass-returns CONFIG (a preset or YAML file such as benchmarks/configs/tiny-glass-returns.yaml), as that
config's training sees it (`aispo.data.glass_returns`). Writes benchmarks/results/real_error_bands.json and
prints one table per object.
"""

from __future__ import annotations

import argparse
import warnings
from datetime import UTC, datetime
from pathlib import Path

import cv2
import numpy as np
from frames import REAL_D435
from method_runs import named_path

from aispo import atomic
from aispo.config import GlassReturnsConfig, load_config
from aispo.data import open_dataset
from aispo.data.glass_returns import randomise_glass_returns
from aispo.methods import get_method
from aispo.runtime import git_commit, machine_info

REPO = Path(__file__).resolve().parents[1]
MIN_PIXELS = 500
UPRIGHT_VESSELS = ("bottle", "jar", "cup", "tumbler", "wine_glass")  # the kinds of the real frames' objects


def object_bands(gt: np.ndarray, mask: np.ndarray, bands: int) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """Per object (connected part of `mask` with enough ground truth): its pixels and `bands` row bands of them
    with equal pixel counts, top first."""
    count, labels = cv2.connectedComponents(mask.astype(np.uint8))
    objects = []
    for label in range(1, count):
        pixels = (labels == label) & (gt > 0)
        if pixels.sum() < MIN_PIXELS:
            continue
        rows = np.nonzero(pixels)[0]
        edges = np.quantile(rows, np.linspace(0.0, 1.0, bands + 1))
        row_of = np.arange(gt.shape[0])[:, None]
        parts = [pixels & (row_of >= lo) & ((row_of < hi) if k < bands - 1 else (row_of <= hi))
                 for k, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True))]
        objects.append((pixels, parts))
    return objects


RIGHT_RELATIVE = 0.03  # a return within 3 % of the truth is the object's own surface


def raw_right(raw: np.ndarray, gt: np.ndarray) -> float:
    """Fraction of returns (raw > 0 given) within RIGHT_RELATIVE of the ground truth."""
    return float(np.mean(np.abs(raw - gt) <= RIGHT_RELATIVE * gt))


def band_row(part: np.ndarray, gt: np.ndarray, raw: np.ndarray, depths: dict[str, np.ndarray]) -> dict:
    rows = np.nonzero(part)[0]
    row = {"rows": [int(rows.min()), int(rows.max())], "pixels": int(part.sum()),
           "raw_present": round(float((raw[part] > 0).mean()), 3), "gt_median_m": round(float(np.median(gt[part])), 3)}
    present = part & (raw > 0)
    if present.any():  # the returns: how many are the object's own surface, and how far off the rest are
        row["raw_right"] = round(float(raw_right(raw[present], gt[present])), 3)
        row["raw_signed_median_mm"] = round(float(np.median(raw[present] - gt[present]) * 1000), 1)
    right = present & (np.abs(raw - gt) <= RIGHT_RELATIVE * gt)
    for name, depth in depths.items():
        error = depth[part] - gt[part]
        row[name] = {"median_m": round(float(np.median(depth[part])), 3),
                     "mae_mm": round(float(np.abs(error).mean() * 1000), 1),
                     "signed_mm": round(float(error.mean() * 1000), 1)}
        if right.any():  # does the method keep the sensor's right returns, or overwrite them?
            row[name]["mae_where_raw_right_mm"] = round(float(np.abs(depth[right] - gt[right]).mean() * 1000), 1)
    return row


def synthetic_profile(root: Path, bands: int, max_frames: int, glass: GlassReturnsConfig | None = None,
                      split: str = "val") -> dict:
    """Mean over the engine's transparent / specular objects (`split`, every third frame) of each band's raw
    presence and raw error where present (mm); with `glass`, after that training-time redraw of the returns."""
    frames = open_dataset(root, format="synthetic", split=split)
    rows: dict[str, list[list[float]]] = {"transparent": [], "specular": [], "transparent upright bottles": [],
                                          "transparent upright vessels": [], "thin plastic upright vessels": [],
                                          "thin plastic upright bottles": []}
    for index in range(0, min(len(frames), 3 * max_frames), 3):
        frame = frames[index]
        if glass is not None:
            frame = randomise_glass_returns(frame, np.random.default_rng(index), glass)
        for instance, material in frame.material.items():
            if material not in rows:
                continue
            params = frame.extra["params"].get(instance, {})
            upright = material == "transparent" and not params.get("lying")
            upright_bottle = upright and "neck_radius" in params
            upright_vessel = upright and frame.category.get(instance) in UPRIGHT_VESSELS
            for _, parts in object_bands(frame.gt_depth, frame.instances == instance, bands):
                present = [frame.raw_depth[part] > 0 for part in parts]
                pairs = [(frame.raw_depth[part][ok], frame.gt_depth[part][ok]) for part, ok in zip(parts, present)]
                errors = [np.abs(r - g).mean() * 1000 if len(r) else np.nan for r, g in pairs]
                right = [raw_right(r, g) if len(r) else np.nan for r, g in pairs]
                rows[material].append([float(ok.mean()) for ok in present] + errors + right)
                if upright_bottle:
                    rows["transparent upright bottles"].append(rows[material][-1])
                if upright_vessel:
                    rows["transparent upright vessels"].append(rows[material][-1])
                if upright_vessel and params.get("thin_plastic"):  # `varied-pet`: PET/PP walls
                    rows["thin plastic upright vessels"].append(rows[material][-1])
                if upright_bottle and params.get("thin_plastic"):  # what frame 080's three upright bottles are
                    rows["thin plastic upright bottles"].append(rows[material][-1])
    profile = {}
    for material, values in rows.items():
        table = np.asarray(values, np.float64).reshape(-1, 3 * bands)
        with warnings.catch_warnings():  # a band without any return in any object is NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            present, error, right = (np.nanmean(table[:, k * bands:(k + 1) * bands], axis=0) for k in range(3))
        profile[material] = {"objects": len(values), "raw_present": np.round(present, 3).tolist(),
                             "raw_error_mm": np.round(error, 1).tolist(), "raw_right": np.round(right, 3).tolist()}
        print(f"\nsynthetic {material} ({len(values)} objects), top to bottom: raw present "
              f"{profile[material]['raw_present']}, raw error where present mm {profile[material]['raw_error_mm']}, "
              f"returns within 3 % {profile[material]['raw_right']}")
    return profile


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", type=named_path, action="append",
                        help="NAME=PATH of an AISPO checkpoint or run model (repeatable; default the bundled one)")
    parser.add_argument("--bands", type=int, default=8)
    parser.add_argument("--synthetic", type=Path, help="engine data folder whose val split to profile too")
    parser.add_argument("--synthetic-frames", type=int, default=80)
    parser.add_argument("--synthetic-split", default="val", help="which split of --synthetic to profile")
    parser.add_argument("--glass-returns", metavar="CONFIG",
                        help="profile the engine data as this config's training sees it (train.glass_returns)")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "real_error_bands.json")
    args = parser.parse_args(argv)
    models = args.model or [("bundled", REPO / "checkpoints" / "aispo-tiny-synth")]
    methods = {"inpainting": get_method("inpaint")} | {name: get_method("aispo", path) for name, path in models}

    frames = open_dataset(REAL_D435, format="cleargrasp", kind="real")
    result = {"benchmark": "real_error_bands", "models": {n: str(p) for n, p in models}, "bands": args.bands,
              "frames": {}, "machine": machine_info(), "commit": git_commit(),
              "date": datetime.now(UTC).isoformat(timespec="seconds")}
    for index in range(len(frames)):
        frame, name = frames[index], frames.entries[index].id
        depths = {label: method(frame) for label, method in methods.items()}
        objects = []
        for number, (pixels, parts) in enumerate(object_bands(frame.gt_depth, frame.mask, args.bands), start=1):
            rows = [band_row(part, frame.gt_depth, frame.raw_depth, depths) for part in parts]
            objects.append({"object": number, "pixels": int(pixels.sum()), "bands": rows})
            print(f"\n{name} object {number} ({int(pixels.sum())} px): band rows, raw present, returns within 3 %, "
                  "GT m, " + ", ".join(f"{label} m / MAE mm" for label in depths))
            for row in rows:
                cells = "  ".join(f"{row[label]['median_m']:.3f} / {row[label]['mae_mm']:5.0f}" for label in depths)
                right = f"{row['raw_right']:.2f}" if "raw_right" in row else "  - "
                print(f"  {row['rows'][0]:4d}-{row['rows'][1]:4d}  {row['raw_present']:.2f} {right}  "
                      f"{row['gt_median_m']:.3f}  {cells}")
        result["frames"][name] = objects
    if args.synthetic is not None:
        glass = load_config(args.glass_returns).train.glass_returns if args.glass_returns else None
        result["synthetic"] = {"root": str(args.synthetic), "split": args.synthetic_split,
                               "glass_returns": args.glass_returns,
                               **synthetic_profile(args.synthetic, args.bands, args.synthetic_frames, glass,
                                                   args.synthetic_split)}
    atomic.write_json(args.json, result)
    print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
