"""``pregrasp verify``: re-check a plan from its file alone (issue "Inspecting plans: render and verify").

:func:`verify_plan` replays a plan in fresh Worlds and reports one :class:`Check` per property,
each ``pass``, ``fail`` or ``skipped`` (the plan has no section for it) with the measured value and
the tolerance it was held to:

``envelope``
    schema, version, units, the sections a replay needs (robot.urdf, environment, object mesh path +
    sha256 + mass + pose_initial, scene), the mesh file's sha256, the robot URDF on disk, and the
    environment section agreeing with the scene dict the Worlds are built from.
``sections``
    every phase section present parses as its ``pregrasp_cli.results`` record.
``trajectory.limits`` / ``trajectory.continuity`` / ``trajectory.collision``
    every waypoint within the World's joint limits (1e-6 rad); the segments one path (the first from
    ``trajectory.home``, each from where the one before ends, the push segment through the slide's
    waypoints, into and out of ``grasp.joints``; 1e-6 rad); consecutive waypoints interpolated
    linearly at <= :data:`RESOLUTION` rad (max-norm) and every configuration checked by
    ``World.collision_fn`` (robot vs table, floor, pedestal, itself: 2 mm penetration; vs the object:
    :data:`OBJECT_TOLERANCE`; see :func:`_object_rule` for where the object is per segment).
``slide.replay`` / ``slide.in_region``
    the recorded push (commanded palm poses, times, hand joints, press direction) replayed through
    physics on a fresh World (``slide_physics.push``, the mechanism the slide phase records); the
    replayed object poses at every waypoint and at the end must lie within 1 cm and 5 deg of the
    recorded ones (with the same pybullet build the replay is the slide's push bit for bit: the
    slide commands the poses as recorded, each push on a reset client), and each waypoint's arm
    joints must put the palm within those tolerances of its commanded pose; the replayed final pose
    (own code) must have its mesh centroid inside F, stand upright within 10 deg and meet F's
    overhang bound, and a recorded final pose claimed in F must lie ``slide.in_region_margin`` inside it.
    The in-region check is skipped for a plan that reports that its slide missed F
    (:func:`slide_missed_f`): a failure reported honestly passes, its pushes still replayed.
    A plan that restarted replays the pushes of ``plan.restarts`` first, from ``object.pose_initial``
    (each within the same tolerances), and its slide must start where they left the object.
``grasp.contacts_on_surface``
    every contact, taken into the object frame at ``grasp.object_pose``, within
    :data:`SURFACE_TOLERANCE` of the mesh surface (trimesh, ``geometry.project_to_surface``); and
    every contact's link within :data:`LINK_TOLERANCE` of the object at ``grasp.joints``; after a
    slide, ``grasp.object_pose`` is where the slide left the object (``slide.object_pose_final``,
    within :data:`CONTINUITY_TOLERANCE`).
``grasp.epsilon``
    ``quality.evaluate_grasp`` recomputed from the recorded contacts with the recorded metric mu;
    force closure must agree and epsilon (L1, and Linf when recorded) within 1e-6 + 0.1 %.
``grasp.lift``
    ``grasp_lift.lift_test`` re-run on a fresh World from the recorded grasp (template from the
    store, recorded finger torque and ``lifted_by``, the arm for plans without it, the plan's seed); it
    must hold.

A plan passes when no check fails (skipped checks are listed as skipped, not as passed; with
``strict`` they fail the plan too). A check is skipped only where the plan claims nothing it could
test: a plan that reports success fails the checks of a section its success rests on and that it
lacks (:func:`claimed_sections`). The package does no printing; the CLI writes the report.
Layout: ``base`` (tolerances, :class:`Check`), ``replay`` (the trajectory, slide and grasp checks),
this module (envelope, sections, the driver :func:`verify_plan` / :func:`verify_path`).
"""


from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.errors import InputError, PregraspError
from pregrasp_cli.model import Pose, Scene
from pregrasp_cli.planio import PHASES, check_plan, load_json, scan_folder, sha256_file
from pregrasp_cli.verify.base import CHECKS, FAIL, PASS, SKIPPED, Check, _Ctx, _fail, _skip, _world
from pregrasp_cli.verify.replay import (
    check_grasp_contacts, check_grasp_epsilon, check_grasp_lift, check_slide_region, check_slide_replay,
    check_trajectory_collision, check_trajectory_continuity, check_trajectory_limits, _segments,
)

# -- envelope ---------------------------------------------------------------------------------


def check_envelope(ctx: _Ctx) -> Check:
    """Schema, version, units, the replay inputs, the mesh's sha256 and environment vs scene."""
    plan, problems = ctx.plan, []
    if plan.get("phase") not in PHASES:
        problems.append(f"phase {plan.get('phase')!r} is not one of {', '.join(PHASES)}")
    if plan.get("units") != constants.UNITS:
        problems.append(f"units {plan.get('units')!r} != {constants.UNITS!r}")
    need = {"robot": ("urdf", "base_pose"), "environment": ("gravity", "table", "friction"),
            "object": ("mesh", "sha256", "mass") + (("pose_initial",) if plan.get("phase") != "classify" else ()),
            "scene": ()}
    for sec, keys in need.items():
        if not isinstance(plan.get(sec), dict):
            problems.append(f"{sec}: missing")
            continue
        problems += [f"{sec}.{k}: missing" for k in keys if plan[sec].get(k) is None]
    value: dict[str, Any] = {}
    obj = plan.get("object") or {}
    mesh = obj.get("mesh")
    if mesh:
        if Path(mesh).is_file():
            value["mesh_sha256"] = sha256_file(mesh)
            if obj.get("sha256") and value["mesh_sha256"] != obj["sha256"]:
                problems.append(f"object.sha256: mesh {mesh} has changed (sha256 {value['mesh_sha256'][:12]}... "
                                f"!= recorded {str(obj['sha256'])[:12]}...)")
        else:
            problems.append(f"object.mesh: no such file {mesh}")
    urdf = (plan.get("robot") or {}).get("urdf")
    if urdf and not Path(urdf).is_file():
        problems.append(f"robot.urdf: no such file {urdf}")
    if ctx.trial is not None:
        problems += _environment_vs_scene(plan, ctx.trial.scene)
    elif ctx.why_no_trial:
        problems.append(ctx.why_no_trial)
    value["problems"] = len(problems)
    return Check("envelope", FAIL if problems else PASS, value, "exact",
                 "fields present, mesh sha256 recomputed, environment == scene", "; ".join(problems))


def check_sections(ctx: _Ctx) -> Check:
    """Every phase section present parses as its ``results`` record (the contract fields and types)."""
    from pregrasp_cli.results import SECTIONS, parse_section

    present = [n for n in SECTIONS if n in ctx.plan]
    problems = []
    for name in present:
        try:
            parse_section(ctx.plan, name, source=ctx.source)
        except PregraspError as exc:
            problems.append(str(exc)[:200])
    return Check("sections", FAIL if problems else PASS, {"sections": present}, "results records",
                 "results.parse_section per section", "; ".join(problems))


def _environment_vs_scene(plan: dict[str, Any], scene: Scene) -> list[str]:
    env, out = plan.get("environment") or {}, []
    if not np.allclose(env.get("gravity", []), scene.gravity):
        out.append("environment.gravity differs from scene.gravity")
    fr = env.get("friction") or {}
    if (fr.get("hand_object"), fr.get("object_table")) != (scene.friction.hand_object, scene.friction.object_table):
        out.append("environment.friction differs from scene.friction")
    size = (env.get("table") or {}).get("size")
    if size is None or not np.allclose(size, scene.table.size):
        out.append("environment.table.size differs from scene.table.size")
    return out


def _build_trial(ctx: _Ctx) -> None:
    """The trial from the plan (scene dict, hand, mesh + mass + pose); the sha256 is the envelope's job."""
    from pregrasp_cli import assets
    from pregrasp_cli.phases.context import make_trial

    plan, src = ctx.plan, ctx.source
    try:
        scene = Scene.from_dict(plan["scene"], file=src, where="scene")
        assets.check_scene(scene, src, where="scene")
        obj_sec, robot = plan["object"], plan["robot"]
        obj = assets.load_object(obj_sec["mesh"], mass=obj_sec.get("mass"))
        pose = obj_sec.get("pose_initial")
        pose = None if pose is None else Pose.from_dict(pose, file=src, where="object.pose_initial")
        ctx.trial = make_trial(obj, scene, hand=robot.get("hand_ref") or robot.get("hand"),
                               seed=int(plan.get("seed", 0)), pose=pose, hand_from=(src, "robot.hand"))
    except KeyError as exc:
        ctx.why_no_trial = f"{exc.args[0]}: missing"
    except (PregraspError, TypeError, ValueError) as exc:
        ctx.why_no_trial = f"cannot rebuild the trial: {exc}"



# -- driver -----------------------------------------------------------------------------------


def _run(name: str, fn, *args) -> Check:
    t0 = time.perf_counter()
    try:
        c = fn(*args)
    except (PregraspError, KeyError, TypeError, ValueError, AttributeError) as exc:
        what = f"{exc.args[0]}: missing" if isinstance(exc, KeyError) else str(exc)
        c = _fail(name, f"cannot check: {what}")
    c.seconds = time.perf_counter() - t0
    return c


def verify_plan(plan: Any, source: str = "plan", *, store=None, strict: bool = False) -> dict[str, Any]:
    """Verify one plan (a parsed JSON value); returns the report (never raises for a bad plan).

    Returns ``{"plan", "phase", "passed", "counts": {pass, fail, skipped}, "checks": [Check.to_dict()],
    "seconds"}``; ``passed`` is True when no check failed (and, with ``strict``, none was skipped).
    """
    t0 = time.perf_counter()
    checks: list[Check] = []
    try:
        plan = check_plan(plan, source)
    except PregraspError as exc:
        checks.append(_fail("envelope", str(exc)))
        checks += [_skip(n, "the envelope is unreadable") for n in CHECKS[1:]]
        return _report(source, plan if isinstance(plan, dict) else {}, checks, strict, t0)
    ctx = _Ctx(plan, source, store=store)
    _build_trial(ctx)
    checks.append(_run("envelope", check_envelope, ctx))
    checks.append(_run("sections", check_sections, ctx))
    no_trial = f"cannot replay: {ctx.why_no_trial}" if ctx.trial is None else ""

    def section(key: str) -> str:
        if not isinstance(plan.get(key), dict):
            return f"the plan has no {key} section"
        return no_trial

    needed = claimed_sections(plan)

    def unchecked(name: str, why: str) -> Check:
        """A check that cannot run: failed when the plan's success rests on it, else skipped."""
        if name.split(".")[0] in needed and not no_trial:
            return _fail(name, f"the plan reports success but {why.removeprefix('the plan ')}")
        return _skip(name, why)

    why = section("trajectory")
    if why:
        checks += [unchecked(n, why) for n in ("trajectory.limits", "trajectory.continuity", "trajectory.collision")]
    else:
        try:
            ctx.extra["segments"] = _segments(ctx)
            err = "" if ctx.extra["segments"] else "no segments"
        except (PregraspError, ValueError, TypeError, AttributeError) as exc:
            err = str(exc)
        if err:
            checks += [_fail(n, f"cannot check: {err}")
                       for n in ("trajectory.limits", "trajectory.continuity", "trajectory.collision")]
        else:
            with _world(ctx) as world:
                checks.append(_run("trajectory.limits", check_trajectory_limits, ctx, world))
                checks.append(_run("trajectory.continuity", check_trajectory_continuity, ctx))
                checks.append(_run("trajectory.collision", check_trajectory_collision, ctx, world))
    why = section("slide")
    if why:
        checks += [unchecked("slide.replay", why), unchecked("slide.in_region", why)]
    else:
        checks.append(_run("slide.replay", check_slide_replay, ctx))
        ctx.extra["replayed"] = checks[-1].status != SKIPPED and "T_slide_final" in ctx.extra \
            and bool(ctx.plan["slide"].get("waypoints"))
        if checks[-1].status == FAIL and "cannot check" in checks[-1].detail:
            ctx.extra.pop("T_slide_final", None)
        missed = slide_missed_f(plan)
        checks.append(_skip("slide.in_region", missed) if missed else
                      _run("slide.in_region", check_slide_region, ctx))
    g = plan.get("grasp")
    why = section("grasp")
    if not why and not g.get("contacts"):
        why = f"the grasp section holds no grasp ({g.get('reason', 'no contacts')})"
        checks.append(_fail("grasp.contacts_on_surface", why) if g.get("success") else
                      unchecked("grasp.contacts_on_surface", why))
        checks += [_skip("grasp.epsilon", why), _skip("grasp.lift", why)]
    elif why:
        checks += [unchecked("grasp.contacts_on_surface", why), _skip("grasp.epsilon", why),
                   _skip("grasp.lift", why)]
    else:
        checks.append(_run("grasp.contacts_on_surface", check_grasp_contacts, ctx))
        checks.append(_run("grasp.epsilon", check_grasp_epsilon, ctx))
        checks.append(_run("grasp.lift", check_grasp_lift, ctx))
    return _report(source, plan, checks, strict, t0)


def claimed_sections(plan: dict) -> set[str]:
    """The sections a plan's reported success rests on (none for a failed plan): a slide plan's
    slide; a grasp plan's grasp; a whole plan's grasp and trajectory, and its slide unless it is a
    direct grasp."""
    if (plan.get("result") or {}).get("success") is not True:
        return set()
    phase = plan.get("phase")
    if phase == "slide":
        return {"slide"}
    if phase == "grasp":
        return {"grasp"}
    if phase == "plan":
        direct = (plan.get("plan") or {}).get("mode", "pregrasp") != "pregrasp"
        return {"grasp", "trajectory"} | (set() if direct else {"slide"})
    return set()


def slide_missed_f(plan: dict) -> str:
    """Why the plan does not claim that its slide left the object in F ("" when it does): a plan
    that failed, and whose slide says it missed F or whose result is the slide's (a slide plan) or
    that has no grasp after the slide (the grasp phase runs only on an object in F). A plan that
    succeeded always claims F. The in-region check tests that claim; a plan that reports
    its slide's failure is not failed for it (its pushes are still replayed)."""
    s = plan["slide"]
    reason = str(s.get("reason") or "")[:160]
    if (plan.get("result") or {}).get("success") is True:  # a plan that succeeded claims F, whatever its flags
        return ""
    if s.get("in_final_region") is False:
        return f"the slide did not reach F ({reason})"
    if plan.get("phase") == "slide":
        ok = (plan.get("result") or {}).get("success") is not False
    else:
        g = plan.get("grasp")
        ok = isinstance(g, dict) and g.get("reason") != "slide did not reach F"
    return "" if ok else f"the slide did not reach F ({reason})"


def _report(source: str, plan: dict, checks: list[Check], strict: bool, t0: float) -> dict[str, Any]:
    counts = {s: sum(c.status == s for c in checks) for s in (PASS, FAIL, SKIPPED)}
    passed = counts[FAIL] == 0 and counts[PASS] > 0 and not (strict and counts[SKIPPED])
    return {"plan": source, "phase": plan.get("phase"), "passed": passed, "counts": counts, "strict": strict,
            "checks": [c.to_dict() for c in checks], "seconds": round(time.perf_counter() - t0, 4)}


def verify_path(path: str | Path, *, store=None, strict: bool = False) -> dict[str, Any]:
    """Verify a plan file (or ``-``) or every plan in a folder.

    A file gives :func:`verify_plan`'s report; a folder ``{"folder", "passed", "plans": [reports],
    "counts": {"plans", "passed", "failed"}, "seconds"}``, a file of it that is not valid JSON a
    failed report. An unreadable file (or a folder without plans) raises InputError.
    """
    p = Path(path)
    if str(path) != "-" and p.is_dir():
        t0 = time.perf_counter()
        reports = []
        for f, data, why in scan_folder(p):
            if why is None:
                reports.append(verify_plan(data, str(f), store=store, strict=strict))
            else:  # a plan file that cannot be read fails, it is not left out
                checks = [_fail("envelope", why)] + [_skip(n, "the envelope is unreadable") for n in CHECKS[1:]]
                reports.append(_report(str(f), {}, checks, strict, time.perf_counter()))
        if not reports:
            raise InputError("no pregrasp plan (*.json) in the folder", file=str(p))
        ok = sum(r["passed"] for r in reports)
        return {"folder": str(p), "passed": ok == len(reports), "plans": reports,
                "counts": {"plans": len(reports), "passed": ok, "failed": len(reports) - ok},
                "seconds": round(time.perf_counter() - t0, 4)}
    data, source = load_json(path)
    return verify_plan(data, source, store=store, strict=strict)


__all__ = ["CHECKS", "Check", "verify_path", "verify_plan"]
