"""Shared fixtures for the data-engine tests: one tiny real render, reused by several tests."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from aispo.synth.generate import RunSettings, generate
from aispo.synth.sensor import StereoConfig

TINY = RunSettings(seed=5, split="train", size=(64, 64), views=1, rgb_spp=4, save_ir=True,
                   stereo=dataclasses.replace(StereoConfig(), ir_spp=1))


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> Path:
    """Two real 64x64 frames (Mitsuba render, IR pair, SGBM) written by `generate`, with the IR pair."""
    out = tmp_path_factory.mktemp("synth_tiny")
    made = generate(out, 2, TINY, workers=1, show_progress=False)
    assert made == 2
    return out
