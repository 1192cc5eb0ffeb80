"""What the per-method benchmark scripts share: `--data/--split/--method NAME=METHOD[:CHECKPOINT]`, the loop that
runs each named method over the frames (outline_eval.py, object_errors.py), and the NAME=VALUE arguments of the
others (`named_value`, `named_path`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from aispo.methods import get_method


def named_value(text: str, what: str) -> tuple[str, str]:
    """NAME=VALUE as (name, value); argparse's error names what VALUE stands for when either part is missing."""
    name, sep, value = text.partition("=")
    if not sep or not name or not value:
        raise argparse.ArgumentTypeError(f"expected NAME={what}, got {text!r}")
    return name, value


def named_path(text: str) -> tuple[str, Path]:
    name, path = named_value(text, "PATH")
    return name, Path(path)


def method_spec(text: str) -> tuple[str, str, Path | None]:
    name, sep, rest = text.partition("=")
    method, _, checkpoint = rest.partition(":")
    if not sep or not name or not method:
        raise argparse.ArgumentTypeError(f"expected NAME=METHOD[:CHECKPOINT] such as v19=aispo:runs/v19/model, "
                                         f"got {text!r}")
    return name, method, Path(checkpoint) if checkpoint else None


def add_method_arguments(parser: argparse.ArgumentParser, example_data: str) -> None:
    parser.add_argument("--data", required=True, help=f"FORMAT:PATH, e.g. {example_data}")
    parser.add_argument("--split", default="test", type=lambda text: text or None,
                        help="split of the data (default test); '' for a folder without splits, such as the real "
                             "ClearGrasp captures")
    parser.add_argument("--method", type=method_spec, action="append", required=True,
                        help="NAME=METHOD[:CHECKPOINT] (repeatable): METHOD as `aispo eval --method` takes it")


def run_methods(frames, specs, measure: Callable, report: Callable[[str, dict], None]) -> dict[str, dict]:
    """`measure(frames, method, name)` for each (name, method, checkpoint) of `specs`, reported as it finishes."""
    results = {}
    for name, method, checkpoint in specs:
        results[name] = {"method": method, "checkpoint": str(checkpoint) if checkpoint else "bundled",
                         **measure(frames, get_method(method, checkpoint), name)}
        report(name, results[name])
    return results
