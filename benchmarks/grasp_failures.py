"""Why grasps fail, by cause (aispo.grasp.analysis), for each proposer on the same frames and trial seeds.

    .venv/bin/python benchmarks/grasp_failures.py --data synthetic:data/grasp [--methods gt]
        [--proposers top-down,6dof] [--max-frames N] [--friction 0.3,0.5,1.0]
    .venv/bin/python benchmarks/grasp_failures.py --data synthetic:data/grasp \
        --records benchmarks/results/grasp_trials_6dof.jsonl     # classify the grasp table's own trials

Runs `aispo.grasp.bench.run_bench` once per proposer (trials to benchmarks/results/grasp_failures_<proposer>.jsonl,
resumable, not committed), classifies every failed trial, and writes benchmarks/results/grasp_failures.json
and the `grasp-failures` section of docs/grasp-benchmark.md (success rate and failures by cause per method,
material and proposer, with machine, date and commit).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from doc_sections import publish, record  # noqa: E402

from aispo.grasp.analysis import failure_table, format_failure_table  # noqa: E402
from aispo.grasp.bench import BenchConfig, read_records, run_bench, summarize  # noqa: E402
from aispo.grasp.frames import parse_data_spec  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def markdown(result: dict) -> str:
    lines = [f"`python benchmarks/grasp_failures.py --data {result['data']}"
             + (f" --records {result['records']}" if result.get("records")
                else f" --methods {','.join(result['methods'])}")
             + (f" --max-frames {result['max_frames']}" if result["max_frames"] else "")
             + f"` ({result['frames']} frames, friction grid {result['frictions']}, commit {result['commit'][:7]}, "
             f"{result['date'][:10]}). Failures by cause, share of the judged trials:", ""]
    for proposer, part in result["proposers"].items():
        rates = ", ".join(f"{method} {row['total']['rate']:.2f} (n={row['total']['n']})"
                          for method, row in part["summary"]["table"].items() if "total" in row)
        lines += [f"**{proposer}** — success on transparent + specular targets: {rates}", "",
                  format_failure_table(part["failures"]), ""]
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--methods", default="gt")
    parser.add_argument("--proposers", default="top-down,6dof")
    parser.add_argument("--max-frames", type=int, default=None)
    parser.add_argument("--friction", default="0.3,0.5,1.0")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--checkpoint", type=Path)
    parser.add_argument("--json", type=Path, default=None,
                        help="default: results/grasp_failures.json, or grasp_failures_table.json with --records")
    parser.add_argument("--no-doc", action="store_true")
    parser.add_argument("--records", type=Path,
                        help="classify the trials of this JSON-lines file (e.g. the grasp table's) instead of running")
    args = parser.parse_args()
    parse_data_spec(args.data)  # checked even with --records: the doc names the data
    frictions = tuple(float(f) for f in args.friction.split(","))
    load_before = os.getloadavg()
    parts, frames = {}, 0
    methods = args.methods.split(",")
    for proposer in args.proposers.split(","):
        if args.records:
            records = [r for r in read_records(args.records) if r["proposer"] == proposer]
            if not records:
                continue
            methods = sorted({r["method"] for r in records}, key=lambda m: (m != "gt", m))
            frictions = tuple(sorted({r["friction"] for r in records}))
        else:
            config = BenchConfig(root=parse_data_spec(args.data), methods=methods, checkpoint=args.checkpoint,
                                 frictions=frictions, proposer=proposer, workers=args.workers,
                                 max_frames=args.max_frames, json_path=RESULTS / f"grasp_failures_{proposer}.jsonl")
            records = run_bench(config)
        frames = len({r["frame"] for r in records})
        parts[proposer] = {"summary": summarize(records), "failures": failure_table(records)}
    if not parts:
        raise SystemExit(f"{args.records}: no trials of proposer(s) {args.proposers}")
    result = record("grasp_failures", load_before, data=args.data, methods=methods,
                    max_frames=args.max_frames, frames=frames, records=str(args.records) if args.records else None,
                    frictions=list(frictions), proposers=parts)
    # The grasp table's trials get their own section and file: the 40-frame comparison of proposers stays.
    name = "grasp_failures_table" if args.records else "grasp_failures"
    publish(result, args.json or RESULTS / f"{name}.json", None if args.no_doc else name.replace("_", "-"),
            markdown(result), doc=REPO / "docs" / "grasp-benchmark.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
