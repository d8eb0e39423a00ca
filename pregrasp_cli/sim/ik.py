"""Inverse kinematics on a World's robot: the arm to a link pose, one finger to a point.

Arm IK uses ``calculateInverseKinematics`` with ``jointDamping = 1e-3`` on the arm joints (the
default damping barely converges at hand scale, pybullet-notes) and never ``IK_SDLS`` (it
segfaults). A target for a hand link is turned into a flange target through the current, locked
hand configuration, so the solver only ever sees the arm. Every answer is checked by forward
kinematics against ``IK_POSITION_TOLERANCE`` / ``IK_ORIENTATION_TOLERANCE`` and the joint limits;
failures retry from seeds drawn by a seeded generator, so results are deterministic.

Finger IK is a damped least-squares loop on the Jacobian of the tip link with only that
finger's free joints as unknowns; a coupled joint contributes ``ratio x`` its column to its
master's, so the answer satisfies the couplings exactly, and steps are clipped to the limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import invert, matrix_to_quat
from pregrasp_cli.model import FingerSpec, JointState
from pregrasp_cli.sim.shapes import silence_stdout

if TYPE_CHECKING:
    from pregrasp_cli.sim.world import World

ARM_DAMPING = 1e-3
LOCKED_DAMPING = 1e6  # damping that keeps a joint where it is inside pybullet's solver
REFINE_CALLS = 4
FINGER_TOLERANCE = 3e-4  # m: finger IK stops when the tip is this close
FINGER_LAMBDA = 0.001  # DLS damping (m)
FINGER_MAX_STEP = 0.3  # rad per iteration
STALL_RATIO = 0.8  # fail_fast: a refinement call must cut the error below this fraction of the last one
STALL_FACTOR = 4.0  # fail_fast: ... while the error still exceeds this many times the tolerance
HOPELESS = 0.05  # m: fail_fast: no random restart after a first attempt ending farther than this


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`arm_ik`.

    Attributes
    ----------
    success : bool
    joints : JointState
        Arm joints of the best solution found (the seed's if nothing was better).
    position_error : float
        m, by forward kinematics.
    angle_error : float
        rad, by forward kinematics.
    reason : str
        Empty on success, else why the best attempt was rejected.
    tries : int
        Seeds used.
    """

    success: bool
    joints: JointState
    position_error: float
    angle_error: float
    reason: str = ""
    tries: int = 0


def _errors(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """Position (m) and rotation angle (rad) between two (4, 4) poses."""
    R = T_a[:3, :3].T @ T_b[:3, :3]
    c = (np.trace(R) - 1.0) / 2.0
    if c > 0.999:  # small angles: arcsin of the skew part is exact where arccos loses digits
        angle = float(np.arcsin(min(1.0, np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2)))
    else:
        angle = float(np.arccos(np.clip(c, -1.0, 1.0)))
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), angle


def _into_limits(q: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """Wrap by 2 pi where that lands inside the limits, then clip."""
    q = q.copy()
    for k, (lo, hi) in enumerate(limits):
        for shift in (0.0, -2 * np.pi, 2 * np.pi):
            if lo <= q[k] + shift <= hi:
                q[k] += shift
                break
    return np.clip(q, limits[:, 0], limits[:, 1])


def arm_ik(world: World, link: str, T_target: np.ndarray, *, seed: JointState | None = None,
           max_tries: int = 5, rng: np.random.Generator | int | None = None,
           collision_free: bool = False, apply: bool = False, fail_fast: bool = False) -> IKResult:
    """Arm joints that put the frame of robot link ``link`` at ``T_target`` (4, 4) in the world.

    Hand joints stay as they are. The first attempt starts from ``seed`` (default: the current arm
    configuration), the others from configurations drawn uniformly within the limits by ``rng``
    (a Generator or an int seed; default 0). With ``collision_free`` a solution must also pass
    :meth:`World.robot_in_collision`. The robot is put back unless ``apply`` and success.

    ``fail_fast`` gives up early on targets that are very likely unreachable (the answer may then
    differ from the default on hard targets): a flange target farther from the first arm joint
    than the arm's length (:func:`arm_reach`) fails without calling the solver; a refinement
    that stalls (less than ``STALL_RATIO`` improvement while still above ``STALL_FACTOR`` times
    the tolerance) ends the attempt; and no random restart follows a first attempt that ended
    more than ``HOPELESS`` metres away.
    """
    p, robot = world._p, world.robot
    arm = world.arm_joint_names
    if not arm:
        raise InputError("the robot has no arm joints", field="link")
    arm_idx = [world.joint_index[n] for n in arm]
    limits = world.joint_limits(arm)
    start = world.get_joints(arm)
    link_id = world.link_id(link)
    on_arm, probe = set(), world.flange
    while probe >= 0:
        on_arm.add(probe)
        probe = world._parent[probe]
    if link_id in on_arm or link_id == -1:
        ik_link, T_goal = link_id, T_target
    else:  # a hand link: aim the flange, through the current (locked) hand configuration
        T_flange_link = invert(world.link_pose(world.flange)) @ world.link_pose(link_id)
        ik_link, T_goal = world.flange, T_target @ invert(T_flange_link)
    goal_pos = [float(v) for v in T_goal[:3, 3]]
    goal_orn = [float(v) for v in matrix_to_quat(T_goal[:3, :3])]
    arm_set = set(arm_idx)
    damping = [ARM_DAMPING if j in arm_set else LOCKED_DAMPING for j in world._movable]
    dof = [world._dof_of[j] for j in arm_idx]
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(0 if rng is None else rng)
    seed_q = np.array(start.positions if seed is None else [seed.as_map()[n] for n in arm], dtype=float)

    zero = [[0.0]] * len(arm_idx)

    def put(qv) -> None:  # one call for all arm joints
        p.resetJointStatesMultiDof(robot, arm_idx, [[float(v)] for v in qv], zero)

    if fail_fast and ik_link == world.flange:
        reach = arm_reach(world)
        d = float(np.linalg.norm(T_goal[:3, 3] - _joint_origin(world, arm_idx[0])))
        if d > reach + constants.IK_POSITION_TOLERANCE:
            return IKResult(False, JointState(arm, tuple(start.positions)), d - reach, np.inf,
                            f"not reached: {d:.3f} m from the first arm joint, beyond the arm's reach {reach:.3f} m", 0)

    best: tuple[tuple, IKResult] | None = None
    result = None
    tries = 0
    tol_p, tol_a = constants.IK_POSITION_TOLERANCE, constants.IK_ORIENTATION_TOLERANCE
    for attempt in range(max(1, max_tries)):
        if fail_fast and attempt > 0 and best is not None and best[1].position_error > HOPELESS:
            break
        tries = attempt + 1
        q = seed_q if attempt == 0 else rng.uniform(limits[:, 0], limits[:, 1])
        put(q)
        err_p = err_a = np.inf
        for _ in range(REFINE_CALLS):
            sol = np.asarray(p.calculateInverseKinematics(robot, ik_link, goal_pos, goal_orn, jointDamping=damping,
                                                          maxNumIterations=100, residualThreshold=1e-7))[dof]
            q = _into_limits(sol, limits)
            put(q)
            prev = err_p + 0.1 * err_a
            err_p, err_a = _errors(_link_frame(p, robot, ik_link), T_goal)
            if err_p <= tol_p * 0.2 and err_a <= tol_a * 0.2:
                break
            now = err_p + 0.1 * err_a
            if fail_fast and (err_p > STALL_FACTOR * tol_p or err_a > STALL_FACTOR * tol_a) and now > STALL_RATIO * prev:
                break
        joints = JointState(arm, tuple(q))
        reason = ""
        if err_p > constants.IK_POSITION_TOLERANCE or err_a > constants.IK_ORIENTATION_TOLERANCE:
            reason = f"not reached: position error {err_p:.4f} m, angle error {err_a:.3f} rad"
        elif collision_free and world.robot_in_collision():
            reason = "solution collides"
        candidate = IKResult(not reason, joints, err_p, err_a, reason, tries)
        if not reason:
            result = candidate
            break
        key = (reason.startswith("not reached"), err_p + 0.1 * err_a)
        if best is None or key < best[0]:
            best = (key, candidate)
    if result is None:
        b = best[1]
        result = IKResult(False, b.joints, b.position_error, b.angle_error, b.reason, tries)
    if not (apply and result.success):
        put(start.positions)
    return result


def _joint_origin(world: World, j: int) -> np.ndarray:
    """(3,) world position of joint ``j``'s frame (its child link frame origin)."""
    return np.asarray(world._p.getLinkState(world.robot, j, computeForwardKinematics=1)[4])


def arm_reach(world: World) -> float:
    """Upper bound (m) on the distance from the first arm joint's origin to the flange origin.

    The sum of the (configuration-independent) distances between consecutive link frames from the
    first arm joint's child link to the flange; cached on the World.
    """
    cached = getattr(world, "_pregrasp_arm_reach", None)
    if cached is not None:
        return cached
    chain, probe = [], world.flange
    first = world.joint_index[world.arm_joint_names[0]]
    while probe >= 0:
        chain.append(probe)
        if probe == first:
            break
        probe = world._parent[probe]
    pts = [_joint_origin(world, j) for j in reversed(chain)]
    reach = float(sum(np.linalg.norm(b - a) for a, b in zip(pts, pts[1:])))
    world._pregrasp_arm_reach = reach
    return reach


def _link_frame(p, robot: int, link: int) -> np.ndarray:
    """(4, 4) world pose of a robot link frame (fast path of World.body_link_pose for link >= 0)."""
    if link < 0:
        pos, orn = p.getBasePositionAndOrientation(robot)
    else:
        st = p.getLinkState(robot, link, computeForwardKinematics=1)
        pos, orn = st[4], st[5]
    T = np.eye(4)
    T[:3, :3] = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    T[:3, 3] = pos
    return T


def finger_ik(world: World, finger: FingerSpec, target: np.ndarray, *, iterations: int = 30,
              apply: bool = False) -> tuple[JointState, float]:
    """Joints of ``finger`` that bring its tip link origin to ``target`` (3,), world frame.

    The arm and the other fingers stay locked. A joint coupled to a master outside this finger
    stays where it is; a master in this finger moves its coupled joints too (also in other
    fingers, e.g. a shared abduction). Returns the finger's joints (with every joint a coupling
    moved) and the remaining distance (m). The robot is put back unless ``apply``.
    """
    p, robot = world._p, world.robot
    target = np.asarray(target, dtype=float).reshape(3)
    slaves = {c.joint: c for c in world._couplings}
    free = [n for n in finger.joints if n not in slaves]
    if not free:
        raise InputError(f"finger {finger.name!r} has no free joint", field="fingers")
    followers = {n: [c for c in world._couplings if c.master == n] for n in free}
    touched = list(dict.fromkeys([*finger.joints, *(c.joint for cs in followers.values() for c in cs)]))
    saved = world.get_joints(touched)
    limits = world.joint_limits(free)
    tip = world.link_id(finger.tip_link)
    local = list(map(float, invert(world._com_offset(robot, tip))[:3, 3]))
    movable = world._movable
    q_all = [s[0] for s in p.getJointStates(robot, movable)]
    zeros = [0.0] * len(movable)
    cols = {n: world._dof_of[world.joint_index[n]] for n in touched}
    q = np.array([q_all[cols[n]] for n in free])

    def put(qv: np.ndarray) -> None:
        values = dict(zip(free, qv))
        for n in free:
            for c in followers[n]:
                values[c.joint] = c.ratio * values[n] + c.offset
        for n, v in values.items():
            p.resetJointState(robot, world.joint_index[n], float(v), 0.0)
            q_all[cols[n]] = float(v)

    def tip_pos() -> np.ndarray:
        return np.asarray(p.getLinkState(robot, tip, computeForwardKinematics=1)[4])

    best_q, best_err = q.copy(), float(np.linalg.norm(target - tip_pos()))
    with silence_stdout():  # calculateJacobian warns on stdout (b3Warning) about non-unit joint axes
        best_q, best_err = _dls(p, robot, tip, local, q_all, zeros, cols, free, followers, limits, q, target,
                                iterations, put, tip_pos, best_q, best_err)
    err = float(np.linalg.norm(target - tip_pos()))
    if err > best_err:
        put(best_q)
        err = best_err
    result = world.get_joints(touched)
    if not apply:
        world.set_joints(saved, couple=False)
    return result, err


def _dls(p, robot, tip, local, q_all, zeros, cols, free, followers, limits, q, target, iterations, put, tip_pos,
         best_q, best_err):
    """The damped least-squares loop of :func:`finger_ik`; returns the best (q, error)."""
    for _ in range(max(1, iterations)):
        e = target - tip_pos()
        err = float(np.linalg.norm(e))
        if err < best_err:
            best_q, best_err = q.copy(), err
        if err < FINGER_TOLERANCE:
            break
        J = np.asarray(p.calculateJacobian(robot, tip, local, q_all, zeros, zeros)[0])
        Je = np.stack([J[:, cols[n]] + sum(c.ratio * J[:, cols[c.joint]] for c in followers[n]) for n in free], 1)
        dq = Je.T @ np.linalg.solve(Je @ Je.T + FINGER_LAMBDA**2 * np.eye(3), e)
        dq *= min(1.0, FINGER_MAX_STEP / max(np.max(np.abs(dq)), 1e-12))
        q = np.clip(q + dq, limits[:, 0], limits[:, 1])
        put(q)
    err = float(np.linalg.norm(target - tip_pos()))
    return (q.copy(), err) if err < best_err else (best_q, best_err)


__all__ = ["IKResult", "arm_ik", "arm_reach", "finger_ik"]
