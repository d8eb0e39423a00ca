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


def _placed(name, x, y, yaw, overhang):
    """A bench_grasp trial of ``name`` and its pose with ``overhang`` of its x extent over the near edge."""
    sys.path.insert(0, str(constants.REPO_ROOT / "benchmarks"))
    from bench_grasp import place

    scene = assets.load_scene(constants.DEFAULT_SCENE)
    trial = make_trial(assets.load_object(constants.BUNDLED_OBJECTS / f"{name}.obj"), scene)
    return trial, place(trial.obj, scene, x, y, yaw, overhang)


def _held(store, placed, grasp_type, max_level):
    """The grasp section of ``grasp_type`` alone on ``_placed(*placed)``, checked to have held its lift."""
    from pregrasp_cli.phases.grasp import plan_types

    trial, pose = _placed(*placed)
    world = open_world(trial)
    try:
        section = plan_types(world, trial, pose, store.grasp_types([grasp_type]), max_level=max_level)
    finally:
        world.close()
    assert section["success"] is True and section["grasp_type"] == grasp_type
    lift = section["lift_test"]
    assert lift["passed"] and lift["object_displacement"] < 0.01 and lift["object_rotation"] < np.radians(10.0)
    assert lift["object_rise"] > 0.09
    return section


def test_a_food_box_over_the_table_edge_is_wrapped_and_lifted(store):
    """The 0.8 kg food box a third over the edge (bench_grasp's second pose): the fingers' squeeze on its top
    tipped it 14-17 deg on the table and every lift slipped 2-3 cm; with the thumb alone squeezing it holds."""
    section = _held(store, ("food_box", 0.0, -0.47, 0.0, 0.33), "medium_wrap", 0)
    thumb = [c for c in section["contacts"] if c["link"].startswith("rh_th")]
    assert thumb and min(c["normal"][2] for c in thumb) < -0.5  # the thumb is under the overhang


def test_the_edge_pinch_puts_the_thumb_next_to_the_table_edge(store):
    """The thumb goes under the overhang as near the centre of mass as the table's edge face allows (the
    tip's radius and 1 mm out), on the middle of the object's chord there, not under the overhang's middle."""
    from pregrasp_cli.phases.grasp import _setup
    from pregrasp_cli.phases.grasp_sampling import GraspSampler
    from pregrasp_cli.phases.poses import arm_ready

    trial, pose = _placed("ruler", 0.0, -0.2, 0.0, 0.35)
    world = open_world(trial)
    try:
        body = _setup(world, trial, pose)
        s = GraspSampler(world, body, pose, trial.obj.mesh.vertices, trial.obj.mesh.center_mass, 1.0,
                         arm_ready(world), mesh=trial.obj.mesh)
        pinch = store.grasp_types(["edge_pinch"])[0]
        fr = s.frame(pinch)
        n = s.edge_normal
        into = next(k for k, (d, _) in enumerate(s.directions(pinch)) if d @ n < -0.9)  # fingers into the table
        d, c = s.directions(pinch)[into]
        T = s.target_pose(pinch, c, 0.0, 0.0, 0.0, d)
        centre = T[:3, :3] @ fr.centre + T[:3, 3]
        edge, outer, r = s.edge_line, s.edge_outer, world.hand.tip_radius
    finally:
        world.close()
    assert outer - edge > 0.09  # the ruler sticks out ~10 cm
    assert centre @ n == pytest.approx(edge + r + 0.001, abs=1e-6)
    assert abs(centre[1] - pose.position[1]) < 0.002  # on the ruler's centre line (it lies across the edge)


def test_a_ruler_over_the_edge_is_pinched_and_lifted(store):
    """bench_grasp's second ruler pose (diagonal, 35% over the edge): held at the overhang's middle the ruler
    turned or slipped in every lift; with the thumb next to the edge it holds."""
    _held(store, ("ruler", 0.0, -0.45, -0.6, 0.35), "edge_pinch", 2)
