"""`aispo data check` on the real ClearGrasp frames and on broken fixtures."""

from __future__ import annotations

import json

from aispo.cli import main

from .layouts import write_dreds_frame


def run_json(capsys, *argv: str) -> tuple[int, dict]:
    code = main(["data", "check", *argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_check_real_cleargrasp(testdata_dir, capsys):
    code, report = run_json(capsys, str(testdata_dir / "cleargrasp-real-d435"), "--format", "cleargrasp")
    assert code == 0 and report["first_problem"] is None
    assert report["frames"] == 2 and report["resolutions"] == {"1280x720": 2}
    low, high = report["raw_depth_range_m"]
    assert 0.3 <= low < high <= 1.5
    assert 0.05 < report["raw_missing_fraction"] < 0.4
    assert 0.01 < report["mask_coverage"] < 0.2 and report["frames_with_empty_mask"] == 0


def test_check_reports_first_problem(tmp_path, capsys):
    folder = tmp_path / "train" / "00000"
    write_dreds_frame(folder)
    write_dreds_frame(folder, prefix="0001")
    write_dreds_frame(folder, prefix="0002")
    (folder / "0001_mask.exr").unlink()
    (folder / "0002_simDepthImage.exr").write_bytes(b"\x76\x2f\x31\x01 truncated")
    code, report = run_json(capsys, str(tmp_path), "--format", "dreds")
    assert code == 1 and report["frames"] == 2 and report["problems"] == 2
    assert "0001_mask.exr" in report["first_problem"]
    code = main(["data", "check", str(tmp_path), "--format", "dreds"])
    text = capsys.readouterr().out
    assert code == 1 and "first problem:" in text and "0001_mask.exr" in text
    code = main(["data", "check", str(tmp_path / "absent"), "--format", "dreds"])
    assert code == 2 and "not found" in capsys.readouterr().err


def test_check_passes_format_options(tmp_path, capsys):
    from .layouts import write_transcg
    write_transcg(tmp_path)
    code, report = run_json(capsys, str(tmp_path), "--format", "transcg", "--option", "camera=l515")
    assert code == 0 and report["frames"] == 1
    assert main(["data", "check", str(tmp_path), "--format", "transcg", "--option", "camera"]) == 2
    assert "KEY=VALUE" in capsys.readouterr().err
