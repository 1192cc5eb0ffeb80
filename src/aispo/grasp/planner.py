"""A 6-DoF antipodal grasp planner for the Panda hand, from a depth image's point cloud alone.

    grasps = plan_grasps(target, others, viewpoint)     # best first; NoProposal when nothing fits

`target`: (N, 3) world points of the object to pick (its mask's depth); `others`: (M, 3) the rest of the
frame's points (neighbours, walls; the table is handled as the plane z = 0 and its points are dropped);
`viewpoint`: the camera centre. Nothing else about the scene is used.

Candidates. Approach directions: straight down; inclined 30 and 60 degrees from vertical at 8 azimuths; and
horizontal side grasps at 8 azimuths for targets taller than `SIDE_MIN_HEIGHT_M`. For each, closing axes
perpendicular to the approach every 15 degrees, restricted to those within 60 degrees of perpendicular to the
camera ray (both contacts are then on the silhouette, where a single view sees them); finger slabs through
the target's middle and 1 cm either side; pad depths 2, 3 and 4 cm past the target's first point along the
approach. A candidate is kept when
  * the target points between the fingers (>= `MIN_POINTS_BETWEEN`) span at least 1 cm and at most the
    opening less 5 mm per side (the hand then opens to the span + 2 cm, at most 8 cm);
  * the contacts are antipodal: at each end of that span the mean outward normal (PCA, flipped away from the
    target's centroid) lies within 45 degrees of the closing line (`MIN_QUALITY`);
  * no other point lies between the fingers (it would be grasped too);
  * the two fingers and the palm, swept back along the approach over the pre-grasp distance, contain no point
    of the cloud (target or not; `COLLISION_MARGIN_M` around the hand's boxes);
  * every corner of the hand's boxes stays `TABLE_CLEARANCE_M` above the table.
Score (`grasp_score`, higher first; the weights are a choice, stated here): the antipodal quality, i.e.
the worse of the two contacts' outward normal . closing direction on the surfaces the fingers press on (1 =
both along the closing line, inside any friction cone), less 0.3 x the tangent of a normal's lean back
towards the palm (squeezing such a surface pushes the object out past the fingertips: a lying can held above
its axis, a bottle's shoulder); + 2 x the pad depth (m, up to 3 cm: deeper grasps hold better); - 3 x the
horizontal distance (m) from the grasp centre to the middle of the target's extent (torque on lift); - 6 x
the height (m) of the grasp above that middle (held by its neck, a bottle turns about the closing axis and
slips out); - 0.15 x the approach's tilt from vertical (radians: straight down is what a bin-picking robot
reaches most easily); how they were chosen: docs/grasp-benchmark.md. Candidates are returned best first, one
per approach direction and closing axis; with `fallback`, the top-down heuristic's grasp comes last (the
benchmark's `6dof` proposer uses it), opened to the span + `FALLBACK_CLEARANCE_M` and turned to the nearest
closing yaw at which the hand meets no point of the cloud on its way down (`clear_fallback`).

Hand geometry, in the pad frame (t along the approach from the point between the pads, u along the closing
axis, v = u x t), from the collision meshes of pybullet_data's franka_panda (hand.obj, finger.obj; the pad
centre is 10.5 cm from the hand origin, panda_grasptarget): each finger |v| <= 10.5 mm, 26.5 mm thick
outside the opening, t in [-46.6, +7.2] mm; the palm |u| <= 104 mm, |v| <= 31.6 mm, t in [-131, -39] mm.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, replace

import numpy as np

from .gripper import MAX_OPENING_M
from .proposer import DOWN, MIN_MARGIN_M, MIN_POINTS, Grasp, NoProposal, point_normals, span, top_down


@dataclass(frozen=True)
class HandBoxes:
    """The Panda hand as boxes in the pad frame (metres); see the module docstring."""

    finger_half_v: float = 0.0105
    finger_thickness: float = 0.0265
    finger_t: tuple[float, float] = (-0.0466, 0.0072)
    palm_half_u: float = 0.104
    palm_half_v: float = 0.0316
    palm_t: tuple[float, float] = (-0.131, -0.039)


PANDA = HandBoxes()
PREGRASP_M = 0.10  # the hand starts this far back along the approach (the default of trial.PhysicsParams)
COLLISION_MARGIN_M = 0.003
# Opening = span + 2 cm where it fits (the top-down heuristic's 1.5 cm put a fingertip on the rim of lying cans:
# the seen span is a few mm short of the true one, and execution noise adds up to 6 mm).
PLANNER_CLEARANCE_M = 0.02
# The fallback is planned without the antipodal checks, on targets whose sides the planner could not see
# (upright cans from above): a single view's span is up to 2 cm short of the true width there. With true depth
# on the 160 grasp frames, opening it to the span + 3 cm instead of the heuristic's 1.5 cm cut its collisions
# on approach from 87 to 34 trials and took GT success from 0.916 to 0.942 (docs/grasp-benchmark.md).
FALLBACK_CLEARANCE_M = 0.03
TABLE_CLEARANCE_M = 0.004
TABLE_POINTS_BELOW_M = 0.005  # cloud points this close to the table plane are the table
SIDE_MIN_HEIGHT_M = 0.08
MIN_POINTS_BETWEEN = 8
PAD_DEPTHS_M = (0.02, 0.03, 0.04)
SLAB_OFFSETS_M = (0.0, -0.01, 0.01)
TILTS_DEG = (30.0, 60.0)
AZIMUTHS = 8
CLOSING_STEP_DEG = 15.0
MAX_VIEW_COSINE = 0.5  # |closing . camera ray| at most cos(60 deg)
CONTACT_BAND_M = 0.004
MAX_FACING = 0.7  # |normal . approach| below this: a surface the fingers slide along and press on
# Both contact normals within ~45 degrees of the closing line (PCA normals are noisy, so not the friction cone
# itself). 60 degrees let diagonal chords of lying cans through, which slip or land a finger on the rim; with
# true depth on the 120 grasp frames not used for tuning, 45 degrees took GT success from 0.887 to 0.907
# (docs/grasp-benchmark.md).
MIN_QUALITY = 0.7
MIN_WIDTH_M = 0.01  # narrower spans are slivers of a partly seen surface, not an object between the fingers
MAX_TARGET_POINTS = 1500
MAX_OTHER_POINTS = 4000
NEIGHBOURHOOD_M = 0.3
# Score weights (a choice, measured on the first 40 grasp frames with true depth; see the module docstring).
EJECT_WEIGHT = 0.3  # contact normals leaning back towards the hand: the squeeze pushes the object out past the tips
ABOVE_MIDDLE_WEIGHT = 6.0  # per metre the grasp sits above the target's middle: a neck grasp lets a bottle swing out


def approach_directions(height_m: float) -> list[tuple[np.ndarray, str]]:
    """(unit approach vector, kind) for every direction the planner tries on a target this tall."""
    directions = [(np.array([0.0, 0.0, -1.0]), "top-down")]
    azimuths = np.arange(AZIMUTHS) * 2 * np.pi / AZIMUTHS
    for tilt in np.deg2rad(TILTS_DEG):
        directions += [(np.array([np.sin(tilt) * np.cos(a), np.sin(tilt) * np.sin(a), -np.cos(tilt)]), "inclined")
                       for a in azimuths]
    if height_m > SIDE_MIN_HEIGHT_M:
        directions += [(np.array([np.cos(a), np.sin(a), 0.0]), "side") for a in azimuths]
    return directions


def closing_axes(approach: np.ndarray) -> list[np.ndarray]:
    """Unit axes perpendicular to `approach`, every CLOSING_STEP_DEG over half a turn."""
    first = np.cross(approach, (0.0, 0.0, 1.0))
    if np.linalg.norm(first) < 1e-6:  # straight down: start from world x
        first = np.array([1.0, 0.0, 0.0])
    first /= np.linalg.norm(first)
    second = np.cross(approach, first)
    angles = np.deg2rad(np.arange(0.0, 180.0, CLOSING_STEP_DEG))
    return [np.cos(a) * first + np.sin(a) * second for a in angles]


def _subsample(points: np.ndarray, limit: int) -> np.ndarray:
    """At most `limit` points, evenly strided (deterministic)."""
    if len(points) <= limit:
        return points
    return points[np.linspace(0, len(points) - 1, limit).astype(np.int64)]


@dataclass
class _Frame:
    """Target and obstacle points expressed along one (approach, closing) pair."""

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    ot: np.ndarray
    ou: np.ndarray
    ov: np.ndarray


def _hand_corners(center: np.ndarray, approach: np.ndarray, closing: np.ndarray, opening: float,
                  hand: HandBoxes) -> np.ndarray:
    """(24, 3) world corners of the two finger boxes and the palm box at the grasp pose."""
    binormal = np.cross(closing, approach)
    return center + _box_corners(opening, hand) @ np.stack([closing, binormal, approach])


def _boxes(opening: float, hand: HandBoxes) -> tuple[tuple[tuple[float, float], ...], ...]:
    """The (low, high) ranges along u, v and t of the left finger, the right finger and the palm."""
    outer = opening / 2 + hand.finger_thickness
    finger_v = (-hand.finger_half_v, hand.finger_half_v)
    return (((-outer, -opening / 2), finger_v, hand.finger_t), ((opening / 2, outer), finger_v, hand.finger_t),
            ((-hand.palm_half_u, hand.palm_half_u), (-hand.palm_half_v, hand.palm_half_v), hand.palm_t))


def _box_corners(opening: float, hand: HandBoxes) -> np.ndarray:
    """(24, 3) pad-frame corners, box by box, each in the order u, then v, then t."""
    return np.array([(u, v, t) for box in _boxes(opening, hand) for u in box[0] for v in box[1] for t in box[2]])


def _lowest_height(center: np.ndarray, approach: np.ndarray, closing: np.ndarray, opening: float,
                   hand: HandBoxes) -> float:
    """The lowest world z of the hand's boxes at the grasp pose: `_hand_corners(...)[:, 2].min()` without
    building the corners (the planner asks it of every candidate)."""
    axes_z = (float(closing[2]), float(closing[0] * approach[1] - closing[1] * approach[0]), float(approach[2]))
    return float(center[2]) + min(sum(min(lo * z, hi * z) for (lo, hi), z in zip(box, axes_z))
                                  for box in _boxes(opening, hand))


def _collides(f: _Frame, u0: float, v0: float, t0: float, opening: float, hand: HandBoxes) -> bool:
    """Does the hand, swept back along the approach over the pre-grasp distance, hold any cloud point?"""
    m = COLLISION_MARGIN_M
    for u, v, t in ((f.u, f.v, f.t), (f.ou, f.ov, f.ot)):
        du, dv, dt = np.abs(u - u0), np.abs(v - v0), t - t0
        finger = (du >= opening / 2 - 0.001) & (du <= opening / 2 + hand.finger_thickness + m) \
            & (dv <= hand.finger_half_v + m) & (dt >= hand.finger_t[0] - PREGRASP_M) & (dt <= hand.finger_t[1] + m)
        palm = (du <= hand.palm_half_u + m) & (dv <= hand.palm_half_v + m) \
            & (dt >= hand.palm_t[0] - PREGRASP_M) & (dt <= hand.palm_t[1] + m)
        if finger.any() or palm.any():
            return True
    return False


def _contact_quality(f: _Frame, between: np.ndarray, normals: np.ndarray, approach: np.ndarray,
                     closing: np.ndarray) -> float:
    """How antipodal the two contacts are: the worse of -n_low . closing and n_high . closing, where n_low and
    n_high are the mean outward normals at each end of the span (points within CONTACT_BAND_M of it). Only
    surfaces the fingers can press on count, those roughly parallel to the approach (|n . approach| <
    `MAX_FACING`): a cup's rim or a box's top at the end of the span is not a contact. 1 = both normals along
    the closing line; 0 = no such surface seen at an end. A normal leaning back towards the palm costs
    `EJECT_WEIGHT` x the tangent of that lean (the squeeze pushes the object towards the fingertips)."""
    u, n = f.u[between], normals[between]
    pressable = np.abs(n @ approach) < MAX_FACING
    ends = []
    for side, sign in ((u <= u.min() + CONTACT_BAND_M, -1.0), (u >= u.max() - CONTACT_BAND_M, 1.0)):
        side &= pressable
        if side.sum() < 2:
            return 0.0
        mean = n[side].mean(axis=0)
        mean /= max(float(np.linalg.norm(mean)), 1e-9)
        along = sign * float(mean @ closing)
        back = max(0.0, -float(mean @ approach))  # the normal's lean back towards the palm
        ends.append(along - EJECT_WEIGHT * back / max(along, 0.1))
    return min(ends)


def grasp_score(quality: float, pad_depth_m: float, center: np.ndarray, centroid: np.ndarray,
                tilt_rad: float) -> float:
    """Higher first: antipodal quality, + deeper pads (up to 3 cm), - the horizontal offset from the target's
    middle (torque on lift), - the height above its middle (a grasp high on a tall object lets it swing about
    the closing axis and slip out), - the approach's tilt from vertical."""
    offset = float(np.linalg.norm(center[:2] - centroid[:2]))
    above = max(0.0, float(center[2] - centroid[2]))
    return quality + 2 * min(pad_depth_m, 0.03) - 3 * offset - ABOVE_MIDDLE_WEIGHT * above - 0.15 * tilt_rad


def clear_fallback(target: np.ndarray, others: np.ndarray, hand: HandBoxes = PANDA) -> Grasp:
    """The top-down heuristic's grasp (kind "fallback", opened to the span + `FALLBACK_CLEARANCE_M`), its
    closing axis turned by the fewest `CLOSING_STEP_DEG` steps (up to 90 degrees, either way) at which the
    hand swept down over the pre-grasp distance holds no point of the cloud; the heuristic's own yaw when
    none is clear. The heuristic never looks at the neighbours: with true depth, 13 of its 34 collisions on
    the grasp frames were a finger landing on another object. Each turned axis has its span remeasured, and
    one whose span does not fit the opening is skipped.

    target: (N, 3) world metres (z up); others: (M, 3) the rest of the cloud.
    """
    base = replace(top_down(target, clearance=FALLBACK_CLEARANCE_M), kind="fallback")
    center, approach = np.asarray(base.center), np.asarray(DOWN)
    steps = int(round(90 / CLOSING_STEP_DEG))
    for turn in (0, *[sign * k for k in range(1, steps + 1) for sign in (1, -1)]):
        yaw = base.yaw + np.deg2rad(turn * CLOSING_STEP_DEG)
        closing = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        width = span(target, center[:2], center[2], closing[:2])
        if turn and width > MAX_OPENING_M - 2 * MIN_MARGIN_M:
            continue
        opening = min(width + FALLBACK_CLEARANCE_M, MAX_OPENING_M) if turn else base.opening_m
        binormal = np.cross(closing, approach)
        f = _Frame(target @ approach, target @ closing, target @ binormal,
                   others @ approach, others @ closing, others @ binormal)
        if not _collides(f, center @ closing, center @ binormal, center @ approach, opening, hand):
            return base if not turn else replace(base, yaw=float(yaw % np.pi), opening_m=float(opening),
                                                  width_m=float(width))
    return base


def _outward(normals: np.ndarray, points: np.ndarray, centroid: np.ndarray) -> np.ndarray:
    """Normals flipped to point away from the target's centroid. Orienting towards the camera is ambiguous on
    the silhouette, where the contacts of a well-placed grasp are."""
    flip = np.einsum("ni,ni->n", normals, points - centroid) < 0
    normals = normals.copy()
    normals[flip] *= -1
    return normals


def plan_grasps(target: np.ndarray, others: np.ndarray, viewpoint: np.ndarray, hand: HandBoxes = PANDA,
                max_candidates: int = 5, fallback: bool = False) -> list[Grasp]:
    """Collision-free antipodal grasps on `target`, best first (see the module docstring). `fallback`: append
    `clear_fallback`'s grasp (the top-down heuristic's, turned clear of the cloud) as the last candidate.

    target: (N, 3) float world metres (z up, table at z = 0); others: (M, 3); viewpoint: (3,) camera centre.
    Raises NoProposal with the reason when no candidate passes.
    """
    target = np.asarray(target, dtype=np.float64).reshape(-1, 3)
    others = np.asarray(others, dtype=np.float64).reshape(-1, 3)
    target = target[target[:, 2] > TABLE_POINTS_BELOW_M]
    if len(target) < MIN_POINTS:
        raise NoProposal(f"only {len(target)} depth points of the target above the table (need >= {MIN_POINTS})")
    target = _subsample(target, MAX_TARGET_POINTS)
    # The middle of the points' extent: a single view sees the near side, which pulls a mean towards the camera.
    centroid = (target.min(axis=0) + target.max(axis=0)) / 2
    near = np.linalg.norm(others[:, :2] - centroid[:2], axis=1) < NEIGHBOURHOOD_M
    others = _subsample(others[near & (others[:, 2] > TABLE_POINTS_BELOW_M)], MAX_OTHER_POINTS)
    viewpoint = np.asarray(viewpoint, dtype=np.float64)
    normals = _outward(point_normals(target, viewpoint), target, centroid)
    ray = (centroid - viewpoint) / np.linalg.norm(centroid - viewpoint)
    height = float(target[:, 2].max())
    found: list[tuple[float, Grasp]] = []
    for approach, kind in approach_directions(height):
        tilt = float(np.arccos(np.clip(-approach[2], -1.0, 1.0)))
        for closing in closing_axes(approach):
            if abs(float(closing @ ray)) > MAX_VIEW_COSINE:
                continue
            best = _best_on_axes(target, others, normals, centroid, approach, closing, tilt, kind, hand)
            if best is not None:
                found.append(best)
    found.sort(key=lambda item: -item[0])
    grasps = [grasp for _, grasp in found[:max_candidates]]
    if fallback:
        # The top-down heuristic, last: thin glass often shows too little of its sides for the checks.
        with contextlib.suppress(NoProposal):
            grasps.append(clear_fallback(target, others, hand))
    if not grasps:
        raise NoProposal("no collision-free antipodal grasp fits the hand (all approaches and closing axes tried)")
    return grasps


def _best_on_axes(target, others, normals, centroid, approach, closing, tilt, kind,
                  hand: HandBoxes) -> tuple[float, Grasp] | None:
    binormal = np.cross(closing, approach)
    f = _Frame(target @ approach, target @ closing, target @ binormal,
               others @ approach, others @ closing, others @ binormal)
    v_mid = (f.v.min() + f.v.max()) / 2
    best: tuple[float, Grasp] | None = None
    for offset in SLAB_OFFSETS_M:
        v0 = v_mid + offset
        in_slab = np.abs(f.v - v0) <= hand.finger_half_v
        if not in_slab.any():
            continue
        first = float(f.t[in_slab].min())  # the slab's nearest point along the approach
        for depth in PAD_DEPTHS_M:
            t0 = first + depth
            dt = f.t - t0
            between = in_slab & (dt >= hand.finger_t[0]) & (dt <= hand.finger_t[1])
            if between.sum() < MIN_POINTS_BETWEEN:
                continue
            u_lo, u_hi = float(f.u[between].min()), float(f.u[between].max())
            width = u_hi - u_lo
            if not MIN_WIDTH_M <= width <= MAX_OPENING_M - 2 * MIN_MARGIN_M:
                continue
            opening = min(width + PLANNER_CLEARANCE_M, MAX_OPENING_M)
            u0 = (u_lo + u_hi) / 2
            intruders = (np.abs(f.ou - u0) < opening / 2) & (np.abs(f.ov - v0) <= hand.finger_half_v) \
                & (f.ot - t0 >= hand.finger_t[0]) & (f.ot - t0 <= hand.finger_t[1])
            if intruders.any() or _collides(f, u0, v0, t0, opening, hand):
                continue
            center = u0 * closing + v0 * binormal + t0 * approach
            if _lowest_height(center, approach, closing, opening, hand) < TABLE_CLEARANCE_M:
                continue
            quality = _contact_quality(f, between, normals, approach, closing)
            if quality < MIN_QUALITY:
                continue
            score = grasp_score(quality, depth, center, centroid, tilt)
            if best is None or score > best[0]:
                yaw = float(np.arctan2(closing[1], closing[0]) % np.pi)
                grasp = Grasp(tuple(float(c) for c in center), yaw, float(opening), float(width), False,
                              approach=tuple(float(a) for a in approach), closing=tuple(float(c) for c in closing),
                              score=float(score), kind=kind)
                best = (score, grasp)
    return best
