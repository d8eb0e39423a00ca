"""Wren & Fisher strategies on the three-digit hand (method.md B2-B3): features, preshapes, plans."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest
import trimesh

from pregrasp_cli.errors import HandError, InputError
from pregrasp_cli.geometry import pose_to_matrix
from pregrasp_cli.grasp_features import (
    MeshQuery, aperture_height, extract_features, grasping_sets, world_mesh,
)
from pregrasp_cli.hands import apply_couplings, hand_urdf, joint_limits, load_hand
from pregrasp_cli.strategies import (
    K_PRECISION, STRATEGIES, DigitModel, digit_planar, plan_strategy, preshape_criterion,
    solve_preshape,
)

SIX = STRATEGIES[:6]
TIPS = ("td_TH_tip", "td_F1_tip", "td_F2_tip")


def standing(mesh: trimesh.Trimesh, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    T = trimesh.transformations.rotation_matrix(yaw, [0, 0, 1])
    T[:3, 3] = [x, y, -mesh.bounds[0, 2]]
    return T


def mug() -> trimesh.Trimesh:
    """A mug-like handled object: cylinder body + a horizontal loop handle (bar on two struts)."""
    body = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=48)
    body.apply_translation([0, 0, 0.05])
    bar = trimesh.creation.cylinder(radius=0.01, height=0.13, sections=32)
    bar.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    bar.apply_translation([0.09, 0, 0.07])
    struts = [trimesh.creation.box((0.06, 0.012, 0.02)) for _ in range(2)]
    for s, y in zip(struts, (0.059, -0.059)):
        s.apply_translation([0.065, y, 0.07])
    return trimesh.util.concatenate([body, bar, *struts])


OBJECTS = {
    "cuboid": lambda: trimesh.creation.box((0.06, 0.04, 0.08)),
    "sphere": lambda: trimesh.creation.icosphere(3, 0.035),
    "mug": mug,
}


@functools.lru_cache(maxsize=None)
def hand():
    return load_hand("three-digit")


@functools.lru_cache(maxsize=None)
def scene(name: str):
    mesh = OBJECTS[name]()
    T = np.eye(4) if name == "mug" else standing(mesh)
    return mesh, T


@functools.lru_cache(maxsize=None)
def plan(name: str, strategy: str):
    mesh, T = scene(name)
    return plan_strategy(mesh, T, hand(), strategy)


def tips_world(g, which: str = "contact_joints", offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(3, 3) tip centres from the hand URDF's own forward kinematics at the planned wrist pose."""
    urdf = hand_urdf(hand())
    q = apply_couplings(hand(), getattr(g, which).as_map())
    T = pose_to_matrix(g.wrist_pose)
    T[:3, 3] += offset
    return np.array([(T @ urdf.link_transform(t, q))[:3, 3] for t in TIPS])


def link_points_palm(g, joint_from: str, joint_to: str) -> tuple[np.ndarray, np.ndarray]:
    """Positions in the palm frame of the child frames of two F1 joints (URDF FK)."""
    urdf = hand_urdf(hand())
    q = apply_couplings(hand(), g.contact_joints.as_map())
    inv = np.linalg.inv(urdf.link_transform("td_palm", q))
    a = (inv @ urdf.link_transform(urdf.joints[joint_from].child, q))[:3, 3]
    b = (inv @ urdf.link_transform(joint_to, q))[:3, 3]
    return a, b


def angle_to_palm_plane(vec: np.ndarray) -> float:
    return math.degrees(math.asin(min(1.0, abs(vec[1]) / np.linalg.norm(vec))))


# ---------------------------------------------------------------------------------------------
# kinematics and features
# ---------------------------------------------------------------------------------------------


def test_planar_model_matches_the_urdf_forward_kinematics():
    model, names = DigitModel.from_hand(hand())
    urdf = hand_urdf(hand())
    rng = np.random.default_rng(3)
    for _ in range(20):
        a, b, d = rng.uniform(0, 1.7), rng.uniform(0, 1.5), rng.uniform(-0.5, 0.5)
        q = apply_couplings(hand(), {"td_TH_alpha": a, "td_TH_beta": b, "td_F1_delta": d,
                                     "td_F1_alpha": a, "td_F1_beta": b, "td_F2_alpha": a, "td_F2_beta": b})
        inv = np.linalg.inv(urdf.link_transform("td_palm", q))
        mine = model.tips_palm(a, b, d)
        for key, tip in zip(("th", "f1", "f2"), TIPS):
            np.testing.assert_allclose(mine[key], (inv @ urdf.link_transform(tip, q))[:3, 3], atol=1e-9)
    assert model.lengths == pytest.approx((0.045, 0.035, 0.025))
    assert names["f2"][0] == "td_F2_delta"


def test_cuboid_features_are_six_planar_faces_and_opposing_sets():
    mesh, T = scene("cuboid")
    feats = extract_features(mesh, T)
    assert len(feats) == 6 and all(f.kind == "planar" for f in feats)
    sets = grasping_sets(feats)
    assert sets
    for s in sets:
        for f in s.fingers:
            assert feats[s.thumb].normal @ feats[f].normal < -0.7


def test_sphere_features_are_curved_with_the_sphere_radius_and_equator_plane():
    mesh, T = scene("sphere")
    feats = extract_features(mesh, T)
    assert len(feats) >= 4
    assert all(f.kind == "sphere" and f.radius == pytest.approx(0.035, rel=0.03) for f in feats)
    s = next(s for s in grasping_sets(feats) if abs(feats[s.thumb].normal[2]) < 0.3)
    mw = world_mesh(mesh, T)
    h, cos2, _ = aperture_height(mw, [feats[s.thumb], feats[s.fingers[0]]], 0.018, trim=0.008)
    assert h == pytest.approx(0.035, abs=0.0015)  # the equator: contact normals coplanar
    assert cos2 > 0.98


def test_erosion_drops_patches_more_curved_than_the_fingertip():
    thin = trimesh.creation.cylinder(radius=0.005, height=0.1, sections=32)
    assert not any(f.kind != "planar" for f in extract_features(thin))  # the side is eroded
    thick = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=32)
    assert any(f.kind == "cylinder" and f.radius == pytest.approx(0.03, rel=0.05)
               for f in extract_features(thick))


def test_signed_distance_matches_the_analytic_sphere():
    q = MeshQuery(trimesh.creation.icosphere(4, 0.05))
    pts = np.random.default_rng(0).uniform(-0.08, 0.08, (200, 3))
    np.testing.assert_allclose(q.signed_distance(pts), np.linalg.norm(pts, axis=1) - 0.05, atol=5e-4)


def test_preshape_solver_meets_its_criterion_on_the_aperture_curve():
    model, _ = DigitModel.from_hand(hand())
    for pre in ("precision", "lateral", "manipulation", "hook"):
        a, b, c = solve_preshape(pre, 0.01, model)
        assert digit_planar(a, b, model.lengths)[0] == pytest.approx(0.01, abs=2e-4)
        assert a + 2 * b >= math.pi / 2 - 1e-9
        _, pts, vals = solve_preshape(pre, 0.01, model, return_all=True)
        assert c <= vals.min() + 1e-12
    a, b, c = solve_preshape("precision", 0.01, model)
    assert c == pytest.approx(abs(a + 2 * b - K_PRECISION)) and c < 0.01
    assert preshape_criterion("lateral", 0.5, (math.pi / 2 - 0.5) / 2) == pytest.approx(0.0)


# ---------------------------------------------------------------------------------------------
# plans
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("obj", ["cuboid", "sphere"])
@pytest.mark.parametrize("strategy", SIX)
def test_six_strategies_plan_on_cuboid_and_sphere(obj, strategy):
    g = plan(obj, strategy)
    assert g.success, g.failure_reason
    assert g.strategy == strategy and g.trajectory == strategy.split("-")[1]
    mesh, T = scene(obj)
    mw = world_mesh(mesh, T)
    query = MeshQuery(mw)
    r = hand().tip_radius
    # aperture plane parallel to the table at the planned height (URDF forward kinematics)
    tips = tips_world(g)
    np.testing.assert_allclose(tips[:, 2], g.aperture_height, atol=1e-6)
    # contacts on the mesh surface, tips touching at the tip radius
    cps = np.array([c.position for c in g.contacts])
    assert np.all(query.closest(cps)[1] <= 0.002)
    assert np.all(np.abs(np.linalg.norm(tips - cps, axis=1) - r) <= 0.002)
    assert all(abs(c.distance) <= 0.002 for c in g.contacts)
    # thumb closes along the in-plane normal of its feature; the palm faces the table
    n = np.array(g.contacts[0].normal[:2])
    assert np.dot(g.projected_closure["th"], n / np.linalg.norm(n)) < -0.99
    R = pose_to_matrix(g.palm_pose)[:3, :3]
    np.testing.assert_allclose(R[:2, 2], g.projected_closure["th"], atol=1e-9)
    assert R[2, 1] == pytest.approx(1.0)  # palm normal -y_palm points down
    # joint limits (both the expanded preshape and the contact configuration)
    limits = joint_limits(hand())
    for js in (g.joints, g.contact_joints):
        for name, value in js.as_map().items():
            lo, hi = limits[name]
            assert lo - 1e-9 <= value <= hi + 1e-9, name
    assert g.contact_joints.as_map()["td_F2_delta"] == -g.contact_joints.as_map()["td_F1_delta"]
    # the expansion keeps every tip off the object for wrist offsets on the +-10 mm grid
    e = g.expansion["wrist_error"]
    assert e == 0.01 and g.expansion["trajectory"] == g.trajectory
    for off in [(x, y, z) for x in (-e, 0, e) for y in (-e, 0, e) for z in (-e, 0, e)]:
        assert np.all(query.signed_distance(tips_world(g, "joints", off)) >= r), off
    moved = [j for j, d in g.expansion["joint_deltas"].items() if d != 0]
    expect = ("alpha",) if g.trajectory == "proximal" else ("beta", "gamma")
    assert moved and all(j.split("_")[-1] in expect for j in moved)
    assert all(d <= 0 for d in g.expansion["joint_deltas"].values())  # opened backwards
    json.dumps(g.to_dict())


@pytest.mark.parametrize("obj", ["cuboid", "sphere"])
def test_preshape_criteria_hold(obj):
    model, _ = DigitModel.from_hand(hand())
    for strategy in SIX:
        g = plan(obj, strategy)
        q = g.contact_joints.as_map()
        a, b = q["td_F1_alpha"], q["td_F1_beta"]
        assert a + 2 * b >= math.pi / 2 - 1e-9  # distal link not pointing away from the centre
        u = float(digit_planar(a, b, model.lengths)[0])
        _, _, vals = solve_preshape(g.preshape, u, model, return_all=True)
        crit = g.criterion
        assert crit["value"] == pytest.approx(float(preshape_criterion(g.preshape, a, b)), abs=1e-9)
        if crit["curve_rank"] == 0:  # the ideal preshape of this aperture was feasible
            assert crit["value"] <= vals.min() + 2e-3
        else:  # better ones were tried and rejected first
            assert crit["best_on_curve"] < crit["value"]
        distal = np.subtract(*link_points_palm(g, "td_F1_gamma", "td_F1_tip")[::-1])
        if g.preshape == "precision":
            assert abs(a + 2 * b - K_PRECISION) < math.radians(3)
        if g.preshape == "lateral":
            assert crit["curve_rank"] > 0 or angle_to_palm_plane(distal) > 87
            assert angle_to_palm_plane(distal) > 60
        if g.preshape == "manipulation":
            mid = np.array([math.radians(50), math.radians(45)])
            assert np.sum((np.array([a, b]) - mid) ** 2 * [1, 2]) == pytest.approx(crit["value"])


def test_lateral_proximal_distal_link_is_perpendicular_to_the_palm():
    g = plan("cuboid", "lateral-proximal")
    distal = np.subtract(*link_points_palm(g, "td_F1_gamma", "td_F1_tip")[::-1])
    assert angle_to_palm_plane(distal) == pytest.approx(90.0, abs=3.0)


def test_hook_distal_on_a_handled_object():
    g = plan("mug", "hook-distal")
    assert g.success, g.failure_reason
    assert g.strategy == "hook-distal" and g.trajectory == "distal"
    mesh, _ = scene("mug")
    # the fingers pull on the inside of the handle bar (normals facing the mug body)
    for c in g.contacts[1:]:
        assert c.position[0] > 0.06 and c.normal[0] < -0.9
    assert g.contacts[0].normal[0] > 0.9 and g.contacts[0].position[0] > 0.095
    a, b = link_points_palm(g, "td_F1_beta", "td_F1_tip")
    assert angle_to_palm_plane(b - a) > 70  # middle joint -> tip roughly perpendicular to the palm
    query = MeshQuery(mesh)
    e = g.expansion["wrist_error"]
    for off in [(x, y, z) for x in (-e, 0, e) for y in (-e, 0, e) for z in (-e, 0, e)]:
        assert np.all(query.signed_distance(tips_world(g, "joints", off)) >= hand().tip_radius)


def test_bare_preshape_lets_the_closure_rule_choose():
    g = plan("cuboid", "manipulation")
    assert g.success and g.strategy == "manipulation"
    choice = g.trajectory_choice
    assert g.trajectory == choice["rule_choice"]
    ok = {w: choice[w]["closure_distance"] for w in ("proximal", "distal") if choice[w]["margin"]}
    assert g.trajectory == min(ok, key=ok.get)


def test_plans_are_deterministic():
    mesh, T = scene("cuboid")
    a = plan_strategy(mesh, T, hand(), "precision-distal").to_dict()
    b = plan_strategy(mesh, T, hand(), "precision-distal").to_dict()
    a["stats"].pop("time_s"), b["stats"].pop("time_s")
    assert a == b


def test_rotated_cuboid_still_plans():
    mesh = OBJECTS["cuboid"]()
    g = plan_strategy(mesh, standing(mesh, 0.4, -0.1, 0.5), hand(), "precision-proximal")
    assert g.success and g.aperture_height > 0.0


def test_failure_reason_when_nothing_fits():
    big = trimesh.creation.box((0.3, 0.3, 0.2))
    g = plan_strategy(big, standing(big), hand(), "precision-proximal")
    assert not g.success and g.failure_reason and "precision-proximal" in g.failure_reason
    assert g.to_dict()["contacts"] == []


def test_bad_input_names_the_field():
    mesh, T = scene("cuboid")
    with pytest.raises(InputError) as exc:
        plan_strategy(mesh, T, hand(), "power-wrap")
    assert "strategy" in str(exc.value)
    with pytest.raises(InputError):
        plan_strategy(mesh, np.eye(3), hand(), "precision-proximal")
    with pytest.raises(InputError):
        plan_strategy(mesh, T, hand(), "precision-proximal", wrist_error=-1)
    with pytest.raises(HandError):
        plan_strategy(mesh, T, load_hand("five-finger"), "precision-proximal")
