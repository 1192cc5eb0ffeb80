"""kill -9 in the middle of a run, then the same command again: it continues and leaves no partial frame."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np

from aispo.data import io, open_dataset
from aispo.synth import writer

N = 30
COMMAND = ["synth", "--n", str(N), "--seed", "9", "--resolution", "48", "--rgb-spp", "2", "--ir-spp", "1",
           "--views", "1", "--no-progress"]
FRAME_FILES = ("_color.png", "_simDepthImage.exr", "_depth_120.exr", "_mask.exr", "_meta.txt", "_frame.json")


def _complete(out):
    return sorted((out / "train").glob("*/0000_frame.json"))


def _two_worker_command(out) -> list[str]:
    """A 200-frame run on two workers: long enough to be stopped in the middle."""
    return [sys.executable, "-m", "aispo.cli", *COMMAND[:2], "200", *COMMAND[3:], "--workers", "2", "--out", str(out)]


def _kill_after(command: list[str], out, frames: int) -> None:
    """Start `command`, SIGKILL it once `frames` frames of `out` are complete (or after 2 minutes)."""
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while len(_complete(out)) < frames and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.01)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()


def test_killed_run_resumes_where_it_stopped(tmp_path):
    out = tmp_path / "run"
    command = [sys.executable, "-m", "aispo.cli", *COMMAND, "--out", str(out)]
    _kill_after(command, out, 3)
    before = {p: p.stat().st_mtime_ns for p in _complete(out)}
    assert 3 <= len(before) < N, "the run must be killed in the middle"
    for js in before:  # a frame with a JSON is complete
        for suffix in FRAME_FILES:
            assert (js.parent / f"0000{suffix}").is_file()

    resumed = subprocess.run(command, check=False, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{N - len(before)} new frame(s)" in resumed.stdout
    after = _complete(out)
    assert len(after) == N
    assert all(p.stat().st_mtime_ns == mtime for p, mtime in before.items())  # not rendered again
    assert not list(out.rglob(".partial-*")) and not list(out.rglob("*.part.*")) and not list(out.rglob("*.tmp*"))
    dataset = open_dataset(out, format="synthetic", split="train")  # strict: every frame pairs up
    assert len(dataset) == N

    # The resumed run holds exactly the frames an uninterrupted run makes.
    from aispo.synth.generate import RunSettings, generate
    from aispo.synth.sensor import StereoConfig

    fresh = tmp_path / "fresh"
    settings = RunSettings(seed=9, split="train", size=(48, 48), views=1, rgb_spp=2, stereo=StereoConfig(ir_spp=1))
    generate(fresh, N, settings, show_progress=False)
    for js in after:
        other = fresh / js.relative_to(out)
        assert js.read_text() == other.read_text()
        for suffix in ("_simDepthImage.exr", "_depth_120.exr"):
            a, b = io.read_depth(js.parent / f"0000{suffix}"), io.read_depth(other.parent / f"0000{suffix}")
            assert np.array_equal(a, b)
        assert np.array_equal(io.read_rgb(js.parent / "0000_color.png"), io.read_rgb(other.parent / "0000_color.png"))


def test_stale_partial_folder_is_removed_on_resume(tiny_run):
    """What a crash between writing and renaming leaves (a .partial folder) is cleaned up by the next run."""
    from aispo.synth.generate import generate

    from .conftest import TINY

    folder = writer.scene_dir(tiny_run, "train", 1)
    (folder / "0000_frame.json").unlink()  # frame 1 now counts as incomplete
    stale = folder / ".partial-0000"
    stale.mkdir()
    (stale / "0000_color.part.png").write_bytes(b"half a file")
    assert generate(tiny_run, 2, TINY, show_progress=False) == 1
    assert not stale.exists() and (folder / "0000_frame.json").is_file()


def test_workers_stop_when_the_parent_is_killed(tmp_path):
    """kill -9 of `aispo synth --workers 2`: its worker processes notice and stop after their current frame
    instead of rendering on as orphans."""
    out = tmp_path / "run"
    command = _two_worker_command(out)
    _kill_after(command, out, 4)
    at_kill = len(_complete(out))
    time.sleep(6)  # an orphan would render many 48 px frames in this time
    assert len(_complete(out)) <= at_kill + 2  # at most the frame each worker was on


def test_ctrl_c_to_the_parent_alone_stops_its_workers(tmp_path):
    """SIGINT to the `aispo synth --workers 2` process only (as `kill -INT PID` sends it): it exits promptly and
    its workers stop with it, instead of the interpreter's exit waiting for them to render the rest."""
    out = tmp_path / "run"
    command = _two_worker_command(out)
    # A shell without job control starts background jobs with SIGINT ignored, and children inherit that (CI, nohup
    # ... &): give the child the default disposition, so that Python turns SIGINT into KeyboardInterrupt there too.
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while len(_complete(out)) < 4 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.2)
    assert process.poll() is None, "the run ended before it could be interrupted"
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 130 and "interrupted" in err
    at_exit = len(_complete(out))
    time.sleep(4)
    assert len(_complete(out)) == at_exit  # no worker renders on
