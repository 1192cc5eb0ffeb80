"""`aispo` command line. Each command lives in its own module exposing `add_arguments(parser)` and
`run(args) -> int` (or, for "module:name", `add_name_arguments` and `run_name`); modules are imported only
when their command runs, so `aispo --help` stays fast and a missing optional extra (rendering, physics)
only breaks the command that needs it."""

from __future__ import annotations

import argparse
import importlib
import sys

# command (as typed) -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "synth": ("aispo.synth.cli", "render synthetic RGB-D frames with a simulated active-stereo camera"),
    "data check": ("aispo.data.check", "summarise a dataset folder and report the first problem found"),
    "data stats": ("aispo.data.stats", "raw-depth failure statistics per material class"),
    "grasp-bench": ("aispo.grasp.cli", "simulated grasp success from a depth method"),
    "complete": ("aispo.complete", "complete the depth of one RGB-D frame (PNG/EXR/NPY) with a trained model"),
    "eval": ("aispo.evaluate", "the paper's depth table for one method on one dataset, with the protocol named"),
    "train-prior": ("aispo.train.cli:prior", "stage 1: train the shape-prior autoencoder"),
    "train": ("aispo.train.cli:completion", "stage 2: train the full network on a frozen shape prior"),
}


def _entry_points(spec: str):
    """(add_arguments, run) of a command's module."""
    module_name, _, name = spec.partition(":")
    module = importlib.import_module(module_name)
    if name:
        return getattr(module, f"add_{name}_arguments"), getattr(module, f"run_{name}")
    return module.add_arguments, module.run


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="aispo", description="AISPO: depth completion for transparent and specular objects")
    commands = parser.add_subparsers(dest="command", required=True)
    groups: dict[str, argparse._SubParsersAction] = {}
    for name, (module, help_text) in COMMANDS.items():
        words = name.split()
        target = commands
        if len(words) == 2:
            if words[0] not in groups:
                group = commands.add_parser(words[0], help=f"{words[0]} tools")
                groups[words[0]] = group.add_subparsers(dest="subcommand", required=True)
            target = groups[words[0]]
        sub = target.add_parser(words[-1], help=help_text, description=help_text)
        sub.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = _parser()
    # Two passes: find the command (ignoring --help, which the command's own arguments must answer), then
    # let its module declare its arguments.
    words = [a for a in argv if a not in ("-h", "--help")]
    if not words:
        parser.parse_args(argv)
    known, _ = parser.parse_known_args(words)
    add_arguments, run = _entry_points(known._module)
    full = _parser()
    add_arguments(_find_subparser(full, argv))
    args = full.parse_args(argv)
    return int(run(args) or 0)


def _find_subparser(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.ArgumentParser:
    """The (sub)parser that the leading command words of `argv` select."""
    current = parser
    for word in argv:
        actions = [a for a in current._actions if isinstance(a, argparse._SubParsersAction)]
        if not actions or word not in actions[0].choices:
            break
        current = actions[0].choices[word]
    return current


if __name__ == "__main__":
    sys.exit(main())
