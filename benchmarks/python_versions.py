"""Does AISPO install and complete a frame on each Python it supports (3.10 to 3.13) that this machine has?

    python benchmarks/python_versions.py [--python python3.12 ...]

For every interpreter (default: python3.10 ... python3.13 from PATH or pyenv): a fresh venv, a non-editable
`pip install --no-deps .` plus the package's own dependencies except PyTorch, torchvision and timm, and the
ONNX Runtime pin of the `onnx` extra; then `aispo complete --backend onnxruntime` on the bundled real example
(ClearGrasp D435 frame 080) from another folder. That path imports neither PyTorch nor timm, so it runs where
this machine has no PyTorch wheel (it has one for 3.11 only; elsewhere pip would fetch a CUDA build of several
GB). The completed depth is compared with this interpreter's own run of the same command. The full test suite
runs on 3.11 (`make test`). Writes benchmarks/results/python_versions.json.

On 3.10 the `onnx` extra pins onnxruntime 1.23.2, the last release built for it (1.32 needs 3.11 or newer).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import tomllib
from frames import REAL_D435

REPO = Path(__file__).resolve().parents[1]
WITHOUT = ("torch", "torchvision", "timm")  # what the ONNX Runtime path does not import
DEFAULT = ("3.10", "3.11", "3.12", "3.13")


def find_python(version: str) -> str | None:
    """An interpreter for `version`: the newest pyenv build of it, else pythonX.Y on PATH (not a pyenv shim,
    which runs only the versions pyenv has selected)."""
    root = Path(os.environ.get("PYENV_ROOT", Path.home() / ".pyenv")) / "versions"
    builds = sorted(root.glob(f"{version}.*/bin/python"), key=lambda p: [int(x) for x in p.parts[-3].split(".")])
    if builds:
        return str(builds[-1])
    found = shutil.which(f"python{version}")
    return found if found and "shims" not in Path(found).parts else None


def requirements() -> list[str]:
    """The package's dependencies without PyTorch, torchvision and timm, plus ONNX Runtime (the `onnx` extra's pin)."""
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    keep = [d for d in project["dependencies"] if re.split(r"[<>=!~ \[]", d, maxsplit=1)[0] not in WITHOUT]
    return keep + [d for d in project["optional-dependencies"]["onnx"] if d.startswith("onnxruntime")]


def complete_command(aispo: str, out: Path) -> list[str]:
    return [aispo, "complete", "--rgb", str(REAL_D435 / "000000080-transparent-rgb-img.jpg"),
            "--depth", str(REAL_D435 / "000000080-transparent-depth-img.exr"),
            "--mask", str(REAL_D435 / "000000080-mask.png"), "--intrinsics", str(REAL_D435 / "camera_intrinsics.yaml"),
            "--backend", "onnxruntime", "--segmenter", "none", "--no-preview", "--out", str(out)]


def run(cmd: list[str], cwd: Path) -> tuple[int, float, str]:
    start = time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    return done.returncode, time.perf_counter() - start, (done.stdout + done.stderr)[-1500:]


def try_python(python: str, work: Path, reference: np.ndarray | None) -> dict:
    venv = work / "venv"
    row: dict = {"python": python}
    rc, _, log = run([python, "-m", "venv", str(venv)], work)
    if rc:
        return {**row, "ok": False, "failed": "venv", "log": log}
    version = subprocess.run([str(venv / "bin" / "python"), "-c", "import sys; print(sys.version.split()[0])"],
                             capture_output=True, text=True).stdout.strip()
    row["version"] = version
    pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "--disable-pip-version-check"]
    steps = [("install_dependencies", pip + requirements()), ("install_aispo", pip + ["--no-deps", str(REPO)])]
    for name, cmd in steps:
        rc, seconds, log = run(cmd, work)
        row[f"{name}_s"] = round(seconds, 1)
        if rc:
            return {**row, "ok": False, "failed": name, "log": log}
    out = work / "out"
    rc, seconds, log = run(complete_command(str(venv / "bin" / "aispo"), out), work)
    row["complete_s"] = round(seconds, 1)
    if rc:
        return {**row, "ok": False, "failed": "aispo complete", "log": log}
    depth = np.load(out / "depth.npy")
    row["ok"] = True
    if reference is not None:
        row["max_abs_diff_m"] = float(np.abs(depth - reference).max())
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--python", nargs="*", help="interpreters (default: python3.10 ... 3.13 found here)")
    parser.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "python_versions.json")
    args = parser.parse_args()
    pythons = args.python or [p for p in map(find_python, DEFAULT) if p]
    with tempfile.TemporaryDirectory() as tmp:
        ref_out = Path(tmp) / "reference"
        aispo = shutil.which("aispo", path=str(Path(sys.executable).parent)) or "aispo"
        rc, _, log = run(complete_command(aispo, ref_out), Path(tmp))
        if rc:
            raise SystemExit(f"the reference run failed:\n{log}")
        reference = np.load(ref_out / "depth.npy")
        rows = []
        for python in pythons:
            work = Path(tempfile.mkdtemp(dir=tmp))
            row = try_python(python, work, reference)
            print(json.dumps({k: v for k, v in row.items() if k != "log"}), flush=True)
            rows.append(row)
    from aispo import atomic
    from aispo.runtime import git_commit, machine_info

    result = {"benchmark": "python_versions", "machine": machine_info(), "commit": git_commit(),
              "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),  # noqa: UP017 - runs on 3.10 too
              "reference_python": sys.version.split()[0], "requirements": requirements(), "rows": rows}
    atomic.write_json(args.out, result)
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
