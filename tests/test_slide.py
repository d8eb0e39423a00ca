"""Phase 3 (slide): final region, Qm, verified arm path, dynamic push, negative and replay tests."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import trimesh

from pregrasp_cli import assets, constants, hands
from pregrasp_cli.geometry import make_transform, matrix_to_pose, pose_to_matrix, rotation_angle
from pregrasp_cli.model import FinalRegion, FrictionSpec, Manipulation, ManipulationConstraints
from pregrasp_cli.phases import slide as S
from pregrasp_cli.phases import slide_physics as sp
from pregrasp_cli.phases import slide_region as sr


@pytest.fixture(scope="module")
def scene():
    return assets.load_scene(constants.DEFAULT_SCENE)


def manip(polygon, overhang=None):
    return Manipulation("m", "light_box", "slide", ManipulationConstraints(), FinalRegion(tuple(polygon), "robot", overhang),
                        ("tripod",), "test")


def test_region_clipped_to_table_and_reach(scene):
    reg = sr.final_region(manip([(0.0, -0.3), (0.4, -0.3), (0.4, 0.1), (0.0, 0.1)]), scene)
    poly = np.array(reg["polygon"])
    assert poly[:, 0].min() == pytest.approx(0.15)  # table's near edge
    assert 0 < reg["size"] < 1
    far = sr.final_region(manip([(0.7, 0.0), (1.1, 0.0), (1.1, 0.3), (0.7, 0.3)]), scene)
    assert np.all(np.linalg.norm(np.array(far["polygon"]), axis=1) <= sr.REACH + 1e-9)


def test_overhang_band_and_checks(scene):
    box = trimesh.creation.box([0.1, 0.05, 0.002])
    T = make_transform([0.2, -0.3, 0.721])
    reg = sr.final_region(manip([(0.08, -0.6), (0.24, -0.6), (0.24, 0.2), (0.08, 0.2)], (0.3, 0.45)), scene,
                          box.vertices + T[:3, 3])
    xs = np.array(reg["polygon"])[:, 0]
    assert xs.min() == pytest.approx(0.15 + 0.1 * 0.05) and xs.max() == pytest.approx(0.15 + 0.1 * 0.2)
    inside = sr.pose_checks(reg, make_transform([0.16, -0.3, 0.721]), box)
    assert inside["in_region"] and inside["qm"] == 0.0 and 0.3 <= inside["overhang"] <= 0.45
    out = sr.pose_checks(reg, T, box)
    assert not out["in_region"] and out["qm"] < 0 and out["d_region"] == pytest.approx(0.2 - 0.17)


def test_polygon_distance_and_sampling():
    sq = [[0, 0], [1, 0], [1, 1], [0, 1]]
    assert sr.distance(sq, [0.5, 0.5]) == 0 and sr.distance(sq, [2, 0.5]) == pytest.approx(1.0)
    rng = np.random.default_rng(1)
    assert all(sr.inside(sq, sr.sample_inside(sq, rng, 0.1)) for _ in range(20))


def test_press_force_drag_condition():
    f = sp.press_force(1.0, 0.3, 1.0)
    assert 1.0 * f > 0.3 * (f + 9.81)
    assert sp.press_force(0.3, 0.3, 1.0) == sp.MIN_PRESS


def _worlds(scene):
    from pregrasp_cli.sim import World

    hand = hands.load_hand("five-finger")
    urdf = hands.robot_urdf(hand)
    return World(scene, hand, robot_urdf=urdf), World(scene, hand, robot_urdf=urdf)


def _run(scene, seed=0):
    mesh, mass = trimesh.creation.box([0.12, 0.08, 0.05]), 0.5
    T0 = make_transform([0.6, -0.35, 0.745])
    w, pw = _worlds(scene)
    with w, pw:
        b = w.add_object(mesh, mass, T0)
        joints = S.press_configuration(w, b, T0, mesh)
        assert joints is not None
        m = manip([(0.3, -0.45), (0.55, -0.45), (0.55, 0.15), (0.3, 0.15)])
        sec = S.slide(w, pw, m, mesh, mass, matrix_to_pose(T0), joints, seed=seed)
    return sec, mesh, mass, T0


def test_slide_reaches_region_and_replays(scene):
    sec, mesh, mass, T0 = _run(scene)
    assert sec["success"], sec["reason"]
    assert sec["in_final_region"] and sec["contact_fraction"] >= 0.95 and sec["max_joint_step"] <= 0.1
    final = pose_to_matrix(assets.Pose.from_dict(sec["object_pose_final"])) if hasattr(assets, "Pose") else None
    from pregrasp_cli.model import Pose

    final = pose_to_matrix(Pose.from_dict(sec["object_pose_final"]))
    assert np.linalg.norm(final[:2, 3] - T0[:2, 3]) > 0.05  # it moved, by contact forces only
    # replay: a fresh World following the recorded commanded hand path
    wps = sec["waypoints"]
    palm = [pose_to_matrix(Pose.from_dict(wp["hand_pose_commanded"])) for wp in wps]
    hand_joints = dict(zip(wps[0]["joints"]["names"][7:], wps[0]["joints"]["positions"][7:]))
    _, pw = _worlds(scene)
    with pw:
        sim = sp.push(pw, mesh, mass, T0, palm, [wp["t"] for wp in wps], hand_joints, sec["press_direction"])
    assert np.linalg.norm(sim["T_final"][:3, 3] - final[:3, 3]) < 0.01, (sim["T_final"][:3, 3], final[:3, 3])
    assert rotation_angle(sim["T_final"][:3, :3], final[:3, :3]) < np.radians(5)
    again, *_ = _run(scene)
    assert json.dumps(again, sort_keys=True) == json.dumps(sec, sort_keys=True)  # deterministic


def test_low_hand_friction_does_not_reach_region(scene):
    low = dataclasses.replace(scene, friction=FrictionSpec(hand_object=0.3, object_table=0.3))
    sec, *_ = _run(low)
    assert not sec["success"] and not sec["in_final_region"]
    assert "no trial reached F" in sec["reason"] or "outside F" in sec["reason"]
