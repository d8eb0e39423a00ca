"""Pictures of plans: keyframes, GIF, contact sheet, the `render` command.

The plans here are synthetic but geometric: the real five-finger robot URDF, real meshes from
``objects/``, arm joints from ``World.arm_ik`` (palm above the object, moved along a straight slide),
contacts from the World's closest-point queries.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from PIL import Image

from pregrasp_cli import assets, constants, render
from pregrasp_cli.geometry import hand_rotation, make_transform, palm_rotation_in_hand, pose_to_matrix
from pregrasp_cli.planio import new_plan, plan_files, write_plan
from pregrasp_cli.phases.context import envelope_sections, make_trial
from pregrasp_cli.sim import World

SIZE = (160, 120)


def _palm_target(world, T_obj, mesh, height):
    hand = world.hand
    top = float((T_obj[:3, :3] @ mesh.vertices.T).T[:, 2].max() + T_obj[2, 3])
    R = hand_rotation([0, 0, -1], [1, 0, 0]) @ palm_rotation_in_hand(hand.approach_axis, hand.finger_axis)
    T = make_transform([T_obj[0, 3] - 0.08, T_obj[1, 3], top + height])
    T[:3, :3] = R
    return T


def build_plan(obj_name: str = "food_box", *, slide: bool = True, grasp: bool = True, success: bool = True) -> dict:
    """A plan with adapt / slide / grasp sections made by IK in a real World."""
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    obj = assets.load_object(constants.BUNDLED_OBJECTS / f"{obj_name}.obj")
    pose = assets.object_pose_on_table(obj, scene, 0.55, -0.25, 0.3)
    trial = make_trial(obj, scene, pose=pose)
    s = envelope_sections(trial)
    plan = new_plan("plan", seed=0, inputs=s["inputs"], robot=s["robot"], environment=s["environment"], obj=s["object"])
    plan["scene"] = s["scene"]
    plan["result"] = {"success": success, "reason": "synthetic"}
    T0 = pose_to_matrix(pose)
    with World(scene, trial.hand, robot_urdf=trial.robot_urdf) as w:
        body = w.add_object(obj.mesh, obj.mass, pose, name=obj_name)
        curl = {n: (0.6 if n.endswith("J3") and not n.startswith("rh_TH") else 0.0) for n in w.hand_joint_names}
        w.set_joints(curl)
        ik = w.arm_ik(w.hand.palm_link, _palm_target(w, T0, obj.mesh, 0.05), rng=0, apply=True)
        assert ik.success, ik.reason
        joints = w.get_joints()
        tips = [f.tip_link for f in w.hand.fingers]
        contacts = [c for t in tips for c in w.closest_points(w.robot, body, 0.2, link_a=t)[:1]]
        plan["adapt"] = {"best": 0, "candidates": [{"joints": joints.to_dict(), "start_pose": pose.to_dict(),
                                                     "contacts": [c.to_dict() for c in contacts]}]}
        if not slide:
            return plan
        waypoints, seed = [], ik.joints
        shift = np.array([0.0, 0.15, 0.0])
        for k, t in enumerate(np.linspace(0, 1, 50)):
            T_obj = T0.copy()
            T_obj[:3, 3] += t * shift
            res = w.arm_ik(w.hand.palm_link, _palm_target(w, T_obj, obj.mesh, 0.05), seed=seed, rng=k)
            assert res.success, res.reason
            seed = res.joints
            w.set_joints(res.joints)
            waypoints.append({"t": float(t * 2), "joints": w.get_joints().to_dict(),
                              "object_pose": _pose_dict(T_obj)})
        c = T0[:2, 3] + shift[:2]
        region = [[c[0] + dx, c[1] + dy] for dx, dy in ((-0.1, -0.1), (0.1, -0.1), (0.1, 0.1), (-0.1, 0.1))]
        T_end = T0.copy()
        T_end[:3, 3] += shift
        plan["slide"] = {"final_region": {"polygon": region}, "waypoints": waypoints,
                         "object_pose_final": _pose_dict(T_end), "candidate": 0}
        if not grasp:
            return plan
        w.set_object_pose(body, T_end)
        res = w.arm_ik(w.hand.palm_link, _palm_target(w, T_end, obj.mesh, 0.02), seed=seed, rng=0, apply=True)
        assert res.success, res.reason
        w.set_joints({n: (1.0 if n.endswith(("J2", "J3")) else 0.0) for n in w.hand_joint_names})
        gj = w.get_joints()
        contacts = [c for t in tips for c in w.closest_points(w.robot, body, 0.2, link_a=t)[:1]]
        plan["grasp"] = {"joints": gj.to_dict(), "object_pose": _pose_dict(T_end),
                         "hand_pose": _pose_dict(w.link_pose(w.hand.palm_link)),
                         "contacts": [c.to_dict() for c in contacts],
                         "lift_test": {"passed": success, "lift_height": 0.1}}
    return plan


def _pose_dict(T):
    from pregrasp_cli.geometry import matrix_to_pose

    return matrix_to_pose(T).to_dict()


@pytest.fixture(scope="module")
def full_plan():
    return build_plan()


def test_keyframes_have_size_and_show_the_object(full_plan):
    pics = render.render_frames(full_plan, SIZE)
    assert [p.label for p in pics] == ["start", "contact", "slide end", "grasp", "lift"]
    for p in pics:
        assert p.rgb.shape == (SIZE[1], SIZE[0], 3) and p.rgb.dtype == np.uint8
        assert p.rgb.reshape(-1, 3).std(axis=0).max() > 10, f"{p.label}: image is flat"
        assert p.object_pixels > 100, f"{p.label}: object not visible"
    robot = {int(v) for p in pics[1:] for v in np.unique(p.seg)}
    assert len(robot) >= 3  # table, object and robot at least


def test_overlays_are_drawn_where_projected(full_plan):
    """F and the contact dots appear at the pixels the camera's matrices project them to."""
    with render.PlanRenderer(full_plan) as r:
        keys = r.keyframes()
        cam = r.camera(keys, *SIZE)
        slide_end = next(f for f in keys if f.label == "slide end")
        plain = r.draw(render.Frame("x", slide_end.object_pose, slide_end.joints), cam)
        drawn = r.draw(slide_end, cam)
        z = r.scene.table.height
        px, front = cam.project(np.c_[slide_end.region, np.full(4, z)])
        assert front.all()
        grasp = next(f for f in keys if f.label == "grasp")
        assert len(grasp.contacts) == 5
        gp = r.draw(grasp, cam)
    diff = np.abs(drawn.rgb.astype(int) - plain.rgb.astype(int)).sum(axis=2) > 30
    band = 18  # rows of the label
    diff[:band] = False
    ys, xs = np.nonzero(diff)
    assert len(xs) > 200
    lo, hi = px.min(axis=0) - 3, px.max(axis=0) + 3
    inside = (xs >= lo[0]) & (xs <= hi[0]) & (ys >= lo[1]) & (ys <= hi[1])
    assert inside.mean() > 0.95  # the overlay lies within the projected polygon's box
    red = (gp.rgb[..., 0] > 200) & (gp.rgb[..., 1] < 60) & (gp.rgb[..., 2] < 60)
    cx, _ = cam.project([grasp.contacts[0][0]])
    x, y = np.round(cx[0]).astype(int)
    assert red[max(0, y - 2):y + 3, max(0, x - 2):x + 3].any()


def test_camera_projection_matches_segmentation(full_plan):
    with render.PlanRenderer(full_plan) as r:
        keys = r.keyframes()
        cam = r.camera(keys, *SIZE)
        pic = r.draw(keys[0], cam)
        centre = (keys[0].object_pose @ np.r_[r.obj.mesh.bounds.mean(axis=0), 1.0])[:3]
    (x, y), front = cam.project([centre])[0][0], cam.project([centre])[1]
    assert front.all()
    ys, xs = np.nonzero(pic.seg == pic.object_body)
    assert abs(xs.mean() - x) < 0.1 * SIZE[0] and abs(ys.mean() - y) < 0.1 * SIZE[1]


def test_png_strip_is_deterministic(full_plan, tmp_path):
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    render.render_plan_png(full_plan, a, SIZE)
    render.render_plan(full_plan, b, SIZE)
    assert a.read_bytes() == b.read_bytes()
    with Image.open(a) as im:
        assert im.size == (5 * SIZE[0], SIZE[1])
        assert not im.info.get("dpi") and not any(k.lower().startswith(("date", "time")) for k in im.info)


def test_gif_animates_within_the_frame_budget(full_plan, tmp_path):
    out = render.render_plan(full_plan, tmp_path / "plan.gif", SIZE)
    with Image.open(out) as im:
        assert im.size == SIZE
        n = im.n_frames
        assert 10 <= n <= render.MAX_GIF_FRAMES
        frames = []
        for i in range(n):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB"), dtype=int))
    moving = sum(np.abs(frames[i + 1] - frames[i]).mean() > 0.5 for i in range(n - 1))
    assert moving >= n // 2
    assert out.read_bytes() == render.render_plan_gif(full_plan, tmp_path / "again.gif", SIZE).read_bytes()


def test_timeline_follows_trajectory_segments(full_plan):
    """Approach waypoints come before the contact keyframe, transfer ones before the grasp, all within 40."""
    plan = copy.deepcopy(full_plan)
    contact = plan["adapt"]["candidates"][0]["joints"]
    grasp = plan["grasp"]["joints"]
    last_slide = plan["slide"]["waypoints"][-1]["joints"]

    def ramp(a, b, n):
        return [{"names": a["names"], "positions": [p + s * (q - p) for p, q in zip(a["positions"], b["positions"])]}
                for s in np.linspace(0, 1, n)]

    plan["trajectory"] = {"segments": [
        {"name": "approach", "waypoints": ramp(contact, contact, 30)},
        {"name": "slide", "waypoints": [w["joints"] for w in plan["slide"]["waypoints"]]},
        {"name": "transfer", "waypoints": ramp(last_slide, grasp, 30)},
        {"name": "lift", "waypoints": [grasp]}]}
    with render.PlanRenderer(plan) as r:
        frames = r.timeline(40)
        keys = r.keyframes()
    labels = [f.label for f in frames]
    assert len(frames) == 40 and sum(f.key for f in frames) == 5
    assert labels.index("approach") < labels.index("contact") < labels.index("slide") < labels.index("slide end")
    assert labels.index("slide end") < labels.index("transfer") < labels.index("grasp")
    transfer = [f for f in frames if f.label == "transfer"]
    assert all(np.allclose(f.object_pose, keys[2].object_pose) for f in transfer)
    assert keys[-1].label == "lift" and keys[-1].joints == keys[-2].joints  # the lift segment's last waypoint


def test_partial_plans_render_what_they_have(full_plan):
    classify = copy.deepcopy(full_plan)
    for key in ("adapt", "slide", "grasp"):
        classify.pop(key)
    classify["object"]["pose_initial"] = None
    pics = render.render_frames(classify, SIZE)
    assert [p.label for p in pics] == ["start (no pose yet)"] and pics[0].object_pixels > 50
    slide_only = copy.deepcopy(full_plan)
    slide_only.pop("grasp")
    assert [p.label for p in render.render_frames(slide_only, SIZE)] == ["start", "contact", "slide end"]
    failed = copy.deepcopy(full_plan)
    failed["grasp"]["lift_test"]["passed"] = False
    last = render.render_frames(failed, SIZE)[-1]
    assert last.label == "lift (failed)" and last.object_pixels > 100
    none = copy.deepcopy(full_plan)
    none["grasp"] = {"object_pose": none["slide"]["object_pose_final"], "grasp_type": None, "contacts": []}
    last = render.render_frames(none, SIZE)[-1]
    assert last.label == "no grasp found" and last.object_pixels > 100


def test_contact_sheet_marks_success_and_failure(full_plan, tmp_path):
    bad = copy.deepcopy(full_plan)
    bad["result"] = {"success": False, "reason": "synthetic failure"}
    bad["object"]["name"] = "food_box_b"
    write_plan(full_plan, tmp_path / "a.json")
    write_plan(bad, tmp_path / "b.json")
    (tmp_path / "notes.json").write_text(json.dumps({"not": "a plan"}))
    files = plan_files(tmp_path)
    assert [f.name for f in files] == ["a.json", "b.json"]
    entries = render.render_contact_sheet(files, tmp_path / "sheet.png", SIZE)
    assert [(e.name, e.success) for e in entries] == [("food_box", True), ("food_box_b", False)]
    rgb = np.asarray(Image.open(tmp_path / "sheet.png").convert("RGB"))
    assert rgb.shape == (SIZE[1], 2 * SIZE[0], 3)
    assert tuple(rgb[SIZE[1] // 2, 1]) == render.SUCCESS_RGB
    assert tuple(rgb[SIZE[1] // 2, SIZE[0] + 1]) == render.FAILURE_RGB


def test_sizes_and_bad_input(full_plan, tmp_path):
    from pregrasp_cli.errors import InputError

    assert render.parse_size("640x480") == (640, 480)
    for text in ("640", "ax3", "8x8", "0x100"):
        with pytest.raises(InputError, match="--size"):
            render.parse_size(text)
    with pytest.raises(InputError, match="--output"):
        render.render_plan(full_plan, tmp_path / "x.jpg", SIZE)
    broken = copy.deepcopy(full_plan)
    broken["slide"]["object_pose_final"] = {"position": [0, 0]}
    with pytest.raises(InputError, match="slide.object_pose_final"):
        render.render_frames(broken, SIZE)


def test_render_command(full_plan, tmp_path, capsys):
    from pregrasp_cli.cli import main

    write_plan(full_plan, tmp_path / "p.json")
    with pytest.raises(SystemExit) as exc:
        main(["-q", "render", str(tmp_path / "p.json"), "-o", str(tmp_path / "p.png"), "--size", "96x64"])
    assert exc.value.code == 0
    assert Image.open(tmp_path / "p.png").size == (5 * 96, 64)
    with pytest.raises(SystemExit) as exc:
        main(["-q", "render", str(tmp_path), "-o", str(tmp_path / "sheet.png"), "--size", "96x64"])
    assert exc.value.code == 0
    assert Image.open(tmp_path / "sheet.png").size == (96, 64)
    with pytest.raises(SystemExit) as exc:
        main(["render", str(tmp_path / "missing.json")])
    assert exc.value.code == 1
    assert "missing.json" in capsys.readouterr().err
