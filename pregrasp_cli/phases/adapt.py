"""Phase ``adapt`` (method.md A4 step 2, A3, A5, A6): starting poses, finger adaptation, Qp.

Flow for one trial (object at ``pose_initial``, category from the classify section):

1. **Starting poses (2a, A3).** For every preshape of the category made for the trial's hand and
   every one of its start-pose specs, the 27 retargeted poses of :func:`geometry.start_poses_world`
   in the canonical frame of the object (shoulder in +x/+y). The hand frame H of the pose is
   turned into the palm link by ``geometry.palm_rotation_in_hand(approach_axis, finger_axis)``;
   the point H stands on is the hand reference point of :func:`adapt_fingers.hand_reference`
   (centroid of the preshape's active fingertips, palm frame). ``start_pose`` in the output is
   the pose of the palm link.
2. **Reachability.** Arm IK for the palm pose from :data:`poses.ARM_READY` (hand in the preshape),
   verified by forward kinematics (5 mm / 3 deg) and the joint limits, then a collision query
   against table, object and the robot itself. Failures stay in the output with their reason.
   When *no* start pose is collision-free, each reachable one whose only collisions are hand links
   in the table is raised by its depth plus :data:`RAISE_MARGIN` and checked again (``origin:
   "2b+raised"``, naming its parent; one that needs more than :data:`RAISE_MAX` stays rejected):
   retargeting a preshape made on a taller example object can put a low object's fingertips below
   the table top.
3. **Ranking.** Reachable, collision-free candidates get a cheap pre-score: Qp with the contact
   flags *estimated* (a fingertip counts when its distance to the object exceeds the hand's
   smallest distance by at most :data:`REACH_ESTIMATE`) and the true region and comfort terms.
   Only ``top_k`` (default 4) are adapted fully: the best of each preshape by pre-score first
   (so one preshape whose pre-score overrates it cannot take every slot), then the next best
   overall; the rest keep ``adapted: false`` with the reason ``not among the top K``.
4. **Adaptation (2b, A5).** Hand in the preshape at the start pose, approach along the palm's
   approach axis until contact (:func:`adapt_fingers.approach`), per-finger IK onto the mesh
   (:func:`adapt_fingers.adapt_fingers`), contacts checked against the mesh, then Qp.
5. **2c.** When no candidate passes, each of the ``top_k`` best adapted candidates is relocated
   (:func:`adapt_fingers.relocate`) and the new starting pose runs through steps 2 and 4 again,
   up to ``rounds_2c`` times (default 1). Those candidates have ``origin: "2c"`` and name their parent.

Qp (``pregrasp_cli.qp``): b_i = any link of finger i touches; size(F) = the largest size over
the manipulations M_t = O.M ∩ S.M; sat(C_S) = 1 when M_t is not empty, at least
``min_finger_contacts`` fingers touch, the robot is free of collision (if ``collision_free_arm``)
and the force needed to slide, ``mu_object_table * m * g`` shared equally by the touching fingers,
is at most ``max_contact_force`` (one check serves every manipulation of M_t: sliding is the only
action and C_S does not differ between them). A candidate whose links penetrate the object or the
table by more than 2 mm never passes.

Candidates are sorted by: adapted first, then Qp (or pre-score) descending, preshape name, spec
index, rules, origin. The World may be reused across trials: :func:`prepare_world` resets the
simulation and the joints, and every IK starts from a fixed seed with a random stream keyed
by the candidate, so the output does not depend on what ran before.
"""

from __future__ import annotations

import time
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pregrasp_cli import assets
from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import (canonical_frame, make_transform, matrix_to_pose, palm_rotation_in_hand,
                                   pose_to_matrix, start_poses_world)
from pregrasp_cli.model import JointState, Manipulation, Preshape
from pregrasp_cli.phases import adapt_fingers as af
from pregrasp_cli.phases.context import Trial, envelope_sections, make_trial, open_world, trial_from_plan
from pregrasp_cli.phases.poses import arm_ready, parse_pose, select_pose
from pregrasp_cli.planio import advance
from pregrasp_cli.qp import QpWeights, qp, region_size
from pregrasp_cli.sim import silence_stdout

REACH_ESTIMATE = 0.02  # m a finger is assumed to close by IK, for the pre-score
RAISE_MARGIN = 0.003  # m: a start pose whose hand dips into the table is raised by its depth plus this
RAISE_MAX = 0.04  # m: ... at most this far (deeper start poses stay rejected)
HAND_REFERENCE = ("centroid of the preshape's active fingertip centres (tips within 15 mm of the most advanced "
                  "one along the approach axis), palm frame")
RANKING = ("pre-score = Qp with contact flags estimated from closest-point distances at the start pose "
           f"(tip distance - hand distance <= {REACH_ESTIMATE} m), exact region and comfort terms")


@dataclass(frozen=True)
class AdaptConfig:
    """Knobs of the adapt phase; defaults documented in the module docstring."""

    top_k: int = 4
    rounds_2c: int = 1
    weights: QpWeights = field(default_factory=QpWeights)

    def __post_init__(self) -> None:
        if not (isinstance(self.top_k, int) and self.top_k >= 1):
            raise InputError(f"must be an integer >= 1, got {self.top_k!r}", field="--top-k")
        if not (isinstance(self.rounds_2c, int) and self.rounds_2c >= 0):
            raise InputError(f"must be an integer >= 0, got {self.rounds_2c!r}", field="--rounds-2c")


@dataclass
class _Candidate:
    preshape: Preshape
    spec_index: int
    rules: tuple[str, str, str]
    outside_bbox: bool
    T_palm: np.ndarray
    reference: np.ndarray
    origin: str = "2b"
    parent: dict | None = None
    reachable: bool = False
    collision_free: bool = False
    adapted: bool = False
    arm_start: JointState | None = None
    joints: JointState | None = None
    contacts: list = field(default_factory=list)
    qp: dict | None = None
    prescore: float | None = None
    reason: str = ""
    approach: dict | None = None
    fingers: dict | None = None
    T_approached: np.ndarray | None = None
    hits: list = field(default_factory=list)  # robot collisions at the start pose (not in the output)

    def key(self) -> tuple:
        return (self.preshape.name, self.spec_index, self.rules, self.origin)

    def as_parent(self) -> dict:
        """How a candidate derived from this one (2c, raised) names it in the output."""
        return {"preshape": self.preshape.name, "spec_index": self.spec_index, "rules": list(self.rules),
                "origin": self.origin}

    def sort_key(self) -> tuple:
        score = self.qp["total"] if self.qp is not None else (self.prescore if self.prescore is not None else -1e9)
        return (0 if self.adapted else 1 if self.reachable else 2, -round(score, 12), *self.key())


def prepare_world(world, trial: Trial) -> None:
    """Make a (possibly reused) World ready for a trial: reset (no objects), arm at ready, hand at 0.

    A reset rather than removing the last trial's objects (~50 ms): on an emptied World the ruler's
    adapt section at pose 3 differed after pose 2 had run there (pybullet's collision state keeps
    its history), and so did its slide.
    """
    world.reset_simulation()
    world.set_joints({n: 0.0 for n in world.hand_joint_names}, couple=False)
    world.set_joints(arm_ready(world), couple=False)


def _rng_seed(seed: int, *parts) -> int:
    return zlib.crc32(repr((seed, *parts)).encode()) & 0x7FFFFFFF


def _region_sizes(trial: Trial, manipulations: list[Manipulation]) -> dict[str, float]:
    scene = trial.scene
    t = scene.table
    lo = np.array(t.center) - np.array(t.size[:2]) / 2
    hi = np.array(t.center) + np.array(t.size[:2]) / 2
    area = float(np.prod(scene.placement.size))
    T_base = pose_to_matrix(scene.robot.base_pose)
    out = {}
    for m in manipulations:
        poly = np.asarray(m.final_region.polygon, dtype=float)
        if m.final_region.frame_id == "robot":
            pts = np.column_stack((poly, np.zeros(len(poly)), np.ones(len(poly)))) @ T_base.T
            poly = pts[:, :2]
        out[m.name] = region_size(poly, lo, hi, area)
    return out


class _Run:
    """The state of one adapt run on one World."""

    def __init__(self, trial: Trial, category: str, store, world, config: AdaptConfig):
        self.trial, self.world, self.config = trial, world, config
        self.hand = trial.hand
        self.category = store.category(category)
        self.manips = store.manipulations(category)
        self.region_of = _region_sizes(trial, self.manips)
        all_pre = store.preshapes(category)
        self.preshapes = [p for p in all_pre if p.hand == self.hand.name]
        self.skipped = sorted(p.name for p in all_pre if p.hand != self.hand.name)
        self.T_object = pose_to_matrix(trial.pose_initial)
        self.mesh = trial.obj.mesh
        self.arm_names = world.arm_joint_names
        self.arm_limits = world.joint_limits(self.arm_names)
        self.ready = arm_ready(world)
        self.R_hand_palm = palm_rotation_in_hand(self.hand.approach_axis, self.hand.finger_axis)
        self.approach_palm = np.asarray(self.hand.approach_axis, dtype=float)
        fr = trial.scene.friction
        self.slide_force = fr.object_table * trial.obj.mass * abs(trial.scene.gravity[2])
        self.body = world.add_object(trial.obj.mesh, trial.obj.mass, self.T_object, name=trial.obj.name,
                                     friction=trial.obj.spec.friction, mesh_sha256=trial.obj.spec.sha256, visual=False)
        #: the hand's links (fingers and palm): their penetrations reject an adapted candidate
        self.hand_links = {n for f in self.hand.fingers for n in af.finger_links(world, f)} | {self.hand.palm_link}
        self.seen_start: dict[tuple, _Candidate] = {}
        self.seen_adapt: dict[tuple, _Candidate] = {}
        self.pre_info: dict[str, tuple[np.ndarray, list[str], dict[str, float]]] = {}
        for p in self.preshapes:
            world.set_joints(p.joints)
            ref, active = af.hand_reference(world, p.joints)
            self.pre_info[p.name] = (ref, active, world.get_joints(world.hand_joint_names).as_map())

    # -- pieces ------------------------------------------------------------------------------

    def region(self, p: Preshape) -> tuple[float, list[str]]:
        mt = [m.name for m in self.manips if m.name in p.manipulations]
        return (max((self.region_of[m] for m in mt), default=0.0), mt)

    def sat(self, p: Preshape, n_touch: int, robot_free: bool) -> float:
        _, mt = self.region(p)
        c = p.constraints
        force_ok = n_touch > 0 and self.slide_force / n_touch <= c.max_contact_force
        return float(bool(mt) and n_touch >= c.min_finger_contacts and (robot_free or not c.collision_free_arm)
                     and force_ok)

    def rate(self, p: Preshape, flags: list[bool], q_arm, robot_free: bool) -> dict[str, Any]:
        return qp(flags, self.region(p)[0], self.sat(p, int(sum(flags)), robot_free), q_arm, self.arm_limits,
                  self.config.weights)

    def candidates(self, canonical) -> list[_Candidate]:
        out = []
        for p in self.preshapes:
            ref = self.pre_info[p.name][0]
            for k, spec in enumerate(p.start_poses):
                for rp in start_poses_world(spec, canonical):
                    R = rp.T_world_hand[:3, :3] @ self.R_hand_palm
                    T = make_transform((0, 0, 0))
                    T[:3, :3] = R
                    T[:3, 3] = rp.T_world_hand[:3, 3] - R @ ref
                    out.append(_Candidate(p, k, tuple(rp.rules), bool(rp.outside_bbox), T, rp.T_world_hand[:3, 3].copy()))
        return out

    def pose_key(self, c: _Candidate) -> tuple:
        return (c.preshape.name, tuple(np.round(c.T_palm[:3, :], 9).ravel()))

    def check_start(self, c: _Candidate) -> None:
        """IK + collision at the start pose; fills reachable, collision_free, arm_start, prescore, reason.

        Retargeting often gives the same pose for several rule triples (small objects, centred
        points): such duplicates copy the first one's result.
        """
        key = self.pose_key(c)
        first = self.seen_start.get(key)
        if first is not None:
            for name in ("reachable", "collision_free", "arm_start", "joints", "prescore", "reason", "hits"):
                setattr(c, name, getattr(first, name))
            return
        self.seen_start[key] = c
        w = self.world
        hand_q = self.pre_info[c.preshape.name][2]
        w.set_joints(hand_q, couple=False)
        w.set_joints(self.ready, couple=False)
        res = af.place_hand(w, c.T_palm, self.ready, _rng_seed(self.trial.seed, *c.key()))
        c.arm_start = res.joints
        c.joints = JointState(self.arm_names + tuple(hand_q), res.joints.positions + tuple(hand_q.values()))
        if not res.success:
            c.reason = f"unreachable: {res.reason}"
            return
        c.reachable = True
        hits = w.robot_collisions()
        c.hits = hits
        if hits:
            a, b, d = min(hits, key=lambda h: (round(h[2], 5), h[0], h[1]))  # deepest; contact order varies
            c.reason = f"collides at the start pose: {a} with {b} ({d * 1000:.1f} mm)"
            return
        c.collision_free = True
        near = w.link_distances(w.robot, self.body, 0.3)  # one query for the hand and every tip
        d_hand = min(near.values(), default=0.3)
        flags = []
        for f in self.hand.fingers:
            d_tip = near.get(w.link_name(w.robot, w.link_id(f.tip_link)), 0.3)
            flags.append(d_tip - max(d_hand, 0.0) <= REACH_ESTIMATE)
        c.prescore = self.rate(c.preshape, flags, res.joints.positions, True)["total"]

    def adapt(self, c: _Candidate) -> None:
        """Approach + finger IK + honest contacts + Qp for a reachable, collision-free candidate."""
        key = self.pose_key(c)
        first = self.seen_adapt.get(key)
        if first is not None:
            for name in ("T_approached", "approach", "fingers", "joints", "contacts", "adapted", "reason"):
                setattr(c, name, getattr(first, name))
            c.qp = dict(first.qp)
            return
        self.seen_adapt[key] = c
        w = self.world
        w.set_joints(self.pre_info[c.preshape.name][2], couple=False)
        w.set_joints(c.arm_start, couple=False)
        direction = c.T_palm[:3, :3] @ self.approach_palm
        offset = float(np.linalg.norm(c.preshape.start_poses[c.spec_index].offset))
        T, travel, stop = af.approach(w, self.body, c.T_palm, c.arm_start, direction, offset + af.APPROACH_EXTRA,
                                      _rng_seed(self.trial.seed, *c.key(), "approach"))
        c.T_approached = T
        c.approach = {"distance": travel, "stopped_by": stop}
        c.fingers = af.adapt_fingers(w, self.body, self.mesh, self.T_object)
        contacts, flag_map = af.honest_contacts(w, self.body, self.mesh, self.T_object)
        hits = w.robot_collisions()
        obj_name = w.link_name(self.body, -1)
        deep = sorted((a, b) for a, b, _ in hits if a in self.hand_links and b in (obj_name, "table"))
        state = w.get_joints()
        c.joints = state
        c.contacts = contacts
        c.adapted = True
        flags = [flag_map[f.name] for f in self.hand.fingers]
        c.qp = self.rate(c.preshape, flags, [state.as_map()[n] for n in self.arm_names], not hits)
        if deep:
            c.qp["passed"] = False
            c.reason = f"{deep[0][0]} penetrates {deep[0][1]} by more than 2 mm"
        elif not c.qp["passed"]:
            c.reason = f"Qp {c.qp['total']:.3f} below the threshold {c.qp['threshold']:.3f}"
        else:
            c.reason = ""

    def relocated(self, c: _Candidate) -> _Candidate:
        """A 2c candidate from an adapted one."""
        w = self.world
        ref, active, hand_q = self.pre_info[c.preshape.name]
        w.set_joints(hand_q, couple=False)
        w.set_joints(JointState(self.arm_names, tuple(c.joints.as_map()[n] for n in self.arm_names)), couple=False)
        offset = float(np.linalg.norm(c.preshape.start_poses[c.spec_index].offset))
        T_new = af.relocate(w, self.mesh, self.T_object, w.link_pose(self.hand.palm_link), active, min(offset, 0.02))
        return _Candidate(c.preshape, c.spec_index, c.rules, c.outside_bbox, T_new, (T_new @ np.r_[ref, 1.0])[:3],
                          origin="2c" if c.origin == "2b" else c.origin + "+2c", parent=c.as_parent())

    def raised(self, c: _Candidate) -> _Candidate | None:
        """A candidate with ``c``'s start pose raised clear of the table, when only hand links dip into it.

        Retargeting puts the start pose of a low object's preshape where the example object (a taller
        one) had its side: fingers pointing down then reach into the table (the stapler at pose 14:
        every reachable start pose 12-28 mm deep). Raised by the deepest penetration plus
        :data:`RAISE_MARGIN`, the approach and finger adaptation can still bring the fingers onto the
        object. None when something else collides, or the rise would exceed :data:`RAISE_MAX`. The rise
        is vertical while pybullet's depth is along the contact normal: a fingertip against the table's
        edge face is raised too little, and the check that follows rejects it.
        """
        if not c.hits or any(a not in self.hand_links or b != "table" for a, b, _ in c.hits):
            return None
        rise = -min(d for _, _, d in c.hits) + RAISE_MARGIN
        if rise > RAISE_MAX:
            return None
        T_new = c.T_palm.copy()
        T_new[2, 3] += rise
        return _Candidate(c.preshape, c.spec_index, c.rules, c.outside_bbox, T_new, c.reference + np.array([0, 0, rise]),
                          origin=c.origin + "+raised", parent=c.as_parent())


def _candidate_dict(c: _Candidate, palm_link: str) -> dict[str, Any]:
    return {
        "preshape": c.preshape.name,
        "origin": c.origin,
        "parent": c.parent,
        "retarget": {"spec_index": c.spec_index, "rules": list(c.rules), "outside_bbox": c.outside_bbox},
        "start_pose": matrix_to_pose(c.T_palm).to_dict(),
        "start_pose_link": palm_link,
        "reference_point": [float(v) for v in c.reference],
        "reachable": c.reachable,
        "collision_free": c.collision_free,
        "adapted": c.adapted,
        "prescore": c.prescore,
        "approach": c.approach,
        "fingers": c.fingers,
        "joints": None if c.joints is None else c.joints.to_dict(),
        "contacts": [x.to_dict() for x in c.contacts],
        "qp": c.qp,
        "reason": c.reason,
    }


def run_adapt(trial: Trial, category: str, store, world, config: AdaptConfig | None = None,
              timings: dict[str, float] | None = None) -> dict[str, Any]:
    """The ``adapt`` section for ``trial`` (which must have a pose) of category ``category``.

    ``world`` is a World of the trial's scene and hand (:func:`context.open_world`); it is
    prepared here (:func:`prepare_world`) and left holding the object. ``timings``, if given,
    receives the wall time (s) of the steps ``setup``, ``start_poses`` (2a + reachability),
    ``adapt_2b`` and ``branch_2c`` (kept out of the section so that it stays deterministic).
    """
    config = config or AdaptConfig()
    clock = {"t": time.perf_counter()}
    timings = {} if timings is None else timings

    def lap(name: str) -> None:
        now = time.perf_counter()
        timings[name] = timings.get(name, 0.0) + now - clock["t"]
        clock["t"] = now

    if trial.pose_initial is None:
        raise InputError("the trial has no initial pose", field="object.pose_initial")
    prepare_world(world, trial)
    with silence_stdout():
        run = _Run(trial, category, store, world, config)
        shoulder = world.link_pose(trial.scene.robot.shoulder_link)[:3, 3]
        canonical = canonical_frame(run.T_object, run.mesh.vertices, shoulder)
        cands = run.candidates(canonical)
        lap("setup")
        for c in cands:
            run.check_start(c)
        if not any(c.collision_free for c in cands):  # every reachable start pose collides: raise those in the table
            fresh = [r for c in cands if c.reachable and c.hits and c is run.seen_start.get(run.pose_key(c))
                     for r in [run.raised(c)] if r is not None]
            for c in fresh:
                run.check_start(c)
            cands += fresh
        lap("start_poses")
        adapted = _adapt_top(run, cands)
        lap("adapt_2b")
        rounds = 0
        new_count = 0
        while rounds < config.rounds_2c and adapted and not any(c.qp["passed"] for c in adapted):
            rounds += 1
            parents = sorted(adapted, key=_Candidate.sort_key)[: config.top_k]
            fresh = [run.relocated(c) for c in parents]
            for c in fresh:
                run.check_start(c)
            new_count += len(fresh)
            cands += fresh
            adapted = _adapt_top(run, fresh)
        lap("branch_2c")
    cands.sort(key=_Candidate.sort_key)
    passed = [i for i, c in enumerate(cands) if c.qp is not None and c.qp["passed"]]
    weights = config.weights
    n, m = len(trial.hand.fingers), len(run.arm_names)
    return {
        "category": category,
        "pose_initial": trial.pose_initial.to_dict(),
        "preshapes": [p.name for p in run.preshapes],
        "preshapes_skipped_other_hand": run.skipped,
        "hand_reference": HAND_REFERENCE,
        "ranking": RANKING,
        "top_k": config.top_k,
        "qp": {"weights": weights.resolved(n, m), "maximum": weights.maximum(n, m), "threshold": weights.threshold(n, m),
               "threshold_fraction": weights.threshold_fraction},
        "branch_2c": {"used": rounds > 0, "rounds": rounds, "new_candidates": new_count},
        "counts": {
            "candidates": len(cands),
            "reachable": sum(c.reachable for c in cands),
            "collision_free": sum(c.collision_free for c in cands),
            "adapted": sum(c.adapted for c in cands),
            "passed": len(passed),
        },
        "best": passed[0] if passed else None,
        "candidates": [_candidate_dict(c, trial.hand.palm_link) for c in cands],
    }


def _adapt_top(run: _Run, cands: list[_Candidate]) -> list[_Candidate]:
    ok = sorted((c for c in cands if c.collision_free), key=_Candidate.sort_key)
    # diversity: the best candidate of each preshape first (by pre-score), then the next best overall
    firsts, seen = [], set()
    for c in ok:
        if c.preshape.name not in seen:
            seen.add(c.preshape.name)
            firsts.append(c)
    chosen = firsts[: run.config.top_k]
    ids = {id(c) for c in chosen}
    chosen += [c for c in ok if id(c) not in ids][: run.config.top_k - len(chosen)]
    ids = {id(c) for c in chosen}
    top = sorted(chosen, key=_Candidate.sort_key)
    rest = [c for c in ok if id(c) not in ids]
    for c in rest:
        c.reason = f"not adapted: not among the top {run.config.top_k} by pre-score"
    for c in top:
        run.adapt(c)
    return top


def adapt_plan(plan: dict[str, Any], source: str, store, *, world=None, scene_path: str | None = None,
               pose: str | None = None, pose_index: int | None = None,
               config: AdaptConfig | None = None, step_timings: dict[str, float] | None = None) -> dict[str, Any]:
    """A classify plan -> the adapt plan (a new dict; ``plan`` is not changed).

    ``step_timings``, if given, receives the wall time per step of :func:`run_adapt` (not in the plan).

    ``world`` is reused when given (it must match the trial's scene and hand), else one is opened
    and closed here. ``scene_path`` replaces the plan's scene (with its arm, and its hand unless the
    plan's hand was chosen apart from its scene); ``pose`` / ``pose_index`` its pose.
    """
    start = time.perf_counter()
    if isinstance(pose, str):
        pose = parse_pose(pose)
    section = plan.get("classify")
    if not isinstance(section, dict) or not isinstance(section.get("category"), str):
        raise InputError("missing: run classify first (need classify.category)", file=source, field="classify.category")
    category = section["category"]
    trial = trial_from_plan(plan, source)
    if scene_path is not None:  # the scene's arm, and its hand unless the plan's was chosen (--hand)
        chosen = trial.hand_ref if trial.hand_ref != trial.scene.robot.hand else None
        trial = make_trial(trial.obj, assets.load_scene(scene_path), scene_path=scene_path, hand=chosen,
                           seed=trial.seed, pose=trial.pose_initial, pose_index=trial.pose_index)
    own = world is None
    world = open_world(trial) if own else world
    try:
        with silence_stdout():  # pybullet's IK warns on the C-level stdout once per process
            prepare_world(world, trial)
            trial = select_pose(trial, world, pose=pose, pose_index=pose_index)
            adapt = run_adapt(trial, category, store, world, config, step_timings)
    finally:
        if own:
            world.close()
    out = advance(plan, "adapt")
    out.update(envelope_sections(trial))
    out["adapt"] = adapt
    out["timings"] = {**out.get("timings", {}), "adapt": time.perf_counter() - start}
    ok = adapt["best"] is not None
    reason = "" if ok else _why_not(adapt)
    out["result"] = {"success": ok, "reason": reason}
    return out


def _why_not(adapt: dict[str, Any]) -> str:
    n = adapt["counts"]
    if not adapt["preshapes"]:
        return f"no preshape of category {adapt['category']!r} is made for this hand"
    if n["reachable"] == 0:
        return f"none of the {n['candidates']} starting poses is reachable by the arm"
    if n["collision_free"] == 0:
        return f"all {n['reachable']} reachable starting poses collide"
    return (f"no adapted preshape reaches the Qp threshold {adapt['qp']['threshold']:.3f} "
            f"({n['adapted']} adapted, 2c {'used' if adapt['branch_2c']['used'] else 'not used'})")


__all__ = ["AdaptConfig", "adapt_plan", "prepare_world", "run_adapt"]
