"""Phase 4 (grasp): G_F, sampling levels, bimanual handling, the lift test and the CLI contract."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pregrasp_cli import assets, constants
from pregrasp_cli.cli import main
from pregrasp_cli.errors import InputError
from pregrasp_cli.model import JointState
from pregrasp_cli.phases.context import make_trial, open_world
from pregrasp_cli.phases.grasp import direct_grasp, feasible_grasp_types, plan_types
from pregrasp_cli.phases.grasp_lift import LIFT_HEIGHT, lift_test
from pregrasp_cli.phases.grasp_directions import sample_specs
from pregrasp_cli.store import TemplateStore


@pytest.fixture
def store(tmp_env):
    with TemplateStore.open(tmp_env["PREGRASP_DB"], seed=True) as s:
        yield s


@pytest.fixture
def trial():
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    return make_trial(assets.load_object(constants.BUNDLED_OBJECTS / "stapler.obj"), scene)


def test_feasible_types_follow_final_region_and_preshape(store):
    names, how = feasible_grasp_types(store, "flat", None, (0.25, -0.2))
    assert set(names) == {"edge_pinch", "prismatic_2_finger_pinch", "lateral_pinch"}
    assert "flat_slide_to_edge" in how
    pre = store.preshapes("flat")[0]
    names_p, _ = feasible_grasp_types(store, "flat", pre.name, (0.25, -0.2))
    assert set(names_p) <= set(pre.grasp_types) and set(names_p) <= set(names)
    far, how_far = feasible_grasp_types(store, "heavy_box", None, (0.9, 0.9))
    assert "no final region" in how_far and "medium_wrap" in far


def test_feasible_types_include_the_region_the_slide_reached(store):
    """A jug slid into cylinder_slide_to_reach's F (clipped and fitted) with its centroid at x = 0.39 m,
    just outside the raw template polygon (x from 0.40 m) and inside cylinder_slide_to_edge's: G_F was
    empty for the side-push preshape, whose wrap types only the reach region lists (its medium wrap
    cylinder_slide_to_edge lists too)."""
    lost, _ = feasible_grasp_types(store, "cylinder", "pot_side_palm_push", (0.39, -0.35))
    assert lost == ["medium_wrap"]
    names, how = feasible_grasp_types(store, "cylinder", "pot_side_palm_push", (0.39, -0.35),
                                      reached="cylinder_slide_to_reach")
    assert names == ["large_diameter_wrap", "power_sphere", "medium_wrap"]
    assert "cylinder_slide_to_reach" in how


def test_sample_levels_refine_nearest_first():
    assert sample_specs(0, 4) == [(0, 0.0, 0.0, 0.0), (1, 0.0, 0.0, 0.0)]
    a = sample_specs(1, 4)
    assert len(a) == 4 * 3 * 3 and a[:4] == [(k, 0.0, 0.0, 0.0) for k in range(4)]
    assert len(sample_specs(2, 4)) == 4 * 5 * 3 * 5 > len(a)


def test_grasp_frame_puts_the_object_between_thumb_and_fingers(store, trial):
    from pregrasp_cli.phases.grasp_frame import grasp_frame

    world = open_world(trial)
    try:
        fr = grasp_frame(world, store.grasp_types(["prismatic_2_finger_pinch"])[0])
    finally:
        world.close()
    assert fr.active == ("th", "ff")  # the folded fingers take no part
    assert abs(fr.closing @ fr.approach) < 1e-9 and fr.closing[2] > 0.5  # thumb -> fingertips, along +z
    assert fr.centre[1] < -0.03 and 0.05 < fr.aperture < 0.2  # in front of the palm (-y)


def test_bimanual_types_are_reported_infeasible(store, trial):
    world = open_world(trial)
    try:
        pose = assets.object_pose_on_table(trial.obj, trial.scene, 0.4, -0.2, 0.0)
        grasps = store.grasp_types(["bimanual_side_squeeze", "bimanual_underside_lift"])
        section = plan_types(world, trial, pose, grasps)
    finally:
        world.close()
    assert section["success"] is False and section["force_closure"] is False
    assert all("one arm" in t["reason"] and t["samples"] == 0 for t in section["tried"])


def test_lift_fails_when_the_hand_holds_nothing(store, trial):
    world = open_world(trial)
    try:
        from pregrasp_cli.phases.poses import arm_ready

        pose = assets.object_pose_on_table(trial.obj, trial.scene, 0.45, -0.3, 0.0)
        grasp = store.grasp_types(["tripod"])[0]
        world.set_joints(grasp.joints_open)
        world.set_joints(arm_ready(world))
        joints = world.get_joints()
        result = lift_test(world, trial.obj, pose, grasp, joints)
        twin = lift_test(world.scratch(), trial.obj, pose, grasp, joints)
        runs = world.stats["lift_runs"]
    finally:
        world.close()
    assert twin == result  # the planner's scratch World (own client, no visual meshes) runs the same lift
    assert runs == 2  # counted on the shared stats: the first (unshifted) run failed, no replica followed
    assert not result.passed and "moved" in result.reason
    assert result.hand_rise > 0.01 and result.hand_rise <= LIFT_HEIGHT + 0.005
    assert result.object_displacement > 0.01 and abs(result.object_rise) < 0.01


def test_a_hand_without_its_own_urdf_is_lifted_by_the_arm(monkeypatch):
    """The free-hand lift needs the hand's stand-alone URDF; without one the lift test falls back to the arm."""
    from types import SimpleNamespace

    from pregrasp_cli.errors import HandError
    from pregrasp_cli.phases import grasp_lift as GL

    world = SimpleNamespace(hand=SimpleNamespace(name="five-finger"))
    assert GL.default_carrier(world) == GL.LIFTED_BY == "free hand"
    world.hand.name = "a-hand-given-by-path"
    assert GL.default_carrier(world) == "arm"
    seen = []
    monkeypatch.setattr(GL, "lift_once", lambda *a, **k: seen.append("arm") or GL.LiftResult(
        False, 0.02, 0.0, 0.0, 0.1, 0.8, "slipped"))
    GL.lift_test(world, None, None, None, None)
    assert seen == ["arm"]
    with pytest.raises(HandError, match="stand-alone URDF"):
        GL.hand_urdf_path(world)  # what the free hand would have needed


def test_a_lift_whose_kinematics_another_world_works_out_is_the_same_lift(store, trial):
    """The grasp phase lets its own World (robot loaded) work out the free hand's lifted path, so that the
    scratch World need not load the robot per lift: the same result as a lift on a World reset for it,
    and the kinematic World's joints are put back."""
    from pregrasp_cli.phases.poses import arm_ready

    world = open_world(trial)
    try:
        pose = assets.object_pose_on_table(trial.obj, trial.scene, 0.45, -0.3, 0.0)
        grasp = store.grasp_types(["medium_wrap"])[0]
        world.set_joints(arm_ready(world))
        world.set_joints(grasp.joints_open)
        joints = world.get_joints()
        world.set_joints(arm_ready(world))
        before = world.get_joints()
        alone = lift_test(world.scratch(), trial.obj, pose, grasp, joints)
        helped = lift_test(world.scratch(), trial.obj, pose, grasp, joints, kinematics=world)
        after = world.get_joints()
    finally:
        world.close()
    assert helped == alone and helped.lifted_by == "free hand"
    assert after == before


def test_a_lift_repeats_bit_for_bit_after_other_lifts_on_the_same_scratch_world(store, trial):
    """The grasp phase's lift cache (grasp._plan_level) rests on this: lift A, then B, then A again on
    the one scratch World of a grasp phase gives A's result exactly (each lift resets the simulation)."""
    world = open_world(trial)
    try:
        from pregrasp_cli.phases.poses import arm_ready

        pose = assets.object_pose_on_table(trial.obj, trial.scene, 0.45, -0.3, 0.0)
        a, b = store.grasp_types(["tripod", "medium_wrap"])
        world.set_joints(arm_ready(world))
        runs = []
        for grasp in (a, b, a):
            world.set_joints(grasp.joints_open)
            runs.append(lift_test(world.scratch(), trial.obj, pose, grasp, world.get_joints()))
    finally:
        world.close()
    assert runs[0] == runs[2]
    assert runs[0] != runs[1]  # B is another lift: the test would see a state carried over from it


def test_cli_direct_needs_pose(tmp_env, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["grasp", "--direct", str(constants.BUNDLED_OBJECTS / "cd.obj")])
    assert exc.value.code == 2


def test_cli_refuses_a_plan_without_slide(tmp_env, tmp_path, capsys):
    bad = tmp_path / "p.json"
    bad.write_text(json.dumps({"schema": "pregrasp.plan", "schema_version": 1, "phase": "classify", "seed": 0,
                               "object": {}, "environment": {}, "robot": {}}))
    with pytest.raises(SystemExit) as exc:
        main(["grasp", str(bad)])
    assert exc.value.code == 1
    err = capsys.readouterr().err
    assert "Error:" in err and "phase" in err


@pytest.mark.slow
def test_direct_baseline_on_a_cd_mid_table(store, tmp_env):
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    t = make_trial(assets.load_object(constants.BUNDLED_OBJECTS / "cd.obj"), scene)
    world = open_world(t)
    try:
        pose = assets.object_pose_on_table(t.obj, scene, 0.5, -0.2, 0.0)
        section = direct_grasp(world, store, t, pose, seed=1, time_cap=2.0, max_level=1)
    finally:
        world.close()
    assert len(section["tried"]) == 12
    assert section["success"] is False  # thin flat objects mid-table defeat the context-free planner


def test_cli_strategy_three_digit(tmp_env, tmp_path):
    out = tmp_path / "s.json"
    with pytest.raises(SystemExit) as exc:
        main(["grasp", str(constants.BUNDLED_OBJECTS / "stapler.obj"), "--hand", "three-digit",
              "--strategy", "precision-proximal", "--pose", "0.4,-0.2,0", "-o", str(out)])
    assert exc.value.code in (0, None)
    g = json.loads(out.read_text())["grasp"]
    assert g["mode"] == "strategy" and g["strategy"] == "precision-proximal" and "expansion" in g
    assert g["success"] is True and g["force_closure"] is True and len(g["contacts"]) >= 2
    assert g["epsilon"]["l1"] > 0


def test_cli_strategy_on_a_mesh_needs_pose(tmp_env):
    with pytest.raises(SystemExit) as exc:
        main(["grasp", str(constants.BUNDLED_OBJECTS / "stapler.obj"), "--strategy", "precision-proximal"])
    assert exc.value.code == 2


@pytest.mark.slow
def test_stapler_in_its_final_region_is_grasped_and_lifted(store, trial):
    world = open_world(trial)
    try:
        pose = assets.object_pose_on_table(trial.obj, trial.scene, 0.4, -0.2, 0.0)
        from pregrasp_cli.phases.grasp import grasp_phase

        section = grasp_phase(world, store, trial, pose, category="light_box", max_level=1)
        from pregrasp_cli.model import JointState

        world.set_joints(JointState.from_dict(section["joints"]))
        others = [b for b in world.bodies() if b != world.robot]
        self_hits = world.robot_collisions(exclude=others)  # the arm planner refuses a goal in self-collision
        grasp = store.grasp_types([section["grasp_type"]])[0]
        again = lift_test(world, trial.obj, pose, grasp, JointState.from_dict(section["joints"]),
                          finger_torque=section["lift_test"]["finger_torque"])
    finally:
        world.close()
    # every lift runs on a fresh simulation: the planner's lift is the one a replay gets (at its grip)
    assert again.to_dict() == section["lift_test"]
    assert section["success"] is True and section["force_closure"] is True
    assert section["lift_test"]["passed"] and section["lift_test"]["object_displacement"] <= 0.01
    assert section["epsilon"]["l1"] > 0 and len(section["contacts"]) >= 2
    assert self_hits == []


def _slide_plan(in_region: bool, success: bool) -> dict:
    pose = {"position": [0.4, -0.2, 0.75], "quat_xyzw": [0.0, 0.0, 0.0, 1.0], "frame_id": "world"}
    return {"schema": "pregrasp.plan", "phase": "slide", "seed": 0, "adapt": {"category": "light_box"},
            "slide": {"object_pose_final": pose, "in_final_region": in_region},
            "result": {"success": success, "reason": "slide ended outside F" if not success else "ok"}}


@pytest.mark.parametrize("in_region,success", [(False, False), (False, True), (True, False)])
def test_grasp_plan_refuses_after_a_failed_slide(store, trial, in_region, success):
    from pregrasp_cli.phases.grasp import grasp_plan

    world = open_world(trial)
    try:
        out = grasp_plan(_slide_plan(in_region, success), "p.json", world, store, trial)
    finally:
        world.close()
    assert out["phase"] == "grasp" and out["result"] == {"success": False, "reason": "slide did not reach F"}
    assert out["grasp"]["tried"] == [] and out["grasp"]["grasp_type"] is None  # nothing was sampled
    from pregrasp_cli import results

    failed = results.parse_section(out, "grasp")  # a failed grasp still has every field of the contract
    assert failed.hand_pose is None and failed.contacts == () and failed.force_closure is False


def test_finger_on_finger_is_a_self_hit(store, trial):
    from pregrasp_cli.phases.grasp import _setup
    from pregrasp_cli.phases.grasp_sampling import GraspSampler
    from pregrasp_cli.phases.poses import arm_ready

    world = open_world(trial)
    try:
        pose = assets.object_pose_on_table(trial.obj, trial.scene, 0.45, -0.3, 0.0)
        body = _setup(world, trial, pose)
        s = GraspSampler(world, body, pose, trial.obj.mesh.vertices, trial.obj.mesh.center_mass, 1.0,
                         arm_ready(world))
        world.set_joints(store.grasp_types(["large_diameter_wrap"])[0].joints_open)
        clear = s._self_hit("ff") or s._self_hit("mf")
        world.set_joints({"rh_FFJ4": 0.349, "rh_MFJ4": -0.349})  # index and middle abducted into each other
        crossed = s._self_hit("ff") and s._self_hit("mf")
        others = [b for b in world.bodies() if b != world.robot]
        names = {n for hit in world.robot_collisions(exclude=others) for n in hit[:2]}
    finally:
        world.close()
    assert not clear and crossed
    assert names & set(s.finger_links["ff"]) and names & set(s.finger_links["mf"])


def test_no_five_finger_template_opens_with_fingers_inside_each_other(store, trial):
    """Every sample starts from ``joints_open``; a finger inside another there fails every sample
    (the spheres' index abducted into the middle finger, the pinches' cupped little finger in the
    curled ring finger did, so those types never produced a grasp)."""
    world = open_world(trial)
    try:
        others = [b for b in world.bodies() if b != world.robot]
        hits, checked = {}, 0
        for g in store.grasp_types():
            if g.hand != "five-finger":
                continue
            checked += 1
            world.set_joints(g.joints_open)
            hand = [h for h in world.robot_collisions(exclude=others) if h[0].startswith("rh_") and h[1].startswith("rh_")]
            if hand:
                hits[g.name] = hand[0]
    finally:
        world.close()
    assert checked >= 10 and hits == {}


def _jug_sampler(x: float, y: float):
    """(world, GraspSampler) for the bundled water jug on the default table at (x, y); close the world."""
    from pregrasp_cli.phases.grasp import _setup
    from pregrasp_cli.phases.grasp_sampling import GraspSampler
    from pregrasp_cli.phases.poses import arm_ready

    scene = assets.load_scene(constants.DEFAULT_SCENE)
    t = make_trial(assets.load_object(constants.BUNDLED_OBJECTS / "water_jug.obj"), scene)
    world = open_world(t)
    pose = assets.object_pose_on_table(t.obj, scene, x, y, 0.0)
    body = _setup(world, t, pose)
    return world, GraspSampler(world, body, pose, t.obj.mesh.vertices, t.obj.mesh.center_mass, 1.0, arm_ready(world))


def test_a_diagonal_side_wrap_closes_horizontally_across_its_approach(store):
    world, s = _jug_sampler(0.45, -0.1)
    try:
        grasp = store.grasp_types(["large_diameter_wrap"])[0]
        d, closings = s.approach_world(grasp), s.closings(grasp)
    finally:
        world.close()
    assert abs(d[2]) < 0.1  # a side approach (between two box axes of the jug)
    flat = [c for c in closings if abs(c[2]) < 1e-9]
    assert len(flat) == 2 and all(abs(c @ d) < 1e-9 for c in flat)
    assert abs(closings[0][2]) < 1e-9  # across the 130 mm body (fits the open hand) before the 280 mm height


def test_a_top_approach_starts_above_a_tall_object(store):
    """From above, the grasp centre goes GRASP_DEPTH under the top, not to the box centre: on the
    0.28 m jug the start pose, STANDOFF back from there, was inside the jug."""
    from pregrasp_cli.phases.grasp_directions import GRASP_DEPTH

    world, s = _jug_sampler(0.55, -0.1)
    try:
        grasp = store.grasp_types(["power_sphere"])[0]
        d, c = s.directions(grasp)[0]
        T = s.target_pose(grasp, c, 0.0, 0.0, 0.0, d)
        centre = T[:3, :3] @ s.frame(grasp).centre + T[:3, 3]
        sample = s.adapt(grasp, 0, 0, (0, 0.0, 0.0, 0.0))
    finally:
        world.close()
    top = float(s.vertices_world[:, 2].max())
    assert d[2] < -0.99  # from above
    assert centre[2] == pytest.approx(top - GRASP_DEPTH, abs=1e-6)
    assert sample.reason != "start pose in collision"
    assert sample.pregrasp is not None


def test_contacts_off_the_true_mesh_surface_make_a_sample_unstable():
    """A grasp resting on a convex hull that bridges a concavity is not a grasp of the object."""
    import numpy as np
    import trimesh

    from pregrasp_cli.geometry import make_transform
    from pregrasp_cli.model import Contact, JointState
    from pregrasp_cli.phases.grasp_sampling import GraspSample, GraspSampler
    from pregrasp_cli.quality import evaluate_grasp

    sampler = object.__new__(GraspSampler)  # only the surface check is exercised: no World needed
    sampler.mesh = trimesh.creation.box((0.1, 0.06, 0.04))
    sampler.T_world_object = make_transform((0.5, -0.2, 0.74))
    on = [Contact("a", (0.55, -0.2, 0.74), (1, 0, 0), 0.0), Contact("b", (0.45, -0.2, 0.74), (-1, 0, 0), 0.0)]
    off = [on[0], Contact("b", (0.445, -0.2, 0.74), (-1, 0, 0), 0.0)]
    assert sampler.surface_gap(on) < 1e-9
    assert abs(sampler.surface_gap(off) - 0.005) < 1e-9
    quality = evaluate_grasp([*on, Contact("c", (0.5, -0.17, 0.74), (0, 1, 0), 0.0),
                              Contact("d", (0.5, -0.23, 0.74), (0, -1, 0), 0.0)],
                             mu=1.0, center=np.array([0.5, -0.2, 0.74]), radius=0.06, model="soft")
    assert quality.force_closure
    sample = GraspSample("g", 0, 0, 0, 0.0, 0.0, 0.0, np.eye(4), JointState((), ()), quality=quality)
    assert sample.stable
    sample.surface_gap = 0.005  # 5 mm off an exact hull: not on the object
    assert not sample.stable
    sample.surface_tolerance = 0.005  # within vhacd's approximation of a decomposed object
    assert sample.stable
    sample.surface_gap = 0.0065  # the stapler's bridged jaw gap: still caught
    assert not sample.stable


def test_contact_model_sets_torsion_and_undo_restores_it(trial):
    from pregrasp_cli.errors import InputError
    from pregrasp_cli.phases.grasp_lift import grasp_contact_model, hand_links
    from pregrasp_cli.sim.contact import contact_model, set_contact_model

    world = open_world(trial)
    try:
        pose = assets.object_pose_on_table(trial.obj, trial.scene, 0.4, -0.2, 0.0)
        body = world.add_object(trial.obj.mesh, trial.obj.spec.mass, pose, visual=False)
        links = hand_links(world)
        tips = [world.link_id(f.tip_link) for f in world.hand.fingers]
        palm = world.link_id(world.hand.palm_link)
        assert set(tips) | {palm} <= set(links)
        assert not set(links) & {world.link_id(f"lbr_iiwa_link_{i}") for i in range(1, 8)}
        spin0 = contact_model(world, world.robot, tips[0])["spinning"]
        lateral0 = contact_model(world, world.robot, tips[0])["lateral"]
        undo = grasp_contact_model(world, body, anchor=True, tip_spinning=0.004)
        assert contact_model(world, world.robot, tips[0])["spinning"] == pytest.approx(0.004)
        assert contact_model(world, world.robot, palm)["spinning"] == pytest.approx(spin0)  # tips only
        assert contact_model(world, world.robot, tips[0])["lateral"] == pytest.approx(lateral0)  # mu unchanged
        undo()
        assert contact_model(world, world.robot, tips[0])["spinning"] == pytest.approx(spin0)
        assert set_contact_model(world, body, None, spinning=0.001) == [-1]
        assert contact_model(world, body)["spinning"] == pytest.approx(0.001)
        with pytest.raises(InputError, match="spinning"):
            set_contact_model(world, body, None, spinning=-1.0)
        with pytest.raises(InputError, match="links"):
            set_contact_model(world, body, ["no_such_link"])
    finally:
        world.close()


def test_smooth_lift_profile_starts_and_ends_at_rest():
    from pregrasp_cli.phases.grasp_lift import lift_profile

    a = np.linspace(0.0, 1.0, 101)
    for profile in ("linear", "smooth"):
        s = np.array([lift_profile(x, profile) for x in a])
        assert s[0] == 0.0 and s[-1] == pytest.approx(1.0) and np.all(np.diff(s) >= 0)
    smooth = np.array([lift_profile(x, "smooth") for x in a])
    assert smooth[1] < 1e-4 and 1 - smooth[-2] < 1e-4  # zero velocity at both ends
    assert lift_profile(0.01, "linear") == pytest.approx(0.01) and lift_profile(2.0, "smooth") == 1.0


def test_fingers_frame_points_the_fingers_along_the_approach(store, trial):
    from pregrasp_cli.phases.grasp_frame import _tips_in_palm, grasp_frame

    grasp = store.grasp_types(["edge_pinch"])[0]
    assert grasp.hand_approach == "fingers"
    world = open_world(trial)
    try:
        fr = grasp_frame(world, grasp)
        closed = _tips_in_palm(world, grasp.joints_closed)
        opened = _tips_in_palm(world, grasp.joints_open)
    finally:
        world.close()
    assert np.allclose(fr.approach, world.hand.finger_axis) and abs(fr.closing @ fr.approach) < 1e-9
    # closing runs from the thumb (below the object) to the finger pads (above it), across the palm normal
    assert abs(abs(fr.closing @ np.asarray(world.hand.approach_axis)) - 1.0) < 1e-9
    pads = np.mean([opened[k] for k in ("ff", "mf", "rf", "lf")], axis=0)
    assert (closed["th"] - fr.centre) @ fr.closing < 0 < (pads - fr.centre) @ fr.closing
    assert fr.reach > 0.05  # the open fingertips reach well beyond the thumb


def test_an_object_over_the_edge_is_approached_from_the_overhang(store, edge_sampler):
    world, s = edge_sampler(store, "cd", 0.0, -0.2, 0.0, 0.35)
    try:
        pinch = store.grasp_types(["edge_pinch"])[0]
        wrap = store.grasp_types(["medium_wrap"])[0]
        assert np.allclose(s.edge_normal, (-1.0, 0.0, 0.0))
        first = s.approaches(wrap)
        assert np.allclose(first[0], (1.0, 0.0, 0.0)) and {tuple(np.round(v[:2], 6)) for v in first[1:3]} == {
            (0.0, 1.0), (0.0, -1.0)}
        assert all(np.allclose(c, (0.0, 0.0, 1.0)) for _, c in s.directions(pinch))  # thumb below, fingers on top
    finally:
        world.close()
    world, s = edge_sampler(store, "cd", 0.6, -0.2, 0.0, None)
    try:
        assert s.edge_normal is None
        assert np.allclose(s.approaches(wrap)[0], s.approach_world(wrap))
    finally:
        world.close()


def test_edge_pinch_closes_the_thumb_under_the_overhang_and_the_fingers_on_top(store, edge_sampler):
    from pregrasp_cli import constants as C
    from pregrasp_cli.sim import silence_stdout

    world, s = edge_sampler(store, "cd", 0.0, -0.2, 0.0, 0.35)
    try:
        pinch = store.grasp_types(["edge_pinch"])[0]
        k = next(i for i, (d, _) in enumerate(s.directions(pinch)) if d[1] > 0.9)  # along the edge, from the right
        with silence_stdout():
            sample = s.adapt(pinch, 0, 0, (k, 0.0, 0.0, -0.1))
        others = [b for b in world.bodies() if b != world.robot]
        deepest = min((c.distance for n in s.hand_links for c in world.closest_points(world.robot, s.body, 0.01, link_a=n)),
                      default=0.0)
    finally:
        world.close()
    thumb = [c for c in sample.contacts if c.link.startswith("rh_th")]
    fingers = [c for c in sample.contacts if not c.link.startswith("rh_th")]
    assert thumb and min(c.normal[2] for c in thumb) < -0.5  # the thumb pushes up on the underside
    assert sum(c.normal[2] > 0.9 for c in fingers) >= 2  # fingertips press on the top
    assert deepest >= -C.MAX_PENETRATION - 1e-6 and others


def test_an_edge_pinch_with_the_fingers_outwards_keeps_the_thumb_beyond_the_edge(store, edge_sampler):
    """Fingers pointing out over a long overhang (a ruler across the edge): the thumb's joints lie
    ``heel`` behind the grasp centre, below the palm, so the centre moves out until they clear the edge
    face, on the ruler's chord there."""
    yaw = 0.6  # diagonal: the vertices' mean of the overhang, moved to a depth, is off the ruler
    world, s = edge_sampler(store, "ruler", 0.0, -0.2, yaw, 0.35)
    try:
        pinch = store.grasp_types(["edge_pinch"])[0]
        fr = s.frame(pinch)
        d, c = next((d, c) for d, c in s.directions(pinch) if d @ s.edge_normal > 0.9)  # fingers outwards
        T = s.target_pose(pinch, c, 0.0, 0.0, 0.0, d)
        centre = T[:3, :3] @ fr.centre + T[:3, 3]
        short, s2 = edge_sampler(store, "cd", 0.0, -0.2, 0.0, 0.35)  # 42 mm out: too short for it
        try:
            cd_outwards = [v for v in s2.approaches(pinch) if v @ s2.edge_normal > 0.9]
        finally:
            short.close()
    finally:
        world.close()
    r = world.hand.tip_radius
    out = centre[:2] @ s.edge_normal[:2] - s.edge_line
    assert 0.05 < fr.heel < 0.09
    assert out == pytest.approx(fr.heel + r)  # the thumb's joints clear the edge face by a tip radius
    R = s.canonical.T_world_canonical[:3, :3]
    axis = R[:, int(np.argmax(s.canonical.dims))]  # the ruler's long axis, through its box centre
    off = (centre - s.box_center)[:2]
    assert abs(off @ np.array([-axis[1], axis[0]])) < 0.005  # on the 30 mm ruler, near its axis
    assert cd_outwards == []


@pytest.mark.parametrize("lifted_by", ["free hand", "arm"])
def test_a_lift_passes_only_when_every_shifted_lift_holds(monkeypatch, lifted_by):
    from pregrasp_cli.phases import grasp_lift as GL

    runs = []

    def result(shift, finger_torque):
        runs.append(shift)
        disp = {(0.0, 0.0, 0.0): 0.004, (1e-4, 0.0, 0.0): 0.007, (0.0, 1e-4, 0.0): 0.005}.get(tuple(shift), 0.003)
        return GL.LiftResult(disp <= limit, disp, 0.0, 0.1, 0.1, finger_torque, "held" if disp <= limit else "slipped")

    def arm(world, obj, pose, grasp, joints, *, finger_torque, seed, shift):
        return result(shift, finger_torque)

    def free(world, obj, pose, path, *, finger_torque, shift):
        assert path == "path"  # worked out once per test, before the first lift
        return result(shift, finger_torque)

    monkeypatch.setattr(GL, "lift_once", arm)
    monkeypatch.setattr(GL, "free_lift_once", free)
    monkeypatch.setattr(GL, "free_lift_path", lambda world, grasp, joints, *, seed, kinematics: "path")
    limit = 0.01
    r = GL.lift_test(None, None, None, None, None, lifted_by=lifted_by)
    assert r.passed and r.object_displacement == 0.007 and len(runs) == len(GL.PROBES) == 5
    runs.clear()
    limit = 0.006  # the second shifted lift slips: the test fails there and stops
    r = GL.lift_test(None, None, None, None, None, lifted_by=lifted_by)
    assert not r.passed and r.object_displacement == 0.007 and len(runs) == 2
    with pytest.raises(InputError, match="lifted_by"):
        GL.lift_test(None, None, None, None, None, lifted_by="crane")


def test_the_free_hand_of_the_lift_stands_where_the_robots_hand_is(store, trial):
    """free_lift_path works out the palm pose and hand joints on the robot; the FreeHand placed with
    them puts every hand link where the robot's is, and keeps the robot's self-collision exclusions."""
    from pregrasp_cli.phases import grasp_lift as GL
    from pregrasp_cli.phases.poses import arm_ready
    from pregrasp_cli.sim.free_hand import FreeHand
    from pregrasp_cli.sim.world import COLLISION_MARGIN

    world = open_world(trial)
    try:
        grasp = store.grasp_types(["tripod"])[0]
        world.set_joints(arm_ready(world))
        world.set_joints(grasp.joints_closed)
        joints = world.get_joints()
        w = world.scratch()
        path = GL.free_lift_path(w, grasp, joints)
        robot_links = {name: w.link_pose(name) for name in w.link_index if name.startswith("rh_")}
        robot = w.robot
        assert path.excluded == tuple(sorted((w.link_name(robot, a), w.link_name(robot, b))
                                             for a, b in w.disabled_pairs))  # none on the bundled robot
        assert abs(path.T_lift[2, 3] - path.T_palm0[2, 3] - GL.LIFT_HEIGHT) < 1e-12
        squeezing = [n for n in w.hand_joint_names if path.squeeze[n] != path.hand_joints[n]]
        assert squeezing  # the tripod closes its digits
        w.reset_simulation(robot=False)
        hand = FreeHand(w, path.T_palm0, path.hand_joints, max_force=GL.HAND_LIFT_FORCE,
                        self_collision=path.excluded, margin=COLLISION_MARGIN)
        free_links = {name: hand.link_pose(name) for name in robot_links if name in hand.links}
    finally:
        world.close()
    assert len(free_links) >= 25
    for name, T in free_links.items():
        assert np.allclose(T, robot_links[name], atol=1e-6), name


def test_a_lift_fails_when_the_object_turns_in_the_hand_even_if_its_centre_stays():
    from pregrasp_cli.phases import grasp_lift as GL

    assert GL.lift_verdict(0.007, np.radians(5.0), 0.1) == "held"
    assert "turned 17.0 deg" in GL.lift_verdict(0.007, np.radians(17.0), 0.1)
    assert "moved 0.012 m" in GL.lift_verdict(0.012, 0.0, 0.1)
    assert "did not lift" in GL.lift_verdict(0.0, 0.0, 0.05)


def test_a_good_sample_that_fails_its_lift_does_not_skip_the_rest_of_its_batch(monkeypatch):
    """A batch ends early at a good stable sample; the next batch starts right after it."""
    from types import SimpleNamespace

    from pregrasp_cli.phases import grasp as G

    seen = []

    class Sampler:
        def specs(self, grasp, level):
            return list(range(10))

        def adapt(self, grasp, level, index, spec):
            seen.append(index)
            good = index in (0, 7)
            quality = SimpleNamespace(force_closure=good, epsilon_l1=0.5 if good else 0.0)
            joints = JointState(("j",), (float(index),))
            return SimpleNamespace(stable=good, epsilon=0.5 if good else 0.0, reason="x", quality=quality, joints=joints)

    twin, lifted_on = object(), []
    world = SimpleNamespace(restore=lambda _id: None, snapshot=lambda: 0, scratch=lambda: twin)

    def lift(w, *a, **k):
        lifted_on.append(w)
        return SimpleNamespace(passed=False, reason="slipped", object_displacement=0.015)

    monkeypatch.setattr(G, "lift_test", lift)
    entry = {"seconds": 0.0, "samples": 0, "stable": 0, "lifts": 0}
    out = G._plan_level(world, Sampler(), [0, 1], SimpleNamespace(obj=None), None, SimpleNamespace(name="g"), 1,
                        entry, {}, seed=0, mu=0.5, finger_torques=(0.8,), time_cap=None, lifts={})
    assert out is None and seen == list(range(10)) and entry["lifts"] == 2
    assert lifted_on == [twin, twin]  # the lifts leave the planning World's state alone


def test_the_reach_test_never_rules_out_a_pose_the_arm_reaches(trial):
    """Forward kinematics of random arm configurations: every flange pose passes; poses beyond the
    stretched arm, at the shoulder, or with the wrist bent past joint 6's limit do not."""
    from pregrasp_cli.phases.grasp_reach import ArmReach

    with open_world(trial) as world:
        reach = ArmReach.of_world(world)
        assert reach is not None and abs(reach.upper - 0.42) < 1e-4 and abs(reach.fore - 0.40) < 1e-4
        assert abs(reach.wrist - 0.081) < 1e-4 and abs(reach.r_max - 0.82) < 1e-4
        arm = world.arm_joint_names
        limits = world.joint_limits(arm)
        rng = np.random.default_rng(3)
        for _ in range(300):
            world.set_joints(dict(zip(arm, rng.uniform(limits[:, 0], limits[:, 1]).tolist())))
            assert reach.reachable(world.link_pose(world.flange))
        world.set_joints(dict(zip(arm, [0.0] * 7)))  # straight up: the flange 0.82 + 0.081 m above S
        T = world.link_pose(world.flange)
        assert abs(T[2, 3] - reach.shoulder[2] - 0.901) < 1e-3 and reach.reachable(T)
        T_far = T.copy()
        T_far[2, 3] += 0.03  # beyond the stretched arm
        assert not reach.reachable(T_far)
        T_in = np.eye(4)
        T_in[:3, 3] = reach.shoulder + (0.0, 0.0, 0.081 + 0.2)  # wrist 0.2 m above S: the elbow cannot fold that far
        assert not reach.reachable(T_in)
        T_back = np.eye(4)  # the wrist 0.6 m out along +x, the flange pointing straight back at the shoulder
        T_back[:3, :3] = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], dtype=float)
        T_back[:3, 3] = reach.shoulder + (0.6, 0.0, 0.0) - 0.081 * T_back[:3, 2]
        assert np.allclose(T_back[:3, 2], (-1.0, 0.0, 0.0))
        assert not reach.reachable(T_back)  # the forearm would have to turn back by more than 120 deg


def _turn(axis, angle: float) -> np.ndarray:
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def test_the_reach_test_keeps_poses_within_the_ik_tolerances_of_a_stretched_arm():
    """Near the stretched arm the swivel circle's radius changes fast with the wrist distance: a pose
    5 mm and 3 deg (the IK's tolerances) off a reachable one with joint 2 at its limit was ruled out
    when joints 2 and 6 were tested at the exact distance only (review of ea76c37)."""
    from pregrasp_cli.phases.grasp_reach import REACH_SLACK, ArmReach

    a, b, d, lim = 0.42, 0.40, 0.081, np.radians(120.0)
    slack = constants.IK_POSITION_TOLERANCE + d * constants.IK_ORIENTATION_TOLERANCE + REACH_SLACK
    reach = ArmReach(np.zeros(3), np.array([0.0, 0.0, 1.0]), a, b, d,
                     float(np.sqrt(a * a + b * b + 2 * a * b * np.cos(lim))), a + b, float(lim), float(lim), slack)
    for dist in np.linspace(0.80, 0.8199, 40):
        x = (a * a - b * b + dist * dist) / (2 * dist)
        r = np.sqrt(a * a - x * x)
        phis = np.linspace(0.0, np.pi, 20001)  # the wrist direction whose highest elbow has q2 = 120 deg
        phi = phis[np.argmin(abs(x * np.cos(phis) + r * np.sin(phis) - a * np.cos(lim)))]
        n = np.array([np.sin(phi), 0.0, np.cos(phi)])
        z = np.array([0.0, 1.0, 0.0])  # the flange axis square to the forearm's line: q6 = 90 deg
        T = np.eye(4)
        T[:3, :3] = np.column_stack([n, np.cross(z, n), z])
        T[:3, 3] = dist * n + d * z
        assert reach.reachable(T)
        off = T.copy()  # within the IK tolerances of T: 5 mm out, the flange axis turned 3 deg
        off[:3, :3] = _turn(np.cross(z, -n), 0.999 * constants.IK_ORIENTATION_TOLERANCE) @ T[:3, :3]
        off[:3, 3] += 0.999 * constants.IK_POSITION_TOLERANCE * n
        assert reach.reachable(off), dist


def test_a_lift_stopped_early_says_whether_the_object_slid_or_turned():
    from pregrasp_cli.phases import grasp_lift as GL

    assert "moved 0.023 m" in GL.lift_verdict(0.023, np.radians(30.0), 0.02, aborted=True)
    assert "stopped early" in GL.lift_verdict(0.023, 0.0, 0.02, aborted=True)
    turned = GL.lift_verdict(0.004, np.radians(12.0), 0.02, aborted=True)
    assert "turned 12.0 deg" in turned and "stopped early" in turned


def test_link_distances_from_one_query_equal_a_query_per_link(trial):
    from pregrasp_cli.phases.grasp import _setup
    from pregrasp_cli.phases.grasp_sampling import GraspSampler
    from pregrasp_cli.phases.poses import arm_ready

    pose = assets.object_pose_on_table(trial.obj, trial.scene, 0.5, -0.2, 0.0)
    with open_world(trial) as w:
        body = _setup(w, trial, pose)
        s = GraspSampler(w, body, pose, trial.obj.mesh.vertices, trial.obj.mesh.center_mass, 0.5, arm_ready(w),
                         mesh=trial.obj.mesh)
        rng = np.random.default_rng(2)
        ready, hand = arm_ready(w).as_map(), w.hand_joint_names
        limits = w.joint_limits(hand)
        near = 0
        for _ in range(20):
            w.set_joints({n: ready[n] + rng.normal(0.0, 0.3) for n in w.arm_joint_names})
            w.set_joints(dict(zip(hand, rng.uniform(limits[:, 0], limits[:, 1]).tolist())))
            for limit, table in ((0.5, True), (0.05, True), (0.5, False)):
                per_link = {n: min((c.distance for b in ((body, w.table) if table else (body,))
                                    for c in w.closest_points(w.robot, b, limit, link_a=n)), default=limit)
                            for n in s.hand_links}
                assert s._link_distances(s.hand_links, limit, table) == per_link
                near += sum(d < limit for d in per_link.values())
        assert near > 0  # some links were within reach of the object or the table


def test_thumb_on_top_is_false_without_a_thumb_or_without_other_digits():
    from types import SimpleNamespace

    from pregrasp_cli.phases.grasp_lift import thumb_on_top

    class Tips:
        def __init__(self, tips):
            self.tips = tips

        def tip_positions(self):
            return self.tips

    f = lambda name, role: SimpleNamespace(name=name, role=role)  # noqa: E731
    up = Tips({"th": np.array([0.0, 0.0, 0.10]), "ff": np.array([0.0, 0.0, 0.0])})
    assert thumb_on_top(up, [f("th", "thumb"), f("ff", "finger")])
    assert not thumb_on_top(Tips({"th": np.zeros(3), "ff": np.array([0.0, 0.0, 0.1])}),
                            [f("th", "thumb"), f("ff", "finger")])
    assert not thumb_on_top(Tips({"a": np.zeros(3), "b": np.ones(3)}), [f("a", "finger"), f("b", "finger")])
    assert not thumb_on_top(Tips({"th": np.zeros(3)}), [f("th", "thumb")])


def test_an_approach_start_where_the_arm_collides_moves_along_the_approach(trial):
    """free_approach_start keeps a free start as it is, else takes the approach's first free arm
    configuration (the hand open), else None; the robot ends where it was told to go back to."""
    from pregrasp_cli.phases.grasp_reach import free_approach_start

    with open_world(trial) as world:
        arm = world.arm_joint_names
        limits = world.joint_limits(arm)
        back = world.get_joints()
        hand_open = JointState(tuple(world.hand_joint_names), tuple(world.get_joints(world.hand_joint_names).positions))
        rng = np.random.default_rng(5)
        free, hit = None, None
        while free is None or hit is None:
            world.set_joints(dict(zip(arm, rng.uniform(limits[:, 0], limits[:, 1]).tolist())))
            q = world.get_joints(arm)
            if world.robot_collisions():
                hit = hit or (world.get_joints(), q)
            else:
                free = free or (world.get_joints(), q)
        world.set_joints(back)
        assert free_approach_start(world, hand_open, free[0], [hit[1]], back) is free[0]
        limits = world.joint_limits(world.hand_joint_names)
        bent = dict(zip(world.hand_joint_names, (0.5 * (limits[:, 0] + limits[:, 1])).tolist()))
        world.set_joints(dict(hit[0].as_map(), **bent))  # the hand closed when the approach is searched
        got = free_approach_start(world, hand_open, world.get_joints(), [hit[1], free[1]], back)
        assert got is not None and np.allclose(got.positions, free[0].positions)  # the hand open again
        assert free_approach_start(world, hand_open, hit[0], [hit[1]], back) is None
        assert np.allclose(world.get_joints().positions, back.positions)
