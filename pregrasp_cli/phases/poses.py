"""The initial object pose of a trial: ``--pose x,y,yaw`` or ``--pose-index K`` (shared by adapt and plan).

``--pose-index K`` is the K-th (0-based) of the scene's seeded placements
(:func:`pregrasp_cli.assets.sample_placements`), drawn with the reachability rule below when the
scene says ``reachability: redraw``.

Reachability rule (:func:`reachable_test`): a placement is reachable when the arm can put the
hand, all hand joints at 0 (open flat hand), palm facing down (``approach_axis`` along world -z)
with the fingers pointing horizontally away from the robot base, so that the palm centre
(:data:`PALM_CENTRE`, palm frame) lies :data:`ABOVE` metres above the centre of the top of the
object's resting box; the IK answer must be within 5 mm / 3 deg by forward kinematics, inside the
joint limits and free of collision with the table and itself (the object is not in the world).
Every IK call starts from :data:`ARM_READY` with a fixed random stream, so a placement's verdict
never depends on what was tested before it.
"""

from __future__ import annotations

import math

import numpy as np

from pregrasp_cli import assets
from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import palm_rotation_in_hand, pose_to_matrix, resting_box
from pregrasp_cli.model import JointState, Pose
from pregrasp_cli.phases.context import Trial

#: Palm-frame point standing for the palm centre of both bundled hands (m).
PALM_CENTRE = (0.0, 0.0, 0.045)
#: Height of the palm centre above the object's top in the reachability test (m).
ABOVE = 0.10
#: Arm configuration every reachability and start-pose IK starts from (rad): elbow bent, flange down-forward.
ARM_READY = (0.0, 0.6, 0.0, -1.2, 0.0, 1.0, 0.0)
IK_TRIES = 4


def parse_pose(text: str, field: str = "--pose") -> tuple[float, float, float]:
    """``"x,y,yaw"`` (metres, metres, radians) -> three floats; InputError naming ``field`` otherwise."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 3:
        raise InputError(f"expected x,y,yaw (three numbers separated by commas), got {text!r:.60}", field=field)
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise InputError(f"expected x,y,yaw (three numbers), got {text!r:.60}", field=field) from None
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"must be finite numbers, got {text!r:.60}", field=field)
    return values  # type: ignore[return-value]


def pose_on_table(obj: assets.LoadedObject, scene, pose) -> Pose:
    """The object's pose resting on the table at ``pose`` (text ``x,y,yaw`` or a triple, as ``--pose``);
    InputError naming ``--pose`` when it is malformed or (x, y) lies off the table top."""
    x, y, yaw = parse_pose(pose) if isinstance(pose, str) else tuple(float(v) for v in pose)
    check_on_table(scene, x, y)
    return assets.object_pose_on_table(obj, scene, x, y, yaw)


def check_on_table(scene, x: float, y: float, field: str = "--pose") -> None:
    """InputError naming ``field`` when (x, y) (m, world) is not over the scene's table top."""
    t = scene.table
    lo = [t.center[i] - t.size[i] / 2 for i in (0, 1)]
    hi = [t.center[i] + t.size[i] / 2 for i in (0, 1)]
    if not (lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]):
        raise InputError(f"({x:g}, {y:g}) is not on the table top (x {lo[0]:g} .. {hi[0]:g}, "
                         f"y {lo[1]:g} .. {hi[1]:g} m)", field=field)


def arm_ready(world) -> JointState:
    """:data:`ARM_READY` for the world's arm (clipped to its limits; zeros for an arm of another size)."""
    names = world.arm_joint_names
    limits = world.joint_limits(names)
    q = np.array(ARM_READY if len(names) == len(ARM_READY) else [0.0] * len(names), dtype=float)
    return JointState(names, tuple(np.clip(q, limits[:, 0], limits[:, 1])))


def reach_pose(world, obj: assets.LoadedObject, pose: Pose) -> np.ndarray:
    """(4, 4) palm-link target of the reachability rule for ``obj`` at ``pose``."""
    hand = world.hand
    T_box, dims = resting_box(pose_to_matrix(pose), obj.mesh.vertices)
    top = T_box[:3, 3] + np.array([0.0, 0.0, dims[2] / 2])
    base = np.asarray(world.scene.robot.base_pose.position, dtype=float)
    away = top[:2] - base[:2]
    away = away / np.linalg.norm(away) if np.linalg.norm(away) > 1e-9 else np.array([1.0, 0.0])
    # hand frame H: z = approach (down), y = fingers (away from the base)
    R_world_hand = np.column_stack((np.cross([away[0], away[1], 0.0], [0.0, 0.0, -1.0]),
                                    [away[0], away[1], 0.0], [0.0, 0.0, -1.0]))
    R_world_palm = R_world_hand @ palm_rotation_in_hand(hand.approach_axis, hand.finger_axis)
    T = np.eye(4)
    T[:3, :3] = R_world_palm
    T[:3, 3] = top + np.array([0.0, 0.0, ABOVE]) - R_world_palm @ np.asarray(PALM_CENTRE)
    return T


def reachable_test(world, obj: assets.LoadedObject):
    """A callable ``Pose -> bool`` implementing the module's reachability rule on ``world``."""
    hand = world.hand
    if hand is None:
        raise InputError("the reachability test needs a hand", field="robot.hand")
    ready = arm_ready(world)
    open_hand = {n: 0.0 for n in world.hand_joint_names}

    def test(pose: Pose) -> bool:
        saved = world.get_joints()
        try:
            world.set_joints(open_hand, couple=False)
            world.set_joints(ready, couple=False)
            res = world.arm_ik(hand.palm_link, reach_pose(world, obj, pose), seed=ready, max_tries=IK_TRIES,
                               rng=0, collision_free=True)
            return bool(res.success)
        finally:
            world.set_joints(saved, couple=False)

    return test


def select_pose(trial: Trial, world, *, pose: str | tuple[float, float, float] | None = None,
                pose_index: int | None = None) -> Trial:
    """The trial with its initial pose chosen.

    ``pose`` (text ``x,y,yaw`` or a triple) puts the object there, resting on the table;
    ``pose_index`` takes the K-th seeded reachable placement; with neither, the trial's own pose
    is kept, or placement 0 is taken when it has none. Both at once is an InputError.
    """
    if pose is not None and pose_index is not None:
        raise InputError("give --pose or --pose-index, not both", field="--pose")
    if pose is not None:
        return trial.with_pose(pose_on_table(trial.obj, trial.scene, pose), None)
    if pose_index is None:
        if trial.pose_initial is not None:
            return trial
        pose_index = 0
    count = trial.scene.placement.count
    if isinstance(pose_index, bool) or not isinstance(pose_index, int) or not 0 <= pose_index < count:
        raise InputError(f"must be an integer in [0, {count - 1}] (placement.count = {count})", field="--pose-index")
    placements = assets.sample_placements(trial.obj, trial.scene, reachable_test(world, trial.obj),
                                          scene_file=trial.scene_path, first=pose_index + 1)
    return trial.with_pose(placements[pose_index], pose_index)
