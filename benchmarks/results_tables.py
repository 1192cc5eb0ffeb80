"""Regenerates the depth tables of docs/results.md: the paper's comparison and ablation tables on our data.

    python benchmarks/results_tables.py [--data data/synth] [--runs runs] [--limit N]

Main table: raw depth, OpenCV inpainting, the learned U-Net baseline and AISPO (tiny), on the engine's
`test` split (object shapes never seen in training) and zero-shot on the real ClearGrasp D435 frames.
Ablation tables (synthetic test split and the real frames): the tiny AISPO and its three ablations, each
trained from scratch on the same data for the same steps (their own runs, not the bundled model); each row's
data, steps and wall time are read from its run folder.
A learned row whose run has not finished is listed as missing, never filled in. The grasp table in the same
file belongs to benchmarks/grasp_table.py and is left as it is.
"""

from __future__ import annotations

import argparse
import json
import sys
from datetime import UTC, datetime
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import replace_section  # noqa: E402

from aispo.data import open_dataset  # noqa: E402
from aispo.evaluate import evaluate, markdown_table  # noqa: E402
from aispo.methods import get_method  # noqa: E402
from aispo.runtime import git_commit, machine_info  # noqa: E402

REAL = REPO / "tests" / "testdata" / "cleargrasp-real-d435"
ABLATIONS = {
    "full (tiny)": "ablation-full",
    "w/o RGB encoder": "ablation-no-rgb",
    "w/o shape-prior encoder": "ablation-no-shape-prior",
    "raw-depth encoder only": "ablation-depth-only",
}


def learned(runs: Path, name: str, bundled: Path | None = None) -> Path | None:
    """The finished model of a run (or the bundled copy), None when it does not exist yet."""
    for folder in (runs / name / "model", bundled):
        if folder is not None and (folder / "config.json").is_file():
            return folder
    return None


def training_budget(model_folder: Path) -> str:
    """"N steps x batch B on DATA (M min)" from a run folder's run.json and log.jsonl (the model's parent)."""
    run = model_folder.parent
    try:
        info = json.loads((run / "run.json").read_text())
        last = json.loads((run / "log.jsonl").read_text().splitlines()[-1])
    except (OSError, ValueError, IndexError) as err:
        return f"budget unknown ({run}: {err})"
    return (f"{last['step']} steps x batch {info['global_batch']} on `{info['data']}` "
            f"({last['wall_time_s'] / 60:.0f} min, init {info.get('init') or 'none'})")


def score(frames, name: str, method: str, checkpoint: Path | None, protocol: str, limit: int | None) -> dict:
    result = evaluate(frames, get_method(method, checkpoint), name, protocol, limit)
    result["checkpoint"] = str(checkpoint.relative_to(REPO) if checkpoint and checkpoint.is_relative_to(REPO)
                               else checkpoint or "")
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path, default=REPO / "data" / "synth")
    parser.add_argument("--runs", type=Path, default=REPO / "runs")
    parser.add_argument("--limit", type=int, default=None, help="first N test frames only")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "results.md")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "tables.json")
    args = parser.parse_args(argv)

    test = open_dataset(args.data, format="synthetic", split="test")
    real = open_dataset(REAL, format="cleargrasp")
    rows = {
        "raw depth": ("raw", None),
        "OpenCV inpainting": ("inpaint", None),
        "U-Net baseline (DFNet-style)": ("unet", learned(args.runs, "baseline-unet",
                                                         REPO / "checkpoints" / "baseline-unet-synth")),
        "AISPO (tiny)": ("aispo", learned(args.runs, "tiny-aispo", REPO / "checkpoints" / "aispo-tiny-synth")),
    }
    tables = {"synthetic_test": [], "real_cleargrasp": [], "ablation": [], "ablation_real": []}
    missing, budgets = [], {}
    for name, (method, ckpt) in rows.items():
        if method in ("unet", "aispo") and ckpt is None:
            missing.append(name)
            continue
        tables["synthetic_test"].append(score(test, name, method, ckpt, "native", args.limit))
        tables["real_cleargrasp"].append(score(real, name, method, ckpt, "cleargrasp", None))
    for name, run in ABLATIONS.items():
        ckpt = learned(args.runs, run)
        if ckpt is None:
            missing.append(f"ablation: {name}")
            continue
        tables["ablation"].append(score(test, name, "aispo", ckpt, "native", args.limit))
        tables["ablation_real"].append(score(real, name, "aispo", ckpt, "cleargrasp", None))
        budgets[name] = training_budget(ckpt)

    stamp = {"machine": machine_info(), "commit": git_commit(),
             "date": datetime.now(UTC).isoformat(timespec="seconds"),
             "data": str(args.data), "n_test_frames": len(test), "missing": missing,
             "ablation_budgets": budgets}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({**stamp, "tables": tables}, indent=2) + "\n")
    replace_section(args.out, "depth-tables", render(tables, stamp), header=HEADER)
    print(f"wrote {args.out} and {args.json}" + (f"; not trained yet: {missing}" if missing else ""))
    return 0


HEADER = "# Results on this project's data\n"


def render(tables: dict, stamp: dict) -> str:
    m = stamp["machine"]
    lines = [
        f"Regenerated by `python benchmarks/results_tables.py` on {stamp['date']} (commit {stamp['commit']}, "
        f"{m['cpu']}, {m['cores']} cores). Per-image metrics, then the mean over images; RMSE/MAE in metres, "
        "δ in percent. The synthetic test split uses object shapes that never occur in training "
        "(like DREDS-CatNovel); the real frames are ClearGrasp's D435 captures of clear plastic, never seen "
        "in training (zero-shot).",
        "",
    ]
    sections = [
        ("synthetic_test", "Main comparison, synthetic test split (protocol `native`: each frame's own "
                           "resolution)"),
        ("real_cleargrasp", "Main comparison, real ClearGrasp D435 frames, zero-shot (protocol `cleargrasp`, "
                            "256×144)"),
        ("ablation", "Ablation (paper Table \"ablation\"), synthetic test split, tiny preset, same data and "
                     "budget"),
        ("ablation_real", "Ablation, real ClearGrasp D435 frames, zero-shot (protocol `cleargrasp`)"),
    ]
    for key, title in sections:
        results = tables[key]
        lines += [f"## {title}", ""]
        if not results:
            lines += ["No finished runs yet.", ""]
            continue
        n = results[0]["n_images_with_objects"]
        if key == "ablation":
            lines += ["Each row trained from scratch (stage 2 on the frozen prior where it has one):", "",
                      *[f"- {name}: {budget}" for name, budget in stamp["ablation_budgets"].items()], ""]
        lines += [f"Object pixels ({n} images):", "", markdown_table(results, "object"), "",
                  "Whole image:", "", markdown_table(results, "all"), ""]
    if stamp["missing"]:
        lines += ["## Not trained yet", "", *[f"- {name}" for name in stamp["missing"]], ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
