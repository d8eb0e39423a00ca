"""``pregrasp verify``: real plans pass, corrupted plans are caught check by check, the CLI contract.

Plans are built from the real phases and World queries: a slide section from ``phases.slide.slide``
(press configuration on a box, dynamic push), a trajectory from ``phases.trajectory.plan_segment`` /
``plan_lift``, and a grasp whose fingers were closed by the grasp sampler's World calls with contacts
from closest points, rated by ``quality.evaluate_grasp`` and lift-tested by ``grasp_lift.lift_test``.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
import trimesh
import yaml

from pregrasp_cli import assets, constants
from pregrasp_cli.cli import main
from pregrasp_cli.geometry import make_transform, matrix_to_pose
from pregrasp_cli.model import FinalRegion, Manipulation, ManipulationConstraints, Scene
from pregrasp_cli.phases.context import envelope_sections, make_trial, open_world
from pregrasp_cli.planio import new_plan, write_plan
from pregrasp_cli.verify import verify_path, verify_plan

BOX = (0.12, 0.08, 0.05)


def status(report: dict) -> dict[str, str]:
    return {c["name"]: c["status"] for c in report["checks"]}


def check(report: dict, name: str) -> dict:
    return next(c for c in report["checks"] if c["name"] == name)


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    """A box mesh on disk, its trial, and a plan envelope for it at a pose on the table."""
    folder = tmp_path_factory.mktemp("verify")
    mesh_path = folder / "box.obj"
    trimesh.creation.box(BOX).export(mesh_path)
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    pose = matrix_to_pose(make_transform([0.6, -0.35, scene.table.height + BOX[2] / 2]))
    trial = make_trial(assets.load_object(mesh_path, mass=0.5), scene, scene_path=constants.DEFAULT_SCENE, pose=pose)
    return {"folder": folder, "trial": trial, "pose": pose}


def envelope(trial, phase: str) -> dict:
    s = envelope_sections(trial)
    plan = new_plan(phase, seed=0, inputs=s["inputs"], robot=s["robot"], environment=s["environment"], obj=s["object"])
    plan["scene"] = s["scene"]
    return plan


def real_slide_plan(trial, pose, category: str, warm_seeds=()) -> dict:
    """A slide plan from a real phases.slide.slide (verified arm path + dynamic push) into a fixed F
    (after slides with ``warm_seeds`` on the same Worlds, as slide_plan's later candidates run)."""
    from pregrasp_cli.phases import slide as S, slide_start as ss

    T0 = make_transform(pose.position)
    manip = Manipulation("m", category, "slide", ManipulationConstraints(),
                         FinalRegion(((0.3, -0.45), (0.55, -0.45), (0.55, 0.15), (0.3, 0.15)), "robot", None),
                         ("tripod",), "test")
    with open_world(trial) as w, open_world(trial) as pw:
        body = w.add_object(trial.obj.mesh, trial.obj.mass, T0)
        joints = ss.press_configuration(w, body, T0, trial.obj.mesh)
        assert joints is not None
        for seed in warm_seeds:
            S.slide(w, pw, manip, trial.obj.mesh, trial.obj.mass, pose, joints, seed=seed)
        section = S.slide(w, pw, manip, trial.obj.mesh, trial.obj.mass, pose, joints, seed=0)
    plan = envelope(trial, "slide")
    plan["result"] = {"success": section.pop("success"), "reason": section.pop("reason")}
    plan["slide"] = section
    return plan


@pytest.fixture(scope="module")
def slide_plan(env):
    """A real slide (phases.slide.slide: verified arm path + dynamic push) of the box into F."""
    plan = real_slide_plan(env["trial"], env["pose"], "light_box")
    assert plan["result"]["success"], plan["result"]["reason"]
    return plan


@pytest.fixture(scope="module")
def grasp_plan(env):
    """A grasp found by World calls (the hand lowered onto the box until fingers touch, contacts from
    closest points) + a trajectory home -> above the box -> grasp -> lift by the trajectory planner."""
    from pregrasp_cli.model import JointState
    from pregrasp_cli.phases import slide as S, slide_start as ss
    from pregrasp_cli.phases.grasp_lift import lift_test
    from pregrasp_cli.phases.trajectory import home_configuration, plan_lift, plan_segment
    from pregrasp_cli.quality import DEFAULT_MU, evaluate_grasp
    from pregrasp_cli.store import TemplateStore

    trial, pose = env["trial"], env["pose"]
    T0 = make_transform(pose.position)
    with TemplateStore.open(env["folder"] / "db.sqlite", seed=True) as store:
        grasp = store.get("grasp_type", "power_sphere")
    with open_world(trial) as w:
        body = w.add_object(trial.obj.mesh, trial.obj.mass, pose, visual=False)
        joints = ss.press_configuration(w, body, T0, trial.obj.mesh)
        assert joints is not None
        w.set_joints(joints, couple=False)
        contacts = []
        for link in w.link_contacts(ss.finger_links(w), body, tol=0.004):
            rows = w.closest_points(w.robot, body, 0.004, link_a=link)
            contacts.append(min(rows, key=lambda c: c.distance))
        assert len(contacts) >= 2
        center = trial.obj.mesh.center_mass + np.asarray(pose.position)
        q = evaluate_grasp(contacts, mu=DEFAULT_MU, center=center, vertices=trial.obj.mesh.vertices + pose.position)
        palm = w.link_pose(w.hand.palm_link)  # at the grasp joints: the grasp's hand_pose
        above_palm = palm.copy()
        above_palm[2, 3] += 0.12
        ik = w.arm_ik(w.hand.palm_link, above_palm, seed=w.get_joints(w.arm_joint_names), max_tries=10, rng=0)
        assert ik.success, ik.reason
        above = JointState.from_map(dict(joints.as_map(), **ik.joints.as_map()))
        home = home_configuration(w)
        w.set_joints(home)
        segs = [plan_segment(w, home, above, seed=0, name="home->pre-grasp", object_body=body, max_time=2.0),
                plan_segment(w, above, joints, seed=0, name="pre-grasp->grasp", object_body=body, max_time=2.0),
                plan_lift(w, joints, seed=0, object_body=body)]
        assert all(s.success for s in segs), [s.reason for s in segs]
        lift = lift_test(w, trial.obj, pose, grasp, joints)
    plan = envelope(trial, "grasp")
    plan["grasp"] = {"grasp_type": grasp.name, "object_pose": pose.to_dict(), "hand_pose": matrix_to_pose(palm).to_dict(),
                     "joints": joints.to_dict(), "contacts": [c.to_dict() for c in contacts],
                     "force_closure": q.force_closure, "friction": {"metric_mu": DEFAULT_MU},
                     "epsilon": {"l1": q.epsilon_l1, "linf": None}, "lift_test": lift.to_dict()}
    plan["trajectory"] = {"segments": [s.to_dict() for s in segs]}
    plan["result"] = {"success": lift.passed, "reason": lift.reason}
    return plan


def test_real_slide_plan_replays_and_lies_in_f(slide_plan):
    r = verify_plan(copy.deepcopy(slide_plan), "slide.json")
    st = status(r)
    assert st["envelope"] == "pass" and st["slide.replay"] == "pass" and st["slide.in_region"] == "pass", r
    rep = check(r, "slide.replay")["value"]
    assert rep["final_position_error"] < 1e-3 and rep["waypoints"] == len(slide_plan["slide"]["waypoints"]) >= 2
    assert st["trajectory.limits"] == st["grasp.lift"] == "skipped"  # no such sections: skipped, not pass


def plate_trial(folder, x: float = 0.6, y: float = -0.35):
    """A 2 mm plate (0.1 kg) lying on the table at (x, y): pressed from above, its push is sensitive."""
    dims = (0.12, 0.08, 0.002)
    trimesh.creation.box(dims).export(folder / "plate.obj")
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    pose = matrix_to_pose(make_transform([x, y, scene.table.height + dims[2] / 2]))
    return make_trial(assets.load_object(folder / "plate.obj", mass=0.1), scene, scene_path=constants.DEFAULT_SCENE,
                      pose=pose), pose


def test_the_pushes_replay_with_the_hand_the_plan_records(slide_plan, monkeypatch):
    """``slide.pushing_hand``: rigid (joints frozen at the preshape) or jointed, the latter for plans
    from before it was recorded; verify's replay pushes with that hand."""
    from pregrasp_cli.phases import slide_physics as sp

    assert slide_plan["slide"]["pushing_hand"] == "rigid" and sp.RIGID_HAND
    seen, real = [], sp.push

    def push(*args, rigid, **kw):
        seen.append(rigid)
        return real(*args, rigid=rigid, **kw)

    monkeypatch.setattr(sp, "push", push)
    assert check(verify_plan(copy.deepcopy(slide_plan), "slide.json"), "slide.replay")["status"] == "pass"
    old = copy.deepcopy(slide_plan)
    del old["slide"]["pushing_hand"]
    verify_plan(old, "slide.json")
    assert seen == [True, False]


def test_a_slide_after_other_pushes_replays_exactly(tmp_path):
    """The replay is the slide's push bit for bit, also when the slide's physics World pushed before
    (slide_plan runs every target and candidate on one World). The slide commands the palm poses as
    the plan records them: the quaternion round trip alone moved this plate 5 um / 0.002 deg (a CD
    3 mm / 3.3 deg); each push starts on a reset client (an emptied World kept its overlapping pairs'
    order: bundled ruler replays 8-100 mm off)."""
    trial, pose = plate_trial(tmp_path, 0.65, -0.2)
    plan = real_slide_plan(trial, pose, "flat", warm_seeds=(1,))
    assert len(plan["slide"]["waypoints"]) >= 2, plan["result"]
    rep = check(verify_plan(copy.deepcopy(plan), "warm.json"), "slide.replay")["value"]
    assert rep["final_position_error"] < 1e-9 and rep["path_position_error"] < 1e-9, rep
    assert rep["final_angle_error_deg"] < 1e-6 and rep["path_angle_error_deg"] < 1e-6, rep


def test_a_recorded_pose_closer_to_the_boundary_than_its_margin_is_caught(slide_plan, env):
    from pregrasp_cli.geometry import pose_to_matrix, transform_points
    from pregrasp_cli.model import Pose

    plan = copy.deepcopy(slide_plan)
    s = plan["slide"]
    assert s["in_region_margin"] > 0
    T = pose_to_matrix(Pose.from_dict(s["object_pose_final"]))
    x = transform_points(T, env["trial"].obj.mesh.centroid[None])[0, 0]
    poly = np.array(s["final_region"])
    s["final_region"] = np.column_stack([np.clip(poly[:, 0], x - 0.5 * s["in_region_margin"], None),
                                         poly[:, 1]]).tolist()  # F's near side now half the margin from it
    c = check(verify_plan(plan, "near.json"), "slide.in_region")
    assert c["status"] == "fail" and "in_region_margin" in c["detail"], c
    assert 0 < c["value"]["recorded_distance_to_boundary"] < s["in_region_margin"]


def test_teleported_object_pose_is_caught(slide_plan):
    bad = copy.deepcopy(slide_plan)
    bad["slide"]["object_pose_final"]["position"][0] += 0.05  # the recorded final pose teleported 5 cm
    c = check(verify_plan(bad, "bad.json"), "slide.replay")
    assert c["status"] == "fail" and c["value"]["final_position_error"] > 0.04
    mid = copy.deepcopy(slide_plan)
    k = len(mid["slide"]["waypoints"]) // 2
    mid["slide"]["waypoints"][k]["object_pose"]["position"][1] += 0.03  # one waypoint teleported 3 cm
    c = check(verify_plan(mid, "mid.json"), "slide.replay")
    assert c["status"] == "fail" and c["value"]["path_position_error"] > 0.02 and f"waypoint {k}" in c["detail"]


def test_slide_joints_that_do_not_put_the_palm_on_its_commanded_path_are_caught(slide_plan):
    """The replay follows the commanded palm poses; the arm joints recorded with them are what a robot
    runs, so they must put the palm there (within the replay's 1 cm / 5 deg)."""
    c = check(verify_plan(slide_plan, "plan.json"), "slide.replay")
    assert c["status"] == "pass"
    bad = copy.deepcopy(slide_plan)
    k = len(bad["slide"]["waypoints"]) // 2
    bad["slide"]["waypoints"][k]["joints"]["positions"][0] += 0.05  # the arm's base joint turned 3 deg
    c = check(verify_plan(bad, "bad.json"), "slide.replay")
    assert c["status"] == "fail" and f"waypoint {k}: the recorded joints put the palm" in c["detail"]


def test_slide_outside_f_is_caught(slide_plan):
    bad = copy.deepcopy(slide_plan)
    bad["slide"]["final_region"] = [[0.0, 0.5], [0.1, 0.5], [0.1, 0.6], [0.0, 0.6]]
    c = check(verify_plan(bad, "bad.json"), "slide.in_region")
    assert c["status"] == "fail" and c["value"]["distance_to_boundary"] < -0.5


def test_a_slide_that_reports_missing_f_is_not_failed_for_it(slide_plan):
    """A plan that says its slide missed F (a ball rolled away, a push found no path) passes: the
    in-region check is skipped with the slide's reason, the pushes it recorded still replay."""
    missed = copy.deepcopy(slide_plan)
    missed["slide"]["final_region"] = [[0.0, 0.5], [0.1, 0.5], [0.1, 0.6], [0.0, 0.6]]
    missed["slide"]["in_final_region"] = False
    missed["slide"]["reason"] = "no trial reached F"
    missed["result"] = {"success": False, "reason": "no trial reached F"}
    report = verify_plan(missed, "missed.json")
    assert status(report)["slide.in_region"] == "skipped" and status(report)["slide.replay"] == "pass"
    assert "no trial reached F" in check(report, "slide.in_region")["detail"] and report["passed"]
    # the same slide claimed in F by the slide plan's result is still caught
    claimed = copy.deepcopy(missed)
    claimed["slide"]["in_final_region"] = True
    claimed["result"] = {"success": True, "reason": "reached F"}
    assert status(verify_plan(claimed, "claimed.json"))["slide.in_region"] == "fail"
    flagged = copy.deepcopy(claimed)  # a plan that succeeded cannot opt out by flagging its slide
    flagged["slide"]["in_final_region"] = False
    assert status(verify_plan(flagged, "flagged.json"))["slide.in_region"] == "fail"
    # a plan of every phase claims F when it grasped after the slide, not when it stopped at it
    stopped = copy.deepcopy(claimed)
    stopped["phase"] = "plan"
    stopped["result"] = {"success": False, "reason": "no stable grasp found"}
    assert status(verify_plan(stopped, "stopped.json"))["slide.in_region"] == "skipped"
    stopped["grasp"] = {"success": False, "reason": "slide did not reach F"}
    assert status(verify_plan(stopped, "stopped.json"))["slide.in_region"] == "skipped"
    stopped["grasp"]["reason"] = "no force-closure grasp passed the lift test"
    assert status(verify_plan(stopped, "stopped.json"))["slide.in_region"] == "fail"


def test_a_plan_that_reports_success_needs_the_sections_it_rests_on(grasp_plan, slide_plan):
    """Success is a claim verify checks: a successful plan without its grasp (or with an emptied one),
    its trajectory or its slide fails, where a failed plan without them has those checks skipped."""
    whole = copy.deepcopy(grasp_plan)
    whole["phase"], whole["slide"] = "plan", copy.deepcopy(slide_plan["slide"])
    whole["plan"] = {"mode": "pregrasp"}
    whole["result"] = {"success": True, "reason": "grasp power_sphere (force closure, lift passed)"}
    for drop, names in (("grasp", ["grasp.contacts_on_surface"]), ("trajectory", ["trajectory.limits",
                        "trajectory.collision"]), ("slide", ["slide.replay", "slide.in_region"])):
        bad = copy.deepcopy(whole)
        bad.pop(drop)
        report = verify_plan(bad, "bad.json")
        assert [status(report)[n] for n in names] == ["fail"] * len(names), drop
        assert "reports success but has no" in check(report, names[0])["detail"] and not report["passed"]
        bad["result"] = {"success": False, "reason": "no stable grasp found"}
        assert {status(verify_plan(bad, "failed.json"))[n] for n in names} == {"skipped"}, drop
    emptied = copy.deepcopy(whole)
    emptied["grasp"].update(contacts=[], success=False)
    assert status(verify_plan(emptied, "emptied.json"))["grasp.contacts_on_surface"] == "fail"
    direct = copy.deepcopy(whole)
    direct.pop("slide")
    direct["plan"] = {"mode": "direct"}
    assert status(verify_plan(direct, "direct.json"))["slide.replay"] == "skipped"


def test_a_grasp_away_from_where_the_slide_left_the_object_is_caught(grasp_plan, slide_plan):
    """Nothing moves the object between the end of the slide and the grasp: a grasp recorded at
    another pose than slide.object_pose_final fails, even when it is consistent in itself."""
    joined = copy.deepcopy(grasp_plan)
    joined["slide"] = copy.deepcopy(slide_plan["slide"])
    joined["slide"]["object_pose_final"] = copy.deepcopy(grasp_plan["grasp"]["object_pose"])
    c = check(verify_plan(joined, "joined.json"), "grasp.contacts_on_surface")
    assert c["status"] == "pass" and c["value"]["from_slide_end"]["position"] == 0.0
    joined["slide"]["object_pose_final"]["position"][1] += 0.002
    c = check(verify_plan(joined, "moved.json"), "grasp.contacts_on_surface")
    assert c["status"] == "fail" and "2.00 mm" in c["detail"] and "slide left the object" in c["detail"]


def test_trajectory_segments_that_do_not_join_are_caught(grasp_plan):
    """The arm's path is one path: a segment that ends 0.01 rad away from where the next one (or the
    grasp) starts fails, though each segment is collision-free and inside the limits by itself."""
    assert status(verify_plan(grasp_plan, "plan.json"))["trajectory.continuity"] == "pass"
    bad = copy.deepcopy(grasp_plan)
    bad["trajectory"]["segments"][1]["waypoints"][-1]["positions"][0] += 0.01
    c = check(verify_plan(bad, "bad.json"), "trajectory.continuity")
    assert c["status"] == "fail" and c["value"]["max_gap"] == pytest.approx(0.01)
    assert "grasp.joints" in c["detail"] or "does not start where" in c["detail"]
    homed = copy.deepcopy(grasp_plan)
    first = homed["trajectory"]["segments"][0]["waypoints"][0]
    homed["trajectory"]["home"] = {"names": first["names"], "positions": [x + 0.02 for x in first["positions"]]}
    c = check(verify_plan(homed, "homed.json"), "trajectory.continuity")
    assert c["status"] == "fail" and "trajectory.home" in c["detail"]


def test_an_overhang_shorter_than_the_plans_min_overhang_is_caught(slide_plan, env):
    from pregrasp_cli.geometry import pose_to_matrix, transform_points
    from pregrasp_cli.model import Pose

    plan = copy.deepcopy(slide_plan)
    s = plan["slide"]
    mesh = env["trial"].obj.mesh
    T = pose_to_matrix(Pose.from_dict(s["object_pose_final"]))
    x = transform_points(T, mesh.vertices)[:, 0]
    edge = float(x.min() + 0.4 * np.ptp(x))  # an edge there: 40% of the object's x extent beyond it
    s["final_region_info"] = s["final_region_info"] | {"edge_x": edge, "overhang": [0.3, 0.48], "min_overhang": 0.0}
    assert check(verify_plan(copy.deepcopy(plan), "ok.json"), "slide.in_region")["status"] == "pass"
    s["final_region_info"]["min_overhang"] = float(np.ptp(x))  # more than the 40% that sticks out
    c = check(verify_plan(plan, "short.json"), "slide.in_region")
    assert c["status"] == "fail" and "sticks out" in c["detail"]


def test_real_grasp_and_trajectory_checks(grasp_plan, env):
    from pregrasp_cli.store import TemplateStore

    with TemplateStore.open(env["folder"] / "db.sqlite") as store:
        r = verify_plan(copy.deepcopy(grasp_plan), "grasp.json", store=store)
    st = status(r)
    for name in ("envelope", "sections", "trajectory.limits", "trajectory.collision", "grasp.contacts_on_surface",
                 "grasp.epsilon"):
        assert st[name] == "pass", check(r, name)
    assert check(r, "grasp.contacts_on_surface")["value"]["max_surface_distance"] < 1e-3
    assert check(r, "trajectory.collision")["value"]["configurations"] > sum(
        len(s["waypoints"]) for s in grasp_plan["trajectory"]["segments"])  # finer than the waypoints
    lift = check(r, "grasp.lift")
    assert lift["value"]["passed"] == grasp_plan["grasp"]["lift_test"]["passed"]  # the replay agrees
    assert lift["status"] == ("pass" if lift["value"]["passed"] else "fail")
    assert lift["value"]["object_displacement"] == pytest.approx(
        grasp_plan["grasp"]["lift_test"]["object_displacement"], abs=2e-3)
    assert st["slide.replay"] == "skipped"


def test_the_lift_replays_at_the_grip_strength_and_with_the_carrier_the_plan_records(grasp_plan, env, monkeypatch):
    """``lift_test.finger_torque`` and ``lift_test.lifted_by`` (the free hand, or the arm for plans from
    before it was recorded): verify's replay lifts at that grip and carries the hand that way."""
    from pregrasp_cli.phases import grasp_lift as GL
    from pregrasp_cli.store import TemplateStore

    assert grasp_plan["grasp"]["lift_test"]["lifted_by"] == GL.LIFTED_BY == "free hand"
    seen = []

    def lift(world, obj, pose, grasp, joints, *, finger_torque, seed, lifted_by):
        seen.append((finger_torque, lifted_by))
        return GL.LiftResult(True, 0.001, 0.0, 0.1, 0.1, finger_torque, "held")

    monkeypatch.setattr(GL, "lift_test", lift)
    plan = copy.deepcopy(grasp_plan)
    plan["grasp"]["lift_test"]["finger_torque"] = GL.GRIP_TORQUES[-1]  # a grasp that held at the softer grip
    old = copy.deepcopy(plan)
    del old["grasp"]["lift_test"]["lifted_by"]
    with TemplateStore.open(env["folder"] / "db.sqlite") as store:
        assert check(verify_plan(plan, "grasp.json", store=store), "grasp.lift")["status"] == "pass"
        verify_plan(old, "grasp.json", store=store)
    assert seen == [(GL.GRIP_TORQUES[-1], "free hand"), (GL.GRIP_TORQUES[-1], "arm")]
    assert GL.GRIP_TORQUES[-1] != GL.FINGER_TORQUE


def test_joint_outside_limit_is_caught(grasp_plan):
    bad = copy.deepcopy(grasp_plan)
    wp = bad["trajectory"]["segments"][0]["waypoints"][1]
    j = wp["names"].index("lbr_iiwa_joint_4")
    wp["positions"][j] = 2.2  # the iiwa's joint 4 stops at +-2.094 rad
    c = check(verify_plan(bad, "bad.json"), "trajectory.limits")
    assert c["status"] == "fail" and c["value"]["max_violation"] > 0.1 and "lbr_iiwa_joint_4" in c["detail"]


def test_waypoint_in_the_table_is_caught(grasp_plan):
    bad = copy.deepcopy(grasp_plan)
    seg = bad["trajectory"]["segments"][0]
    wp = seg["waypoints"][-1]
    wp["positions"][wp["names"].index("lbr_iiwa_joint_2")] += 0.6  # arm swung down through the table
    c = check(verify_plan(bad, "bad.json"), "trajectory.collision")
    assert c["status"] == "fail" and c["value"]["colliding"] > 0 and "home->pre-grasp" in c["detail"]


def test_a_hand_pose_off_the_palm_at_the_grasp_joints_is_caught(grasp_plan):
    """grasp.hand_pose is where a robot would send the palm: it must be the palm at grasp.joints."""
    c = check(verify_plan(grasp_plan, "plan.json"), "grasp.contacts_on_surface")
    assert c["status"] == "pass" and c["value"]["hand_pose_error"]["position"] < 1e-9
    bad = copy.deepcopy(grasp_plan)
    bad["grasp"]["hand_pose"]["position"][0] += 0.005
    c = check(verify_plan(bad, "bad.json"), "grasp.contacts_on_surface")
    assert c["status"] == "fail" and "grasp.hand_pose lies 5.00 mm" in c["detail"]


def test_a_metric_friction_above_the_physics_is_caught(grasp_plan):
    """Epsilon may not be computed with more friction than the lift's physics has."""
    from pregrasp_cli.phases.grasp import metric_mu

    assert status(verify_plan(grasp_plan, "plan.json"))["grasp.epsilon"] == "pass"
    slippery = copy.deepcopy(grasp_plan)
    for where in (slippery["scene"], slippery["environment"]):  # still above the table's, or no push works
        where["friction"].update(hand_object=0.4, object_table=0.2)
    c = check(verify_plan(slippery, "slippery.json"), "grasp.epsilon")
    assert c["status"] == "fail" and "metric_mu 0.5 exceeds" in c["detail"]
    trial = make_trial(assets.load_object(grasp_plan["object"]["mesh"], mass=0.5),
                       Scene.from_dict(slippery["scene"]))
    assert metric_mu(trial) == 0.4 and metric_mu(make_trial(trial.obj, Scene.from_dict(grasp_plan["scene"]))) == 0.5


def test_contact_off_the_surface_is_caught(grasp_plan):
    bad = copy.deepcopy(grasp_plan)
    c0 = bad["grasp"]["contacts"][0]
    c0["position"] = list(np.add(c0["position"], 0.01 * np.asarray(c0["normal"])))  # 1 cm out into the air
    r = verify_plan(bad, "bad.json")
    c = check(r, "grasp.contacts_on_surface")
    assert c["status"] == "fail" and c["value"]["max_surface_distance"] > 0.009 and "contact 0" in c["detail"]


def test_tampered_epsilon_and_mesh_are_caught(grasp_plan, tmp_path):
    bad = copy.deepcopy(grasp_plan)
    bad["grasp"]["epsilon"]["l1"] += 0.05
    bad["grasp"]["force_closure"] = not bad["grasp"]["force_closure"]  # a press from above is no closure
    c = check(verify_plan(bad, "bad.json"), "grasp.epsilon")
    assert c["status"] == "fail" and "force closure" in c["detail"] and "epsilon L1" in c["detail"]
    mesh = tmp_path / "box.obj"
    trimesh.creation.box((0.1, 0.1, 0.1)).export(mesh)
    moved = copy.deepcopy(grasp_plan)
    moved["object"]["mesh"] = str(mesh)  # another mesh under the recorded sha256
    c = check(verify_plan(moved, "moved.json"), "envelope")
    assert c["status"] == "fail" and "sha256" in c["detail"]


def test_unreadable_envelope_is_a_failed_report():
    r = verify_plan({"schema": "pregrasp.plan", "schema_version": 99}, "new.json")
    assert not r["passed"] and status(r)["envelope"] == "fail" and "newer" in check(r, "envelope")["detail"]
    assert all(s == "skipped" for n, s in status(r).items() if n != "envelope")


def test_cli_exit_codes_and_folder(grasp_plan, tmp_path, tmp_env, capsys):
    good = copy.deepcopy(grasp_plan)
    del good["grasp"]  # trajectory only: every check that runs passes
    write_plan(good, tmp_path / "good.json")
    with pytest.raises(SystemExit) as exc:
        main(["verify", str(tmp_path / "good.json")])
    out = json.loads(capsys.readouterr().out)
    assert exc.value.code == 0 and out["passed"] and out["counts"]["fail"] == 0 and out["counts"]["skipped"] > 0
    with pytest.raises(SystemExit) as exc:
        main(["verify", "--strict", str(tmp_path / "good.json")])
    assert exc.value.code == 1 and not json.loads(capsys.readouterr().out)["passed"]
    bad = copy.deepcopy(good)
    bad["trajectory"]["segments"][0]["waypoints"][1]["positions"][3] = 2.2
    write_plan(bad, tmp_path / "bad.json")
    with pytest.raises(SystemExit) as exc:
        main(["verify", str(tmp_path)])
    captured = capsys.readouterr()
    folder = json.loads(captured.out)
    assert exc.value.code == 1 and folder["counts"] == {"plans": 2, "passed": 1, "failed": 1}
    assert "bad.json" in captured.err and "trajectory.limits" in captured.err
    assert verify_path(tmp_path / "good.json")["passed"]


def test_a_strategy_plan_of_a_mesh_replays_from_its_file(tmp_path, tmp_env, capsys):
    """`grasp --hand three-digit --strategy ... MESH --pose`: the plan names the hand it planned with
    and where the object stood, and verify checks its contacts with that hand alone at the planned
    palm pose (before, the plan named the scene's five-finger hand and no pose, and
    verify failed it)."""
    out = tmp_path / "strategy.json"
    with pytest.raises(SystemExit) as exc:
        main(["grasp", str(constants.BUNDLED_OBJECTS / "food_box.obj"), "--pose", "0.55,-0.2,0", "--hand",
              "three-digit", "--strategy", "precision-proximal", "-o", str(out)])
    capsys.readouterr()
    plan = json.loads(out.read_text())
    assert exc.value.code == 0 and plan["robot"]["hand"] == "three-digit"
    assert plan["object"]["pose_initial"]["position"][:2] == [0.55, -0.2]
    report = verify_path(out)
    st = status(report)
    assert report["passed"] and st["envelope"] == st["grasp.contacts_on_surface"] == st["grasp.epsilon"] == "pass"
    assert st["grasp.lift"] == "skipped" and "kinematically" in check(report, "grasp.lift")["detail"]
    assert check(report, "grasp.contacts_on_surface")["value"]["max_link_distance"] < 0.004
    lifted = json.loads(out.read_text())
    lifted["grasp"]["palm_pose"]["position"][2] += 0.02  # the hand 2 cm above where it was planned
    assert status(verify_plan(lifted, "lifted.json"))["grasp.contacts_on_surface"] == "fail"


def test_a_strategy_grasp_on_slippery_fingers_is_rated_with_their_friction(tmp_path, tmp_env, capsys):
    """The strategy planner rates its grasp with the metric friction the context planner would use
    (capped at the physics' 0.4 here), records it, and verify accepts it."""
    scene = yaml.safe_load(constants.DEFAULT_SCENE.read_text())
    scene["friction"].update(hand_object=0.4, object_table=0.2)
    scene_file = tmp_path / "slippery.yaml"
    scene_file.write_text(yaml.safe_dump(scene))
    out = tmp_path / "strategy.json"
    with pytest.raises(SystemExit) as exc:
        main(["grasp", str(constants.BUNDLED_OBJECTS / "food_box.obj"), "--pose", "0.55,-0.2,0", "--hand",
              "three-digit", "--strategy", "precision-proximal", "--scene", str(scene_file), "-o", str(out)])
    capsys.readouterr()
    assert exc.value.code == 0 and json.loads(out.read_text())["grasp"]["friction"] == {"metric_mu": 0.4}
    assert status(verify_path(out))["grasp.epsilon"] == "pass"


def cli_slide_and_verify(tmp_path, capsys, name: str, pose_index: int) -> tuple[dict, dict]:
    """classify -> adapt -> slide on a bundled object, then verify; (verify report, slide plan)."""
    paths = {k: tmp_path / f"{k}.json" for k in ("classify", "adapt", "slide")}
    for argv in (["classify", str(constants.BUNDLED_OBJECTS / f"{name}.obj"), "-o", str(paths["classify"])],
                 ["adapt", str(paths["classify"]), "--pose-index", str(pose_index), "-o", str(paths["adapt"])],
                 ["slide", str(paths["adapt"]), "-o", str(paths["slide"])]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code in (0, 3), capsys.readouterr().err
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["verify", str(paths["slide"])])
    return json.loads(capsys.readouterr().out), json.loads(paths["slide"].read_text())


@pytest.mark.slow
def test_cli_pipeline_slide_plan_of_the_food_box(tmp_env, tmp_path, capsys):
    """classify -> adapt -> slide on the bundled food box, then verify the written slide plan."""
    r, plan = cli_slide_and_verify(tmp_path, capsys, "food_box", 0)
    assert status(r)["envelope"] == "pass"
    if plan["slide"]["waypoints"]:
        assert status(r)["slide.replay"] == "pass", check(r, "slide.replay")


@pytest.mark.slow
def test_cli_slide_of_the_ruler_replays_exactly(tmp_env, tmp_path, capsys):
    """The bundled ruler at pose 13: slide_plan pushes for several candidates and targets on one physics
    World (4 simulated trials at 3af4e40; at pose 1 the first push now succeeds); the performed push
    replayed 101 mm / 57 deg off when pushes reused an emptied World (~20 s)."""
    r, plan = cli_slide_and_verify(tmp_path, capsys, "ruler", 13)
    assert len(plan["slide"]["waypoints"]) >= 2 and sum(t.get("simulated", False) for t in plan["slide"]["trials"]) > 1
    rep = check(r, "slide.replay")["value"]
    assert rep["final_position_error"] < 1e-9 and rep["path_position_error"] < 1e-9, rep
    assert rep["final_angle_error_deg"] < 1e-6 and rep["path_angle_error_deg"] < 1e-6, rep


def test_thin_plate_slide_with_finger_gap_replays(tmp_path):
    """A 2 mm plate pressed from above: the press depth (1 mm) is of the order of the fingers' start gap,
    so the replay must add the recorded ``press_gap`` like the slide did (a failed slide replays too)."""
    trial, pose = plate_trial(tmp_path)
    plan = real_slide_plan(trial, pose, "flat")
    assert plan["slide"]["press_gap"] > 0 and len(plan["slide"]["waypoints"]) >= 2
    rep = check(verify_plan(copy.deepcopy(plan), "plate.json"), "slide.replay")
    assert rep["status"] == "pass", rep
    assert rep["value"]["final_position_error"] < 1e-3 and rep["value"]["path_position_error"] < 1e-3
    no_gap = copy.deepcopy(plan)
    no_gap["slide"]["press_gap"] = 0.0  # the replay is sensitive to it: without the gap it drifts off
    assert check(verify_plan(no_gap, "no_gap.json"), "slide.replay")["status"] == "fail"


def restarted_plan(slide_plan: dict) -> dict:
    """A plan that restarted (A4 step 3) after the real push of ``slide_plan`` and found the object in F
    where that push left it: the push under ``plan.restarts``, the slide an already-in-F one from there."""
    plan = copy.deepcopy(slide_plan)
    pushed = plan.pop("slide")
    end = pushed["object_pose_final"]
    plan["slide"] = {"final_region": pushed["final_region"], "waypoints": [], "object_pose_initial": end,
                     "object_pose_final": end, "in_final_region": True, "already_in_region": True,
                     "contact_fraction": 1.0, "max_joint_step": 0.0, "qm": 0.0,
                     "in_region_margin": pushed["in_region_margin"]}
    plan["plan"] = {"restarts": [{"attempt": 0, "object_pose": end, "slide": pushed}]}
    return plan


def test_a_restarted_plan_replays_its_restart_pushes_first(slide_plan):
    good = restarted_plan(slide_plan)
    c = check(verify_plan(good, "restart.json"), "slide.replay")
    assert c["status"] == "pass" and c["value"]["restarts"] == 1, c
    assert c["value"]["restart_position_error"] < 1e-9
    moved = copy.deepcopy(good)  # the restart's push recorded ending 3 cm from where it ends
    moved["plan"]["restarts"][0]["slide"]["object_pose_final"]["position"][1] += 0.03
    c = check(verify_plan(moved, "moved.json"), "slide.replay")
    assert c["status"] == "fail" and "plan.restarts[0].slide replays 30.0 mm" in c["detail"], c
    jump = copy.deepcopy(good)  # the slide starting 3 cm away from where the restart left the object
    for key in ("object_pose_initial", "object_pose_final"):
        jump["slide"][key] = copy.deepcopy(jump["slide"][key])
        jump["slide"][key]["position"][0] += 0.03
    c = check(verify_plan(jump, "jump.json"), "slide.replay")
    assert c["status"] == "fail" and "slide starts 30.0 mm" in c["detail"], c
