"""Shared fixtures: where the real data lives."""

from __future__ import annotations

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
