"""`aispo synth` argument errors: clear messages, nothing written."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from aispo.cli import main


@pytest.mark.parametrize("value", ["0", "-3", "abc", "2.5"])
def test_bad_n_is_refused(value, tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        main(["synth", "--out", str(tmp_path / "o"), "--n", value])
    assert err.value.code == 2
    assert "argument --n: expected a positive integer, got" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_bad_n_message_names_the_value(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["synth", "--out", str(tmp_path / "o"), "--n", "0"])
    err = capsys.readouterr().err
    assert "argument --n: expected a positive integer, got 0" in err


def test_unknown_split_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        main(["synth", "--out", str(tmp_path / "o"), "--n", "1", "--split", "novel"])
    assert err.value.code == 2
    message = capsys.readouterr().err
    assert "--split" in message and "'novel'" in message and "train" in message and "test" in message
    assert not (tmp_path / "o").exists()


def test_bad_resolution_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["synth", "--out", str(tmp_path / "o"), "--n", "1", "--resolution", "16"])
    assert "32..2048" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["-1", "8,0", "8,-1", "eight", "8,x"])
def test_bad_edge_holes_are_refused(value, tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        main(["synth", "--out", str(tmp_path / "o"), "--n", "1", f"--edge-holes={value}"])
    assert err.value.code == 2
    assert f"argument --edge-holes: expected PX or PX,JUMP with PX >= 0 IR pixels and JUMP > 0, got {value!r}" \
        in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_edge_holes_take_a_width_and_an_optional_jump():
    from aispo.cli.synth import _edge_holes
    from aispo.synth.sensor import StereoConfig

    assert _edge_holes("8,1") == (8, 1.0)
    assert _edge_holes("6") == (6, StereoConfig().edge_jump)
    assert _edge_holes("0") == (0, StereoConfig().edge_jump)


def test_unwritable_out_gives_a_clear_error(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    code = main(["synth", "--out", str(blocker / "out"), "--n", "1", "--no-progress"])
    assert code == 2
    message = capsys.readouterr().err
    assert "cannot write to output folder" in message and str(blocker / "out") in message
    assert blocker.read_text() == "not a folder"


def test_missing_llvm_gives_the_fix(tmp_path):
    env = dict(os.environ, DRJIT_LIBLLVM_PATH="/nonexistent/libLLVM.so")
    result = subprocess.run([sys.executable, "-m", "aispo.cli", "synth", "--out", str(tmp_path / "o"), "--n", "1",
                             "--no-progress"], env=env, check=False, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert "apt-get install -y libllvm19" in result.stderr and "DRJIT_LIBLLVM_PATH" in result.stderr
