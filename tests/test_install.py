"""A real (non-editable) install: the package found outside the source tree has its presets and its bundled
model, and `aispo complete` runs from another folder."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FRAME = REPO / "tests" / "testdata" / "cleargrasp-real-d435"


def test_installed_package_completes_a_frame_from_another_folder(tmp_path):
    # A copy of the source: setuptools builds in the source folder (build/), which must stay clean.
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, source / name)
    shutil.copytree(REPO / "src", source / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                    "--target", str(target), str(source)], check=True, timeout=600,
                   env={**os.environ, "PIP_NO_INDEX": "1"})
    env = {**os.environ, "PYTHONPATH": str(target)}
    where = subprocess.run([sys.executable, "-c", "import aispo, aispo.bundled as b; print(aispo.__file__); "
                            "print(b.bundled('aispo-tiny-synth'))"], cwd=tmp_path, env=env, capture_output=True,
                           text=True, check=True)
    module, model = where.stdout.split()
    assert module.startswith(str(target)) and model.startswith(str(target))
    result = subprocess.run(
        [sys.executable, "-m", "aispo.cli", "complete", "--rgb", str(FRAME / "000000080-transparent-rgb-img.jpg"),
         "--depth", str(FRAME / "000000080-transparent-depth-img.exr"), "--mask", str(FRAME / "000000080-mask.png"),
         "--out", "out"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out" / "depth.png").is_file()
