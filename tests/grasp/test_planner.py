from __future__ import annotations

import numpy as np
import pytest

from aispo.grasp.gripper import MAX_OPENING_M
from aispo.grasp.planner import (
    PANDA,
    TABLE_CLEARANCE_M,
    _hand_corners,
    approach_directions,
    closing_axes,
    plan_grasps,
)
from aispo.grasp.proposer import NoProposal

from .test_proposer import _cylinder_points as _visible_cylinder  # the side facing the camera (-y) + top

CAMERA = np.array([0.1, -0.6, 0.5])  # in front of the objects (-y), above the table


def _unit(v) -> float:
    return float(np.linalg.norm(v))


def test_directions_and_axes_are_unit_and_perpendicular():
    short, tall = approach_directions(0.05), approach_directions(0.2)
    assert len(short) == 17 and len(tall) == 25  # side grasps only for tall targets
    assert {kind for _, kind in tall} == {"top-down", "inclined", "side"}
    for approach, _ in tall:
        assert _unit(approach) == pytest.approx(1.0)
        for closing in closing_axes(approach):
            assert _unit(closing) == pytest.approx(1.0) and abs(closing @ approach) < 1e-9


def test_can_gets_antipodal_grasps_best_first_clear_of_the_table():
    target = _visible_cylinder(0.03, 0.12)
    grasps = plan_grasps(target, np.empty((0, 3)), CAMERA)
    assert 1 <= len(grasps) <= 5
    assert [g.score for g in grasps] == sorted((g.score for g in grasps), reverse=True)
    for g in grasps:
        approach, closing = g.axes()
        assert abs(approach @ closing) < 1e-9
        assert 0.01 <= g.width_m <= MAX_OPENING_M - 0.01
        assert g.opening_m == pytest.approx(min(g.width_m + 0.02, MAX_OPENING_M))
        corners = _hand_corners(np.array(g.center), approach, closing, g.opening_m, PANDA)
        assert corners[:, 2].min() >= TABLE_CLEARANCE_M
    best = grasps[0]
    assert best.kind == "top-down"  # an upright can: straight down scores highest
    assert best.width_m == pytest.approx(0.06, abs=3e-3)  # across the full diameter
    assert np.linalg.norm(np.array(best.center[:2]) - (0.1, -0.05)) < 0.01


def _wall(x: float) -> np.ndarray:
    """A sheet of points in the plane x = `x`, 12 cm wide (y) and 15 cm tall, as a neighbour's side."""
    rng = np.random.default_rng(2)
    return np.stack([np.full(4000, x), rng.uniform(-0.11, 0.01, 4000), rng.uniform(0.006, 0.15, 4000)], axis=1)


def test_a_neighbour_1_cm_away_rules_out_closing_towards_it():
    target = _visible_cylinder(0.03, 0.12)  # axis at x = 0.1; the free best grasp closes along x
    assert abs(plan_grasps(target, np.empty((0, 3)), CAMERA)[0].axes()[1][0]) > 0.95
    for g in plan_grasps(target, _wall(0.14), CAMERA):
        approach, closing = g.axes()
        corners = _hand_corners(np.array(g.center), approach, closing, g.opening_m, PANDA)
        assert corners[:16, 0].max() < 0.14  # neither finger reaches into the neighbour


def test_neighbours_on_both_sides_leave_only_axes_a_single_view_cannot_judge():
    # Walls 1 cm from the can at x = 0.06 and 0.14: the only free closing axes point along the camera ray,
    # where one of the two contacts is on the unseen back of the can.
    with pytest.raises(NoProposal, match="no collision-free antipodal grasp"):
        plan_grasps(_visible_cylinder(0.03, 0.12), np.concatenate([_wall(0.06), _wall(0.14)]), CAMERA)


def test_no_points_or_table_only_is_no_proposal():
    with pytest.raises(NoProposal, match="only 0 depth points"):
        plan_grasps(np.empty((0, 3)), np.empty((0, 3)), CAMERA)
    table = np.stack([np.linspace(0, 0.1, 100), np.zeros(100), np.full(100, 0.001)], axis=1)
    with pytest.raises(NoProposal, match="above the table"):
        plan_grasps(table, np.empty((0, 3)), CAMERA)


def test_too_wide_object_has_no_grasp():
    with pytest.raises(NoProposal, match="no collision-free antipodal grasp"):
        plan_grasps(_visible_cylinder(0.06, 0.05), np.empty((0, 3)), CAMERA)


def test_fallback_is_the_top_down_heuristic_last():
    target = _visible_cylinder(0.03, 0.12)
    planned = plan_grasps(target, np.empty((0, 3)), CAMERA, fallback=True)
    assert planned[-1].kind == "fallback" and all(g.kind != "fallback" for g in planned[:-1])
    only = plan_grasps(_visible_cylinder(0.06, 0.05), np.empty((0, 3)), CAMERA, fallback=True)
    assert [g.kind for g in only] == ["fallback"] and only[0].too_wide  # nothing antipodal: tried fully open
