"""Averages the weights of fine-tunes of one model (a "model soup", Wortsman et al. 2022) into a new model folder.

    python benchmarks/average_weights.py --models V12 runs/v13-aispo --own-prefix decoder.confidence_head. \
        --out runs/v13-soup

(the bundled model v13 was made so: V12 is the model bundled before it, e.g. `git show
b0c58c6:src/aispo/checkpoints/aispo-tiny-synth/model.safetensors` and its config.json into one folder.)

Every floating-point tensor becomes the mean over the models; tensors whose names start with an `--own-prefix`
are taken from the last model alone (a part that changed meaning between them: here the confidence head, moved to
half resolution). The last model's config.json is the new model's, with `info.weight_average` saying what was
averaged; give the newest fine-tune last, so the model card's data and steps are the training the average adds.
`--input-from MODEL` takes the input pipeline (`model.input`: size, fit, hole fill) from another of the models
instead, e.g. the base fill of the older model. The output is written as the run layout `OUT/model/` so
`export_bundled.py --run OUT` takes it.
Models of different architectures (other tensor names or shapes) are refused.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from safetensors.torch import load_file, save_file  # noqa: E402

from aispo import atomic  # noqa: E402
from aispo.checkpoint import CONFIG_NAME, WEIGHTS_NAME  # noqa: E402
from aispo.train.engine import _model_folder  # noqa: E402  (a run's model/ or a checkpoint folder, or a clear error)


def average(folders: list[Path], own_prefixes: tuple[str, ...]) -> dict:
    states = [load_file(folder / WEIGHTS_NAME) for folder in folders]
    last = states[-1]
    for folder, state in zip(folders, states):
        if state.keys() != last.keys() or any(state[k].shape != last[k].shape for k in last):
            raise SystemExit(f"{folder}: other tensors than {folders[-1]} (not fine-tunes of one model)")
    return {name: tensor if name.startswith(own_prefixes) or not tensor.is_floating_point()
            else sum(state[name].double() for state in states).div(len(states)).to(tensor.dtype)
            for name, tensor in last.items()}


def _take_input(config: dict, source: Path, models: list[Path], folders: list[Path]) -> str:
    """Puts the input pipeline of `source` (one of `models`) into `config`; returns the note for the model card."""
    if source not in models:
        raise SystemExit(f"--input-from {source}: not one of --models ({', '.join(str(m) for m in models)})")
    chosen = json.loads((folders[models.index(source)] / CONFIG_NAME).read_text())["config"]["model"]["input"]
    config["config"]["model"]["input"] = chosen
    return f", run with the input pipeline of {source} (hole fill `{chosen.get('fill', 'none')}`)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--models", nargs="+", type=Path, required=True, help="checkpoint or run folders, 2 or more")
    parser.add_argument("--own-prefix", action="append", default=[],
                        help="tensor-name prefix taken from the last model alone (repeatable)")
    parser.add_argument("--input-from", type=Path, default=None,
                        help="one of --models whose model.input (size, fit, fill) the average runs with")
    parser.add_argument("--out", type=Path, required=True, help="new run folder (OUT/model/ is written)")
    args = parser.parse_args(argv)
    if len(args.models) < 2:
        parser.error("--models: give at least two")
    folders = [_model_folder(m, "--models", "model", "give run or checkpoint folders") for m in args.models]
    state = average(folders, tuple(args.own_prefix))
    config = json.loads((folders[-1] / CONFIG_NAME).read_text())
    names = ", ".join(str(m) for m in args.models)
    own = f", {', '.join(args.own_prefix)} from {args.models[-1]} alone" if args.own_prefix else ""
    input_note = _take_input(config, args.input_from, args.models, folders) if args.input_from else ""
    config.setdefault("info", {})["weight_average"] = (
        f"the element-wise mean of the weights of {names}{own} (`benchmarks/average_weights.py`){input_note}")
    out = args.out / "model"
    out.mkdir(parents=True, exist_ok=True)
    with atomic.writing(out / WEIGHTS_NAME) as tmp:  # weights first: config.json marks a complete folder
        save_file(state, str(tmp))
    atomic.write_json(out / CONFIG_NAME, config, indent=2)
    run_record = args.models[-1] / "run.json"  # the learning rate and precision of the last run, for the card
    if run_record.is_file():
        atomic.write_text(args.out / "run.json", run_record.read_text())
    print(f"{len(state)} tensors -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
