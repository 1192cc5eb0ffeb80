"""A free-floating Franka Panda hand in pybullet: the hand and fingers of pybullet_data's panda.urdf.

The hand is moved by a fixed constraint to the world with a bounded force (no arm kinematics: the benchmark
judges depth, not reachability). Its base inertial origin is at the link origin so the constraint pivots
where the URDF frame is. pybullet ignores <mimic>, so each finger has its own position motor with the same
force limit; they close towards each other until each is blocked (the object centres itself between them).
Frame: hand z is the approach direction, hand y the closing axis; the point between the finger pads is
PAD_OFFSET_M along z (panda_grasptarget), the fingertips ~7 mm further.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as p
import pybullet_data
from scipy.spatial.transform import Rotation

from .. import atomic

PAD_OFFSET_M = 0.105
MAX_OPENING_M = 0.08  # 2 x 0.04 finger travel
FINGER_JOINTS = (0, 1)
FINGER_FRICTION = 1.0
HAND_MAX_FORCE_N = 200.0
FINGER_SPEED_M_S = 0.05  # per finger: the hand's 0.1 m/s opening-width speed (frankx Gripper.max_speed)

# The fingers' <contact> block is pybullet_data's (soft: 30,000 N/m, damping 1,000). The grasp trial replaces
# its stiffness and damping with `trial.PhysicsParams`' (`PandaHand(contact=...)`), so the value a trial ran
# with is in its record; the URDF keeps pybullet_data's for a hand loaded on its own.
_URDF = """<?xml version="1.0"?>
<robot name="panda_hand">
  <link name="panda_hand">
    <inertial><origin rpy="0 0 0" xyz="0 0 0"/><mass value="0.81"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><geometry><mesh filename="{meshes}/collision/hand.obj"/></geometry></collision>
  </link>
  <link name="panda_leftfinger">
    <contact><friction_anchor/><stiffness value="30000.0"/><damping value="1000.0"/>
      <spinning_friction value="0.1"/><lateral_friction value="1.0"/></contact>
    <inertial><origin rpy="0 0 0" xyz="0 0.01 0.02"/><mass value="0.1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><geometry><mesh filename="{meshes}/collision/finger.obj"/></geometry></collision>
  </link>
  <link name="panda_rightfinger">
    <contact><friction_anchor/><stiffness value="30000.0"/><damping value="1000.0"/>
      <spinning_friction value="0.1"/><lateral_friction value="1.0"/></contact>
    <inertial><origin rpy="0 0 0" xyz="0 -0.01 0.02"/><mass value="0.1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><origin rpy="0 0 3.14159265359" xyz="0 0 0"/>
      <geometry><mesh filename="{meshes}/collision/finger.obj"/></geometry></collision>
  </link>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/><child link="panda_leftfinger"/>
    <origin rpy="0 0 0" xyz="0 0 0.0584"/><axis xyz="0 1 0"/>
    <limit effort="40" lower="0.0" upper="0.04" velocity="0.2"/>
  </joint>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/><child link="panda_rightfinger"/>
    <origin rpy="0 0 0" xyz="0 0 0.0584"/><axis xyz="0 -1 0"/>
    <limit effort="40" lower="0.0" upper="0.04" velocity="0.2"/>
  </joint>
</robot>
"""


def hand_urdf(cache_dir: Path) -> Path:
    """Write the hand URDF (absolute mesh paths into pybullet_data) once; return its path."""
    meshes = Path(pybullet_data.getDataPath()) / "franka_panda" / "meshes"
    text = _URDF.format(meshes=meshes)
    path = Path(cache_dir) / "panda_hand.urdf"
    if not path.is_file() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic.write_text(path, text)
    return path


def hand_orientation(approach: np.ndarray, closing: np.ndarray) -> tuple[float, float, float, float]:
    """xyzw quaternion of a hand whose z axis is `approach` and whose y axis (the closing axis) is `closing`."""
    approach = np.asarray(approach, dtype=np.float64)
    closing = np.asarray(closing, dtype=np.float64)
    matrix = np.stack([np.cross(closing, approach), closing, approach], axis=1)
    return tuple(float(q) for q in Rotation.from_matrix(matrix).as_quat())


class PandaHand:
    """The hand in one pybullet client, placed so that its pad centre is at `pad_position`, approaching along
    `approach` (unit (3,), hand z) and closing along `closing` (unit (3,), hand y)."""

    def __init__(self, client: int, urdf: Path, pad_position: np.ndarray, approach: np.ndarray,
                 closing: np.ndarray, opening_m: float, contact: tuple[float, float] | None = None):
        self.client = client
        self.approach = np.asarray(approach, dtype=np.float64)
        self.orientation = hand_orientation(self.approach, closing)
        origin = self._origin(pad_position)
        self.body = p.loadURDF(str(urdf), origin, self.orientation, physicsClientId=client)
        for joint in FINGER_JOINTS:
            p.resetJointState(self.body, joint, opening_m / 2, physicsClientId=client)
            p.changeDynamics(self.body, joint, lateralFriction=FINGER_FRICTION, physicsClientId=client)
            if contact is not None:  # (stiffness N/m, damping) of the finger contacts, instead of the URDF's
                p.changeDynamics(self.body, joint, contactStiffness=contact[0], contactDamping=contact[1],
                                 physicsClientId=client)
            p.setJointMotorControl2(self.body, joint, p.POSITION_CONTROL, targetPosition=opening_m / 2,
                                    force=40.0, maxVelocity=FINGER_SPEED_M_S, physicsClientId=client)
        self.constraint = p.createConstraint(self.body, -1, -1, -1, p.JOINT_FIXED, (0, 0, 0), (0, 0, 0), origin,
                                             childFrameOrientation=self.orientation, physicsClientId=client)
        p.changeConstraint(self.constraint, maxForce=HAND_MAX_FORCE_N, physicsClientId=client)

    def _origin(self, pad_position: np.ndarray) -> tuple[float, float, float]:
        # The hand origin is PAD_OFFSET_M behind the pad centre along the approach direction.
        origin = np.asarray(pad_position, dtype=np.float64) - PAD_OFFSET_M * self.approach
        return (float(origin[0]), float(origin[1]), float(origin[2]))

    def move_pad_to(self, pad_position: np.ndarray) -> None:
        p.changeConstraint(self.constraint, self._origin(pad_position), self.orientation,
                           maxForce=HAND_MAX_FORCE_N, physicsClientId=self.client)

    def remove(self) -> None:
        """Take the hand out of the world (before the next attempt)."""
        p.removeConstraint(self.constraint, physicsClientId=self.client)
        p.removeBody(self.body, physicsClientId=self.client)

    def pad_position(self) -> np.ndarray:
        origin, _ = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return np.asarray(origin) + PAD_OFFSET_M * self.approach

    def close(self, force_n: float) -> None:
        for joint in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, joint, p.POSITION_CONTROL, targetPosition=0.0, force=force_n,
                                    maxVelocity=FINGER_SPEED_M_S, physicsClientId=self.client)

    def gap_m(self) -> float:
        """Distance between the finger pads (sum of the two joint positions)."""
        return float(sum(p.getJointState(self.body, j, physicsClientId=self.client)[0] for j in FINGER_JOINTS))

    def contact_force_n(self, other: int | None = None, link: int | None = None) -> float:
        """Total normal force between the hand (or one of its links) and `other` (or anything)."""
        kwargs = {"bodyA": self.body, "physicsClientId": self.client}
        if other is not None:
            kwargs["bodyB"] = other
        if link is not None:
            kwargs["linkIndexA"] = link
        return float(sum(c[9] for c in p.getContactPoints(**kwargs)))

    def touching(self) -> list[int]:
        """Bodies the hand is in contact with now."""
        return sorted({c[2] for c in p.getContactPoints(bodyA=self.body, physicsClientId=self.client)})
