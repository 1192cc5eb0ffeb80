"""Regenerates the depth tables of docs/results.md: the paper's comparison and ablation tables on our data.

    python benchmarks/results_tables.py [--data data/synth] [--runs runs] [--limit N] [--only main|ablation]

Main table (section `depth-tables`, benchmarks/results/tables.json): raw depth, OpenCV inpainting, the learned
U-Net baseline and AISPO (tiny), on the engine's `test` split (object shapes never seen in training) and
zero-shot on the real ClearGrasp D435 frames; a run folder (`runs/baseline-unet`, `runs/tiny-aispo`) when it
exists, else the bundled checkpoint. Ablation tables (section `ablation-tables`,
benchmarks/results/ablation_tables.json; synthetic test split and the real frames): the tiny AISPO, its three
ablations and the U-Net baseline, each trained from scratch on the same data for the same steps (their own runs
`runs/ablation-*`, not the bundled models); each row's data, steps and wall time are read from its run folder.
A learned row whose run has not finished is listed as missing, never filled in; unless every one of those runs
exists (or `--only ablation` is given), the ablation section and its JSON are left as they were, with the date
and commit they were measured at. The grasp table in the same file belongs to benchmarks/grasp_table.py and is
left as it is.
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

from doc_sections import publish  # noqa: E402
from frames import REAL_D435  # noqa: E402

from aispo.bundled import bundled  # noqa: E402
from aispo.data import open_dataset  # noqa: E402
from aispo.evaluate import evaluate, markdown_table  # noqa: E402
from aispo.methods import get_method  # noqa: E402
from aispo.runtime import git_commit, machine_info  # noqa: E402

RESULTS = REPO / "benchmarks" / "results"
ABLATIONS = {  # row: (method, run folder under --runs)
    "full (tiny)": ("aispo", "ablation-full"),
    "w/o RGB encoder": ("aispo", "ablation-no-rgb"),
    "w/o shape-prior encoder": ("aispo", "ablation-no-shape-prior"),
    "raw-depth encoder only": ("aispo", "ablation-depth-only"),
    "U-Net baseline (DFNet-style)": ("unet", "ablation-unet"),  # the learned baseline on the same terms
}


def learned(runs: Path, name: str, fallback: Path | None = None) -> Path | None:
    """The finished model of a run (or the bundled copy), None when it does not exist yet."""
    for folder in (runs / name / "model", fallback):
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
    parser.add_argument("--only", choices=("main", "ablation"), default=None, help="one of the two sections")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "results.md")
    parser.add_argument("--json", type=Path, default=RESULTS / "tables.json", help="the main tables' JSON")
    parser.add_argument("--ablation-json", type=Path, default=RESULTS / "ablation_tables.json")
    args = parser.parse_args(argv)

    test = open_dataset(args.data, format="synthetic", split="test")
    real = open_dataset(REAL_D435, format="cleargrasp")
    if args.only != "ablation":
        tables, missing = main_tables(test, real, args.runs, args.limit)
        write(args, "depth-tables", args.json, tables, stamp(args.data, test, missing))
    if args.only != "main":
        absent = [run for _, run in ABLATIONS.values() if learned(args.runs, run) is None]
        if not absent or args.only == "ablation":
            tables, missing, budgets = ablation_tables(test, real, args.runs, args.limit)
            write(args, "ablation-tables", args.ablation_json, tables,
                  stamp(args.data, test, missing, ablation_budgets=budgets))
        else:
            print(f"not every ablation run is in {args.runs} (missing {absent}): {args.ablation_json.name} and its "
                  "section left as they were (--only ablation writes the rows that exist)")
    return 0


def main_tables(test, real, runs: Path, limit: int | None) -> tuple[dict, list[str]]:
    rows = {
        "raw depth": ("raw", None),
        "OpenCV inpainting": ("inpaint", None),
        "U-Net baseline (DFNet-style)": ("unet", learned(runs, "baseline-unet", bundled("baseline-unet-synth"))),
        "AISPO (tiny)": ("aispo", learned(runs, "tiny-aispo", bundled("aispo-tiny-synth"))),
    }
    tables, missing = {"synthetic_test": [], "real_cleargrasp": []}, []
    for name, (method, ckpt) in rows.items():
        if method in ("unet", "aispo") and ckpt is None:
            missing.append(name)
            continue
        tables["synthetic_test"].append(score(test, name, method, ckpt, "native", limit))
        tables["real_cleargrasp"].append(score(real, name, method, ckpt, "cleargrasp", None))
    return tables, missing


def ablation_tables(test, real, runs: Path, limit: int | None) -> tuple[dict, list[str], dict[str, str]]:
    tables, missing, budgets = {"ablation": [], "ablation_real": []}, [], {}
    for name, (method, run) in ABLATIONS.items():
        ckpt = learned(runs, run)
        if ckpt is None:
            missing.append(f"ablation: {name}")
            continue
        tables["ablation"].append(score(test, name, method, ckpt, "native", limit))
        tables["ablation_real"].append(score(real, name, method, ckpt, "cleargrasp", None))
        budgets[name] = training_budget(ckpt)
    return tables, missing, budgets


def stamp(data: Path, test, missing: list[str], **extra) -> dict:
    return {"machine": machine_info(), "commit": git_commit(), "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "data": str(data), "n_test_frames": len(test), "missing": missing, **extra}


def write(args, section: str, json_path: Path, tables: dict, stamp: dict) -> None:
    publish({**stamp, "tables": tables}, json_path, section, render(tables, stamp), doc=args.out, header=HEADER)
    if stamp["missing"]:
        print(f"not trained yet: {stamp['missing']}")


HEADER = "# Results on this project's data\n"

SECTIONS = {
    "synthetic_test": "Main comparison, synthetic test split (protocol `native`: each frame's own resolution)",
    "real_cleargrasp": "Main comparison, real ClearGrasp D435 frames, zero-shot (protocol `cleargrasp`, 256×144)",
    "ablation": "Ablation (paper Table \"ablation\"), synthetic test split, tiny preset, same data and budget",
    "ablation_real": "Ablation, real ClearGrasp D435 frames, zero-shot (protocol `cleargrasp`)",
}


def render(tables: dict, stamp: dict) -> str:
    m = stamp["machine"]
    lines = [
        f"Regenerated by `python benchmarks/results_tables.py` on {stamp['date']} (commit {stamp['commit']}, "
        f"{m['cpu']}, {m['cores']} cores, test split of `{stamp['data']}`). Per-image metrics, then the mean "
        "over images; RMSE/MAE in metres, δ in percent. The synthetic test split uses object shapes that never "
        "occur in training (like DREDS-CatNovel); the real frames are ClearGrasp's D435 captures of clear plastic, "
        "never seen in training (zero-shot).",
        "",
    ]
    for key, results in tables.items():
        lines += [f"## {SECTIONS[key]}", ""]
        if not results:
            lines += ["No finished runs yet.", ""]
            continue
        n = results[0]["n_images_with_objects"]
        if key == "ablation":
            lines += ["Each row trained from scratch (stage 2 on the frozen prior where it has one; the U-Net, "
                      "where there is one, by the same loop, loss, data and budget):", "",
                      *[f"- {name}: {budget}" for name, budget in stamp["ablation_budgets"].items()], ""]
        lines += [f"Object pixels ({n} images):", "", markdown_table(results, "object"), "",
                  "Whole image:", "", markdown_table(results, "all"), ""]
    if stamp["missing"]:
        lines += ["## Not trained yet", "", *[f"- {name}" for name in stamp["missing"]], ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
