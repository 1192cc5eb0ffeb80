"""`aispo eval`: the paper's depth table (RMSE, MAE, REL, delta 1.05/1.10/1.25) for one method on one dataset.

    aispo eval --data FORMAT:PATH [--split test] [--method aispo|raw|inpaint|unet] [--checkpoint DIR]
               --preset transcg|cleargrasp|dreds|native [--json FILE] [--limit N]

Object pixels (the frame's non-Lambertian mask) and the whole image are scored per image under the named
protocol, then averaged over images; the output names the protocol and how many images counted. The silhouette
errors (`aispo.metrics.silhouette_errors`: how much of the objects' outline bleeds onto the background or erodes
into it) are scored at the frame's own resolution whatever the protocol: a grasp planner sees that depth.
"""

from __future__ import annotations

from typing import Any

from tqdm import tqdm

from .methods import checked_depth
from .metrics import METRIC_KEYS, SILHOUETTE_KEYS, frame_metrics, get_protocol, mean_over_images, silhouette_errors

LABELS = {"rmse": "RMSE", "mae": "MAE", "rel": "REL", "delta_105": "δ1.05", "delta_110": "δ1.10",
          "delta_125": "δ1.25"}


def evaluate(frames, method, method_name: str, protocol: str = "native", limit: int | None = None,
             progress: bool = True) -> dict[str, Any]:
    """Score `method` (Frame -> (H, W) metres) on every frame with ground truth."""
    proto = get_protocol(protocol)
    n = len(frames) if limit is None else min(limit, len(frames))
    objects, alls, silhouettes, per_frame, skipped = [], [], [], [], 0
    for i in tqdm(range(n), desc=f"eval {method_name}", unit="frame", disable=not progress):
        frame = frames[i]
        if frame.gt_depth is None:
            skipped += 1
            continue
        depth = checked_depth(method_name, method(frame), frame)
        scores = frame_metrics(depth, frame.gt_depth, frame.mask, proto)
        scores["silhouette"] = silhouette_errors(depth, frame.gt_depth, frame.mask, min_depth=proto.min_depth,
                                                 max_depth=proto.max_depth)
        objects.append(scores["object"])
        alls.append(scores["all"])
        silhouettes.append(scores["silhouette"])
        per_frame.append({"frame": str(frame.source.get("id", i)), **scores})
    return {
        "protocol": proto.name,
        "protocol_description": proto.description,
        "method": method_name,
        "n_images": len(alls),
        "n_images_with_objects": sum(o is not None for o in objects),
        "n_without_gt": skipped,
        "object": mean_over_images(objects),
        "all": mean_over_images(alls),
        "silhouette": counted_mean(silhouettes, SILHOUETTE_KEYS),
        "per_frame": per_frame,
    }


def counted_mean(rows: list[dict[str, float] | None], keys: tuple[str, ...] = METRIC_KEYS) -> dict[str, float] | None:
    """`mean_over_images` of `keys`, with how many images scored; None if none did."""
    mean = mean_over_images(rows, keys)
    return None if mean is None else {"n_images": sum(r is not None for r in rows), **mean}


def _cells(scores: dict | None) -> list[str]:
    if scores is None:
        return ["-"] * len(METRIC_KEYS)
    return [f"{scores[k]:.3f}" if k in ("rmse", "mae", "rel") else f"{scores[k]:.2f}" for k in METRIC_KEYS]


def markdown_table(results: list[dict[str, Any]], group: str = "object") -> str:
    """One row per result: method, images, then the six metrics of `group` ("object" or "all")."""
    head = "| method | images | " + " | ".join(LABELS[k] for k in METRIC_KEYS) + " |"
    rule = "|---|---:|" + "---:|" * len(METRIC_KEYS)
    rows = [f"| {r['method']} | {r['n_images_with_objects'] if group == 'object' else r['n_images']} | "
            + " | ".join(_cells(r[group])) + " |" for r in results]
    return "\n".join([head, rule, *rows])
