"""How far the confidence map can be trusted: calibration of a model's confidence head, fitted and reported.

    python benchmarks/confidence_calibration.py --checkpoint runs/v3-aispo/model --data data/varied2 [--write]

The confidence is the probability that a pixel's completed depth is within 5 % of the truth (δ1.05). Each frame
goes through `DepthCompleter.complete` at its native resolution (what a user gets: sensor depth kept outside the
mask), and every valid ground-truth pixel is one (confidence, right?) pair. A temperature T for the logits is
fitted on the val split (the one number that minimises the cross-entropy, by a grid over log T); the test split
and the real ClearGrasp D435 frames then report, before and after T: expected calibration error (10 equal-width
bins, all pixels and object pixels), Brier score, and the reliability table. --write stores T in the
checkpoint's config.json (`model.decoder.confidence_temperature`). Writes benchmarks/results/
confidence_calibration.json and the `confidence` section of docs/results.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import replace_section  # noqa: E402
from frames import REAL_D435  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.checkpoint import CONFIG_NAME, read_checkpoint_config  # noqa: E402
from aispo.data import open_dataset  # noqa: E402
from aispo.infer import DepthCompleter  # noqa: E402
from aispo.losses import DELTA_CONFIDENT  # noqa: E402
from aispo.runtime import git_commit, machine_info  # noqa: E402

RESULTS = REPO / "benchmarks" / "results"
BINS = 10
EPS = 1e-6


def pixel_pairs(completer: DepthCompleter, frames, max_frames: int, stride: int = 2) -> dict[str, np.ndarray]:
    """Logits (at T = 1), right (δ < 1.05) and object flags of every `stride`-th valid pixel of the frames."""
    temperature = _temperature(completer)
    logits, right, objects = [], [], []
    for i in range(min(max_frames, len(frames))):
        frame = frames[i]
        if not (frame.raw_depth > 0).any():
            continue  # nothing measured: the completer refuses such a frame (as evaluation skips it)
        mask = frame.mask.astype(bool)
        result = completer.complete(frame.rgb, frame.raw_depth, mask if mask.any() else None)
        gt = frame.gt_depth
        valid = np.isfinite(gt) & (gt > 0) & (result.depth > 0)
        keep = np.zeros_like(valid)
        keep[::stride, ::stride] = valid[::stride, ::stride]
        p = np.clip(result.confidence[keep], EPS, 1 - EPS)
        logits.append(np.log(p / (1 - p)) * temperature)  # undo the checkpoint's own T
        ratio = np.maximum(result.depth[keep] / gt[keep], gt[keep] / result.depth[keep])
        right.append(ratio < DELTA_CONFIDENT)
        objects.append(mask[keep])
    return {"logits": np.concatenate(logits), "right": np.concatenate(right), "object": np.concatenate(objects)}


def _temperature(completer: DepthCompleter) -> float:
    model = completer.model
    return float(model.cfg.decoder.confidence_temperature) if model is not None else 1.0


def cross_entropy(logits: np.ndarray, right: np.ndarray, temperature: float) -> float:
    z = logits / temperature
    # log(1 + e^-z) for the right pixels, log(1 + e^z) for the others, computed stably
    return float(np.mean(np.logaddexp(0, np.where(right, -z, z))))


def fit_temperature(logits: np.ndarray, right: np.ndarray) -> float:
    grid = np.exp(np.linspace(np.log(0.2), np.log(5.0), 161))
    losses = [cross_entropy(logits, right, t) for t in grid]
    return float(grid[int(np.argmin(losses))])


def calibration(logits: np.ndarray, right: np.ndarray, temperature: float) -> dict:
    """ECE, Brier score and the reliability table of sigmoid(logits / T) against `right`."""
    p = 1 / (1 + np.exp(-logits / temperature))
    bins = np.minimum((p * BINS).astype(int), BINS - 1)
    table, ece = [], 0.0
    for b in range(BINS):
        sel = bins == b
        if not sel.any():
            continue
        conf, acc = float(p[sel].mean()), float(right[sel].mean())
        ece += sel.mean() * abs(conf - acc)
        table.append({"bin": f"{b / BINS:.1f}-{(b + 1) / BINS:.1f}", "pixels": int(sel.sum()),
                      "mean_confidence": round(conf, 3), "fraction_right": round(acc, 3)})
    return {"pixels": int(len(p)), "fraction_right": round(float(right.mean()), 4),
            "mean_confidence": round(float(p.mean()), 4), "ece": round(float(ece), 4),
            "brier": round(float(np.mean((p - right) ** 2)), 4), "reliability": table}


def report(pairs: dict[str, np.ndarray], temperature: float) -> dict:
    out = {}
    for name, sel in (("all", slice(None)), ("object", pairs["object"])):
        logits, right = pairs["logits"][sel], pairs["right"][sel]
        out[name] = {"before": calibration(logits, right, 1.0), "after": calibration(logits, right, temperature)}
    return out


def write_temperature(folder: Path, temperature: float) -> None:
    record = json.loads((folder / CONFIG_NAME).read_text())
    record["config"]["model"]["decoder"]["confidence_temperature"] = round(temperature, 4)
    read_checkpoint_config(folder)  # still a valid checkpoint before we touch it
    atomic.write_json(folder / CONFIG_NAME, record, indent=2)


def markdown(result: dict) -> str:
    lines = [f"Confidence head of `{result['checkpoint']}`: temperature T = {result['temperature']:.3f} fitted on "
             f"{result['val_frames']} val frames; `python benchmarks/confidence_calibration.py`, commit "
             f"{result['commit'][:7]}, {result['date'][:10]}. ECE: expected calibration error over 10 bins "
             f"(0 = the confidence is the fraction of right pixels).", "",
             "| frames | pixels | right (δ<1.05) | mean confidence | ECE before T | ECE after T | Brier after T |",
             "|---|---|---|---|---|---|---|"]
    for split, parts in result["splits"].items():
        for name, r in parts.items():
            a, b = r["after"], r["before"]
            lines.append(f"| {split}, {name} pixels | {a['pixels']} | {a['fraction_right']:.1%} | "
                         f"{a['mean_confidence']:.3f} | {b['ece']:.3f} | {a['ece']:.3f} | {a['brier']:.3f} |")
    test = result["splits"]["synthetic test"]["object"]["after"]["reliability"]
    lines += ["", "Reliability on the synthetic test split, object pixels (after T):", "",
              "| confidence | pixels | mean confidence | fraction right |", "|---|---|---|---|"]
    lines += [f"| {r['bin']} | {r['pixels']} | {r['mean_confidence']:.2f} | {r['fraction_right']:.2f} |" for r in test]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", type=Path, required=True)
    parser.add_argument("--data", type=Path, required=True, help="a synthetic dataset with val and test splits")
    parser.add_argument("--max-frames", type=int, default=120)
    parser.add_argument("--write", action="store_true", help="store the fitted T in the checkpoint's config.json")
    parser.add_argument("--json", type=Path, default=RESULTS / "confidence_calibration.json")
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args(argv)

    calibrate(args.checkpoint, args.data, args.max_frames, args.write, args.json, not args.no_doc)
    return 0


def calibrate(checkpoint: Path, data: Path, max_frames: int = 120, write: bool = False,
              json_path: Path = RESULTS / "confidence_calibration.json", doc: bool = True) -> dict:
    """Fit T on the val split, report the test split and the real frames; with `write`, store T."""
    completer = DepthCompleter.from_pretrained(checkpoint, segmenter=None)
    if completer.model is None or completer.model.decoder.confidence_head is None:
        raise SystemExit(f"{checkpoint}: this model has no confidence head (model.decoder.confidence)")
    val = open_dataset(data, format="synthetic", split="val")
    fit = pixel_pairs(completer, val, max_frames)
    temperature = fit_temperature(fit["logits"], fit["right"])
    print(f"T = {temperature:.3f} from {len(fit['right'])} val pixels", flush=True)
    splits = {"synthetic val (fit)": report(fit, temperature)}
    test = open_dataset(data, format="synthetic", split="test")
    splits["synthetic test"] = report(pixel_pairs(completer, test, max_frames), temperature)
    real = open_dataset(REAL_D435, format="cleargrasp")
    splits["real D435 (ClearGrasp)"] = report(pixel_pairs(completer, real, len(real), stride=1), temperature)
    shown = checkpoint.resolve().relative_to(REPO) if checkpoint.resolve().is_relative_to(REPO) else checkpoint
    result = {"checkpoint": str(shown), "temperature": temperature, "val_frames": min(max_frames, len(val)),
              "splits": splits, "machine": machine_info(), "commit": git_commit(),
              "date": datetime.now(UTC).isoformat(timespec="seconds")}
    atomic.write_json(json_path, result, indent=2)
    print(markdown(result))
    if doc:
        replace_section(REPO / "docs" / "results.md", "confidence", markdown(result))
    if write:
        write_temperature(checkpoint, temperature)
        print(f"wrote T = {temperature:.3f} into {checkpoint / CONFIG_NAME}")
    return result


if __name__ == "__main__":
    sys.exit(main())
