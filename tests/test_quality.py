"""Known-answer and property tests for pregrasp_cli.quality (force closure, Ferrari-Canny epsilon)."""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from pregrasp_cli import quality
from pregrasp_cli.errors import InputError
from pregrasp_cli.model import Contact
from pregrasp_cli.quality import (
    GraspQuality,
    contact_wrenches,
    evaluate_grasp,
    friction_cone_edges,
    l1_hull_measure,
    linf_epsilon,
    object_radius,
)

ORIGIN = np.zeros(3)


def rim(angles_deg, radius=0.05, z=0.0):
    """(n, 6) contacts on the rim of a disk in the xy plane (outward radial normals)."""
    a = np.radians(np.asarray(angles_deg, dtype=float))
    normals = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
    return np.hstack([radius * normals + [0.0, 0.0, z], normals])


def antipodal(theta, radius=1.0):
    """Two contacts on a sphere, each tilted by ``theta`` from the line joining them (in the xy plane)."""
    n = np.array([[math.cos(theta), math.sin(theta), 0.0], [-math.cos(theta), math.sin(theta), 0.0]])
    return np.hstack([radius * n, n])


def sphere_grasp(rng, n, noise=0.3):
    """Random contacts on the unit sphere with perturbed outward normals."""
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return np.hstack([p, p + noise * rng.normal(size=(n, 3))])


def transform(contacts, rotation, translation):
    p = contacts[:, :3] @ rotation.T + translation
    return np.hstack([p, contacts[:, 3:] @ rotation.T])


# ---------------------------------------------------------------------------------------------
# friction cones and wrenches
# ---------------------------------------------------------------------------------------------


def test_friction_cone_edges_have_unit_normal_component_and_radius_mu():
    n = np.array([0.0, 0.0, -2.0])  # not unit: normalised inside
    edges = friction_cone_edges(n, 0.5, 8, tangent=[1.0, 0.0, 0.0])
    assert edges.shape == (8, 3)
    np.testing.assert_allclose(edges @ [0.0, 0.0, -1.0], 1.0)
    tangential = edges - np.outer(edges @ [0.0, 0.0, -1.0], [0.0, 0.0, -1.0])
    np.testing.assert_allclose(np.linalg.norm(tangential, axis=1), 0.5)
    np.testing.assert_allclose(edges[0], [0.5, 0.0, -1.0])  # first edge leans towards the tangent
    angles = np.arctan2(tangential[:, 1], tangential[:, 0])
    np.testing.assert_allclose(np.abs(np.diff(np.unwrap(angles))), np.full(7, np.pi / 4), atol=1e-12)


def test_friction_cone_edges_frictionless_and_bad_input():
    np.testing.assert_allclose(friction_cone_edges([1.0, 0.0, 0.0], 0.0, 6), np.tile([1.0, 0.0, 0.0], (6, 1)))
    with pytest.raises(InputError) as err:
        friction_cone_edges([0.0, 0.0, 0.0], 0.5)
    assert err.value.field == "normal_in"
    with pytest.raises(InputError) as err:
        friction_cone_edges([0.0, 0.0, 1.0], -0.1)
    assert err.value.field == "mu"
    with pytest.raises(InputError) as err:
        friction_cone_edges([0.0, 0.0, 1.0], 0.5, n_edges=2)
    assert err.value.field == "n_edges"


def test_contact_wrenches_shape_and_torque_scaling():
    c = rim([0, 120, 240], radius=0.05)
    w = contact_wrenches(c[:, :3], c[:, 3:], 0.5, ORIGIN, 0.05)
    assert w.shape == (24, 6)
    g = w.reshape(3, 8, 6)
    # forces push inward (normal component 1 along -normal), torques are p x f / radius
    np.testing.assert_allclose(np.einsum("nkj,nj->nk", g[:, :, :3], -c[:, 3:]), 1.0)
    expected = np.cross(np.broadcast_to(c[:, None, :3], (3, 8, 3)), g[:, :, :3]) / 0.05
    np.testing.assert_allclose(g[:, :, 3:], expected, atol=1e-12)
    assert contact_wrenches(c[:, :3], c[:, 3:], 0.0, ORIGIN, 0.05).shape == (3, 6)
    assert contact_wrenches(c[:, :3], c[:, 3:], 0.5, ORIGIN, 0.05, model="soft").shape == (30, 6)
    with pytest.raises(InputError) as err:
        contact_wrenches(c[:, :3], c[:2, 3:], 0.5, ORIGIN, 0.05)
    assert err.value.field == "normals"


# ---------------------------------------------------------------------------------------------
# known answers
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("mu", [0.3, 0.5, 1.0])
def test_antipodal_sphere_soft_contacts_fc_iff_inside_friction_cone(mu):
    """Two soft contacts: FC iff the joining line is inside both cones, i.e. theta < atan(mu).

    For two contacts the first cone edge points along the joining line (the centroid rule), so the
    8-edge pyramid reaches the true cone exactly in that direction and the threshold is atan(mu) itself.
    """
    threshold = math.atan(mu)
    for theta in np.linspace(0.0, min(2.0 * threshold, 1.4), 29):
        if abs(theta - threshold) < 0.01:
            continue
        q = evaluate_grasp(antipodal(theta), mu=mu, center=ORIGIN, radius=1.0, model="soft", linf=True)
        assert q.force_closure == (theta < threshold), (theta, threshold, q.reason)
        assert q.linf_exact  # two contacts: exact Minkowski hull
        if q.force_closure:
            assert q.epsilon_l1 > 0 and q.epsilon_l1 <= q.epsilon_linf <= 2 * q.epsilon_l1 + 1e-12
        else:
            assert q.epsilon_l1 == 0.0 and q.margin < 0


def _soft_wrenches(contacts, mu, tangents, rho=quality.DEFAULT_TORSION_RADIUS, radius=1.0):
    rows = []
    for (p, n_out), t in zip(((c[:3], c[3:]) for c in contacts), tangents):
        n_in = -n_out / np.linalg.norm(n_out)
        f = np.vstack([friction_cone_edges(n_in, mu, 8, tangent=t), n_in, n_in])
        tau = np.cross(p, f) / radius
        tau[-2] += mu * rho / radius * n_in
        tau[-1] -= mu * rho / radius * n_in
        rows.append(np.hstack([f, tau]))
    return np.vstack(rows)


def test_antipodal_threshold_with_mid_face_cone_is_the_inscribed_cone():
    """Turn each pyramid by pi/8 so the joining line meets the middle of a face: the threshold
    becomes the inscribed-cone angle atan(mu cos(pi/8)) (worst case of the 8-edge linearisation)."""
    mu = 0.5
    inscribed, full = math.atan(mu * math.cos(math.pi / 8)), math.atan(mu)
    for theta in (0.2, inscribed - 0.01, inscribed + 0.01, 0.5 * (inscribed + full), full + 0.01):
        c = antipodal(theta)
        tangents = []
        for p, n_out, other in ((c[0, :3], c[0, 3:], c[1, :3]), (c[1, :3], c[1, 3:], c[0, :3])):
            line = other - p
            u = line - (line @ n_out) * n_out
            u /= np.linalg.norm(u)
            v = np.cross(-n_out, u)
            tangents.append(math.cos(math.pi / 8) * u + math.sin(math.pi / 8) * v)
        m = l1_hull_measure(_soft_wrenches(c, mu, tangents))
        assert (m.epsilon > 0) == (theta < inscribed), (theta, m.reason)


def test_two_point_contacts_are_never_force_closure():
    """Point contacts cannot resist a torque about the line joining them (rank 5)."""
    for theta in (0.0, 0.2, 0.6):
        q = evaluate_grasp(antipodal(theta), mu=1.0, center=ORIGIN, radius=1.0)
        assert not q.force_closure
        assert q.rank == 5 and "rank 5 < 6" in q.reason
        assert q.epsilon_l1 == 0.0 and q.volume == 0.0 and q.margin is None


@pytest.mark.parametrize("mu", [0.02, 0.1, 0.5, 1.0])
def test_three_rim_contacts_at_120_deg_are_force_closure_for_any_friction(mu):
    """3-D point contacts with friction on a disk rim at 120 deg: the radial squeeze is an internal force
    strictly inside every cone and three non-collinear contacts give rank 6, so FC for every mu > 0."""
    q = evaluate_grasp(rim([0, 120, 240]), mu=mu, center=ORIGIN, radius=0.05, linf=True)
    assert q.force_closure and q.reason == "force closure"
    assert q.rank == 6 and q.volume > 0
    assert q.epsilon_l1 <= q.epsilon_linf <= 3 * q.epsilon_l1 + 1e-12


def test_three_rim_contacts_frictionless_are_not_force_closure():
    q = evaluate_grasp(rim([0, 120, 240]), mu=0.0, center=ORIGIN, radius=0.05)
    assert not q.force_closure and q.rank == 2 and q.epsilon_l1 == 0.0


def test_three_bunched_rim_contacts_need_mu_above_one():
    """Contacts at 0, 45, 90 deg: for mu < 1 no contact force has a positive component along (1, 1, 0),
    so the grasp is not FC; for mu clearly above 1 it is."""
    for mu, expected in ((0.5, False), (0.9, False), (1.5, True), (2.0, True)):
        q = evaluate_grasp(rim([0, 45, 90]), mu=mu, center=ORIGIN, radius=0.05)
        assert q.force_closure is expected, (mu, q.reason)
        if not expected:
            assert q.margin < 0 and q.rank == 6


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6), st.integers(0, 2**32 - 1))
def test_fewer_than_seven_frictionless_contacts_are_never_force_closure(n, seed):
    rng = np.random.default_rng(seed)
    contacts = np.hstack([rng.normal(size=(n, 3)), rng.normal(size=(n, 3))])
    q = evaluate_grasp(contacts, mu=0.0, center=rng.normal(size=3), radius=1.0, linf=True)
    assert not q.force_closure and q.epsilon_l1 == 0.0 and q.epsilon_linf == 0.0
    assert q.rank <= n - 1


def test_frictionless_sphere_is_never_force_closure_but_a_pinwheel_cube_is():
    rng = np.random.default_rng(0)
    q = evaluate_grasp(sphere_grasp(rng, 12, noise=0.0), mu=0.0, center=ORIGIN, radius=1.0)
    assert not q.force_closure and q.rank <= 5  # no frictionless contact makes a torque about the centre
    # 12 frictionless contacts on a cube, two per face, offset so that the torques positively span
    p = [(1, 0.5, 0), (1, -0.5, 0), (-1, 0, 0.5), (-1, 0, -0.5), (0, 1, 0.5), (0, 1, -0.5),
         (0.5, -1, 0), (-0.5, -1, 0), (0.5, 0, 1), (-0.5, 0, 1), (0, 0.5, -1), (0, -0.5, -1)]  # fmt: skip
    p = np.array(p, dtype=float)
    n = np.where(np.abs(p) == 1.0, p, 0.0)
    cube = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    q = evaluate_grasp(np.hstack([p, n]), mu=0.0, center=ORIGIN, vertices=cube.vertices)
    assert q.force_closure and q.rank == 6
    assert q.radius == pytest.approx(math.sqrt(3.0))


# ---------------------------------------------------------------------------------------------
# properties
# ---------------------------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(st.integers(3, 6), st.integers(0, 2**32 - 1))
def test_epsilon_is_monotone_in_mu(n, seed):
    """With unit-normal-component edges every cone for mu contains the one for a smaller mu."""
    contacts = sphere_grasp(np.random.default_rng(seed), n)
    eps = [
        evaluate_grasp(contacts, mu=mu, center=ORIGIN, radius=1.0, linf=False).epsilon_l1
        for mu in (0.0, 0.2, 0.4, 0.7, 1.0, 1.5)
    ]
    assert all(b >= a - 1e-9 for a, b in zip(eps, eps[1:])), eps


def test_epsilon_grows_strictly_with_mu_on_the_disk():
    eps = [evaluate_grasp(rim([0, 120, 240]), mu=mu, center=ORIGIN, radius=0.05).epsilon_l1 for mu in (0.1, 0.3, 0.6, 1.0)]
    assert all(b > a * 1.2 for a, b in zip(eps, eps[1:])), eps


@settings(max_examples=20, deadline=None)
@given(st.integers(3, 6), st.integers(0, 2**32 - 1))
def test_invariant_to_contact_order_rigid_motion_and_scale(n, seed):
    rng = np.random.default_rng(seed)
    contacts = sphere_grasp(rng, n)
    center = 0.2 * rng.normal(size=3)
    ref = evaluate_grasp(contacts, mu=0.6, center=center, radius=1.3, linf=False)

    perm = rng.permutation(n)
    q = evaluate_grasp(contacts[perm], mu=0.6, center=center, radius=1.3, linf=False)
    assert q.force_closure == ref.force_closure
    assert q.epsilon_l1 == pytest.approx(ref.epsilon_l1, abs=1e-9)
    assert q.volume == pytest.approx(ref.volume, rel=1e-7, abs=1e-12)

    rot = Rotation.random(random_state=rng.integers(2**31)).as_matrix()
    shift = rng.normal(size=3)
    q = evaluate_grasp(transform(contacts, rot, shift), mu=0.6, center=rot @ center + shift, radius=1.3, linf=False)
    assert q.force_closure == ref.force_closure
    assert q.epsilon_l1 == pytest.approx(ref.epsilon_l1, abs=1e-9)
    assert q.volume == pytest.approx(ref.volume, rel=1e-7, abs=1e-12)

    s = 0.037
    scaled = np.hstack([s * contacts[:, :3], contacts[:, 3:]])
    q = evaluate_grasp(scaled, mu=0.6, center=s * center, radius=s * 1.3, linf=False)
    assert q.epsilon_l1 == pytest.approx(ref.epsilon_l1, abs=1e-9)
    assert q.radius == pytest.approx(s * 1.3)


def test_scale_invariance_with_radius_from_vertices():
    mesh = trimesh.creation.cylinder(radius=0.05, height=0.02)
    contacts = rim([10, 130, 250], radius=0.05)
    ref = evaluate_grasp(contacts, mu=0.5, center=ORIGIN, vertices=mesh.vertices, linf=True)
    assert ref.radius == pytest.approx(math.hypot(0.05, 0.01))
    for s in (0.1, 7.0):
        scaled = np.hstack([s * contacts[:, :3], contacts[:, 3:]])
        q = evaluate_grasp(scaled, mu=0.5, center=ORIGIN, vertices=s * mesh.vertices, linf=True)
        assert q.epsilon_l1 == pytest.approx(ref.epsilon_l1, rel=1e-9)
        assert q.epsilon_linf == pytest.approx(ref.epsilon_linf, rel=1e-6)
        assert q.volume == pytest.approx(ref.volume, rel=1e-9)


@settings(max_examples=15, deadline=None)
@given(st.integers(3, 5), st.integers(0, 2**32 - 1))
def test_epsilon_is_the_minimum_of_the_support_function(n, seed):
    """Independent of facets: h(u) = max_j u . w_j >= epsilon for every unit u (the ball is inside)."""
    rng = np.random.default_rng(seed)
    contacts = sphere_grasp(rng, n)
    w = contact_wrenches(contacts[:, :3], contacts[:, 3:], 0.8, ORIGIN, 1.0)
    m = l1_hull_measure(w)
    u = rng.normal(size=(4000, 6))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    u = np.vstack([u, m.normals])
    h = (u @ w.T).max(axis=1)
    if m.epsilon > 0:
        assert h.min() >= m.epsilon - 1e-9
        assert h.min() == pytest.approx(m.epsilon, abs=1e-9)  # attained at the nearest facet normal
    else:
        assert h.min() <= 1e-9  # some direction no primitive wrench can push


def test_linf_epa_matches_the_exact_minkowski_hull():
    """Three contacts: the EPA value equals the exact Minkowski hull (9^3 vertex sums)."""
    rng = np.random.default_rng(11)
    checked = 0
    while checked < 2:
        contacts = sphere_grasp(rng, 3)
        w = contact_wrenches(contacts[:, :3], contacts[:, 3:], 0.6, ORIGIN, 1.0)
        m = l1_hull_measure(w)
        if m.epsilon <= 0:
            continue
        groups = w.reshape(3, 8, 6)
        approx, certified = linf_epsilon(groups)
        assert certified
        sums = np.zeros((1, 6))
        for g in groups:
            sums = (sums[:, None, :] + np.vstack([np.zeros(6), g])[None]).reshape(-1, 6)
        exact = -ConvexHull(sums).equations[:, -1].max()
        assert approx >= exact - 1e-9  # always an upper bound
        assert approx == pytest.approx(exact, rel=1e-8)
        assert m.epsilon <= exact <= 3 * m.epsilon
        checked += 1


# ---------------------------------------------------------------------------------------------
# degenerate inputs, validation, records
# ---------------------------------------------------------------------------------------------


def test_degenerate_inputs_give_a_defined_result():
    q = evaluate_grasp([], mu=0.5, center=ORIGIN)
    assert (q.force_closure, q.n_contacts, q.n_valid, q.reason) == (False, 0, 0, "fewer than 2 valid contacts")
    q = evaluate_grasp(rim([0]), mu=0.5, center=ORIGIN, radius=0.05)
    assert not q.force_closure and q.n_valid == 1 and q.epsilon_l1 == 0.0
    same = np.repeat(rim([30]), 5, axis=0)  # five coincident contacts: one cone, affine rank 2
    q = evaluate_grasp(same, mu=0.5, center=ORIGIN, radius=0.05)
    assert not q.force_closure and q.n_valid == 5 and q.rank == 2 and "degenerate" in q.reason
    bad = np.vstack([rim([0, 120, 240]), [[0.0, 0.05, 0.0, 0.0, 0.0, 0.0]], [[np.nan, 0, 0, 1, 0, 0]]])
    q = evaluate_grasp(bad, mu=0.5, center=ORIGIN, radius=0.05)
    ok = evaluate_grasp(rim([0, 120, 240]), mu=0.5, center=ORIGIN, radius=0.05)
    assert (q.n_contacts, q.n_valid) == (5, 3)
    assert q.force_closure and q.epsilon_l1 == pytest.approx(ok.epsilon_l1, abs=1e-12)


def test_duplicated_contacts_do_not_change_the_l1_hull():
    c = rim([0, 120, 240])
    ok = evaluate_grasp(c, mu=0.5, center=ORIGIN, radius=0.05, linf=False)
    q = evaluate_grasp(np.vstack([c, c]), mu=0.5, center=ORIGIN, radius=0.05, linf=False)
    assert q.force_closure and q.epsilon_l1 == pytest.approx(ok.epsilon_l1, abs=1e-12)
    assert q.volume == pytest.approx(ok.volume, rel=1e-9)


def test_accepts_model_contacts_and_is_deterministic():
    arr = rim([0, 120, 240], z=0.3)
    contacts = [Contact(link=f"tip{i}", position=tuple(r[:3]), normal=tuple(r[3:]), distance=0.0) for i, r in enumerate(arr)]
    center = (0.0, 0.0, 0.3)
    a = evaluate_grasp(contacts, mu=0.5, center=center, radius=0.05)
    b = evaluate_grasp(arr, mu=0.5, center=center, radius=0.05)
    assert a.to_dict() == b.to_dict() and a.epsilon_linf is None  # linf is off by default
    assert evaluate_grasp(contacts, mu=0.5, center=center, radius=0.05).to_dict() == a.to_dict()
    # no radius, no vertices: the farthest contact from the centre
    assert evaluate_grasp(contacts, mu=0.5, center=center).radius == pytest.approx(0.05)


def test_grasp_quality_round_trips_through_json():
    q = evaluate_grasp(rim([0, 120, 240]), mu=0.5, center=ORIGIN, radius=0.05, model="soft")
    data = json.loads(json.dumps(q.to_dict()))
    assert GraspQuality.from_dict(data) == q
    assert data["contact_model"] == "soft" and data["n_edges"] == 8


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mu": -0.1}, "mu"),
        ({"mu": float("nan")}, "mu"),
        ({"radius": 0.0}, "radius"),
        ({"center": (0.0, 0.0)}, "center"),
        ({"model": "sticky"}, "model"),
        ({"n_edges": 2}, "n_edges"),
        ({"vertices": np.zeros((0, 3)), "radius": None}, "vertices"),
        ({"contacts": np.zeros((3, 5))}, "contacts"),
        ({"contacts": ["not a contact"]}, "contacts"),
    ],
)
def test_bad_arguments_raise_input_error_naming_the_field(kwargs, field):
    args = {"contacts": rim([0, 120, 240]), "mu": 0.5, "center": ORIGIN, "radius": 0.05}
    args.update(kwargs)
    contacts = args.pop("contacts")
    with pytest.raises(InputError) as err:
        evaluate_grasp(contacts, **args)
    assert err.value.field == field


def test_object_radius():
    box = trimesh.creation.box(extents=(0.2, 0.1, 0.04))
    assert object_radius((0, 0, 0), box.vertices) == pytest.approx(math.sqrt(0.1**2 + 0.05**2 + 0.02**2))


def test_quality_imports_only_lower_layers():
    tree = ast.parse(Path(quality.__file__).read_text())
    names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    internal = {m for m in names if m.startswith("pregrasp_cli")}
    assert internal <= {"pregrasp_cli.errors", "pregrasp_cli.model", "pregrasp_cli.geometry", "pregrasp_cli.constants"}
    assert not names & {"pybullet", "click", "rich", "sqlalchemy"}


def test_origin_separated_knows_a_hull_around_the_origin_from_one_beside_it():
    from pregrasp_cli.geometry import origin_separated

    cross = np.vstack([np.eye(6), -np.eye(6)])
    assert not origin_separated(cross)  # the origin is inside
    assert origin_separated(cross + 2.0 * np.eye(6)[0])  # every point has x >= 1
    assert not origin_separated(cross + 1.0 * np.eye(6)[0])  # the origin on the boundary: no proof
    rng = np.random.default_rng(4)
    tilted = rng.normal(size=(200, 6))
    d = rng.normal(size=6)
    d /= np.linalg.norm(d)
    tilted += (0.5 - np.minimum(tilted @ d, 0.0))[:, None] * d  # all 0.5 or more beyond a plane through the origin
    assert origin_separated(tilted)


def test_a_quick_reject_gives_the_same_verdict_as_qhull():
    """Random 2-4 point contacts on a unit sphere: force closure, epsilon and the reason agree; only
    rejects skip Qhull."""
    rng = np.random.default_rng(11)
    quick = 0
    for _ in range(150):
        n = int(rng.integers(2, 5))
        normals = rng.normal(size=(n, 3))
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        contacts = np.hstack([normals, normals])  # positions on the sphere, outward normals
        a = evaluate_grasp(contacts, mu=0.5, center=np.zeros(3), radius=1.0)
        b = evaluate_grasp(contacts, mu=0.5, center=np.zeros(3), radius=1.0, quick_reject=True)
        assert (a.force_closure, a.epsilon_l1, a.reason) == (b.force_closure, b.epsilon_l1, b.reason)
        quick += b.margin is None and a.margin is not None
    assert quick > 20
