"""The command table of `aispo.cli`: every command a module registers is in it, and a named command's parser is
built without importing the other commands' modules."""

import subprocess
import sys

from aispo.cli import COMMANDS, build_parser


def _commands(parser) -> dict:
    return next(action for action in parser._actions if action.dest == "command").choices


def test_the_command_table_names_every_registered_command_and_its_module():
    registered = _commands(build_parser())
    assert set(registered) == set(COMMANDS)
    for command, module in COMMANDS.items():
        parser = build_parser([command, "--help"])
        assert command in _commands(parser)
        assert set(_commands(parser)) == {c for c, m in COMMANDS.items() if m == module}


def test_options_before_the_command_still_find_it_and_help_gets_every_command():
    assert set(_commands(build_parser(["--debug", "complete", "--rgb", "a.png"]))) == {"complete"}
    assert set(_commands(build_parser(["--help"]))) == set(COMMANDS)
    assert set(_commands(build_parser(["no-such-command"]))) == set(COMMANDS)  # argparse lists them all


def test_complete_does_not_import_the_data_engine_or_the_grasp_benchmark():
    code = ("import sys; from aispo.cli import build_parser; build_parser(['complete', '--rgb', 'a.png']); "
            "print(sorted(m for m in sys.modules if m.startswith(('aispo.synth', 'aispo.grasp'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
