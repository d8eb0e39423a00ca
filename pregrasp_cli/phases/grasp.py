"""Phase 4: the final grasp (method.md A4 step 4, A9; Part C items 9, 10, 14, 19).

:func:`grasp_phase` plans with the templates ``G_F`` = the chosen preshape's grasp types that are
feasible in the object's final region (Eq. 6: the grasp types listed by the category's
manipulations whose final region holds the object). :func:`direct_grasp` is the context-free
baseline of A9: all grasp types of the database in seeded random order, each with a time cap.

For each grasp type, :class:`~pregrasp_cli.phases.grasp_sampling.GraspSampler` adapts hand
samples level by level (refining the resolution when no sample is stable); the stable samples of
each batch are ranked by the Ferrari-Canny epsilon (L1) and lift-tested in physics
(:func:`~pregrasp_cli.phases.grasp_lift.lift_test`), best first, each at the grip strengths of
:func:`~pregrasp_cli.phases.grasp_lift.grip_torques` in order (a softer grip only after a lift whose
object slipped or turned in the hand, :func:`~pregrasp_cli.phases.grasp_lift.softer_grip_may_hold`).
The first that passes wins.
``result.success`` needs force closure AND a passed lift. Two-handed grasp types are reported as
infeasible: the robot has one arm.

The phase takes the World and the template store and does no file IO; it empties the World's
simulation (planning starts from a fresh state, so a seed gives the same plan). Every lift runs on
a fresh simulation of the World's :meth:`~pregrasp_cli.sim.World.scratch` twin, so the planning
state stays as it was.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import matrix_to_pose, pose_to_matrix, region_polygon_world, transform_points
from pregrasp_cli.model import GraspType, Pose
from pregrasp_cli.phases.context import Trial
from pregrasp_cli.phases.grasp_lift import grip_torques, lift_test, softer_grip_may_hold
from pregrasp_cli.phases.grasp_sampling import GraspSample, GraspSampler
from pregrasp_cli.phases.poses import arm_ready
from pregrasp_cli.quality import DEFAULT_MU, evaluate_grasp
from pregrasp_cli.sim import silence_stdout

MAX_LEVEL = 2  # refinement levels 0..MAX_LEVEL
BATCH = 6  # samples adapted before the stable ones are ranked and lift-tested
GOOD_EPSILON = 0.02  # a stable sample this good ends its batch early
MAX_LIFTS = 2  # lift tests per batch
DIRECT_TIME_CAP = 20.0  # s per grasp type (A9, Part C item 19)


def _point_in_polygon(x: float, y: float, poly) -> bool:
    inside = False
    n = len(poly)
    for i in range(n):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def feasible_grasp_types(store, category: str, preshape: str | None, object_xy,
                         base_pose: Pose | None = None, reached: str | None = None) -> tuple[list[str], str]:
    """``G_F`` (Eq. 6) and how it was found.

    The grasp types the preshape allows (all of the category's, without a preshape) that a
    manipulation of the category lists as feasible in its final region, taking the manipulations
    whose region (robot frame = world frame for the default scene) contains ``object_xy`` (the
    mesh centroid, as F is tested) first, together with ``reached``: the manipulation whose F the
    slide reached (its F is the template region clipped and fitted to the object, which the raw
    template polygon need not contain); when no region holds the object, every manipulation's list.
    """
    manips = store.manipulations(category)
    allowed = None
    if preshape is not None:
        allowed = list(store.get("preshape", preshape).grasp_types)
    base = base_pose if base_pose is not None else Pose((0.0, 0.0, 0.0))
    holding = [m for m in manips if m.name == reached or _point_in_polygon(
        float(object_xy[0]), float(object_xy[1]), region_polygon_world(m.final_region, base))]
    used = holding or manips
    in_f = list(dict.fromkeys(g for m in used for g in m.grasp_types))
    names = [g for g in (allowed if allowed is not None else in_f) if g in in_f]
    how = (f"preshape {preshape!r} grasp types" if preshape else f"category {category!r}") + \
        (f" feasible in {', '.join(m.name for m in holding)}" if holding
         else " (the object is in no final region of the category: all its manipulations' types)")
    return names, how


def _contact_dicts(sample: GraspSample) -> list[dict[str, Any]]:
    return [c.to_dict() for c in sample.contacts]


def _quality_dict(q) -> dict[str, Any]:
    return {"l1": q.epsilon_l1, "linf": q.epsilon_linf, "linf_exact": q.linf_exact, "volume": q.volume,
            "reason": q.reason}


def contact_friction(scene_hand_object: float, object_friction: float | None) -> float:
    """The hand-object friction coefficient the physics applies: pybullet multiplies the two bodies'
    coefficients, the hand's (the scene's pair value) and the object's own (default 1.0)."""
    return float(scene_hand_object) * (1.0 if object_friction is None else float(object_friction))


def metric_mu(trial: Trial, mu: float = DEFAULT_MU) -> float:
    """The friction of the quality metric: ``mu`` (method.md Part C 9: 0.5), never more than the
    friction the lift's physics has (a scene with slippery fingers)."""
    return min(float(mu), contact_friction(trial.scene.friction.hand_object, trial.obj.spec.friction))


def plan_types(world, trial: Trial, object_pose: Pose, grasps: list[GraspType], *, seed: int = 0,
               mu: float = DEFAULT_MU, finger_torques: tuple[float, ...] | None = None,
               max_level: int = MAX_LEVEL, time_cap: float | None = None) -> dict[str, Any]:
    """Try ``grasps``; the first force-closure grasp that passes the lift wins.

    Refinement is outermost (A9: "if nothing is stable, refine the sampling resolution and
    repeat"): every grasp type is tried at level 0 in the given order, then at level 1, and so
    on. ``time_cap`` bounds the seconds spent on each grasp type. Returns the ``grasp`` section
    (conventions.md) with ``tried`` (per type: reason, samples, refinements, stable samples,
    lifts, seconds) and ``success`` / ``reason``. ``finger_torques``: the grip strengths to lift-test
    with, in order (default: :func:`~pregrasp_cli.phases.grasp_lift.grip_torques` of the object's mass).
    """
    obj = trial.obj
    mu = metric_mu(trial, mu)
    finger_torques = grip_torques(obj.spec.mass) if finger_torques is None else tuple(finger_torques)
    tried: list[dict[str, Any]] = []
    live: list[tuple[GraspType, dict[str, Any], dict[str, int]]] = []
    t_start = time.perf_counter()
    for grasp in grasps:
        entry: dict[str, Any] = {"grasp_type": grasp.name, "samples": 0, "refinements": 0, "stable": 0,
                                 "lifts": 0, "seconds": 0.0}
        tried.append(entry)
        if grasp.bimanual:
            entry["reason"] = "infeasible for this robot: a two-handed grasp type, the robot has one arm"
        elif grasp.hand != world.hand.name:
            entry["reason"] = f"infeasible: template for hand {grasp.hand!r}, robot has {world.hand.name!r}"
        elif unknown := sorted(set(grasp.squeeze) - {f.name for f in world.hand.fingers}):
            entry["reason"] = (f"infeasible: squeeze names digits the hand {world.hand.name!r} lacks: "
                               f"{', '.join(unknown)}")
        else:
            live.append((grasp, entry, {}))
    winner = None
    if live:
        body = _setup(world, trial, object_pose)
        state = [world.snapshot(), body]  # the lifts run on world.scratch(): this snapshot stays valid
        lifts: dict = {}  # (grasp type, joints) -> LiftResult: a lift on a fresh simulation repeats bit for bit
        try:
            sampler = GraspSampler(world, body, object_pose, obj.mesh.vertices, obj.mesh.center_mass, mu,
                                   arm_ready(world), mesh=obj.mesh)
            for level in range(max_level + 1):
                for grasp, entry, reasons in live:
                    if winner is not None or entry.get("capped"):
                        continue
                    t0 = time.perf_counter()
                    winner = _plan_level(world, sampler, state, trial, object_pose, grasp, level, entry,
                                         reasons, seed=seed, mu=mu, finger_torques=finger_torques,
                                         time_cap=time_cap, lifts=lifts)
                    entry["seconds"] += time.perf_counter() - t0
                    if winner is not None:
                        entry["reason"] = "force closure and lift passed"
                        break
                if winner is not None:
                    break
        finally:
            world.discard(state[0])
        for grasp, entry, reasons in live:
            entry.pop("capped", None)
            if "reason" not in entry:
                top = sorted(reasons.items(), key=lambda kv: -kv[1])[:3]
                entry["reason"] = ("not tried: an earlier grasp type succeeded" if not reasons else
                                   "no stable lifted grasp: " + "; ".join(f"{k} x{v}" for k, v in top))
    section: dict[str, Any] = {"tried": tried, "seconds": time.perf_counter() - t_start,
                               "friction": {"metric_mu": mu, "hand_object": trial.scene.friction.hand_object,
                                            "object_table": trial.scene.friction.object_table},
                               "object_pose": object_pose.to_dict()}
    if winner is None:
        section.update(success=False, grasp_type=None, force_closure=False,
                       reason="no force-closure grasp passed the lift test")
        return section
    sample, lift = winner
    q = sample.quality
    section.update(success=True, reason="force closure and lift passed", grasp_type=sample.grasp_type,
                   hand_pose=matrix_to_pose(sample.hand_pose).to_dict(), joints=sample.joints.to_dict(),
                   contacts=_contact_dicts(sample), force_closure=q.force_closure,
                   epsilon=_quality_dict(q), lift_test=lift.to_dict(), sample=sample.describe())
    if sample.pregrasp is not None:  # where the approach starts: the arm planner's goal before the contact
        section["pregrasp_joints"] = sample.pregrasp.to_dict()
    return section


def _setup(world, trial: Trial, object_pose: Pose) -> int:
    world.reset_simulation()
    obj = trial.obj
    body = world.add_object(obj.mesh, obj.spec.mass, object_pose, name=obj.name, friction=obj.spec.friction,
                            visual=False)
    world.set_joints(arm_ready(world))
    return body


def _plan_level(world, sampler, state, trial, object_pose, grasp, level, entry, reasons, *, seed, mu,
                finger_torques, time_cap, lifts):
    """One refinement level of one grasp type; returns (sample, lift) or None.

    The physics state with the object at rest (``state`` = [snapshot id, body]) is restored
    before every batch (pybullet-notes: snapshot once, restore many times). Every lift test runs on a
    fresh simulation of ``world.scratch()``, as ``pregrasp verify`` replays it: a lift after a
    restored snapshot depends on what ran before it (the same lift slipped 1.5 mm or 7.2 mm; a
    restore keeps contact caches and the motors' last targets), a reset of the client does not.
    So a lift depends only on the object, its pose, the grasp type, the joints, the torque and the
    seed: ``lifts`` (a dict kept over one :func:`plan_types` call, where all but the grasp type, the
    joints and the torque are fixed) keeps every result, and a sample whose joints were lift-tested
    before at that torque (the adaptation often ends at the same configuration from different samples
    or levels: 5 of 61 lifts of the stapler at pose 3) reuses it instead of simulating it again.
    """
    obj = trial.obj
    entry["refinements"] = level
    with silence_stdout():  # pybullet warns on the C-level stdout (non-unit joint axes)
        world.restore(state[0])
        specs = sampler.specs(grasp, level)
    spent0, t0 = entry["seconds"], time.perf_counter()
    start = 0
    while start < len(specs):
        if time_cap is not None and spent0 + time.perf_counter() - t0 > time_cap:
            reasons[f"time cap {time_cap:g} s"] = 1
            entry["capped"] = True
            return None
        world.restore(state[0])
        batch = []
        with silence_stdout():
            for i, spec in enumerate(specs[start:start + BATCH]):
                batch.append(sampler.adapt(grasp, level, start + i, spec))
                if batch[-1].stable and batch[-1].epsilon >= GOOD_EPSILON:
                    break  # good enough to lift-test now; the next batch goes on from the next sample
        start += len(batch)
        entry["samples"] += len(batch)
        for s in batch:
            key = s.reason.split(":")[0]
            reasons[key] = reasons.get(key, 0) + 1
        stable = sorted((s for s in batch if s.stable), key=lambda s: -s.epsilon)
        entry["stable"] += len(stable)
        for s in stable[:MAX_LIFTS]:
            for torque in finger_torques:  # the grip strengths in order, until one holds
                entry["lifts"] += 1
                key = (grasp.name, s.joints.names, s.joints.positions, torque)
                lift = lifts.get(key)
                if lift is None:
                    with silence_stdout():  # on a fresh simulation, as `pregrasp verify` replays it
                        lift = lifts[key] = lift_test(world.scratch(), obj, object_pose, grasp, s.joints,
                                                      finger_torque=torque, seed=seed, kinematics=world)
                if lift.passed:
                    # the full quality (with Linf) of the winner only: Linf costs 10-20 ms
                    s.quality = evaluate_grasp(s.contacts, mu=mu, center=sampler.center,
                                               vertices=sampler.vertices_world, linf=True)
                    return s, lift
                key = f"lift failed ({lift.reason.split(' (')[0]})"
                reasons[key] = reasons.get(key, 0) + 1
                if not softer_grip_may_hold(lift):
                    break
    return None


def grasp_phase(world, store, trial: Trial, object_pose: Pose, *, category: str, preshape: str | None = None,
                seed: int = 0, mu: float = DEFAULT_MU, finger_torques: tuple[float, ...] | None = None,
                max_level: int = MAX_LEVEL, reached: str | None = None) -> dict[str, Any]:
    """The context grasp planner: ``G_F`` of ``preshape`` at ``object_pose``, ranked by the templates' order.

    ``reached`` names the manipulation whose final region the slide brought the object into.
    """
    centroid = transform_points(pose_to_matrix(object_pose), np.asarray(trial.obj.mesh.centroid, float)[None])[0]
    names, how = feasible_grasp_types(store, category, preshape, centroid[:2], trial.scene.robot.base_pose,
                                      reached=reached)
    if not names:
        return {"success": False, "reason": f"G_F is empty ({how})", "grasp_types": [], "tried": [],
                "grasp_types_source": how, "mode": "context", "force_closure": False, "grasp_type": None}
    section = plan_types(world, trial, object_pose, store.grasp_types(names), seed=seed, mu=mu,
                         finger_torques=finger_torques, max_level=max_level)
    section.update(mode="context", grasp_types=names, grasp_types_source=how, category=category,
                   preshape=preshape)
    return section


def direct_grasp(world, store, trial: Trial, object_pose: Pose, *, seed: int = 0, mu: float = DEFAULT_MU,
                 time_cap: float = DIRECT_TIME_CAP, finger_torques: tuple[float, ...] | None = None,
                 max_level: int = MAX_LEVEL) -> dict[str, Any]:
    """The context-free baseline (A9, Part C item 14): every grasp type in seeded random order."""
    if not time_cap > 0:
        raise InputError(f"must be > 0, got {time_cap}", field="--time-cap")
    grasps = [g for g in store.grasp_types() if g.hand == world.hand.name or g.bimanual]
    order = np.random.default_rng(int(seed)).permutation(len(grasps))
    grasps = [grasps[i] for i in order]
    section = plan_types(world, trial, object_pose, grasps, seed=seed, mu=mu, finger_torques=finger_torques,
                         max_level=max_level, time_cap=time_cap)
    section.update(mode="direct", grasp_types=[g.name for g in grasps], time_cap=time_cap,
                   grasp_types_source="all grasp types, seeded random order (context-free baseline)")
    return section


def _category_of(plan: dict[str, Any], source: str) -> str:
    category = (plan.get("adapt") or {}).get("category") or (plan.get("classify") or {}).get("category")
    if not isinstance(category, str):
        raise InputError("missing (no category in the adapt or classify section)", file=source,
                         field="classify.category")
    return category


#: The fields conventions.md names for the grasp section, as they read when no grasp was found.
GRASP_SECTION_DEFAULTS: dict[str, Any] = {
    "grasp_type": None, "object_pose": None, "hand_pose": None, "joints": None, "contacts": [],
    "friction": {}, "force_closure": False, "epsilon": None, "lift_test": None,
}


def finish_grasp_plan(plan: dict[str, Any], section: dict[str, Any], seconds: float) -> dict[str, Any]:
    """The grasp plan: ``plan`` advanced to phase ``grasp`` with ``section`` (every contract field present)."""
    from pregrasp_cli.planio import advance  # same layer below phases

    out = advance(plan, "grasp")
    out.setdefault("timings", {})["grasp"] = seconds
    out["grasp"] = {**GRASP_SECTION_DEFAULTS, **section}
    out["result"] = {"success": bool(section["success"]), "reason": section["reason"]}
    return out


def grasp_plan(plan: dict[str, Any], source: str, world, store, trial: Trial, *, seed: int | None = None,
               **options) -> dict[str, Any]:
    """A slide plan -> the grasp plan (a new dict): :func:`grasp_phase` at ``slide.object_pose_final``.

    A slide that failed (``result.success`` false or ``slide.in_final_region`` false) is refused
    with ``result.success`` false and reason "slide did not reach F", as :mod:`phases.plan` does.
    """
    slide = plan.get("slide")
    if not isinstance(slide, dict) or "object_pose_final" not in slide:
        raise InputError("missing: run slide first (need slide.object_pose_final)", file=source,
                         field="slide.object_pose_final")
    pose = Pose.from_dict(slide["object_pose_final"], file=source, where="slide.object_pose_final")
    slid_ok = ((plan.get("result") or {}).get("success", True) is not False
               and slide.get("in_final_region") is not False)
    if not slid_ok:  # as `plan`: no grasp after a slide that left the object outside F
        section = {"success": False, "reason": "slide did not reach F", "mode": "context", "tried": [],
                   "grasp_types": [], "grasp_type": None, "force_closure": False, "object_pose": pose.to_dict(),
                   "in_final_region": slide.get("in_final_region"), "seconds": 0.0}
        return finish_grasp_plan(plan, section, 0.0)
    candidates = (plan.get("adapt") or {}).get("candidates") or []
    k = slide.get("candidate", 0) if isinstance(slide.get("candidate"), int) else 0
    preshape = candidates[k].get("preshape") if k < len(candidates) else None
    t0 = time.perf_counter()
    reached = slide.get("manipulation") if slide.get("in_final_region") is True else None
    section = grasp_phase(world, store, trial, pose, category=_category_of(plan, source), preshape=preshape,
                          seed=int(plan.get("seed", 0) if seed is None else seed), reached=reached, **options)
    section["in_final_region"] = slide.get("in_final_region")
    return finish_grasp_plan(plan, section, time.perf_counter() - t0)


def direct_plan(plan: dict[str, Any], world, store, trial: Trial, pose: Pose, *, seed: int = 0,
                **options) -> dict[str, Any]:
    """Any plan (or a fresh envelope) -> a grasp plan of the direct baseline at ``pose``."""
    t0 = time.perf_counter()
    section = direct_grasp(world, store, trial, pose, seed=seed, **options)
    return finish_grasp_plan(plan, section, time.perf_counter() - t0)


def strategy_section(obj, object_pose: Pose, hand, strategy: str, *, table_height: float,
                     mu: float = DEFAULT_MU) -> dict[str, Any]:
    """The ``grasp`` section of a Wren-Fisher strategy grasp (method.md Part B) at ``object_pose``.

    Calls :func:`pregrasp_cli.strategies.plan_strategy` and evaluates force closure from the
    planned contacts with :func:`pregrasp_cli.quality.evaluate_grasp` (no lift test: the
    strategy planner is kinematic). ``success`` needs a planned grasp with force closure.
    """
    from pregrasp_cli.strategies import plan_strategy  # same layer as quality, below phases

    T = pose_to_matrix(object_pose)
    t0 = time.perf_counter()
    planned = plan_strategy(obj.mesh, T, hand, strategy, table_height=table_height)
    section: dict[str, Any] = {"mode": "strategy", "strategy": strategy, "hand": hand.name,
                               "object_pose": object_pose.to_dict(), **planned.to_dict(),
                               "friction": {"metric_mu": float(mu)}}
    section["expansion"] = planned.expansion
    if planned.success and planned.contacts:
        vertices = obj.mesh.vertices @ T[:3, :3].T + T[:3, 3]
        center = T[:3, :3] @ np.asarray(obj.mesh.center_mass, dtype=float) + T[:3, 3]
        q = evaluate_grasp(list(planned.contacts), mu=mu, center=center, vertices=vertices, linf=True)
        section.update(force_closure=q.force_closure, epsilon=_quality_dict(q))
    else:
        section.update(force_closure=False, epsilon=None)
    ok = bool(planned.success and section["force_closure"])
    section["success"] = ok
    section["reason"] = ("strategy planned with force closure" if ok else
                         planned.failure_reason or "the planned contacts are not in force closure")
    section["seconds"] = time.perf_counter() - t0
    section.setdefault("tried", [])
    return section


def strategy_plan(plan: dict[str, Any], obj, object_pose: Pose, hand, strategy: str, *,
                  table_height: float, mu: float = DEFAULT_MU) -> dict[str, Any]:
    """Any plan -> a grasp plan whose section is :func:`strategy_section` (``mu``: its metric
    friction, :func:`metric_mu` of the trial as for the context grasps)."""
    t0 = time.perf_counter()
    section = strategy_section(obj, object_pose, hand, strategy, table_height=table_height, mu=mu)
    return finish_grasp_plan(plan, section, time.perf_counter() - t0)
