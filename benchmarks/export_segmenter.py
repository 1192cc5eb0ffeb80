"""Bundles a finished segmenter run: weights + config + its ONNX export + a model card with measured numbers.

    python benchmarks/export_segmenter.py --run runs/v2-segmenter [--out src/aispo/checkpoints/segmenter-tiny-synth]
    python benchmarks/export_segmenter.py --refresh-card   # the bundled card again, after a new evaluation

Reads benchmarks/results/segmentation_eval.json (run `benchmarks/segmentation_eval.py --segmenter RUN/model`
first) for the card's numbers, so the card quotes what was measured on the bundled weights themselves. A candidate
exported elsewhere (a folder for `AISPO_CHECKPOINTS`, to run the grasp table with it) names its own evaluation:
`--out /tmp/candidate/segmenter-tiny-synth --evaluation benchmarks/results/sessionN/segmentation_eval_NAME.json`.
`--flip-evaluation JSON` (a `segmentation_eval.py --flip-average` run of the same weights) adds the masks as
`aispo complete` and `aispo segment` make them by default, averaged with the mirrored frame's.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

from aispo import atomic  # noqa: E402
from aispo.checkpoint import CONFIG_NAME, WEIGHTS_NAME, read_checkpoint_config  # noqa: E402
from aispo.export import export_onnx  # noqa: E402

DEFAULT_OUT = REPO / "src" / "aispo" / "checkpoints" / "segmenter-tiny-synth"
EVAL = REPO / "benchmarks" / "results" / "segmentation_eval.json"


def started(info: dict) -> str:
    """Where the run's weights started: a fine-tune names the model it started from."""
    init = info.get("init")
    if not init:
        return "trained from scratch"
    if (REPO / init).resolve() == DEFAULT_OUT.resolve():  # an absolute init replaces REPO in the join
        return f"fine-tuned from the segmenter bundled before it (`{init}` at that commit)"
    return f"fine-tuned from `{init}`"


def moving_average(config) -> str:
    """How a card names weights that are a moving average of the trained ones (`train.ema_decay`); "" if not.
    Shared with export_bundled.py's card."""
    decay = config.train.ema_decay
    return f"the moving average of the trained ones (`train.ema_decay` {decay})" if decay else ""


def averaged(config) -> str:
    """What the segmenter card's training line adds for averaged weights."""
    return f"; weights: {moving_average(config)}" if moving_average(config) else ""


def kept_share(value: float | None) -> str:
    return f"{value:.0%}" if value is not None else "AISPO has no MAE advantage over inpainting there, none to keep"


def flipped_section(flipped: dict | None) -> str:
    """The card's lines for the flip-averaged masks (the default of `aispo complete` and `aispo segment`)."""
    if flipped is None:
        return ""
    rows = "\n".join(f"| {name} | {m['n']} | {m['iou']:.3f} | {m['boundary_f']:.3f} | "
                     f"{kept_share(flipped['kept_advantage'].get(name))} |" for name, m in flipped["masks"].items())
    return f"""
Flip-averaged, as `aispo complete` and `aispo segment` run it by default (the class probabilities averaged with
the mirrored frame's before the threshold; `--no-flip-average` for one pass), commit {flipped['commit'][:7]}:

| frames | n | IoU | boundary F | advantage kept |
|---|---:|---:|---:|---:|
{rows}
"""


def card(info: dict, config, evaluation: dict, flipped: dict | None = None) -> str:
    masks = evaluation["masks"]
    rows = "\n".join(f"| {name} | {m['n']} | {m['iou']:.3f} | {m['boundary_f']:.3f} |" for name, m in masks.items())
    kept_lines = "\n".join(f"- {name}: {kept_share(value)}" for name, value in evaluation["kept_advantage"].items())
    whole = []
    for name, methods in evaluation["depth"].items():
        mae = {r["method"]: r["all"]["mae"] * 1000 for r in methods if r.get("all")}
        if {"raw depth", "AISPO, true mask", "AISPO, predicted mask"} <= set(mae):
            whole.append(f"- {name}: {mae['AISPO, predicted mask']:.1f} mm with this mask, "
                         f"{mae['AISPO, true mask']:.1f} mm with the true mask, {mae['raw depth']:.1f} mm raw depth")
    whole_lines = "\n".join(whole)
    return f"""# segmenter-tiny-synth

The mask predictor of `aispo complete` without `--mask` (`aispo.segmenter.MaterialSegmenter`): two logits per
pixel, transparent and specular, from RGB, the per-frame normalised raw depth and its validity. A
{len(config.model.channels)}-stage channels-last U-Net ({', '.join(map(str, config.model.channels))} channels),
trained at {config.model.input.size[0]}x{config.model.input.size[1]} on the data engine's instance materials.

- Training: {info.get('steps')} steps, batch {info.get('global_batch')}, {info.get('train_frames')} frames of
  `{info.get('data')}` ({info.get('wall_time_s', 0) / 60:.0f} CPU minutes, lr {info.get('lr')}), commit
  {str(info.get('commit'))[:7]}; {started(info)}{averaged(config)}.
- Files: `model.safetensors` + `config.json` (PyTorch), `model.onnx` (ONNX Runtime, `--backend onnxruntime`).
- Mask: a pixel is marked when its larger class probability exceeds {config.model.threshold} (`model.threshold`;
  `python benchmarks/segmenter_threshold.py` measures other thresholds for completion, docs/training-log.md).

Measured by `python benchmarks/segmentation_eval.py` (commit {evaluation['commit'][:7]}, {evaluation['date'][:10]}),
masks of one pass at native resolution:

| frames | n | IoU | boundary F |
|---|---:|---:|---:|
{rows}

Share of AISPO's object-MAE advantage over inpainting kept when AISPO gets this segmenter's mask instead of the
true one (above 100 %: AISPO's object MAE was lower with the predicted mask than with the true one):
{kept_lines}

Whole-image depth error (MAE over every pixel with ground truth) of AISPO given this mask, which also counts
what a wrong mask costs on the pixels it marks by mistake:
{whole_lines}
{flipped_section(flipped)}
Limits: trained on synthetic frames only; the real frames above are the only real masks the project has. On
them the masks are far from the synthetic ones (see `docs/img/segmentation.png`): plain opaque objects that stand
up from the table are marked, dark ones most (`benchmarks/dark_objects.py`), parts of clear bottles are missed.
Give `--mask` (or `--sam2` weights) where the mask matters.
"""


def measured(path: Path, model: Path, flip_average: bool) -> dict:
    """A segmentation_eval.py result, checked to be of `model`'s weights and of one pass or flip-averaged masks."""
    evaluation = json.loads(path.read_text())
    if Path(evaluation["segmenter"]).resolve() != model.resolve():
        sys.exit(f"{path} measured {evaluation['segmenter']}, not {model}: run "
                 f"benchmarks/segmentation_eval.py --segmenter {model} first")
    if bool(evaluation.get("flip_average")) != flip_average:
        sys.exit(f"{path}: flip_average {bool(evaluation.get('flip_average'))}, expected {flip_average}")
    return evaluation


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--run", type=Path)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--evaluation", type=Path, default=EVAL,
                        help="the segmentation_eval.py JSON the card quotes (it must have measured these weights)")
    parser.add_argument("--flip-evaluation", type=Path,
                        help="a segmentation_eval.py --flip-average JSON of the same weights, for the card")
    parser.add_argument("--refresh-card", action="store_true",
                        help="rewrite --out's MODEL_CARD.md from its own files and the last evaluation of it")
    args = parser.parse_args(argv)
    if args.refresh_card == (args.run is not None):
        parser.error("give either --run RUN or --refresh-card")
    model = args.out if args.refresh_card else args.run / "model"
    kind, config, info = read_checkpoint_config(model)
    if kind != "segmenter":
        sys.exit(f"{model}: a '{kind}' checkpoint, not a segmenter")
    evaluation = measured(args.evaluation, model, flip_average=False)
    flipped = None if args.flip_evaluation is None else measured(args.flip_evaluation, model, flip_average=True)
    if args.refresh_card:
        atomic.write_text(args.out / "MODEL_CARD.md", card(info, config, evaluation, flipped))
        print(f"rewrote {args.out / 'MODEL_CARD.md'}")
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    for name in (WEIGHTS_NAME, CONFIG_NAME):
        with atomic.writing(args.out / name) as tmp:
            shutil.copyfile(model / name, tmp)
    export_onnx(args.out, args.out)
    atomic.write_text(args.out / "MODEL_CARD.md", card(info, config, evaluation, flipped))
    print(f"bundled {model} -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
