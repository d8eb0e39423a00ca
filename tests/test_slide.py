"""Phase 3 (slide): final region, Qm, verified arm path, dynamic push, negative and replay tests."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import trimesh

from pregrasp_cli import assets, constants, hands
from pregrasp_cli.geometry import make_transform, matrix_to_pose, pose_to_matrix, rotation_angle, transform_points
from pregrasp_cli.model import FinalRegion, FrictionSpec, Manipulation, ManipulationConstraints
from pregrasp_cli.phases import slide as S
from pregrasp_cli.phases import slide_rank as R
from pregrasp_cli.phases import slide_start as ss
from pregrasp_cli.phases import slide_physics as sp
from pregrasp_cli.phases import slide_region as sr


@pytest.fixture(scope="module")
def scene():
    return assets.load_scene(constants.DEFAULT_SCENE)


def manip(polygon, overhang=None):
    return Manipulation("m", "light_box", "slide", ManipulationConstraints(), FinalRegion(tuple(polygon), "robot", overhang),
                        ("tripod",), "test")


def test_region_clipped_to_table_and_reach(scene):
    reg = sr.final_region(manip([(0.1, -0.3), (0.5, -0.3), (0.5, 0.1), (0.1, 0.1)]), scene)
    poly = np.array(reg["polygon"])
    assert poly[:, 0].min() == pytest.approx(0.25)  # table's near edge
    assert 0 < reg["size"] < 1
    far = sr.final_region(manip([(0.7, 0.0), (1.1, 0.0), (1.1, 0.3), (0.7, 0.3)]), scene)
    assert np.all(np.linalg.norm(np.array(far["polygon"]), axis=1) <= sr.REACH + 1e-9)


def test_overhang_band_and_checks(scene):
    box = trimesh.creation.box([0.1, 0.05, 0.002])
    T = make_transform([0.3, -0.3, 0.721])
    reg = sr.final_region(manip([(0.18, -0.6), (0.34, -0.6), (0.34, 0.2), (0.18, 0.2)], (0.3, 0.45)), scene,
                          box.vertices + T[:3, 3])
    xs = np.array(reg["polygon"])[:, 0]
    assert xs.min() == pytest.approx(0.25 + 0.1 * 0.05) and xs.max() == pytest.approx(0.25 + 0.1 * 0.2)
    inside = sr.pose_checks(reg, make_transform([0.26, -0.3, 0.721]), box)
    assert inside["in_region"] and inside["qm"] == 0.0 and 0.3 <= inside["overhang"] <= 0.45
    assert inside["inland"] == pytest.approx(0.005)  # 5 mm from the band's x_min (and 45% overhang) bound
    at = make_transform([0.26, -0.3, 0.721])
    assert sr.pose_checks(reg, at, box, margin=0.004)["in_region"]
    assert not sr.pose_checks(reg, at, box, margin=0.006)["in_region"]  # within the margin of the boundary
    out = sr.pose_checks(reg, T, box)
    assert not out["in_region"] and out["qm"] < 0 and out["d_region"] == pytest.approx(0.3 - 0.27)


def test_an_overhang_region_checks_the_final_pose_and_a_least_overhang(scene):
    """In F means the final pose's own overhang is in bounds, whatever yaw the band was made for, and
    sticks out at least MIN_OVERHANG: 30-48% of a ruler lying along the edge is 9-14 mm."""
    ruler = trimesh.creation.box([0.3, 0.03, 0.003])
    region = manip([(0.18, -0.6), (0.34, -0.6), (0.34, 0.2), (0.18, 0.2)], (0.3, 0.48))
    across = make_transform([0.0, -0.3, 0.7215])  # long axis along x, across the edge
    reg = sr.final_region(region, scene, ruler.vertices + across[:3, 3])
    assert reg["min_overhang"] == sr.MIN_OVERHANG
    at = make_transform([0.25 + 0.15 - 0.4 * 0.3, -0.3, 0.7215])  # 40% of 0.3 m out
    assert sr.pose_checks(reg, at, ruler)["in_region"]
    turned = at @ make_transform([0, 0, 0], [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)])
    check = sr.pose_checks(reg, turned, ruler)  # same centroid, now along the edge: 0% out
    assert not check["in_region"] and check["d_region"] == 0.0 and check["qm"] < 0
    along = sr.final_region(region, scene, transform_points(turned, ruler.vertices))
    assert len(along["polygon"]) < 3  # 48% of 30 mm < 25 mm: no band at all
    uncapped = sr.final_region(region, scene, transform_points(turned, ruler.vertices), least=False)
    assert len(uncapped["polygon"]) >= 3 and uncapped["min_overhang"] == sr.MIN_OVERHANG  # the slide's first look
    wide = reg | {"polygon": [[0.1, -0.5], [0.5, -0.5], [0.5, 0.0], [0.1, 0.0]]}
    edge = turned.copy()
    edge[0, 3] = 0.25 + 0.015 - 0.4 * 0.03  # along the edge, 40% of its 30 mm width out
    assert 0.3 <= sr.pose_checks(wide, edge, ruler)["overhang"] <= 0.48
    short = sr.pose_checks(wide, edge, ruler)
    assert not short["in_region"] and short["off_band"] == pytest.approx(sr.MIN_OVERHANG - 0.012, abs=1e-6)
    assert "misses its band by 13.0 mm" in S._why(short, 1.0, 0.95)
    assert sr.pose_checks(wide | {"min_overhang": None}, edge, ruler)["in_region"]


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
        joints = ss.press_configuration(w, b, T0, mesh)
        assert joints is not None
        m = manip([(0.3, -0.45), (0.55, -0.45), (0.55, 0.15), (0.3, 0.15)])
        sec = S.slide(w, pw, m, mesh, mass, matrix_to_pose(T0), joints, seed=seed)
    return sec, mesh, mass, T0


def test_slide_reaches_region_and_replays(scene):
    sec, mesh, mass, T0 = _run(scene)
    assert sec["success"], sec["reason"]
    assert sec["in_final_region"] and sec["contact_fraction"] >= 0.95 and sec["max_joint_step"] <= 0.1
    from pregrasp_cli import results
    from pregrasp_cli.model import Pose

    slide_record = results.parse_section({"slide": sec}, "slide")  # the conventions.md contract
    assert len(slide_record.final_region) >= 3 and slide_record.waypoints[-1].t > 0
    final = pose_to_matrix(Pose.from_dict(sec["object_pose_final"]))
    assert np.linalg.norm(final[:2, 3] - T0[:2, 3]) > 0.05  # it moved, by contact forces only
    # replay: a fresh World following the recorded commanded hand path
    wps = sec["waypoints"]
    palm = [pose_to_matrix(Pose.from_dict(wp["hand_pose_commanded"])) for wp in wps]
    hand_joints = dict(zip(wps[0]["joints"]["names"][7:], wps[0]["joints"]["positions"][7:]))
    _, pw = _worlds(scene)
    with pw:
        sim = sp.push(pw, mesh, mass, T0, palm, [wp["t"] for wp in wps], hand_joints, sec["press_direction"],
                      gap=sec["press_gap"], backoff=sec["press_backoff"], rigid=sp.pushed_rigid(sec))
    assert np.linalg.norm(sim["T_final"][:3, 3] - final[:3, 3]) < 0.01, (sim["T_final"][:3, 3], final[:3, 3])
    assert rotation_angle(sim["T_final"][:3, :3], final[:3, :3]) < np.radians(5)
    again, *_ = _run(scene)
    assert json.dumps(again, sort_keys=True) == json.dumps(sec, sort_keys=True)  # deterministic


def test_a_push_the_arm_cannot_leave_is_not_performed(scene, monkeypatch):
    """Every push ending where the arm cannot leave: none is performed, each record says why, and the
    phase stops after MAX_SIMULATIONS of them."""
    calls = []

    def stuck(world, body, joints, T_final):
        calls.append(joints)
        return "its end penetrates the object by 12.5 mm (link rh_lftip)"
    monkeypatch.setattr(S, "end_collision", stuck)
    sec, *_ = _run(scene)
    simulated = [t for t in sec["trials"] if t.get("simulated")]
    assert not sec["success"] and sec["waypoints"] == [] and len(calls) == len(simulated) == S.MAX_SIMULATIONS
    assert sec["reason"].startswith("no push the arm can leave in")
    assert all(t["reason"].startswith("the arm cannot leave the push's end: its end penetrates") and not t["success"]
               for t in simulated)
    assert "its end penetrates the object by 12.5 mm" in sec["reason"]


def test_low_hand_friction_does_not_reach_region(scene):
    low = dataclasses.replace(scene, friction=FrictionSpec(hand_object=0.3, object_table=0.3))
    sec, *_ = _run(low)
    assert not sec["success"] and not sec["in_final_region"]
    assert "no trial reached F" in sec["reason"] or "outside F" in sec["reason"]


def test_press_direction_top_or_side():
    assert np.allclose(sp.press_direction([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), [0, 0, -1])
    side = sp.press_direction([[0.0, 1.0, 0.0], [0.1, 0.9, 0.1]])
    assert side[2] == 0.0 and side[1] < -0.9 and np.isclose(np.linalg.norm(side), 1.0)


def test_arc_motion_keeps_clear_of_the_base():
    c = ManipulationConstraints()
    pivot = np.array([0.45, 0.3, 0.73])
    shift = np.array([-0.25, -0.75, 0.0])  # to (0.2, -0.45): a straight line passes 0.2 m from the base axis
    steps = sp.motions(pivot, shift, 0.1, c, base_xy=(0.0, 0.0), follow=1.0)
    pts = np.array([(M @ np.r_[pivot, 1.0])[:2] for M in steps])
    r = np.linalg.norm(pts, axis=1)
    assert np.allclose(pts[-1], pivot[:2] + shift[:2]) and r.min() >= min(np.hypot(0.45, 0.3), np.hypot(0.2, -0.45)) - 1e-9
    assert np.max(np.linalg.norm(np.diff(np.vstack([pivot[:2], pts]), axis=0), axis=1)) <= c.step_length + 1e-9
    yaws = [np.arctan2(M[1, 0], M[0, 0]) for M in steps]
    assert np.max(np.abs(np.diff([0.0, *yaws]))) <= c.step_angle + 1e-9  # the hand turns with the arc


def _slide_object(scene, mesh, mass, xy, m, seed=0):
    T0 = make_transform([xy[0], xy[1], 0.72 - mesh.bounds[0][2]])
    w, pw = _worlds(scene)
    with w, pw:
        b = w.add_object(mesh, mass, T0)
        joints = ss.press_configuration(w, b, T0, mesh)
        assert joints is not None
        return S.slide(w, pw, m, mesh, mass, matrix_to_pose(T0), joints, seed=seed), T0


def test_thin_flat_object_reaches_the_edge_band_without_sinking_or_tipping(scene):
    card = trimesh.creation.cylinder(radius=0.06, height=0.0012, sections=48)  # a CD-like 1.2 mm disc
    m = Manipulation("edge", "flat", "slide", ManipulationConstraints(),
                     FinalRegion(((0.18, -0.75), (0.34, -0.75), (0.34, 0.55), (0.18, 0.55)), "robot", (0.3, 0.45)),
                     ("edge_pinch",), "test")
    sec, T0 = _slide_object(scene, card, 0.016, (0.5, -0.45), m)
    assert sec["success"], sec["reason"]
    from pregrasp_cli.model import Pose

    final = pose_to_matrix(Pose.from_dict(sec["object_pose_final"]))
    check = sr.pose_checks({**sec["final_region_info"], "polygon": sec["final_region"]}, final, card)
    assert check["in_region"] and 0.3 <= check["overhang"] <= 0.45 and check["upright"]
    assert abs(final[2, 3] - T0[2, 3]) < 0.002  # not pressed into the table
    assert all(wp["object_pose"]["position"][2] > T0[2, 3] - 0.002 for wp in sec["waypoints"])


def test_a_final_region_off_the_table_is_reported_not_raised(scene):
    card = trimesh.creation.cylinder(radius=0.06, height=0.0012, sections=48)
    m = Manipulation("off_table", "flat", "slide", ManipulationConstraints(),
                     FinalRegion(((-0.3, -0.7), (-0.1, -0.7), (-0.1, -0.4), (-0.3, -0.4)), "robot", (0.3, 0.45)),
                     ("edge_pinch",), "test")
    sec, _ = _slide_object(scene, card, 0.016, (0.6, -0.45), m)
    assert not sec["success"] and "empty" in sec["reason"] and not sec["in_final_region"]


def test_cylinder_is_dragged_upright_into_region(scene):
    can = trimesh.creation.cylinder(radius=0.05, height=0.08, sections=32)  # squat: a top drag cannot tip it
    sec, _ = _slide_object(scene, can, 0.4, (0.62, -0.5), manip([(0.3, -0.45), (0.5, -0.45), (0.5, 0.1), (0.3, 0.1)]))
    assert sec["success"], sec["reason"]
    assert sec["contact_fraction"] >= 0.95 and sec["max_joint_step"] <= 0.1
    assert all(np.isfinite(wp["t"]) for wp in sec["waypoints"])


@pytest.mark.slow
def test_real_adapt_output_slides(scene, tmp_env):
    from pregrasp_cli.classifier import load_classifier
    from pregrasp_cli.phases.adapt import adapt_plan
    from pregrasp_cli.phases.classify import classify_plan
    from pregrasp_cli.phases.context import make_trial, open_world
    from pregrasp_cli.store import TemplateStore

    obj = assets.load_object(constants.BUNDLED_OBJECTS / "stapler.obj")
    with TemplateStore.open(None) as store:
        trial = make_trial(obj, scene, scene_path=constants.DEFAULT_SCENE, seed=0)
        plan = classify_plan(trial, load_classifier(store, 0))
        with open_world(trial) as w, open_world(trial) as pw:
            adapted = adapt_plan(plan, "stapler", store, world=w, pose_index=2)
            out = S.slide_plan(adapted, w, pw, store)
    s = out["slide"]
    assert out["result"]["success"], out["result"]["reason"]
    assert s["in_final_region"] and s["contact_fraction"] >= 0.95 and s["max_joint_step"] <= 0.1
    assert s["final_region_info"]["frame_id"] == "world" and len(s["final_region"]) >= 3
    assert out["object"]["pose_current"] == s["object_pose_final"]
    tried = s["candidates_tried"]  # every candidate pushed, in order, the chosen (successful) one last
    assert tried[-1] == [s["candidate"], s["manipulation"]] and len({k for k, _ in tried}) == len(tried)


def test_tip_ratio_tall_versus_flat_and_lying_cylinder():
    # a 28 cm jug 13 cm across pressed on top tips (mu_t h = 0.084 > r = 0.065); a 9 cm tin 20 cm across does not
    jug = trimesh.creation.box([0.13, 0.13, 0.28])
    v = jug.vertices + [0.5, 0.0, 0.86]
    c = [0.5, 0.0]
    assert sr.support_reach(v, c, [1.0, 0.0]) == pytest.approx(0.065)
    assert sr.tip_ratio(v, c, [1.0, 0.0], 0.28, 0.3) > R.TIP_RATIO
    tin = trimesh.creation.box([0.2, 0.2, 0.09]).vertices + [0.5, 0.0, 0.765]
    assert sr.tip_ratio(tin, c, [0.0, 1.0], 0.09, 0.3) < R.TIP_RATIO
    # a lying cylinder stands on a thin strip: rolled across its axis it tips, along it it does not
    bat = trimesh.creation.cylinder(radius=0.03, height=0.7, sections=32)
    bat.apply_transform(make_transform([0.5, 0.0, 0.75], [0.0, 0.7071068, 0.0, 0.7071068]))
    vb = np.asarray(bat.vertices)
    assert sr.tip_ratio(vb, c, [0.0, 1.0], 0.06, 0.3) > R.TIP_RATIO
    assert sr.tip_ratio(vb, c, [1.0, 0.0], 0.06, 0.3) < R.TIP_RATIO


def test_nearest_point_of_region():
    sq = [[0, 0], [1, 0], [1, 1], [0, 1]]
    assert np.allclose(sr.nearest_point(sq, [2.0, 0.5]), [1.0, 0.5])
    assert np.allclose(sr.nearest_point(sq, [0.3, 0.4]), [0.3, 0.4])
    assert np.allclose(sr.nearest_point(sq, [-1.0, -2.0]), [0.0, 0.0])


def test_rank_candidates_puts_tipping_top_press_after_and_drops_no_contact_or_deep_starts(scene):
    tall = trimesh.creation.box([0.08, 0.08, 0.3])  # mu_t h = 0.09 > r = 0.04: a press on its top tips it
    T0 = make_transform([0.6, -0.3, 0.72 + 0.15])
    m = manip([(0.3, -0.45), (0.5, -0.45), (0.5, 0.1), (0.3, 0.1)])
    w, _ = _worlds(scene)
    with w:
        b = w.add_object(tall, 0.5, T0)
        top = ss.press_configuration(w, b, T0, tall)
        assert top is not None
        w.reset_simulation()
        from pregrasp_cli.phases.poses import arm_ready

        away = arm_ready(w)  # the ready pose touches nothing
        order = R.rank_candidates(w, [m, m], tall, 0.5, matrix_to_pose(T0), [away, top])
        assert order == [1]  # the contact-free one is left out
        assert R.candidate_ranks(w, [m], tall, 0.5, matrix_to_pose(T0), [top]) == [2]  # it would tip
        squat = trimesh.creation.box([0.08, 0.08, 0.05])
        T1 = make_transform([0.6, -0.3, 0.745])
        w.reset_simulation()
        b = w.add_object(squat, 0.5, T1)
        press = ss.press_configuration(w, b, T1, squat)
        assert press is not None
        assert R.candidate_ranks(w, [m, m], squat, 0.5, matrix_to_pose(T1), [away, press]) == [3, 0]
        # enough=1: ranking stops at the first rank 0; later configurations are not looked at
        assert R.candidate_ranks(w, [m] * 3, squat, 0.5, matrix_to_pose(T1), [away, press, away], enough=1) == [3, 0]
        assert R.rank_candidates(w, [m] * 3, squat, 0.5, matrix_to_pose(T1), [press, away, press], first=1) == [0]
        # the arm trajectory home -> slide refuses a goal that penetrates the object deeper than
        # constants.CONTACT_END_TOLERANCE: such a start ranks with the contact-free ones
        deep = make_transform([0.6, -0.3, 0.745 + 0.02])  # the box 20 mm up into the pressing hand
        shallow = make_transform([0.6, -0.3, 0.745 + 0.004])
        assert R.candidate_ranks(w, [m], squat, 0.5, matrix_to_pose(deep), [press]) == [3]
        assert R.candidate_ranks(w, [m], squat, 0.5, matrix_to_pose(shallow), [press]) == [0]


def test_targets_keep_clear_of_the_ends_of_f_along_the_edge():
    band = [[0.25, -0.62], [0.3, -0.62], [0.3, -0.13], [0.25, -0.13]]
    assert sr.along_edge(band, [0.28, -0.131])[1] == pytest.approx(-0.13 - sr.EDGE_END_MARGIN)
    # flat F's end at y = -0.13 is where the arm reaches back over its base: edge grasps of the ruler there
    # were mostly "start pose unreachable" (measured at y = -0.15); targets stop short of y = -0.17
    assert sr.along_edge(band, [0.28, -0.131])[1] <= -0.17
    assert sr.along_edge(band, [0.28, -0.7])[1] == pytest.approx(-0.62 + sr.EDGE_END_MARGIN)
    assert sr.along_edge(band, [0.28, -0.4]).tolist() == [0.28, -0.4]  # inland: unchanged
    short = [[0.25, -0.2], [0.3, -0.2], [0.3, -0.18], [0.25, -0.18]]
    assert sr.along_edge(short, [0.28, -0.18])[1] == pytest.approx(-0.185)  # a quarter of a short F


def _ruler_region(scene, T):
    ruler = trimesh.creation.box([0.3, 0.03, 0.003])
    region = manip([(0.18, -0.6), (0.34, -0.6), (0.34, 0.2), (0.18, 0.2)], (0.3, 0.48))
    return ruler, sr.final_region(region, scene, transform_points(T, ruler.vertices))


def test_overhang_aim_measures_the_overhang_on_the_object_as_it_lies(scene):
    turn = make_transform([0.3, -0.3, 0.7215], [0, 0, np.sin(0.3), np.cos(0.3)])  # 34 deg off across
    ruler, reg = _ruler_region(scene, turn)
    for aim in (0.0, 0.5, 0.75, 1.0):
        c = turn[:3, 3]
        x = sr.overhang_aim(reg, transform_points(turn, ruler.vertices), c, aim)
        at = turn.copy()
        at[0, 3] = x
        over = sr.pose_checks(reg, at, ruler)["overhang"]
        assert over == pytest.approx(0.48 - aim * 0.18, abs=1e-9)
    assert sr.overhang_aim({"edge_x": None, "overhang": None}, ruler.vertices, np.zeros(3), 0.5) is None


def test_a_correction_follows_the_objects_own_overhang_not_only_the_polygon(scene, monkeypatch):
    """A ruler whose centroid ends well inside the band's polygon, but turned so that its own overhang
    misses the band, is corrected (towards more overhang); one in F by the margin is not."""
    across = make_transform([0.0, -0.3, 0.7215])
    ruler, reg = _ruler_region(scene, across)
    poly = np.array(reg["polygon"])
    x_mid = 0.5 * (poly[:, 0].min() + poly[:, 0].max())
    planned = []

    def plan_path(world, body, T, arm, links, steps, constraints, **kw):
        planned.append(steps[-1][:3, 3].copy())
        return sp.ArmPath(False, "stub")

    class Stub:
        def set_joints(self, *a, **k):
            pass

    monkeypatch.setattr(sp, "plan_path", plan_path)
    path = sp.ArmPath(True, "", palm=[np.eye(4)], arm=[None], objects=[np.eye(4)])
    extend = S._corrector(Stub(), 0, ruler, path, [], {}, reg, np.array([x_mid, -0.3]), ManipulationConstraints(), 0)
    inside = make_transform([x_mid, -0.3, 0.7215])
    assert sr.pose_checks(reg, inside, ruler)["inland"] >= S.CORRECT_MARGIN
    assert extend(inside, 1.0) is None and not planned
    turned = inside @ make_transform([0, 0, 0], [0, 0, np.sin(0.61), np.cos(0.61)])  # 70 deg: 25% out
    check = sr.pose_checks(reg, turned, ruler)
    assert check["d_region"] == 0.0 and check["off_band"] > 0.0
    assert extend(turned, 1.0) is None and len(planned) == 1  # a correction was planned (the stub refused it)
    assert planned[0][0] < -1e-3  # towards the edge (world -x): more of the turned ruler out


def test_a_side_push_correction_runs_near_its_press_and_stops_just_inside_f():
    square = [[0.4, -0.4], [0.6, -0.4], [0.6, 0.1], [0.4, 0.1]]
    c = np.array([0.5, 0.15, 0.1])
    # the first point 20 mm inside F on the way to a far target: y = 0.08, not the target's -0.3
    g = sr.near_goal(square, c, [0.5, -0.3])
    assert np.allclose(g, [0.5, 0.1 - sr.SIDE_CORRECT_DEPTH, 0.1], atol=0.012)
    assert sr.inside(square, g[:2]) and sr.edge_distance(square, g[:2]) >= sr.SIDE_CORRECT_DEPTH - 1e-9
    assert np.allclose(sr.near_goal(square, c, [0.5, 0.3]), [0.5, 0.3, 0.1])  # never inside: the goal itself
    # a press along -y; a correction 40 mm across it (+x) and 10 mm along: the lateral part x1.5 (60 mm),
    # the part along the press raised to 60 mm (45 deg)
    press = np.array([0.0, -1.0, 0.0])
    start = np.array([0.45, 0.0, 0.1])
    bent = sr.side_correction(np.array([0.04, -0.01, 0.0]), press, start, square)
    assert np.allclose(bent, [0.06, -0.06, 0.0])
    lateral = np.linalg.norm(bent - (bent @ press) * press)
    assert np.degrees(np.arctan2(lateral, bent @ press)) == pytest.approx(45.0)
    # a correction along the press is kept as it is
    assert np.allclose(sr.side_correction(np.array([0.0, -0.05, 0.0]), press, start, square), [0.0, -0.05, 0.0])
    # bent out of F (x 0.63 > 0.6): the original shift
    assert np.allclose(sr.side_correction(np.array([0.12, -0.01, 0.0]), press, start, square), [0.12, -0.01, 0.0])


def test_ranking_stops_once_enough_configurations_have_rank_0(monkeypatch):
    ranks = [1, 0, 3, 0, 2, 0, 0, 1]
    seen = []

    def fake(world, manips, mesh, mass, pose, joints, friction=None, enough=None):
        out = []
        for r in ranks:
            if enough is not None and out.count(0) >= enough:
                break
            out.append(r)
        seen.append(len(out))
        return out

    monkeypatch.setattr(R, "candidate_ranks", fake)
    full = R.rank_candidates(None, [], None, 0.0, None, [])
    assert full == [1, 3, 5, 6, 0, 7, 4]  # rank 0 in the given order, then 1, then 2; rank 3 left out
    assert R.rank_candidates(None, [], None, 0.0, None, [], first=3) == [1, 3, 5, 0, 4]
    assert seen == [8, 6]
    assert R.rank_candidates(None, [], None, 0.0, None, [], first=3)[:3] == full[:3]


def test_a_push_whose_start_the_arm_cannot_reach_is_refused():
    """start_collision mirrors the arm path's goal check: the object may be entered 10 mm, no more."""
    from pregrasp_cli.sim import World

    scene = assets.load_scene(constants.DEFAULT_SCENE)
    hand = hands.load_hand("five-finger")
    mesh = trimesh.creation.box([0.04, 0.04, 0.04])
    with World(scene, hand, robot_urdf=hands.robot_urdf(hand)) as w:
        body = w.add_object(mesh, 0.2, make_transform([0.6, -0.35, 0.745]))
        assert ss.start_collision(w, body) is None  # the arm at home, far from the box
        palm = w.hand.palm_link
        for depth, refused in ((0.0, False), (0.03, True)):  # the palm this deep in the box
            gap = min(w.closest_points(w.robot, body, 2.0, link_a=palm), key=lambda c: c.distance)
            T = pose_to_matrix(w.object_pose(body))
            T[:3, 3] += (gap.distance + depth) * np.asarray(gap.normal)  # the box moved onto the palm
            w.set_object_pose(body, matrix_to_pose(T))
            got = ss.start_collision(w, body)
            assert (got is not None) == refused, (depth, got)
        assert got.startswith("its start penetrates the object by") and float(got.split(" by ")[1].split()[0]) > 10.0


def test_a_push_whose_end_the_arm_cannot_leave_is_named():
    """end_collision: the same check at the push's last waypoint with the object where the push left
    it, and the World as it was afterwards (Table 2's water jug 15: the commanded hand 12.5 mm inside)."""
    from pregrasp_cli.sim import World

    scene = assets.load_scene(constants.DEFAULT_SCENE)
    hand = hands.load_hand("five-finger")
    mesh = trimesh.creation.box([0.04, 0.04, 0.04])
    with World(scene, hand, robot_urdf=hands.robot_urdf(hand)) as w:
        T0 = make_transform([0.6, -0.35, 0.745])
        body = w.add_object(mesh, 0.2, T0)
        joints = w.get_joints()
        w.set_joints({n: q + 0.3 for n, q in joints.as_map().items() if n in w.arm_joint_names})
        moved = w.get_joints()
        gap = min(w.closest_points(w.robot, body, 2.0, link_a=w.hand.palm_link), key=lambda c: c.distance)
        for depth, refused in ((0.0, False), (0.03, True)):
            T = T0.copy()
            T[:3, 3] += (gap.distance + depth) * np.asarray(gap.normal)  # where the push left the box
            w.set_joints(joints)  # the World elsewhere: the check sets the end and puts this back
            got = ss.end_collision(w, body, moved, T)
            assert (got is not None) == refused, (depth, got)
            assert np.allclose(w.get_joints().positions, joints.positions)
            assert np.allclose(pose_to_matrix(w.object_pose(body)), T0, atol=1e-6)
        assert got.startswith("its end penetrates the object by") and float(got.split(" by ")[1].split()[0]) > 10.0
