from __future__ import annotations

import json

from aispo.cli import main


def test_cli_runs_and_writes_json(glass_root, grasp_cache, tmp_path, capsys):
    out = tmp_path / "t.jsonl"
    code = main(["grasp-bench", "--data", f"synthetic:{glass_root}", "--method", "gt,raw", "--trials", "1",
                 "--friction", "0.5", "--workers", "1", "--cache", str(grasp_cache), "--json", str(out),
                 "--no-progress"])
    assert code == 0
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(records) == 4
    assert {"method", "frame", "object_id", "material", "friction", "seed", "proposal", "outcome",
                        "reason"} <= set(records[0])
    table = capsys.readouterr().out
    assert "| gt | 1.00" in table and "| raw | 0.00" in table


def test_cli_reports_missing_geometry(nogeom_root, grasp_cache, capsys):
    code = main(["grasp-bench", "--data", f"synthetic:{nogeom_root}", "--cache", str(grasp_cache), "--no-progress"])
    assert code == 2
    assert "instance 1 has no 'mesh'" in capsys.readouterr().err


def test_cli_names_the_object_too_wide_for_the_gripper(wide_root, grasp_cache, capsys):
    code = main(["grasp-bench", "--data", f"synthetic:{wide_root}", "--friction", "0.5", "--workers", "1",
                 "--cache", str(grasp_cache), "--no-progress"])
    assert code == 0
    err = capsys.readouterr().err
    assert ("object 1 (box) is 10.0 cm across at the grasp height; the gripper's 8.0 cm opening needs 5 mm "
            "to spare on each side") in err
