"""Exports a finished U-Net baseline run as the bundled learned baseline, with a model card of what made it.

    python benchmarks/export_baseline.py --run runs/v1-unet [--data data/varied2]
                                         [--out checkpoints/baseline-unet-synth] [--json FILE]

The baseline is replaced by the retrained run without a comparison rule: it is the row the tables compare
against, so it must be trained on the data of the day, not be the better of two. Writes OUT/config.json +
OUT/model.safetensors (the run's model), OUT/MODEL_CARD.md and benchmarks/results/baseline_unet.json: raw
depth, inpainting and the U-Net on the engine's test split and the real ClearGrasp D435 frames (object pixels,
native resolution).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BUNDLED_AISPO = REPO / "src" / "aispo" / "checkpoints" / "aispo-tiny-synth"
sys.path.insert(0, str(REPO / "benchmarks"))

from export_bundled import compare, copy_model, source_lines  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.checkpoint import read_checkpoint_config  # noqa: E402


def _row(result: dict) -> str:
    o = result["object"]
    return f"| {result['method']} | {o['mae'] * 1000:.1f} | {o['delta_105']:.1f} |"


def budget_line(info: dict, run: dict) -> str:
    """The baseline's last training beside the bundled AISPO's last fine-tune: data, steps, wall time."""
    _, _, aispo = read_checkpoint_config(BUNDLED_AISPO)
    same = "the same data" if aispo.get("data") == run.get("data") else f"`{aispo.get('data')}`"
    return (f"- Budget: the bundled tiny AISPO's last fine-tune had {aispo.get('steps')} steps of "
            f"{aispo.get('global_batch')} frames, {aispo.get('wall_time_s', 0) / 60:.0f} min, on {same}; this "
            f"baseline {info.get('steps')} steps of {info.get('global_batch')}, "
            f"{info.get('wall_time_s', 0) / 60:.0f} min"
            + (". Both were fine-tuned from earlier models (`--init`), AISPO along the longer line of them."
               if info.get("init") and aispo.get("init") else "."))


def card(info: dict, run: dict, results: dict, machine: dict) -> str:
    lines = [
        "# baseline-unet-synth",
        "",
        "The learned baseline of the comparison tables: a DFNet-style RGB-D U-Net (`src/aispo/baselines/unet.py`, "
        "config `baseline-unet`), fed and trained like the tiny AISPO: the same input pipeline (the frame at its "
        "aspect, the inpainting hole fill it corrects), loss, loop and data.",
        "",
        "## Training",
        f"- Data: `{run.get('data')}`, {info.get('train_frames')} training frames (a source named twice is drawn "
        "twice as often):",
        *source_lines(run.get("data") or ""),
        f"- {info.get('steps')} steps ({info.get('epochs', 0):.1f} epochs), global batch {info.get('global_batch')}, "
        f"AdamW lr {run.get('lr'):g}, "
        + (f"fine-tuned from `{info['init']}`" if info.get("init") else "from scratch")
        + f", wall time {info.get('wall_time_s', 0) / 60:.0f} min on "
        f"{machine['cpu']} ({machine['cores']} cores), commit {info.get('commit')}.",
        budget_line(info, run),
        "",
        "## Results (measured by `benchmarks/export_baseline.py`), object pixels, native resolution",
        "",
    ]
    for name, title in (("synthetic_test", "Synthetic test split (novel shapes)"),
                        ("real_cleargrasp", "Real ClearGrasp D435 frames (zero-shot), mean over frames")):
        lines += [f"{title}:", "", "| method | MAE mm | δ1.05 % |", "|---|---:|---:|"]
        lines += [_row(r) for r in results[name]] + [""]
    lines += ["Use it with `--method unet` (`aispo eval`) or as the U-Net row of `benchmarks/real_eval.py`.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--run", type=Path, required=True)
    parser.add_argument("--data", type=Path, default=REPO / "data" / "varied2")
    parser.add_argument("--out", type=Path, default=REPO / "checkpoints" / "baseline-unet-synth")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "baseline_unet.json")
    args = parser.parse_args(argv)

    model_dir = args.run / "model"
    _, config, info = read_checkpoint_config(model_dir)
    if config.model.arch != "unet":
        raise SystemExit(f"{model_dir}: a {config.model.arch!r} model, not the U-Net baseline")
    run = json.loads((args.run / "run.json").read_text())
    copy_model(model_dir, args.out)
    record = compare(args.data, {"U-Net baseline": args.out}, info, {}, method="unet") | {"run_settings": run}
    results = record["results"]
    atomic.write_json(args.json, record, indent=2)
    atomic.write_text(args.out / "MODEL_CARD.md", card(info, run, results, record["machine"]))
    for name, rows in results.items():
        print(name, "; ".join(f"{r['method']} {r['object']['mae'] * 1000:.1f} mm / {r['object']['delta_105']:.1f} %"
                              for r in rows))
    print(f"exported {model_dir} -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
