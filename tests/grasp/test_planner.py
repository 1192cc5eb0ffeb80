from __future__ import annotations

import numpy as np
import pytest

from aispo.grasp.gripper import MAX_OPENING_M
from aispo.grasp.planner import (
    FALLBACK_CLEARANCE_M,
    PANDA,
    TABLE_CLEARANCE_M,
    _contact_quality,
    _Frame,
    _hand_corners,
    _lowest_height,
    approach_directions,
    clear_fallback,
    closing_axes,
    grasp_score,
    plan_grasps,
)
from aispo.grasp.proposer import NoProposal, top_down

from .clouds import visible_cylinder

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
    target = visible_cylinder(0.03, 0.12)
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


def _wall(x: float, top: float = 0.15) -> np.ndarray:
    """A sheet of points in the plane x = `x`, 12 cm wide (y) and up to `top` tall, as a neighbour's side."""
    rng = np.random.default_rng(2)
    return np.stack([np.full(4000, x), rng.uniform(-0.11, 0.01, 4000), rng.uniform(0.006, top, 4000)], axis=1)


def test_a_neighbour_1_cm_away_keeps_the_fingers_out_of_it():
    target = visible_cylinder(0.03, 0.12)  # axis at x = 0.1; the free best grasp closes along x
    assert abs(plan_grasps(target, np.empty((0, 3)), CAMERA)[0].axes()[1][0]) > 0.95
    # An 8 cm neighbour 1 cm from the 12 cm can: a finger may pass on its side only above it.
    grasps = plan_grasps(target, _wall(0.14, top=0.08), CAMERA)
    for g in grasps:
        approach, closing = g.axes()
        fingers = _hand_corners(np.array(g.center), approach, closing, g.opening_m, PANDA)[:16]
        beside = fingers[:, 0] > 0.14 - 0.003
        assert fingers[beside, 2].min() > 0.08 if beside.any() else True
    assert any((_hand_corners(np.array(g.center), *g.axes(), g.opening_m, PANDA)[:16, 0] > 0.14).any()
               for g in grasps)  # and some do: the wall is below them


def test_neighbours_on_both_sides_leave_only_axes_a_single_view_cannot_judge():
    # Walls 1 cm from the can at x = 0.06 and 0.14: the only free closing axes point along the camera ray,
    # where one of the two contacts is on the unseen back of the can.
    with pytest.raises(NoProposal, match="no collision-free antipodal grasp"):
        plan_grasps(visible_cylinder(0.03, 0.12), np.concatenate([_wall(0.06), _wall(0.14)]), CAMERA)


def test_no_points_or_table_only_is_no_proposal():
    with pytest.raises(NoProposal, match="only 0 depth points"):
        plan_grasps(np.empty((0, 3)), np.empty((0, 3)), CAMERA)
    table = np.stack([np.linspace(0, 0.1, 100), np.zeros(100), np.full(100, 0.001)], axis=1)
    with pytest.raises(NoProposal, match="above the table"):
        plan_grasps(table, np.empty((0, 3)), CAMERA)


def test_too_wide_object_has_no_grasp():
    with pytest.raises(NoProposal, match="no collision-free antipodal grasp"):
        plan_grasps(visible_cylinder(0.06, 0.05), np.empty((0, 3)), CAMERA)


def test_fallback_is_the_top_down_heuristic_last():
    target = visible_cylinder(0.03, 0.12)
    planned = plan_grasps(target, np.empty((0, 3)), CAMERA, fallback=True)
    assert planned[-1].kind == "fallback" and all(g.kind != "fallback" for g in planned[:-1])
    only = plan_grasps(visible_cylinder(0.06, 0.05), np.empty((0, 3)), CAMERA, fallback=True)
    assert [g.kind for g in only] == ["fallback"] and only[0].too_wide  # nothing antipodal: tried fully open


def test_fallback_opens_wider_than_the_heuristic():
    """The seen span of a target the planner could not grasp is short of its width: the fallback opens 3 cm past
    it, the heuristic alone 1.5 cm."""
    target = visible_cylinder(0.02, 0.12)
    fallback = plan_grasps(target, np.empty((0, 3)), CAMERA, fallback=True)[-1]
    assert fallback.opening_m == pytest.approx(fallback.width_m + FALLBACK_CLEARANCE_M)
    heuristic = top_down(target)
    assert heuristic.opening_m == pytest.approx(heuristic.width_m + 0.015)


def test_lowest_height_is_the_lowest_hand_corner():
    rng = np.random.default_rng(0)
    for _ in range(50):
        approach = rng.normal(size=3)
        approach /= np.linalg.norm(approach)
        closing = np.cross(approach, rng.normal(size=3))
        closing /= np.linalg.norm(closing)
        center, opening = rng.normal(size=3), rng.uniform(0.01, 0.08)
        lowest = _hand_corners(center, approach, closing, opening, PANDA)[:, 2].min()
        assert _lowest_height(center, approach, closing, opening, PANDA) == pytest.approx(lowest, abs=1e-12)


def _two_contacts(lean_deg: float) -> tuple[_Frame, np.ndarray]:
    """Contact patches at u = -/+3 cm for a straight-down approach (t = -z) closing along x, their outward
    normals tilted `lean_deg` out of the closing line: > 0 leans them up, back towards the palm."""
    u = np.repeat([-0.03, 0.03], 10)
    lean = np.deg2rad(lean_deg)
    normals = np.stack([np.sign(u) * np.cos(lean), np.zeros(20), np.full(20, np.sin(lean))], axis=1)
    zeros = np.zeros(20)
    return _Frame(zeros, u, zeros, zeros[:0], zeros[:0], zeros[:0]), normals


def test_contacts_leaning_back_towards_the_palm_score_below_the_same_lean_towards_the_tips():
    down, along_x = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
    everything = np.ones(20, dtype=bool)
    quality = {}
    for lean in (0.0, 20.0, -20.0):
        frame, normals = _two_contacts(lean)
        quality[lean] = _contact_quality(frame, everything, normals, down, along_x)
    assert quality[0.0] == pytest.approx(1.0)
    assert quality[-20.0] == pytest.approx(np.cos(np.deg2rad(20.0)))  # towards the tips: plain cosine
    # back towards the palm (a lying can above its axis): cos 20 less 0.3 x tan 20
    assert quality[20.0] == pytest.approx(np.cos(np.deg2rad(20.0)) - 0.3 * np.sin(np.deg2rad(20.0))
                                          / np.cos(np.deg2rad(20.0)))


def test_grasp_score_costs_height_above_the_middle_but_not_below():
    middle = np.array([0.1, 0.0, 0.1])
    at = grasp_score(1.0, 0.03, middle, middle, 0.0)
    assert grasp_score(1.0, 0.03, middle + (0, 0, 0.05), middle, 0.0) == pytest.approx(at - 0.3)
    assert grasp_score(1.0, 0.03, middle - (0, 0, 0.05), middle, 0.0) == pytest.approx(at)
    assert grasp_score(1.0, 0.03, middle + (0.05, 0, 0), middle, 0.0) == pytest.approx(at - 0.15)
    assert grasp_score(1.0, 0.02, middle, middle, np.pi / 2) == pytest.approx(at - 0.02 - 0.15 * np.pi / 2)


def test_fallback_turns_clear_of_a_neighbour():
    """A neighbour right where the heuristic's finger would come down: the fallback turns its closing axis
    until the hand's way down is clear, and keeps the heuristic's yaw when nothing is in the way."""
    target = visible_cylinder(0.03, 0.05)
    heuristic = top_down(target, clearance=FALLBACK_CLEARANCE_M)
    alone = clear_fallback(target, np.empty((0, 3)))
    assert alone.kind == "fallback" and alone.yaw == heuristic.yaw and alone.opening_m == heuristic.opening_m
    closing = np.array([np.cos(heuristic.yaw), np.sin(heuristic.yaw), 0.0])
    finger_at = np.array(heuristic.center) + closing * (heuristic.opening_m / 2 + 0.01)
    neighbour = finger_at + np.random.default_rng(0).uniform(-0.005, 0.005, size=(200, 3))
    turned = clear_fallback(target, neighbour)
    turn = abs((turned.yaw - heuristic.yaw + np.pi / 2) % np.pi - np.pi / 2)
    assert np.deg2rad(10) < turn <= np.pi / 2
    assert turned.opening_m <= MAX_OPENING_M and turned.center == heuristic.center
    angles = np.linspace(0, 2 * np.pi, 400)
    ring = np.array(heuristic.center) + 0.05 * np.stack([np.cos(angles), np.sin(angles), 0 * angles], axis=1)
    boxed_in = clear_fallback(target, ring)  # a wall all round, inside the fingers' reach: nothing is clear
    assert boxed_in.yaw == heuristic.yaw
