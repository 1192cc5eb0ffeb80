"""Two grasp-table runs of one method, paired trial by trial: did a new model grasp better than the old one?

    python benchmarks/grasp_compare.py --trials v16=runs/grasp_trials_6dof.jsonl \
        --trials v20=runs/grasp_trials_s25.jsonl [--methods aispo,aispo-segmented] \
        [--method-of LABEL=METHOD] [--json benchmarks/results/grasp_compare.json]

`benchmarks/grasp_table.py` pairs methods inside one run; a model exported between two runs replaces the
`aispo` rows, so the old and the new model never meet in one table. This reads each run's trial file, renames
METHOD to METHOD@LABEL, and summarises the records together (`aispo.grasp.bench.summarize`: success rates with
Wilson intervals, exact McNemar tests against the first run's METHOD on the trials both ran, also per material)
with the failure causes per material (`aispo.grasp.analysis.failure_table`). The runs must share frames,
friction grid and seeds. `--method-of LABEL=METHOD` takes that run's METHOD trials in place of the compared
method's (one method against another, e.g. `aispo-segmented-flip` against `aispo-segmented`).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from doc_sections import publish, record  # noqa: E402
from method_runs import named_value  # noqa: E402

from aispo.grasp.analysis import failure_table  # noqa: E402
from aispo.grasp.bench import format_summary, read_records, summarize  # noqa: E402


def _trials_spec(text: str) -> tuple[str, Path]:
    label, path = named_value(text, "TRIALS.jsonl")
    return label, Path(path)


def _method_spec(text: str) -> tuple[str, str]:
    return named_value(text, "METHOD")


def labelled(runs: list[tuple[str, Path]], method: str, method_of: dict[str, str] | None = None) -> list[dict]:
    """Each run's records of `method` (or of the method `method_of` names for its label), renamed
    METHOD@LABEL."""
    out = []
    for label, path in runs:
        source = (method_of or {}).get(label, method)
        records = [r for r in read_records(path) if r["method"] == source]
        if not records:
            raise SystemExit(f"{path}: no trials of {source}")
        out += [dict(r, method=f"{method}@{label}") for r in records]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=_trials_spec, action="append", required=True,
                        help="LABEL=FILE (repeat: the first is the reference)")
    parser.add_argument("--methods", default="aispo,aispo-segmented")
    parser.add_argument("--method-of", type=_method_spec, action="append", default=[],
                        help="LABEL=METHOD: that run's trials of METHOD stand for the compared method")
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "grasp_compare.json")
    args = parser.parse_args()
    if len(args.trials) < 2:
        parser.error("--trials: give two runs or more")
    load_before = os.getloadavg()
    methods = args.methods.split(",")
    reference_label = args.trials[0][0]
    result = {}
    for method in methods:
        records = labelled(args.trials, method, dict(args.method_of))
        summary = summarize(records, reference=f"{method}@{reference_label}")
        print(f"{method}:\n{format_summary(summary)}\n")
        per_material = {material: summarize([r for r in records if r["material"] == material],
                                            reference=f"{method}@{reference_label}")["mcnemar"]
                        for material in sorted({r["material"] for r in records})}
        result[method] = {"summary": summary, "mcnemar_per_material": per_material,
                          "failures": failure_table(records)}
    publish(record("grasp_compare", load_before, runs={label: str(path) for label, path in args.trials},
                   method_of=dict(args.method_of), methods=result), args.json)


if __name__ == "__main__":
    main()
