"""Grasp wrench spaces, force closure and the Ferrari-Canny epsilon (method.md A9, Part C item 9).

Pure numpy/scipy. The pipeline is

    contacts -> linearised friction cones -> primitive wrenches -> convex hull -> epsilon, volume

Conventions
-----------
Contacts
    ``position`` in world coordinates and ``normal`` = the object's OUTWARD unit surface normal
    (as :class:`pregrasp_cli.model.Contact`). A finger pushes along the inward normal ``-normal``.
    Contacts whose position or normal is not finite, or whose normal is (nearly) zero, are dropped
    and counted as invalid; coincident contacts are allowed (they simply add no rank).
Friction cones
    Coulomb point contacts ("point", the default) with ``n_edges`` primitive forces
    ``f_k = n_in + mu (cos(phi_k) t1 + sin(phi_k) t2)``, ``phi_k = 2 pi k / n_edges``: every primitive
    has a **unit normal component** (its length is ``sqrt(1 + mu**2)``). The regular pyramid lies
    between the inscribed circular cone of half-angle ``atan(mu cos(pi / n_edges))`` and the true cone
    ``atan(mu)``. ``t1`` is the tangential part of the direction from the contact to the centroid of all
    valid contacts (so the cones turn with the grasp and epsilon is invariant to rigid motions, order,
    scale; for two contacts an edge then lies along the joining line, so the antipodal test meets the
    true cone); when that is degenerate (< 1e-9 relative), the world axis least aligned with the normal is
    used. For ``mu == 0`` a contact has the single primitive ``n_in``. The "soft" model adds a
    linearised torsional friction about the normal: two extra primitives ``(n_in, +-mu * rho * n_in)``
    with ``rho = torsion_radius``; the contact set is the convex hull of friction and torsion
    primitives (a conservative, inscribed linearisation of the soft-finger ellipsoid).
Wrenches
    ``w = (f, (p - center) x f / radius)``: torques about ``center`` (the object's centre of mass)
    divided by ``radius`` = the largest distance from ``center`` to the object's vertices (or given
    explicitly). Forces and scaled torques are then dimensionless, and epsilon does not change when
    the whole grasp (contacts, centre and radius) is scaled.
Metrics (the contact force "magnitude" is its normal component throughout)
    * L1 (Ferrari-Canny, sum of normal forces <= 1): ``W_L1 = conv(union of all primitive wrenches)``.
    * Linf (every normal force <= 1): ``W_Linf = sum_i conv({0} U primitives of contact i)``
      (a Minkowski sum). It contains ``W_L1``, so ``epsilon_l1 <= epsilon_linf <= n * epsilon_l1``.
    * ``epsilon`` = distance from the origin to the nearest facet of the hull when the origin is
      strictly inside (force closure), else 0. ``margin`` = the L1 signed facet distance
      ``-max_j(offset_j)`` (= epsilon inside, negative outside); ``None`` for a degenerate set.
    * ``volume`` = 6-D volume of ``W_L1``.
    * Force closure <=> ``epsilon_l1 > FC_TOLERANCE``. A rank-deficient primitive set (affine rank < 6)
      is never force closure; no joggle (``QJ``) is used, so degeneracy is never hidden.
Linf computation
    Exact (hull of all per-contact vertex sums) when ``(k + 1) ** n <= LINF_EXACT_MAX_POINTS``
    (two contacts). Beyond that the full Minkowski hull is far too costly (three 8-edge contacts
    already give ~60 000 facets and 0.8 s; five give ~2 million and 100 s), so an expanding-polytope
    refinement (EPA, as in collision detection) is used: start from the L1 primitives (all inside
    ``W_Linf``), repeatedly add the support points of ``W_Linf`` along the nearest facet normals of
    the inner hull, and stop when the nearest facet's plane supports ``W_Linf``; its distance is then
    exact (certified). After ``_LINF_ROUNDS`` rounds without the certificate the smallest supporting
    plane distance found (an upper bound) is returned. ``linf_exact`` says which one was reported.

References: Ferrari & Canny, "Planning optimal grasps", ICRA 1992; Miller & Allen, "GraspIt!", 2004."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import origin_separated
from pregrasp_cli.model import Contact, Record

#: method.md Part C item 9.
DEFAULT_N_EDGES = 8
DEFAULT_MU = 0.5
#: Effective contact-patch radius of the soft-finger model (m): max torsion = mu * rho * f_n.
DEFAULT_TORSION_RADIUS = 0.004
CONTACT_MODELS = ("point", "soft")
#: epsilon must exceed this (wrenches are dimensionless, O(1)) for force closure.
FC_TOLERANCE = 1e-9
#: Relative singular-value threshold for the affine rank of a primitive wrench set.
RANK_TOLERANCE = 1e-9
#: Below this relative length a normal or tangent reference is treated as zero.
_ZERO = 1e-9
#: The exact Linf Minkowski hull is built only up to this many vertex sums.
LINF_EXACT_MAX_POINTS = 250
_LINF_ROUNDS = 40  # expanding-polytope rounds before giving up on exactness
_LINF_BATCH = 4  # support queries per round (more when the nearest facets tie)
_LINF_MAX_BATCH = 64
_LINF_TOL = 1e-10


@dataclass(frozen=True)
class GraspQuality(Record):
    """The quality of one grasp (see the module docstring for the definitions).

    ``reason`` says why in words: "force closure", "origin outside the grasp wrench space",
    "fewer than 2 valid contacts", "wrench space is degenerate (rank 5 < 6)", ...
    """

    force_closure: bool
    epsilon_l1: float
    epsilon_linf: float | None  # None when not computed (linf=False)
    margin: float | None  # signed L1 facet distance; None for a degenerate wrench set
    volume: float  # 6-D volume of the L1 grasp wrench space (0 when degenerate)
    n_contacts: int
    n_valid: int
    rank: int  # affine rank of the primitive wrenches (0..6)
    mu: float
    radius: float  # m, the torque scale
    n_edges: int
    contact_model: str = "point"
    linf_exact: bool = False
    reason: str = ""


class HullMeasure(NamedTuple):
    """The L1 measures of one primitive wrench set."""

    epsilon: float
    margin: float | None
    volume: float
    rank: int
    reason: str
    normals: np.ndarray | None  # (f, 6) outward unit facet normals, None when degenerate


# ---------------------------------------------------------------------------------------------
# friction cones and wrenches
# ---------------------------------------------------------------------------------------------


def _check_mu(mu: Any) -> float:
    try:
        value = float(mu)
    except (TypeError, ValueError):
        raise InputError(f"friction coefficient must be a number, got {mu!r:.40}", field="mu") from None
    if not math.isfinite(value) or value < 0:
        raise InputError(f"friction coefficient must be finite and >= 0, got {value}", field="mu")
    return value


def _check_edges(n_edges: Any) -> int:
    if isinstance(n_edges, bool) or not isinstance(n_edges, int | np.integer) or n_edges < 3:
        raise InputError(f"must be an integer >= 3, got {n_edges!r:.40}", field="n_edges")
    return int(n_edges)


def _tangent_basis(n_in: np.ndarray, reference: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal tangents ``t1, t2`` (each (n, 3)) with ``t1`` along the tangential part of ``reference``."""
    n = n_in.shape[0]
    t1 = np.zeros((n, 3))
    if reference is not None:
        ref = np.asarray(reference, dtype=float).reshape(n, 3)
        t1 = ref - np.sum(ref * n_in, axis=1, keepdims=True) * n_in
    length = np.linalg.norm(t1, axis=1)
    scale = 1.0 if reference is None else np.maximum(np.linalg.norm(ref, axis=1), 1.0)
    bad = ~(length > _ZERO * scale)
    if np.any(bad):
        axes = np.eye(3)[np.argmin(np.abs(n_in[bad]), axis=1)]
        t1[bad] = axes - np.sum(axes * n_in[bad], axis=1, keepdims=True) * n_in[bad]
        length[bad] = np.linalg.norm(t1[bad], axis=1)
    t1 = t1 / length[:, None]
    t2 = np.cross(n_in, t1)
    return t1, t2


def _cone_edges(n_in: np.ndarray, mu: float, n_edges: int, reference: np.ndarray | None) -> np.ndarray:
    """Primitive forces ``(n, n_edges, 3)`` (``(n, 1, 3)`` when ``mu == 0``) for unit inward normals."""
    if mu == 0.0:
        return n_in[:, None, :].copy()
    t1, t2 = _tangent_basis(n_in, reference)
    phi = 2.0 * np.pi * np.arange(n_edges) / n_edges
    tangential = np.cos(phi)[None, :, None] * t1[:, None, :] + np.sin(phi)[None, :, None] * t2[:, None, :]
    return n_in[:, None, :] + mu * tangential


def friction_cone_edges(normal_in, mu: float, n_edges: int = DEFAULT_N_EDGES, tangent=None) -> np.ndarray:
    """Edges of the linearised Coulomb friction cone around an inward normal.

    Parameters
    ----------
    normal_in : (3,) float
        Direction the finger pushes (the object's inward normal); normalised here.
    mu : float
        Friction coefficient, >= 0.
    n_edges : int
        Number of edges (>= 3).
    tangent : (3,) float, optional
        The first edge leans towards the tangential part of this direction (default: the world axis
        least aligned with the normal).

    Returns
    -------
    edges : (n_edges, 3) float
        ``n_in + mu (cos(phi_k) t1 + sin(phi_k) t2)``: unit normal component, length sqrt(1 + mu^2).
        For ``mu == 0`` all rows equal ``n_in``.

    Raises
    ------
    InputError
        Bad ``mu``, ``n_edges`` or a zero / non-finite normal.
    """
    mu = _check_mu(mu)
    n_edges = _check_edges(n_edges)
    n = np.asarray(normal_in, dtype=float).reshape(3)
    length = np.linalg.norm(n)
    if not np.all(np.isfinite(n)) or not length > _ZERO:
        raise InputError("must be a finite non-zero vector", field="normal_in")
    n_in = (n / length)[None, :]
    ref = None if tangent is None else np.asarray(tangent, dtype=float).reshape(1, 3)
    edges = _cone_edges(n_in, mu, n_edges, ref)[0]
    return np.repeat(edges, n_edges, axis=0) if mu == 0.0 else edges


def _wrench_groups(
    positions: np.ndarray,
    normals_in: np.ndarray,
    mu: float,
    center: np.ndarray,
    radius: float,
    n_edges: int,
    model: str,
    torsion_radius: float,
) -> np.ndarray:
    """Primitive wrenches grouped per contact, ``(n, k, 6)``; inputs are already valid."""
    reference = positions.mean(axis=0)[None, :] - positions
    forces = _cone_edges(normals_in, mu, n_edges, reference)  # (n, k, 3)
    if model == "soft" and mu > 0.0 and torsion_radius > 0.0:
        normal_force = normals_in[:, None, :]
        forces = np.concatenate([forces, normal_force, normal_force], axis=1)
    arm = (positions - center)[:, None, :]
    torques = np.cross(np.broadcast_to(arm, forces.shape), forces) / radius
    if model == "soft" and mu > 0.0 and torsion_radius > 0.0:
        spin = mu * torsion_radius / radius * normals_in
        torques[:, -2, :] += spin
        torques[:, -1, :] -= spin
    return np.concatenate([forces, torques], axis=2)


def contact_wrenches(
    positions,
    normals,
    mu: float,
    center,
    radius: float,
    n_edges: int = DEFAULT_N_EDGES,
    *,
    model: str = "point",
    torsion_radius: float = DEFAULT_TORSION_RADIUS,
) -> np.ndarray:
    """Primitive wrenches of a set of valid contacts.

    Parameters
    ----------
    positions : (n, 3) float
        Contact points (world).
    normals : (n, 3) float
        The object's OUTWARD normals at the contacts (normalised here; must be non-zero).
    mu : float
        Friction coefficient, >= 0.
    center : (3,) float
        Torque reference point (the object's centre of mass).
    radius : float
        Torque scale (m), > 0.
    n_edges : int
        Friction-cone edges per contact.
    model : {"point", "soft"}
        Point contact with friction, or soft finger (adds two torsion primitives).
    torsion_radius : float
        Soft model only: max torsional moment = mu * torsion_radius * normal force.

    Returns
    -------
    wrenches : (n * k, 6) float
        Rows ``(f, (p - center) x f / radius)``, contact-major (``reshape(n, k, 6)`` groups them);
        ``k = n_edges`` (1 when ``mu == 0``), plus 2 for the soft model with ``mu > 0``.
    """
    mu = _check_mu(mu)
    n_edges = _check_edges(n_edges)
    model = _check_model(model)
    radius = _check_radius(radius)
    p = _as_points(positions, "positions")
    n = _as_points(normals, "normals")
    if p.shape != n.shape:
        raise InputError(f"must match positions {p.shape}, got {n.shape}", field="normals")
    length = np.linalg.norm(n, axis=1)
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(n)) and np.all(length > _ZERO)):
        raise InputError("positions and normals must be finite, normals non-zero", field="normals")
    c = _as_center(center)
    if p.shape[0] == 0:
        return np.zeros((0, 6))
    groups = _wrench_groups(p, -n / length[:, None], mu, c, radius, n_edges, model, float(torsion_radius))
    return groups.reshape(-1, 6)


# ---------------------------------------------------------------------------------------------
# hulls
# ---------------------------------------------------------------------------------------------


def _hull(points: np.ndarray) -> ConvexHull:
    """Qhull without pre-merging (fast); on a precision error, retry with the default merging."""
    try:
        return ConvexHull(points, qhull_options="Q0")
    except QhullError:
        return ConvexHull(points)


def _affine_rank(points: np.ndarray) -> int:
    if points.shape[0] < 2:
        return 0
    s = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    return int(np.sum(s > RANK_TOLERANCE * max(1.0, float(s[0]))))


def l1_hull_measure(wrenches, quick_reject: bool = False) -> HullMeasure:
    """Ferrari-Canny L1 measures of a primitive wrench set.

    Parameters
    ----------
    wrenches : (m, 6) float
        Primitive wrenches (rows), e.g. from :func:`contact_wrenches`.
    quick_reject : bool
        "origin outside" (margin None, volume 0) without Qhull when a separating plane shows it.

    Returns
    -------
    HullMeasure
        ``epsilon`` (> FC_TOLERANCE iff force closure, else 0), ``margin`` (signed facet distance of the
        origin, None when degenerate), ``volume``, affine ``rank``, ``reason`` and the facet normals.
    """
    w = np.asarray(wrenches, dtype=float).reshape(-1, 6)
    w = np.unique(w, axis=0)  # coincident contacts; sorted rows also make qhull's input order-free
    rank = _affine_rank(w)
    if rank < 6:
        return HullMeasure(0.0, None, 0.0, rank, f"wrench space is degenerate (rank {rank} < 6)", None)
    if quick_reject and origin_separated(w):
        return HullMeasure(0.0, None, 0.0, rank, "origin outside the grasp wrench space", None)
    try:
        hull = _hull(w)
    except QhullError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "error"
        return HullMeasure(0.0, None, 0.0, rank, f"wrench space is degenerate (qhull: {first})", None)
    offsets = hull.equations[:, -1]
    margin = float(-offsets.max())
    volume = float(hull.volume)
    if margin > FC_TOLERANCE:
        return HullMeasure(margin, margin, volume, rank, "force closure", hull.equations[:, :6])
    where = "outside" if margin < -FC_TOLERANCE else "on the boundary of"
    return HullMeasure(0.0, margin, volume, rank, f"origin {where} the grasp wrench space", hull.equations[:, :6])


def _support_points(groups: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Support points ``(d, 6)`` of the Linf set for ``directions`` ``(d, 6)``.

    Per contact the vertex of ``conv({0} U primitives)`` furthest along the direction, summed.
    """
    n = groups.shape[0]
    dots = np.einsum("dj,nkj->dnk", directions, groups)
    best = dots.argmax(axis=2)  # (d, n)
    value = np.take_along_axis(dots, best[:, :, None], axis=2)[:, :, 0]
    vertices = groups[np.arange(n)[None, :], best]  # (d, n, 6)
    return np.where((value > 0.0)[:, :, None], vertices, 0.0).sum(axis=1)


def linf_epsilon(groups) -> tuple[float, bool]:
    """Ferrari-Canny Linf epsilon of per-contact primitive wrenches.

    Parameters
    ----------
    groups : (n, k, 6) float
        Primitive wrenches per contact (:func:`contact_wrenches` reshaped).

    Returns
    -------
    epsilon : float
        0 when the origin is not strictly inside. Exact when ``exact``; otherwise the smallest
        supporting-plane distance found (an upper bound).
    exact : bool
        Whether the value is certified exact (Minkowski hull, or the EPA stopping test held).
    """
    g = np.asarray(groups, dtype=float)
    n, k, _ = g.shape
    if (k + 1) ** n <= LINF_EXACT_MAX_POINTS:
        sums = np.zeros((1, 6))
        for i in range(n):
            vertices = np.vstack([np.zeros((1, 6)), g[i]])
            sums = (sums[:, None, :] + vertices[None, :, :]).reshape(-1, 6)
        sums = np.unique(sums, axis=0)
        if _affine_rank(sums) < 6:
            return 0.0, True
        try:
            hull = _hull(sums)
        except QhullError:
            return 0.0, True
        eps = float(-hull.equations[:, -1].max())
        return (eps if eps > FC_TOLERANCE else 0.0), True
    return _linf_epa(g)


def _linf_epa(groups: np.ndarray) -> tuple[float, bool]:
    """Expanding-polytope refinement (as EPA in collision detection) of the Linf inscribed radius.

    The inner polytope starts as the L1 primitives (all points of W_Linf). Each round takes its
    nearest distinct facets (normal u, distance d), asks for the support point s(u) of W_Linf and adds
    it when ``u . s > d``. When the nearest facet's support is no further out (``u . s <= d``), the
    plane at distance d supports W_Linf while the inner polytope (inside W_Linf) reaches d: d is exact.
    """
    points = np.unique(groups.reshape(-1, 6), axis=0)
    if _affine_rank(points) < 6:
        return 0.0, True
    upper = math.inf
    for round_ in range(_LINF_ROUNDS):
        try:
            hull = _hull(points)
        except QhullError:
            break
        eq = hull.equations
        dist = -eq[:, -1]
        near = np.argsort(dist, kind="stable")[:_LINF_MAX_BATCH * 8]
        _, first = np.unique(np.round(eq[near], 10), axis=0, return_index=True)
        distinct = near[np.sort(first)]
        ties = int(np.sum(dist[distinct] <= dist[distinct[0]] * (1 + 1e-6) + 1e-12))  # symmetric grasps
        chosen = distinct[: min(max(ties, _LINF_BATCH), _LINF_MAX_BATCH)]
        normals, d = eq[chosen, :6], dist[chosen]
        if round_ == 0 and d[0] <= FC_TOLERANCE:
            return 0.0, True  # not force closure (W_L1 and W_Linf have the same positive span)
        support = _support_points(groups, normals)
        reach = np.einsum("dj,dj->d", normals, support)
        upper = min(upper, float(reach.min()))
        if reach[0] - d[0] <= _LINF_TOL * (1.0 + d[0]):
            return float(d[0]), True
        points = np.unique(np.vstack([points, support[reach - d > _LINF_TOL]]), axis=0)
    return (upper if math.isfinite(upper) else 0.0), False


# ---------------------------------------------------------------------------------------------
# the entry point
# ---------------------------------------------------------------------------------------------


def _as_points(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError("must be an array of numbers", field=name) from None
    if arr.size == 0:
        return np.zeros((0, 3))
    if arr.ndim == 1 and arr.shape[0] == 3:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"must have shape (n, 3), got {arr.shape}", field=name)
    return arr


def _as_center(center: Any) -> np.ndarray:
    try:
        c = np.asarray(center, dtype=float)
    except (TypeError, ValueError):
        raise InputError("must be 3 numbers", field="center") from None
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise InputError(f"must be 3 finite numbers, got {center!r:.60}", field="center")
    return c


def _check_radius(radius: Any) -> float:
    try:
        r = float(radius)
    except (TypeError, ValueError):
        raise InputError(f"must be a number, got {radius!r:.40}", field="radius") from None
    if not math.isfinite(r) or r <= 0:
        raise InputError(f"must be finite and > 0, got {r}", field="radius")
    return r


def _check_model(model: Any) -> str:
    if model not in CONTACT_MODELS:
        raise InputError(f"must be one of {', '.join(CONTACT_MODELS)}, got {model!r:.40}", field="model")
    return str(model)


def _split_contacts(contacts: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(positions (n, 3), outward normals (n, 3))`` from Contacts or an (n, 6) array."""
    if isinstance(contacts, np.ndarray) or (
        isinstance(contacts, Sequence) and contacts and not isinstance(contacts[0], Contact)
    ):
        try:
            arr = np.asarray(contacts, dtype=float)
        except (TypeError, ValueError):
            raise InputError("must be Contacts or an (n, 6) array", field="contacts") from None
        if arr.size == 0:
            return np.zeros((0, 3)), np.zeros((0, 3))
        if arr.ndim != 2 or arr.shape[1] != 6:
            raise InputError(f"an array must have shape (n, 6), got {arr.shape}", field="contacts")
        return arr[:, :3], arr[:, 3:]
    items = list(contacts)
    if not all(isinstance(c, Contact) for c in items):
        raise InputError("must be Contacts or an (n, 6) array", field="contacts")
    if not items:
        return np.zeros((0, 3)), np.zeros((0, 3))
    return np.array([c.position for c in items], dtype=float), np.array([c.normal for c in items], dtype=float)


def object_radius(center, vertices) -> float:
    """Torque scale: the largest distance from ``center`` (3,) to ``vertices`` (m, 3), in metres."""
    c = _as_center(center)
    v = _as_points(vertices, "vertices")
    if v.shape[0] == 0 or not np.all(np.isfinite(v)):
        raise InputError("must be a non-empty (m, 3) array of finite numbers", field="vertices")
    r = float(np.max(np.linalg.norm(v - c, axis=1)))
    if not r > 0:
        raise InputError("all vertices coincide with the centre", field="vertices")
    return r


def evaluate_grasp(
    contacts,
    *,
    mu: float,
    center,
    radius: float | None = None,
    vertices=None,
    n_edges: int = DEFAULT_N_EDGES,
    model: str = "point",
    torsion_radius: float = DEFAULT_TORSION_RADIUS,
    linf: bool = False,
    quick_reject: bool = False,  # see l1_hull_measure: for a grasp sampler's many rejects
) -> GraspQuality:
    """Force closure, Ferrari-Canny epsilon (L1, Linf) and wrench-space volume of a grasp.

    Parameters
    ----------
    contacts : sequence of Contact, or (n, 6) float
        Contacts (position, OUTWARD object normal), all in the frame of ``center``. Invalid ones
        (non-finite, zero normal) are dropped and counted in ``n_contacts - n_valid``.
    mu : float
        Hand-object friction coefficient (the scene's ``friction.hand_object``; method.md: 0.5).
    center : (3,) float
        Torque reference point, the object's centre of mass.
    radius : float, optional
        Torque scale in metres. Default: :func:`object_radius` of ``vertices``; without vertices,
        the largest distance from ``center`` to a valid contact (1.0 if that is zero).
    vertices : (m, 3) float, optional
        Object mesh vertices in the same frame, for the radius.
    n_edges : int
        Friction-cone edges (8 by default).
    model : {"point", "soft"}
        Contact model (see module docstring).
    torsion_radius : float
        Soft model: effective patch radius (m).
    linf : bool
        Also compute the Linf epsilon (only for force-closure grasps). It costs far more than L1
        (benchmarks/bench_quality.py: tens of ms for 3-5 random contacts, up to ~0.5 s for highly
        symmetric grasps), so it is off by default; method.md C9 uses L1.

    Returns
    -------
    GraspQuality
        Never raises for degenerate geometry (no / one / coincident contacts, zero normals).

    Raises
    ------
    InputError
        Malformed arguments (negative ``mu``, bad shapes, non-positive ``radius``, unknown model).
    """
    mu = _check_mu(mu)
    n_edges = _check_edges(n_edges)
    model = _check_model(model)
    c = _as_center(center)
    positions, normals = _split_contacts(contacts)
    n_contacts = positions.shape[0]
    length = np.linalg.norm(normals, axis=1) if n_contacts else np.zeros(0)
    with np.errstate(invalid="ignore"):
        valid = np.all(np.isfinite(positions), axis=1) & np.all(np.isfinite(normals), axis=1) & (length > _ZERO)
    positions = positions[valid]
    normals_in = -normals[valid] / length[valid][:, None]
    n_valid = int(positions.shape[0])

    if radius is not None:
        r = _check_radius(radius)
    elif vertices is not None:
        r = object_radius(c, vertices)
    else:
        far = float(np.max(np.linalg.norm(positions - c, axis=1))) if n_valid else 0.0
        r = far if far > 0 else 1.0

    common = dict(n_contacts=n_contacts, n_valid=n_valid, mu=mu, radius=r, n_edges=n_edges, contact_model=model)
    if n_valid < 2:
        return GraspQuality(
            force_closure=False, epsilon_l1=0.0, epsilon_linf=0.0 if linf else None, margin=None,
            volume=0.0, rank=0, linf_exact=linf, reason="fewer than 2 valid contacts", **common,
        )  # fmt: skip
    groups = _wrench_groups(positions, normals_in, mu, c, r, n_edges, model, float(torsion_radius))
    l1 = l1_hull_measure(groups.reshape(-1, 6), quick_reject=quick_reject)
    fc = l1.epsilon > FC_TOLERANCE
    eps_linf, exact = (0.0, True) if linf and not fc else (None, False)
    if linf and fc:
        eps_linf, exact = linf_epsilon(groups)
        eps_linf = max(eps_linf, l1.epsilon)  # W_L1 is inside W_Linf
    return GraspQuality(
        force_closure=bool(fc), epsilon_l1=float(l1.epsilon), epsilon_linf=eps_linf, margin=l1.margin,
        volume=l1.volume, rank=l1.rank, linf_exact=exact, reason=l1.reason, **common,
    )  # fmt: skip
