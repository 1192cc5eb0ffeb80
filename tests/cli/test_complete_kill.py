"""`kill -9` of `aispo complete` writing into a folder that holds a previous result: at every moment the folder
holds the old complete set or the new complete set, never a mix, and the next run leaves no temporary."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from aispo.cli import main


def _command(files, mask: Path, out: Path) -> list[str]:
    return ["complete", "--rgb", str(files["rgb.png"]), "--depth", str(files["depth.png"]), "--mask", str(mask),
            "--intrinsics", str(files["K.json"]), "--out", str(out)]


def _state(out: Path) -> str:
    """'old' or 'new' (by the mask the summary names), after checking that every file the summary lists is there
    and nothing else is."""
    summary = json.loads((out / "summary.json").read_text())
    names = {entry.split(" ")[0] for entry in summary["written"]} | {"summary.json"}
    assert {p.name for p in out.iterdir()} == names
    return "new" if summary["mask"].endswith("other_mask.png") else "old"


def test_sigkill_during_complete_leaves_the_old_or_the_new_set(files, tmp_path):
    out = tmp_path / "out"
    assert main(_command(files, files["mask.png"], out)) == 0
    other = tmp_path / "other_mask.png"
    mask = cv2.imread(str(files["mask.png"]), cv2.IMREAD_GRAYSCALE)
    cv2.imwrite(str(other), np.roll(mask, 8, axis=1))
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    seen = set()
    for delay in (0.5, 1.5, 2.5, 3.0, 3.5, 4.0, 5.0):
        process = subprocess.Popen([sys.executable, "-m", "aispo.cli", *_command(files, other, out)],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        time.sleep(delay)
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
        seen.add(_state(out))
        if seen == {"new"}:  # replaced already: start again from an old set to kill later runs too
            assert main(_command(files, files["mask.png"], out)) == 0
    assert main(_command(files, other, out)) == 0
    assert _state(out) == "new"
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]  # stale temporaries cleaned
