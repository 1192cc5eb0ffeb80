"""Exports a finished stage-2 run as the bundled model, with a model card of what made it and how it scores.

    python benchmarks/export_bundled.py [--run runs/tiny-aispo] [--prior runs/tiny-prior]
                                        [--data data/synth] [--out checkpoints/aispo-tiny-synth]

Writes OUT/config.json + OUT/model.safetensors (the run's model, unchanged), OUT/model.onnx (`aispo export`:
the ONNX Runtime backend) and OUT/MODEL_CARD.md, and benchmarks/results/bundled_model.json; a model with a
confidence head gets its temperature fitted first (`confidence_calibration.py`, stored in OUT/config.json).
The metrics are measured here, now, on the engine's test split and
the real ClearGrasp frames, next to raw depth and OpenCV inpainting.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from datetime import UTC, datetime
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "benchmarks"))

from export_segmenter import moving_average  # noqa: E402
from frames import REAL_D435  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.checkpoint import read_checkpoint_config  # noqa: E402
from aispo.data import open_dataset  # noqa: E402
from aispo.evaluate import evaluate, markdown_table  # noqa: E402
from aispo.methods import get_method  # noqa: E402
from aispo.runtime import git_commit, machine_info  # noqa: E402
from aispo.synth.generate import SCATTER_RANGES  # noqa: E402

BUNDLED = REPO / "checkpoints" / "aispo-tiny-synth"
BUNDLED_RECORD = REPO / "benchmarks" / "results" / "bundled_model.json"  # describes the model in BUNDLED
TARGET = {"mae": 0.015, "delta_105": 80.0}  # synthetic novel-shape test split, object pixels
REAL_TARGET = {"mae": 0.025, "delta_105": 60.0}  # mean over the real D435 frames, object pixels


# How users get depth: one pass (the Python API, `aispo live`) and averaged with the mirrored frame (`aispo complete`).
REAL_PASSES = {"one pass": "aispo", "flip-averaged": "aispo-flip"}


def real_scores(checkpoint: Path) -> dict[str, dict]:
    """Object-pixel scores on the real ClearGrasp D435 frames at native resolution, per frame and mean, for each
    of `REAL_PASSES`."""
    real = open_dataset(REAL_D435, format="cleargrasp")
    return {name: evaluate(real, get_method(method, checkpoint), str(checkpoint), "native", progress=False)
            for name, method in REAL_PASSES.items()}


def better_on_real(candidate: dict[str, dict], current: dict[str, dict]) -> bool:
    """The candidate replaces the bundled model only when it is better on the real frames as users get them: lower
    mean MAE and higher mean δ1.05, both in one pass and flip-averaged (session 25 exported a model that was better
    in one pass only and worse flip-averaged, on the synthetic splits and on the grasp table: `aispo complete`'s
    output got worse)."""
    def better(c: dict, b: dict) -> bool:
        return c["mae"] < b["mae"] and c["delta_105"] > b["delta_105"]
    return all(better(candidate[name]["object"], current[name]["object"]) for name in REAL_PASSES)


def copy_model(model_dir: Path, out: Path) -> None:
    """The run's model files into `out`, weights first: config.json marks a complete folder."""
    out.mkdir(parents=True, exist_ok=True)
    for name in ("model.safetensors", "config.json"):
        with atomic.writing(out / name) as tmp:
            shutil.copyfile(model_dir / name, tmp)


def compare(data: Path, models: dict[str, Path], info: dict, prior_info: dict, method: str = "aispo") -> dict:
    """Raw depth, inpainting and each model (`aispo.methods` name `method`) on the synthetic test split and the
    real D435 frames."""
    test = open_dataset(data, format="synthetic", split="test")
    real = open_dataset(REAL_D435, format="cleargrasp")
    methods = {"raw depth": ("raw", None), "OpenCV inpainting": ("inpaint", None),
               **{name: (method, folder) for name, folder in models.items()}}
    results = {"synthetic_test": [], "real_cleargrasp": []}
    for label, (method, ckpt) in methods.items():
        results["synthetic_test"].append(evaluate(test, get_method(method, ckpt), label, "native", progress=False))
        results["real_cleargrasp"].append(evaluate(real, get_method(method, ckpt), label, "native", progress=False))
    return {"models": {k: str(v) for k, v in models.items()}, "data": str(data), "info": info,
            "prior_info": prior_info, "results": results, "machine": machine_info(), "commit": git_commit(),
            "date": datetime.now(UTC).isoformat(timespec="seconds")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--run", type=Path, default=REPO / "runs" / "v1-aispo")
    parser.add_argument("--prior", type=Path, default=None,
                        help="the stage-1 run whose shape encoder the model carries; omitted: it kept the bundled "
                             "model's (fine-tuned with --init and no --prior), described by bundled_model.json")
    parser.add_argument("--data", type=Path, default=REPO / "data" / "varied")
    parser.add_argument("--out", type=Path, default=BUNDLED)
    parser.add_argument("--force", action="store_true", help="replace the bundled model even if not better")
    args = parser.parse_args(argv)

    model_dir = args.run / "model"
    _, config, info = read_checkpoint_config(model_dir)
    previous = json.loads(BUNDLED_RECORD.read_text()) if BUNDLED_RECORD.is_file() else None
    run_record = args.run / "run.json"  # the learning rate the run used (`aispo train --lr` overrides the config's)
    if run_record.is_file():  # the learning rate and precision the run used, where the model's info lacks them
        run = json.loads(run_record.read_text())
        info = {"lr": run.get("lr"), "amp_bf16": run.get("amp_bf16"), **info}
    if args.prior is not None:
        _, _, prior_info = read_checkpoint_config(args.prior / "model")
        prior_notes = None
    else:  # a fresh machine has no stage-1 run: the inherited encoder's record travels with the bundled model
        if previous is None:
            raise SystemExit(f"--prior is needed: without it the shape encoder's record is read from {BUNDLED_RECORD}, "
                             "which does not exist")
        prior_info = previous["prior_info"]
        prior_notes = [note for note in previous["limitations"] if note.startswith("The stage-1")]
    candidate = real_scores(model_dir)
    if (args.out / "config.json").is_file():
        current = real_scores(args.out)
        for name in REAL_PASSES:
            c, b = candidate[name]["object"], current[name]["object"]
            print(f"real D435 frames, object pixels, {name}: candidate MAE {c['mae'] * 1000:.1f} mm, δ1.05 "
                  f"{c['delta_105']:.1f} %; bundled MAE {b['mae'] * 1000:.1f} mm, δ1.05 {b['delta_105']:.1f} %")
        if not better_on_real(candidate, current) and not args.force:
            record = compare(args.data, {"candidate": model_dir, "bundled": args.out}, info, prior_info)
            record["real_passes"] = {"candidate": candidate, "bundled": current}  # what the rule judged
            atomic.write_json(REPO / "benchmarks" / "results" / "candidate_model.json", record, indent=2)
            print(f"not exported: {model_dir} is not better than {args.out} on the real frames; both measured in "
                  f"benchmarks/results/candidate_model.json")
            return 1
    copy_model(model_dir, args.out)
    (args.out / "model.onnx").unlink(missing_ok=True)  # an older model's export must not outlive it
    if config.model.decoder.confidence:
        from confidence_calibration import calibrate

        calibrate(args.out, args.data, write=True)
    from aispo.export import export_onnx

    export_onnx(args.out, args.out)

    results = compare(args.data, {"AISPO (tiny)": args.out}, info, prior_info)["results"]
    ours = results["synthetic_test"][-1]["object"]
    met = {k: (ours[k] <= v if k == "mae" else ours[k] >= v) for k, v in TARGET.items()}
    real_ours = results["real_cleargrasp"][-1]["object"]
    met.update({f"real_{k}": (real_ours[k] <= v if k == "mae" else real_ours[k] >= v) for k, v in REAL_TARGET.items()})
    inpaint = results["synthetic_test"][1]["object"]
    beats_inpaint = all(ours[k] < inpaint[k] if k in ("rmse", "mae", "rel") else ours[k] > inpaint[k]
                        for k in ours)
    per_frame = zip(results["real_cleargrasp"][-1]["per_frame"], results["real_cleargrasp"][1]["per_frame"])
    beats_inpaint_real = {a["frame"]: a["object"]["mae"] < b["object"]["mae"]
                          and a["object"]["delta_105"] > b["object"]["delta_105"] for a, b in per_frame}
    record = {"info": info, "prior_info": prior_info, "results": results, "target": TARGET,
              "real_target": REAL_TARGET, "target_met": met,
              "better_than_inpainting_on_every_metric": beats_inpaint,
              "beats_inpainting_on_each_real_frame": beats_inpaint_real, "machine": machine_info(),
              "commit": git_commit(), "date": datetime.now(UTC).isoformat(timespec="seconds")}
    record["limitations"] = limitations(args.prior, args.data, config, prior_notes)
    record["lineage"] = lineage(info, args.out, previous if args.out.resolve() == BUNDLED.resolve() else None)
    atomic.write_json(BUNDLED_RECORD, record, indent=2)
    atomic.write_text(args.out / "MODEL_CARD.md", card(config, info, prior_info, results, met, beats_inpaint, record))
    print(f"exported {model_dir} -> {args.out}; target met: {met}; beats inpainting: {beats_inpaint}, "
          f"on each real frame: {beats_inpaint_real}")
    return 0


def lineage(info: dict, out: Path, previous: dict | None) -> list[dict]:
    """The stage-2 runs behind the model, oldest first, each with what it trained on and how the model it made
    scored on the real frames. A run fine-tuned from the bundled folder (`aispo train --init`) inherits the
    bundled model's lineage plus that model; a run trained from anything else starts a new one."""
    init = info.get("init")
    if previous is None or not init:
        return []
    # `aispo train` records --init as typed: relative to where it ran, the repository root as a rule
    if out.resolve() not in {Path(init).resolve(), (REPO / init).resolve()}:
        print(f"lineage: the run started from {init}, not from {out}; the model card lists this run alone")
        return []
    return [*previous.get("lineage", []), lineage_entry(previous)]


def lineage_entry(record: dict) -> dict:
    """One bundled model's stage-2 run, from its bundled_model.json record."""
    info = record["info"]
    real = record["results"]["real_cleargrasp"][-1]["object"]
    return {"date": record["date"], "commit": info.get("commit"), "data": info.get("data"), "init": info.get("init"),
            "steps": info.get("steps"), "global_batch": info.get("global_batch"), "lr": info.get("lr"),
            "wall_time_s": info.get("wall_time_s"),
            "real_object": {"mae": real["mae"], "delta_105": real["delta_105"]}}


def lineage_lines(record: dict) -> list[str]:
    """The model card's table of the fine-tunes behind the model, and their total."""
    chain = record.get("lineage", [])
    if not chain:
        return []
    rows = [*chain, lineage_entry(record)]
    steps = sum(r.get("steps") or 0 for r in rows)
    hours = sum(r.get("wall_time_s") or 0 for r in rows) / 3600
    lines = ["", f"Stage 2 is a chain of {len(rows)} runs, each fine-tuned from the one before: {steps} steps and "
             f"{hours:.1f} h of training in all (the last row is this model; real D435 scores as measured when each "
             "was exported, so rows measured under older evaluation code can differ from a rerun):", "",
             "| exported | data | steps | wall time (min) | real D435 MAE (mm) | real D435 δ1.05 (%) |",
             "|---|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['date'][:10]} | `{r.get('data')}` | {r.get('steps')} | "
                     f"{(r.get('wall_time_s') or 0) / 60:.0f} | {r['real_object']['mae'] * 1000:.1f} | "
                     f"{r['real_object']['delta_105']:.1f} |")
    return lines


def prior_reference_losses(data: Path, config) -> dict[str, float]:
    """The stage-1 validation loss of two outputs that know no shape: a constant, and a vertical ramp inside
    the mask (the per-object alignment turns it into "farther up the image" or its opposite)."""
    import torch

    from aispo.data.loader import FrameTensorDataset
    from aispo.data.transforms import FrameTransform
    from aispo.losses import shape_prior_loss

    spec = config.model.input
    h, w = spec.size
    frames = FrameTensorDataset(open_dataset(data, format="synthetic", split="val"),
                                FrameTransform(size=spec.size, fit=spec.fit, train=False), config.train.seed)
    ramp = torch.linspace(0, 1, h).view(1, 1, h, 1).expand(1, 1, h, w)
    losses = {"constant": [], "ramp": []}
    for i in range(len(frames)):
        item = frames[i]
        mask = item["mask"][None] > 0
        instances = item["instances"][None].long() * mask
        gt = item["gt_depth"][None]
        t = config.train
        for name, pred in (("constant", torch.zeros_like(gt)), ("ramp", ramp * mask)):
            losses[name].append(float(shape_prior_loss(pred, gt, instances, t.alpha_full, t.alpha_masked,
                                                       t.alpha_sobel)["loss"]))
    return {name: sum(v) / len(v) for name, v in losses.items()}


def limitations(prior_run: Path | None, data: Path, config, prior_notes: list[str] | None = None) -> list[str]:
    """Facts about this run that a user of the model should know, read from the run and the data (`prior_notes`:
    what was said of an inherited shape encoder, used when its stage-1 run is not on this machine)."""
    notes = list(prior_notes or [])
    if prior_run is not None:
        notes += _prior_notes(prior_run, data, config)
    return notes + _calibration_notes(data)


def _prior_notes(prior_run: Path, data: Path, config) -> list[str]:
    notes = []
    log = [json.loads(line) for line in (prior_run / "log.jsonl").read_text().splitlines()]
    first, last = log[0]["val"]["loss"], log[-1]["val"]["loss"]
    reference = prior_reference_losses(data, config)
    if last > reference["ramp"]:
        notes.append(f"The stage-1 shape prior learned only coarse shape: validation loss {first:.3f} -> "
                     f"{last:.3f} over {log[-1]['step']} steps, where a constant output scores "
                     f"{reference['constant']:.3f} and a vertical ramp inside each object {reference['ramp']:.3f}. "
                     "Train it longer (it runs at ~1 step/s at batch 16 on this CPU).")
    return notes


def _calibration_notes(data: Path) -> list[str]:
    notes = []
    settings = {split: json.loads((data / split / "synth_run.json").read_text())["stereo"]
                for split in ("train", "test") if (data / split / "synth_run.json").is_file()}
    if len(settings) == 2:
        diff = {k: (settings["train"].get(k), settings["test"].get(k))
                for k in set(settings["train"]) | set(settings["test"])
                if settings["train"].get(k) != settings["test"].get(k)}
        if diff:
            notes.append("The training frames were rendered with an earlier calibration of the simulated sensor "
                         "than the test frames (train, test): "
                         + ", ".join(f"{k} {a} vs {b}" for k, (a, b) in sorted(diff.items())) + ".")
    return notes


def source_lines(data: str) -> list[str]:
    """One line per distinct `synthetic:DIR` training source: how the engine made it and how many frames it holds
    now (the run records only the total it trained on; a source still being generated has grown since)."""
    lines = []
    for spec in dict.fromkeys(data.split(",")):
        folder = REPO / spec.removeprefix("synthetic:") / "train"
        run_file = folder / "synth_run.json"
        if not run_file.is_file():
            lines.append(f"  - `{spec}`")
            continue
        run = json.loads(run_file.read_text())
        frames = sum(1 for _ in folder.glob("*/*_frame.json"))
        ranges = ", ".join(f"{name.replace('_', ' ')} {r[0]:g}-{r[-1]:g} (`--{name.replace('_', '-')}`)"
                           for name in SCATTER_RANGES if (r := run["stereo"].get(name)) is not None)
        lines.append(f"  - `{spec}`: {frames} frames on disk at export, recipe `{run.get('scenes')}`, "
                     f"seed {run['seed']}, {ranges or 'glass scatter 0-0 (`--glass-scatter`)'}")
    return lines


# What each recipe (`aispo synth --scenes`) draws, in a sentence; docs/data-engine.md has the distributions.
RECIPE_NOTES = {
    "varied": "1-12 glass, metal and diffuse objects (flat and lying ones included), cameras at 0.25-1.5 m and "
              "25-90 degrees with the fields of view of six RGB-D cameras, a simulated active-stereo sensor",
    "varied-upright": "`varied` with upright bottles, jars, cups and tumblers three times as frequent",
    "varied-plastics": "`varied` with black and glossy opaque plastics (cases, lids, wallets)",
    "varied-pet": "`varied-plastics` with the upright glassware of `varied-upright`, half of it thin-walled clear "
                  "plastic (PET bottles, cups, boxes)",
    "varied-pet-finish": "`varied-pet` whose thin plastic bottles keep a thick neck finish that scatters the "
                         "projector's dots as glass does",
}


def recipe_sentence(data: str) -> str:
    """The recipes of the training sources, each with what it draws."""
    recipes = []
    for spec in dict.fromkeys(data.split(",")):
        run_file = REPO / spec.removeprefix("synthetic:") / "train" / "synth_run.json"
        if run_file.is_file():
            recipes.append(json.loads(run_file.read_text()).get("scenes"))
    notes = [f"`{name}`: {RECIPE_NOTES.get(name, 'see docs/data-engine.md')}" for name in dict.fromkeys(recipes)]
    return "The engine's recipes (docs/data-engine.md): " + "; ".join(notes) + "." if notes else ""


def card(config, info, prior_info, results, met, beats_inpaint, record) -> str:
    hours = (info.get("wall_time_s", 0) + prior_info.get("wall_time_s", 0)) / 3600
    m = record["machine"]
    return "\n".join([
        "# aispo-tiny-synth",
        "",
        "The `tiny` preset of AISPO (same structure as the paper's network at small widths), trained on this "
        "project's own synthetic data only, on a 2-core CPU. It is small enough to ship in the repository and "
        "to run on a laptop; it is not the paper's model (the `paper` preset needs DINOv2 weights and GPUs).",
        f"Input: frames keep their aspect (`model.input`: {config.model.input.size[0]}x{config.model.input.size[1]}"
        f" training size, fit `{config.model.input.fit}`); output `{config.model.decoder.output}` (a correction of the "
        f"`{config.model.input.fill}` hole fill of the raw depth, so the untrained network starts at inpainting)"
        + ("; a confidence head (P(depth within 5 %), calibrated: `docs/results.md`, section confidence)."
           if config.model.decoder.confidence else "."),
        "Files: `model.safetensors` + `config.json` (PyTorch), `model.onnx` (the same network for ONNX Runtime: "
        "`--backend onnxruntime`).",
        "",
        "## Data",
        f"- `aispo synth`: {info.get('train_frames')} training frames at {config.model.input.size[0]}x"
        f"{config.model.input.size[1]}, validation on split `val` of the first source, metrics on split `test` "
        "(object shapes never in train). " + recipe_sentence(info.get("data", "")),
        f"- Data source: `{info.get('data')}` (a source named twice is drawn twice as often):",
        *source_lines(info.get("data", "")),
        "",
        "## Training",
        f"- Stage 1 (shape prior): {prior_info.get('steps')} steps ({prior_info.get('epochs', 0):.1f} epochs), "
        f"global batch {prior_info.get('global_batch')}, wall time {prior_info.get('wall_time_s', 0) / 60:.0f} min"
        + (f", fine-tuned from `{prior_info['init']}` (`aispo train-prior --init`)."
           if prior_info.get("init") else "."),
        f"- Stage 2 (full network, shape encoder frozen): {info.get('steps')} steps ({info.get('epochs', 0):.1f} "
        f"epochs), global batch {info.get('global_batch')}, AdamW lr {info.get('lr') or config.train.lr:g}, wall time "
        f"{info.get('wall_time_s', 0) / 60:.0f} min"
        + (f", fine-tuned from `{info['init']}` (`aispo train --init`)" if info.get("init") else "")
        + {True: ", under bf16 autocast.", False: ", in float32."}.get(info.get("amp_bf16"), "."),
        *([f"- Weights: {info['weight_average']}."] if info.get("weight_average") else []),
        *([f"- Weights: {moving_average(config)}."] if moving_average(config) else []),
        f"- This run: {hours:.1f} h with its stage 1 on {m['cpu']} ({m['cores']} cores), device "
        f"{info.get('device')}, commit {info.get('commit')}.",
        *lineage_lines(record),
        "",
        "## Results (measured by `benchmarks/export_bundled.py`)",
        "",
        f"Synthetic test split, object pixels ({results['synthetic_test'][0]['n_images_with_objects']} images, "
        "protocol `native`):",
        "",
        markdown_table(results["synthetic_test"], "object"),
        "",
        "Synthetic test split, whole image:",
        "",
        markdown_table(results["synthetic_test"], "all"),
        "",
        "Real ClearGrasp D435 frames, zero-shot, object pixels at native resolution (protocol `native`, 2 frames: "
        "anecdotes; every real frame in `docs/results.md`, by `benchmarks/real_eval.py`):",
        "",
        markdown_table(results["real_cleargrasp"], "object"),
        "",
        f"Targets. Synthetic test split (object pixels): MAE <= 15 mm: {'met' if met['mae'] else 'not met'}; "
        f"δ1.05 >= 80 %: {'met' if met['delta_105'] else 'not met'}; better than inpainting on every metric: "
        f"{'yes' if beats_inpaint else 'no'}. Real D435 frames (mean): MAE <= 25 mm: "
        f"{'met' if met['real_mae'] else 'not met'}; δ1.05 >= 60 %: {'met' if met['real_delta_105'] else 'not met'}; "
        f"beats inpainting in MAE and δ1.05 on each frame: {record['beats_inpainting_on_each_real_frame']}.",
        "",
        "## Limitations",
        "",
        *[f"- {note}" for note in record["limitations"]],
        "- Trained for a few hours on a CPU, on a few thousand synthetic frames: far from what the paper's GPUs see.",
        "- Without a mask, the bundled segmenter's mask is used where this install has one (`aispo segment`).",
        "",
        "## Use",
        "```python",
        "import aispo",
        "completer = aispo.DepthCompleter.from_pretrained('checkpoints/aispo-tiny-synth')",
        "depth = completer.complete(rgb, raw_depth_m, mask, K).depth",
        "```",
        "",
    ])


if __name__ == "__main__":
    sys.exit(main())
