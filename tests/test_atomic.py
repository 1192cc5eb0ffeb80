"""atomic: a reader sees the old version or the new one, and a failed writer leaves nothing behind."""

from __future__ import annotations

import json

import pytest

from aispo import atomic


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


def test_writing_replaces_the_file_in_one_step(tmp_path):
    target = tmp_path / "a.json"
    atomic.write_json(target, {"v": 1})
    atomic.write_json(target, {"v": 2})
    assert json.loads(target.read_text()) == {"v": 2}
    assert _names(tmp_path) == ["a.json"]


def test_a_failed_writer_keeps_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="disk on fire"), atomic.writing(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("disk on fire")
    assert target.read_text() == "old"
    assert _names(tmp_path) == ["a.txt"]


def test_writing_nothing_is_an_error(tmp_path):
    with pytest.raises(OSError, match="nothing was written"), atomic.writing(tmp_path / "a.txt"):
        pass
    assert _names(tmp_path) == []


def test_output_set_replaces_the_whole_folder(tmp_path):
    out = tmp_path / "out"
    with atomic.output_set(out) as tmp:
        (tmp / "depth.png").write_bytes(b"1")
        (tmp / "old_only.txt").write_text("x")
    with atomic.output_set(out) as tmp:
        (tmp / "depth.png").write_bytes(b"2")
    assert _names(out) == ["depth.png"] and (out / "depth.png").read_bytes() == b"2"
    assert _names(tmp_path) == ["out"]


def test_output_set_failure_leaves_the_previous_set(tmp_path):
    out = tmp_path / "out"
    with atomic.output_set(out) as tmp:
        (tmp / "depth.png").write_bytes(b"1")
    with pytest.raises(ValueError), atomic.output_set(out) as tmp:
        (tmp / "depth.png").write_bytes(b"2")
        raise ValueError("bad frame")
    assert (out / "depth.png").read_bytes() == b"1"
    assert _names(tmp_path) == ["out"]


def test_file_group_adds_files_beside_others_with_the_marker_last(tmp_path):
    (tmp_path / "0000_frame.json").write_text("{}")  # another, complete group in the same folder
    with atomic.file_group(tmp_path, ".partial-0001", last="0001_frame.json") as stage:
        stage("0001_frame.json").write_text("{}")  # written first, still renamed last
        staged = stage("0001_color.png")
        assert staged.name == "0001_color.part.png" and staged.parent.name == ".partial-0001"
        staged.write_bytes(b"png")
        meshes = stage("0001_meshes")
        meshes.mkdir()
        (meshes / "inst01.obj").write_text("v 0 0 0\n")
    assert _names(tmp_path) == ["0000_frame.json", "0001_color.png", "0001_frame.json", "0001_meshes"]
    assert (tmp_path / "0001_color.png").read_bytes() == b"png"
    assert _names(tmp_path / "0001_meshes") == ["inst01.obj"]


def test_file_group_failure_leaves_no_marker_and_no_staging(tmp_path):
    with pytest.raises(RuntimeError), atomic.file_group(tmp_path, ".partial-0001", last="0001_frame.json") as stage:
        stage("0001_color.png").write_bytes(b"png")
        raise RuntimeError("renderer died")
    assert _names(tmp_path) == []


def test_file_group_without_its_marker_is_an_error(tmp_path):
    group = atomic.file_group(tmp_path, ".partial-0001", last="0001_frame.json")
    with pytest.raises(OSError, match="0001_frame.json was not written"), group as stage:
        stage("0001_color.png").write_bytes(b"png")
    assert _names(tmp_path) == []


def test_file_group_clears_what_a_killed_writer_left(tmp_path):
    stale = tmp_path / ".partial-0001"
    stale.mkdir()
    (stale / "0001_color.part.png").write_bytes(b"half a file")
    with atomic.file_group(tmp_path, ".partial-0001", last="0001_frame.json") as stage:
        stage("0001_frame.json").write_text("{}")
    assert _names(tmp_path) == ["0001_frame.json"]
