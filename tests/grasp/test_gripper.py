from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from aispo.grasp.gripper import FINGER_JOINTS, PandaHand, hand_urdf
from aispo.grasp.trial import PhysicsParams


@pytest.mark.parametrize("contact", [None, (3.0e5, 3.0e3)])
def test_finger_contacts_take_the_trial_stiffness(tmp_path, contact):
    """The fingers' contact stiffness and damping are the trial's physics parameters when given, the URDF's
    (pybullet_data's soft 30,000 / 1,000) when not."""
    client = p.connect(p.DIRECT)
    try:
        hand = PandaHand(client, hand_urdf(tmp_path), np.array([0.0, 0.0, 0.3]), np.array([0.0, 0.0, -1.0]),
                         np.array([1.0, 0.0, 0.0]), 0.06, contact=contact)
        for joint in FINGER_JOINTS:
            info = p.getDynamicsInfo(hand.body, joint, physicsClientId=client)  # [8] damping, [9] stiffness
            assert (info[9], info[8]) == pytest.approx(contact or (3.0e4, 1.0e3))
    finally:
        p.disconnect(client)


def test_trial_physics_default_to_stiff_fingers():
    physics = PhysicsParams()
    assert physics.finger_contact_stiffness_n_m == 3.0e5 and physics.finger_contact_damping == 3.0e3
