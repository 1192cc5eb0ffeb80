"""`aispo data stats`: per-material failure statistics, exact on a fixture, sane on real D435 frames."""

from __future__ import annotations

import json

import pytest

from aispo.cli import main

from .layouts import BOXES, write_dreds_frame

KEYS = {"missing_fraction", "mae_present_m", "within_1cm_fraction", "n_pixels"}


def stats(capsys, *argv: str) -> dict:
    assert main(["data", "stats", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_stats_exact_on_fixture(tmp_path, capsys):
    write_dreds_frame(tmp_path / "train" / "00000")
    result = stats(capsys, str(tmp_path), "--format", "dreds")
    assert set(result) == {"transparent", "specular", "diffuse", "background"}
    assert all(set(row) >= KEYS for row in result.values())
    (r0, r1, c0, c1), _ = BOXES[1]
    assert result["transparent"] == {"missing_fraction": 1.0, "mae_present_m": None, "median_present_m": None,
                                     "within_1cm_fraction": 0.0, "n_pixels": (r1 - r0) * (c1 - c0)}
    specular = result["specular"]
    assert specular["missing_fraction"] == 0.0 and specular["within_1cm_fraction"] == 0.0
    assert specular["mae_present_m"] == pytest.approx(0.03, abs=1e-6)
    assert specular["median_present_m"] == pytest.approx(0.03, abs=1e-4)
    assert result["diffuse"]["mae_present_m"] == 0.0 and result["diffuse"]["within_1cm_fraction"] == 1.0
    assert result["background"]["missing_fraction"] == 0.0


def test_stats_real_cleargrasp_d435(testdata_dir, capsys):
    result = stats(capsys, str(testdata_dir / "cleargrasp-real-d435"), "--format", "cleargrasp", "--per-frame")
    assert result["specular"]["n_pixels"] == 0 and result["diffuse"]["n_pixels"] == 0  # mask = transparent
    assert len(result["frames"]) == 2
    for frame in result["frames"]:
        transparent = frame["transparent"]
        assert transparent["n_pixels"] > 10_000
        assert 0.22 <= transparent["missing_fraction"] <= 0.75
        assert 0.015 <= transparent["mae_present_m"] <= 0.06
        assert frame["background"]["missing_fraction"] < 0.1
        assert frame["background"]["mae_present_m"] < 0.005
    pooled = result["transparent"]
    assert pooled["n_pixels"] == sum(f["transparent"]["n_pixels"] for f in result["frames"])
    main(["data", "stats", str(testdata_dir / "cleargrasp-real-d435"), "--format", "cleargrasp"])
    assert "transparent" in capsys.readouterr().out
