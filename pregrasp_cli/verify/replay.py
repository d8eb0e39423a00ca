"""The replaying checks of ``pregrasp verify``: trajectory, slide and grasp (see the package docstring)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.errors import PregraspError
from pregrasp_cli.geometry import invert, pose_to_matrix, project_to_surface, tilt_angle, transform_points
from pregrasp_cli.model import JointState, Pose
from pregrasp_cli.verify.base import (
    ANGLE_TOLERANCE, CONTINUITY_TOLERANCE, EPSILON_ABS, EPSILON_REL, FAIL, LIMIT_EPS, LINK_TOLERANCE, MAX_TILT,
    OBJECT_TOLERANCE, PASS, POSITION_TOLERANCE, RESOLUTION, SURFACE_TOLERANCE, SURFACE_TOLERANCE_CONCAVE, Check,
    _Ctx, _fail, _pose, _pose_error, _skip, _world,
)

# -- trajectory -------------------------------------------------------------------------------


def _segments(ctx: _Ctx) -> list[tuple[str, np.ndarray, tuple[str, ...]]]:
    """(name, (n, d) positions, joint names) per segment; InputError-free: bad data raise ValueError."""
    out = []
    for i, seg in enumerate(ctx.plan["trajectory"].get("segments") or []):
        wps = [JointState.from_dict(w, file=ctx.source, where=f"trajectory.segments[{i}].waypoints[{k}]")
               for k, w in enumerate(seg.get("waypoints") or [])]
        if not wps:
            out.append((str(seg.get("name", i)), np.zeros((0, 0)), ()))
            continue
        names = wps[0].names
        if any(w.names != names for w in wps):
            raise ValueError(f"trajectory.segments[{i}]: waypoints name different joints")
        out.append((str(seg.get("name", i)), np.array([w.positions for w in wps], float), names))
    return out


def check_trajectory_limits(ctx: _Ctx, world) -> Check:
    """Every waypoint inside the URDF joint limits (interpolated points then are too: the box is convex)."""
    segs = ctx.extra["segments"]
    worst, where, n = 0.0, "", 0
    for name, q, names in segs:
        if not len(q):
            continue
        lim = world.joint_limits(names)
        over = np.maximum(lim[:, 0] - q, q - lim[:, 1])
        n += len(q)
        k, j = np.unravel_index(int(np.argmax(over)), over.shape)
        if over[k, j] > worst:
            worst, where = float(over[k, j]), f"{name} waypoint {k}: {names[j]} = {q[k, j]:.4f} " \
                                              f"(limits {lim[j, 0]:.4f}..{lim[j, 1]:.4f})"
    empty = [name for name, q, _ in segs if not len(q)]
    ok = worst <= LIMIT_EPS and n > 0 and not empty
    detail = where if worst > LIMIT_EPS else ("empty segments: " + ", ".join(empty) if empty else "")
    return Check("trajectory.limits", PASS if ok else FAIL, {"max_violation": worst, "waypoints": n}, LIMIT_EPS,
                 "World.joint_limits per waypoint", detail)


def _gap(names_a, q_a, names_b, q_b) -> float:
    """Largest |difference| (rad) over the joints two configurations share."""
    b = dict(zip(names_b, map(float, q_b)))
    return max((abs(float(x) - b[n]) for n, x in zip(names_a, q_a) if n in b), default=0.0)


def check_trajectory_continuity(ctx: _Ctx) -> Check:
    """The segments join up into one path: the first starts at ``trajectory.home``, each starts where
    the one before ends, the push segment ``slide`` runs through the slide's own waypoints, and the
    path reaches ``grasp.joints`` (the segment into the grasp ends there, the lift starts there)."""
    plan, src, segs = ctx.plan, ctx.source, ctx.extra["segments"]
    gaps: list[tuple[float, str]] = []
    home = plan["trajectory"].get("home")
    if home and segs and len(segs[0][1]):
        h = JointState.from_dict(home, file=src, where="trajectory.home")
        gaps.append((_gap(h.names, h.positions, segs[0][2], segs[0][1][0]),
                     f"{segs[0][0]} starts off trajectory.home"))
    for (n1, q1, j1), (n2, q2, j2) in zip(segs, segs[1:]):
        if len(q1) and len(q2):
            gaps.append((_gap(j1, q1[-1], j2, q2[0]), f"{n2} does not start where {n1} ends"))
    g = plan.get("grasp")
    if isinstance(g, dict) and g.get("joints"):
        gj = JointState.from_dict(g["joints"], file=src, where="grasp.joints")
        for name, q, names in segs:
            if name.endswith("->grasp") and len(q):
                gaps.append((_gap(names, q[-1], gj.names, gj.positions), f"{name} does not end at grasp.joints"))
            if name.startswith("grasp->") and len(q):
                gaps.append((_gap(names, q[0], gj.names, gj.positions), f"{name} does not start at grasp.joints"))
    pushed = (plan.get("slide") or {}).get("waypoints") or []
    for name, q, names in segs:
        if name == "slide" and pushed:
            if len(q) != len(pushed):
                gaps.append((float("inf"), f"segment slide has {len(q)} waypoints, the slide {len(pushed)}"))
                continue
            for k, w in enumerate(pushed):
                wj = JointState.from_dict(w["joints"], file=src, where=f"slide.waypoints[{k}].joints")
                gaps.append((_gap(names, q[k], wj.names, wj.positions),
                             f"segment slide leaves the push at waypoint {k}"))
    worst = max(gaps, default=(0.0, ""))
    bad = worst[0] > LIMIT_EPS
    return Check("trajectory.continuity", FAIL if bad else PASS, {"max_gap": worst[0], "joins": len(gaps)},
                 LIMIT_EPS, "own comparison of the joints shared at each join",
                 f"{worst[1]} ({worst[0]:.4g} rad)" if bad else "")


def _object_rule(name: str, recorded: bool = False) -> str:
    """Where the object is during a segment: ``lift`` held by the palm; a push (``slide``,
    ``restart-slide-<i>``: checked by the physics replay) ignored; a segment that records its
    ``object_pose`` there; else by name, ``home``/``pre-slide`` at pose_initial, the rest at the grasp pose."""
    n = name.lower()
    if recorded:
        return "recorded"
    if "lift" in n:
        return "attached"
    if "slide" in n and "->" not in n:
        return "ignored"
    if n.startswith("home") or n.endswith(("pre-slide", "slide-start", "slide")):
        return "initial"
    return "final"


def check_trajectory_collision(ctx: _Ctx, world) -> Check:
    """Interpolate at <= RESOLUTION rad and check every configuration with World.collision_fn."""
    plan, segs = ctx.plan, ctx.extra["segments"]
    T_init = pose_to_matrix(ctx.trial.pose_initial)
    final = (plan.get("grasp") or {}).get("object_pose") or (plan.get("slide") or {}).get("object_pose_final")
    T_final = _pose(final, "grasp.object_pose", ctx.source) if final else T_init
    obj = ctx.trial.obj
    body = world.add_object(obj.mesh, obj.spec.mass, T_init, name=obj.name, visual=False)
    checked, colliding, first, max_step = 0, 0, None, 0.0
    rules = {}
    raw = plan["trajectory"].get("segments") or []
    for i, (name, q, names) in enumerate(segs):
        if not len(q):
            continue
        at = raw[i].get("object_pose") if isinstance(raw[i], dict) else None
        rule = rules[name] = _object_rule(name, at is not None)
        moving = [j for j in range(len(names)) if np.ptp(q[:, j]) > 1e-12] or list(range(len(names)))
        world.set_joints(dict(zip(names, q[0])), couple=False)
        T_rest = _pose(at, f"trajectory.segments[{i}].object_pose", ctx.source) if at is not None else None
        world.set_object_pose(body, T_rest if T_rest is not None else
                              T_final if rule in ("final", "attached") else T_init)
        mnames = [names[j] for j in moving]
        kw: dict[str, Any] = {"body_tol": {body: OBJECT_TOLERANCE}}
        if rule == "attached":
            kw = {"attached": (body, world.hand.palm_link), "body_tol": {body: OBJECT_TOLERANCE,
                                                                            world.table: OBJECT_TOLERANCE}}
        elif rule == "ignored":
            kw = {"ignore_bodies": [body]}
        collide = world.collision_fn(mnames, **kw)
        qm = q[:, moving]
        if len(q) > 1:
            max_step = max(max_step, float(np.max(np.abs(np.diff(q, axis=0)))))
        for k in range(len(qm)):
            pts = [qm[k]] if k == 0 else _between(qm[k - 1], qm[k])
            for x in pts:
                checked += 1
                if collide(x):
                    colliding += 1
                    if first is None:
                        first = (name, k, _describe(world, body, rule))
    ok = colliding == 0 and checked > 0
    detail = "" if first is None else f"first in {first[0]} near waypoint {first[1]}: {first[2]}"
    return Check("trajectory.collision", PASS if ok else FAIL,
                 {"configurations": checked, "colliding": colliding, "max_waypoint_step": max_step,
                  "object": rules},
                 {"resolution": RESOLUTION, "penetration": constants.MAX_PENETRATION, "object": OBJECT_TOLERANCE},
                 "World.collision_fn on linear interpolation", detail)


def _between(a: np.ndarray, b: np.ndarray) -> list[np.ndarray]:
    """Points after ``a`` up to and including ``b``, at most RESOLUTION apart (max-norm)."""
    n = max(1, math.ceil(float(np.max(np.abs(b - a))) / RESOLUTION - 1e-9))
    return [a + (b - a) * (i / n) for i in range(1, n + 1)]


def _describe(world, body: int, rule: str) -> str:
    """The deepest penetration at the robot's current configuration (collision_fn left it there)."""
    hits = world.robot_collisions(exclude=[body] if rule == "ignored" else [], tol=constants.MAX_PENETRATION)
    if not hits:
        return "the held object penetrates the scene" if rule == "attached" else "collision"
    link, other, d = min(hits, key=lambda h: h[2])
    return f"{link} with {other} ({-d * 1000:.1f} mm)"


# -- slide ------------------------------------------------------------------------------------


def _replay_push(ctx: _Ctx, s: dict, T0: np.ndarray, where: str) -> tuple[dict, list[tuple[float, float]]]:
    """Replay one recorded push from ``T0``; returns the simulation and the pose error per waypoint."""
    from pregrasp_cli.phases import slide_physics as sp

    src, wps = ctx.source, s["waypoints"]
    palm = [_pose(w["hand_pose_commanded"], f"{where}.waypoints[{k}].hand_pose_commanded", src)
            for k, w in enumerate(wps)]
    times = [float(w["t"]) for w in wps]
    j0 = JointState.from_dict(wps[0]["joints"], file=src, where=f"{where}.waypoints[0].joints").as_map()
    press = np.asarray(s["press_direction"], float)
    gap = float(s.get("press_gap") or 0.0)  # the fingers' start distance, part of the commanded press depth
    backoff = float(s.get("press_backoff") or 0.0)  # how far back the hand starts (the fingers' penetration)
    rigid = sp.pushed_rigid(s)  # plans from before it was recorded pushed jointed
    obj = ctx.trial.obj
    with _world(ctx) as world:
        arm = set(world.arm_joint_names)
        hand = {n: v for n, v in j0.items() if n not in arm}
        sim = sp.push(world, obj.mesh, obj.spec.mass, T0, palm, times, hand, press, friction=obj.spec.friction,
                      gap=gap, backoff=backoff, rigid=rigid)
    errs = [_pose_error(T, _pose(w["object_pose"], f"{where}.waypoints[{k}].object_pose", src))
            for k, (T, w) in enumerate(zip(sim["object_poses"], wps))]
    return sim, errs


def _replay_restarts(ctx: _Ctx) -> tuple[np.ndarray | None, list[str], float, float]:
    """Replay the pushes a restarted plan performed before its slide (``plan.restarts``), from
    ``object.pose_initial``, each from where the last left the object; returns the pose they leave
    it at (None without restarts), what broke, and the largest position and angle errors."""
    restarts = (ctx.plan.get("plan") or {}).get("restarts") or []
    if not restarts:
        return None, [], 0.0, 0.0
    T = pose_to_matrix(ctx.trial.pose_initial)
    bad, worst_d, worst_a = [], 0.0, 0.0
    for i, r in enumerate(restarts):
        s, where = r["slide"], f"plan.restarts[{i}].slide"
        T0 = _pose(s["object_pose_initial"], f"{where}.object_pose_initial", ctx.source)
        d0, a0 = _pose_error(T, T0)
        if d0 > POSITION_TOLERANCE or a0 > ANGLE_TOLERANCE:
            bad.append(f"{where} starts {d0 * 1000:.1f} mm from where the object was")
        sim, errs = _replay_push(ctx, s, T0, where)
        d, a = _pose_error(sim["T_final"], _pose(s["object_pose_final"], f"{where}.object_pose_final", ctx.source))
        push_d, push_a = max(d, *(e[0] for e in errs)), max(a, *(e[1] for e in errs))
        worst_d, worst_a = max(worst_d, push_d), max(worst_a, push_a)
        if push_d > POSITION_TOLERANCE or push_a > ANGLE_TOLERANCE:
            bad.append(f"{where} replays {d * 1000:.1f} mm / {math.degrees(a):.1f} deg from its recorded end")
        T = sim["T_final"]
    return T, bad, worst_d, worst_a


def _arm_off_the_push(ctx: _Ctx, wps: list) -> list[str]:
    """The push is replayed along the commanded palm poses; the arm joints recorded beside them must
    put the palm there within the replay's own tolerances (:data:`POSITION_TOLERANCE`,
    :data:`ANGLE_TOLERANCE`), or a robot sent the joints would push elsewhere than the replay. (The
    slide's IK accepts 5 mm / 3 deg; Table 2's cd 14 has one corrected waypoint 5.3 mm off.)"""
    src = ctx.source
    worst = (0.0, 0.0, -1)
    with _world(ctx) as world:
        for k, w in enumerate(wps):
            if "hand_pose_commanded" not in w or "joints" not in w:
                continue
            world.set_joints(JointState.from_dict(w["joints"], file=src, where=f"slide.waypoints[{k}].joints"),
                             couple=False)
            d, a = _pose_error(world.link_pose(world.hand.palm_link),
                               _pose(w["hand_pose_commanded"], f"slide.waypoints[{k}].hand_pose_commanded", src))
            if max(d / POSITION_TOLERANCE, a / ANGLE_TOLERANCE) > max(worst[0] / POSITION_TOLERANCE,
                                                                      worst[1] / ANGLE_TOLERANCE):
                worst = (d, a, k)
    d, a, k = worst
    if d <= POSITION_TOLERANCE and a <= ANGLE_TOLERANCE:
        return []
    return [f"waypoint {k}: the recorded joints put the palm {d * 1000:.1f} mm / {math.degrees(a):.1f} deg "
            "from its commanded pose"]


def check_slide_replay(ctx: _Ctx) -> Check:
    """Replay the recorded push on a fresh World; compare object poses along the way and at the end.

    A restarted plan first replays the pushes of ``plan.restarts``; its slide must start where they
    left the object."""
    s, src = ctx.plan["slide"], ctx.source
    T_final_rec = _pose(s["object_pose_final"], "slide.object_pose_final", src)
    T0 = _pose(s.get("object_pose_initial") or ctx.plan["object"]["pose_initial"], "slide.object_pose_initial", src)
    T_restart, bad, r_d, r_a = _replay_restarts(ctx)
    if T_restart is not None:
        d0, a0 = _pose_error(T_restart, T0)
        if d0 > POSITION_TOLERANCE or a0 > ANGLE_TOLERANCE:
            bad.append(f"slide starts {d0 * 1000:.1f} mm / {math.degrees(a0):.1f} deg from where the restarts "
                       "left the object")
    restarted = {"restarts": len((ctx.plan.get("plan") or {}).get("restarts") or []),
                 "restart_position_error": r_d, "restart_angle_error_deg": math.degrees(r_a)} \
        if T_restart is not None else {}
    wps = s.get("waypoints") or []
    tol = {"position": POSITION_TOLERANCE, "angle_deg": math.degrees(ANGLE_TOLERANCE)}
    if not wps:
        if not s.get("already_in_region"):
            ctx.extra["T_slide_final"] = T_final_rec
            return _skip("slide.replay", "no push recorded (the slide phase found no verified path)")
        d, a = _pose_error(T0, T_final_rec)
        ctx.extra["T_slide_final"] = T0
        ok = d <= POSITION_TOLERANCE and a <= ANGLE_TOLERANCE and not bad
        return Check("slide.replay", PASS if ok else FAIL, {"final_position_error": d, "final_angle_error_deg":
                     math.degrees(a), **restarted}, tol, "no push (already in F): final pose == initial pose",
                     "; ".join(bad))
    sim, errs = _replay_push(ctx, s, T0, "slide")
    bad += _arm_off_the_push(ctx, wps)
    path_d = max(e[0] for e in errs)
    path_a = max(e[1] for e in errs)
    d, a = _pose_error(sim["T_final"], T_final_rec)
    ctx.extra["T_slide_final"] = sim["T_final"]
    worst = int(np.argmax([max(e[0] / POSITION_TOLERANCE, e[1] / ANGLE_TOLERANCE) for e in errs]))
    ok = max(d, path_d) <= POSITION_TOLERANCE and max(a, path_a) <= ANGLE_TOLERANCE
    detail = "" if ok else (f"final pose {d * 1000:.1f} mm / {math.degrees(a):.1f} deg from the recorded one; "
                            f"worst waypoint {worst}: {errs[worst][0] * 1000:.1f} mm / "
                            f"{math.degrees(errs[worst][1]):.1f} deg")
    detail = "; ".join([detail] * bool(detail) + bad)
    return Check("slide.replay", PASS if ok and not bad else FAIL,
                 {"final_position_error": d, "final_angle_error_deg": math.degrees(a), "path_position_error": path_d,
                  "path_angle_error_deg": math.degrees(path_a), "waypoints": len(wps),
                  "contact_fraction": float(np.mean(sim["contact"])), **restarted},
                 tol, "slide_physics.push on a fresh World along the recorded commanded palm poses", detail)


def _inside(poly: np.ndarray, p: np.ndarray) -> bool:
    """Even-odd ray test, boundary counted inside (any simple polygon)."""
    if _boundary_distance(poly, p) <= 1e-9:
        return True
    x, y, inside = p[0], p[1], False
    for i in range(len(poly)):
        (x1, y1), (x2, y2) = poly[i - 1], poly[i]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def _boundary_distance(poly: np.ndarray, p: np.ndarray) -> float:
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18), 0, 1)
    return float(np.min(np.linalg.norm(p - (a + t[:, None] * ab), axis=1)))


def check_slide_region(ctx: _Ctx) -> Check:
    """The (replayed) final pose: mesh centroid inside F, upright within 10 deg, overhang in bounds
    (and at least ``min_overhang`` m when the plan records one); a pushed object recorded in F lies
    at least the plan's ``in_region_margin`` (m) inside it at its recorded final pose."""
    s = ctx.plan["slide"]
    region = s.get("final_region") or {}
    if isinstance(region, list):  # the polygon of conventions.md; the rest of F under final_region_info
        region = {**(s.get("final_region_info") or {}), "polygon": region}
    poly = np.asarray(region.get("polygon") or [], float).reshape(-1, 2)
    T = ctx.extra.get("T_slide_final")
    if T is None:
        T = _pose(s["object_pose_final"], "slide.object_pose_final", ctx.source)
    mesh = ctx.trial.obj.mesh
    c = transform_points(T, np.asarray(mesh.centroid)[None])[0]
    value: dict[str, Any] = {"centroid_xy": c[:2], "tilt_deg": math.degrees(tilt_angle(T[:3, :3]))}
    problems = []
    if len(poly) < 3:
        problems.append("F is empty")
    else:
        inside = _inside(poly, c[:2])
        value["distance_to_boundary"] = _boundary_distance(poly, c[:2]) * (1 if inside else -1)
        if not inside:
            problems.append(f"centroid {-value['distance_to_boundary'] * 1000:.1f} mm outside F")
    margin = s.get("in_region_margin")  # the slide's own rule for the recorded pose (plans since it was added)
    if margin and s.get("in_final_region") and s.get("waypoints") and len(poly) >= 3:
        rec = _pose(s["object_pose_final"], "slide.object_pose_final", ctx.source)
        rc = transform_points(rec, np.asarray(mesh.centroid)[None])[0][:2]
        value["recorded_distance_to_boundary"] = _boundary_distance(poly, rc) * (1 if _inside(poly, rc) else -1)
        if value["recorded_distance_to_boundary"] < float(margin) - 1e-9:
            problems.append(f"recorded final centroid {value['recorded_distance_to_boundary'] * 1000:.1f} mm inside F "
                            f"< in_region_margin {float(margin) * 1000:.1f} mm")
    if value["tilt_deg"] > math.degrees(MAX_TILT):
        problems.append(f"tilted {value['tilt_deg']:.1f} deg")
    if region.get("edge_x") is not None and region.get("overhang") is not None:
        v = transform_points(T, mesh.vertices)
        e = float(np.ptp(v[:, 0]))
        over = float(np.clip((region["edge_x"] - v[:, 0].min()) / max(e, 1e-9), 0, 1))
        value["overhang"] = over
        lo, hi = region["overhang"]
        if not lo - 1e-9 <= over <= hi + 1e-9:
            problems.append(f"overhang {over:.2f} outside [{lo}, {hi}]")
        least = region.get("min_overhang") or 0.0
        if over * e < least - 1e-9:
            problems.append(f"sticks out {over * e * 1000:.1f} mm < {least * 1000:.0f} mm")
    which = "replayed" if ctx.extra.get("replayed") else "recorded"
    return Check("slide.in_region", FAIL if problems else PASS, value,
                 {"max_tilt_deg": math.degrees(MAX_TILT), "overhang": region.get("overhang"),
                  "min_overhang": region.get("min_overhang"), "in_region_margin": margin},
                 f"own point-in-polygon on the {which} final pose", "; ".join(problems))


# -- grasp ------------------------------------------------------------------------------------


def _grasp_inputs(ctx: _Ctx):
    g, src = ctx.plan["grasp"], ctx.source
    from pregrasp_cli.model import Contact

    contacts = [Contact.from_dict(c, file=src, where=f"grasp.contacts[{k}]") for k, c in enumerate(g["contacts"])]
    T_obj = _pose(g["object_pose"], "grasp.object_pose", src)
    joints = JointState.from_dict(g["joints"], file=src, where="grasp.joints")
    return contacts, T_obj, joints


def _grasp_world(ctx: _Ctx):
    """The World of the grasp checks: the plan's, or for a strategy grasp planned with another hand
    than the plan's robot (``grasp.hand``, after a slide by the five-finger hand) one with that hand."""
    from pregrasp_cli.phases.context import cached_hand, cached_robot_urdf
    from pregrasp_cli.sim import World

    name = ctx.plan["grasp"].get("hand")
    if ctx.plan["grasp"].get("mode") != "strategy" or not name or name == ctx.trial.hand.name:
        return _world(ctx)
    spec = cached_hand(name)
    return World(ctx.trial.scene, spec, robot_urdf=cached_robot_urdf(spec, ctx.trial.scene.robot.arm))


def _strategy_link_distances(ctx: _Ctx, world, body: int, contacts) -> list[float]:
    """Each contact's link distance (m) to the object, the hand alone at ``grasp.palm_pose`` with its
    digits at ``grasp.contact_joints``."""
    from pregrasp_cli.sim.free_hand import FreeHand

    g, src = ctx.plan["grasp"], ctx.source
    q = JointState.from_dict(g["contact_joints"], file=src, where="grasp.contact_joints")
    hand = FreeHand(world, _pose(g["palm_pose"], "grasp.palm_pose", src), q.as_map(), max_force=1.0)
    names = {i: n for n, i in hand.links.items()}
    best: dict[str, float] = {}
    for r in world._p.getClosestPoints(hand.body, body, 0.05):  # one query for the whole hand
        n = names.get(r[3], "?")
        best[n] = min(best.get(n, float("inf")), float(r[8]))
    return [best.get(c.link, float("inf")) for c in contacts]


def check_grasp_contacts(ctx: _Ctx) -> Check:
    """Contacts on the mesh surface (object frame, trimesh) and each contact's link at the object."""
    contacts, T_obj, joints = _grasp_inputs(ctx)
    if not contacts:
        return _fail("grasp.contacts_on_surface", "no contacts recorded")
    obj = ctx.trial.obj
    pts = transform_points(invert(T_obj), np.array([c.position for c in contacts]))
    _, normals, dist = project_to_surface(obj.mesh, pts)
    n_obj = np.array([c.normal for c in contacts]) @ T_obj[:3, :3]  # recorded normals in the object frame
    cos = np.einsum("ij,ij->i", normals, n_obj) / np.maximum(np.linalg.norm(n_obj, axis=1), 1e-12)
    g = ctx.plan["grasp"]
    strategy = g.get("mode") == "strategy"
    with _grasp_world(ctx) as world:
        body = world.add_object(obj.mesh, obj.spec.mass, T_obj, name=obj.name, visual=False)
        convex = world.objects[body].collision == "convex"
        if strategy:  # a hand alone at the planned palm pose, digits at contact (no arm: B3 plans the hand)
            link_d, T_palm = _strategy_link_distances(ctx, world, body, contacts), None
        else:
            world.set_joints(joints, couple=False)
            T_palm = world.link_pose(world.hand.palm_link)
            link_d = []
            for c in contacts:
                rows = world.closest_points(world.robot, body, 0.05, link_a=c.link) \
                    if c.link in world.link_index else []
                link_d.append(min((r.distance for r in rows), default=float("inf")))
    tol = SURFACE_TOLERANCE if convex else SURFACE_TOLERANCE_CONCAVE
    bad = [f"contact {k} ({c.link}) {dist[k] * 1000:.1f} mm off the surface" for k, c in enumerate(contacts)
           if dist[k] > tol]
    bad += [f"contact {k}: link {c.link} is {link_d[k] * 1000:.1f} mm from the object at grasp.joints"
            for k, c in enumerate(contacts) if link_d[k] > LINK_TOLERANCE]
    value = {"contacts": len(contacts), "max_surface_distance": float(np.max(dist)),
             "max_link_distance": float(max(link_d)),
             "max_normal_angle_deg": float(np.degrees(np.arccos(np.clip(cos, -1, 1))).max())}
    recorded = g.get("hand_pose")
    if recorded and T_palm is not None:  # the pose a robot is sent to is the palm's at the recorded joints
        d, a = _pose_error(T_palm, _pose(recorded, "grasp.hand_pose", ctx.source))
        value["hand_pose_error"] = {"position": d, "angle_deg": math.degrees(a)}
        if max(d, a) > CONTINUITY_TOLERANCE:
            bad.insert(0, f"grasp.hand_pose lies {d * 1000:.2f} mm and {math.degrees(a):.2f} deg from the palm "
                          "at grasp.joints")
    slid = (ctx.plan.get("slide") or {}).get("object_pose_final")
    if slid:  # the object is grasped where the slide left it: nothing moves it in between
        d, a = _pose_error(T_obj, _pose(slid, "slide.object_pose_final", ctx.source))
        value["from_slide_end"] = {"position": d, "angle_deg": math.degrees(a)}
        if max(d, a) > CONTINUITY_TOLERANCE:
            bad.insert(0, f"grasp.object_pose lies {d * 1000:.2f} mm and {math.degrees(a):.2f} deg from where "
                          "the slide left the object (slide.object_pose_final)")
    return Check("grasp.contacts_on_surface", FAIL if bad else PASS, value,
                 {"surface": tol, "link": LINK_TOLERANCE, "from_slide_end": CONTINUITY_TOLERANCE},
                 "geometry.project_to_surface in the object frame; World.closest_points per link", "; ".join(bad[:4]))


def check_grasp_epsilon(ctx: _Ctx) -> Check:
    """Recompute force closure and epsilon from the recorded contacts and metric settings."""
    from pregrasp_cli.quality import DEFAULT_MU, evaluate_grasp

    g = ctx.plan["grasp"]
    contacts, T_obj, _ = _grasp_inputs(ctx)
    eps = g.get("epsilon") or {}
    mu = float((g.get("friction") or {}).get("metric_mu", DEFAULT_MU))
    from pregrasp_cli.phases.grasp import contact_friction

    physical = contact_friction(ctx.trial.scene.friction.hand_object, ctx.trial.obj.spec.friction)
    if mu > physical + 1e-12:
        return _fail("grasp.epsilon", f"grasp.friction.metric_mu {mu:g} exceeds the friction the physics has "
                                      f"({physical:g}: the scene's hand_object times object.friction)")
    mesh = ctx.trial.obj.mesh
    center = transform_points(T_obj, np.asarray(mesh.center_mass)[None])[0]
    want_linf = eps.get("linf") is not None
    q = evaluate_grasp(contacts, mu=mu, center=center, vertices=transform_points(T_obj, mesh.vertices), linf=want_linf)
    rec_l1 = float(eps.get("l1", float("nan")))
    problems = []
    if bool(g.get("force_closure")) != q.force_closure:
        problems.append(f"force closure recomputed {q.force_closure}, recorded {g.get('force_closure')}")
    if not abs(q.epsilon_l1 - rec_l1) <= EPSILON_ABS + EPSILON_REL * abs(rec_l1):
        problems.append(f"epsilon L1 {q.epsilon_l1:.6g} != recorded {rec_l1:.6g}")
    value = {"epsilon_l1": q.epsilon_l1, "recorded_l1": rec_l1, "force_closure": q.force_closure, "mu": mu}
    if want_linf:
        value.update(epsilon_linf=q.epsilon_linf, recorded_linf=eps["linf"])
        if not abs(q.epsilon_linf - float(eps["linf"])) <= EPSILON_ABS + EPSILON_REL * abs(float(eps["linf"])):
            problems.append(f"epsilon Linf {q.epsilon_linf:.6g} != recorded {eps['linf']:.6g}")
    return Check("grasp.epsilon", FAIL if problems else PASS, value, {"abs": EPSILON_ABS, "rel": EPSILON_REL},
                 "quality.evaluate_grasp from the recorded contacts", "; ".join(problems))


def check_grasp_lift(ctx: _Ctx) -> Check:
    """Re-run the lift test from the recorded grasp on a fresh World."""
    from pregrasp_cli.phases.grasp_lift import FINGER_TORQUE, MAX_DISPLACEMENT, MAX_ROTATION, lift_test

    g = ctx.plan["grasp"]
    if g.get("mode") == "strategy":
        return _skip("grasp.lift", "a strategy grasp is planned kinematically (method.md B3): no lift test to replay")
    if ctx.store is None:
        return _skip("grasp.lift", "no template database to read the grasp type from")
    try:
        grasp = ctx.store.get("grasp_type", g["grasp_type"])
    except PregraspError as exc:
        return _skip("grasp.lift", f"grasp type not available: {exc}")
    _, _, joints = _grasp_inputs(ctx)
    # the recorded pose itself, not its matrix: a quaternion -> matrix -> quaternion round trip moves
    # the last bits, and the lift is chaotic near the slip limit (9.5 mm recorded, 10.04 mm replayed)
    pose = Pose.from_dict(g["object_pose"], file=ctx.source, where="grasp.object_pose")
    recorded = g.get("lift_test") or {}
    torque = float(recorded.get("finger_torque", FINGER_TORQUE))
    from pregrasp_cli.sim import silence_stdout

    with _world(ctx) as world, silence_stdout():
        r = lift_test(world, ctx.trial.obj, pose, grasp, joints, finger_torque=torque,
                      seed=int(ctx.plan.get("seed", 0)), lifted_by=recorded.get("lifted_by", "arm"))
    value = {"passed": r.passed, "object_displacement": r.object_displacement,
             "object_rotation": r.object_rotation, "object_rise": r.object_rise,
             "hand_rise": r.hand_rise, "recorded_passed": recorded.get("passed"),
             "recorded_displacement": recorded.get("object_displacement")}
    return Check("grasp.lift", PASS if r.passed else FAIL, value, {"max_displacement": MAX_DISPLACEMENT,
                                                                   "max_rotation": MAX_ROTATION},
                 "grasp_lift.lift_test on a fresh World", "" if r.passed else r.reason)


