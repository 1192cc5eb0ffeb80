from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from aispo.grasp.bench import BenchConfig, plan, read_records, record_key, run_bench, summarize, touches_border
from aispo.grasp.frames import GeometryMissingError


def _config(root, cache, **kw):
    base = {"root": root, "methods": ["gt", "raw"], "frictions": (0.5,), "trials": 2, "seed": 7, "workers": 1,
            "cache_dir": cache, "progress": False}
    base.update(kw)
    return BenchConfig(**base)


def _by(records, method, object_id):
    return [r for r in records if r["method"] == method and r["object_id"] == object_id]


def test_gt_succeeds_glass_fails_holes_give_no_proposal(glass_root, grasp_cache):
    records = run_bench(_config(glass_root, grasp_cache))
    assert len(records) == 2 * 2 * 2  # methods x objects x trials
    for r in _by(records, "gt", 1) + _by(records, "gt", 2):
        assert r["success"] and r["outcome"] == "success", r["reason"]
        assert r["after_hold"]["rise_m"] >= 0.10 and r["after_hold"]["left_n"] > 0 < r["after_hold"]["right_n"]
    for r in _by(records, "raw", 1):  # the cup's pixels show the table behind the glass
        assert r["outcome"] == "failure" and not r["success"] and r["reason"]
        assert r["proposal"]["center"][2] == pytest.approx(0.015)  # it aimed at the table
    for r in _by(records, "raw", 2):  # the can's pixels are holes
        assert r["outcome"] == "no_proposal" and r["reason"].startswith("no_proposal: only 0 valid depth points")
    summary = summarize(records, reference="gt")
    assert summary["table"]["gt"]["total"]["rate"] == 1.0 and summary["table"]["raw"]["total"]["rate"] == 0.0
    # Two objects, each failing both its trials: McNemar counts four independent losses (p = 2 / 2**4), the
    # by-object test two (p = 2 / 2**2).
    assert summary["mcnemar"]["raw"] == {"pairs": 4, "only_method": 0, "only_reference": 4, "p_value": 0.125,
                                         "objects": 2, "p_by_object": 0.5}


def test_same_seed_same_outcomes_in_process_and_pool(glass_root, grasp_cache):
    config = _config(glass_root, grasp_cache, methods=["gt"], frictions=(0.3, 1.0), trials=2)
    first = run_bench(config)
    second = run_bench(_config(glass_root, grasp_cache, methods=["gt"], frictions=(0.3, 1.0), trials=2, workers=2))
    assert json.dumps(first, sort_keys=True) == json.dumps(second, sort_keys=True)
    other = run_bench(_config(glass_root, grasp_cache, methods=["gt"], frictions=(0.3,), trials=1, seed=8))
    assert other[0]["executed"] != first[0]["executed"]  # the seed drives the execution noise


def test_resume_drops_torn_line_and_skips_finished(glass_root, grasp_cache, tmp_path):
    out = tmp_path / "trials.jsonl"
    config = _config(glass_root, grasp_cache, methods=["gt"], json_path=out)
    records = run_bench(config)
    lines = out.read_text().splitlines()
    assert len(lines) == len(records) == 4
    out.write_text("\n".join(lines[:2]) + "\n" + lines[2][: len(lines[2]) // 2])  # interrupted mid-line
    assert len(read_records(out)) == 2 and out.read_text().endswith("\n")
    again = run_bench(config)
    assert again == records  # same records, in plan order
    in_file = sorted((json.loads(x) for x in out.read_text().splitlines()), key=record_key)
    assert in_file == sorted(records, key=record_key)  # each trial exactly once


def test_resume_refuses_other_settings(glass_root, grasp_cache, tmp_path):
    out = tmp_path / "trials.jsonl"
    run_bench(_config(glass_root, grasp_cache, methods=["raw"], trials=1, json_path=out))
    with pytest.raises(ValueError, match="another seed or other physics"):
        run_bench(_config(glass_root, grasp_cache, methods=["raw"], trials=1, json_path=out, seed=99))


def test_antipodal_proposer_grasps_from_gt(glass_root, grasp_cache):
    records = run_bench(_config(glass_root, grasp_cache, methods=["gt"], trials=1, proposer="antipodal"))
    assert [r["outcome"] for r in records] == ["success", "success"]
    assert all(r["proposer"] == "antipodal" for r in records)


def test_too_wide_unseen_cut_and_not_at_rest_targets_are_skipped_with_messages(wide_root, grasp_cache):
    records = run_bench(_config(wide_root, grasp_cache, methods=["gt"], trials=1))
    box, cup, cube, hidden, cut = (_by(records, "gt", i) for i in (1, 2, 3, 4, 5))
    assert [r["outcome"] for r in box] == ["skipped"]
    assert ("10.0 cm across at the grasp height; the gripper's 8.0 cm opening needs 5 mm to spare on each side "
            "(at most 7.0 cm)") in box[0]["reason"]
    assert cup[0]["success"]
    assert [r["outcome"] for r in cube] == ["skipped"]
    assert cube[0]["reason"].startswith("target_unstable: object 3 (cube) moved ")
    assert "not at rest in simulation" in cube[0]["reason"]
    assert hidden[0]["outcome"] == "skipped" and hidden[0]["reason"] == (
        "not_visible: object 4 (can) covers 0 pixels of the frame's instance mask; no depth method can be judged "
        "on fewer than 20")
    assert cut[0]["outcome"] == "skipped" and cut[0]["visible_px"] > 1000 and cut[0]["reason"] == (
        "cut_by_border: object 5 (can) reaches the image border; part of it is out of view, where no depth method "
        "sees it")
    assert summarize(records)["skipped"] == {"cut_by_border": 1, "not_visible": 1, "object_too_wide": 1,
                                             "target_unstable": 1}


def test_touches_border():
    mask = np.zeros((6, 8), dtype=bool)
    mask[2:4, 2:6] = True
    assert not touches_border(mask)
    mask[3, 1] = True
    assert touches_border(mask) and not touches_border(mask, border_px=1)


def test_frame_without_geometry_stops_the_run(nogeom_root, grasp_cache):
    with pytest.raises(GeometryMissingError, match="has no 'mesh'"):
        run_bench(_config(nogeom_root, grasp_cache))


def test_config_checks(glass_root, grasp_cache):
    with pytest.raises(ValueError, match="proposer"):
        _config(glass_root, grasp_cache, proposer="magic")
    with pytest.raises(ValueError, match="frictions"):
        _config(glass_root, grasp_cache, frictions=(0.0,))


def test_6dof_planner_grasps_from_gt_and_records_its_candidates(glass_root, grasp_cache):
    records = run_bench(_config(glass_root, grasp_cache, methods=["gt"], trials=1, proposer="6dof"))
    assert [r["outcome"] for r in records] == ["success", "success"]
    for r in records:
        assert 2 <= r["candidates"] <= 6 and len(r["attempts"]) == 1  # planned + the fallback; the first held
        assert r["attempts"][0]["reason"] is None and r["proposal"] == r["attempts"][0]["grasp"]
        approach, closing = np.array(r["executed"]["approach"]), np.array(r["executed"]["closing"])
        assert np.linalg.norm(approach) == pytest.approx(1.0) and abs(approach @ closing) < 1e-9
        assert r["after_hold"]["target_tilt_deg"] < 30


def test_failure_causes_of_real_trials(glass_root, grasp_cache):
    from aispo.grasp.analysis import CAUSES, failure_cause, failure_table

    records = run_bench(_config(glass_root, grasp_cache, methods=["gt", "raw"], trials=1))
    causes = {(r["method"], r["object_id"]): failure_cause(r) for r in records}
    assert causes[("gt", 1)] is None and causes[("gt", 2)] is None  # successes have no cause
    assert causes[("raw", 2)] == "no_grasp_found"  # the can's pixels are holes
    assert causes[("raw", 1)] in CAUSES[1:-1]  # aimed at the table behind the glass: a named physical cause
    table = failure_table(records)
    assert table["gt"]["transparent"] == {"trials": 1}
    assert table["raw"]["specular"] == {"trials": 1, "failures": 1, "no_grasp_found": 1}


def test_planning_in_two_processes_gives_the_single_process_plan(two_frame_root, grasp_cache):
    def planned(workers):
        specs, skipped = plan(_config(two_frame_root, grasp_cache, methods=["gt", "raw"], workers=workers))
        return [(s.key, s.grasps, s.no_proposal) for s in specs], skipped

    single, pooled = planned(1), planned(2)
    assert {key["frame"] for key, _, _ in single[0]} == {"test/00000/0000", "test/00001/0000"}
    assert all(grasps for key, grasps, _ in single[0] if key["method"] == "gt")
    assert pooled == single  # same candidates in the same frame order


def _paired_records(n_objects: int) -> list[dict]:
    """Two methods' trials on `n_objects` objects of distinct frames, three frictions each, outcomes drawn once."""
    rng = np.random.default_rng(3)
    records = []
    for i in range(n_objects):
        for friction in (0.3, 0.5, 1.0):
            for method, rate in (("a", 0.6), ("b", 0.4)):
                records.append({"method": method, "material": "transparent", "outcome": "judged",
                                "success": bool(rng.random() < rate), "proposer": "6dof",
                                "frame": f"test/{i:05d}/0000", "object_id": i % 7, "friction": friction, "trial": 0})
    return records


def test_the_by_object_p_is_the_same_in_every_process_and_record_order():
    """30 objects: too many for the exact test, so the p comes from seeded random swaps, which must meet the same
    clusters in the same order whatever the order of the trials file and Python's string hashing."""
    records = _paired_records(30)
    p = summarize(records, reference="b")["mcnemar"]["a"]["p_by_object"]
    assert 0 < p < 1
    assert summarize(records[::-1], reference="b")["mcnemar"]["a"]["p_by_object"] == p
    script = ("import json, sys; from aispo.grasp.bench import summarize; "
              "print(summarize(json.load(sys.stdin), reference='b')['mcnemar']['a']['p_by_object'])")
    for hash_seed in ("1", "2"):
        out = subprocess.run([sys.executable, "-c", script], input=json.dumps(records), capture_output=True,
                             text=True, check=True, env=dict(os.environ, PYTHONHASHSEED=hash_seed), timeout=120)
        assert float(out.stdout) == p, hash_seed
