"""How much raw depth opaque objects lose along their rims: the real D435 frames against the engine's frames.

    python benchmarks/rim_holes.py --data synthetic:data/plain --data synthetic:data/plainedge \
        [--json benchmarks/results/rim_holes.json]

Real side: the opaque objects that stand on the two ClearGrasp D435 frames (a glasses case, a wallet, an earphone
case's two halves, a geode, a lidded box), each cut by OpenCV's GrabCut from a box drawn once around it on the
colour frame (`OPAQUE_BOXES`; GrabCut works on opaque things, not on clear plastic), less the true mask of the
transparent objects. Engine side: every diffuse object (and, for comparison, every transparent one) of at least
`--min-object-pixels` on `--frames` evenly spaced frames of each data set. For each object: the share of pixels
without raw depth in the band `--band` pixels wide inside its outline, in the band as wide outside it (other
objects left out) and in the interior; the band is in pixels of a 320-pixel-wide frame, scaled to each frame's
width. The segmenter reads rim holes as glass on the real frames (filling the real rims' holes turns its false
positives off: `dark_objects.py`, docs/training-log.md, session 37), so how much depth rims lose on each side of
the outline, opaque against transparent and engine against real, is what this compares.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402

from aispo.data import open_data_spec  # noqa: E402

REAL = "cleargrasp:tests/testdata/cleargrasp-real-d435"
# (x0, y0, x1, y1) at the native 1280 x 720, drawn around each opaque object standing on the table
OPAQUE_BOXES = {
    "000000080": {"glasses case": (120, 150, 420, 355), "wallet": (1000, 130, 1280, 300)},
    "000000123": {"geode": (520, 125, 668, 252), "lidded box": (628, 95, 732, 190),
                  "earphone case, left": (738, 515, 884, 720), "earphone case, right": (878, 550, 1034, 720)},
}


def bands(mask: np.ndarray, others: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(inner band, outer band, interior) of `mask` (H, W) bool, the bands `width` pixels wide; the outer band
    leaves out `others` (H, W) bool."""
    kernel = np.ones((2 * width + 1, 2 * width + 1), np.uint8)
    grown = cv2.dilate(mask.astype(np.uint8), kernel) > 0
    interior = cv2.erode(mask.astype(np.uint8), kernel) > 0
    return mask & ~interior, grown & ~mask & ~others, interior


def missing_shares(raw_depth: np.ndarray, mask: np.ndarray, others: np.ndarray,
                   width: int) -> dict[str, float | None]:
    """The share of pixels without raw depth in each of `bands` (None for an empty one)."""
    names = ("inner_rim", "outer_rim", "interior")
    return {name: float((raw_depth[part] <= 0).mean()) if part.any() else None
            for name, part in zip(names, bands(mask, others, width))}


def grabcut(rgb: np.ndarray, box: tuple[int, int, int, int], iterations: int = 5) -> np.ndarray:
    """(H, W) bool: GrabCut's foreground inside `box` (x0, y0, x1, y1) of the (H, W, 3) uint8 RGB frame."""
    x0, y0, x1, y1 = box
    labels = np.zeros(rgb.shape[:2], np.uint8)
    background, foreground = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    cv2.grabCut(bgr, labels, (x0, y0, x1 - x0, y1 - y0), background, foreground, iterations, cv2.GC_INIT_WITH_RECT)
    return np.isin(labels, (cv2.GC_FGD, cv2.GC_PR_FGD))


def real_objects(spec: str, band: float) -> list[dict]:
    frames = open_data_spec(spec)
    rows = []
    for frame in (frames[i] for i in range(len(frames))):
        width = max(1, round(band * frame.rgb.shape[1] / 320))
        boxes = OPAQUE_BOXES.get(str(frame.source["id"]), {})
        cut = {name: grabcut(frame.rgb, box) & ~frame.mask for name, box in boxes.items()}
        for name, mask in cut.items():
            others = frame.mask.copy()  # the glass and the other opaque objects stay out of the outer band
            for other, their_mask in cut.items():
                if other != name:
                    others |= their_mask
            rows.append({"frame": str(frame.source["id"]), "object": name, "pixels": int(mask.sum()),
                         **missing_shares(frame.raw_depth, mask, others, width)})
    return rows


def engine_objects(spec: str, frames: int, band: float, min_pixels: int) -> tuple[dict[str, list[dict]], float]:
    """Per material, each object's `missing_shares`; and the mean share missing on the background (table, walls)."""
    data = open_data_spec(spec, split="train")
    rows: dict[str, list[dict]] = {"diffuse": [], "transparent": []}
    background = []
    for index in np.linspace(0, len(data) - 1, min(frames, len(data))).astype(int):
        frame = data[int(index)]
        background.append(float((frame.raw_depth[frame.instances == 0] <= 0).mean()))
        width = max(1, round(band * frame.rgb.shape[1] / 320))
        for instance, material in frame.material.items():
            mask = frame.instances == instance
            if material in rows and mask.sum() >= min_pixels:
                others = (frame.instances > 0) & ~mask
                rows[material].append(missing_shares(frame.raw_depth, mask, others, width))
    return rows, float(np.mean(background))


def summary(rows: list[dict]) -> dict:
    """Per band: the mean over objects and its quartiles."""
    out: dict = {"objects": len(rows)}
    for name in ("inner_rim", "outer_rim", "interior"):
        values = np.array([r[name] for r in rows if r[name] is not None])
        if len(values):
            out[name] = {"mean": float(values.mean()),
                         "quartiles": np.percentile(values, [25, 50, 75]).round(3).tolist()}
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--real", default=REAL, help="FORMAT:PATH of the real frames OPAQUE_BOXES names")
    parser.add_argument("--data", action="append", default=[], help="FORMAT:PATH of engine frames (repeatable)")
    parser.add_argument("--frames", type=int, default=100, help="engine frames per data set")
    parser.add_argument("--band", type=float, default=5.0, help="band width in pixels of a 320-pixel-wide frame")
    parser.add_argument("--min-object-pixels", type=int, default=500, help="smallest engine object (240x320)")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks/results/rim_holes.json")
    args = parser.parse_args(argv)
    load = os.getloadavg()
    real = real_objects(args.real, args.band)
    engine = {}
    for spec in args.data:
        rows, background = engine_objects(spec, args.frames, args.band, args.min_object_pixels)
        engine[spec] = {**{material: summary(found) for material, found in rows.items()},
                        "background_missing": background}
    parts = ("inner_rim", "outer_rim", "interior")
    print("missing raw depth: inner rim / outer rim / interior")
    for r in real:
        print(f"real {r['frame']} {r['object']} ({r['pixels']} px): "
              + " / ".join("-" if r[k] is None else f"{r[k]:.0%}" for k in parts))
    real_summary = summary(real)

    def means(s: dict) -> str:
        return f"({s['objects']} objects): " + " / ".join(f"{s[k]['mean']:.0%}" for k in parts if k in s)

    print("real opaque " + means(real_summary))
    for spec, found in engine.items():
        for material in ("diffuse", "transparent"):
            print(f"{spec} {material} " + means(found[material]))
        print(f"{spec} background: {found['background_missing']:.0%} missing")
    publish(record("rim_holes", load, real=args.real, band_px_at_320=args.band, real_objects=real,
                   real_summary=real_summary, engine=engine, frames=args.frames), args.json)


if __name__ == "__main__":
    main()
