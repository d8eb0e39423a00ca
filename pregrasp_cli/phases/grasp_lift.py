"""The lift test in physics (issue "Phase 4: grasp"; pybullet-notes "Contact and friction").

From a fresh physics state (``World.reset_simulation`` and the object added again at its pose, so
the result depends on nothing tried before): the hand is set to the grasp configuration, the
fingers squeeze with bounded joint torques (position control towards a target beyond the contact
configuration, with a force limit = the torque bound), the hand is lifted by ``LIFT_HEIGHT``
along world z and held for ``HOLD_TIME``. By default (:data:`LIFTED_BY`) the hand alone is
simulated, its forearm carried by a stiff constraint along the lifted path, whose end the arm's IK
must reach (:func:`free_lift_path`, :func:`free_lift_once`); ``lifted_by="arm"`` simulates the
whole robot, the arm under position control between two IK solutions (:func:`lift_once`).
The test passes when, in the palm frame, the object's centre of mass moved less
than ``MAX_DISPLACEMENT`` and the object turned less than ``MAX_ROTATION`` from the end of the
squeeze to the end of the hold, and the object rose. A check every ``CHECK_EVERY`` steps of the lift
and hold ends the test, failed, as soon as the object slipped more than ``ABORT_DISPLACEMENT`` or
turned more than ``ABORT_ROTATION`` (twice the final bounds) in the hand.
During squeeze and lift the hand links and the object use anchored (static) friction
(:func:`grasp_contact_model`, ``sim/contact.py``); the friction coefficients stay the scene's, and
after the arm's lift the contact model is undone, so that the World's other users see the default one
(the free hand's lift leaves the World without the robot: its next user resets it).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pregrasp_cli.geometry import invert, outward, pose_to_matrix, rotation_angle
from pregrasp_cli.model import GraspType, JointState, Pose
from pregrasp_cli.sim import TIME_STEP
from pregrasp_cli.errors import HandError, InputError
from pregrasp_cli.sim.contact import contact_model, set_contact_model
from pregrasp_cli.sim.free_hand import FreeHand, hand_urdf_path
from pregrasp_cli.sim.world import COLLISION_MARGIN

LIFT_HEIGHT = 0.10  # m
HOLD_TIME = 1.0  # s
SQUEEZE_TIME = 0.5  # s (0.25 s left fingers still closing when the lift began; measured, see ANCHOR)
LIFT_TIME = 0.5  # s
MAX_DISPLACEMENT = 0.01  # m, of the object's centre of mass in the palm frame
#: The object's rotation in the palm frame may not exceed this either (rad): "stays within 1 cm of
#: its pose in the hand" is about its orientation too (a bat that swings 17 deg in the hand while
#: its centre of mass moves 7 mm is not held). 10 deg is the slide's up-axis tolerance.
MAX_ROTATION = float(np.radians(10.0))
FINGER_TORQUE = 0.8  # N m per hand joint (0.3-1.0 held in the measured prototype)
#: The grip strengths (``finger_torque`` values, N m) a sample is lift-tested with, in order, until
#: one holds: a grip that squeezes too hard can push the object out of the hand as surely as one
#: too weak lets it slip, and which one holds depends on the object and the grasp. Measured on the
#: 406 lifted samples of ``bench_grasp.py`` (24 trials, at 06cb594): the trials with a sample that
#: held at 0.8 alone: 19; at 0.5 alone: 17 (water jug 3 of 3 and ruler 2 against 1 and 1, food box
#: 0 against 3); at 1.0 or 1.5: 12; with 0.8, then 0.5: 22. The torque that held is recorded in
#: the plan's ``lift_test.finger_torque`` (``pregrasp verify`` replays with it).
GRIP_TORQUES = (FINGER_TORQUE, 0.5)
#: A third, gentler grip (N m) for objects of at most :data:`LIGHT_OBJECT_MASS` (:func:`grip_torques`):
#: 0.5 N m still pushes a 20 g ruler out of an edge pinch. ``bench_grasp.py`` ruler pose 1: 3885
#: samples without a lift that held at 0.8 then 0.5; its first edge pinch holds at 0.35 alone. For
#: every object the third grip made bench_grasp 23 of 24 (dictionary pose 1 holds at none of
#: 0.35-1.6 N m), but in Table 2 the book's extra lifts (it slips further at each softer grip) used
#: up its simulation budget before its fallbacks: 11 of 18 dictionaries against 15.
LIGHT_GRIP = 0.35
LIGHT_OBJECT_MASS = 0.1  # kg: the CD (16 g) and the ruler (20 g); the next bundled object is 0.3 kg
SQUEEZE = 1.5  # rad beyond the contact configuration, towards joints_closed (the motors stall on the object)
#: Shadow Hand E joint efforts (N m, sr_description) by joint-name suffix; fingers are 2 N m.
#: A hand joint's torque bound is ``finger_torque * effort / 2``: the thumb base is stronger than
#: a finger, its tip weaker, as on the real hand. The wrist holds its pose at its full effort.
SHADOW_EFFORT = {"THJ5": 5.0, "THJ4": 3.0, "THJ3": 2.0, "THJ2": 2.0, "THJ1": 1.0, "WRJ2": 10.0, "WRJ1": 30.0}
FINGER_EFFORT = 2.0


def torque_bounds(hand_joints, finger_torque: float) -> dict[str, float]:
    """Joint name -> force limit (N m) of its motor in the lift test (see :data:`SHADOW_EFFORT`)."""
    out = {}
    for n in hand_joints:
        short = n.split("_", 1)[-1]
        effort = SHADOW_EFFORT.get(short, FINGER_EFFORT)
        out[n] = effort if short.startswith("WR") else float(finger_torque) * effort / FINGER_EFFORT
    return out
ARM_FORCE = 500.0  # N m per arm joint
#: Horizontal moves (m) away from the arm's base axis tried with the 0.10 m rise, in order: straight
#: up first; where that is out of reach (an arm folded to reach close to its own base runs its elbow
#: into the joint limit after 7-8 cm), up and 5 cm away. The object rises LIFT_HEIGHT either way.
LIFT_AWAY = (0.0, 0.05)
#: Contact model during the lift (pregrasp_cli.sim.contact): anchored (static) friction on the hand
#: links and the object (coefficients unchanged); optional spinning friction (m) on the fingertips,
#: the soft-finger torsion of quality.py. Measured on 16 recorded lift candidates (bench_grasp
#: --max-level 1, commit e3b37c3): 3/16 held without anchors, 5/16 with, 8/16 with anchors and a
#: 0.5 s squeeze; tip spinning 0.002/0.004 m gave 8/16 and 3/16 (noise, not a gain), so it is off.
ANCHOR = True
TIP_SPINNING = 0.0
#: Lift profile: "linear" (constant velocity from the first step) or "smooth" (quintic, zero
#: velocity and acceleration at both ends).
LIFT_PROFILE = "linear"
CHECK_EVERY = 24  # steps between slip checks
#: The test stops early (and fails) at a check past either bound: a slip of twice MAX_DISPLACEMENT
#: or a turn of twice MAX_ROTATION, so a lift that leaves its pose that far on the way fails even if
#: it would settle back. Traced on 663 lifts of bench_grasp at ee122c8 (all 8 objects, 24-step checks,
#: the turn bound then MAX_ROTATION): of the 125 that held, the largest slip at a check was 18 mm (8 of
#: them passed 1 cm on the way and settled back below it, so 1 cm would be wrong) and the largest turn
#: 9.6 deg; stopping at the turn cut the steps after the squeeze from 92208 to 77088. The turn bound is
#: twice MAX_ROTATION since (7db760b): an edge pinch of the ruler with the thumb next to the table
#: edge (since reverted) turned past 10 deg during the lift and settled back within it.
ABORT_DISPLACEMENT = 2 * MAX_DISPLACEMENT
ABORT_ROTATION = 2 * MAX_ROTATION
#: How the lift test carries the hand, recorded as ``lift_test.lifted_by`` (``pregrasp verify``
#: replays with it; plans without it were lifted by the arm): "free hand" (:func:`free_lift_once`:
#: the hand alone, carried by a constraint along the lifted path, which the arm's IK checks) or
#: "arm" (:func:`lift_once`: the whole robot, its arm joints under position control). The arm's 7
#: jointed links cost a step 0.88-0.91 ms against 0.69-0.75 ms for the hand alone, in contact (food
#: box and stapler grasps). Measured with both (bench_grasp, 24 trials): 23 of 24 each, median grasp
#: phase 7.2 s by the arm, 6.35 s by the free hand; Table 2's pre-grasp trials 139 and 140 of 144.
LIFTED_BY = "free hand"
LIFT_MODES = ("free hand", "arm")
HAND_LIFT_FORCE = 2000.0  # N: the force limit of the constraint carrying the free hand


@dataclass(frozen=True)
class LiftResult:
    """Outcome of :func:`lift_test` (displacements in metres / radians)."""

    passed: bool
    object_displacement: float
    object_rotation: float
    object_rise: float
    hand_rise: float
    finger_torque: float
    reason: str
    lift_away: float = 0.0  # m: the commanded horizontal move away from the base axis (LIFT_AWAY)
    lifted_by: str = "arm"  # LIFT_MODES

    def to_dict(self) -> dict:
        return {"passed": self.passed, "object_displacement": self.object_displacement,
                "object_rotation": self.object_rotation, "object_rise": self.object_rise,
                "hand_rise": self.hand_rise, "finger_torque": self.finger_torque,
                "lift_height": LIFT_HEIGHT, "hold_time": HOLD_TIME, "max_displacement": MAX_DISPLACEMENT,
                "max_rotation": MAX_ROTATION, "lift_away": self.lift_away,
                "lifted_by": self.lifted_by,
                "reason": self.reason}


#: A failed lift that left the object this far behind (m, in the palm frame) never carried it: the
#: hand rose without it. A softer grip (:data:`GRIP_TORQUES`) is not tried then. Of the 387 lifts
#: that failed at 0.8 N m in ``bench_grasp.py`` (at 06cb594), 193 left the object 3 cm or more behind,
#: and none of those held at 0.5 N m; the 21 that did had slipped 0.025 m or less, or turned.
LEFT_BEHIND = 1.5 * ABORT_DISPLACEMENT


def grip_torques(mass: float) -> tuple[float, ...]:
    """The grip strengths (N m) an object of ``mass`` kg is lift-tested with, in order: :data:`GRIP_TORQUES`,
    then :data:`LIGHT_GRIP` when it weighs at most :data:`LIGHT_OBJECT_MASS`."""
    return GRIP_TORQUES + ((LIGHT_GRIP,) if float(mass) <= LIGHT_OBJECT_MASS else ())


def softer_grip_may_hold(result: LiftResult) -> bool:
    """Whether a failed lift is worth repeating with a softer grip: its object slipped or turned in the
    hand (its centre of mass less than :data:`LEFT_BEHIND` from where the hand held it); not when it
    stayed behind, nor when the lifted pose was unreachable (no displacement: NaN)."""
    return not result.passed and bool(result.object_displacement < LEFT_BEHIND)


def squeeze_targets(grasp: GraspType, joints: JointState, hand_joints, fingers=(),
                    upside_down: bool = False) -> dict[str, float]:
    """Hand joint targets ``SQUEEZE`` rad beyond the grasp joints, along open -> closed; the joints
    of digits outside ``grasp.squeeze`` (when it names any; ``fingers``: the hand's FingerSpecs)
    hold the grasp configuration. ``upside_down`` (the thumb on top, :func:`thumb_on_top`): every
    digit squeezes (the fingers under an overhang push it up, the thumb presses on its top)."""
    q = joints.as_map()
    q_open, q_closed = grasp.joints_open.as_map(), grasp.joints_closed.as_map()
    named = set() if upside_down else set(grasp.squeeze)
    held = {j for f in fingers if named and f.name not in named for j in f.joints}
    out = {}
    for n in hand_joints:
        direction = 0.0 if n in held else np.sign(q_closed.get(n, q[n]) - q_open.get(n, q[n]))
        out[n] = q[n] + SQUEEZE * direction
    return out


def thumb_on_top(world, fingers) -> bool:
    """Whether the thumb's tip lies above the other tips, the line between them within 45 deg of
    vertical (a hand turned thumb up: its fingers are the digits under the object)."""
    tips = world.tip_positions()
    thumb = next((f.name for f in fingers if f.role == "thumb"), None)
    others = [p for n, p in tips.items() if n != thumb]
    if thumb not in tips or not others:  # a hand without a thumb, or a thumb alone
        return False
    d = np.mean(others, axis=0) - tips[thumb]
    return bool(-d[2] > np.cos(np.radians(45.0)) * np.linalg.norm(d))


def hand_links(world) -> list[int]:
    """Link ids of the World's hand: the mount link and everything below it."""
    p, robot = world._p, world.robot
    mount = world.link_id(world.hand.mount_link)
    out = {mount}
    for j in range(p.getNumJoints(robot)):  # pybullet lists parents before children
        if p.getJointInfo(robot, j)[16] in out:
            out.add(j)
    return sorted(out)


def lift_profile(a: float, profile: str = "linear") -> float:
    """Fraction of the lift done at time fraction ``a`` in [0, 1] (linear or quintic smoothstep)."""
    a = min(max(float(a), 0.0), 1.0)
    if profile == "smooth":
        return a * a * a * (10.0 - 15.0 * a + 6.0 * a * a)
    return a


def grasp_contact_model(world, body: int, *, hand=None, anchor: bool | None = None,
                        tip_spinning: float | None = None):
    """Apply the lift's contact model to hand links and object ``body``; returns an undo callable.

    The hand is the World's robot's (:func:`hand_links`), or ``hand``, a
    :class:`~pregrasp_cli.sim.free_hand.FreeHand` (every link of it)."""
    anchor = ANCHOR if anchor is None else anchor
    tip_spinning = TIP_SPINNING if tip_spinning is None else tip_spinning
    if hand is None:
        robot, links = world.robot, hand_links(world)
        tips = [world.link_id(f.tip_link) for f in world.hand.fingers]
    else:
        robot, links = hand.body, sorted(hand.links.values())
        tips = [hand.links[f.tip_link] for f in world.hand.fingers]
    before = {(robot, k): contact_model(world, robot, k)["spinning"] for k in tips}
    before[(body, -1)] = contact_model(world, body, -1)["spinning"]
    set_contact_model(world, robot, links, anchor=anchor)
    set_contact_model(world, body, [-1], anchor=anchor)
    if tip_spinning > 0:
        set_contact_model(world, robot, tips, anchor=anchor, spinning=tip_spinning)

    def undo() -> None:
        set_contact_model(world, robot, links, anchor=False)
        for (b, k), spin in before.items():
            set_contact_model(world, b, [k], anchor=False, spinning=spin)
    return undo


#: Object shifts (m, world) of the repeated lifts: a lift held by luck is not a grasp. One lift
#: is chaotic near the slip limit: the bundled bat's grasp slipped 5.9 mm, and 14.2 mm after a
#: 1e-17 change of its quaternion (a plan file's round trip), so ``pregrasp verify`` could not
#: reproduce it. The test passes only when every shifted lift holds; the worst one is reported.
PROBES = ((0.0, 0.0, 0.0), (1e-4, 0.0, 0.0), (0.0, 1e-4, 0.0), (-1e-4, 0.0, 0.0), (0.0, -1e-4, 0.0))


def default_carrier(world) -> str:
    """:data:`LIFTED_BY`, or ``"arm"`` when the World's hand has no stand-alone URDF to simulate alone
    (:func:`~pregrasp_cli.sim.free_hand.hand_urdf_path`: the bundled hands have one)."""
    try:
        hand_urdf_path(world)
    except HandError:
        return "arm"
    return LIFTED_BY


def lift_test(world, obj, object_pose: Pose, grasp: GraspType, joints: JointState, *,
              finger_torque: float = FINGER_TORQUE, seed: int = 0, lifted_by: str | None = None,
              kinematics=None) -> LiftResult:
    """One lift at ``object_pose`` shifted by each of :data:`PROBES`; passes when every run holds.
    Returns the first failing run, else the one that moved the object most.

    ``lifted_by`` (default :func:`default_carrier`): ``"free hand"`` (:func:`free_lift_once`, after the
    lifted pose is checked by the arm's IK once, :func:`free_lift_path`) or ``"arm"`` (:func:`lift_once`).
    ``kinematics``: a World with this robot loaded, for the free hand's :func:`free_lift_path` (its joints
    are put back after), so that ``world`` need not load the robot (default: ``world``, reset first).
    """
    lifted_by = default_carrier(world) if lifted_by is None else lifted_by
    if lifted_by not in LIFT_MODES:
        raise InputError(f"must be one of {', '.join(LIFT_MODES)}, got {lifted_by!r}", field="lift_test.lifted_by")
    if lifted_by == "arm":
        def run(shift):
            return lift_once(world, obj, object_pose, grasp, joints, finger_torque=finger_torque, seed=seed,
                             shift=shift)
    else:
        path = free_lift_path(world, grasp, joints, seed=seed, kinematics=kinematics)
        if isinstance(path, LiftResult):
            return dataclasses.replace(path, finger_torque=float(finger_torque), lifted_by=lifted_by)

        def run(shift):
            return free_lift_once(world, obj, object_pose, path, finger_torque=finger_torque, shift=shift)
    worst = None
    for shift in PROBES:
        r = run(shift)
        if not r.passed:
            return r
        if worst is None or r.object_displacement > worst.object_displacement:
            worst = r
    return worst


def unreachable(ik, finger_torque: float) -> LiftResult:
    """The failed lift of a grasp whose lifted pose the arm's IK (``ik``) does not reach."""
    return LiftResult(False, float("nan"), float("nan"), 0.0, 0.0, float(finger_torque),
                      f"lifted pose unreachable: {ik.reason}")


def lifted_palm(world, joints: JointState, *, seed: int = 0):
    """The palm's pose with the robot at ``joints`` (set there), and lifted: ``LIFT_HEIGHT`` up and the
    first of :data:`LIFT_AWAY` away from the arm's base axis that the arm's IK reaches. Returns
    ``(T_palm0, T_lift, ik, lift_away)``; ``ik.success`` is False when none is reached."""
    palm, arm = world.hand.palm_link, world.arm_joint_names
    q = joints.as_map()
    T_palm0 = world.link_pose(palm)
    away = outward(world.scene.robot.base_pose.position, T_palm0[:3, 3])  # from the arm's base axis to the palm
    for shift_away in LIFT_AWAY:
        T_lift = T_palm0.copy()
        T_lift[:2, 3] += shift_away * away
        T_lift[2, 3] += LIFT_HEIGHT
        ik = world.arm_ik(palm, T_lift, seed=JointState(tuple(arm), tuple(q[n] for n in arm)), max_tries=4, rng=seed)
        if ik.success:
            break
    return T_palm0, T_lift, ik, shift_away


def lift_once(world, obj, object_pose: Pose, grasp: GraspType, joints: JointState, *,
              finger_torque: float = FINGER_TORQUE, seed: int = 0, shift=(0.0, 0.0, 0.0)) -> LiftResult:
    """One lift of one grasp on ``world`` (its simulation is reset first), the object moved by
    ``shift`` (3,) m from ``object_pose``.

    Parameters
    ----------
    world : pregrasp_cli.sim.World
        The World; emptied and rebuilt, then left with the robot and the object after the lift.
    obj : pregrasp_cli.assets.LoadedObject
        The object (mesh, mass, friction).
    object_pose : Pose
        The object's pose when grasped.
    grasp : GraspType
        The template (for the squeeze direction).
    joints : JointState
        Arm and hand joints of the grasp.
    finger_torque : float
        Force limit (N m) of every hand joint motor.
    seed : int
        Seed of the IK restarts for the lifted pose.

    Always on a fresh simulation: a restored snapshot keeps the motors' last targets and forces, so
    a lift from one would depend on what ran before it (and differ from ``pregrasp verify``'s).
    """
    world.reset_simulation()
    world.stats["lift_runs"] += 1  # simulated lifts (each shifted replica counts), beside steps and resets
    body = world.add_object(obj.mesh, obj.spec.mass, object_pose, name=obj.name, friction=obj.spec.friction,
                            visual=False)
    if any(shift):
        world.set_object_pose(body, Pose(tuple(np.add(object_pose.position, shift)), object_pose.quat_xyzw))
    world.set_joints(joints)
    q = joints.as_map()
    q_arm0 = {n: q[n] for n in world.arm_joint_names}
    T_palm0, T_lift, ik, shift_away = lifted_palm(world, joints, seed=seed)
    if not ik.success:
        return unreachable(ik, finger_torque)
    q_arm1 = ik.joints.as_map()
    world.set_joints(joints)
    undo = grasp_contact_model(world, body)
    try:
        r = _squeeze_and_lift(world, body, grasp, joints, q_arm0, q_arm1, T_palm0, finger_torque)
    finally:
        undo()
    return dataclasses.replace(r, lift_away=float(shift_away))


@dataclass(frozen=True)
class FreeLiftPath:
    """What a free-hand lift (:func:`free_lift_once`) needs from the robot, worked out once per lift
    test on the robot at the grasp joints (:func:`free_lift_path`)."""

    T_palm0: np.ndarray  # (4, 4) world pose of the palm at the grasp
    T_lift: np.ndarray  # (4, 4) the lifted palm pose, reachable by the arm
    lift_away: float  # m, the horizontal move of LIFT_AWAY that reached it
    hand_joints: dict  # hand joint name -> rad at the grasp (couplings applied)
    squeeze: dict  # hand joint name -> rad: the squeeze targets (couplings applied)
    excluded: tuple  # (link name, link name) pairs the robot never lets collide


def free_lift_path(world, grasp: GraspType, joints: JointState, *, seed: int = 0,
                   kinematics=None) -> FreeLiftPath | LiftResult:
    """The palm at the grasp and lifted (by the arm's IK, from the arm at ``joints``, first of
    :data:`LIFT_AWAY` that it reaches), the squeeze targets and the robot's excluded self-collision
    pairs; a failed :class:`LiftResult` when no lifted pose is reachable. Worked out on ``kinematics``
    (a World with the robot; its joints are put back), else on ``world`` after a reset of its simulation:
    forward and inverse kinematics depend on the joints alone, so both give the same path."""
    if kinematics is None:
        world.reset_simulation()
        return _free_lift_path(world, grasp, joints, seed)
    saved = kinematics.get_joints()
    try:
        return _free_lift_path(kinematics, grasp, joints, seed)
    finally:
        kinematics.set_joints(saved, couple=False)


def _free_lift_path(world, grasp: GraspType, joints: JointState, seed: int) -> FreeLiftPath | LiftResult:
    world.set_joints(joints)
    hand = world.hand_joint_names
    T_palm0, T_lift, ik, shift_away = lifted_palm(world, joints, seed=seed)
    if not ik.success:
        return unreachable(ik, FINGER_TORQUE)
    fingers = world.hand.fingers
    now = world.get_joints().as_map()
    squeeze = world.couple(squeeze_targets(grasp, joints, hand, fingers, upside_down=thumb_on_top(world, fingers)))
    robot = world.robot
    excluded = tuple(sorted((world.link_name(robot, a), world.link_name(robot, b)) for a, b in world.disabled_pairs))
    return FreeLiftPath(T_palm0, T_lift, float(shift_away), {n: now[n] for n in hand}, squeeze, excluded)


def free_lift_once(world, obj, object_pose: Pose, path: FreeLiftPath, *, finger_torque: float = FINGER_TORQUE,
                   shift=(0.0, 0.0, 0.0)) -> LiftResult:
    """One lift by the hand alone: the simulation reset without the robot, the object at ``object_pose``
    moved by ``shift`` (3,) m, the hand (:class:`~pregrasp_cli.sim.free_hand.FreeHand`, with the
    robot's self-collisions and collision margin) at the grasp, its forearm carried by a constraint
    of :data:`HAND_LIFT_FORCE` that holds the palm's pose and then moves it straight up to
    ``path.T_lift`` over ``LIFT_TIME``. The fingers squeeze and the hold is measured as in
    :func:`lift_once`; the arm's joints, held at ``ARM_FORCE`` there, are what the constraint stands
    for here. Their cost per step, measured: in the air 0.50 ms with the arm against 0.29 ms for the hand
    alone; grasping (food box, stapler) 0.88-0.91 against 0.69-0.75 ms. Gravity stays on: the
    constraint carries the hand's weight. The World is left without the robot."""
    world.reset_simulation(robot=False)
    world.stats["lift_runs"] += 1
    body = world.add_object(obj.mesh, obj.spec.mass, object_pose, name=obj.name, friction=obj.spec.friction,
                            visual=False)
    if any(shift):
        world.set_object_pose(body, Pose(tuple(np.add(object_pose.position, shift)), object_pose.quat_xyzw))
    hand = FreeHand(world, path.T_palm0, path.hand_joints, max_force=HAND_LIFT_FORCE,
                    self_collision=path.excluded, margin=COLLISION_MARGIN)
    grasp_contact_model(world, body, hand=hand)  # no undo: the next lift resets the simulation
    hand.drive(path.squeeze, torque_bounds(path.squeeze, finger_torque))
    rise = path.T_lift[:3, 3] - path.T_palm0[:3, 3]

    def move(a: float) -> None:
        T = path.T_palm0.copy()
        T[:3, 3] += a * rise
        hand.command(T)
    r = _lift_and_hold(world, body, hand.palm_pose, move, path.T_palm0, finger_torque)
    return dataclasses.replace(r, lift_away=path.lift_away, lifted_by="free hand")


def _squeeze_and_lift(world, body, grasp, joints, q_arm0, q_arm1, T_palm0, finger_torque) -> LiftResult:
    """The dynamic part of :func:`lift_once` (robot at the grasp, contact model set)."""
    palm = world.hand.palm_link
    arm, hand = world.arm_joint_names, world.hand_joint_names
    world.drive_joints(q_arm0, ARM_FORCE)
    fingers = world.hand.fingers
    targets = squeeze_targets(grasp, joints, hand, fingers, upside_down=thumb_on_top(world, fingers))
    world.drive_joints(targets, torque_bounds(hand, finger_torque))

    def move(a: float) -> None:
        world.drive_joints({n: (1 - a) * q_arm0[n] + a * q_arm1[n] for n in arm}, ARM_FORCE)
    return _lift_and_hold(world, body, lambda: world.link_pose(palm), move, T_palm0, finger_torque)


def _lift_and_hold(world, body, palm_pose, move, T_palm0, finger_torque) -> LiftResult:
    """Squeeze (the hand's motors already set), then lift (``move(a)``: the hand's lift command at
    fraction ``a`` of it) and hold, checking the object's pose in the palm (``palm_pose()``: (4, 4))."""
    world.step(int(round(SQUEEZE_TIME / TIME_STEP)))
    T_obj_start = pose_to_matrix(world.object_pose(body))
    T_palm_obj0 = invert(palm_pose()) @ T_obj_start
    n_lift = int(round(LIFT_TIME / TIME_STEP))
    n_hold = int(round(HOLD_TIME / TIME_STEP))

    com = np.r_[world.objects[body].T_link_com[:3, 3], 1.0]  # centre of mass, object frame
    com0 = (T_palm_obj0 @ com)[:3]

    def left_its_pose() -> bool:
        T = invert(palm_pose()) @ pose_to_matrix(world.object_pose(body))
        return (float(np.linalg.norm((T @ com)[:3] - com0)) > ABORT_DISPLACEMENT
                or float(rotation_angle(T[:3, :3], T_palm_obj0[:3, :3])) > ABORT_ROTATION)

    aborted = False
    for k in range(1, n_lift + n_hold + 1):
        if k <= n_lift:
            move(lift_profile(k / n_lift, LIFT_PROFILE))
        world.step(1)
        if k % CHECK_EVERY == 0 and left_its_pose():
            aborted = True
            break  # the object has moved in the hand: no need to simulate the rest
    T_palm = palm_pose()
    T_obj = pose_to_matrix(world.object_pose(body))
    T_palm_obj = invert(T_palm) @ T_obj
    disp = float(np.linalg.norm((T_palm_obj @ com)[:3] - com0))
    rot = float(rotation_angle(T_palm_obj[:3, :3], T_palm_obj0[:3, :3]))
    obj_rise = float(T_obj[2, 3] - T_obj_start[2, 3])
    hand_rise = float(T_palm[2, 3] - T_palm0[2, 3])
    reason = lift_verdict(disp, rot, hand_rise, aborted)
    return LiftResult(reason == "held", disp, rot, obj_rise, hand_rise, float(finger_torque), reason)


def lift_verdict(displacement: float, rotation: float, hand_rise: float, aborted: bool = False) -> str:
    """``"held"``, or why a lift failed: the object's slip in the palm frame (m, rad) and how far the
    hand rose (m)."""
    if aborted and displacement > ABORT_DISPLACEMENT:
        return f"object moved {displacement:.3f} m in the hand (> {ABORT_DISPLACEMENT:g} m on the way; stopped early)"
    if aborted:
        return (f"object turned {np.degrees(rotation):.1f} deg in the hand (> {np.degrees(ABORT_ROTATION):.0f} deg "
                "on the way; stopped early)")
    if hand_rise < 0.8 * LIFT_HEIGHT:
        return f"the arm did not lift the hand (rose {hand_rise:.3f} m)"
    if displacement > MAX_DISPLACEMENT:
        return f"object moved {displacement:.3f} m in the hand (> {MAX_DISPLACEMENT} m)"
    if rotation > MAX_ROTATION:
        return f"object turned {np.degrees(rotation):.1f} deg in the hand (> {np.degrees(MAX_ROTATION):.0f} deg)"
    return "held"
