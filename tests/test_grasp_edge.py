"""Edge grasps that survive the lift: which digits squeeze in the lift test, and a heavy box at the edge."""

from __future__ import annotations

import sys
from types import SimpleNamespace

import numpy as np
import pytest

from pregrasp_cli import assets, constants
from pregrasp_cli.phases.context import make_trial, open_world
from pregrasp_cli.phases.grasp_lift import squeeze_targets, thumb_on_top
from pregrasp_cli.store import TemplateStore


@pytest.fixture
def store(tmp_env):
    with TemplateStore.open(tmp_env["PREGRASP_DB"], seed=True) as s:
        yield s


def _fingers():
    digits = [("th", "thumb", ("rh_THJ5", "rh_THJ4", "rh_THJ3", "rh_THJ2", "rh_THJ1")),
              ("ff", "finger", ("rh_FFJ4", "rh_FFJ3", "rh_FFJ2", "rh_FFJ1")),
              ("mf", "finger", ("rh_MFJ4", "rh_MFJ3", "rh_MFJ2", "rh_MFJ1")),
              ("rf", "finger", ("rh_RFJ4", "rh_RFJ3", "rh_RFJ2", "rh_RFJ1")),
              ("lf", "finger", ("rh_LFJ5", "rh_LFJ4", "rh_LFJ3", "rh_LFJ2", "rh_LFJ1"))]
    return [SimpleNamespace(name=n, role=r, joints=j) for n, r, j in digits]


def test_the_medium_wrap_squeezes_with_the_thumb_only_unless_the_hand_is_thumb_up(store):
    from pregrasp_cli.phases.grasp_lift import SQUEEZE

    wrap = store.grasp_types(["medium_wrap"])[0]
    assert wrap.squeeze == ("th",)
    joints = wrap.joints_open  # any grasp configuration: the targets are relative to it
    q = joints.as_map()
    fingers = _fingers()
    thumb_joints = set(fingers[0].joints)
    up = squeeze_targets(wrap, joints, list(q), fingers)
    down = squeeze_targets(wrap, joints, list(q), fingers, upside_down=True)
    closed = wrap.joints_closed.as_map()
    for n in q:
        moves = abs(np.sign(closed[n] - q[n])) * SQUEEZE
        # thumb under the object: only the thumb squeezes, the fingers hold where they touched
        assert up[n] == pytest.approx(q[n] + (np.sign(closed[n] - q[n]) * SQUEEZE if n in thumb_joints else 0.0))
        # thumb on top: every digit squeezes (the fingers push up from under the overhang)
        assert abs(down[n] - q[n]) == pytest.approx(moves)
    assert any(up[n] != down[n] for n in q if n not in thumb_joints)


@pytest.mark.parametrize("thumb_z,expected", [(0.10, True), (-0.10, False), (0.0, False), (0.03, False)])
def test_thumb_on_top_needs_the_thumb_well_above_the_fingertips(thumb_z, expected):
    tips = {"th": np.array([0.0, 0.0, thumb_z]), "ff": np.array([0.05, 0.02, 0.0]),
            "mf": np.array([0.05, 0.0, 0.0]), "rf": np.array([0.05, -0.02, 0.0]), "lf": np.array([0.05, -0.04, 0.0])}
    world = SimpleNamespace(tip_positions=lambda: tips)
    assert thumb_on_top(world, _fingers()) is expected


def test_a_food_box_over_the_table_edge_is_wrapped_and_lifted(store):
    """The 0.8 kg food box a third over the edge, its long side across it (bench_grasp's first pose): the
    medium wrap's first sample holds, the thumb under the overhang squeezing alone. (The fingers' squeeze on
    its top tipped the box 14-17 deg on the table at bench_grasp's second pose, where every lift by the arm
    then slipped 2-3 cm; since the free-hand lift that pose needs refinement level 2.)"""
    from pregrasp_cli.phases.grasp import plan_types

    sys.path.insert(0, str(constants.REPO_ROOT / "benchmarks"))
    from bench_grasp import place

    scene = assets.load_scene(constants.DEFAULT_SCENE)
    trial = make_trial(assets.load_object(constants.BUNDLED_OBJECTS / "food_box.obj"), scene)
    pose = place(trial.obj, scene, 0.0, -0.54, 1.5708, 0.33)
    world = open_world(trial)
    try:
        section = plan_types(world, trial, pose, store.grasp_types(["medium_wrap"]), max_level=0)
    finally:
        world.close()
    assert section["success"] is True and section["grasp_type"] == "medium_wrap"
    lift = section["lift_test"]
    assert lift["passed"] and lift["object_displacement"] < 0.01 and lift["object_rise"] > 0.09
    thumb = [c for c in section["contacts"] if c["link"].startswith("rh_th")]
    assert thumb and min(c["normal"][2] for c in thumb) < -0.5  # the thumb is under the overhang


@pytest.mark.parametrize("yaw", [np.radians(60.0), np.radians(-120.0)])
def test_an_oblique_ruler_is_pinched_first_along_its_axis_from_its_overhanging_end(store, yaw, edge_sampler):
    """A ruler 60 deg off straight across the edge, either end out: the edge pinch's first approach
    runs along the ruler from the end that overhangs towards the table (the fingers lie along it), the
    other approaches follow; a wrap (a palm template) does not get it."""
    world, s = edge_sampler(store, "ruler", 0.0, -0.3, yaw, 0.35)
    try:
        pinch = store.grasp_types(["edge_pinch"])[0]
        wrap = store.grasp_types(["medium_wrap"])[0]
        approaches = s.approaches(pinch)
        wraps = s.approaches(wrap)
        d, c = s.directions(pinch)[0]
    finally:
        world.close()
    axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    assert np.allclose(s.edge_normal, (-1.0, 0.0, 0.0))
    inward = axis if axis @ s.edge_normal < 0 else -axis  # from the end over the edge (x < 0.25) inwards
    assert inward[0] > 0
    assert approaches[0] == pytest.approx(inward, abs=1e-6) and d == pytest.approx(inward, abs=1e-6)
    assert np.allclose(c, (0.0, 0.0, 1.0))
    assert approaches[1] == pytest.approx((1.0, 0.0, 0.0), abs=1e-6)  # then straight across, as before
    assert all(v @ inward < np.cos(np.radians(10.0)) for v in approaches[1:])  # no other takes its way
    assert wraps[0] == pytest.approx((1.0, 0.0, 0.0), abs=1e-6)  # a palm template starts straight across


@pytest.mark.parametrize("name,yaw,overhang", [("ruler", 1.5708, 0.9), ("cd", 0.5, 0.35), ("ruler", 0.0, 0.35)])
def test_no_extra_long_axis_approach_along_the_edge_on_a_disc_or_straight_across(store, name, yaw, overhang, edge_sampler):
    """No long axis across the edge (a ruler lying along it, a CD), or one that an approach already
    takes (a ruler straight across the edge): the approaches stay as they were."""
    world, s = edge_sampler(store, name, 0.0, -0.3, yaw, overhang)
    try:
        pinch = store.grasp_types(["edge_pinch"])[0]
        approaches = s.approaches(pinch)
    finally:
        world.close()
    assert s.edge_normal is not None
    if name == "ruler" and yaw == 0.0:
        assert s.long_axis_in() == pytest.approx((1.0, 0.0, 0.0), abs=1e-6)
    else:
        assert s.long_axis_in() is None
    assert approaches[0] == pytest.approx((1.0, 0.0, 0.0), abs=1e-6)  # straight across the edge first
