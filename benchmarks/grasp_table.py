"""Regenerate the grasp table (the paper's Table "grasp", simulated): its section of docs/results.md, and the
details (per friction, outcomes, skipped targets) in docs/grasp-results.md.

    .venv/bin/python benchmarks/grasp_table.py --data synthetic:DIR
        [--methods gt,raw,inpaint,unet,aispo,aispo-segmented] [--proposer 6dof] [--checkpoint DIR] [--trials 1]
        [--friction 0.3,0.5,1.0]

Every method runs on the same frames, targets, friction grid and trial seeds, so outcomes pair (McNemar's
exact test against the reference, aispo when it runs). Trials go to one JSON-lines file (default
benchmarks/results/grasp_trials.jsonl) that a rerun resumes. A method that cannot be loaded yet (no model,
module not written) is listed as unavailable instead of silently dropped.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from dataclasses import asdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from doc_sections import replace_section
from grasp_throughput import machine

from aispo import atomic  # noqa: E402
from aispo.grasp.bench import BenchConfig, format_summary, run_bench, summarize
from aispo.grasp.frames import parse_data_spec
from aispo.methods import get_method

REPO = Path(__file__).resolve().parents[1]
SCENES_NEEDED = 100  # per material: +-0.10 at a 50 % rate


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--methods", default="gt,raw,inpaint,unet,aispo,aispo-segmented")
    parser.add_argument("--checkpoint", type=Path)
    parser.add_argument("--trials", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--friction", default="0.3,0.5,1.0")
    parser.add_argument("--proposer", default="6dof")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-frames", type=int, default=None, help="first N frames only (a smoke run)")
    parser.add_argument("--cache", type=Path)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "grasp_trials.jsonl")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "grasp-results.md", help="the details")
    parser.add_argument("--summary", type=Path, default=REPO / "benchmarks" / "results" / "grasp_table.json",
                        help="the tables as JSON, with machine, date and commit (committed; the trials file is not)")
    parser.add_argument("--results", type=Path, default=REPO / "docs" / "results.md",
                        help="the file whose 'grasp-table' section gets the main table")
    args = parser.parse_args()

    root = parse_data_spec(args.data)
    frictions = tuple(float(x) for x in args.friction.split(","))
    ran, unavailable = [], {}
    for name in args.methods.split(","):
        try:
            get_method(name, args.checkpoint)
        except ValueError as err:
            unavailable[name] = str(err)
            continue
        ran.append(name)
    extra = {"cache_dir": args.cache} if args.cache else {}
    config = BenchConfig(root=root, methods=ran, checkpoint=args.checkpoint, trials=args.trials, seed=args.seed,
                         frictions=frictions, proposer=args.proposer, workers=args.workers, json_path=args.json,
                         max_frames=args.max_frames, **extra)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    records = run_bench(config)
    reference = "aispo" if "aispo" in ran else ran[0]
    info = machine()
    # Summarised once: the two Markdown files and the JSON show the same numbers.
    overall = summarize(records, reference)
    per_friction = {f: summarize([r for r in records if r["friction"] == f], reference) for f in frictions}
    text = render(records, overall, per_friction, unavailable, config, root, info)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(args.out, text)
    details = args.out.relative_to(REPO) if args.out.is_relative_to(REPO) else args.out
    replace_section(args.results, "grasp-table", render_main(records, overall, config, root, details, info),
                    header="# Results on this project's data\n")
    scenes, targets = counted(records)
    summary = {"benchmark": "grasp_table", "machine": info, "data": str(root), "methods": ran,
               "unavailable": unavailable, "frictions": list(frictions), "proposer": args.proposer,
               "trials_per_target": args.trials, "seed": args.seed, "scenes": dict(scenes), "targets": dict(targets),
               "all": overall, "per_friction": {str(f): table for f, table in per_friction.items()}}
    atomic.write_json(args.summary, summary)
    print(text)
    return 0


def counted(records: list[dict]) -> tuple[Counter, Counter]:
    """Scenes (frames) and targets per material among the trials that ran."""
    ran = [r for r in records if r["outcome"] != "skipped"]
    scenes = Counter(m for m, _ in {(r["material"], r["frame"]) for r in ran})
    targets = Counter(m for m, _, _ in {(r["material"], r["frame"], r["object_id"]) for r in ran})
    return scenes, targets


def describe(records, summary, config, root, info) -> list[str]:
    reference = summary["reference"]
    scenes, targets = counted(records)
    lines = [
        (f"- data: `{root}`; {len({r['frame'] for r in records})} frames; scenes / targets per material: "
         + ", ".join(f"{m} {scenes[m]} / {targets[m]}" for m in sorted(targets))),
        (f"- proposer: {config.proposer}; friction grid {list(config.frictions)}; {config.trials} trial seed(s) "
         f"per target and friction (seed {config.seed}); approach policy {config.physics.approach_policy}; "
         f"collision {config.collision}"),
        f"- generated {info['date']} at commit {info['git_commit']} on {info['cpu']} ({info['cores']} cores)",
        ("- cells: success rate [95 % Wilson interval] (n trials); last column: exact McNemar p against "
         f"`{reference}` (trials only the method won / only the reference won), then the p of the same comparison "
         "with each object's trials as one cluster (paired randomisation test, 20,000 swaps: 1e-4 at the least, "
         "printed 0.0001), the one to read: an object's trials share its depth and fail together; both columns "
         "pair every judged target, diffuse ones included"), "",
    ]
    short = [m for m in ("specular", "transparent") if scenes[m] < SCENES_NEEDED]
    if short:
        lines += [f"**Not the final table:** fewer than {SCENES_NEEDED} scenes for {', '.join(short)}.", ""]
    return lines


def render_main(records, overall, config, root, details: Path, info) -> str:
    """The section of docs/results.md: all frictions pooled, with the setting it was measured in."""
    return "\n".join([
        "## Grasp success in simulation (paper Table \"grasp\")", "",
        "Regenerated by `python benchmarks/grasp_table.py`; protocol in docs/grasp-benchmark.md, per-friction "
        f"tables and failure reasons in {details}. A free-floating Panda hand grasps each target with grasps planned "
        f"from the method's depth ({config.proposer} proposer, up to {config.physics.attempts} candidates per "
        "trial); success = lifted >= 10 cm after a 1 s hold, the target and only the target. `aispo-segmented`: "
        "AISPO given the bundled segmenter's mask instead of the frame's.", "",
        *describe(records, overall, config, root, info),
        format_summary(overall), ""])


def render(records, overall, per_friction, unavailable, config, root, info) -> str:
    lines = [
        "# Simulated grasp success from depth", "",
        "Generated by `benchmarks/grasp_table.py`; do not edit by hand. Protocol: docs/grasp-benchmark.md.", "",
        *describe(records, overall, config, root, info),
        "## All frictions", "", format_summary(overall), ""]
    for friction, table in per_friction.items():
        lines += [f"## Object friction {friction}", "", format_summary(table), ""]
    reasons = Counter((r["method"], (r["reason"] or "success").split(":")[0]) for r in records)
    lines += ["## Outcomes", "", "| method | outcome | trials |", "|---|---|---|"]
    lines += [f"| {m} | {why} | {n} |" for (m, why), n in sorted(reasons.items())]
    if unavailable:
        lines += ["", "## Not run", ""] + [f"- `{m}`: {why}" for m, why in unavailable.items()]
    lines += ["", "Physics parameters: `" + json.dumps(asdict(config.physics)) + "`", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
