"""Depth-failure statistics of engine frames next to the real ClearGrasp D435 frames, and the figure of both.

    python benchmarks/synth_realism.py --synthetic data/varied --split val \
        --real tests/testdata/cleargrasp-real-d435 --json benchmarks/results/synth_realism.json \
        --figure docs/img/synth_vs_real.png
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from aispo import atomic
from aispo.data import open_dataset
from aispo.synth.realism import dataset_statistics, figure, pick_examples


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--synthetic", type=Path, required=True, help="output folder of `aispo synth`")
    parser.add_argument("--split", default="train")
    parser.add_argument("--real", type=Path, required=True, help="ClearGrasp real folder (cleargrasp-real-d435)")
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--figure", type=Path, default=None)
    parser.add_argument("--examples", type=int, default=2, help="synthetic frames in the figure")
    args = parser.parse_args(argv)
    synthetic = list(open_dataset(args.synthetic, format="synthetic", split=args.split))
    real = list(open_dataset(args.real, format="cleargrasp"))
    result = {"synthetic": {"path": str(args.synthetic), **dataset_statistics(synthetic)},
              "real": {"path": str(args.real), **dataset_statistics(real)}}
    text = json.dumps(result, indent=2)
    print(text)
    if args.json:
        atomic.write_json(args.json, result, indent=2)
    if args.figure:
        figure(pick_examples(synthetic, args.examples), real, args.figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
