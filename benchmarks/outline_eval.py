"""Depth on the objects' outlines against their interiors: where a completion that smooths across an edge goes wrong.

    python benchmarks/outline_eval.py --data synthetic:data/grasp --split test \
        --method v16=aispo --method v19=aispo:runs/v19-silhouette/model --method unet=unet \
        [--width 2] [--json benchmarks/results/outline_eval.json]

A grasp planner back-projects the completed depth inside the target's mask. Pixels on the mask's outline whose
depth lies between the object and what is behind it become points beside the object, and the hand opens too wide
for it. Per method and frame: MAE and δ1.05 on the outline (mask pixels within `--width` pixels of its edge, native
resolution) and on the interior (the rest of the mask), then the mean over frames; both with valid ground truth.
The silhouette errors (`aispo.metrics.silhouette_errors`, same width, 1 cm tolerance) say which way an outline
is wrong: `bleed` (the object spills onto its background: grasps open too wide) or `erosion` (its rim falls to the
background: fingers land on it). Then the whole mask: its MAE / δ1.05 and its median signed error (prediction
minus truth, positive = too far from the camera), per frame and averaged. Each also per material, where the frames
label their instances' materials.
"""

from __future__ import annotations

import argparse
import os
import sys
from functools import partial
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from method_runs import add_method_arguments, run_methods  # noqa: E402

from aispo.data import open_data_spec  # noqa: E402
from aispo.evaluate import counted_mean  # noqa: E402
from aispo.losses import silhouette_band  # noqa: E402
from aispo.methods import checked_depth  # noqa: E402
from aispo.metrics import SILHOUETTE_KEYS, depth_metrics, get_protocol, silhouette_errors  # noqa: E402

NATIVE = {"min_depth": get_protocol("native").min_depth, "max_depth": get_protocol("native").max_depth}


def outline_and_interior(mask: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(outline, interior) of an (H, W) bool mask: its pixels on the inner side of `silhouette_band` (the training
    loss's band, so a mask cut by the image edge has no outline there), and the rest."""
    band = silhouette_band(torch.from_numpy(mask)[None, None], width)[0, 0].numpy()
    return mask & band, mask & ~band


def material_masks(frame) -> dict[str, np.ndarray]:
    """The frame's mask split by the materials its instances are labelled with (empty parts left out). A part's
    outer band can hold another material's pixels where two objects touch: its bleed counts them too."""
    if frame.instances is None or not frame.material:
        return {}
    parts = {}
    for material in sorted(set(frame.material.values())):
        ids = [i for i, m in frame.material.items() if m == material]
        part = frame.mask & np.isin(frame.instances, ids)
        if part.any():
            parts[material] = part
    return parts


def median_error(depth: np.ndarray, gt: np.ndarray, mask: np.ndarray) -> dict | None:
    """{'median_error_m': median of prediction minus truth} over the mask's pixels with valid ground truth."""
    use = mask & np.isfinite(gt) & (gt >= NATIVE["min_depth"]) & (gt <= NATIVE["max_depth"])
    return {"median_error_m": float(np.median(depth[use] - gt[use]))} if use.any() else None


def measure(frames, method, name: str, width: int) -> dict:
    groups: dict[str, dict[str, list]] = {}
    for i in tqdm(range(len(frames)), desc=f"outline {name}", unit="frame"):
        frame = frames[i]
        if frame.gt_depth is None or not frame.mask.any():
            continue
        depth = checked_depth(name, method(frame), frame)
        for group, mask in {"all": frame.mask, **material_masks(frame)}.items():
            rows = groups.setdefault(group, {"outline": [], "interior": [], "silhouette": [], "object": [],
                                             "offset": []})
            edge, inner = outline_and_interior(mask, width)
            rows["outline"].append(depth_metrics(depth, frame.gt_depth, edge, **NATIVE))
            rows["interior"].append(depth_metrics(depth, frame.gt_depth, inner, **NATIVE))
            rows["silhouette"].append(silhouette_errors(depth, frame.gt_depth, mask, width=width, **NATIVE))
            rows["object"].append(depth_metrics(depth, frame.gt_depth, mask, **NATIVE))
            rows["offset"].append(median_error(depth, frame.gt_depth, mask))
    summary = {group: {"outline": counted_mean(rows["outline"]), "interior": counted_mean(rows["interior"]),
                       "silhouette": counted_mean(rows["silhouette"], SILHOUETTE_KEYS),
                       "object": counted_mean(rows["object"]),
                       "offset": counted_mean(rows["offset"], ("median_error_m",))}
               for group, rows in groups.items()}
    empty = dict.fromkeys(("outline", "interior", "silhouette", "object", "offset"))
    return {**summary.pop("all", empty), "by_material": summary}


def report(name: str, result: dict) -> None:
    for group, part in {"all": result, **result["by_material"]}.items():
        o, n, s, whole, off = (part[k] for k in ("outline", "interior", "silhouette", "object", "offset"))
        if None in (o, n, s, whole, off):  # no frame had both an outline and an interior with ground truth
            print(f"{name} {group}: no frame to score")
            continue
        print(f"{name} {group}: object {whole['mae'] * 1000:.1f} mm / {whole['delta_105']:.1f} %, median error "
              f"{off['median_error_m'] * 1000:+.1f} mm; outline {o['mae'] * 1000:.1f} mm / {o['delta_105']:.1f} %, "
              f"interior {n['mae'] * 1000:.1f} mm / {n['delta_105']:.1f} % ({o['n_images']} frames); bleed "
              f"{s['bleed']:.1f} %, erosion {s['erosion']:.1f} %")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_method_arguments(parser, "synthetic:data/grasp")
    parser.add_argument("--width", type=int, default=2, help="outline width in pixels (default 2)")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "outline_eval.json")
    args = parser.parse_args()
    load_before = os.getloadavg()
    frames = open_data_spec(args.data, split=args.split)
    results = run_methods(frames, args.method, partial(measure, width=args.width), report)
    publish(record("outline_eval", load_before, data=args.data, split=args.split, width_px=args.width,
                   methods=results), args.json)


if __name__ == "__main__":
    main()
