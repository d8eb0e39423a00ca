"""The two halves of one slide trial: a verified arm path, then a push in pybullet dynamics.

:func:`plan_path` (kinematic, method.md A8 steps 2-3): the hand moves rigidly from the adapted
contact pose to a target; the motion is cut into steps of at most ``step_length`` / ``step_angle``
(Part C item 8: 1 cm, 5 deg), each step's palm pose gets a verified arm IK (FK within 5 mm / 3 deg,
limits, no arm-table collision), the object is carried along kinematically to check that a
finger still touches it, and the path is rejected if any joint moves more than
``max_joint_step`` (0.1 rad) between steps or finger contact is lost.

:func:`push` (dynamics, Part C item 7 validation mode): on a fresh physics state, the object
rests at its pose and a free copy of the hand (:class:`~pregrasp_cli.sim.free_hand.FreeHand`) is
moved along the palm poses of the verified path by a force-limited constraint at 240 Hz with 50
solver iterations; the object moves only through contact forces (nothing attaches it, nothing
teleports it). The hand presses with a controlled normal force: the constraint's target lies
:data:`PRESS_DEPTH` into the object along the mean contact normal and its force limit is
``F_n = max(MIN_PRESS, PRESS_MARGIN * mu_t m g / (mu_h - mu_t))`` (from the drag condition
``mu_h F_n > mu_t (F_n + m g)``; with ``mu_h <= mu_t`` no force drags the object and
:data:`MIN_PRESS` is used, so the object stays behind). Hand gravity is compensated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.geometry import invert, matrix_to_pose, rotation_angle
from pregrasp_cli.model import JointState, ManipulationConstraints

SPEED = 0.15  # m/s of the hand along the path
TURN_RATE = 0.8  # rad/s
SETTLE = 0.2  # s of pressing before and after the motion
PRESS_DEPTH = 0.02  # m: constraint target offset into the object
MIN_PRESS = 3.0  # N
MAX_PRESS = 40.0  # N
PRESS_MARGIN = 2.0
CONTACT_EVERY = 4  # ticks between contact samples
IK_TRIES = 3


@dataclass
class ArmPath:
    """A verified (or rejected) hand path: per step the palm pose, arm joints and the carried object."""

    success: bool
    reason: str
    palm: list[np.ndarray] = field(default_factory=list)  # (4, 4) each
    arm: list[JointState] = field(default_factory=list)
    objects: list[np.ndarray] = field(default_factory=list)  # (4, 4) planned object poses
    max_joint_step: float = 0.0


def yaw_about(point, yaw: float, shift) -> np.ndarray:
    """(4, 4) world motion: turn by ``yaw`` about the vertical through ``point`` (3,), then shift (3,)."""
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    p = np.asarray(point, float)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p - R @ p + np.asarray(shift, float)
    return T


def plan_path(world, body: int, T_world_object: np.ndarray, arm_start: JointState, finger_links: list[str],
              pivot, shift, yaw: float, constraints: ManipulationConstraints, rng_seed: int = 0) -> ArmPath:
    """Verify the arm path carrying the hand (and, kinematically, the object) by ``yaw_about(pivot, yaw, shift)``.

    The robot must be at the adapted contact configuration (arm ``arm_start``, hand as adapted).
    The robot and object are put back afterwards.
    """
    palm = world.hand.palm_link
    T_palm0 = world.link_pose(palm)
    dist = float(np.linalg.norm(np.asarray(shift, float)))
    n = max(1, math.ceil(dist / constraints.step_length - 1e-9), math.ceil(abs(yaw) / constraints.step_angle - 1e-9))
    out = ArmPath(False, "", [T_palm0], [arm_start], [T_world_object.copy()])
    prev = np.array(arm_start.positions)
    saved = world.get_joints(world.arm_joint_names)
    try:
        for k in range(1, n + 1):
            s = k / n
            M = yaw_about(pivot, s * yaw, s * np.asarray(shift, float))
            T = M @ T_palm0
            res = world.arm_ik(palm, T, seed=out.arm[-1], max_tries=IK_TRIES, rng=rng_seed + k, apply=True)
            if not res.success:
                out.reason = f"step {k}/{n}: arm IK failed ({res.reason})"
                return out
            q = np.array(res.joints.positions)
            jump = float(np.max(np.abs(q - prev)))
            out.max_joint_step = max(out.max_joint_step, jump)
            if jump > constraints.max_joint_step:
                out.reason = f"step {k}/{n}: joint jump {jump:.3f} rad > {constraints.max_joint_step} rad"
                return out
            T_obj = M @ T_world_object
            world.set_object_pose(body, T_obj)
            tol = constants.CONTACT_DISTANCE + res.position_error
            if not world.link_contacts(finger_links, body, tol):
                out.reason = f"step {k}/{n}: finger contact lost"
                return out
            hits = [h for h in world.robot_collisions(exclude=[body]) if h[1] in ("table", "floor", "pedestal")]
            if hits:
                out.reason = f"step {k}/{n}: {hits[0][0]} collides with the {hits[0][1]}"
                return out
            prev = q
            out.palm.append(T)
            out.arm.append(res.joints)
            out.objects.append(T_obj)
        out.success = True
        return out
    finally:
        world.set_object_pose(body, T_world_object)
        world.set_joints(saved, couple=False)


def press_force(mu_hand: float, mu_table: float, mass: float, g: float = 9.81) -> float:
    """The normal force (N) the hand presses with (see the module docstring)."""
    if mu_hand <= mu_table:
        return MIN_PRESS
    f = PRESS_MARGIN * mu_table * mass * g / (mu_hand - mu_table)
    return float(np.clip(f, MIN_PRESS, MAX_PRESS))


def schedule(palm_poses: list[np.ndarray]) -> list[float]:
    """Arrival time (s, from the start of the motion) of each palm pose at SPEED / TURN_RATE."""
    t = [0.0]
    for a, b in zip(palm_poses, palm_poses[1:]):
        d = float(np.linalg.norm(b[:3, 3] - a[:3, 3]))
        ang = rotation_angle(a[:3, :3], b[:3, :3])
        t.append(t[-1] + max(d / SPEED, ang / TURN_RATE, 1.0 / 240.0))
    return t


def _interp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """Pose between (4, 4) ``a`` and ``b``: linear position, rotation by the scaled relative rotation vector."""
    from scipy.spatial.transform import Rotation

    rel = Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).as_rotvec()
    T = np.eye(4)
    T[:3, :3] = a[:3, :3] @ Rotation.from_rotvec(s * rel).as_matrix()
    T[:3, 3] = (1 - s) * a[:3, 3] + s * b[:3, 3]
    return T


def push(world, mesh, mass: float, T_world_object: np.ndarray, palm_poses: list[np.ndarray],
         times: list[float], hand_joints: dict[str, float], press_dir, *, friction: float | None = None) -> dict:
    """Simulate the hand pushing the object along ``palm_poses`` (commanded at ``times``).

    ``world`` is reset first (fresh physics state). ``press_dir`` (3,) is the unit direction of
    the press (into the object). Returns ``object_poses`` ((4, 4) at each waypoint), ``hand_poses``
    (simulated palm (4, 4) at each waypoint), ``contact`` (bool per waypoint: a finger link touches),
    ``contact_fraction_ticks``, ``normal_force`` (mean N while touching), ``press`` (N), ``T_final``.
    """
    from pregrasp_cli.sim.free_hand import FreeHand, drop_robot

    world.reset_simulation()
    drop_robot(world)
    body = world.add_object(mesh, mass, T_world_object, friction=friction, visual=False)
    fr = world.scene.friction
    g = float(np.linalg.norm(world.scene.gravity))
    f_n = press_force(fr.hand_object, fr.object_table, mass, g)
    hand = FreeHand(world, palm_poses[0], hand_joints, max_force=f_n)
    finger_links = {n for n in hand.links if n != world.hand.palm_link and not n.startswith(("rh_forearm", "rh_wrist"))}
    press = PRESS_DEPTH * np.asarray(press_dir, float) / max(np.linalg.norm(press_dir), 1e-12)
    dt = 1.0 / 240.0
    settle = int(round(SETTLE / dt))
    for _ in range(settle):
        hand.command(palm_poses[0], press)
        hand.compensate_gravity()
        world.step()
    obj_poses, hand_poses, contact = [], [], []
    touching = samples = 0
    forces: list[float] = []

    def sample() -> bool:
        c = {k: v for k, v in hand.contact_links(body).items() if k in finger_links}
        if c:
            forces.append(sum(c.values()))
        return bool(c)

    def record() -> None:
        obj_poses.append(world.body_link_pose(body, -1))
        hand_poses.append(hand.palm_pose())
        contact.append(sample())

    record()
    tick, k = 0, 1  # k: the next waypoint to reach
    n_ticks = int(math.ceil(times[-1] / dt - 1e-9))
    for tick in range(1, n_ticks + 1):
        t = min(tick * dt, times[-1])
        seg = min(int(np.searchsorted(times, t, side="left")), len(times) - 1)
        seg = max(seg, 1)
        span = max(times[seg] - times[seg - 1], 1e-12)
        s = min(1.0, max(0.0, (t - times[seg - 1]) / span))
        hand.command(_interp(palm_poses[seg - 1], palm_poses[seg], s), press)
        hand.compensate_gravity()
        world.step()
        if tick % CONTACT_EVERY == 0:
            samples += 1
            touching += sample()
        while k < len(palm_poses) and times[k] <= t + 1e-12:
            record()
            k += 1
    while k < len(palm_poses):
        record()
        k += 1
    for _ in range(settle):
        hand.command(palm_poses[-1], press)
        hand.compensate_gravity()
        world.step()
    hand.release()
    for _ in range(settle):
        world.step()
    T_final = world.body_link_pose(body, -1)
    return {
        "object_poses": obj_poses,
        "hand_poses": hand_poses,
        "contact": contact,
        "contact_fraction_ticks": touching / samples if samples else float(all(contact)),
        "normal_force": float(np.mean(forces)) if forces else 0.0,
        "press": f_n,
        "T_final": T_final,
    }


def pose_dict(T: np.ndarray) -> dict:
    return matrix_to_pose(T).to_dict()


def hand_relative(T_world_palm: np.ndarray, T_world_object: np.ndarray) -> np.ndarray:
    """(4, 4) object pose in the palm frame."""
    return invert(T_world_palm) @ T_world_object
