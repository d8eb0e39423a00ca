"""Arm trajectories (method.md A4 "Trajectory"): collision-free joint-space paths between phases.

Segments of the ``trajectory`` section (conventions.md): home -> start of the slide, end of the slide ->
the grasp's approach start -> grasp (:func:`plan_segment`, RRT-Connect + shortcutting from
:mod:`pregrasp_cli.motion`, then :func:`plan_approach`) and grasp -> lift (:func:`plan_lift`). When the
segment straight to a push's start fails, the arm goes to ``PUSH_STANDOFF`` back from it against the
press and approaches from there (``<from>->pre-<push>``, ``pre-<push>-><push>``; :func:`_to_push`).
Every segment's consecutive waypoints differ by at most ``RESOLUTION`` (0.05 rad) in every joint, every
waypoint lies within the joint limits and was collision-checked by ``World.collision_fn``.

Joints planned: the arm joints, plus the hand joints whose values differ between start and goal
(not the ones coupled to a planned master, which follow it). Those hand joints are sampled only
between their start and goal values, so the hand changes its shape monotonically within that box
while the arm moves; every other joint stays at its start value.

The manipulated object (``object_body``) touches the hand at the slide's ends and at the grasp. A
configuration is valid if nothing penetrates deeper than ``MAX_PENETRATION``; close to an end that
itself touches the object (within ``CONTACT_RADIUS`` rad, max-norm) the object may be penetrated by
up to ``CONTACT_TOLERANCE``, so that the hand can leave or reach a contact. With ``attached`` the
object moves with the palm link and the same allowance holds for it against the table.

Every finished segment is re-checked by :func:`dense_check` at ``DENSE_RESOLUTION`` (0.01 rad), the way
``pregrasp verify`` interpolates and checks it: a path that passed at the planner's 0.05 rad but grazes
deeper between its checks (two fingers, a fingertip and the table) is planned again on another random
stream, checked at ``DENSE_RESOLUTION`` itself, or fails, so that no plan claims a trajectory its
verification rejects.

Lift (a choice, as the issue allows): a straight Cartesian path of the palm, vertical or, where
the lift test had to, rising while it moves ``lift_away`` from the base axis; solved by arm IK at
1 cm steps (each seeded with the previous answer, orientation kept), interpolated to
``RESOLUTION`` and checked with the object attached to the palm; the object may rest on the table
during the first step. It is the motion the grasp phase's lift test simulates, and it cannot drag
the object over the table the way a free-space path could.

Determinism: each segment's random stream is ``default_rng([seed, crc32(name)])``; all loops are
bounded by counts, so the same world, inputs and seed give the same waypoints (``max_time`` is an
optional wall-clock cap, off in :func:`plan_trajectory` by default: it would make a path depend on
the machine's load; a segment stopped by it says so in ``reason``). The wall time is kept out of
``to_dict`` unless asked for (it belongs in the plan's ``timings``).
"""

from __future__ import annotations

import math
import time
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from pregrasp_cli import constants, motion
from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import outward
from pregrasp_cli.model import JointState, Pose
from pregrasp_cli.sim import silence_stdout

RESOLUTION = motion.RESOLUTION  # rad
CONTACT_RADIUS = 0.15  # rad (max-norm) around an end that touches the object
CONTACT_TOLERANCE = constants.CONTACT_END_TOLERANCE  # m of penetration of the object allowed there
TABLE_MARGIN = constants.TABLE_MARGIN  # fraction of the penetration tolerance allowed against the table away from the ends
DENSE_RESOLUTION = 0.01  # rad: a finished segment is re-checked this densely, as ``pregrasp verify`` checks it
DENSE_RETRIES = 2  # more RRT-Connect runs (other random streams) for a segment that fails the dense check
LIFT_HEIGHT = 0.10  # m
LIFT_STEP = 0.01  # m between IK solutions of the lift
LIFT_MAX_JUMP = 0.25  # rad: larger joint change between two lift IK solutions = a branch flip
PUSH_STANDOFF = 0.05  # m: a push's approach starts this far back from its first waypoint (when needed)
#: Home of the kuka iiwa when the scene gives none: the palm about 0.44 m above the table top at
#: x = 0.54 m, y = 0, facing down; with the hand's joints at 0 (clipped to the limits, an open hand)
#: it is collision-free on the bundled scene (tests/test_motion.py checks it).
DEFAULT_HOME_ARM = (0.0, 0.3, 0.0, -1.7, 0.0, 1.1, 0.0)


@dataclass(frozen=True)
class TrajectorySegment:
    """One segment of the ``trajectory`` section.

    Attributes
    ----------
    name : str
    waypoints : tuple of JointState
        Arm and hand joints (``World.joint_names``), start to goal; empty on failure.
    success : bool
    reason : str
        Empty on success.
    iterations : int
        RRT-Connect iterations (0: the straight path was free; the lift: IK steps).
    raw_length, smoothed_length : float
        rad, joint-space length of the planner's path before and after shortcutting.
    collision_checks : int
    time : float
        s of wall time (only in ``to_dict(include_time=True)``).
    planner : str
        ``rrt_connect``, ``approach`` or ``cartesian_lift``.
    seed : int
    resolution : float
        rad: the largest joint step between the planner's checks and between waypoints.
    """

    name: str
    waypoints: tuple[JointState, ...]
    success: bool
    reason: str
    iterations: int
    raw_length: float
    smoothed_length: float
    collision_checks: int
    time: float
    planner: str
    seed: int
    resolution: float = RESOLUTION

    def to_dict(self, *, include_time: bool = False) -> dict[str, Any]:
        stats = {"algorithm": self.planner, "seed": self.seed, "iterations": self.iterations,
                 "raw_length": self.raw_length, "smoothed_length": self.smoothed_length,
                 "collision_checks": self.collision_checks, "resolution": self.resolution,
                 "success": self.success, "reason": self.reason}
        if include_time:
            stats["time"] = self.time
        return {"name": self.name, "success": self.success, "reason": self.reason,
                "waypoints": [w.to_dict() for w in self.waypoints], "planner": stats}


def home_configuration(world) -> JointState:
    """``scene.robot.home`` completed with the current values of joints it leaves out, else the default.

    The default is ``DEFAULT_HOME_ARM`` for the arm (a 7-joint arm) and 0 clipped to the limits for
    every hand joint, with the hand's couplings applied.
    """
    home = world.scene.robot.home
    if home is not None:
        values = world.get_joints().as_map()
        values.update(world.couple(home.as_map()))
        return JointState.from_map({n: values[n] for n in world.joint_names})
    arm = world.arm_joint_names
    if len(arm) != len(DEFAULT_HOME_ARM):
        raise InputError(f"no default home for a {len(arm)}-joint arm: set robot.home in the scene", field="robot.home")
    limits = world.joint_limits()
    values = {n: float(np.clip(0.0, lo, hi)) for n, (lo, hi) in zip(world.joint_names, limits)}
    values.update(zip(arm, DEFAULT_HOME_ARM))
    values = world.couple(values)
    return JointState.from_map({n: values[n] for n in world.joint_names})


def _rng(seed: int, name: str) -> np.random.Generator:
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, zlib.crc32(name.encode())])


def _full(world, state: JointState, base: dict[str, float], field: str) -> dict[str, float]:
    values = dict(base)
    for n, q in state.as_map().items():
        world._index(n, field)  # InputError for an unknown joint
        values[n] = float(q)
    return values


def _failed(name: str, reason: str, planner: str, seed: int, t0: float, checks: int = 0,
            iterations: int = 0) -> TrajectorySegment:
    return TrajectorySegment(name, (), False, reason, iterations, 0.0, 0.0, checks, time.perf_counter() - t0,
                             planner, int(seed))


class _Validity:
    """Strict collision check, relaxed for the manipulated object (and the table when it is held) near contact ends."""

    def __init__(self, world, names, *, object_body, attached, tol):
        palm = world.hand.palm_link if world.hand is not None else world.flange
        hold = (object_body, palm) if attached else None
        relax = {object_body: CONTACT_TOLERANCE} if object_body is not None else {}
        relax[world.table] = CONTACT_TOLERANCE if attached else tol
        # away from the ends the table gets TABLE_MARGIN of the tolerance: a path checked every
        # RESOLUTION rad then stays within ``tol`` between its checks too (verify re-checks it at 0.01 rad)
        self.strict = world.collision_fn(names, attached=hold, tol=tol, body_tol={world.table: TABLE_MARGIN * tol})
        self.relaxed = world.collision_fn(names, attached=hold, tol=tol, body_tol=relax)
        self.contact_ends: list[np.ndarray] = []

    def note_end(self, q: np.ndarray) -> None:
        if self.relaxed is not None and self.strict(q) and not self.relaxed(q):
            self.contact_ends.append(np.asarray(q, dtype=float))

    def __call__(self, q: np.ndarray) -> bool:
        if not self.strict(q):
            return True
        return any(np.max(np.abs(q - e)) <= CONTACT_RADIUS for e in self.contact_ends) and not self.relaxed(q)


def plan_segment(world, start: JointState, goal: JointState, *, seed: int, name: str, max_time: float = 0.5,
                 object_body: int | None = None, attached: bool = False,
                 max_iterations: int = motion.MAX_ITERATIONS, tol: float = constants.MAX_PENETRATION
                 ) -> TrajectorySegment:
    """A collision-free joint-space path from ``start`` to ``goal`` by RRT-Connect and shortcutting.

    ``start`` / ``goal`` may name any subset of the robot's joints (the rest take the World's current
    values). Objects are where the World has them now. ``object_body`` is the manipulated object (see
    the module notes); with ``attached`` it is held by the palm from its current pose relative to
    the palm at ``start``. Never raises for an infeasible query: ``success`` is False with a
    reason. The World's joints and the object's pose are put back afterwards.

    A path is kept only if it also passes :func:`dense_check` (the configurations between its
    waypoints, as ``pregrasp verify`` interpolates them); else RRT-Connect runs again on another
    random stream, checking (and emitting waypoints) at ``DENSE_RESOLUTION``, at most ``DENSE_RETRIES``
    times: at ``RESOLUTION`` the straight path, valid at its own checks, came back every time.
    """
    t0 = time.perf_counter()
    for retry in range(DENSE_RETRIES + 1):
        seg = _plan_segment(world, start, goal, seed=seed, name=name, max_time=max_time, object_body=object_body,
                            attached=attached, max_iterations=max_iterations, tol=tol, stream=retry)
        if not seg.success:
            return seg
        bad = dense_check(world, seg.waypoints, object_body=object_body, attached=attached)
        if bad is None:
            return seg
    return _failed(name, f"between waypoints {bad} and {bad + 1} a configuration collides at {DENSE_RESOLUTION} rad "
                         f"({DENSE_RETRIES + 1} paths tried)", "rrt_connect", seed, t0)


def _plan_segment(world, start: JointState, goal: JointState, *, seed: int, name: str, max_time: float,
                  object_body: int | None, attached: bool, max_iterations: int, tol: float,
                  stream: int = 0) -> TrajectorySegment:
    """One RRT-Connect run of :func:`plan_segment` on random stream ``stream`` (0: the first)."""
    t0 = time.perf_counter()
    if attached and object_body is None:
        raise InputError("attached needs object_body", field="attached")
    saved = world.get_joints()
    held_pose = world.object_pose(object_body) if attached else None
    current = saved.as_map()
    s_map = _full(world, start, current, "start")
    g_map = _full(world, goal, current, "goal")
    driven = set(world.driven_joint_names)
    hand = [n for n in world.hand_joint_names if abs(s_map[n] - g_map[n]) > 1e-9 and n in driven]
    names = list(world.arm_joint_names) + hand
    limits = world.joint_limits(names)
    for k, n in enumerate(hand, start=len(world.arm_joint_names)):
        limits[k] = (min(s_map[n], g_map[n]), max(s_map[n], g_map[n]))
    for label, m in (("start", s_map), ("goal", g_map)):
        if not world.within_limits(m):
            bad = next(n for n, q in m.items() if not world.within_limits({n: q}))
            return _failed(name, f"{label} outside the joint limits ({bad} = {m[bad]:.4f})", "rrt_connect", seed, t0)
    q_start = np.array([s_map[n] for n in names])
    q_goal = np.array([g_map[n] for n in names])
    try:
        world.set_joints(s_map, couple=False)
        validity = _Validity(world, names, object_body=object_body, attached=attached, tol=tol)
        validity.note_end(q_start)
        validity.note_end(q_goal)
        rng = _rng(seed, name if not stream else f"{name}#{stream}")
        # a retry checks at verify's resolution: the first path passed at RESOLUTION and failed between its checks
        resolution = DENSE_RESOLUTION if stream else RESOLUTION
        result = motion.plan_path(q_start, q_goal, validity, limits[:, 0], limits[:, 1], rng=rng,
                                  max_iterations=max_iterations, max_time=max_time, resolution=resolution)
    finally:
        world.set_joints(saved, couple=False)
        if held_pose is not None:
            world.set_object_pose(object_body, held_pose)
    if not result.success:
        return _failed(name, result.reason, "rrt_connect", seed, t0, result.checks, result.iterations)
    waypoints = _states(world, names, result.path, s_map, g_map)
    return TrajectorySegment(name, waypoints, True, "", result.iterations, result.raw_length, result.smoothed_length,
                             result.checks, time.perf_counter() - t0, "rrt_connect", int(seed), resolution)


def dense_check(world, waypoints, *, object_body: int | None = None, attached: bool = False,
                resolution: float = DENSE_RESOLUTION) -> int | None:
    """Re-check a finished segment the way ``pregrasp verify`` does; the index of the first waypoint
    whose interval to the next collides, or None.

    Between consecutive waypoints (JointStates) the joints that move along the segment are
    interpolated linearly at ``resolution`` rad (max-norm), and every configuration goes through
    ``World.collision_fn``: the robot within ``MAX_PENETRATION`` of everything, the manipulated object
    within ``CONTACT_TOLERANCE``; with ``attached`` the object held by the palm from waypoint 0, and the
    table also within ``CONTACT_TOLERANCE`` of it. The World's joints are put back afterwards.
    """
    if len(waypoints) < 2:
        return None
    names = waypoints[0].names
    q = np.array([w.positions for w in waypoints], dtype=float)
    moving = [j for j in range(len(names)) if np.ptp(q[:, j]) > 1e-12] or list(range(len(names)))
    saved = world.get_joints()
    held_pose = world.object_pose(object_body) if attached else None
    try:
        world.set_joints(dict(zip(names, q[0])), couple=False)
        kw: dict[str, Any] = {"body_tol": {object_body: CONTACT_TOLERANCE}} if object_body is not None else {}
        if attached:
            palm = world.hand.palm_link if world.hand is not None else world.flange
            kw = {"attached": (object_body, palm),
                  "body_tol": {object_body: CONTACT_TOLERANCE, world.table: CONTACT_TOLERANCE}}
        collide = world.collision_fn([names[j] for j in moving], **kw)
        qm = q[:, moving]
        for k in range(1, len(qm)):
            n = max(1, int(np.ceil(float(np.max(np.abs(qm[k] - qm[k - 1]))) / resolution - 1e-9)))
            for i in range(1, n + 1):
                if collide(qm[k - 1] + (qm[k] - qm[k - 1]) * (i / n)):
                    return k - 1
    finally:
        world.set_joints(saved, couple=False)
        if held_pose is not None:
            world.set_object_pose(object_body, held_pose)
    return None


def plan_approach(world, pregrasp: JointState, grasp: JointState, *, seed: int, name: str = "pregrasp->grasp",
                  object_body: int | None = None, tol: float = constants.MAX_PENETRATION) -> TrajectorySegment:
    """The grasp's own approach: the arm from ``pregrasp`` to ``grasp`` with the hand open (joint-space
    interpolation of the sampler's straight approach, both ends on one IK branch), then the hand
    closing to ``grasp``; every step within ``RESOLUTION`` and checked as :func:`plan_segment` checks
    (the object may be touched near the grasp). Fails with a reason when a configuration collides.
    """
    t0 = time.perf_counter()
    saved = world.get_joints()
    current = saved.as_map()
    p_map, g_map = _full(world, pregrasp, current, "pregrasp"), _full(world, grasp, current, "grasp")
    names = list(world.driven_joint_names)
    arm = set(world.arm_joint_names)
    q_pre = np.array([p_map[n] for n in names])
    q_grasp = np.array([g_map[n] for n in names])
    q_mid = np.array([g_map[n] if n in arm else p_map[n] for n in names])  # arm arrived, hand still open
    dense = motion.interpolate_path(np.stack([q_pre, q_mid, q_grasp]), RESOLUTION)
    checks = 0
    try:
        world.set_joints(p_map, couple=False)
        validity = _Validity(world, names, object_body=object_body, attached=False, tol=tol)
        validity.note_end(q_grasp)
        for k, q in enumerate(dense):
            checks += 1
            if not validity(q):
                return _failed(name, f"approach waypoint {k} of {len(dense)} in collision", "approach", seed, t0,
                               checks)
    finally:
        world.set_joints(saved, couple=False)
    waypoints = _states(world, names, dense, p_map, g_map)
    if (bad := dense_check(world, waypoints, object_body=object_body)) is not None:
        return _failed(name, f"between approach waypoints {bad} and {bad + 1} a configuration collides at "
                             f"{DENSE_RESOLUTION} rad", "approach", seed, t0, checks)
    length = motion.path_length(dense)
    return TrajectorySegment(name, waypoints, True, "", 2, length, length, checks, time.perf_counter() - t0,
                             "approach", int(seed))


def _states(world, names: list[str], path: np.ndarray, s_map: dict[str, float],
            g_map: dict[str, float]) -> tuple[JointState, ...]:
    """Dense (n, d) path over ``names`` -> full JointStates (coupled joints follow; ends exact)."""
    order = world.joint_names
    out = []
    for k, q in enumerate(path):
        if k == 0 or k == len(path) - 1:
            m = s_map if k == 0 else g_map
        else:
            m = dict(s_map)
            m.update(zip(names, map(float, q)))
            m = world.couple({n: m[n] for n in order})
        out.append(JointState(order, tuple(float(m[n]) for n in order)))
    return tuple(out)


def plan_lift(world, grasp: JointState, *, seed: int, name: str = "grasp->lift", height: float = LIFT_HEIGHT,
              step: float = LIFT_STEP, object_body: int | None = None, link: str | None = None,
              tol: float = constants.MAX_PENETRATION, away: float = 0.0) -> TrajectorySegment:
    """Lift the palm (or ``link``) straight up by ``height`` m from ``grasp``, by arm IK every ``step`` m;
    with ``away`` (m, the lift test's ``lift_away``) it also moves that far horizontally away from the
    arm's base axis, in proportion to the rise, as the lift test did.

    The hand keeps its grasp joints; ``object_body`` (if given) moves with the palm and is checked
    against the table except during the first step. Fails (``success`` False) when IK misses a
    step, jumps by more than ``LIFT_MAX_JUMP`` rad, leaves the limits or a waypoint collides.
    """
    t0 = time.perf_counter()
    if not (height > 0 and step > 0):
        raise InputError("height and step must be > 0", field="lift")
    saved = world.get_joints()
    held_pose = world.object_pose(object_body) if object_body is not None else None
    g_map = _full(world, grasp, saved.as_map(), "grasp")
    arm = list(world.arm_joint_names)
    link = link or (world.hand.palm_link if world.hand is not None else world.scene.robot.flange_link)
    rng = _rng(seed, name)
    checks, n_steps = 0, int(np.ceil(height / step - 1e-9))
    try:
        world.set_joints(g_map, couple=False)
        if not world.within_limits(g_map):
            return _failed(name, "grasp configuration outside the joint limits", "cartesian_lift", seed, t0)
        T0 = world.link_pose(link)
        sparse = [np.array([g_map[n] for n in arm])]
        with silence_stdout():  # calculateInverseKinematics may warn on the C-level stdout
            out = float(away) * outward(world.scene.robot.base_pose.position, T0[:3, 3])
            reason = _lift_ik(world, link, T0, arm, sparse, n_steps, step, height, rng, out)
        if reason:
            return _failed(name, reason, "cartesian_lift", seed, t0, iterations=len(sparse))
        dense = motion.interpolate_path(np.stack(sparse), RESOLUTION)
        lower, upper = world.joint_limits(arm).T
        hold = (object_body, link) if object_body is not None else None
        strict = world.collision_fn(arm, attached=hold, tol=tol)
        relaxed = world.collision_fn(arm, attached=hold, tol=tol, body_tol={world.table: CONTACT_TOLERANCE}) \
            if hold is not None else strict
        first = motion.steps_between(sparse[0], sparse[1], RESOLUTION)  # dense index of the first IK step
        for i, q in enumerate(dense):
            checks += 1
            if not motion.within_limits(q, lower, upper):
                return _failed(name, f"lift waypoint {i} outside the joint limits", "cartesian_lift", seed, t0, checks)
            if (relaxed if i <= first else strict)(q):
                return _failed(name, f"lift waypoint {i} in collision", "cartesian_lift", seed, t0, checks, n_steps)
    finally:
        world.set_joints(saved, couple=False)
        if held_pose is not None:
            world.set_object_pose(object_body, held_pose)
    hand_map = {n: g_map[n] for n in world.joint_names if n not in arm}
    order = world.joint_names
    waypoints = tuple(JointState(order, tuple(float(dict(zip(arm, q), **hand_map)[n]) for n in order))
                      for q in dense)
    if (bad := dense_check(world, waypoints, object_body=object_body, attached=object_body is not None)) is not None:
        return _failed(name, f"between lift waypoints {bad} and {bad + 1} a configuration collides at "
                             f"{DENSE_RESOLUTION} rad", "cartesian_lift", seed, t0, checks, n_steps)
    length = motion.path_length(dense)
    return TrajectorySegment(name, waypoints, True, "", n_steps, length, length, checks,
                             time.perf_counter() - t0, "cartesian_lift", int(seed))


def _lift_ik(world, link: str, T0: np.ndarray, arm: list[str], sparse: list[np.ndarray], n_steps: int,
             step: float, height: float, rng: np.random.Generator, away=(0.0, 0.0)) -> str:
    """Append one arm solution per lift step to ``sparse``; returns a failure reason or ''. ``away``
    (2,) m is the horizontal move of the whole lift."""
    away = np.asarray(away, dtype=float)
    return _line_ik(world, link, T0, arm, sparse, n_steps, step, height, rng,
                    lambda s: np.array([*(away * s / height), s]), "lift ")


def _line_ik(world, link: str, T0: np.ndarray, arm: list[str], sparse: list[np.ndarray], n_steps: int,
             step: float, length: float, rng: np.random.Generator, offset, what: str = "") -> str:
    """Append one arm solution per step along a straight line of ``link`` to ``sparse``: at step k the
    link's pose is ``T0`` moved by ``offset(s)`` (3,) m, s = min(k * step, length), each IK seeded with the
    last answer, orientation kept; returns a failure reason (``what`` in front) or '' (also: a jump of
    more than ``LIFT_MAX_JUMP`` rad, a branch flip)."""
    for k in range(1, n_steps + 1):
        T = T0.copy()
        T[:3, 3] += offset(min(k * step, length))
        ik = world.arm_ik(link, T, seed=JointState(tuple(arm), tuple(sparse[-1])), max_tries=1, rng=rng)
        if not ik.success:
            return f"{what}IK failed at {min(k * step, length):.2f} m: {ik.reason}"
        q = np.array(ik.joints.positions)
        jump = float(np.max(np.abs(q - sparse[-1])))
        if jump > LIFT_MAX_JUMP:
            return f"{what}IK jumped {jump:.3f} rad at {min(k * step, length):.2f} m"
        sparse.append(q)
    return ""


__all__ = ["DEFAULT_HOME_ARM", "TrajectorySegment", "home_configuration", "plan_approach", "plan_lift",
           "plan_segment"]


# ---------------------------------------------------------------------------------------------
# the trajectory section of a plan
# ---------------------------------------------------------------------------------------------


def plan_trajectory(world, trial, slide_section: dict, grasp_section: dict, *, seed: int,
                    segment_time: float | None = None, restart_slides: tuple[dict, ...] = ()
                    ) -> tuple[dict[str, Any], bool, str]:
    """The ``trajectory`` section: home -> slide start, the slide, slide end -> grasp, grasp -> lift.

    Without a slide (object already in F, or the direct baseline): home -> grasp, grasp -> lift.
    ``restart_slides`` are the slides performed before ``slide_section`` when a plan restarted from
    the object's pose after a slide that missed F (method.md A4 step 3), first to last: each gets a
    path to its start and its own verified waypoints, named ``restart-slide-<i>``.

    Every segment but the pushes and the lift records ``object_pose``: where the object rests while
    the arm moves, so that a reader can check the segment against the object from the file alone.
    ``world`` is a kinematic World of the trial; it is reset here. ``segment_time`` is a wall-clock cap
    (s) per RRT-Connect segment; None, the default: none. Returns (section, success, reason).
    """
    segment_time = math.inf if segment_time is None else float(segment_time)
    obj = trial.obj
    world.reset_simulation()
    slides = [s for s in (*restart_slides, slide_section) if s and s.get("waypoints")]
    pose0 = Pose.from_dict(slides[0]["object_pose_initial"]) if slides else \
        Pose.from_dict(slide_section["object_pose_initial"]) if slide_section else trial.pose_initial
    body = world.add_object(obj.mesh, obj.mass, pose0, name=obj.name, friction=obj.spec.friction, visual=False)
    home = home_configuration(world)
    grasp_q = JointState.from_dict(grasp_section["joints"], where="grasp.joints")
    segments: list = []
    resting = pose0.to_dict()  # where the object lies while the arm moves between pushes

    def add(segs, pose):
        for seg in segs:
            seg = seg if isinstance(seg, dict) else seg.to_dict()
            if pose is not None:
                seg["object_pose"] = pose
            segments.append(seg)

    with silence_stdout():
        world.set_joints(home)
        q, label = home, "home"
        for i, s in enumerate(slides):
            name = "slide" if s is slides[-1] and s is slide_section else f"restart-slide-{i}"
            first = JointState.from_dict(s["waypoints"][0]["joints"], where=f"{name}.waypoints[0].joints")
            last = JointState.from_dict(s["waypoints"][-1]["joints"], where=f"{name}.waypoints[-1].joints")
            world.set_object_pose(body, Pose.from_dict(s["object_pose_initial"]))
            resting = s["object_pose_initial"]
            add(_to_push(world, q, first, s, seed, label, name, body, segment_time), resting)
            add([_slide_segment(world, s["waypoints"], name)], None)
            resting = s["object_pose_final"]
            world.set_object_pose(body, Pose.from_dict(resting))
            world.set_joints(last)
            q, label = last, name
        add(_to_grasp(world, q, grasp_section, grasp_q, seed, label, body, segment_time), resting)
        world.set_object_pose(body, Pose.from_dict(grasp_section["object_pose"]))
        world.set_joints(grasp_q)
        away = float((grasp_section.get("lift_test") or {}).get("lift_away", 0.0))
        add([plan_lift(world, grasp_q, seed=seed, object_body=body, away=away)], None)
    section = {"segments": segments, "home": home.to_dict(), "resolution": RESOLUTION}
    bad = next((s for s in segments if not s["success"]), None)
    if bad is None:
        return section, True, ""
    return section, False, f"trajectory {bad['name']}: {bad['reason']}"


def _to_grasp(world, start, grasp_section, grasp_q, seed, label, body, segment_time) -> list:
    """Segments from ``start`` to the grasp: a path to the grasp's pregrasp configuration and the
    approach from there (:func:`plan_approach`), or one path straight to the grasp when the plan has no
    pregrasp or either of those fails."""
    if grasp_section.get("pregrasp_joints"):
        pre = JointState.from_dict(grasp_section["pregrasp_joints"], where="grasp.pregrasp_joints")
        via = _via(world, start, pre, grasp_q, seed, f"{label}->pregrasp", "pregrasp->grasp", body, segment_time)
        if via is not None:
            return via
    return [plan_segment(world, start, grasp_q, seed=seed, name=f"{label}->grasp", object_body=body,
                         max_time=segment_time)]


def _via(world, start, pre, goal, seed, path_name, approach_name, body, segment_time) -> list | None:
    """[a path from ``start`` to ``pre``, the straight approach from ``pre`` to ``goal``]
    (:func:`plan_segment`, :func:`plan_approach`; the approach first, it is the cheaper), or None
    when either fails."""
    approach = plan_approach(world, pre, goal, seed=seed, name=approach_name, object_body=body)
    if not approach.success:
        return None
    path = plan_segment(world, start, pre, seed=seed, name=path_name, object_body=body, max_time=segment_time)
    return [path, approach] if path.success else None


def _to_push(world, start, first, slide: dict, seed, label, name, body, segment_time) -> list:
    """Segments from ``start`` to a push's first waypoint ``first``: one path straight there, or, when
    that segment fails (RRT-Connect found no path to a hand that must end touching the object: Table 2's
    water jug 14), a path to the configuration :data:`PUSH_STANDOFF` back from it against the press and
    the straight approach from there (:func:`plan_approach`); when that fails too, the straight segment's
    failure as it was."""
    path = plan_segment(world, start, first, seed=seed, name=f"{label}->{name}", object_body=body,
                        max_time=segment_time)
    press = np.asarray(slide.get("press_direction") or (0.0, 0.0, -1.0), dtype=float)
    if path.success or not np.linalg.norm(press) > 0:
        return [path]
    pre = _backed_off(world, first, -press / np.linalg.norm(press), PUSH_STANDOFF, _rng(seed, f"pre-{name}"))
    via = None if pre is None else _via(world, start, pre, first, seed, f"{label}->pre-{name}",
                                        f"pre-{name}->{name}", body, segment_time)
    return via or [path]


def _backed_off(world, q: JointState, direction: np.ndarray, distance: float, rng) -> JointState | None:
    """The robot at ``q`` with its palm moved ``distance`` m along ``direction`` (unit, world), by arm IK
    every ``LIFT_STEP`` (each seeded with the last, orientation kept, no jump over ``LIFT_MAX_JUMP``);
    None when IK fails. The World's joints are put back."""
    saved, arm, palm = world.get_joints(), list(world.arm_joint_names), world.hand.palm_link
    try:
        world.set_joints(q, couple=False)
        sparse = [np.array(world.get_joints(arm).positions)]
        n_steps = int(np.ceil(distance / LIFT_STEP - 1e-9))
        if _line_ik(world, palm, world.link_pose(palm), arm, sparse, n_steps, LIFT_STEP, distance, rng,
                    lambda s: direction * s):
            return None
        m = dict(q.as_map(), **dict(zip(arm, sparse[-1].tolist())))
        return JointState(tuple(m), tuple(float(v) for v in m.values()))
    finally:
        world.set_joints(saved, couple=False)


def _slide_segment(world, wps: list[dict], name: str = "slide") -> dict[str, Any]:
    """A push as a segment (its verified waypoints), so that ``segments`` run home to lift."""
    states = [JointState.from_dict(w["joints"]) for w in wps]
    q = np.array([[s.as_map()[n] for n in world.arm_joint_names] for s in states])
    step = float(np.max(np.abs(np.diff(q, axis=0)))) if len(q) > 1 else 0.0
    return {"name": name, "success": True, "reason": "", "waypoints": [s.to_dict() for s in states],
            "planner": {"algorithm": "slide (verified Cartesian path, slide phase)", "max_joint_step": step,
                        "success": True, "reason": ""}}
