"""Object by object: which kinds of object a completion gets wrong, by category and by silhouette shape.

    python benchmarks/object_errors.py --data synthetic:data/varied2 --split test \
        --method v16=aispo:runs/v16/model --method inpaint=inpaint [--json benchmarks/results/object_errors.json]

The depth tables average pixels, so a few large objects decide them; a robot grasps objects. Here every labelled
transparent or specular instance with at least `--min-pixels` pixels of valid ground truth is one row: its
category, material, whether its silhouette is tall (box at least 1.6x as high as wide: standing bottles, glasses,
whose tops are seen against whatever lies far behind them), its MAE over its own pixels (native resolution), its
bias (mean signed error, + = too far) and its tilt (the mean error over the top third of its rows minus that over
the bottom third: + = top too far against the bottom, as an inpainting that carries the far table into a bottle).
Frames without instance labels (the real ClearGrasp captures) count each connected component of their mask as
one object, category "component", material "masked". Per method the rows are summarised by category, by shape
and, for the engine's glassware, by wall ("thin" plastic or "thick" glass; "-" for the rest and for real frames):
count, mean and median of the object MAEs, mean bias and mean tilt.
Each row also holds what the sensor returned on the object, by the same thirds (top, middle, bottom): the share of
its pixels with raw depth and the median raw error there (raw - GT, + = the return lies behind the surface, as
dots that pass through a clear body to the table). The summaries give the mean shares and the median of the
errors; this is the method-independent input the completion starts from.
"""

from __future__ import annotations

import argparse
import os
import sys
from functools import partial
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from method_runs import add_method_arguments, run_methods  # noqa: E402
from outline_eval import NATIVE  # noqa: E402

from aispo.data import open_data_spec  # noqa: E402
from aispo.methods import checked_depth  # noqa: E402
from aispo.metrics import depth_metrics  # noqa: E402

TALL = 1.6  # box height over width from which a silhouette counts as tall


def labelled_objects(frame) -> tuple[np.ndarray, dict[int, str], dict[int, str]]:
    """(instances, material, category) of a frame: its own labels, or its mask's connected components."""
    if frame.instances is not None:
        return frame.instances, frame.material, frame.category
    count, components = cv2.connectedComponents(frame.mask.astype(np.uint8), connectivity=8)
    ids = range(1, count)
    return components, dict.fromkeys(ids, "masked"), dict.fromkeys(ids, "component")


def objects_of(frame, min_pixels: int):
    """(instance id, category, material, shape, pixels) of each non-Lambertian instance worth scoring."""
    gt = frame.gt_depth
    valid = np.isfinite(gt) & (gt >= NATIVE["min_depth"]) & (gt <= NATIVE["max_depth"])
    instances, materials, categories = labelled_objects(frame)
    for inst, material in sorted(materials.items()):
        if material not in ("transparent", "specular", "masked"):
            continue
        pixels = (instances == inst) & valid
        if pixels.sum() < min_pixels:
            continue
        ys, xs = np.nonzero(pixels)
        tall = np.ptp(ys) + 1 >= TALL * (np.ptp(xs) + 1)
        yield inst, categories.get(inst, "?"), material, "tall" if tall else "other", pixels


def thirds(pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The top, middle and bottom third of an object's rows. pixels (H, W) bool with at least one pixel."""
    rows = np.nonzero(pixels)[0]
    third = (rows.max() - rows.min()) / 3
    row_of = np.arange(pixels.shape[0])[:, None]
    top, bottom = row_of <= rows.min() + third, row_of >= rows.max() - third
    return pixels & top, pixels & ~top & ~bottom, pixels & bottom


def bias_and_tilt(error: np.ndarray, pixels: np.ndarray) -> tuple[float, float]:
    """An object's mean signed error and its tilt: the mean error over the top third of its rows minus that
    over the bottom third. error (H, W) metres, pixels (H, W) bool with at least one pixel."""
    top, _, bottom = thirds(pixels)
    return float(error[pixels].mean()), float(error[top].mean() - error[bottom].mean())


def raw_returns(raw: np.ndarray, gt: np.ndarray, pixels: np.ndarray) -> dict[str, list]:
    """Per third (top, middle, bottom): the share of the object's pixels with raw depth, and the median raw
    error (metres) where there is some (None under 5 returns: a median of fewer says little)."""
    shares, errors = [], []
    for part in thirds(pixels):
        returned = part & (raw > 0)
        shares.append(float(returned.sum() / max(part.sum(), 1)))
        errors.append(float(np.median(raw[returned] - gt[returned])) if returned.sum() >= 5 else None)
    return {"raw_share": shares, "raw_error_m": errors}


def wall_of(frame, inst: int) -> str:
    """"thin" (the engine's thin-walled plastic glassware), "thick" (its glass) or "-" (not known)."""
    if frame.extra.get("family", {}).get(inst) != "glassware":
        return "-"
    return "thin" if frame.extra.get("params", {}).get(inst, {}).get("thin_plastic") else "thick"


def stats(rows: list[dict]) -> dict:
    maes = [r["mae_m"] for r in rows]
    errors = [[r["raw_error_m"][k] for r in rows if r["raw_error_m"][k] is not None] for k in range(3)]
    return {"n": len(rows), "mean_mae_m": float(np.mean(maes)), "median_mae_m": float(np.median(maes)),
            "mean_bias_m": float(np.mean([r["bias_m"] for r in rows])),
            "mean_tilt_m": float(np.mean([r["tilt_m"] for r in rows])),
            "mean_raw_share": [float(np.mean([r["raw_share"][k] for r in rows])) for k in range(3)],
            "median_raw_error_m": [float(np.median(e)) if e else None for e in errors]}


def summary(rows: list[dict], key: str) -> dict[str, dict]:
    """The rows grouped by `key` ("shape", "category")."""
    groups: dict[str, list[dict]] = {}
    for row in rows:
        groups.setdefault(row[key], []).append(row)
    return {name: stats(group) for name, group in sorted(groups.items())}


def measure(frames, method, name: str, min_pixels: int) -> dict:
    rows = []
    for i in tqdm(range(len(frames)), desc=f"objects {name}", unit="frame"):
        frame = frames[i]
        if frame.gt_depth is None or not frame.mask.any():
            continue
        depth = None
        for inst, category, material, shape, pixels in objects_of(frame, min_pixels):
            depth = checked_depth(name, method(frame), frame) if depth is None else depth
            bias, tilt = bias_and_tilt(depth - frame.gt_depth, pixels)
            rows.append({"frame": frame.source.get("id"), "instance": int(inst), "category": category,
                         "material": material, "shape": shape, "wall": wall_of(frame, int(inst)),
                         "pixels": int(pixels.sum()),
                         "mae_m": depth_metrics(depth, frame.gt_depth, pixels, **NATIVE)["mae"],
                         "bias_m": bias, "tilt_m": tilt} | raw_returns(frame.raw_depth, frame.gt_depth, pixels))
    return {"all": stats(rows) if rows else None, "by_shape": summary(rows, "shape"),
            "by_category": summary(rows, "category"), "by_wall": summary(rows, "wall"),
            "by_shape_and_wall": summary([r | {"shape_and_wall": f"{r['shape']}/{r['wall']}"} for r in rows],
                                         "shape_and_wall"), "rows": rows}


def report(name: str, result: dict) -> None:
    for part in ("all", "by_shape", "by_category", "by_wall", "by_shape_and_wall"):
        groups = {"all": result["all"]} if part == "all" else result[part]
        for group, s in groups.items():
            if s is None:
                print(f"{name}: no object to score")
                continue
            raw = " ".join(f"{share:4.0%}/{'-' if e is None else f'{e * 1000:+.0f}'}"
                           for share, e in zip(s["mean_raw_share"], s["median_raw_error_m"]))
            print(f"{name} {group:12s} n {s['n']:4d}  mean {s['mean_mae_m'] * 1000:6.1f} mm  median "
                  f"{s['median_mae_m'] * 1000:6.1f} mm  bias {s['mean_bias_m'] * 1000:+6.1f} mm  tilt "
                  f"{s['mean_tilt_m'] * 1000:+6.1f} mm  raw top/mid/bottom {raw} mm")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_method_arguments(parser, "synthetic:data/varied2")
    parser.add_argument("--min-pixels", type=int, default=100)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "object_errors.json")
    args = parser.parse_args()
    load_before = os.getloadavg()
    frames = open_data_spec(args.data, split=args.split)
    results = run_methods(frames, args.method, partial(measure, min_pixels=args.min_pixels), report)
    publish(record("object_errors", load_before, data=args.data, split=args.split, min_pixels=args.min_pixels,
                   tall_ratio=TALL, methods=results), args.json)


if __name__ == "__main__":
    main()
