"""The two halves of one slide trial: a verified arm path, then a push in pybullet dynamics.

:func:`plan_path` (kinematic, method.md A8 steps 2-3): the hand moves rigidly from the adapted
contact pose to a target; the motion is cut into steps of at most ``step_length`` / ``step_angle``
(Part C item 8: 1 cm, 5 deg), each step's palm pose gets a verified arm IK (FK within 5 mm / 3 deg,
limits, no arm-table collision), the object is carried along kinematically to check that a
finger still touches it, and the path is rejected if any joint moves more than
``max_joint_step`` (0.1 rad) between steps or finger contact is lost.

:func:`push` (dynamics, Part C item 7 validation mode): on a fresh physics state, the object
rests at its pose and a free, rigid copy of the hand (:class:`~pregrasp_cli.sim.free_hand.FreeHand`,
joints frozen at the adapted preshape: :data:`RIGID_HAND`) is moved along the palm poses of the
verified path by a force-limited constraint at 240 Hz with 50 solver iterations; the object moves
only through contact forces (nothing attaches it, nothing teleports it). The hand presses with a controlled normal force: the constraint's target lies
:data:`PRESS_DEPTH` into the object along the mean contact normal and its force limit is
``F_n = max(MIN_PRESS, PRESS_MARGIN * mu_t m g / (mu_h - mu_t))`` (from the drag condition
``mu_h F_n > mu_t (F_n + m g)``; with ``mu_h <= mu_t`` no force drags the object and
:data:`MIN_PRESS` is used, so the object stays behind). Hand gravity is compensated. The press
is from above (world -z) when any finger touches the top (contact normal z >= 0.5), at a depth of
half the object's height (at most :data:`PRESS_DEPTH`, so a 1.2 mm CD is not pressed into the
table), else a side push :data:`PRESS_DEPTH_SIDE` deep; the initial finger gap is added. The free
hand does not collide with table, floor or pedestal (the kinematic path already keeps the robot
clear of them; a finger scraping the table would take the press off the object). The push starts
gently: the object is raised until its collision shape rests on the table (:func:`rest_on_table`),
the hand starts backed off from any penetration of the adapted pose, a press from above builds up
over the settle, a side push only touches then and presses over the first :data:`SIDE_RAMP` s, and
the hand accelerates at :data:`ACCEL` (:func:`schedule`). Contacts and
constraints use an error reduction of :data:`ERP`, and contact means a finger link within 2 mm
(Part C item 3) at the waypoint's tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.geometry import invert, matrix_to_pose, pose_to_matrix, rotation_angle
from pregrasp_cli.model import JointState, ManipulationConstraints, Pose

DT = 1.0 / 240.0  # s, the physics step (Part C item 7)
SPEED = 0.3  # m/s of the hand along the path
TURN_RATE = 1.5  # rad/s
ACCEL = 0.4  # m/s^2: start and stop ramps (a 1 kg hand under a 1 N limit lagged 5 cm at a step in speed)
SETTLE = 0.1  # s of pressing before the motion
SIDE_RAMP = 0.3  # s of motion over which a side push's press builds up (see push)
PRESS_RAMP = 0.6  # share of SETTLE over which the press offset grows from 0 to its depth
HOLD = 0.05  # s of pressing after the motion
REST = 0.15  # s for the released object to come to rest
PRESS_DEPTH = 0.02  # m: constraint target offset into the object for a press from above
MIN_PRESS_DEPTH = 0.0005  # m
PRESS_DEPTH_SIDE = 0.004  # m: the same for a side push (the object moves along it)
MIN_PRESS = 1.0  # N
HAND_MASS_SCALE = 1.0  # the free hand's inertia scale (see FreeHand); 0.1 tracked closer but dragged worse (measured)
#: The pushing hand is rigid: its joints are frozen at the adapted configuration (``FreeHand(rigid=True)``).
#: The hand keeps its preshape while it pushes, as a position-held hand would (its 20 N m joint motors
#: against push forces of at most 60 N). Measured with ``bench_slide.py --workers 1``: 140 of 144 both
#: ways (rigid: stapler 16 and water jug 16 of 18; jointed: 18 and 14), median slide 0.35 s rigid
#: against 0.61 s jointed (a push step costs about 0.44 ms with the 24 joints, much less without).
RIGID_HAND = True
MAX_PRESS = 60.0  # N
PRESS_MARGIN = 3.0
ERP = 0.8  # contact and constraint error reduction: at pybullet's default 0.2 a thin object dragged under a
# pressing finger sinks into the table by the press depth (measured: 8 mm for a CD at 8 mm depth; 1.5 mm at 0.8)
CONTACT_EVERY = 4  # ticks between contact samples
IK_TRIES = 2  # the first from the previous step's joints; a random restart rarely keeps continuity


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


def motions(pivot, shift, yaw: float, constraints: ManipulationConstraints, *, base_xy=None,
            follow: float = 0.0) -> list[np.ndarray]:
    """The (4, 4) world motions of the interpolated hand poses, k = 1..n (the last is the whole motion).

    Without ``base_xy`` the pivot (3,) moves on a straight line by ``shift`` (3,) while the hand
    turns by ``yaw`` about it. With ``base_xy`` (2,) (the robot base axis) the pivot's position is
    interpolated in polar coordinates about that axis, so the path arcs round the base (the arm
    cannot reach low near its own base) instead of cutting across; the hand then turns by
    ``yaw + follow * dtheta``, ``dtheta`` being the angle swept about the base. Steps are at most
    ``step_length`` long and ``step_angle`` in yaw.
    """
    pivot, shift = np.asarray(pivot, float), np.asarray(shift, float)
    if base_xy is None:
        dist, turn = float(np.linalg.norm(shift)), yaw
        polar = None
    else:
        b = np.asarray(base_xy, float)[:2]
        u0, u1 = pivot[:2] - b, pivot[:2] + shift[:2] - b
        r0, r1 = float(np.hypot(*u0)), float(np.hypot(*u1))
        a0 = math.atan2(u0[1], u0[0])
        da = (math.atan2(u1[1], u1[0]) - a0 + math.pi) % (2 * math.pi) - math.pi
        dist = math.hypot(r1 - r0, max(r0, r1) * da)  # an upper bound of every step's length
        turn = yaw + follow * da
        polar = (b, r0, r1, a0, da)
    n = max(1, math.ceil(dist / constraints.step_length - 1e-9), math.ceil(abs(turn) / constraints.step_angle - 1e-9))
    out = []
    for k in range(1, n + 1):
        s = k / n
        if polar is None:
            d = s * shift
        else:
            b, r0, r1, a0, da = polar
            r, a = r0 + s * (r1 - r0), a0 + s * da
            d = np.array([b[0] + r * math.cos(a) - pivot[0], b[1] + r * math.sin(a) - pivot[1], s * shift[2]])
        out.append(yaw_about(pivot, s * turn, d))
    return out


def plan_path(world, body: int, T_world_object: np.ndarray, arm_start: JointState, finger_links: list[str],
              steps: list[np.ndarray], constraints: ManipulationConstraints, rng_seed: int = 0,
              contact_tol: float = constants.CONTACT_DISTANCE) -> ArmPath:
    """Verify the arm path carrying the hand (and, kinematically, the object) by the world motions ``steps``.

    ``steps`` ((4, 4) each, from :func:`motions`) move the initial palm and object poses to the
    k-th interpolated pose. The robot must be at the adapted contact configuration (arm
    ``arm_start``, hand as adapted). The robot and object are put back afterwards.
    """
    palm = world.hand.palm_link
    T_palm0 = world.link_pose(palm)
    n = len(steps)
    out = ArmPath(False, "", [T_palm0], [arm_start], [T_world_object.copy()])
    prev = np.array(arm_start.positions)
    saved = world.get_joints(world.arm_joint_names)
    try:
        if n > 4:  # cheap rejection first: the end pose must be reachable at all
            end = world.arm_ik(palm, steps[-1] @ T_palm0, seed=arm_start, max_tries=IK_TRIES + 1, rng=rng_seed,
                               fail_fast=True)
            if not end.success:
                out.reason = f"end pose: arm IK failed ({end.reason})"
                return out
            world.set_joints(arm_start, couple=False)
        for k, M in enumerate(steps, start=1):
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
            tol = contact_tol + res.position_error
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


def pushing_hand(rigid: bool) -> str:
    """The plan's ``slide.pushing_hand`` for a push with ``rigid``: ``"rigid"`` or ``"jointed"``."""
    return "rigid" if rigid else "jointed"


def pushed_rigid(section: dict) -> bool:
    """Whether a slide section's pushes ran with the rigid hand (sections without ``pushing_hand`` predate
    it: their pushes were jointed)."""
    return section.get("pushing_hand", pushing_hand(False)) == pushing_hand(True)


def press_force(mu_hand: float, mu_table: float, mass: float, g: float = 9.81) -> float:
    """The normal force (N) the hand presses with (see the module docstring)."""
    if mu_hand <= mu_table:
        return MIN_PRESS
    f = PRESS_MARGIN * mu_table * mass * g / (mu_hand - mu_table)
    return float(np.clip(f, MIN_PRESS, MAX_PRESS))


def schedule(palm_poses: list[np.ndarray], start: float = 0.0) -> list[float]:
    """Arrival time (s) of each palm pose, the first at ``start``; whole time steps.

    The hand moves at SPEED / TURN_RATE (whichever is slower per step), starting and stopping with
    an acceleration of at most :data:`ACCEL` (a trapezoidal profile over the whole path), so that
    the force-limited free hand can follow the commanded path.
    """
    nominal = [0.0]  # cumulative time at full speed
    for a, b in zip(palm_poses, palm_poses[1:]):
        d = float(np.linalg.norm(b[:3, 3] - a[:3, 3]))
        ang = rotation_angle(a[:3, :3], b[:3, :3])
        nominal.append(nominal[-1] + max(d / SPEED, ang / TURN_RATE))
    total = SPEED * nominal[-1]  # the path's length in speed-equivalent metres
    ticks = [int(round(start / DT))]
    prev = 0.0
    for tn in nominal[1:]:
        t = _trapezoid_time(SPEED * tn, total)
        ticks.append(ticks[-1] + max(1, math.ceil((t - prev) / DT - 1e-6)))
        prev = (ticks[-1] - ticks[0]) * DT
    return [n * DT for n in ticks]


def _trapezoid_time(s: float, total: float, v: float = SPEED, a: float | None = None) -> float:
    """Time (s) to cover ``s`` of a path of length ``total`` from rest to rest at speed ``v``, acceleration ``a``."""
    a = ACCEL if a is None else a
    ramp = v * v / (2.0 * a)
    if total < 2.0 * ramp:  # a triangle: accelerate to the middle, then brake
        half = total / 2.0
        if s <= half:
            return math.sqrt(2.0 * s / a)
        return 2.0 * math.sqrt(2.0 * half / a) - math.sqrt(2.0 * max(0.0, total - s) / a)
    if s <= ramp:
        return math.sqrt(2.0 * s / a)
    cruise = (total - 2.0 * ramp) / v
    if s <= total - ramp:
        return v / a + (s - ramp) / v
    return 2.0 * v / a + cruise - math.sqrt(2.0 * max(0.0, total - s) / a)


def _rotvec(R: np.ndarray) -> np.ndarray:
    """(3,) rotation vector of the (3, 3) rotation ``R`` (angles below pi)."""
    ang = math.acos(max(-1.0, min(1.0, (float(np.trace(R)) - 1.0) / 2.0)))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w * (0.5 if ang < 1e-9 else ang / (2.0 * math.sin(ang)))


def _rodrigues(v: np.ndarray) -> np.ndarray:
    ang = float(np.linalg.norm(v))
    if ang < 1e-12:
        return np.eye(3)
    k = v / ang
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(ang) * K + (1.0 - math.cos(ang)) * (K @ K)


def _interp(a: np.ndarray, b: np.ndarray, s: float, rel: np.ndarray | None = None) -> np.ndarray:
    """Pose between (4, 4) ``a`` and ``b``: linear position, rotation by the scaled relative rotation vector."""
    rel = _rotvec(a[:3, :3].T @ b[:3, :3]) if rel is None else rel
    T = np.eye(4)
    T[:3, :3] = a[:3, :3] @ _rodrigues(s * rel)
    T[:3, 3] = (1 - s) * a[:3, 3] + s * b[:3, 3]
    return T


def press_direction(normals, min_up: float = 0.5) -> np.ndarray:
    """(3,) unit press direction from contact normals (k, 3) pointing from the object to the fingers.

    Any contact on top (normal z >= ``min_up``) makes it a press from above (world -z): the fingers
    drag the object by friction. Otherwise it is a side push against the mean horizontal normal.
    """
    n = np.asarray(normals, float).reshape(-1, 3)
    if len(n) == 0 or np.any(n[:, 2] >= min_up):
        return np.array([0.0, 0.0, -1.0])
    m = -n.mean(axis=0)
    m[2] = 0.0
    norm = float(np.linalg.norm(m))
    return m / norm if norm > 1e-9 else np.array([0.0, 0.0, -1.0])


def push(world, mesh, mass: float, T_world_object: np.ndarray, palm_poses: list[np.ndarray],
         times: list[float], hand_joints: dict[str, float], press_dir, *, friction: float | None = None,
         extend=None, max_extensions: int = 2, gap: float = 0.0, backoff: float = 0.0,
         rigid: bool = RIGID_HAND) -> dict:
    """Simulate the hand pushing the object along ``palm_poses`` (commanded at ``times``).

    ``world`` is reset first, without its robot (a fresh physics state: the push depends on its
    arguments alone, and a replay on a new World repeats it exactly). ``press_dir`` (3,) is the unit
    direction of the press (into the object); ``gap`` (m) is the fingers' distance to the object at the start
    pose, added to the press depth so that they close it; ``backoff`` (m) is how deep the fingers
    penetrate the object there: the hand starts that far back along ``press_dir`` (a hand placed
    inside the object kicks it away as the contact resolves). The press then builds up over
    :data:`PRESS_RAMP` of :data:`SETTLE`. ``rigid``: the hand's joints frozen at ``hand_joints``
    (:data:`RIGID_HAND`; a plan records it as ``slide.pushing_hand``). ``extend``, if given, is called
    at the end of the motion with the simulated object pose (4, 4) and the current time, while the hand still presses; it
    returns ``(palm_poses, times)`` (absolute times, multiples of the time step) of a verified
    correction to follow, or None (at most ``max_extensions`` times). Returns ``object_poses``
    ((4, 4) at each waypoint), ``hand_poses`` (simulated palm (4, 4) at each waypoint), ``contact``
    (bool per waypoint: a finger link within 2 mm), ``times`` (every waypoint's, corrections
    included), ``contact_fraction_ticks``, ``normal_force`` (mean N while touching), ``press``
    (N), ``extensions``, ``T_final``.
    """
    from pregrasp_cli.sim.free_hand import FreeHand, stiff_contacts

    # every push on a reset client (2.7 ms without the robot): a World merely emptied of an earlier push's
    # bodies keeps its broadphase pair cache, whose order (deterministicOverlappingPairs is off) depends on
    # the earlier pushes: the ruler's replays of such pushes were 8-100 mm off, on a reset client 0
    world.reset_simulation(robot=False)
    stiff_contacts(world, ERP)
    body = world.add_object(mesh, mass, T_world_object, friction=friction, visual=False)
    rest_on_table(world, body, T_world_object)
    # the free hand stands for a hand held by the arm, so it has no weight: the client's gravity is off and
    # the object's weight is applied as a force at its centre of mass every step (what gravity would apply:
    # the same force, so the same steps), rather than a force against gravity on each of the hand's 30 links
    world.set_gravity((0.0, 0.0, 0.0))
    weight = world.dynamics(body)["mass"] * np.asarray(world.scene.gravity, float)

    def step() -> None:
        world.apply_force(body, weight)
        world.step()

    fr = world.scene.friction
    g = float(np.linalg.norm(world.scene.gravity))
    f_n = press_force(fr.hand_object, fr.object_table, mass, g)
    palm, times = list(palm_poses), [float(t) for t in times]
    unit = np.asarray(press_dir, float) / max(np.linalg.norm(press_dir), 1e-12)
    back = -max(0.0, float(backoff)) * unit
    start = palm[0].copy()
    start[:3, 3] += back
    hand = FreeHand(world, start, hand_joints, max_force=f_n, mass_scale=HAND_MASS_SCALE, rigid=rigid)
    for other in (world.table, world.floor, world.pedestal):
        hand.ignore(other)
    finger_links = {n for n in hand.links if n != world.hand.palm_link and not n.startswith(("rh_forearm", "rh_wrist"))}
    if unit[2] < -0.5:  # from above: at most half the object's height, so a thin object is not pressed into the table
        height = float(np.ptp((T_world_object[:3, :3] @ np.asarray(mesh.vertices, float).T)[2]))
        press = (float(np.clip(0.5 * height, MIN_PRESS_DEPTH, PRESS_DEPTH)) + max(0.0, gap)) * unit
    else:
        press = (PRESS_DEPTH_SIDE + max(0.0, gap)) * unit
    rels = [_rotvec(a[:3, :3].T @ b[:3, :3]) for a, b in zip(palm, palm[1:])]
    # a side push only touches during the settle (any press there shoves the object off the fingers before the
    # motion starts); its press builds up over the first SIDE_RAMP s of the motion
    side = unit[2] >= -0.5
    settle_press = back if side else press
    side_ramp = SIDE_RAMP if side else 0.0
    n_settle = int(round(SETTLE / DT))
    n_ramp = max(1, int(round(PRESS_RAMP * n_settle)))
    for i in range(n_settle):  # the press builds up gently: a step to its full depth kicks the object away
        hand.command(palm[0], back + (settle_press - back) * min(1.0, (i + 1) / n_ramp))
        step()
    obj_poses, hand_poses, contact = [], [], []
    touching = samples = 0
    forces: list[float] = []

    def sample() -> bool:
        c = {k: v for k, v in hand.contact_links(body, constants.CONTACT_DISTANCE).items() if k in finger_links}
        if c:
            forces.append(sum(c.values()))
        return bool(c)

    def record() -> None:
        obj_poses.append(world.body_link_pose(body, -1))
        hand_poses.append(hand.palm_pose())
        contact.append(sample())

    record()
    tick, k, extensions = 0, 1, 0  # k: the next waypoint to reach
    while True:
        n_ticks = int(round(times[-1] / DT))
        while tick < n_ticks:
            tick += 1
            t = tick * DT
            seg = max(1, min(int(np.searchsorted(times, t - 1e-9, side="left")), len(times) - 1))
            span = max(times[seg] - times[seg - 1], 1e-12)
            s = min(1.0, max(0.0, (t - times[seg - 1]) / span))
            ramp = 1.0 if side_ramp <= 0 else min(1.0, t / side_ramp)
            hand.command(_interp(palm[seg - 1], palm[seg], s, rels[seg - 1]), settle_press + ramp * (press - settle_press))
            step()
            if tick % CONTACT_EVERY == 0:
                samples += 1
                touching += sample()
            while k < len(palm) and times[k] <= t + 1e-9:
                record()
                k += 1
        while k < len(palm):
            record()
            k += 1
        if extend is None or extensions >= max_extensions:
            break
        more = extend(world.body_link_pose(body, -1), times[-1])
        if not more or not more[0]:
            break
        extensions += 1
        rels += [_rotvec(a[:3, :3].T @ b[:3, :3]) for a, b in zip([palm[-1], *more[0][:-1]], more[0])]
        palm += list(more[0])
        times += [float(t) for t in more[1]]
    for _ in range(int(round(HOLD / DT))):
        hand.command(palm[-1], press)
        step()
    hand.release()
    for _ in range(int(round(REST / DT))):
        step()
    T_final = world.body_link_pose(body, -1)
    world.set_gravity()
    return {
        "object_poses": obj_poses,
        "hand_poses": hand_poses,
        "contact": contact,
        "times": times,
        "palm_poses": palm,
        "contact_fraction_ticks": touching / samples if samples else float(all(contact)),
        "normal_force": float(np.mean(forces)) if forces else 0.0,
        "press": f_n,
        "extensions": extensions,
        "T_final": T_final,
    }


def rest_on_table(world, body: int, T_world_object: np.ndarray) -> None:
    """Raise the new ``body`` (before any step) until its collision shape no longer sinks into the table.

    A convex decomposition reaches up to 2 mm below the mesh it approximates: placed by the mesh,
    the object sinks into the table that far, pops up several millimetres on the first steps and
    lands tilted and moved, kicked off the fingers before the push begins (measured on the water
    jug, the boxes and the stapler).
    """
    if world.table < 0:
        return
    depth = max([0.0] + [-c.distance for c in world.closest_points(body, world.table, 0.0)])
    if depth > 0.0:
        T = np.array(T_world_object, float)
        T[2, 3] += depth
        world.set_object_pose(body, T)


def pose_dict(T: np.ndarray) -> dict:
    return matrix_to_pose(T).to_dict()


def as_recorded(T: np.ndarray) -> np.ndarray:
    """(4, 4) ``T`` as a plan records it and ``verify`` reads it back: ``pose_dict(T)`` to a matrix again.

    The slide commands its push with these, so that the replay of the recorded poses is the same
    push: the quaternion round trip moves the last bits of a pose, and a push amplifies that to
    millimetres (a CD: 3.2 mm / 3.4 deg at its final pose).
    """
    return pose_to_matrix(Pose.from_dict(pose_dict(T)))


def hand_relative(T_world_palm: np.ndarray, T_world_object: np.ndarray) -> np.ndarray:
    """(4, 4) object pose in the palm frame."""
    return invert(T_world_palm) @ T_world_object
