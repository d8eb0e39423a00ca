"""The kinematic steps of preshape adaptation (method.md A5) on a World holding one object.

* :func:`hand_reference` - the hand reference point of a preshape in the palm frame;
* :func:`approach` - move the hand along its approach direction until it touches (2b step 2),
  by conservative advancement: the smallest robot-object (and robot-table) distance d is a safe
  translation, so the hand moves by ``max(d - APPROACH_SLACK, APPROACH_STEP)`` and the arm follows
  by IK, until d <= 2 mm, the table is touched, or the travel runs out;
* :func:`adapt_fingers` - per-finger IK onto the object's mesh surface (2b step 3): the target is
  the closest point of the *mesh* (trimesh, not the collision hull) pushed out by the tip radius;
  an answer that makes any link penetrate the object or the table by more than 2 mm is backed off
  along the joint path (bisection), leaving the tip near the surface;
* :func:`honest_contacts` - contacts checked against the mesh itself: a fingertip sphere touches
  when its signed gap to the mesh is within 2 mm; other finger and palm links touch when the
  collision query says so *and* the contact point lies within 2 mm of the mesh surface;
* :func:`relocate` - the 2c step: a new hand pose moved (rigidly, least squares) so the active
  fingertips get closer to their closest surface points.
"""

from __future__ import annotations

import numpy as np
import trimesh

from pregrasp_cli import constants
from pregrasp_cli.geometry import invert, project_to_surface, transform_points
from pregrasp_cli.model import Contact, FingerSpec, JointState

#: Tips whose advance along the approach axis is within this of the most advanced tip are "active".
ACTIVE_BAND = 0.015  # m
APPROACH_SLACK = 0.001  # m kept in hand by each conservative-advancement step
APPROACH_MAX_STEPS = 14
APPROACH_EXTRA = 0.03  # m of travel allowed beyond the start offset
FINGER_REACH = 0.05  # m: a tip farther than this from the surface is left alone
TARGET_GAP = 0.0005  # m between the tip sphere and the surface at the IK target
FINGER_ROUNDS = 3
FINGER_IK_ITERATIONS = 15
BACKOFF_STEPS = 5
IK_TRIES = 2


def finger_links(world, finger: FingerSpec) -> list[str]:
    """Names of the links a finger's joints move (child links of its joints) plus its tip link."""
    names = [world.link_name(world.robot, world.joint_index[j]) for j in finger.joints]
    return list(dict.fromkeys([*names, finger.tip_link]))


def hand_reference(world, preshape_joints: JointState) -> tuple[np.ndarray, list[str]]:
    """(3,) hand reference point in the palm frame for a preshape, and its active fingers.

    With the hand in the preshape, the *active* fingers are those whose tip centre advances along
    the hand's approach axis to within :data:`ACTIVE_BAND` of the most advanced tip; the
    reference point is the centroid of their tip centres. The starting pose of A3 puts this point
    at the retargeted surface point plus the free-space offset.
    """
    hand = world.hand
    saved = world.get_joints(world.hand_joint_names)
    world.set_joints(preshape_joints)
    T_palm_world = invert(world.link_pose(hand.palm_link))
    tips = np.array([transform_points(T_palm_world, world.link_pose(f.tip_link)[None, :3, 3])[0] for f in hand.fingers])
    world.set_joints(saved, couple=False)
    advance = tips @ np.asarray(hand.approach_axis, dtype=float)
    active = advance >= advance.max() - ACTIVE_BAND
    return tips[active].mean(axis=0), [f.name for f, a in zip(hand.fingers, active) if a]


def min_distance(world, body: int, radius: float) -> float:
    """Smallest signed distance between any robot link and ``body`` (``radius`` if none closer)."""
    return min(world.link_distances(world.robot, body, radius).values(), default=radius)


def place_hand(world, T_world_palm: np.ndarray, seed: JointState, rng_seed: int):
    """Arm IK for the palm link (hand joints as set); the robot is left at the answer on success."""
    return world.arm_ik(world.hand.palm_link, T_world_palm, seed=seed, max_tries=IK_TRIES, rng=rng_seed, apply=True,
                        fail_fast=True)


def approach(world, body: int, T_start: np.ndarray, arm_start: JointState, direction, max_travel: float,
             rng_seed: int) -> tuple[np.ndarray, float, str]:
    """Move the palm from ``T_start`` along ``direction`` (3,) until the robot touches ``body`` or the table.

    The robot must be at ``arm_start`` (reaching ``T_start``). Returns the reached palm pose,
    the distance travelled and how it stopped: ``object``, ``table``, ``travel`` (nothing touched
    within ``max_travel``) or ``ik`` (the arm could not follow). The robot is left at the last
    verified configuration.
    """
    direction = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    travelled, T = 0.0, T_start.copy()
    arm = arm_start
    radius = max_travel + 0.02
    for _ in range(APPROACH_MAX_STEPS):
        d_obj = min_distance(world, body, radius)
        d_tab = min_distance(world, world.table, radius)
        if d_obj <= constants.CONTACT_DISTANCE:
            return T, travelled, "object"
        if d_tab <= constants.CONTACT_DISTANCE:
            return T, travelled, "table"
        if travelled >= max_travel - 1e-9:
            return T, travelled, "travel"
        step = min(max(min(d_obj, d_tab) - APPROACH_SLACK, constants.APPROACH_STEP), max_travel - travelled)
        T_next = T.copy()
        T_next[:3, 3] = T_start[:3, 3] + direction * (travelled + step)
        res = place_hand(world, T_next, arm, rng_seed)
        if not res.success:
            world.set_joints(arm, couple=False)
            return T, travelled, "ik"
        if min_distance(world, body, radius) < -constants.MAX_PENETRATION or \
                min_distance(world, world.table, radius) < -constants.MAX_PENETRATION:
            world.set_joints(arm, couple=False)  # the IK error pushed a link in: stay at the last pose
            return T, travelled, "object"
        arm, T, travelled = res.joints, T_next, travelled + step
    return T, travelled, "steps"


def _mesh_gap(mesh: trimesh.Trimesh, T_object_world: np.ndarray, centre_world, radius: float):
    """Closest mesh point (object frame), its normal and the signed gap of a sphere at ``centre_world``."""
    c = transform_points(T_object_world, np.asarray(centre_world, dtype=float)[None])[0]
    q, n, dist = project_to_surface(mesh, c)
    inside = float(np.dot(c - q, n)) < 0.0
    return q, n, (-dist if inside else dist) - radius


def _penetrating_links(world, body: int, links: set[str]) -> list[str]:
    """Links among ``links`` penetrating ``body``, the table or another robot link by more than MAX_PENETRATION."""
    hits = world.robot_collisions()
    return sorted({a if a in links else b for a, b, _ in hits if a in links or b in links})


def adapt_fingers(world, body: int, mesh: trimesh.Trimesh, T_world_object: np.ndarray) -> dict[str, str]:
    """Per-finger IK onto the mesh surface, finger by finger in the hand spec's order.

    Up to :data:`FINGER_ROUNDS` IK rounds per finger; a round that stops short aims the next one
    deeper by the missing distance (never more than 1.5 mm into the surface). Returns finger
    name -> outcome: ``touching`` (within 2 mm), ``short`` (moved, not touching), ``backed_off``
    (the IK answer penetrated and was backed off), ``too_far`` (farther than FINGER_REACH).
    The robot is left in the adapted configuration.
    """
    hand = world.hand
    T_ow = invert(T_world_object)
    R_wo = T_world_object[:3, :3]
    r = hand.tip_radius
    outcome: dict[str, str] = {}
    for finger in hand.fingers:
        links = set(finger_links(world, finger))
        state = "too_far"
        aim = TARGET_GAP
        for _ in range(FINGER_ROUNDS):
            tip = world.link_pose(finger.tip_link)[:3, 3]
            q, n, gap = _mesh_gap(mesh, T_ow, tip, r)
            if abs(gap) <= constants.CONTACT_DISTANCE and not _penetrating_links(world, body, links):
                state = "touching"
                break
            if gap > FINGER_REACH:
                break
            if state != "too_far":  # the last answer stopped short: aim deeper by what was missing
                aim = max(aim - (gap - TARGET_GAP), -constants.MAX_PENETRATION * 0.75)
            target = T_world_object[:3, 3] + R_wo @ (q + n * (r + aim))
            before = np.array(world.get_joints(world.hand_joint_names).positions)
            world.finger_ik(finger, target, iterations=FINGER_IK_ITERATIONS, apply=True)
            state = "short"
            if _penetrating_links(world, body, links):
                after = np.array(world.get_joints(world.hand_joint_names).positions)
                lo, hi = 0.0, 1.0
                for _ in range(BACKOFF_STEPS):
                    mid = (lo + hi) / 2
                    world.set_joints(dict(zip(world.hand_joint_names, before + mid * (after - before))), couple=False)
                    if _penetrating_links(world, body, links):
                        hi = mid
                    else:
                        lo = mid
                world.set_joints(dict(zip(world.hand_joint_names, before + lo * (after - before))), couple=False)
                state = "backed_off"
                break
        if state == "short":
            tip = world.link_pose(finger.tip_link)[:3, 3]
            state = "touching" if abs(_mesh_gap(mesh, T_ow, tip, r)[2]) <= constants.CONTACT_DISTANCE else "short"
        outcome[finger.name] = state
    return outcome


def honest_contacts(world, body: int, mesh: trimesh.Trimesh, T_world_object: np.ndarray
                    ) -> tuple[list[Contact], dict[str, bool]]:
    """Contacts of the hand with the object, each checked against the mesh (see module docstring).

    Returns the contacts (sorted by link name) and finger name -> touches (b_i).
    """
    hand = world.hand
    T_ow = invert(T_world_object)
    R_wo = T_world_object[:3, :3]
    tol = constants.CONTACT_DISTANCE
    contacts: dict[str, Contact] = {}
    flags: dict[str, bool] = {}
    tips = {f.tip_link for f in hand.fingers}
    for finger in hand.fingers:
        tip = world.link_pose(finger.tip_link)[:3, 3]
        q, n, gap = _mesh_gap(mesh, T_ow, tip, hand.tip_radius)
        if abs(gap) <= tol:
            contacts[finger.tip_link] = Contact(finger.tip_link, tuple(T_world_object[:3, 3] + R_wo @ q),
                                                tuple(R_wo @ n), float(gap))
    other = [n for f in hand.fingers for n in finger_links(world, f) if n not in tips] + [hand.palm_link]
    for name, c in sorted(world.link_contacts(other, body, tol).items()):
        p = transform_points(T_ow, np.asarray(c.position)[None])[0]
        q, n, dist = project_to_surface(mesh, p)
        if dist <= tol:
            contacts[name] = Contact(name, tuple(T_world_object[:3, 3] + R_wo @ q), tuple(R_wo @ n), float(c.distance))
    for finger in hand.fingers:
        flags[finger.name] = any(n in contacts for n in finger_links(world, finger))
    return [contacts[k] for k in sorted(contacts)], flags


def relocate(world, mesh: trimesh.Trimesh, T_world_object: np.ndarray, T_world_palm: np.ndarray,
             active: list[str], back_off: float) -> np.ndarray:
    """2c: a new palm pose moving the active fingertips towards their closest surface points.

    The fingers must be in the preshape. Each active tip's target is its closest mesh point pushed
    out by the tip radius; the rigid motion of the tips onto the targets is fitted by least squares
    (Kabsch; translation only for fewer than three tips, rotation capped at 0.3 rad), applied to the
    palm, and the result is backed off by ``back_off`` against the new approach direction so that
    the approach can start again.
    """
    hand = world.hand
    T_ow = invert(T_world_object)
    by_name = {f.name: f for f in hand.fingers}
    src, dst = [], []
    for name in active:
        tip = world.link_pose(by_name[name].tip_link)[:3, 3]
        q, n, _ = _mesh_gap(mesh, T_ow, tip, hand.tip_radius)
        src.append(tip)
        dst.append(T_world_object[:3, 3] + T_world_object[:3, :3] @ (q + n * (hand.tip_radius + TARGET_GAP)))
    src, dst = np.array(src), np.array(dst)
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    R = np.eye(3)
    if len(src) >= 3:
        U, _, Vt = np.linalg.svd((src - cs).T @ (dst - cd))
        D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
        R = Vt.T @ D @ U.T
        angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))
        if angle > 0.3:
            from scipy.spatial.transform import Rotation

            rv = Rotation.from_matrix(R).as_rotvec()
            R = Rotation.from_rotvec(rv * (0.3 / angle)).as_matrix()
    T_move = np.eye(4)
    T_move[:3, :3] = R
    T_move[:3, 3] = cd - R @ cs
    T_new = T_move @ T_world_palm
    d = T_new[:3, :3] @ np.asarray(hand.approach_axis, dtype=float)
    T_new[:3, 3] -= back_off * d / np.linalg.norm(d)
    return T_new
