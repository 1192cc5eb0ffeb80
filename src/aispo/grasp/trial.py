"""Execute a grasp in a fresh pybullet world and apply the strict success test.

Sequence (240 Hz, gravity 9.81): table + all objects of the frame at their saved poses, settle 0.25 s; the
hand appears with its pad centre 10 cm before the proposed grasp along its approach direction, fingers open
to the proposed opening; moves in at 15 cm/s; closes both fingers at `finger_force_n` (30 N) for 0.9 s; lifts 15 cm
straight up at 15 cm/s; holds 1 s.

Approach-contact policy (fixed; recorded per trial): the approach is a guarded move. When the total normal
force between the hand and anything exceeds 20 N, the hand stops where it is and

  * "stop-and-close" (default): closes there, as a robot's guarded move would, and the trial goes on;
  * "abort": the attempt ends as a failure, reason "aborted_on_contact".

Retries: a planner may give several candidates, best first; up to `attempts` of them are tried in one trial,
in the same world (whatever the earlier attempts moved stays moved). The next candidate is tried only when a
robot would notice the failure from its own sensors: an approach blocked more than `blocked_m` (1 cm) short
of the goal (given up at once while candidates are left; the last candidate follows the approach policy), an
aborted approach, or fingers that closed on nothing (the gap at most `min_gap_m`) after closing or after the
hold. A wrong object lifted or a target held by one finger ends the trial.

Success (all required, on the final state): the target's centre of mass rises >= 10 cm above its settled
height after the hold; both fingers touch the target at the end; finger gap > 2 mm; no other object rose more
than 2 cm. Failure reasons: no_proposal, target_unstable (moved > 1 cm while settling, before the hand came; the
benchmark skips such targets up front with `settle_shifts`), aborted_on_contact, missed (fingers closed on
nothing of the target), one_finger_contact, dropped (rose < 10 cm), other_object_lifted. Each attempt also
records what a failure analysis needs (`aispo.grasp.analysis`): what the hand touched on the way in, the
target's tilt after closing and after the hold.

Each trial resets the simulation, so a record depends only on its inputs (bitwise, on one machine).
"""

from __future__ import annotations

import os
import zlib
from dataclasses import asdict, dataclass, field

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from .gripper import PandaHand
from .options import APPROACH_POLICIES  # noqa: F401 - part of this module's interface
from .planner import PREGRASP_M
from .proposer import Grasp
from .scene import ObjectAsset, add_table, load_objects


@dataclass(frozen=True)
class PhysicsParams:
    timestep_s: float = 1 / 240
    settle_s: float = 0.25
    pregrasp_m: float = PREGRASP_M  # the planner sweeps its collision check over the same distance
    descend_m_s: float = 0.15
    contact_stop_n: float = 20.0
    approach_policy: str = "stop-and-close"
    # The Franka Hand squeezes with up to 70 N (continuous); in simulation 70 N pushes the fingers through the
    # 2 mm walls of the glassware's convex parts (measured: a cup held at 30 N slips out at 70 N), so 30 N.
    finger_force_n: float = 30.0
    # pybullet_data's Panda fingers are soft contacts (30,000 N/m, damping 1,000: 1 mm of give at 30 N), and in
    # them a held glass creeps: with true depth, 35 of the 46 GT failures on transparent targets were tumblers,
    # cups and bottles turning steadily in the closed hand during the lift (traced: 7 -> 50 degrees) until they
    # fell out; spinning and rolling friction changed nothing. At 300,000 / 3,000 (0.1 mm at 30 N, nearer the
    # hand's hard fingertips) GT transparent went from 0.943 to 0.978 on the 160 grasp frames, specular stayed
    # 0.952, diffuse 0.972 -> 0.966 (docs/grasp-benchmark.md).
    finger_contact_stiffness_n_m: float = 3.0e5
    finger_contact_damping: float = 3.0e3
    close_s: float = 0.9  # 4 cm of finger travel at 5 cm/s, then settling
    lift_m: float = 0.15
    lift_m_s: float = 0.15
    hold_s: float = 1.0
    success_rise_m: float = 0.10
    other_rise_m: float = 0.02
    min_gap_m: float = 0.002
    unstable_m: float = 0.01
    noise_xy_m: float = 0.002  # execution noise per trial seed (paired across methods)
    noise_yaw_deg: float = 2.0
    attempts: int = 3  # candidates tried per trial (the 6dof planner gives several; top-down proposers one)
    blocked_m: float = 0.01  # an approach stopped this far short is given up while candidates are left

    def __post_init__(self) -> None:
        if self.approach_policy not in APPROACH_POLICIES:
            raise ValueError(f"approach_policy must be one of {APPROACH_POLICIES}, got {self.approach_policy!r}")
        if self.attempts < 1:
            raise ValueError(f"attempts must be >= 1, got {self.attempts}")


@dataclass(frozen=True)
class TrialSpec:
    """Everything one trial needs; picklable so it can go to a worker process."""

    key: dict  # method, frame, object_id, material, category, friction, trial, seed, proposer
    grasps: tuple[Grasp, ...]  # candidates, best first; empty when the proposer found none
    no_proposal: str | None
    target: int
    assets: tuple[ObjectAsset, ...]
    hand_urdf: str
    physics: PhysicsParams = field(default_factory=PhysicsParams)


def trial_seed(seed: int, frame: str, object_id: int, trial: int) -> int:
    """Seed of one trial: the same for every method and friction, so outcomes pair."""
    return zlib.crc32(f"{seed}|{frame}|{object_id}|{trial}".encode())


def _perpendicular_basis(approach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors spanning the plane perpendicular to `approach`: world x and y for a top-down hand."""
    first = np.cross(approach, (0.0, 1.0, 0.0))
    if np.linalg.norm(first) < 1e-6:
        first = np.cross(approach, (1.0, 0.0, 0.0))
    first /= np.linalg.norm(first)
    return first, np.cross(first, approach)


def executed_pose(grasp: Grasp, seed: int, physics: PhysicsParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The proposal plus the trial's execution noise: (pad centre, approach, closing), each (3,).

    The noise shifts the centre in the plane perpendicular to the approach and turns the closing axis about it.
    """
    rng = np.random.default_rng(seed)
    dx, dy = np.clip(rng.normal(0.0, physics.noise_xy_m, 2), -3 * physics.noise_xy_m, 3 * physics.noise_xy_m)
    dyaw = np.deg2rad(np.clip(rng.normal(0.0, physics.noise_yaw_deg), -3 * physics.noise_yaw_deg,
                              3 * physics.noise_yaw_deg))
    approach, closing = grasp.axes()
    first, second = _perpendicular_basis(approach)
    center = np.asarray(grasp.center, dtype=np.float64) + dx * first + dy * second
    closing = Rotation.from_rotvec(-approach * dyaw).apply(closing)
    return center, approach, closing


_CLIENT: dict[int, int] = {}


def _client() -> int:
    """One DIRECT client per process, keyed by pid so a forked child never reuses its parent's connection."""
    pid = os.getpid()
    if pid not in _CLIENT:
        _CLIENT[pid] = p.connect(p.DIRECT)
    return _CLIENT[pid]


def run_trial(spec: TrialSpec) -> dict:
    """One JSON-ready record: key fields, proposal, attempts (executed pose, forces), outcome, reason."""
    record = dict(spec.key)
    record.update(proposal=spec.grasps[0].to_dict() if spec.grasps else None, candidates=len(spec.grasps),
                  physics=asdict(spec.physics))
    if not spec.grasps:
        return _finish(record, False, f"no_proposal: {spec.no_proposal}")
    world = _World(_client(), spec.assets, float(spec.key["friction"]), spec.physics)
    return world.execute(record, spec)


def settle_shifts(assets: tuple[ObjectAsset, ...], friction: float, physics: PhysicsParams) -> dict[int, float]:
    """How far (metres) each object's centre of mass moves while the scene settles with no hand present.

    Deterministic and independent of any depth method: a target that moves more than `unstable_m` is not at
    rest in simulation as the frame saved it, so no method can be judged on it.
    """
    return _World(_client(), assets, friction, physics).settle()


def _finish(record: dict, success: bool, reason: str | None) -> dict:
    record["success"] = success
    record["outcome"] = "success" if success else ("no_proposal" if reason and reason.startswith("no_proposal")
                                                   else "failure")
    record["reason"] = reason
    return record


class _World:
    """A fresh simulation of one frame's table and objects at one friction."""

    def __init__(self, client: int, assets: tuple[ObjectAsset, ...], friction: float, physics: PhysicsParams):
        self.client, self.physics = client, physics
        p.resetSimulation(physicsClientId=client)
        p.setPhysicsEngineParameter(fixedTimeStep=physics.timestep_s, deterministicOverlappingPairs=1,
                                    physicsClientId=client)
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        add_table(client)
        self.bodies = load_objects(client, list(assets), friction)

    def steps(self, seconds: float) -> int:
        return max(1, round(seconds / self.physics.timestep_s))

    def run(self, seconds: float) -> None:
        for _ in range(self.steps(seconds)):
            p.stepSimulation(physicsClientId=self.client)

    def positions(self) -> dict[int, np.ndarray]:
        return {i: np.array(p.getBasePositionAndOrientation(b, physicsClientId=self.client)[0])
                for i, b in self.bodies.items()}

    def settle(self) -> dict[int, float]:
        start = self.positions()
        self.run(self.physics.settle_s)
        return {i: float(np.linalg.norm(x - start[i])) for i, x in self.positions().items()}

    def orientations(self) -> dict[int, np.ndarray]:
        return {i: np.array(p.getBasePositionAndOrientation(b, physicsClientId=self.client)[1])
                for i, b in self.bodies.items()}

    def tilt_deg(self, start: np.ndarray) -> float:
        """How far (degrees) the target has turned since it had orientation `start` (xyzw)."""
        now = Rotation.from_quat(self.orientations()[self.target_id])
        return float(np.rad2deg((now * Rotation.from_quat(start).inv()).magnitude()))

    def execute(self, record: dict, spec: TrialSpec) -> dict:
        phys = self.physics
        self.target_id, self.target = spec.target, self.bodies[spec.target]
        record["settle_shift_m"] = self.settle()[spec.target]
        if record["settle_shift_m"] > phys.unstable_m:
            return _finish(record, False, "target_unstable")
        base_heights = {i: x[2] for i, x in self.positions().items()}
        self.settled = self.orientations()[spec.target]
        record["attempts"] = []
        reason = None
        candidates = spec.grasps[:phys.attempts]
        for number, grasp in enumerate(candidates, start=1):
            attempt: dict = {}
            record["attempts"].append(attempt)
            hand, goal = self._hand(attempt, grasp, spec)
            success, reason, retry = self._attempt(attempt, hand, goal, spec, base_heights,
                                                   last=number == len(candidates))
            attempt["reason"] = reason
            if success or not retry:
                break
            hand.remove()  # a robot opens, backs off and tries the next candidate
            self.run(phys.settle_s)
        # The last attempt's fields at the top level: a one-attempt trial's record keeps its old layout.
        record.update({k: v for k, v in record["attempts"][-1].items() if k not in ("reason", "grasp")})
        return _finish(record, reason is None, reason)

    def _hand(self, attempt: dict, grasp: Grasp, spec: TrialSpec) -> tuple[PandaHand, np.ndarray]:
        """The hand at the candidate's pre-grasp pose, and its pad goal (both with the trial's execution noise)."""
        phys = self.physics
        center, approach, closing = executed_pose(grasp, int(spec.key["seed"]), phys)
        attempt["grasp"] = grasp.to_dict()
        attempt["executed"] = {"center": [float(c) for c in center], "approach": [float(a) for a in approach],
                               "closing": [float(c) for c in closing]}
        hand = PandaHand(self.client, spec.hand_urdf, center - phys.pregrasp_m * approach, approach, closing,
                         grasp.opening_m, contact=(phys.finger_contact_stiffness_n_m, phys.finger_contact_damping))
        return hand, center

    def _attempt(self, attempt: dict, hand: PandaHand, goal: np.ndarray, spec: TrialSpec,
                 base_heights: dict[int, float], last: bool = True) -> tuple[bool, str | None, bool]:
        """One candidate from the approach to the end of the hold: (success, reason, worth a retry). With
        candidates left, an approach blocked more than `blocked_m` short of the goal is given up for the next
        (the robot knows where it stopped); the last candidate follows the approach policy."""
        phys = self.physics
        approach_info = self._descend(hand, goal)
        attempt["approach"] = approach_info
        blocked = approach_info["contact"] and approach_info["short_m"] > phys.blocked_m
        if approach_info["contact"] and (phys.approach_policy == "abort" or (blocked and not last)):
            return False, "aborted_on_contact", True
        hand.close(phys.finger_force_n)
        self.run(phys.close_s)
        gap = hand.gap_m()
        left, right = (hand.contact_force_n(self.target, link) for link in (0, 1))
        attempt["after_close"] = {"gap_m": gap, "left_n": left, "right_n": right,
                                  "target_tilt_deg": self.tilt_deg(self.settled)}
        if gap <= phys.min_gap_m or (left == 0 and right == 0):
            return False, "missed", gap <= phys.min_gap_m
        self._lift(hand)
        rise = {i: x[2] - base_heights[i] for i, x in self.positions().items()}
        gap = hand.gap_m()
        left, right = (hand.contact_force_n(self.target, link) for link in (0, 1))
        others = {i: r for i, r in rise.items() if i != spec.target and r > phys.other_rise_m}
        attempt["after_hold"] = {"gap_m": gap, "left_n": left, "right_n": right, "rise_m": rise[spec.target],
                                 "others_lifted": sorted(others),
                                 "target_tilt_deg": self.tilt_deg(self.settled)}
        attempt["forces"] = {"grip_command_n": phys.finger_force_n, "left_n": left, "right_n": right,
                             "approach_max_n": approach_info["max_force_n"]}
        if rise[spec.target] < phys.success_rise_m:
            return False, "dropped", gap <= phys.min_gap_m
        if left == 0 or right == 0 or gap <= phys.min_gap_m:
            return False, "one_finger_contact", False
        if others:
            return False, "other_object_lifted", False
        return True, None, False

    def _descend(self, hand: PandaHand, goal: np.ndarray) -> dict:
        """Guarded approach to the pad goal along the hand's approach direction; stops where it is once the
        contact force exceeds the threshold."""
        phys = self.physics
        step_m = phys.descend_m_s * phys.timestep_s
        count = int(np.ceil(phys.pregrasp_m / step_m))
        peak, touched = 0.0, []
        for i in range(1, count + 1):
            hand.move_pad_to(goal - hand.approach * (phys.pregrasp_m * (1 - i / count)))
            p.stepSimulation(physicsClientId=self.client)
            force = hand.contact_force_n()
            peak = max(peak, force)
            if force > phys.contact_stop_n:
                touched = hand.touching()
                stop = hand.pad_position()
                hand.move_pad_to(stop)
                names = {b: f"object {i}" for i, b in self.bodies.items()}
                names[self.target] = "target"
                return {"contact": True, "max_force_n": peak, "stopped_at_z_m": float(stop[2]),
                        "short_m": float(np.linalg.norm(goal - stop)),
                        "with": [names.get(b, "table") for b in touched]}
        self.run(0.05)  # let the hand come to rest at the goal before closing
        return {"contact": False, "max_force_n": peak, "stopped_at_z_m": float(hand.pad_position()[2]),
                "short_m": 0.0, "with": []}

    def _lift(self, hand: PandaHand) -> None:
        phys = self.physics
        start = hand.pad_position()
        count = self.steps(phys.lift_m / phys.lift_m_s)
        for i in range(1, count + 1):
            hand.move_pad_to(start + (0, 0, phys.lift_m * i / count))
            p.stepSimulation(physicsClientId=self.client)
        self.run(phys.hold_s)
