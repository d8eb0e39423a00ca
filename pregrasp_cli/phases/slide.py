"""Phase 3, ``slide`` (method.md A4 step 3, A8): push the object into the final region F.

:func:`slide` runs the manipulation trials for one adapted contact configuration: up to ``max_targets``
seeded random targets inside F (:mod:`slide_region`) with varied hand yaw, tried nearest first (a side push
tries the targets along its push direction first); for each, a verified arm path
(:func:`slide_physics.motions` interpolates the hand round the robot base in polar coordinates,
:func:`slide_physics.plan_path` checks IK, continuity and contact per step), then a dynamic push along it
(:func:`slide_physics.push`) with up to :data:`MAX_CORRECTIONS` closed-loop corrections, each verified like
the path, when the pushed object misses F. A trial succeeds when the object ends in F, upright (10 deg),
with finger contact over at least ``min_contact_fraction`` of the waypoints; one whose end the arm cannot
leave (``end_collision``) is never performed. For templates with an overhang bound (flat objects at the
table edge) each target gets the band for the object's extent across the edge at its final yaw. When no
trial succeeds, the best simulated trial by Qm is the one performed and reported; its final object pose is
where ``plan`` restarts. An object already in F needs no slide. :func:`slide_plan` first ranks the distinct
adapted configurations kinematically (:func:`slide_rank.candidate_ranks`: no contact, a side push that would have to
pull, or a push that would tip the object over come last) and simulates at most :data:`MAX_CANDIDATES` of
them; within a configuration, targets whose push would tip the object and, at an overhang edge, targets
where the object lies along the edge (a narrow band) come last. The phase does no file IO: it gets a
kinematic World, a physics World and the template store.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from pregrasp_cli.errors import InputError, PregraspError
from pregrasp_cli.geometry import pose_to_matrix, transform_points
from pregrasp_cli.model import JointState, Pose
from pregrasp_cli.phases import slide_physics as sp
from pregrasp_cli.phases import slide_region as sr
from pregrasp_cli.phases.region_fit import fit_memo
from pregrasp_cli.phases.slide_rank import PULL_COS, PUSH_COS, TIP_RATIO, cosine, push_height, rank_candidates
from pregrasp_cli.phases.slide_start import centre_press, end_collision, finger_links, lower_onto_top, start_collision

YAW_RANGE = 0.25  # rad of hand-yaw variation per target
YAW_RANGE_EDGE = 1.6  # rad for regions with an overhang bound: the hand turns towards the near edge to reach it
# (F then depends on the extent across the edge at the target yaw, so each target gets its own band)
MAX_SIMULATIONS = 6
MAX_CORRECTIONS = 4  # closed-loop corrections per push when the object misses F
CORRECT_MARGIN = sr.IN_REGION_MARGIN + 0.001  # m inside F that needs no correction (1 mm inside the accepted part)
CORRECT_CONTACT = 0.006  # m: finger-object distance accepted when verifying a correction kinematically
MAX_CANDIDATES = 6  # distinct adapted configurations tried by slide_plan (adapt's top_k full ones and its 2c relocations)
WIDE_BAND = 0.5  # bands for an extent across the edge below this fraction of the largest come last
EDGE_AIM = 0.75  # where across an overhang band a target lies (0: most overhang, 1: least)
LIFT_SCALES = (0.8, 0.6, 0.4, 0.2, 0.0)  # finger opening steps of lift_fingers_off_table


def choose_manipulation(store, category: str, preshape: str | None = None, fit=None):
    """The category's first slide manipulation (in its declared order) in M_t = O.M ∩ S.M of
    ``preshape`` if given; with ``fit`` (manipulation -> bool, :mod:`.region_fit`), the first one it accepts,
    else the first."""
    manips = [m for m in store.manipulations(category) if m.action == "slide"]
    if preshape is not None:
        try:
            allowed = set(store.get("preshape", preshape).manipulations)
        except PregraspError:  # an unknown preshape keeps the category's list
            allowed = {m.name for m in manips}
        manips = [m for m in manips if m.name in allowed] or manips
    if not manips:
        raise InputError(f"no slide manipulation for category {category!r}", field="adapt.category")
    if fit is not None:
        manips = sorted(manips, key=lambda m: not fit(m))
    return manips[0]


def lift_fingers_off_table(world, body: int, joints: JointState, links: list[str]) -> JointState:
    """``joints`` with every finger that penetrates the table opened (towards 0) until it is clear.

    An adapted press on a low object (a lying bat) can curl a finger down its side into the table;
    every path from there is rejected at its first step. Each such finger's joints are scaled by
    :data:`LIFT_SCALES` in turn; the first clear one is kept. If no finger then touches the object
    the original ``joints`` are returned (the robot is left at the returned configuration).
    """
    def table_links() -> set[str]:
        return {h[0] for h in world.robot_collisions(exclude=[body]) if h[1] == "table"}

    hits = table_links()
    if not hits:
        return joints
    for f in world.hand.fingers:
        chain = {world.link_name(world.robot, world.joint_index[j]) for j in f.joints} | {f.tip_link}
        if not chain & hits:
            continue
        start = world.get_joints(f.joints).as_map()
        hi = dict(zip(f.joints, world.joint_limits(f.joints)[:, 1]))
        # open towards 0 first, then curl towards the upper limits (a finger pointing down into the table)
        tries = [{j: s * v for j, v in start.items()} for s in LIFT_SCALES]
        tries += [{j: v + s * (hi[j] - v) for j, v in start.items()} for s in (0.25, 0.5, 0.75, 1.0)]
        for q in tries:
            world.set_joints(q)
            if not chain & table_links():
                break
        else:
            world.set_joints(start)
    if not world.link_contacts(links, body) or table_links():
        world.set_joints(joints)
        return joints
    return world.get_joints()


def _joint_dict(arm: JointState, hand: dict[str, float]) -> dict:
    return JointState(tuple(arm.names) + tuple(hand), tuple(arm.positions) + tuple(hand.values())).to_dict()


def _slide(world, physics_world, manip, mesh, mass: float, pose_initial: Pose, joints: JointState, *,
          seed: int = 0, friction: float | None = None, max_simulations: int = MAX_SIMULATIONS) -> dict[str, Any]:
    """Run the slide trials; returns the ``slide`` section (conventions.md) plus ``success`` / ``reason``.

    Parameters
    ----------
    world : World
        Kinematic World (table + robot); it is cleared (:meth:`World.clear`) and gets the object.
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
    world.clear()  # kinematic only (the pushes run on physics_world)
    T0 = pose_to_matrix(pose_initial)
    body = world.add_object(mesh, mass, T0, friction=friction, visual=False)
    world.set_joints(joints)
    links = finger_links(world)
    joints = lift_fingers_off_table(world, body, joints, links)
    arm = world.get_joints(world.arm_joint_names)
    hand = world.get_joints(world.hand_joint_names).as_map()
    # the band as the object lies (uncapped: a ruler lying along the edge is turned across it below)
    region = sr.final_region(manip, world.scene, transform_points(T0, mesh.vertices), least=False)
    start = sr.pose_checks(region, T0, mesh)
    # in_final_region of a push's result needs the centroid (and overhang) in_region_margin (m) inside F
    section: dict[str, Any] = {"final_region": region, "manipulation": manip.name, "trials": [],
                               "object_pose_initial": pose_initial.to_dict(), "in_region_margin": sr.IN_REGION_MARGIN}
    T0_recorded = pose_to_matrix(Pose.from_dict(section["object_pose_initial"]))  # as verify reads it
    if start["in_region"] and start["upright"]:
        section.update(waypoints=[], object_pose_final=pose_initial.to_dict(), in_final_region=True,
                       contact_fraction=1.0, max_joint_step=0.0, qm=start["qm"], already_in_region=True,
                       success=True, reason="object already lies in F: no slide needed")
        return section
    if len(region["polygon"]) < 3:
        section.update(waypoints=[], object_pose_final=pose_initial.to_dict(), in_final_region=False,
                       contact_fraction=0.0, max_joint_step=0.0, qm=start["qm"], already_in_region=False,
                       success=False, reason=f"final region of {manip.name!r} is empty once clipped to the "
                                             "table and the arm's reach")
        return section
    touching = world.link_contacts(links, body)
    if not touching and (lowered := lower_onto_top(world, body, links, rng_seed=seed)) is not None:
        joints, arm, touching = lowered, world.get_joints(world.arm_joint_names), world.link_contacts(links, body)
    if not touching:
        section.update(waypoints=[], object_pose_final=pose_initial.to_dict(), in_final_region=False,
                       contact_fraction=0.0, max_joint_step=0.0, qm=start["qm"], already_in_region=False,
                       success=False, reason="no finger touches the object at the adapted configuration")
        return section
    press_dir = sp.press_direction([c.normal for c in touching.values()])
    if press_dir[2] < -0.5:  # a top drag presses about the centroid (slide_start)
        joints = centre_press(world, body, T0, mesh, joints, links, rng_seed=seed)
        arm = world.get_joints(world.arm_joint_names)
        touching = world.link_contacts(links, body)
    if (blocked := start_collision(world, body)) is not None:
        section.update(waypoints=[], object_pose_final=pose_initial.to_dict(), in_final_region=False,
                       contact_fraction=0.0, max_joint_step=0.0, qm=start["qm"], already_in_region=False,
                       success=False, reason=f"the arm cannot start the push there: {blocked}")
        return section
    c0 = np.asarray(start["centroid"])
    rng = np.random.default_rng(seed)
    yaw_range = YAW_RANGE_EDGE if region["overhang"] is not None else YAW_RANGE
    verts0 = transform_points(T0, mesh.vertices)
    base_xy = np.asarray(world.scene.robot.base_pose.position[:2], float)
    follow = 1.0 if press_dir[2] < -0.5 else 0.0  # a press from above turns with the arc; a side push keeps its line
    n_simulated = 0  # pushes simulated, those the arm cannot leave included
    best = None
    targets = []
    for _ in range(manip.constraints.max_targets):
        yaw = float(rng.uniform(-yaw_range, yaw_range))
        if region["overhang"] is None:
            reg = region
            poly = np.asarray(reg["polygon"])
            target = sr.sample_inside(poly, rng, min(0.01, 0.25 * float(np.min(poly.max(0) - poly.min(0)))))
        else:  # the band for the object's extent across the edge at the end of the arc, then the target in it
            rough = sr.sample_inside(np.asarray(region["polygon"]), rng)
            reg = _edge_band(manip, world.scene, verts0, c0, yaw + follow * _swept(c0[:2] - base_xy, rough - base_xy))
            if len(reg["polygon"]) < 3:
                continue
            target = sr.sample_inside(np.asarray(reg["polygon"]), rng)
            # the final yaw depends on the target itself: take the band for it, the target at its middle across the edge
            reg = _edge_band(manip, world.scene, verts0, c0, yaw + follow * _swept(c0[:2] - base_xy, target - base_xy))
            poly = np.asarray(reg["polygon"])
            if len(poly) < 3:
                continue
            target = np.array([poly[:, 0].min() + EDGE_AIM * (poly[:, 0].max() - poly[:, 0].min()), target[1]])
            target = sr.along_edge(poly, target)  # clear of F's ends along the edge
            if not sr.inside(poly, target):
                continue
        targets.append((target, yaw, reg))
    gap = float(max(0.0, min(c.distance for c in touching.values())))
    backoff = _backoff(world, body, press_dir)
    section["press_direction"] = [float(v) for v in press_dir]
    section["press_gap"] = gap
    section["press_backoff"] = backoff
    section["pushing_hand"] = sp.pushing_hand(sp.RIGID_HAND)  # every push below uses it, and so does verify
    # nearest targets first (short pushes slip least); a side push moves the object along press_dir, so
    # targets within about 45 deg of it come before all others
    side = press_dir[2] > -0.5
    cos = [cosine(t[0] - c0[:2], press_dir[:2]) if side else 1.0 for t in targets]
    dist = [float(np.linalg.norm(t[0] - c0[:2])) for t in targets]
    # a push that would tip the object over (a tall object pressed on top, a lying cylinder rolled) comes last
    height = push_height(verts0, touching, side)
    mu_t = float(world.scene.friction.object_table)
    tips = [sr.tip_ratio(verts0, c0, t[0] - c0[:2], height, mu_t) > TIP_RATIO for t in targets]
    # a finger on a side cannot pull: a side push never tries targets behind it
    # an overhang band is wider the longer the object lies across the edge (a ruler: 45 mm across, 4.5 mm
    # along it): at the end of the slide the object should lie across it, so narrow bands come after wide ones
    width = [float(t[2]["extent"]) if region["overhang"] is not None else 0.0 for t in targets]
    narrow = [w < WIDE_BAND * max(width, default=0.0) for w in width]
    targets = [targets[i] for i in sorted(range(len(targets)),
                                          key=lambda i: (tips[i], cos[i] < PUSH_COS, narrow[i], dist[i]))
               if cos[i] >= PULL_COS]
    if not targets:
        section.update(waypoints=[], object_pose_final=pose_initial.to_dict(), in_final_region=False,
                       contact_fraction=0.0, max_joint_step=0.0, qm=start["qm"], already_in_region=False,
                       success=False, reason="F lies behind the side contacts (a side push cannot pull the object)")
        return section
    for i, (target, yaw, reg) in enumerate(targets):
        shift = np.array([target[0] - c0[0], target[1] - c0[1], 0.0])
        world.set_joints(joints)
        steps = sp.motions(c0, shift, yaw, manip.constraints, base_xy=base_xy, follow=follow)
        path = sp.plan_path(world, body, T0, arm, links, steps, manip.constraints, rng_seed=seed + 97 * i)
        record = {"index": i, "target": {"centroid_xy": [float(v) for v in target], "yaw": yaw,
                                         "object_yaw": float(np.arctan2(steps[-1][1, 0], steps[-1][0, 0]))},
                  "path_ok": path.success, "reason": path.reason, "max_joint_step": path.max_joint_step}
        section["trials"].append(record)
        if not path.success:
            continue
        times = sp.schedule(path.palm)
        extend = _corrector(world, body, mesh, path, links, hand, reg, target, manip.constraints, seed + 97 * i,
                            press_dir=press_dir if side else None)
        # commanded as recorded (the palm poses through their pose dicts), so that verify replays this very push
        sim = sp.push(physics_world, mesh, mass, T0_recorded, [sp.as_recorded(T) for T in path.palm], times, hand,
                      press_dir, friction=friction, extend=extend, max_extensions=MAX_CORRECTIONS, gap=gap,
                      backoff=backoff, rigid=sp.pushed_rigid(section))
        world.set_object_pose(body, T0)
        times = sim["times"]
        check = sr.pose_checks(reg, sim["T_final"], mesh, margin=sr.IN_REGION_MARGIN)
        frac = float(np.mean(sim["contact"]))
        ok = check["in_region"] and check["upright"] and frac >= manip.constraints.min_contact_fraction
        waypoints = [{"t": float(t), "joints": _joint_dict(a, hand), "object_pose": sp.pose_dict(o),
                      "hand_pose": sp.pose_dict(h), "hand_pose_commanded": sp.pose_dict(c), "contact": bool(k)}
                     for t, a, o, h, c, k in zip(times, path.arm, sim["object_poses"], sim["hand_poses"],
                                                 path.palm, sim["contact"])]
        # a push whose end the arm cannot leave is no slide to plan with (its record says why)
        stuck = end_collision(world, body, JointState.from_dict(waypoints[-1]["joints"]), sim["T_final"])
        record.update(simulated=True, success=bool(ok and not stuck), contact_fraction=frac, qm=check["qm"],
                      in_final_region=check["in_region"], upright=check["upright"], tilt=check["tilt"],
                      overhang=check["overhang"], press_force=sim["press"], normal_force=sim["normal_force"],
                      object_pose_final=sp.pose_dict(sim["T_final"]), corrections=sim["extensions"],
                      max_joint_step=path.max_joint_step,
                      reason=(f"the arm cannot leave the push's end: {stuck}" if stuck else "reached F" if ok
                              else _why(check, frac, manip.constraints.min_contact_fraction)))
        n_simulated += 1
        if not stuck and (best is None or record["qm"] > best[0]["qm"] or (ok and not best[0]["success"])):
            best = (record, {"waypoints": waypoints, "final_region": reg})
        if (ok and not stuck) or n_simulated >= max_simulations:
            break
    if best is None:
        reasons = sorted({t["reason"].split(": ", 1)[-1].split(" (")[0] for t in section["trials"]})
        section.update(waypoints=[], object_pose_final=pose_initial.to_dict(), in_final_region=False,
                       contact_fraction=0.0, max_joint_step=0.0, qm=start["qm"], already_in_region=False,
                       success=False, reason=f"no {'push the arm can leave' if n_simulated else 'verified arm path to F'}"
                                             f" in {len(section['trials'])} targets ({'; '.join(reasons)[:200]})")
        return section
    rec, extra = best
    section.update(extra)
    section.update(waypoints=extra["waypoints"], object_pose_final=rec["object_pose_final"],
                   in_final_region=rec["in_final_region"], contact_fraction=rec["contact_fraction"],
                   max_joint_step=rec["max_joint_step"], qm=rec["qm"], already_in_region=False,
                   qm_initial=sr.pose_checks(extra["final_region"], T0, mesh)["qm"],  # Qm of the start, same F
                   performed_trial=rec["index"], target=rec["target"], success=rec["success"],
                   reason=rec["reason"] if rec["success"] else
                   f"no trial reached F; performed the best by Qm (trial {rec['index']}: {rec['reason']})")
    return section


def slide(world, physics_world, manip, mesh, mass: float, pose_initial: Pose, joints: JointState, **kwargs):
    """The slide section for one adapted configuration (see :func:`_slide` for the arguments).

    ``final_region`` is the polygon in world x-y of conventions.md; what else is known of F (its
    size, template, overhang band) is under ``final_region_info``.
    """
    section = _slide(world, physics_world, manip, mesh, mass, pose_initial, joints, **kwargs)
    region = section["final_region"]
    section["final_region"] = [list(map(float, xy)) for xy in region["polygon"]]
    section["final_region_info"] = {k: v for k, v in region.items() if k != "polygon"}
    return section


def _corrector(world, body: int, mesh, path, links, hand: dict, region: dict, target, constraints, rng_seed: int,
               press_dir=None):
    """The ``extend`` callback of :func:`slide_physics.push`: closed-loop corrections towards ``target``.

    When the simulated object is not inside F by at least :data:`CORRECT_MARGIN` (as
    :func:`slide_region.pose_checks` measures it: the centroid in the polygon and, at an overhang
    edge, the object's own overhang in its band), a straight correction from where the object is
    towards ``target`` is verified like the main path (arm IK per step from the last joints,
    continuity, finger contact within :data:`CORRECT_CONTACT` of the object at its simulated pose,
    no table collision); ``path`` is extended in place and the new palm poses and times are
    returned, else None. At an overhang edge the target's x is re-aimed at :data:`EDGE_AIM` of the
    band for the object as it lies (its yaw, and so its extent across the edge, may differ from the
    planned one).

    With ``press_dir`` (a side push's unit press direction) the correction runs at most
    :data:`~slide_region.SIDE_CORRECT_ANGLE` off it (:func:`slide_region.side_correction`): a hand moving
    across its own contact normal slides along the object's side instead of pushing it (the water jug:
    a correction square to the press lost contact at once and left the object where it was); the
    object follows only part of the motion across the press, so that part is scaled up. It aims only
    :data:`~slide_region.SIDE_CORRECT_DEPTH` into F (:func:`slide_region.near_goal`), not at the far
    target, whose long correction was often out of the arm's reach.
    """
    poly = np.asarray(region["polygon"])

    def extend(T_obj: np.ndarray, t_end: float):
        c = transform_points(T_obj, np.asarray(mesh.centroid, float)[None])[0]
        check = sr.pose_checks(region, T_obj, mesh)
        if check["d_region"] == 0.0 and check["off_band"] == 0.0 and check["inland"] >= CORRECT_MARGIN:
            return None
        goal = np.asarray(target, float)
        x = sr.overhang_aim(region, transform_points(T_obj, mesh.vertices), c, EDGE_AIM)
        if x is not None:  # inside the polygon's x range, CORRECT_MARGIN clear of it where it is wide enough
            lo, hi = poly[:, 0].min() + CORRECT_MARGIN, poly[:, 0].max() - CORRECT_MARGIN
            goal = np.array([float(np.clip(x, lo, hi)) if lo < hi else x, goal[1]])
        shift = np.array([goal[0] - c[0], goal[1] - c[1], 0.0])
        if np.linalg.norm(shift) < 1e-3:
            return None
        if press_dir is not None:
            shift = sr.side_correction(sr.near_goal(poly, c, goal) - c, press_dir, c, poly)
            # near_goal gives the centroid itself when it already lies deep enough in F (an object off
            # only its overhang band), and a shift against the press pulls the fingers off the side:
            # neither is a correction, only a hold in place that uses up MAX_CORRECTIONS
            if np.linalg.norm(shift) < 1e-3 or float(shift[:2] @ np.asarray(press_dir, float)[:2]) <= 0.0:
                return None
        world.set_joints(hand)
        world.set_joints(path.arm[-1], couple=False)
        steps = sp.motions(c, shift, 0.0, constraints)
        sub = sp.plan_path(world, body, T_obj, path.arm[-1], links, steps, constraints,
                           rng_seed=rng_seed + 7919 * len(path.palm), contact_tol=CORRECT_CONTACT)
        if not sub.success:
            return None
        new = sub.palm[1:]  # the verified IK targets (the first differs from path.palm[-1] by the IK error)
        times = sp.schedule([path.palm[-1], *new], start=t_end)[1:]
        path.palm += new
        path.arm += sub.arm[1:]
        path.objects += sub.objects[1:]
        path.max_joint_step = max(path.max_joint_step, sub.max_joint_step)
        return [sp.as_recorded(T) for T in new], times  # commanded as recorded (see _slide)

    return extend


def _edge_band(manip, scene, verts0, c0, turn: float) -> dict:
    """F of an overhang template for the object turned by ``turn`` about its centroid ``c0``."""
    return sr.final_region(manip, scene, transform_points(sp.yaw_about(c0, turn, np.zeros(3)), verts0))


def _backoff(world, body: int, press_dir) -> float:
    """How far (m) the hand must back off along ``-press_dir`` (3,) so that no link of it penetrates the object.

    The adapted configuration may leave fingertips (or the palm) a few millimetres inside the
    object; a free hand started there kicks the object away as the contact resolves.
    """
    worst = 0.0
    for c in world.closest_points(world.robot, body, 0.0):
        if c.distance < 0.0:
            along = max(0.3, float(-np.dot(c.normal, press_dir)))  # depth cleared per metre of backing off
            worst = max(worst, -c.distance / along)
    return float(worst)


def _swept(u0, u1) -> float:
    """Signed angle (rad) from the 2-vector ``u0`` to ``u1``."""
    return float((np.arctan2(u1[1], u1[0]) - np.arctan2(u0[1], u0[0]) + np.pi) % (2 * np.pi) - np.pi)


def _why(check: dict, frac: float, need: float) -> str:
    parts = []
    if check["d_region"] > 0.0:
        parts.append(f"object {check['d_region']:.3f} m outside F")
    if check.get("off_band", 0.0) > 0.0:
        parts.append(f"overhang {check['overhang']:.2f} misses its band by {check['off_band'] * 1000:.1f} mm")
    if check["d_region"] == 0.0 and check.get("off_band", 0.0) == 0.0 and check["inland"] < sr.IN_REGION_MARGIN:
        parts.append(f"object only {check['inland'] * 1000:.1f} mm inside F (< {sr.IN_REGION_MARGIN * 1000:.0f} mm)")
    if not check["upright"]:
        parts.append(f"tilted {np.degrees(check['tilt']):.1f} deg")
    if frac < need:
        parts.append(f"finger contact on {frac:.0%} of the path")
    return ", ".join(parts) or "constraints not met"


def slide_plan(plan: dict[str, Any], world, physics_world, store, *, source: str = "plan") -> dict[str, Any]:
    """The ``slide`` plan from an ``adapt`` plan: the best reachable candidate's configuration, pushed into F.

    Distinct reachable candidates are tried in the order of :func:`rank_candidates`, at most
    :data:`MAX_CANDIDATES`; the first success, else the best by Qm, is the section.
    """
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
    out = advance(plan, "slide")
    t0 = time.perf_counter()
    section = None
    seen: set = set()
    distinct = []  # (index in adapt.candidates, manipulation, joints)
    manips: dict[str | None, Any] = {}  # preshape -> its manipulation (one database lookup each)
    fit = fit_memo(world, store, trial.obj.mesh, trial.pose_initial)  # does a grasp type of F span the object?
    for k, cand in enumerate(cands):
        key = (cand.get("preshape"), tuple(np.round(cand["joints"]["positions"], 3)))
        if key in seen:
            continue
        seen.add(key)
        if cand.get("preshape") not in manips:
            manips[cand.get("preshape")] = choose_manipulation(
                store, category, cand.get("preshape"), fit=lambda m, p=cand.get("preshape"): fit(m, p)[0])
        distinct.append((k, manips[cand.get("preshape")],
                         JointState.from_dict(cand["joints"], file=source, where=f"adapt.candidates[{k}].joints")))
    # where some configuration's F holds a grasp that spans the object, those whose F holds none are not
    # slid at all: nothing could grasp the object there (a 200 mm tin in a region of 182 mm wraps)
    spans = [d for d in distinct if fit(d[1], cands[d[0]].get("preshape"))[0]]
    distinct = spans or distinct
    order = rank_candidates(world, [d[1] for d in distinct], trial.obj.mesh, trial.obj.mass, trial.pose_initial,
                            [d[2] for d in distinct], friction=trial.obj.spec.friction, first=MAX_CANDIDATES)
    best, tried = None, []
    for k, manip, joints in [distinct[i] for i in order[:MAX_CANDIDATES]]:
        tried.append([k, manip.name])
        section = slide(world, physics_world, manip, trial.obj.mesh, trial.obj.mass, trial.pose_initial, joints,
                        seed=trial.seed, friction=trial.obj.spec.friction)
        section["candidate"] = k
        section["region_fit"] = fit(manip, cands[k].get("preshape"))[1]
        if best is None or section["success"] or (section["qm"] > best["qm"] and not best["success"]):
            best = section
        if section["success"]:
            break
    best["candidates_tried"] = tried  # [adapt candidate index, manipulation] of every slide, in order
    return finish_slide_plan(out, best, time.perf_counter() - t0)


def finish_slide_plan(out: dict[str, Any], section: dict[str, Any], seconds: float) -> dict[str, Any]:
    """Put a slide ``section`` (with ``success``/``reason``) into plan ``out``, with its time and result.

    ``object.pose_current`` is where the slide left the object, so that ``plan`` can restart from it.
    """
    out["timings"]["slide"] = seconds
    success, reason = section.pop("success"), section.pop("reason")
    section["reason"] = reason
    out["slide"] = section
    out["object"]["pose_current"] = section["object_pose_final"]
    out["result"] = {"success": bool(success), "reason": reason}
    return out
