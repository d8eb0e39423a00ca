"""Phase 3, ``slide`` (method.md A4 step 3, A8): push the object into the final region F.

:func:`slide` runs the manipulation trials for one adapted contact configuration: seeded random
targets inside F (:mod:`slide_region`) with varied hand yaw, a verified arm path to each
(:func:`slide_physics.plan_path`), and a dynamic push along the verified paths
(:func:`slide_physics.push`) until one ends in F, upright (10 deg), with finger contact over at
least ``min_contact_fraction`` of the waypoints. When no trial succeeds, the best simulated trial
by Qm is the one performed and reported; its final object pose is where ``plan`` restarts. An
object already in F needs no slide. The phase does no file IO: it gets a kinematic World, a
physics World and the template store.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import make_transform, pose_to_matrix, transform_points
from pregrasp_cli.model import JointState, Pose
from pregrasp_cli.phases import slide_physics as sp
from pregrasp_cli.phases import slide_region as sr

YAW_RANGE = 0.25  # rad of hand-yaw variation per target
YAW_RANGE_EDGE = 0.05  # rad for regions with an overhang bound (F depends on the extent across the edge)
MAX_SIMULATIONS = 3
CURL = 0.5  # rad knuckle flexion of the test press configuration


def finger_links(world) -> list[str]:
    """Every robot link moved by a finger joint, plus the fingertip links."""
    out: list[str] = []
    for f in world.hand.fingers:
        out += [world.link_name(world.robot, world.joint_index[j]) for j in f.joints] + [f.tip_link]
    return list(dict.fromkeys(out))


def choose_manipulation(store, category: str):
    """The category's first slide manipulation (templates are sorted by name)."""
    manips = [m for m in store.manipulations(category) if m.action == "slide"]
    if not manips:
        raise InputError(f"no slide manipulation for category {category!r}", field="adapt.category")
    return manips[0]


def _joint_dict(arm: JointState, hand: dict[str, float]) -> dict:
    return JointState(tuple(arm.names) + tuple(hand), tuple(arm.positions) + tuple(hand.values())).to_dict()


def slide(world, physics_world, manip, mesh, mass: float, pose_initial: Pose, joints: JointState, *,
          seed: int = 0, friction: float | None = None, max_simulations: int = MAX_SIMULATIONS) -> dict[str, Any]:
    """Run the slide trials; returns the ``slide`` section (conventions.md) plus ``success`` / ``reason``.

    Parameters
    ----------
    world : World
        Kinematic World (table + robot); it is reset and gets the object.
    physics_world : World
        World for the dynamic pushes (reset before each).
    manip : Manipulation
    mesh : trimesh.Trimesh
        Object mesh in its own frame.
    mass : float
    pose_initial : Pose
    joints : JointState
        Arm + hand joints of the adapted contact configuration.
    """
    world.reset_simulation()
    T0 = pose_to_matrix(pose_initial)
    body = world.add_object(mesh, mass, T0, friction=friction, visual=False)
    world.set_joints(joints)
    arm = world.get_joints(world.arm_joint_names)
    hand = world.get_joints(world.hand_joint_names).as_map()
    links = finger_links(world)
    region = sr.final_region(manip, world.scene, transform_points(T0, mesh.vertices))
    start = sr.pose_checks(region, T0, mesh)
    section: dict[str, Any] = {"final_region": region, "manipulation": manip.name, "trials": [],
                               "object_pose_initial": pose_initial.to_dict()}
    if start["in_region"] and start["upright"]:
        section.update(waypoints=[], object_pose_final=pose_initial.to_dict(), in_final_region=True,
                       contact_fraction=1.0, max_joint_step=0.0, qm=start["qm"], already_in_region=True,
                       success=True, reason="object already lies in F: no slide needed")
        return section
    touching = world.link_contacts(links, body)
    if not touching:
        section.update(waypoints=[], object_pose_final=pose_initial.to_dict(), in_final_region=False,
                       contact_fraction=0.0, max_joint_step=0.0, qm=start["qm"], already_in_region=False,
                       success=False, reason="no finger touches the object at the adapted configuration")
        return section
    normal = np.mean([c.normal for c in touching.values()], axis=0)
    press_dir = -normal / max(np.linalg.norm(normal), 1e-12)
    c0 = np.asarray(start["centroid"])
    rng = np.random.default_rng(seed)
    yaw_range = YAW_RANGE_EDGE if region["overhang"] is not None else YAW_RANGE
    poly = np.asarray(region["polygon"])
    margin = 0.0 if len(poly) < 3 else min(0.01, 0.25 * float(np.min(poly.max(0) - poly.min(0))))
    simulated: list[tuple[dict, dict]] = []
    best = None
    for i in range(manip.constraints.max_targets if len(poly) >= 3 else 0):
        target = sr.sample_inside(poly, rng, margin)
        yaw = float(rng.uniform(-yaw_range, yaw_range))
        shift = np.array([target[0] - c0[0], target[1] - c0[1], 0.0])
        world.set_joints(joints)
        path = sp.plan_path(world, body, T0, arm, links, c0, shift, yaw, manip.constraints, rng_seed=seed + 97 * i)
        record = {"index": i, "target": {"centroid_xy": [float(v) for v in target], "yaw": yaw},
                  "path_ok": path.success, "reason": path.reason, "max_joint_step": path.max_joint_step}
        section["trials"].append(record)
        if not path.success:
            continue
        times = sp.schedule(path.palm)
        sim = sp.push(physics_world, mesh, mass, T0, path.palm, times, hand, press_dir, friction=friction)
        check = sr.pose_checks(region, sim["T_final"], mesh)
        frac = float(np.mean(sim["contact"]))
        ok = check["in_region"] and check["upright"] and frac >= manip.constraints.min_contact_fraction
        record.update(simulated=True, success=bool(ok), contact_fraction=frac, qm=check["qm"],
                      in_final_region=check["in_region"], upright=check["upright"], tilt=check["tilt"],
                      overhang=check["overhang"], press_force=sim["press"], normal_force=sim["normal_force"],
                      object_pose_final=sp.pose_dict(sim["T_final"]),
                      reason=("reached F" if ok else _why(check, frac, manip.constraints.min_contact_fraction)))
        waypoints = [{"t": float(t), "joints": _joint_dict(a, hand), "object_pose": sp.pose_dict(o),
                      "hand_pose": sp.pose_dict(h), "hand_pose_commanded": sp.pose_dict(c), "contact": bool(k)}
                     for t, a, o, h, c, k in zip(times, path.arm, sim["object_poses"], sim["hand_poses"],
                                                 path.palm, sim["contact"])]
        simulated.append((record, {"waypoints": waypoints, "press_direction": [float(v) for v in press_dir]}))
        if best is None or record["qm"] > best[0]["qm"] or (ok and not best[0]["success"]):
            best = simulated[-1]
        if ok or len(simulated) >= max_simulations:
            break
    if best is None:
        reasons = sorted({t["reason"].split(": ", 1)[-1].split(" (")[0] for t in section["trials"]})
        section.update(waypoints=[], object_pose_final=pose_initial.to_dict(), in_final_region=False,
                       contact_fraction=0.0, max_joint_step=0.0, qm=start["qm"], already_in_region=False,
                       success=False, reason=f"no verified arm path to F in {len(section['trials'])} targets "
                                             f"({'; '.join(reasons)[:200]})")
        return section
    rec, extra = best
    section.update(extra)
    section.update(waypoints=extra["waypoints"], object_pose_final=rec["object_pose_final"],
                   in_final_region=rec["in_final_region"], contact_fraction=rec["contact_fraction"],
                   max_joint_step=rec["max_joint_step"], qm=rec["qm"], already_in_region=False,
                   performed_trial=rec["index"], target=rec["target"], success=rec["success"],
                   reason=rec["reason"] if rec["success"] else
                   f"no trial reached F; performed the best by Qm (trial {rec['index']}: {rec['reason']})")
    return section


def _why(check: dict, frac: float, need: float) -> str:
    parts = []
    if not check["in_region"]:
        parts.append(f"object {check['d_region']:.3f} m outside F")
    if not check["upright"]:
        parts.append(f"tilted {np.degrees(check['tilt']):.1f} deg")
    if frac < need:
        parts.append(f"finger contact on {frac:.0%} of the path")
    return ", ".join(parts) or "constraints not met"


def slide_plan(plan: dict[str, Any], world, physics_world, store, *, source: str = "plan") -> dict[str, Any]:
    """The ``slide`` plan from an ``adapt`` plan: the best reachable candidate's configuration, pushed into F."""
    from pregrasp_cli.phases.context import trial_from_plan
    from pregrasp_cli.planio import advance

    trial = trial_from_plan(plan, source)
    adapt = plan.get("adapt") or {}
    category = adapt.get("category") or (plan.get("classify") or {}).get("category")
    if not category:
        raise InputError("missing (no category in the adapt or classify section)", file=source, field="adapt.category")
    cands = [c for c in adapt.get("candidates", []) if c.get("reachable", True) and c.get("joints")]
    if not cands:
        raise InputError("no reachable adapted candidate", file=source, field="adapt.candidates")
    if trial.pose_initial is None:
        raise InputError("missing", file=source, field="object.pose_initial")
    manip = choose_manipulation(store, category)
    out = advance(plan, "slide")
    t0 = time.perf_counter()
    section = None
    for k, cand in enumerate(cands[:2]):
        joints = JointState.from_dict(cand["joints"], file=source, where=f"adapt.candidates[{k}].joints")
        section = slide(world, physics_world, manip, trial.obj.mesh, trial.obj.mass, trial.pose_initial, joints,
                        seed=trial.seed, friction=trial.obj.spec.friction)
        section["candidate"] = k
        if section["success"]:
            break
    out["timings"]["slide"] = time.perf_counter() - t0
    success, reason = section.pop("success"), section.pop("reason")
    section["reason"] = reason
    out["slide"] = section
    out["object"]["pose_current"] = section["object_pose_final"]
    out["result"] = {"success": bool(success), "reason": reason}
    return out


def press_configuration(world, body: int, T_world_object: np.ndarray, mesh, *, rng_seed: int = 0) -> JointState | None:
    """A top-press contact configuration for tests and benchmarks without an adapt plan.

    Fingers bent by :data:`CURL` at the knuckles (other hand joints 0), palm down, fingers pointing away from the base, palm centre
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
