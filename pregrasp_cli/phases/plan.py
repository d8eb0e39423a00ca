"""The whole pipeline for one trial with the fallbacks of method.md A4, and batches of trials.

Control flow of :func:`plan_trial` (one object at one pose; phase ``plan``):

1. classify; adapt (starting poses, fingers, Qp; 2c inside adapt).
2. **Attempt 0 is the shell pipeline**: ``slide_plan`` then ``grasp_plan`` exactly as
   ``pregrasp classify | adapt - | slide - | grasp -`` run them, so that a plan that needs no fallback
   has the same sections as the pipeline. An object already inside F is grasped without sliding
   (the slide phase reports ``already_in_region``); the plan says ``grasped_without_slide``.
3. A grasp that succeeded gets its arm trajectory (home -> start of the slide, end of the slide ->
   grasp, grasp -> lift; :mod:`trajectory`). A trajectory that fails counts as a failed attempt.
4. Fallbacks, in this order, each recorded in ``plan.fallbacks`` and ``plan.attempts``:
   ``another_target`` (same preshape and manipulation, a slide towards another target in F: a new
   seed for the slide's target sampling; only after a slide that reached F, since a slide that found
   no path in ``max_targets`` targets would most likely fail again), ``another_manipulation`` (the next
   slide manipulation of M_t = O.M ∩ S.M), ``next_preshape`` (the best candidate of the next-ranked
   adapted preshape), then a reported failure. The candidates attempt 0's slide pushed count as tried
   (``slide.candidates_tried``), and its own gets ``another_target`` first even when it is no preshape's
   best candidate. ``PlanConfig`` bounds each level and the whole trial
   (``sim_budget``: no new attempt starts once the trial's simulations, pushes and lifts, have run
   that many simulated seconds; counted in physics steps, not on a clock, so that the same inputs and
   seed give the same plan on any machine under any load; each attempt records its ``physics_steps``).
5. Restart (A4 step 3): when an attempt's slide missed F but was performed (the best trial by Qm)
   with the object left upright and at least ``RESTART_QM_GAIN`` closer to F by Qm, the trial adapts
   again with the object where that slide left it and starts a new round of attempts from there (the
   pipeline's slide first, then the fallbacks), at most ``PlanConfig.max_restarts`` times. A slide that
   found no path, or that toppled the object, moves on to the fallbacks from the same pose. Every
   other attempt starts from its round's pose in fresh physics. The plan records a restart as fallback
   ``restart`` and, when the chosen attempt came after it, in ``plan.restarts`` (each with the slide it
   performed); ``object.pose_initial`` stays the trial's, the chosen sections start where the last
   restart left the object, and the trajectory runs through every performed slide.

Seeds: attempt 0 uses the plan's seed (as the pipeline does). Every other random choice of a trial
(fallback slide targets, the direct baseline's grasp-type order, the single-class preshape order)
takes :func:`trial_seed` = sha256 of (run seed, object name, pose index, purpose; after a restart its
round is part of the purpose), so a trial's output depends on nothing but its own inputs, whichever
worker runs it and in whatever order.

Batches: :func:`run_plans` runs :class:`PlanJob` s through :func:`plan_batch.run_batch`;
:func:`summarise` and :func:`experiment_table` (from :mod:`plan_tables`) build the tables.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pregrasp_cli import assets, constants
from pregrasp_cli.constants import SIM_BUDGET
from pregrasp_cli.errors import InputError
from pregrasp_cli.model import JointState, Pose, Scene
from pregrasp_cli.phases.adapt import AdaptConfig, adapt_plan
from pregrasp_cli.phases.classify import classify, classify_plan
from pregrasp_cli.phases.context import envelope_sections, make_trial, open_world, trial_from_plan
from pregrasp_cli.phases.grasp import DIRECT_TIME_CAP, direct_plan, finish_grasp_plan, grasp_phase, grasp_plan
from pregrasp_cli.phases.region_fit import fit_memo
from pregrasp_cli.phases.plan_batch import default_workers, run_batch
from pregrasp_cli.phases.plan_tables import experiment_table, summarise, table_csv
from pregrasp_cli.phases.poses import select_pose
from pregrasp_cli.phases.slide import choose_manipulation, finish_slide_plan, slide, slide_plan
from pregrasp_cli.phases.trajectory import plan_trajectory
from pregrasp_cli.planio import advance, new_plan
from pregrasp_cli.store import SINGLE_CLASS, SingleClassStore
from pregrasp_cli.sim import TIME_STEP, silence_stdout

#: The forced misclassification of A10 / Table 5: O0 <-> O1 and O2 <-> O3.
SWAP = {"flat": "light_box", "light_box": "flat", "heavy_box": "cylinder", "cylinder": "heavy_box"}
MODES = ("pregrasp", "direct", "direct_context")
#: Qm (m) a performed slide that missed F must gain over the object's start for a restart from where it left it
RESTART_QM_GAIN = 0.01


@dataclass(frozen=True)
class PlanConfig:
    """Bounds of the control flow (module docstring). Times in seconds; None = no bound."""

    adapt: AdaptConfig = field(default_factory=AdaptConfig)
    max_targets: int = constants.MAX_TARGETS  # slides per (preshape, manipulation): the first + "another target in F"
    max_manipulations: int = constants.MAX_MANIPULATIONS
    max_preshapes: int = constants.MAX_PRESHAPES
    sim_budget: float | None = SIM_BUDGET  # no new attempt after this many simulated seconds of physics
    grasp_max_level: int | None = None  # None: the grasp phase's default
    segment_time: float | None = None  # wall-clock cap (s) per RRT-Connect segment; None: its iterations alone (a
    # clock cap would make a path depend on the machine's load)
    preshape_order: str = "rank"  # "rank" (Qp, attempt 0 = the pipeline) or "random" (single-class)
    single_class: bool = False
    max_restarts: int = constants.MAX_RESTARTS  # from the best slide by Qm (A4 step 3), each RESTART_QM_GAIN nearer F
    direct_time_cap: float = DIRECT_TIME_CAP  # per grasp type, the direct baseline

    def __post_init__(self) -> None:
        for name in ("max_targets", "max_manipulations", "max_preshapes"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise InputError(f"must be an integer >= 1, got {v!r}", field=f"--{name.replace('_', '-')}")
        if not (isinstance(self.max_restarts, int) and self.max_restarts >= 0):
            raise InputError(f"must be an integer >= 0, got {self.max_restarts!r}", field="--max-restarts")
        if self.sim_budget is not None and not self.sim_budget > 0:
            raise InputError(f"must be > 0, got {self.sim_budget}", field="--sim-budget")
        if self.preshape_order not in ("rank", "random"):
            raise InputError(f"must be rank or random, got {self.preshape_order!r}", field="preshape_order")

    def to_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "adapt"}
        d["adapt"] = {"top_k": self.adapt.top_k, "rounds_2c": self.adapt.rounds_2c}
        return d


def trial_seed(seed: int, name: str, pose_index: int | None, *purpose) -> int:
    """A 31-bit seed from sha256 of (seed, object name, pose index, purpose...) (never ``hash()``)."""
    text = repr((int(seed), str(name), pose_index, *map(str, purpose)))
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "big") & 0x7FFFFFFF


# ---------------------------------------------------------------------------------------------
# one trial
# ---------------------------------------------------------------------------------------------


def _usable(adapt: dict) -> list[dict]:
    return [c for c in adapt.get("candidates", []) if c.get("reachable", True) and c.get("joints")]


def _slide_attempt(adapted: dict, k: int, manip, seed: int, world, physics, trial) -> dict:
    """A slide plan like ``slide_plan``'s, for usable candidate ``k``, manipulation ``manip`` and ``seed``."""
    cand = _usable(adapted["adapt"])[k]
    out = advance(adapted, "slide")
    t0 = time.perf_counter()
    joints = JointState.from_dict(cand["joints"], where=f"adapt.candidates[{k}].joints")
    section = slide(world, physics, manip, trial.obj.mesh, trial.obj.mass, trial.pose_initial, joints, seed=seed,
                    friction=trial.obj.spec.friction)
    section["candidate"] = k
    return finish_slide_plan(out, section, time.perf_counter() - t0)


def _combos(adapted: dict, store, category: str, config: PlanConfig, rng_seed: int, fits=None) -> list[tuple[int, Any]]:
    """(usable candidate index, manipulation) in fallback order: preshapes outer, manipulations inner; with
    ``fits(manipulation, preshape)``, only the pairs it accepts if there are any."""
    usable = _usable(adapted["adapt"])
    best: dict[str, int] = {}  # preshape -> its first candidate whose fingers touch the object (else its first)
    for k, c in enumerate(usable):
        if c["preshape"] not in best or (c.get("contacts") and not usable[best[c["preshape"]]].get("contacts")):
            best[c["preshape"]] = k
    order = list(best.values())
    if config.preshape_order == "random":
        order = [order[i] for i in np.random.default_rng(rng_seed).permutation(len(order))]
    else:
        order = order[: config.max_preshapes]
    manips = [m for m in store.manipulations(category) if m.action == "slide"]
    first = choose_manipulation(store, category)
    out = []
    for k in order:
        allowed = set(store.get("preshape", usable[k]["preshape"]).manipulations)
        mt = [m for m in manips if m.name in allowed] or [first]
        mt.sort(key=lambda m: m.name != first.name)  # the category's first manipulation first
        out += [(k, m) for m in mt[: config.max_manipulations]]
    # where some pair's F holds a grasp that spans the object, only those pairs (region_fit)
    return ([km for km in out if fits(km[1], usable[km[0]]["preshape"])] or out) if fits else out


def plan_trial(trial, classifier, store, config: PlanConfig | None = None, *, force_category: str | None = None,
               report: Callable[[dict], None] | None = None, source: str = "plan") -> dict[str, Any]:
    """Plan one trial (an object with ``pose_index`` set) through every phase; the ``plan`` plan."""
    config = config or PlanConfig()
    report = report or (lambda p: None)
    t_start = time.perf_counter()
    plan0 = classify_plan(trial, classifier, force_category=force_category)
    if config.single_class:
        store = SingleClassStore(store)
        plan0["classify"].update(category=SINGLE_CLASS, forced=True, single_class=True)
        plan0["result"]["reason"] = f"single-class ablation (classifier: {plan0['classify']['predicted']})"
    category = plan0["classify"]["category"]
    report(advance(plan0, "plan"))
    world, physics = open_world(trial), open_world(trial)
    steps = lambda: world.stats["steps"] + physics.stats["steps"]  # noqa: E731  (the scratch World shares world's)
    try:
        adapted = adapt_plan(plan0, source, store, world=world, pose_index=trial.pose_index, config=config.adapt)
        report(advance(adapted, "plan"))
        trial = trial_from_plan(adapted, source)
        run = _Run(first=adapted, steps=steps)
        if not _usable(adapted["adapt"]):
            return _finish(run, config, t_start, reason=f"adapt: {adapted['result']['reason']}")
        return _attempts(adapted, trial, store, category, config, world, physics, t_start, report, source, run)
    finally:
        world.close()
        physics.close()


@dataclass
class _Run:
    """What the attempts of one trial accumulate, across restarts (A4 step 3)."""

    first: dict  # the first adapt plan (its classify/adapt timings, the object's initial pose)
    steps: Callable[[], int] = lambda: 0  # physics steps the trial's Worlds have run so far
    attempts: list[dict] = field(default_factory=list)
    fallbacks: list[dict] = field(default_factory=list)
    plans: list[dict] = field(default_factory=list)  # the furthest plan of every attempt
    restarts: list[dict] = field(default_factory=list)  # {"attempt", "object_pose", "slide", "adapt_seconds"}
    grasp_memo: dict[tuple, dict] = field(default_factory=dict)


def _restartable(s_plan: dict) -> bool:
    """Whether a slide that missed F left the object where a restart can begin (module docstring)."""
    s = s_plan["slide"]
    if s_plan["result"]["success"] or s.get("already_in_region") or not s.get("waypoints"):
        return False
    performed = next((t for t in s.get("trials", []) if t.get("index") == s.get("performed_trial")), {})
    return bool(performed.get("upright")) and float(s["qm"]) >= float(s.get("qm_initial", np.inf)) + RESTART_QM_GAIN


def _attempts(adapted, trial, store, category, config, world, physics, t_start, report, source, run: _Run):
    while True:
        again = _pass(adapted, trial, store, category, config, world, physics, t_start, report, source, run)
        if again is None:
            break
        # A4 step 3: the best slide by Qm was performed; adapt again with the object where it left it
        s = again["slide"]
        t0 = time.perf_counter()
        run.fallbacks.append({"kind": "restart", "attempt": len(run.attempts), "because": run.attempts[-1]["reason"]})
        restart = {"attempt": run.attempts[-1]["index"], "object_pose": s["object_pose_final"], "slide": s}
        run.restarts.append(restart)
        base = json_copy(adapted)
        base["object"].update(pose_initial=s["object_pose_final"], pose_index=None)
        adapted = adapt_plan(base, source, store, world=world, config=config.adapt)
        restart["adapt_seconds"] = time.perf_counter() - t0
        trial = trial_from_plan(adapted, source)
        if not _usable(adapted["adapt"]):
            restart["reason"] = f"adapt at the new pose: {adapted['result']['reason']}"
            break
    return _finish(run, config, t_start)


def _pass(adapted, trial, store, category, config, world, physics, t_start, report, source, run: _Run):
    """The attempts from one adaptation, in the fallback order of the module docstring; returns the slide
    plan to restart from when one is due, else None."""
    r = len(run.restarts)
    done: set[tuple[int, str, int]] = set()
    slide_ok: set[tuple[int, str]] = set()
    name, idx = trial.obj.name, trial.pose_index if r == 0 else run.first["object"].get("pose_index")
    queue: list[tuple[str, int, Any, int]] = []
    if config.preshape_order == "rank":
        queue.append(("initial", -1, None, 0))
    fit = fit_memo(world, store, trial.obj.mesh, trial.pose_initial)
    order_seed = trial_seed(trial.seed, name, idx, "preshape-order", *([r] if r else []))
    for k, m in _combos(adapted, store, category, config, order_seed, lambda m, p: fit(m, p)[0]):
        for t in range(config.max_targets):
            queue.append(("", k, m, t))
    previous = None
    attempts = run.attempts
    position = 0
    while position < len(queue):
        kind, k, manip, t = queue[position]
        position += 1
        if attempts and attempts[-1]["success"]:
            break
        if kind != "initial":
            if (k, manip.name, t) in done or (t > 0 and (k, manip.name) not in slide_ok):
                continue
        used = run.steps()
        if config.sim_budget is not None and used * TIME_STEP > config.sim_budget and attempts:
            run.fallbacks.append({"kind": "budget", "attempt": len(attempts),
                                  "because": f"budget of {config.sim_budget:g} simulated s used up "
                                             f"({used} physics steps)"})
            return None
        if kind != "initial":
            kind = ("another_target" if previous is not None and previous[:2] == (k, manip.name) else
                    "another_manipulation" if previous is not None and previous[0] == k else "next_preshape")
        if previous is None:
            kind = "initial" if r == 0 else "restart"
        t0, steps0 = time.perf_counter(), run.steps()
        if k < 0:
            s_plan = slide_plan(adapted, world, physics, store, source=source)
            k, manip = s_plan["slide"]["candidate"], store.get("manipulation", s_plan["slide"]["manipulation"])
            # the candidates its slide pushed are done; its own gets "another target" next (module docstring)
            done.update((j, m, 0) for j, m in s_plan["slide"].get("candidates_tried", [[k, manip.name]]))
            if not any(q[1] == k and q[2] is not None and q[2].name == manip.name for q in queue):
                queue[position:position] = [("", k, manip, t) for t in range(1, config.max_targets)]
            seed = trial.seed
        else:
            seed = (trial_seed(trial.seed, name, idx, "restart", r, k, manip.name, t) if r else
                    trial.seed if t == 0 else trial_seed(trial.seed, name, idx, "target", k, manip.name, t))
            s_plan = _slide_attempt(adapted, k, manip, seed, world, physics, trial)
            done.add((k, manip.name, t))
        if attempts and kind != "restart":
            run.fallbacks.append({"kind": kind, "attempt": len(attempts), "because": attempts[-1]["reason"]})
        rec = {"index": len(attempts), "kind": kind, "restart": r, "candidate": k,
               "preshape": _usable(adapted["adapt"])[k]["preshape"], "manipulation": manip.name, "target": t,
               "seed": seed, "grasp": None, "trajectory": None, "timings": {"slide": s_plan["timings"]["slide"]}}
        s = s_plan["slide"]
        rec["slide"] = {"success": s_plan["result"]["success"], "reason": s["reason"],
                        "already_in_region": bool(s.get("already_in_region")), "in_final_region": s["in_final_region"]}
        best_plan = s_plan
        if s_plan["result"]["success"]:
            if not s.get("already_in_region"):
                slide_ok.add((k, manip.name))
            best_plan = _grasp_attempt(s_plan, rec, seed, world, store, trial, config, source, run)
        rec["success"] = bool(best_plan["result"]["success"])
        rec["reason"] = best_plan["result"]["reason"] if not rec["success"] else ""
        if not rec["success"]:
            stage = "trajectory" if rec["trajectory"] else "grasp" if rec["grasp"] else "slide"
            rec["reason"] = f"{stage}: {best_plan['result']['reason']}"
        rec["sections_sha256"] = {"slide": section_digest(s), "grasp": section_digest(best_plan.get("grasp"))}
        rec["timings"]["total"] = time.perf_counter() - t0
        rec["physics_steps"] = run.steps() - steps0
        attempts.append(rec)
        run.plans.append(best_plan)
        previous = (k, manip.name)
        report(_finish(run, config, t_start, partial=True))
        if r < config.max_restarts and _restartable(s_plan):
            return s_plan
    return None


def _grasp_attempt(s_plan, rec, seed, world, store, trial, config, source, run: _Run) -> dict:
    """The grasp (reused when the object lies unmoved where an earlier attempt grasped it) and, for a
    grasp that holds, the arm trajectory; fills ``rec``; returns the furthest plan."""
    s = s_plan["slide"]
    key = (rec["preshape"], tuple(np.round(np.asarray(Pose.from_dict(s["object_pose_final"]).position), 4)),
           bool(s.get("already_in_region")))
    if key in run.grasp_memo and s.get("already_in_region"):
        g_plan = _reuse_grasp(s_plan, run.grasp_memo[key])
        rec["grasp_reused_from"] = run.grasp_memo[key]["attempt"]
    else:
        options = {} if config.grasp_max_level is None else {"max_level": config.grasp_max_level}
        g_plan = grasp_plan(s_plan, source, world, store, trial, **options)
        run.grasp_memo[key] = {"attempt": rec["index"], "grasp": g_plan["grasp"], "seconds": g_plan["timings"]["grasp"]}
    g = g_plan["grasp"]
    rec["timings"]["grasp"] = g_plan["timings"]["grasp"] if "grasp_reused_from" not in rec else 0.0
    rec["grasp"] = {"success": g_plan["result"]["success"], "reason": g["reason"], "grasp_type": g.get("grasp_type")}
    if not g_plan["result"]["success"]:
        return g_plan
    t1 = time.perf_counter()
    section, ok, why = plan_trajectory(world, trial, s, g, seed=seed, segment_time=config.segment_time,
                                       restart_slides=tuple(x["slide"] for x in run.restarts))
    rec["timings"]["trajectory"] = time.perf_counter() - t1
    rec["trajectory"] = {"success": ok, "reason": why}
    out = advance(g_plan, "grasp")
    out["trajectory"] = section
    if not ok:
        out["result"] = {"success": False, "reason": why}
    return out


VOLATILE = ("seconds", "time", "timings")


def section_digest(section: Any) -> str | None:
    """sha256 of a section's canonical JSON without wall-clock fields (keys in :data:`VOLATILE`)."""
    if section is None:
        return None

    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in VOLATILE}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x

    return hashlib.sha256(json.dumps(strip(section), sort_keys=True).encode()).hexdigest()


def _reuse_grasp(s_plan: dict, memo: dict) -> dict:
    out = advance(s_plan, "grasp")
    out["grasp"] = json_copy(memo["grasp"])
    out["timings"]["grasp"] = 0.0
    out["result"] = {"success": bool(memo["grasp"]["success"]), "reason": memo["grasp"]["reason"]}
    return out


def json_copy(data):
    return json.loads(json.dumps(data))


def _stage(plan: dict) -> int:
    return 3 if "trajectory" in plan else 2 if "grasp" in plan else 1


def _finish(run: _Run, config, t_start, *, reason: str | None = None, partial: bool = False) -> dict[str, Any]:
    """The ``plan`` plan: the chosen attempt's sections, every attempt, fallback and restart, summed timings.

    After a restart the chosen sections start from the restarted pose; ``object.pose_initial`` stays
    the trial's, and ``plan.restarts`` holds the slides performed before (every one the chosen
    attempt's path went through), so that the plan replays from the initial pose."""
    attempts, fallbacks, plans, first = run.attempts, run.fallbacks, run.plans, run.first
    chosen = None
    if plans:
        ok = [i for i, a in enumerate(attempts) if a["success"]]
        chosen = ok[0] if ok else max(range(len(plans)), key=lambda i: (_stage(plans[i]), -i))
    out = advance(plans[chosen] if chosen is not None else first, "plan")
    restarts = run.restarts[: attempts[chosen]["restart"]] if chosen is not None else []
    out["object"] = {**out["object"], **{k: first["object"][k] for k in ("pose_initial", "pose_index")
                                         if k in first["object"]}}
    timings = {k: first["timings"][k] for k in ("classify", "adapt") if k in first["timings"]}
    if run.restarts and "adapt" in timings:
        timings["adapt"] += float(sum(x.get("adapt_seconds", 0.0) for x in run.restarts))
    for phase in ("slide", "grasp", "trajectory"):
        vals = [a["timings"][phase] for a in attempts if phase in a["timings"]]
        if vals:
            timings[phase] = float(sum(vals))
    out["timings"] = timings
    success = chosen is not None and attempts[chosen]["success"]
    slide_sec = out.get("slide") or {}
    info = {"mode": "pregrasp", "attempts": attempts, "fallbacks": fallbacks, "chosen_attempt": chosen,
            "restarts": [{k: v for k, v in x.items() if k != "adapt_seconds"} for x in restarts],
            "grasped_without_slide": bool(success and slide_sec.get("already_in_region")),
            "config": config.to_dict(), "complete": not partial, "timed_out": False, "physics_steps": run.steps(),
            "phases_run": [p for p in ("classify", "adapt", "slide", "grasp", "trajectory") if p in out]}
    out["plan"] = info
    if success:
        a = attempts[chosen]
        why = f"grasp {a['grasp']['grasp_type']} (force closure, lift passed)"
        why += "; object already in F, grasped without sliding" if info["grasped_without_slide"] else \
            f"; slid into F by {a['manipulation']}"
        if restarts:
            why += f"; after {len(restarts)} restart(s) from the best slide by Qm"
        if fallbacks:
            why += f"; after {len(fallbacks)} fallback(s): {', '.join(f['kind'] for f in fallbacks)}"
        out["result"] = {"success": True, "reason": why}
    else:
        if reason is None:
            last = attempts[-1]["reason"] if attempts else "no attempt"
            if run.restarts and run.restarts[-1].get("reason"):
                last = run.restarts[-1]["reason"]
            reason = f"no stable grasp found in {len(attempts)} attempt(s) ({len(fallbacks)} fallback(s)); last: {last}"
        out["result"] = {"success": False, "reason": reason}
    return out


def direct_trial(trial, store, config: PlanConfig | None = None, *, classifier=None, context_category: str | None = None,
                 report: Callable[[dict], None] | None = None, source: str = "plan") -> dict[str, Any]:
    """The direct-grasp baseline at the trial's pose: no slide; home -> grasp and lift trajectories.

    Without ``context_category``: the context-free baseline (A9, Table 2; ``grasp.direct_plan``,
    grasp types in an order seeded by :func:`trial_seed`, ``config.direct_time_cap`` s per type).
    With it (and ``classifier``): the class-context baseline of Part C 14, the category's G_F.
    """
    config = config or PlanConfig()
    report = report or (lambda p: None)
    world = open_world(trial)
    try:
        with silence_stdout():
            trial = select_pose(trial, world, pose_index=trial.pose_index)
        seed = trial_seed(trial.seed, trial.obj.name, trial.pose_index, "direct")
        if context_category is not None:
            base = classify_plan(trial, classifier, force_category=context_category)
        else:
            s = envelope_sections(trial)
            base = new_plan("plan", seed=trial.seed, inputs=s["inputs"], robot=s["robot"],
                            environment=s["environment"], obj=s["object"])
            base["scene"] = s["scene"]
        base = advance(base, "plan")
        base.update({k: v for k, v in envelope_sections(trial).items() if k == "object"})
        report(base)
        options = {} if config.grasp_max_level is None else {"max_level": config.grasp_max_level}
        t0 = time.perf_counter()
        if context_category is None:
            out = direct_plan(base, world, store, trial, trial.pose_initial, seed=seed,
                              time_cap=config.direct_time_cap, **options)
        else:
            section = grasp_phase(world, store, trial, trial.pose_initial, category=context_category, seed=seed,
                                  **options)
            section["mode"] = "direct_context"
            out = finish_grasp_plan(base, section, time.perf_counter() - t0)
        out = advance(out, "plan")
        if out["result"]["success"]:
            t1 = time.perf_counter()
            section, ok, why = plan_trajectory(world, trial, {}, out["grasp"], seed=seed,
                                               segment_time=config.segment_time)
            out["timings"]["trajectory"] = time.perf_counter() - t1
            out["trajectory"] = section
            if not ok:
                out["result"] = {"success": False, "reason": why}
    finally:
        world.close()
    out["plan"] = {"mode": "direct" if context_category is None else "direct_context", "seed": seed,
                   "attempts": [], "fallbacks": [], "complete": True, "timed_out": False, "config": config.to_dict(),
                   "phases_run": [p for p in ("classify", "grasp", "trajectory") if p in out]}
    return out


# ---------------------------------------------------------------------------------------------
# batches
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PlanJob:
    """One trial of a batch (plain data, sent to worker processes)."""

    mesh: str
    name: str
    pose_index: int
    stem: str
    mass: float | None = None
    force_category: str | None = None


@dataclass(frozen=True)
class PlanSettings:
    """What every trial of a batch shares (plain data, sent to worker processes)."""

    scene_path: str
    db_path: str | None = None
    hand: str | None = None
    seed: int = 0
    mode: str = "pregrasp"
    config: PlanConfig = field(default_factory=PlanConfig)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InputError(f"must be one of {', '.join(MODES)}, got {self.mode!r}", field="mode")


def jobs_for(objects: Sequence[assets.LoadedObject], poses: int, *, scene: Scene | None = None, mass: float | None = None,
             misclassify: bool = False) -> list[PlanJob]:
    """The batch's trials in a fixed order: objects by name, then pose index 0..poses-1.

    ``misclassify`` forces :data:`SWAP` of each object's ground-truth label (objects without a
    label keep their predicted category).
    """
    if scene is not None and not 1 <= poses <= scene.placement.count:
        raise InputError(f"must be in [1, {scene.placement.count}] (the scene's placement.count)", field="--poses")
    jobs = []
    for obj in sorted(objects, key=lambda o: o.name):
        force = SWAP.get(obj.spec.category) if misclassify else None
        jobs.extend(PlanJob(str(obj.spec.mesh), obj.name, k, f"{obj.name}-{k:02d}", mass, force) for k in range(poses))
    return jobs


def init_worker(settings: PlanSettings) -> dict[str, Any]:
    """Worker state: the scene, an open template store and the classifier."""
    from pregrasp_cli.classifier import load_classifier
    from pregrasp_cli.store import TemplateStore

    store = TemplateStore.open(settings.db_path)
    return {"run_fn": run_job, "settings": settings, "scene": assets.load_scene(settings.scene_path),
            "store": store, "classifier": load_classifier(store, settings.seed), "objects": {}}


def _trial(state, job: PlanJob):
    s: PlanSettings = state["settings"]
    obj = state["objects"].get(job.mesh)
    if obj is None:
        obj = state["objects"][job.mesh] = assets.load_object(job.mesh, mass=job.mass)
    return make_trial(obj, state["scene"], scene_path=s.scene_path, hand=s.hand, seed=s.seed, pose_index=job.pose_index)


def run_job(state, job: PlanJob, report) -> dict[str, Any]:
    """One job in a worker (:func:`plan_batch.run_batch`'s ``run_fn``)."""
    s: PlanSettings = state["settings"]
    trial = _trial(state, job)
    if s.mode == "pregrasp":
        return plan_trial(trial, state["classifier"], state["store"], s.config, force_category=job.force_category,
                          report=report, source=job.stem)
    context = None
    if s.mode == "direct_context":
        context = job.force_category or classify(trial, state["classifier"]).category
    return direct_trial(trial, state["store"], s.config, classifier=state["classifier"], context_category=context,
                        report=report, source=job.stem)


def fail_job(state, job: PlanJob, partial: dict | None, reason: str) -> dict[str, Any]:
    """The failure record of a trial that timed out or raised: its partial plan, or a classify plan."""
    s: PlanSettings = state["settings"]
    if partial is None:
        plan = advance(classify_plan(_trial(state, job), state["classifier"], force_category=job.force_category),
                       "plan")
    else:
        plan = advance(partial, "plan")
    info = plan.setdefault("plan", {"mode": s.mode, "attempts": [], "fallbacks": []})
    info.update(complete=True, timed_out=reason.startswith("trial timeout"), mode=s.mode)
    plan["result"] = {"success": False, "reason": reason}
    return plan


def run_plans(jobs: Sequence[PlanJob], settings: PlanSettings, *, workers: int = 0, timeout: float | None = None,
              on_done: Callable[[PlanJob, dict], None] | None = None) -> list[tuple[PlanJob, dict]]:
    """Run ``jobs``; returns (job, plan) in job order; ``on_done`` is called as each trial finishes."""
    results: dict[PlanJob, dict] = {}

    def on_result(job, plan):
        results[job] = plan
        if on_done is not None:
            on_done(job, plan)

    run_batch(list(jobs), init_fn=init_worker, init_args=(settings,), fail_fn=fail_job, on_result=on_result,
              workers=workers, timeout=timeout)
    return [(j, results[j]) for j in jobs if j in results]


__all__ = ["MODES", "PlanConfig", "PlanJob", "PlanSettings", "SINGLE_CLASS", "SWAP", "SingleClassStore",
           "default_workers", "direct_trial", "experiment_table", "jobs_for", "plan_trajectory", "plan_trial",
           "run_plans", "section_digest", "summarise", "table_csv", "trial_seed"]
