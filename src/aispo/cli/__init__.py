"""The `aispo` command line: one argparse parser, one module per command group (`register(commands)` adds its
sub-commands with `run=` set). Modules import their heavy libraries inside `run`, so `aispo --help` is fast and
a missing optional extra (rendering, physics) only breaks the command that needs it.

Errors a user can fix (a bad file, argument, config or checkpoint) end as one line on stderr and exit
status 2; anything else as one line naming the exception and exit status 1. `--debug` shows the traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# command -> the module that registers it (a test checks this against what the modules register)
COMMANDS = {"demo": "demo", "complete": "complete", "segment": "segment", "live": "live", "serve": "serve",
            "eval": "evaluate", "synth": "synth", "data": "data", "train-prior": "train", "train": "train",
            "train-segmenter": "train", "snapshot": "train", "grasp-bench": "grasp", "export": "export"}
COMMAND_MODULES = tuple(dict.fromkeys(COMMANDS.values()))


def user_errors() -> tuple[type[BaseException], ...]:
    """Exception types that describe a bad input rather than a bug."""
    from ..checkpoint import CheckpointError
    from ..config import ConfigError
    from ..data.io import FileFormatError
    from ..inputs import InputError
    from ..outputs import OutputError

    return (InputError, OutputError, ConfigError, CheckpointError, FileFormatError, FileNotFoundError,
            PermissionError, IsADirectoryError, NotADirectoryError, ValueError)


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0 (a depth scale in metres per unit, a depth limit in metres)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of metres per unit (0.001 = mm), got {text}")
    return value


def common_options() -> argparse.ArgumentParser:
    """Options every command takes (a parent parser, so they work after the command's name too)."""
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    return parent


def add_command(commands, common: argparse.ArgumentParser, name: str, help_text: str, add_arguments,
                run) -> argparse.ArgumentParser:
    """A sub-command `name` whose options `add_arguments(parser)` declares and whose `run(args)` does the work."""
    parser = commands.add_parser(name, parents=[common], help=help_text, description=help_text)
    add_arguments(parser)
    parser.set_defaults(run=run)
    return parser


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The whole parser; given the command line `argv`, only the module of the command it names is imported
    (the others' options pull in the data engine and the grasp benchmark: ~40 ms of `aispo complete`'s
    start-up). `aispo --help`, or an unknown command, gets every module."""
    parser = argparse.ArgumentParser(prog="aispo", description="AISPO: depth completion for transparent and "
                                     "specular objects", parents=[common_options()])
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    named = next((word for word in argv or () if not word.startswith("-")), None)
    for name in (COMMANDS[named],) if named in COMMANDS else COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(commands, common_options())
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    prog = f"aispo {args.command}"
    try:
        return int(args.run(args) or 0)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except SystemExit:
        raise
    except Exception as err:  # noqa: BLE001 - the one place that turns errors into messages
        if args.debug:
            raise
        if isinstance(err, user_errors()):
            print(f"{prog}: error: {err}", file=sys.stderr)
            return 2
        print(f"{prog}: internal error: {type(err).__name__}: {err} (rerun with --debug for the traceback)",
              file=sys.stderr)
        return 1
