"""Shared fixtures: where the real data lives."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
TESTDATA = REPO / "tests" / "testdata"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """../shared beside the repository (CI places it there); tests that need it skip without it."""
    if not SHARED.is_dir():
        pytest.skip(f"{SHARED} is not present")
    return SHARED


@pytest.fixture(scope="session")
def testdata_dir() -> Path:
    return TESTDATA


@pytest.fixture(scope="session", autouse=True)
def private_cache(tmp_path_factory) -> Path:
    """AISPO's cache (ONNX Runtime graphs, convex decompositions) in a folder of the test session, so tests leave
    the user's ~/.cache/aispo alone; Mitsuba's compiled kernels stay where they were, which only saves time."""
    from aispo.synth.mitsuba_setup import drjit_cache_dir

    os.environ.setdefault("DRJIT_CACHE_DIR", str(drjit_cache_dir()))
    folder = tmp_path_factory.mktemp("aispo-cache")
    os.environ["AISPO_CACHE_DIR"] = str(folder)
    return folder
