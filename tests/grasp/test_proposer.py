from __future__ import annotations

import numpy as np
import pytest

from aispo.grasp.proposer import NoProposal, antipodal, top_down

from .clouds import visible_cylinder


def test_top_down_on_a_can():
    grasp = top_down(visible_cylinder(0.03, 0.12))
    assert grasp.center[:2] == pytest.approx((0.1, -0.05), abs=2e-3)
    assert grasp.center[2] == pytest.approx(0.12 - 0.03, abs=1e-3)
    assert grasp.width_m == pytest.approx(0.06, abs=2e-3)
    assert grasp.opening_m == pytest.approx(grasp.width_m + 0.015) and not grasp.too_wide
    assert 0 <= grasp.yaw < np.pi


def test_top_down_box_closes_across_the_narrow_side_and_low_objects_stay_above_table():
    rng = np.random.default_rng(1)
    box = np.stack([rng.uniform(-0.05, 0.05, 3000), rng.uniform(-0.02, 0.02, 3000), np.full(3000, 0.03)], axis=1)
    grasp = top_down(box)
    assert abs(np.sin(grasp.yaw)) == pytest.approx(1.0, abs=1e-3)  # closing along y, the 4 cm side
    assert grasp.width_m == pytest.approx(0.04, abs=1e-3)
    assert grasp.center[2] == 0.015  # top - 3 cm would be inside the table


def test_too_wide_opens_fully():
    grasp = top_down(visible_cylinder(0.05, 0.08))
    assert grasp.too_wide and grasp.opening_m == 0.08 and grasp.width_m == pytest.approx(0.10, abs=3e-3)


def test_no_points_no_proposal():
    with pytest.raises(NoProposal, match="only 3 valid depth points"):
        top_down(np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        top_down(np.zeros((30, 2)))


def test_antipodal_on_a_can_grasps_across_its_visible_silhouette():
    points = visible_cylinder(0.033, 0.12)
    grasp = antipodal(points, viewpoint=np.array([0.1, -0.6, 0.5]))
    assert grasp.width_m == pytest.approx(0.066, abs=3e-3)
    assert abs(np.cos(grasp.yaw)) == pytest.approx(1.0, abs=0.02)  # across the silhouette, x
    assert 0.015 <= grasp.center[2] <= 0.12


def test_antipodal_rejects_a_flat_patch():
    rng = np.random.default_rng(2)
    flat = np.stack([rng.uniform(0, 0.05, 500), rng.uniform(0, 0.05, 500), np.zeros(500)], axis=1)
    with pytest.raises(NoProposal, match="antipodal"):
        antipodal(flat, viewpoint=np.array([0.0, -0.5, 0.5]))
