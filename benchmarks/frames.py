"""Where the benchmark scripts find the project's committed frames (tests/testdata).

One place for these paths, so that moving a test frame means changing one line, not a dozen scripts.
"""
from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TESTDATA = REPO / "tests" / "testdata"
REAL_D435 = TESTDATA / "cleargrasp-real-d435"  # the two ClearGrasp D435 frames with ground truth
CLEARGRASP_SYNTHETIC = TESTDATA / "cleargrasp-synthetic"
KINECT_GLASSES = TESTDATA / "kinect-glasses"
