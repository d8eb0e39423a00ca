"""The start configuration of a top drag: on the top, centred over the object (slide phase, method.md A8).

A hand pressing from above drags the object by friction at its finger contacts. Where those
contacts lie all on one side of the top, near its edge, the drag fails: the fingertips creep
towards the edge over a long drag and slide off it (or start on a rounded rim, whose tilted
normal leaves too little friction to pull), and the object stays behind. Measured on the cookie
tin (200 mm lid): the adapted lid press had its fingertips 40-75 mm from the lid centre towards the
robot; dragged 0.45 m it lost contact and ended 80 mm short of F, while the same configuration
moved 30 or 60 mm further onto the lid reached F. :func:`centre_press` shifts the hand
horizontally so that its top contacts lie about the object's centroid, with verified arm IK,
finger contact on top and no table collision; shorter shifts are tried when the full one fails.
:func:`lower_onto_top` puts a hand that hovers over the object (no finger touches it) down onto
its top, so that such a configuration is a top drag rather than no slide at all.
:func:`start_collision` says why the arm could not be at a push's start (the plan's arm path to
it would refuse it), so that no such push is simulated; :func:`end_collision` why it could not leave
a push's end, so that no such push is performed. :func:`press_configuration` is a top press
built without an adapt plan, for tests and benchmarks; :func:`finger_links` the links a slide's fingers
touch with.
"""

from __future__ import annotations

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.geometry import make_transform, matrix_to_pose, transform_points
from pregrasp_cli.model import JointState

MIN_UP = 0.5  # contact normal z from which a contact counts as on top (as slide_physics.press_direction)
OFF_CENTRE = 0.3  # the hand is moved when its top contacts' centre lies this share of the footprint's reach off
SHIFT_SCALES = (1.0, 0.75, 0.5)  # shares of the full shift tried in turn
ROUNDS = 3  # shifts at most, each from the contacts the last one left
CURL = 0.5  # rad knuckle flexion of the test press configuration
LF_CURL = 1.3  # rad: the little finger of the test press configuration is curled in (as in the flat templates)
MAX_EXTRA_DEPTH = 0.001  # m: a shifted configuration may penetrate the object at most this much deeper
RAISE = 0.03  # m: the shifted hand is lowered from this high above the adapted one ...
RAISE_STEP = 0.002  # m: ... in steps of this until a finger touches the top
LOWER = 0.1  # m: a hand hovering over the object is lowered at most this far onto its top
LOWER_SLACK = 0.01  # m: ... starting this much (the IK's position error and the contact tolerance) above the
# height at which its nearest link would first reach the object


def top_contact_offset(touching: dict, centroid_xy) -> np.ndarray | None:
    """(2,) horizontal offset from the mean top contact (normal z >= MIN_UP) to ``centroid_xy``, or None."""
    top = [np.asarray(c.position, float)[:2] for c in touching.values() if c.normal[2] >= MIN_UP]
    if not top:
        return None
    return np.asarray(centroid_xy, float)[:2] - np.mean(top, axis=0)


def _depth(world, body: int) -> float:
    return max([0.0] + [-c.distance for c in world.closest_points(world.robot, body, 0.0)])


def _share(world, body: int, links: list[str], c, verts) -> tuple[float, np.ndarray | None]:
    """How far the robot's mean top contact lies off the centroid ``c`` (3,), as a share of the footprint's
    reach in that direction (of world vertices ``verts``), and the (2,) offset; (inf, None) without one."""
    from pregrasp_cli.phases.slide_region import support_reach

    d = top_contact_offset(world.link_contacts(links, body), c[:2])
    if d is None:
        return float("inf"), None
    if float(np.linalg.norm(d)) < 1e-6:
        return 0.0, d
    return float(np.linalg.norm(d)) / max(support_reach(verts, c, -d), 1e-6), d


def _lowered(world, body: int, links: list[str], T_palm: np.ndarray, arm: JointState, depth0: float,
             rng_seed: int, high: float = RAISE, low: float = 0.0) -> bool:
    """Put the palm at ``T_palm`` raised by ``high`` (m), then lower it (down to ``low``) until a finger link
    touches the top.

    False (the robot anywhere) when arm IK fails, a link runs into the object deeper than ``depth0``
    plus :data:`MAX_EXTRA_DEPTH` (a thumb beside the rim) or the robot then collides with the table.
    """
    palm = world.hand.palm_link
    for h in np.arange(high, low - RAISE_STEP / 2, -RAISE_STEP):
        T = T_palm.copy()
        T[2, 3] += h
        if not world.arm_ik(palm, T, seed=arm, max_tries=3, rng=rng_seed, apply=True).success:
            return False
        if _depth(world, body) > depth0 + MAX_EXTRA_DEPTH:
            return False
        if any(v.normal[2] >= MIN_UP for v in world.link_contacts(links, body).values()):
            return not [x for x in world.robot_collisions(exclude=[body]) if x[1] in ("table", "floor", "pedestal")]
    return False


def centre_press(world, body: int, T_world_object: np.ndarray, mesh, joints: JointState, links: list[str],
                 *, rng_seed: int = 0) -> JointState:
    """``joints`` with the hand moved so that its top contacts lie about the object's centroid.

    The robot must be at ``joints`` (arm + hand). While the mean top contact (normal z >=
    :data:`MIN_UP`) lies more than :data:`OFF_CENTRE` of the footprint's reach from the centroid's
    vertical, the palm is moved horizontally by :data:`SHIFT_SCALES` of that offset in turn and
    lowered onto the top (:func:`_lowered`); the first that touches is kept, at most
    :data:`ROUNDS` times (a link that touches only once moved, like a curled little finger, sets the
    next offset). The most centred configuration found is returned if it is more centred than
    ``joints``, with the robot left at it; else ``joints``.
    """
    c = transform_points(T_world_object, np.asarray(mesh.centroid, float)[None])[0]
    verts = transform_points(T_world_object, mesh.vertices)
    share0, d = _share(world, body, links, c, verts)
    if d is None or share0 <= OFF_CENTRE:
        return joints
    depth0 = _depth(world, body)
    best, best_share, current = joints, share0, joints
    for _ in range(ROUNDS):
        world.set_joints(current)
        T_palm = world.link_pose(world.hand.palm_link)
        arm = world.get_joints(world.arm_joint_names)
        for s in SHIFT_SCALES:
            T = T_palm.copy()
            T[:2, 3] += s * d
            if _lowered(world, body, links, T, arm, depth0, rng_seed):
                break
            world.set_joints(current)
        else:
            break
        current = world.get_joints()
        share, d = _share(world, body, links, c, verts)
        if share < best_share:
            best, best_share = current, share
        if share <= OFF_CENTRE or d is None:
            break
    world.set_joints(best)
    return best


def lower_onto_top(world, body: int, links: list[str], *, rng_seed: int = 0) -> JointState | None:
    """The robot's configuration with the hand lowered (at most :data:`LOWER`) until a finger link touches the top.

    An adapted press from above can hover over a wide object (the cookie tin's lid press 26-96 mm
    above the lid: no finger touches it, and the slide had no top drag to try). None when no finger
    reaches the top without running into the object or the table (the robot is then back where it was).
    """
    start = world.get_joints()
    near = world.closest_points(world.robot, body, LOWER)
    if not near:  # no link within the lowering depth: none can reach the top
        return None
    # no link can touch before the hand has come down by its distance to the object (less the slack):
    # the steps above that are skipped (each an arm IK solve; most of rank_candidates' time on a CD)
    gap = max(0.0, min(c.distance for c in near) - LOWER_SLACK)
    high = -RAISE_STEP * np.floor(gap / RAISE_STEP + 1e-9)
    T = world.link_pose(world.hand.palm_link)
    arm = world.get_joints(world.arm_joint_names)
    if _lowered(world, body, links, T, arm, _depth(world, body), rng_seed, high=high, low=-LOWER):
        return world.get_joints()
    world.set_joints(start)
    return None


def start_collision(world, body: int, where: str = "start") -> str | None:
    """Why the arm's trajectory could not reach the robot's present configuration (a push's start), or None.

    The check of ``pregrasp plan``'s arm path to a push (``phases/trajectory.py``): the object may be
    penetrated by up to ``constants.CONTACT_END_TOLERANCE`` there, the table and the robot itself by
    ``constants.MAX_PENETRATION`` at most (finger on finger included). A push from a start beyond that
    would be simulated, and could even end in F, but no plan could take the arm there. ``where`` names
    the configuration in the reason (:func:`end_collision` checks a push's end with it).
    """
    names = world.driven_joint_names
    check = world.collision_fn(names, tol=constants.MAX_PENETRATION,
                               body_tol={body: constants.CONTACT_END_TOLERANCE, world.table: constants.MAX_PENETRATION})
    if not check(np.array(world.get_joints(names).positions)):
        return None
    others = [b for b in world.bodies() if b != body]
    inside = world.robot_collisions(exclude=others, tol=constants.CONTACT_END_TOLERANCE)  # the object alone
    if inside:
        link, _, depth = min(inside, key=lambda h: h[2])
        return f"its {where} penetrates the object by {-depth * 1000:.1f} mm (link {link})"
    hits = world.robot_collisions(exclude=[body])
    if hits:
        a, b, depth = hits[0]
        return f"its {where} collides: {a} with {b} ({-depth * 1000:.1f} mm)"
    return f"its {where} configuration is in collision"


def end_collision(world, body: int, joints: JointState, T_final: np.ndarray) -> str | None:
    """Why the arm's trajectory could not leave a push's end, or None: :func:`start_collision` with the
    robot at ``joints`` (the push's last waypoint) and the object at ``T_final`` (4, 4), where the push
    left it. The waypoint is the commanded palm pose; the force-limited hand that pushed may have stopped
    short of it, so that the commanded hand lies inside the object (Table 2's water jug 15: 12.5 mm).
    The World's joints and the object's pose are put back."""
    saved, pose = world.get_joints(), world.object_pose(body)
    try:
        world.set_object_pose(body, matrix_to_pose(T_final))
        world.set_joints(joints)
        return start_collision(world, body, where="end")
    finally:
        world.set_joints(saved)
        world.set_object_pose(body, pose)


def finger_links(world) -> list[str]:
    """Every robot link moved by a finger joint, plus the fingertip links."""
    out: list[str] = []
    for f in world.hand.fingers:
        out += [world.link_name(world.robot, world.joint_index[j]) for j in f.joints] + [f.tip_link]
    return list(dict.fromkeys(out))


def press_configuration(world, body: int, T_world_object: np.ndarray, mesh, *, rng_seed: int = 0) -> JointState | None:
    """A top-press contact configuration for tests and benchmarks without an adapt plan.

    Fingers bent by :data:`CURL` at the knuckles, the little finger curled by :data:`LF_CURL` (other joints 0), palm down, fingers pointing away from the base, palm centre
    over the object's top centre; the hand is lowered by 2 mm steps with verified arm IK until a
    finger link touches the top. Returns arm + hand joints, or None when unreachable.
    """
    from pregrasp_cli.geometry import palm_rotation_in_hand

    hand = world.hand
    verts = transform_points(T_world_object, mesh.vertices)
    top = float(verts[:, 2].max())
    c = transform_points(T_world_object, np.asarray(mesh.centroid)[None])[0]
    away = c[:2] - np.asarray(world.scene.robot.base_pose.position[:2])
    away = away / max(np.linalg.norm(away), 1e-9)
    R_wh = np.column_stack((np.cross([away[0], away[1], 0.0], [0.0, 0.0, -1.0]), [away[0], away[1], 0.0],
                            [0.0, 0.0, -1.0]))
    R = R_wh @ palm_rotation_in_hand(hand.approach_axis, hand.finger_axis)
    bent = {n: (CURL if n.endswith("J3") and not n.startswith("rh_TH") else 0.0) for n in world.hand_joint_names}
    bent.update({n: LF_CURL for n in ("rh_LFJ3", "rh_LFJ2", "rh_LFJ1") if n in bent})  # clear of the table
    world.set_joints(bent)
    from pregrasp_cli.phases.poses import arm_ready

    seed = arm_ready(world)
    world.set_joints(seed, couple=False)
    links = finger_links(world)
    # the finger pads' centre lies about 0.1 m along the fingers from the palm origin
    for h in np.arange(0.08, 0.0, -0.002):
        T = make_transform([0, 0, 0])
        T[:3, :3] = R
        T[:3, 3] = np.array([c[0], c[1], top + h]) - 0.10 * np.array([away[0], away[1], 0.0])
        res = world.arm_ik(hand.palm_link, T, seed=seed, max_tries=3, rng=rng_seed, apply=True)
        if not res.success:
            return None
        seed = res.joints
        if world.link_contacts(links, body):
            return world.get_joints()
    return None
