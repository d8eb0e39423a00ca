"""Collision checks against stale contact manifolds (sim/collision.fresh_depth)."""

from __future__ import annotations

import numpy as np

from pregrasp_cli import assets, constants, hands
from pregrasp_cli.sim import World


#: A slide's last configuration (fingers curled, the little finger touching the palm 0.1 mm) and the
#: grasp after it (fingers straight), from Table 2's cd 04 (rounded to 0.1 mrad).
STALE_START = {
    "lbr_iiwa_joint_1": -0.3251, "lbr_iiwa_joint_2": 1.3738, "lbr_iiwa_joint_3": 0.0016,
    "lbr_iiwa_joint_4": -1.9114, "lbr_iiwa_joint_5": 0.0111, "lbr_iiwa_joint_6": -0.1436,
    "lbr_iiwa_joint_7": -0.6784, "rh_WRJ2": 0.0, "rh_WRJ1": 0.0, "rh_FFJ4": 0.0, "rh_FFJ3": 0.45,
    "rh_FFJ2": 0.4, "rh_FFJ1": 0.4, "rh_MFJ4": 0.0, "rh_MFJ3": 0.45, "rh_MFJ2": 0.4, "rh_MFJ1": 0.4,
    "rh_RFJ4": 0.0, "rh_RFJ3": 1.3, "rh_RFJ2": 1.3, "rh_RFJ1": 1.3, "rh_LFJ5": 0.0, "rh_LFJ4": -0.2,
    "rh_LFJ3": 1.3, "rh_LFJ2": 1.3, "rh_LFJ1": 1.3, "rh_THJ5": 0.0, "rh_THJ4": 0.25, "rh_THJ3": 0.0,
    "rh_THJ2": 0.0, "rh_THJ1": 0.1,
}
STALE_GOAL = {
    "lbr_iiwa_joint_1": -0.883, "lbr_iiwa_joint_2": 1.564, "lbr_iiwa_joint_3": 0.0321,
    "lbr_iiwa_joint_4": -1.9209, "lbr_iiwa_joint_5": 0.0952, "lbr_iiwa_joint_6": -0.3448,
    "lbr_iiwa_joint_7": 1.7328, "rh_WRJ2": 0.0, "rh_WRJ1": 0.0, "rh_FFJ4": 0.0, "rh_FFJ3": 0.0187,
    "rh_FFJ2": 0.0125, "rh_FFJ1": 0.0125, "rh_MFJ4": 0.0, "rh_MFJ3": 0.0187, "rh_MFJ2": 0.0125,
    "rh_MFJ1": 0.0125, "rh_RFJ4": 0.0, "rh_RFJ3": 0.0187, "rh_RFJ2": 0.0125, "rh_RFJ1": 0.0125,
    "rh_LFJ5": 0.0, "rh_LFJ4": 0.0, "rh_LFJ3": 0.0187, "rh_LFJ2": 0.0125, "rh_LFJ1": 0.0125,
    "rh_THJ5": 0.3293, "rh_THJ4": 0.6751, "rh_THJ3": -0.1162, "rh_THJ2": 0.6864, "rh_THJ1": 1.139,
}


def test_a_stale_contact_point_is_no_collision():
    """performCollisionDetection reports the old palm - little finger contact refreshed to the new poses
    (13 mm deep) after the jump; the links lie apart, and the checks say so."""
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    hand = hands.load_hand("five-finger")
    with World(scene, hand, robot_urdf=hands.robot_urdf(hand)) as w:
        w.set_joints(STALE_START, couple=False)
        assert w.robot_collisions() == []
        w.set_joints(STALE_GOAL, couple=False)
        w._p.performCollisionDetection()
        stale = min(r[8] for r in w._p.getContactPoints(bodyA=w.robot, bodyB=w.robot))
        assert stale < -0.01  # what the manifold says (the reason for the check)
        assert w.robot_collisions() == []
        names = list(STALE_GOAL)
        assert not w.collision_fn(names)(np.array([STALE_GOAL[n] for n in names]))
