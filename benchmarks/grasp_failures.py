"""Why grasps fail, by cause (aispo.grasp.analysis), for each proposer on the same frames and trial seeds.

    .venv/bin/python benchmarks/grasp_failures.py --data synthetic:data/grasp [--methods gt]
        [--proposers top-down,6dof] [--max-frames N] [--friction 0.3,0.5,1.0]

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
from aispo.grasp.bench import BenchConfig, run_bench, summarize  # noqa: E402
from aispo.grasp.frames import parse_data_spec  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def markdown(result: dict) -> str:
    lines = [f"`python benchmarks/grasp_failures.py --data {result['data']} --methods {','.join(result['methods'])}"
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
    parser.add_argument("--json", type=Path, default=RESULTS / "grasp_failures.json")
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()
    root = parse_data_spec(args.data)
    frictions = tuple(float(f) for f in args.friction.split(","))
    load_before = os.getloadavg()
    parts, frames = {}, 0
    for proposer in args.proposers.split(","):
        config = BenchConfig(root=root, methods=args.methods.split(","), checkpoint=args.checkpoint,
                             frictions=frictions, proposer=proposer, workers=args.workers,
                             max_frames=args.max_frames, json_path=RESULTS / f"grasp_failures_{proposer}.jsonl")
        records = run_bench(config)
        frames = len({r["frame"] for r in records})
        parts[proposer] = {"summary": summarize(records), "failures": failure_table(records)}
    result = record("grasp_failures", load_before, data=args.data, methods=args.methods.split(","),
                    max_frames=args.max_frames, frames=frames,
                    frictions=list(frictions), proposers=parts)
    publish(result, args.json, None if args.no_doc else "grasp-failures", markdown(result),
            doc=REPO / "docs" / "grasp-benchmark.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
