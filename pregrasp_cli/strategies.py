"""Wren & Fisher grasp strategies for the three-digit hand (method.md B2-B3, Part C 15-18).

A strategy = a preshape (PRECISION, LATERAL, MANIPULATION, HOOK) + a digit trajectory (PROXIMAL:
only alpha closes; DISTAL: beta = gamma close, alpha fixed). Per candidate grasping set: a
horizontal aperture plane at the cos^2-optimal height; the thumb closing along its feature's
in-plane inward normal (fixing the hand's yaw, palm down); aperture and abduction minimising the
projected closure distance (tie-break: squared closure/normal angles); the preshape criterion
fixes the remaining flexion; the wrist follows. The digits are then opened backwards along the
trajectory until the tips clear the object for every wrist offset of the +-``wrist_error`` grid,
and a trajectory needs margin to close ``wrist_error`` past contact within its joint limit.

Angles are flexion from the extended digit in the palm plane (Part C 15). Palm frame of the URDF:
fingers along +z, thumb along -z, digits flex towards -y (the palm side); all digits share one
flexion, the fingers one abduction delta (F2 = -F1).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import trimesh

from pregrasp_cli.errors import HandError, InputError
from pregrasp_cli.geometry import matrix_to_pose
from pregrasp_cli.grasp_features import (
    MeshQuery, aperture_height, extract_features, grasping_sets, line_hits, offset_segments,
    world_mesh,
)
from pregrasp_cli.hands import apply_couplings, hand_urdf
from pregrasp_cli.model import Contact, HandSpec, JointState, Pose

__all__ = [
    "STRATEGIES", "PRESHAPES", "K_PRECISION", "LATERAL_TARGET", "DigitModel", "StrategyGrasp",
    "digit_planar", "preshape_criterion", "solve_preshape", "plan_strategy", "parse_strategy",
]

STRATEGIES = (
    "precision-proximal", "precision-distal", "lateral-proximal", "lateral-distal",
    "manipulation-proximal", "manipulation-distal", "hook-distal",
)
PRESHAPES = ("precision", "lateral", "manipulation", "hook")
K_PRECISION = 3 * math.pi / 4  # Part C 15
LATERAL_TARGET = math.pi / 2
GRID_STEP = math.radians(0.25)
DELTA_STEP = math.radians(1.0)
EXPAND_STEP = math.radians(1.0)
CONTACT_TOL = 0.002  # m: a planned tip must be this close to r from the surface
LINK_TOL = 0.0015  # m: links may come this much closer than their radius (pad contact)
CLEARANCE = 0.0005  # m: expanded tips clear the surface by at least this
MAX_CANDIDATES = 40
MAX_ALTERNATIVES = 12  # preshape-curve configurations tried per candidate, best criterion first
ALT_SPACING = math.radians(2.0)


@dataclass(frozen=True)
class DigitModel:
    """Planar kinematics of the three-digit hand read from its URDF (palm frame, metres, rad)."""

    lengths: tuple[float, float, float]
    thumb_base: tuple[float, float, float]
    finger_base: tuple[float, float, float]  # F1; F2 is mirrored in x
    alpha_limits: tuple[float, float]
    beta_limits: tuple[float, float]
    delta_limits: tuple[float, float]
    tip_radius: float
    link_radius: float = 0.008  # the URDF's digit capsules; palm_box = its palm collision box
    palm_box: tuple[tuple[float, float, float], tuple[float, float, float]] = (
        (0.0, 0.0, -0.006), (0.07, 0.02, 0.048))

    @classmethod
    def from_hand(cls, hand: HandSpec) -> tuple[DigitModel, dict[str, tuple[str, ...]]]:
        """The model and the digit joint names {'th': (a, b, g), 'f1': (d, a, b, g), 'f2': ...}."""
        thumbs = [f for f in hand.fingers if f.role == "thumb"]
        others = [f for f in hand.fingers if f.role != "thumb"]
        if len(thumbs) != 1 or len(others) != 2 or len(thumbs[0].joints) != 3 or any(
                len(f.joints) != 4 for f in others):
            raise HandError("strategies need the three-digit hand (a 3-joint thumb and two "
                            "4-joint fingers)", field="hand")
        urdf = hand_urdf(hand)
        inv = np.linalg.inv(urdf.link_transform(hand.palm_link))

        def joint_pos(name: str) -> np.ndarray:
            j = urdf.joints[name]
            return (inv @ urdf.link_transform(j.parent) @ j.origin_matrix())[:3, 3]

        th, f1 = thumbs[0], others[0]
        lengths = tuple(float(np.linalg.norm(urdf.joints[n].origin_xyz)) for n in th.joints[1:])
        tip = urdf.parent_joint(th.tip_link)
        lengths += (float(np.linalg.norm(tip.origin_xyz)),)

        def lim(name: str) -> tuple[float, float]:
            return float(urdf.joints[name].lower), float(urdf.joints[name].upper)

        model = cls(lengths, tuple(joint_pos(th.joints[0])), tuple(joint_pos(f1.joints[0])),
                    lim(f1.joints[1]), lim(f1.joints[2]), lim(f1.joints[0]), float(hand.tip_radius))
        names = {"th": tuple(th.joints), "f1": tuple(f1.joints), "f2": tuple(others[1].joints)}
        return model, names

    def tips_palm(self, alpha: float, beta: float, delta: float) -> dict[str, np.ndarray]:
        """Tip centres (3,) in the palm frame for one shared flexion and abduction."""
        return {k: pts[-1] for k, pts in self.digit_points(alpha, beta, delta).items()}

    def digit_points(self, alpha: float, beta: float, delta: float) -> dict[str, np.ndarray]:
        """(4, 3) base, middle joint, distal joint and tip of every digit in the palm frame."""
        L = self.lengths
        th = np.array([alpha, alpha + beta, alpha + 2 * beta])
        du = np.concatenate([[0.0], np.cumsum(np.multiply(L, np.cos(th)))])
        dv = np.concatenate([[0.0], np.cumsum(np.multiply(L, np.sin(th)))])
        ev = np.array([0.0, -1.0, 0.0])
        bx, by, bz = self.finger_base
        out = {"th": np.asarray(self.thumb_base) + np.outer(du, [0, 0, -1.0]) + np.outer(dv, ev)}
        for key, s in (("f1", 1.0), ("f2", -1.0)):
            base = np.array([s * bx, by, bz])
            eu = np.array([s * math.sin(delta), 0.0, math.cos(delta)])
            out[key] = base + np.outer(du, eu) + np.outer(dv, ev)
        return out

    def sample_links(self, alpha: float, beta: float, delta: float, n: int = 4) -> np.ndarray:
        """(k, 3) points along the digit links (tips excluded), palm frame."""
        pts = []
        f = np.arange(n) / n
        for p in self.digit_points(alpha, beta, delta).values():
            for a, b in zip(p[:-1], p[1:]):
                pts.append(a + f[:, None] * (b - a))
        return np.vstack(pts)

    def palm_samples(self, n: int = 5) -> np.ndarray:
        """(n*n, 3) points on the palm plate's palm-side face, palm frame."""
        (cx, cy, cz), (sx, sy, sz) = self.palm_box
        xs = cx + np.linspace(-sx / 2, sx / 2, n)
        zs = cz + np.linspace(-sz / 2, sz / 2, n)
        X, Z = np.meshgrid(xs, zs)
        return np.c_[X.ravel(), np.full(X.size, cy - sy / 2), Z.ravel()]


def digit_planar(alpha, beta, lengths=(0.045, 0.035, 0.025)):
    """Tip (u, v) in a digit's flexion plane: u along the extended digit, v towards the palm side.

    alpha, beta : float or arrays (broadcast); gamma = beta. Returns (u, v) of the same shape.
    """
    a = np.asarray(alpha, float)
    b = np.asarray(beta, float)
    L1, L2, L3 = lengths
    t2, t3 = a + b, a + 2 * b
    u = L1 * np.cos(a) + L2 * np.cos(t2) + L3 * np.cos(t3)
    v = L1 * np.sin(a) + L2 * np.sin(t2) + L3 * np.sin(t3)
    return u, v


def preshape_criterion(preshape: str, alpha, beta, lengths=(0.045, 0.035, 0.025)):
    """The quantity each preshape minimises (B2; Part C 15), same shape as alpha/beta.

    precision: |a + b + g - 3 pi / 4|; lateral: |a + b + g - pi / 2| (distal link normal to the palm
    plane); manipulation: squared deviations of a, b, g from their mid-ranges (0..100 deg, 0..90 deg);
    hook: |angle of the middle-joint-to-tip line from the palm plane - pi / 2|.
    """
    a = np.asarray(alpha, float)
    b = np.asarray(beta, float)
    if preshape == "precision":
        return np.abs(a + 2 * b - K_PRECISION)
    if preshape == "lateral":
        return np.abs(a + 2 * b - LATERAL_TARGET)
    if preshape == "manipulation":
        am, bm = math.radians(50.0), math.radians(45.0)
        return (a - am) ** 2 + 2 * (b - bm) ** 2
    if preshape == "hook":
        _, L2, L3 = lengths
        mu = L2 * np.cos(a + b) + L3 * np.cos(a + 2 * b)
        mv = L2 * np.sin(a + b) + L3 * np.sin(a + 2 * b)
        return np.abs(np.arctan2(mv, mu) - math.pi / 2)
    raise InputError(f"unknown preshape {preshape!r}; expected one of {', '.join(PRESHAPES)}",
                     field="strategy")


@functools.lru_cache(maxsize=8)
def _grid(lengths, alim, blim):
    al = np.arange(alim[0], alim[1] + 1e-9, GRID_STEP)
    be = np.arange(blim[0], blim[1] + 1e-9, GRID_STEP)
    A, B = np.meshgrid(al, be, indexing="ij")
    U, _ = digit_planar(A, B, lengths)
    return al, be, U


def solve_preshape(preshape: str, u_target: float, model: DigitModel, *, return_all: bool = False):
    """Flexion (alpha, beta) with tip coordinate ``u_target`` that minimises the preshape criterion.

    Only configurations within the joint limits with alpha + beta + gamma >= pi / 2 (distal link not
    pointing away from the preshape centre) are feasible. Returns (alpha, beta, criterion) or None;
    with ``return_all`` also the (k, 2) feasible curve points and their (k,) criterion values.
    """
    al, be, U = _grid(model.lengths, model.alpha_limits, model.beta_limits)
    D = U - u_target
    s0, s1 = D[:, :-1], D[:, 1:]
    i, j = np.nonzero((s0 == 0) | (np.sign(s0) != np.sign(s1)))
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(s0[i, j] != s1[i, j], s0[i, j] / (s0[i, j] - s1[i, j]), 0.0)
    a = al[i]
    b = be[j] + f * (be[j + 1] - be[j])
    ok = a + 2 * b >= math.pi / 2 - 1e-9
    a, b = a[ok], b[ok]
    if len(a) == 0:
        return None
    c = preshape_criterion(preshape, a, b, model.lengths)
    k = int(np.lexsort((a, c))[0])
    best = (float(a[k]), float(b[k]), float(c[k]))
    if return_all:
        return best, np.c_[a, b], c
    return best


@dataclass(frozen=True)
class StrategyGrasp:
    """One planned strategy grasp (or the reason none was found); world frame, metres, radians.

    ``joints`` is the expanded preshape to command before closing; ``contact_joints`` the
    configuration at contact (the solved preshape). ``wrist_pose`` is the hand's mount link and
    ``palm_pose`` the palm link.
    """

    strategy: str
    preshape: str
    trajectory: str | None
    success: bool
    failure_reason: str | None = None
    feature_set: dict[str, Any] | None = None
    aperture_height: float | None = None
    aperture_cos2: float | None = None
    aperture: float | None = None
    abduction: float | None = None
    wrist_pose: Pose | None = None
    palm_pose: Pose | None = None
    joints: JointState | None = None
    contact_joints: JointState | None = None
    contacts: tuple[Contact, ...] = ()
    closure_distances: dict[str, float] = field(default_factory=dict)
    projected_closure: dict[str, list[float]] = field(default_factory=dict)
    trajectory_choice: dict[str, Any] = field(default_factory=dict)
    expansion: dict[str, Any] = field(default_factory=dict)
    criterion: dict[str, Any] = field(default_factory=dict)
    stats: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (poses, joint states and contacts through their own ``to_dict``)."""
        out = {name: getattr(self, name) for name in self.__dataclass_fields__}
        out["contacts"] = [c.to_dict() for c in self.contacts]
        return {k: v.to_dict() if hasattr(v, "to_dict") else v for k, v in out.items()}


def parse_strategy(strategy: str) -> tuple[str, str | None]:
    """'precision-proximal' -> ('precision', 'proximal'); a bare preshape lets B3.6 choose."""
    key = str(strategy).strip().lower().replace("_", "-")
    if key in STRATEGIES:
        pre, traj = key.split("-")
        return pre, traj
    if key in ("precision", "lateral", "manipulation"):
        return key, None
    if key == "hook":
        return "hook", "distal"
    raise InputError(f"unknown strategy {strategy!r}; expected one of {', '.join(STRATEGIES)}",
                     field="strategy")


# ---------------------------------------------------------------------------------------------
# planning (B3 step 5 onwards)
# ---------------------------------------------------------------------------------------------


@dataclass
class _Ctx:
    mesh_w: trimesh.Trimesh
    query: MeshQuery
    features: list
    model: DigitModel
    names: dict[str, tuple[str, ...]]
    hand: HandSpec
    preshape: str
    trajectory: str | None
    table: float
    wrist_error: float
    T_root_palm: np.ndarray


def _frame(ez: np.ndarray) -> np.ndarray:
    """(3, 3) palm rotation in the world: palm faces down, +z_palm along the thumb's closing ez (2,)."""
    return np.column_stack([[-ez[1], ez[0], 0.0], [0.0, 0.0, 1.0], [ez[0], ez[1], 0.0]])


def _candidates(ctx: _Ctx, gset) -> tuple[list[dict], str | None]:
    """The 2-D part of B3 step 5 for one grasping set: one candidate per abduction delta."""
    m, r = ctx.model, ctx.model.tip_radius
    feats = [ctx.features[gset.thumb]] + [ctx.features[i] for i in gset.fingers]
    h, cos2, secs = aperture_height(ctx.mesh_w, feats, ctx.table + r + ctx.wrist_error, trim=r)
    if h is None:
        return [], cos2
    tsec, fsecs = secs[0], secs[1:]
    mf = np.vstack([s.sample_normals2d for s in fsecs]).mean(0)
    if np.linalg.norm(mf) < 1e-9:
        return [], "finger features have no common in-plane normal"
    mf /= np.linalg.norm(mf)
    score = tsec.sample_normals2d @ mf
    ties = np.flatnonzero(score <= score.min() + 1e-6)
    fc = np.vstack([s.samples for s in fsecs]).mean(0)
    lateral = np.abs((tsec.samples[ties] - fc) @ np.array([-mf[1], mf[0]]))
    k = int(ties[np.argmin(lateral)])
    n_t = tsec.sample_normals2d[k]
    c_t = tsec.samples[k]
    if feats[0].kind == "planar":  # exact foot of the finger centroid on the thumb's segment
        a, b = tsec.segments[0]
        f = float(np.clip((fc - a) @ (b - a) / max((b - a) @ (b - a), 1e-12), 0.0, 1.0))
        c_t = a + f * (b - a)
    T = c_t + n_t * r / max(np.linalg.norm(tsec.sample_normals3d[k, :2]), 1e-6)
    ez = -n_t
    R = _frame(ez)
    xp = R[:2, 0]
    segs = [offset_segments(s, r, 0.0 if f.kind == "planar" else 0.001) for s, f in zip(fsecs, feats[1:])]
    norms = [s.normals2d for s in fsecs]
    if len(fsecs) == 1:
        segs, norms = segs * 2, norms * 2
    elif float((fsecs[0].samples.mean(0) - T) @ xp) < float((fsecs[1].samples.mean(0) - T) @ xp):
        segs, norms = segs[::-1], norms[::-1]
    bx, _, bz = m.finger_base
    zt = m.thumb_base[2]
    out = []
    for delta in np.arange(m.delta_limits[0], m.delta_limits[1] + 1e-9, DELTA_STEP):
        sd, cd = math.sin(delta), math.cos(delta)
        rows = []
        for s, seg, nrm in zip((1.0, -1.0), segs, norms):
            p0 = T + s * bx * xp + (bz - zt) * ez
            w = s * sd * xp + (1 + cd) * ez
            d = s * sd * xp + cd * ez
            t, idx = line_hits(p0, w, seg)
            face = nrm[idx] @ d > 0
            if not face.any():
                break
            rows.append((p0, w, d, float(t[face].max()), seg, nrm))
        if len(rows) < 2:
            continue
        u = max(row[3] for row in rows)
        dist, cost, hits = [], 0.0, []
        for p0, w, d, _, seg, nrm in rows:
            t, idx = line_hits(p0 + u * w, -d, seg)
            ok = (t >= -1e-7) & (nrm[idx] @ d > 0)
            if not ok.any():
                break
            j = int(np.flatnonzero(ok)[0])
            dist.append(max(float(t[j]), 0.0))
            cost += math.acos(float(np.clip(nrm[idx[j]] @ d, -1, 1))) ** 2
            hits.append(d)
        if len(dist) < 2:
            continue
        out.append({"set": gset, "h": h, "cos2": cos2, "T": T, "ez": ez, "R": R, "delta": float(delta),
                    "u": u, "d": dist, "D": sum(dist), "cost": cost, "dirs": hits})
    return out, None if out else "no abduction lets both fingers reach their feature"


def _wrist(ctx: _Ctx, c: dict) -> np.ndarray:
    """(3,) palm origin in the world that puts the contact preshape's thumb tip on its target."""
    u, v = digit_planar(c["alpha"], c["beta"], ctx.model.lengths)
    return np.r_[c["T"] - (ctx.model.thumb_base[2] - u) * c["ez"], c["h"] + v]


def _tips(ctx, c, alpha, beta, offsets=((0.0, 0.0, 0.0),)) -> np.ndarray:
    """(len(offsets) * 3, 3) world tip centres (th, f1, f2 per wrist offset), wrist at c["O"]."""
    tips = np.array(list(ctx.model.tips_palm(alpha, beta, c["delta"]).values())) @ c["R"].T + c["O"]
    return np.vstack([tips + np.asarray(e) for e in offsets])


def _links_clear(ctx, c, alpha, beta) -> bool:
    m = ctx.model
    links = m.sample_links(alpha, beta, c["delta"]) @ c["R"].T + c["O"]
    palm = m.palm_samples() @ c["R"].T + c["O"]
    sd = ctx.query.signed_distance(np.vstack([links, palm]))
    if np.any(sd[:len(links)] < m.link_radius - LINK_TOL) or np.any(sd[len(links):] < 0.001):
        return False
    return bool(np.all(links[:, 2] >= ctx.table + m.link_radius - LINK_TOL))


def _trajectory(ctx: _Ctx, c: dict, which: str) -> dict:
    """Margin, expansion and closure distance of one trajectory from the contact preshape."""
    m, r, e = ctx.model, ctx.model.tip_radius, ctx.wrist_error
    key = 0 if which == "proximal" else 1
    lo, hi = (m.alpha_limits, m.beta_limits)[key]
    q0 = (c["alpha"], c["beta"])[key]

    def at(q):
        return (q, c["beta"]) if key == 0 else (c["alpha"], q)

    def u_of(q):
        return float(digit_planar(*at(q), m.lengths)[0])

    q, travel = q0, 0.0  # margin: the closure can continue wrist_error past the contact
    while travel < e:
        if q + EXPAND_STEP > hi + 1e-9:
            return {"ok": False, "reason": f"{which} closure has no margin: joint limit "
                    f"{math.degrees(hi):.0f} deg within {travel * 1000:.1f} mm of contact"}
        travel += abs(u_of(q + EXPAND_STEP) - u_of(q))
        q += EXPAND_STEP
    opening = np.arange(q0, lo - 1e-9, -EXPAND_STEP)
    if len(opening) < 2 or np.abs(np.diff([u_of(x) for x in opening])).sum() < e:
        return {"ok": False, "reason": f"{which} expansion reaches the joint limit before "
                f"clearing a {e * 1000:.0f} mm wrist error"}
    offs = [(x, y, z) for x in (-e, 0, e) for y in (-e, 0, e) for z in (-e, 0, e)]
    q = q0
    while True:
        q -= EXPAND_STEP
        if q < lo - 1e-9:
            return {"ok": False, "reason": f"{which} expansion reaches the joint limit before "
                    f"clearing a {e * 1000:.0f} mm wrist error"}
        nominal = _tips(ctx, c, *at(q))
        if np.any(ctx.query.signed_distance(nominal) < r - LINK_TOL) or not _links_clear(ctx, c, *at(q)):
            return {"ok": False, "reason": f"{which} closure path collides with the object"}
        tips = _tips(ctx, c, *at(q), offsets=offs)
        sd = ctx.query.signed_distance(tips)
        if np.all(sd >= r + CLEARANCE) and np.all(tips[:, 2] - r >= ctx.table + CLEARANCE):
            break
    grid = np.linspace(q, q0, 25)
    us = np.array([u_of(x) for x in grid])
    closure = float(np.abs(np.diff(us)).sum())
    return {"ok": True, "q": q, "delta_q": q0 - q, "closure": closure,
            "min_clearance": float(sd.min() - r), "margin_travel": travel}


def _joints(ctx: _Ctx, alpha: float, beta: float, delta: float) -> JointState:
    n = ctx.names
    q = {n["th"][0]: alpha, n["th"][1]: beta}
    for key, s in (("f1", 1.0), ("f2", -1.0)):
        q.update({n[key][0]: s * delta, n[key][1]: alpha, n[key][2]: beta})
    q = apply_couplings(ctx.hand, q)
    order = [j for f in ("th", "f1", "f2") for j in n[f]]
    return JointState(tuple(order), tuple(float(q[j]) for j in order))


def _realise(ctx: _Ctx, c: dict) -> tuple[dict | None, str]:
    """Try the preshape curve's configurations in criterion order (B2: a preference)."""
    why = "no preshape reaches the aperture"
    for rank, (a, b, crit) in enumerate(c["alts"]):
        c.update(alpha=a, beta=b, crit=crit)
        res, why = _realise_one(ctx, c)
        if res is not None:
            res["criterion"].update(curve_rank=rank, best_on_curve=c["alts"][0][2])
            return res, ""
    return None, why


def _alternatives(preshape: str, u: float, model: DigitModel, n: int = MAX_ALTERNATIVES):
    """Up to ``n`` (alpha, beta, criterion) of the preshape curve, best first, >= 2 deg apart."""
    sol = solve_preshape(preshape, u, model, return_all=True)
    if sol is None:
        return []
    _, ab, crit = sol
    out: list[tuple[float, float, float]] = []
    for k in np.lexsort((ab[:, 0], crit)):
        if all(abs(ab[k, 0] - o[0]) >= ALT_SPACING for o in out):
            out.append((float(ab[k, 0]), float(ab[k, 1]), float(crit[k])))
            if len(out) >= n:
                break
    return out


def _realise_one(ctx: _Ctx, c: dict) -> tuple[dict | None, str]:
    """The 3-D part: preshape, contacts, collisions, trajectory, expansion; (result, reason)."""
    r = ctx.model.tip_radius
    c["O"] = _wrist(ctx, c)
    tips = _tips(ctx, c, c["alpha"], c["beta"])
    cp, dist, normal = ctx.query.closest(tips)
    sd = ctx.query.signed_distance(tips)
    if np.any(np.abs(dist - r) > CONTACT_TOL) or np.any(sd < r - CONTACT_TOL):
        return None, "a planned tip is not in contact with its feature"
    if not _links_clear(ctx, c, c["alpha"], c["beta"]):
        return None, "the digits or palm collide with the object or table at contact"
    trajs = {}
    wanted = [ctx.trajectory] if ctx.trajectory else ["proximal", "distal"]
    for which in wanted:
        trajs[which] = _trajectory(ctx, c, which)
    good = [w for w in wanted if trajs[w]["ok"]]
    if not good:
        return None, trajs[wanted[0]]["reason"]
    for which in ("proximal", "distal"):  # the B3.6 rule, reported for the requested one too
        if which not in trajs and not (ctx.preshape == "hook" and which == "proximal"):
            trajs[which] = _trajectory(ctx, c, which)
    ok = {w: t for w, t in trajs.items() if t["ok"]}
    rule = min(ok, key=lambda w: (ok[w]["closure"], w)) if ok else None
    chosen = ctx.trajectory or rule
    t = trajs[chosen]
    why = (f"B3.6 rule: smallest closure distance with margin ({rule})" if ctx.trajectory is None
           else f"requested by the strategy; the B3.6 rule would pick {rule}")
    choice = {"chosen": chosen, "rule_choice": rule, "reason": why}
    for w, tr in trajs.items():
        choice[w] = ({"closure_distance": round(tr["closure"], 6), "margin": True} if tr["ok"]
                     else {"margin": False, "reason": tr["reason"]})
    a_x, b_x = (t["q"], c["beta"]) if chosen == "proximal" else (c["alpha"], t["q"])
    T_wp = np.r_[np.c_[c["R"], c["O"]], [[0.0, 0.0, 0.0, 1.0]]]
    T_wm = T_wp @ np.linalg.inv(ctx.T_root_palm)
    tip_links = [f.tip_link for f in ctx.hand.fingers if f.role == "thumb"]
    tip_links += [f.tip_link for f in ctx.hand.fingers if f.role != "thumb"]
    contacts = tuple(Contact(tip_links[i], tuple(cp[i]), tuple(normal[i]), float(dist[i] - r))
                     for i in range(3))
    mid = 0.5 * (tips[1] + tips[2])
    q_c, q_x = _joints(ctx, c["alpha"], c["beta"], c["delta"]), _joints(ctx, a_x, b_x, c["delta"])
    expansion = {
        "trajectory": chosen, "joint": "alpha" if chosen == "proximal" else "beta = gamma",
        "delta": -t["delta_q"], "wrist_error": ctx.wrist_error, "offsets_checked": 27,
        "min_tip_clearance": round(t["min_clearance"], 6),
        "joint_deltas": {j: round(b - a, 6) for j, a, b in zip(q_c.names, q_c.positions, q_x.positions)},
    }
    dists = {"th": t["closure"], "f1": t["closure"] + c["d"][0], "f2": t["closure"] + c["d"][1]}
    crit = {"preshape": ctx.preshape, "value": c["crit"],
            "tip_angle_sum": c["alpha"] + 2 * c["beta"],
            "target": {"precision": K_PRECISION, "lateral": LATERAL_TARGET, "hook": math.pi / 2}.get(
                ctx.preshape, "mid-range")}
    fs = {"thumb": ctx.features[c["set"].thumb].to_dict(),
          "fingers": [ctx.features[i].to_dict() for i in c["set"].fingers]}
    return {
        "trajectory": chosen, "success": True, "feature_set": fs, "aperture_height": c["h"],
        "aperture_cos2": c["cos2"], "aperture": float(np.linalg.norm(tips[0] - mid)),
        "abduction": c["delta"], "wrist_pose": matrix_to_pose(T_wm), "palm_pose": matrix_to_pose(T_wp),
        "joints": q_x, "contact_joints": q_c, "contacts": contacts,
        "closure_distances": dists,
        "projected_closure": {"th": list(map(float, c["ez"])),
                              "f1": list(map(float, -c["dirs"][0])), "f2": list(map(float, -c["dirs"][1]))},
        "trajectory_choice": choice, "expansion": expansion, "criterion": crit,
    }, ""


def plan_strategy(
    mesh: trimesh.Trimesh,
    T_world_object,
    hand: HandSpec,
    strategy: str,
    *,
    table_height: float | None = None,
    wrist_error: float = 0.01,
) -> StrategyGrasp:
    """Plan one Wren & Fisher strategy grasp on ``mesh`` placed at ``T_world_object`` (4, 4).

    ``strategy`` is one of :data:`STRATEGIES` (or a bare preshape name: the B3.6 rule then picks
    the trajectory). ``table_height`` defaults to the lowest point of the placed mesh. Candidates
    are ranked by projected closure distance, then by the angle tie-break, then by the preshape
    criterion; the first that passes every 3-D check is returned. ``success`` is False with a
    ``failure_reason`` when no grasping set works. Bad input -> InputError / HandError.
    """
    preshape, trajectory = parse_strategy(strategy)
    if not (isinstance(wrist_error, (int, float)) and 0 <= wrist_error <= 0.05):
        raise InputError("wrist_error must be in [0, 0.05] m", field="wrist_error")
    model, names = DigitModel.from_hand(hand)
    t0 = time.perf_counter()
    mesh_w = world_mesh(mesh, T_world_object)
    table = float(mesh_w.bounds[0, 2]) if table_height is None else float(table_height)
    if not math.isfinite(table):
        raise InputError("table_height must be finite", field="table_height")
    features = extract_features(mesh, T_world_object, tip_radius=model.tip_radius)
    sets = grasping_sets(features, hook_centre=mesh_w.centroid if preshape == "hook" else None)
    name = strategy if strategy in STRATEGIES else preshape
    ctx = _Ctx(mesh_w, MeshQuery(mesh_w), features, model, names, hand, preshape, trajectory, table,
               float(wrist_error), hand_urdf(hand).link_transform(hand.palm_link))
    cands, reasons = [], {}
    for gset in sets:
        found, why = _candidates(ctx, gset)
        cands.extend(found)
        if why:
            reasons[why] = reasons.get(why, 0) + 1
    groups: dict[tuple, list[dict]] = {}
    for c in cands:
        groups.setdefault((round(c["D"] / 0.0005), round(c["cost"], 2)), []).append(c)
    tried = 0
    for key in sorted(groups):
        tier = []
        for c in groups[key]:
            c["alts"] = _alternatives(preshape, c["u"], model)
            if c["alts"]:
                tier.append(c)
            else:
                why = "no preshape reaches the aperture"
                reasons[why] = reasons.get(why, 0) + 1
        tier.sort(key=lambda c: (round(c["alts"][0][2], 6), c["set"].thumb, c["set"].fingers, c["delta"]))
        for c in tier:
            if tried >= MAX_CANDIDATES:
                break
            tried += 1
            res, why = _realise(ctx, c)
            stats = {"features": len(features), "sets": len(sets), "candidates": len(cands),
                     "tried": tried, "time_s": round(time.perf_counter() - t0, 4)}
            if res is not None:
                return StrategyGrasp(strategy=name, preshape=preshape, stats=stats, **res)
            reasons[why] = reasons.get(why, 0) + 1
    stats = {"features": len(features), "sets": len(sets), "candidates": len(cands), "tried": tried,
             "time_s": round(time.perf_counter() - t0, 4)}
    summary = "; ".join(f"{k} ({v}x)" for k, v in sorted(reasons.items(), key=lambda kv: -kv[1]))
    return StrategyGrasp(name, preshape, trajectory, False,
                         f"no grasping set works for {name}: {summary or 'no candidate grasping sets'}",
                         stats=stats)
