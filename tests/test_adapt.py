"""Phase adapt: starting poses, reachability, finger adaptation, Qp, honest contacts, CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from pregrasp_cli import assets, constants, planio
from pregrasp_cli.geometry import invert, pose_to_matrix, project_to_surface
from pregrasp_cli.model import JointState, Pose
from pregrasp_cli.phases import adapt, context, poses
from pregrasp_cli.phases.adapt_fingers import finger_links
from pregrasp_cli.store import TemplateStore

BOX_POSE = "0.5,-0.2,0.3"


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    root = tmp_path_factory.mktemp("adapt")
    saved = {k: os.environ.get(k) for k in ("PREGRASP_DB", "XDG_DATA_HOME", "XDG_CACHE_HOME")}
    os.environ.update({"PREGRASP_DB": str(root / "db.sqlite"), "XDG_DATA_HOME": str(root / "data"),
                       "XDG_CACHE_HOME": str(root / "cache")})
    folder = root / "objects"
    folder.mkdir()
    trimesh.creation.box((0.10, 0.06, 0.04)).export(folder / "box.obj")
    (folder / "box.yaml").write_text(yaml.safe_dump({"mass": 0.2, "category": "light_box"}))
    store = TemplateStore.open(root / "db.sqlite", seed=True)
    yield {"root": root, "mesh": folder / "box.obj", "store": store}
    store.close()
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def classify_plan(mesh: Path, category: str = "light_box") -> dict:
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    trial = context.make_trial(assets.load_object(mesh), scene, scene_path=constants.DEFAULT_SCENE)
    sec = context.envelope_sections(trial)
    plan = planio.new_plan("classify", seed=0, inputs=sec["inputs"], robot=sec["robot"],
                           environment=sec["environment"], obj=sec["object"])
    plan["scene"] = sec["scene"]
    plan["classify"] = {"category": category}
    return plan


@pytest.fixture(scope="module")
def world(env):
    trial = context.trial_from_plan(classify_plan(env["mesh"]), "test")
    w = context.open_world(trial)
    yield w
    w.close()


@pytest.fixture(scope="module")
def box_plan(env, world):
    return adapt.adapt_plan(classify_plan(env["mesh"]), "test", env["store"], world=world, pose=BOX_POSE)


def strip_timings(plan: dict) -> str:
    plan = json.loads(json.dumps(plan))
    plan.pop("timings")
    return json.dumps(plan, sort_keys=True)


def test_27_candidates_per_start_pose_spec_with_distinct_rules(box_plan):
    groups = defaultdict(list)
    for c in box_plan["adapt"]["candidates"]:
        if c["origin"] == "2b":
            groups[(c["preshape"], c["retarget"]["spec_index"])].append(tuple(c["retarget"]["rules"]))
    assert len(groups) == len(box_plan["adapt"]["preshapes"]) == 5
    for rules in groups.values():
        assert len(rules) == 27 and len(set(rules)) == 27


def test_box_gets_an_adapted_candidate_that_passes(box_plan):
    a = box_plan["adapt"]
    assert box_plan["phase"] == "adapt" and box_plan["result"]["success"] is True
    best = a["candidates"][a["best"]]
    assert best["adapted"] and best["qp"]["passed"] and best["reachable"] and best["collision_free"]
    assert best["qp"]["total"] >= best["qp"]["threshold"] == pytest.approx(3.0)
    assert set(best["qp"]["terms"]) == {"contacts", "region", "constraints", "comfort"}
    fingers_touching = {c["link"] for c in best["contacts"] if c["link"].endswith("tip")}
    assert len(fingers_touching) >= 2
    assert len(best["joints"]["names"]) == 7 + 24
    totals = [c["qp"]["total"] for c in a["candidates"] if c["qp"] is not None]
    assert totals == sorted(totals, reverse=True)
    assert a["counts"]["adapted"] >= 1 and a["counts"]["candidates"] == len(a["candidates"])


def test_unreachable_and_colliding_candidates_stay_with_reasons(env, world, box_plan):
    cands = box_plan["adapt"]["candidates"]
    colliding = [c for c in cands if c["reachable"] and not c["collision_free"]]
    assert colliding and all(c["reason"].startswith("collides at the start pose") for c in colliding)
    skipped = [c for c in cands if c["collision_free"] and not c["adapted"]]
    assert all("top" in c["reason"] for c in skipped)
    far = adapt.adapt_plan(classify_plan(env["mesh"]), "test", env["store"], world=world, pose="1.1,-0.75,0.0")
    cands = far["adapt"]["candidates"]
    unreachable = [c for c in cands if not c["reachable"]]
    assert unreachable and all(c["reason"].startswith("unreachable") for c in unreachable)
    assert all(c["start_pose"] and c["joints"] for c in unreachable)
    if not far["result"]["success"]:
        assert far["result"]["reason"]


def test_contacts_are_honest(env, world, box_plan):
    mesh = trimesh.load(env["mesh"], force="mesh")
    T_wo = pose_to_matrix(Pose.from_dict(box_plan["object"]["pose_initial"]))
    T_ow = invert(T_wo)
    adapted = [c for c in box_plan["adapt"]["candidates"] if c["adapted"]]
    assert adapted
    body = next(iter(world.objects))
    hand_links = {n for f in world.hand.fingers for n in finger_links(world, f)} | {world.hand.palm_link}
    for c in adapted:
        for contact in c["contacts"]:
            p = (T_ow @ np.r_[contact["position"], 1.0])[:3]
            _, normal, dist = project_to_surface(mesh, p)
            assert dist <= 0.002
            n_obj = T_ow[:3, :3] @ contact["normal"]
            assert np.linalg.norm(n_obj) == pytest.approx(1.0)
            assert project_to_surface(mesh, p + 0.005 * n_obj)[2] >= 0.005 - 0.002 - 1e-9  # points outwards
        world.set_joints(JointState.from_dict(c["joints"]), couple=False)
        for other in (body, world.table):
            for cp in world.closest_points(world.robot, other, 0.01):
                if cp.link in hand_links and c["qp"]["passed"]:
                    assert cp.distance >= -constants.MAX_PENETRATION - 1e-6, (cp.link, cp.distance)
        # tips: signed gap to the true mesh (trimesh), not the collision shape
        for f in world.hand.fingers:
            tip = (T_ow @ np.r_[world.link_pose(f.tip_link)[:3, 3], 1.0])[:3]
            q, n, d = project_to_surface(mesh, tip)
            signed = d if np.dot(tip - q, n) >= 0 else -d
            assert signed - world.hand.tip_radius >= -constants.MAX_PENETRATION - 1e-6


def test_deterministic_fresh_or_reused_world(env, world, box_plan):
    again = adapt.adapt_plan(classify_plan(env["mesh"]), "test", env["store"], world=world, pose=BOX_POSE)
    fresh = adapt.adapt_plan(classify_plan(env["mesh"]), "test", env["store"], pose=BOX_POSE)
    assert strip_timings(again) == strip_timings(box_plan) == strip_timings(fresh)


def test_pose_parsing_and_selection(env, world):
    assert poses.parse_pose("0.5, -0.2, 1") == (0.5, -0.2, 1.0)
    for bad in ("0.5,-0.2", "a,b,c", "1,2,nan"):
        with pytest.raises(Exception, match="--pose"):
            poses.parse_pose(bad)
    trial = context.trial_from_plan(classify_plan(env["mesh"]), "test")
    adapt.prepare_world(world, trial)
    t2 = poses.select_pose(trial, world, pose_index=2)
    assert t2.pose_index == 2
    placements = assets.sample_placements(trial.obj, trial.scene, poses.reachable_test(world, trial.obj))
    assert t2.pose_initial == placements[2]
    assert poses.reachable_test(world, trial.obj)(assets.object_pose_on_table(trial.obj, trial.scene, 2.0, 2.0, 0.0)) \
        is False
    with pytest.raises(Exception, match="--pose-index"):
        poses.select_pose(trial, world, pose_index=99)


def run_cli(args, stdin=None, env_vars=None):
    return subprocess.run([sys.executable, "-m", "pregrasp_cli", *args], input=stdin, capture_output=True, text=True,
                          env={**os.environ, **(env_vars or {})}, timeout=120)


def test_cli_reads_file_and_stdin(env, tmp_path):
    plan = classify_plan(env["mesh"])
    path = tmp_path / "classify.json"
    path.write_text(json.dumps(plan))
    out = tmp_path / "adapt.json"
    r = run_cli(["adapt", str(path), "--pose", BOX_POSE, "-o", str(out)])
    assert r.returncode == 0, r.stderr
    from_file = json.loads(out.read_text())
    assert from_file["phase"] == "adapt" and from_file["adapt"]["best"] is not None
    r = run_cli(["adapt", "-", "--pose", BOX_POSE], stdin=json.dumps(plan))
    assert r.stdout.lstrip().startswith("{")
    assert r.returncode == 0, r.stderr
    from_stdin = json.loads(r.stdout)
    assert strip_timings(from_stdin) == strip_timings(from_file)


def test_cli_bad_pose_names_the_option(env, tmp_path):
    path = tmp_path / "classify.json"
    path.write_text(json.dumps(classify_plan(env["mesh"])))
    r = run_cli(["adapt", str(path), "--pose", "0.5,oops"])
    assert r.returncode in (1, 2)
    assert "Error:" in r.stderr and "--pose" in r.stderr and "Traceback" not in r.stderr
    assert r.stdout == ""


def test_shipped_preshapes_are_free_of_self_collision_and_lead_with_fingers(env, world):
    from pregrasp_cli.phases.adapt_fingers import hand_reference

    world.set_joints(poses.arm_ready(world), couple=False)
    for category in ("flat", "light_box", "heavy_box", "cylinder"):
        for p in env["store"].preshapes(category):
            world.set_joints(p.joints)
            own = [h for h in world.robot_collisions() if h[1].startswith(("rh_", "lbr_"))]
            assert own == [], (p.name, own)
            _, active = hand_reference(world, p.joints)
            # the cupped little finger (LFJ5) must not lead alone or with only the thumb
            assert set(active) not in ({"lf"}, {"th", "lf"}), (p.name, active)


def test_fail_fast_ik_refuses_targets_beyond_reach(world):
    from pregrasp_cli.geometry import make_transform
    from pregrasp_cli.sim.ik import arm_ik, arm_reach

    reach = arm_reach(world)
    assert 0.8 < reach < 1.5  # kuka iiwa 14: about 1.1 m from joint 1 to the flange
    before = world.get_joints()
    far = make_transform((3.0, 0.0, 1.0))
    r = arm_ik(world, "lbr_iiwa_link_7", far, fail_fast=True)
    assert not r.success and r.tries == 0 and "beyond the arm's reach" in r.reason
    assert world.get_joints() == before
    T = world.link_pose("lbr_iiwa_link_7")  # the current pose is reachable, with or without fail_fast
    assert arm_ik(world, "lbr_iiwa_link_7", T, fail_fast=True).success
    assert arm_ik(world, "lbr_iiwa_link_7", T).success


def test_context_caches_reload_changed_files(tmp_path):
    mesh = tmp_path / "c.obj"
    trimesh.creation.box((0.05, 0.05, 0.05)).export(mesh)
    (tmp_path / "c.yaml").write_text(yaml.safe_dump({"mass": 0.1, "category": "light_box"}))
    a = context.cached_object(mesh)
    assert context.cached_object(mesh) is a
    assert context.cached_object(mesh, mass=0.2) is not a
    trimesh.creation.box((0.08, 0.05, 0.05)).export(mesh)
    b = context.cached_object(mesh)
    assert b is not a and b.spec.sha256 != a.spec.sha256
    h = context.cached_hand("five-finger")
    assert context.cached_hand("five-finger") is h
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    assert context.cached_robot_urdf(h, scene.robot.arm) == context.cached_robot_urdf(h, scene.robot.arm)
    context.clear_caches()
    assert context.cached_object(mesh) is not b


def test_start_poses_in_the_table_are_raised_when_none_is_free(env):
    """The stapler at pose 14 (in front of the base): every reachable start pose dips a finger into the
    table; raised clear of it (only then), the side push adapts onto the stapler and passes Qp."""
    stapler = constants.BUNDLED_OBJECTS / "stapler.obj"
    trial = context.trial_from_plan(classify_plan(stapler), "test")
    w = context.open_world(trial)
    try:
        out = adapt.adapt_plan(classify_plan(stapler), "test", env["store"], world=w, pose_index=14)
    finally:
        w.close()
    cands = out["adapt"]["candidates"]
    first = [c for c in cands if c["origin"] == "2b"]
    assert first and not any(c["collision_free"] for c in first)  # the case the raise is for
    raised = [c for c in cands if c["origin"] == "2b+raised"]
    assert raised and all(c["parent"]["origin"] == "2b" for c in raised)
    by_spec = {(c["preshape"], c["retarget"]["spec_index"], tuple(c["retarget"]["rules"])): c for c in first}
    for c in raised:
        p = by_spec[(c["preshape"], c["parent"]["spec_index"], tuple(c["parent"]["rules"]))]
        assert "with table" in p["reason"]
        depth = -float(p["reason"].split("(")[-1].split()[0]) / 1000
        rise = c["start_pose"]["position"][2] - p["start_pose"]["position"][2]
        assert rise == pytest.approx(depth + adapt.RAISE_MARGIN, abs=1e-4)  # reason rounds to 0.1 mm
        assert c["start_pose"]["position"][:2] == pytest.approx(p["start_pose"]["position"][:2])
    assert out["result"]["success"] is True
    best = cands[out["adapt"]["best"]]
    assert best["origin"] == "2b+raised" and best["qp"]["passed"] and len(best["contacts"]) >= 3


def test_no_raised_candidates_while_a_start_pose_is_free(box_plan):
    cands = box_plan["adapt"]["candidates"]
    assert any(c["collision_free"] for c in cands) and not any("raised" in c["origin"] for c in cands)
