"""Every bad input of the foundation issue, through the real entry point: one `Error:` line naming
the file (and the field), exit 1, no traceback, no output file."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
import yaml

from pregrasp_cli import constants
from pregrasp_cli.cli import main


def run_main(args, capsys):
    with pytest.raises(SystemExit) as info:
        main(args)
    captured = capsys.readouterr()
    return info.value.code, captured.out, captured.err


def bad_inputs(tmp_path, write_object):
    box = trimesh.creation.box((0.1, 0.06, 0.04))
    cases = {}
    cases["missing file"] = (tmp_path / "nope.obj", "nope.obj")
    junk = tmp_path / "junk.obj"
    junk.write_bytes(b"\x00\x01 this is not a mesh \xff" * 10)
    (tmp_path / "junk.yaml").write_text("mass: 0.2\n")
    cases["unreadable mesh"] = (junk, "junk.obj")
    nan = box.copy()
    nan.vertices[0] = [np.nan, 0.0, 0.0]
    cases["NaN vertices"] = (write_object(nan, "nan", {"mass": 0.2}), "nan")
    cases["millimetres without units"] = (write_object(box.copy().apply_scale(1000.0), "mm", {"mass": 0.2}), "mm")
    cases["sidecar without mass"] = (write_object(box, "nomass", {"category": "flat"}), "mass")
    cases["mass <= 0"] = (write_object(box, "zeromass", {"mass": 0.0}), "mass")
    flat = trimesh.Trimesh(vertices=[[0, 0, 0], [1e-3, 0, 0], [0, 1e-3, 0]], faces=[[0, 1, 2]], process=False)
    cases["zero volume"] = (write_object(flat, "sheet", {"mass": 0.2}), "sheet")
    listy = write_object(box, "listy", None)
    (listy.parent / "listy.yaml").write_text("- mass\n- 0.2\n")
    cases["sidecar not a mapping"] = (listy, "listy.yaml")
    return cases


@pytest.mark.parametrize("case", ["missing file", "unreadable mesh", "NaN vertices", "millimetres without units",
                                  "sidecar without mass", "mass <= 0", "zero volume", "sidecar not a mapping"])
def test_bad_object_inputs_give_one_error_line(case, tmp_path, write_object, tmp_env, capsys):
    path, named = bad_inputs(tmp_path, write_object)[case]
    out = tmp_path / "out.json"
    code, stdout, stderr = run_main(["classify", str(path), "-o", str(out)], capsys)
    lines = stderr.strip().splitlines()
    assert code == 1, stderr
    assert len(lines) == 1 and lines[0].startswith("Error: ") and named in lines[0], stderr
    assert "Traceback" not in stderr and stdout == ""
    assert not out.exists()


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["table"].pop("height"), "table.height"),
    (lambda d: d["robot"]["base_pose"].update(position=[0, "x", 0.7]), "robot.base_pose.position[1]"),
    (lambda d: d["placement"].update(count="many"), "placement.count"),
])
def test_bad_scene_fields_are_named(edit, field, tmp_path, box_mesh_file, tmp_env, capsys):
    data = yaml.safe_load(constants.DEFAULT_SCENE.read_text())
    edit(data)
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump(data))
    code, stdout, stderr = run_main(["classify", str(box_mesh_file), "--scene", str(scene)], capsys)
    assert code == 1 and stdout == ""
    assert stderr.strip().startswith(f"Error: {scene}") and field in stderr and "Traceback" not in stderr


def test_scene_that_is_not_a_mapping(tmp_path, box_mesh_file, tmp_env, capsys):
    scene = tmp_path / "scene.yaml"
    scene.write_text("just a string\n")
    code, _, stderr = run_main(["classify", str(box_mesh_file), "--scene", str(scene)], capsys)
    assert code == 1 and str(scene) in stderr and len(stderr.strip().splitlines()) == 1


def test_existing_output_is_kept_when_a_later_input_fails(tmp_path, box_mesh_file, tmp_env, capsys):
    out = tmp_path / "out.json"
    assert run_main(["classify", str(box_mesh_file), "-o", str(out)], capsys)[0] == 0
    before = out.read_text()
    code, _, _ = run_main(["classify", str(tmp_path / "nope.obj"), "-o", str(out)], capsys)
    assert code == 1 and out.read_text() == before  # nothing already written is lost


def _classified(tmp_path, box_mesh_file, capsys):
    out = tmp_path / "box.classify.json"
    assert run_main(["classify", str(box_mesh_file), "-o", str(out)], capsys)[0] == 0
    return json.loads(out.read_text())


@pytest.mark.parametrize("edit, field", [
    (lambda d: d.update(seed="abc"), "seed"),
    (lambda d: d.update(seed=-5), "seed"),
    (lambda d: d["object"].update(mass=-1.0), "object.mass"),
    (lambda d: d["object"].update(pose_initial={"position": [0.5, 0.0], "quat_xyzw": [0, 0, 0, 1]}),
     "object.pose_initial.position"),
    (lambda d: d["object"].update(pose_initial={"position": [0.5, 0.0, 0.7], "quat_xyzw": [0, 0, 0, 0]}),
     "object.pose_initial.quat_xyzw"),
    (lambda d: d["object"].update(pose_initial={"position": [0.5, 0.0, 0.7], "quat_xyzw": [0, 0, 0, 5]}),
     "object.pose_initial.quat_xyzw"),
    (lambda d: d["scene"]["friction"].update(hand_object=-1.0), "scene.friction.hand_object"),
    (lambda d: d["scene"]["table"].update(size=[-1.0, 1.6, 0.05]), "scene.table.size[0]"),
    (lambda d: d.update(phase="adapt", adapt={"candidates": "x"}), "adapt.candidates"),
    (lambda d: d.update(phase="adapt", slide={"waypoints": [{"hand_pose": {"position": [0, 0, 1],
                                                                          "quat_xyzw": [0, 0, 0, 0]}}]}),
     "slide.waypoints[0].hand_pose.quat_xyzw"),
])
def test_bad_plan_fields_are_named_with_their_path(edit, field, tmp_path, box_mesh_file, tmp_env, capsys):
    """A damaged plan fails at once with one line naming the plan file and the field's path in it
    (not the mesh, not an internal error)."""
    data = _classified(tmp_path, box_mesh_file, capsys)
    edit(data)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    command = ["slide", str(bad)] if data["phase"] == "adapt" else ["adapt", str(bad), "--pose-index", "0"]
    code, stdout, stderr = run_main(command, capsys)
    lines = stderr.strip().splitlines()
    assert code == 1 and stdout == "" and len(lines) == 1, stderr
    assert lines[0].startswith(f"Error: {bad}: {field}:") and "internal error" not in lines[0], stderr


def test_nan_in_a_plan_is_refused(tmp_path, box_mesh_file, tmp_env, capsys):
    text = json.dumps(_classified(tmp_path, box_mesh_file, capsys)).replace('"mass": 0.2', '"mass": NaN')
    bad = tmp_path / "nan.json"
    bad.write_text(text)
    code, _, stderr = run_main(["adapt", str(bad), "--pose-index", "0"], capsys)
    assert code == 1 and stderr.startswith(f"Error: {bad}: not valid JSON (NaN") and "Traceback" not in stderr


@pytest.mark.parametrize("command", [
    ["classify", "{mesh}", "-o", "{file}/out.json"],
    ["plan", "{mesh}", "--workers", "1", "-o", "{file}/sub"],
    ["bench", "--objects", "{mesh}", "--poses", "1", "-o", "{file}/sub"],
])
def test_output_behind_a_file_is_a_usage_error_before_any_work(command, tmp_path, box_mesh_file, tmp_env, capsys):
    keep = tmp_path / "keep.json"
    keep.write_text("PRECIOUS")
    args = [a.format(mesh=box_mesh_file, file=keep) for a in command]
    code, stdout, stderr = run_main(args, capsys)
    assert code == 2 and stdout == "" and f"{keep} is a file, not a folder" in stderr and "'-o'" in stderr
    assert keep.read_text() == "PRECIOUS"


@pytest.mark.parametrize("option", [["--trial-timeout", "-5"], ["--trial-timeout", "nan"], ["--sim-budget", "-1"],
                                    ["--direct-time-cap", "0"], ["--single-class-cap", "-1"], ["--poses", "0"]])
def test_bench_option_out_of_range_is_a_usage_error(option, tmp_path, box_mesh_file, tmp_env, capsys):
    code, stdout, stderr = run_main(["bench", "--objects", str(box_mesh_file), "-o", str(tmp_path / "b"), *option],
                                    capsys)
    assert code == 2 and stdout == "" and option[0] in stderr
    assert not (tmp_path / "b").exists()


def test_phase_output_to_a_folder_names_the_file_by_object_and_pose(tmp_path):
    from pregrasp_cli.cli.base import plan_target

    plan = {"object": {"name": "box", "pose_index": 3}}
    (tmp_path / "d").mkdir()
    assert plan_target(tmp_path / "d", plan, "adapt") == str(tmp_path / "d" / "box-03.adapt.json")
    assert plan_target(f"{tmp_path}/new/", {"object": {"name": "box"}}, "grasp") == str(tmp_path / "new" / "box.grasp.json")
    assert plan_target(tmp_path / "p.json", plan, "slide") == str(tmp_path / "p.json")
    assert plan_target("-", plan, "slide") == "-"


def test_slide_without_a_feasible_push_exits_3(tmp_path, box_mesh_file, tmp_env, capsys, monkeypatch):
    """slide, like adapt and grasp, exits 3 when it ran correctly and found no push into F."""
    from pregrasp_cli.phases import slide

    data = _classified(tmp_path, box_mesh_file, capsys)
    data.update(phase="adapt", adapt={"candidates": []})
    adapted = tmp_path / "box.adapt.json"
    adapted.write_text(json.dumps(data))

    def no_push(plan, world, physics_world, store, *, source="plan"):
        out = dict(plan, phase="slide", slide={"contact_fraction": 0.0, "trials": []})
        out["result"] = {"success": False, "reason": "no push reaches F"}
        return out
    monkeypatch.setattr(slide, "slide_plan", no_push)
    out = tmp_path / "box.slide.json"
    code, stdout, stderr = run_main(["slide", str(adapted), "-o", str(out)], capsys)
    assert code == 3 and stderr.strip().splitlines()[-1] == f"Error: {out}: no push reaches F"
    assert json.loads(out.read_text())["result"]["success"] is False  # the failed plan is written, as adapt's


def test_verify_fails_a_folder_with_an_unreadable_plan(tmp_path, box_mesh_file, tmp_env, capsys):
    folder = tmp_path / "plans"
    folder.mkdir()
    (folder / "a.json").write_text(json.dumps(_classified(tmp_path, box_mesh_file, capsys)))
    (folder / "b.json").write_text('{"schema": "pregrasp.plan", "seed"')
    (folder / "c.json").write_text("")
    code, stdout, stderr = run_main(["verify", str(folder)], capsys)
    report = json.loads(stdout)
    assert code == 1 and not report["passed"] and report["counts"]["plans"] == 3
    failed = {r["plan"]: r["checks"][0]["detail"] for r in report["plans"] if not r["passed"]}
    assert str(folder / "b.json") in failed and str(folder / "c.json") in failed
    assert failed[str(folder / "b.json")].startswith("not valid JSON")
    assert failed[str(folder / "c.json")].startswith("empty input")


def test_unknown_hand_names_option_or_scene_field(tmp_path, box_mesh_file, tmp_env, capsys):
    code, _, stderr = run_main(["classify", str(box_mesh_file), "--hand", "no-such-hand"], capsys)
    assert code == 1 and stderr.startswith("Error: --hand: no bundled hand or hand spec file named 'no-such-hand'")
    data = yaml.safe_load(constants.DEFAULT_SCENE.read_text())
    data["robot"]["hand"] = "no-such-hand"
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump(data))
    code, _, stderr = run_main(["classify", str(box_mesh_file), "--scene", str(scene)], capsys)
    assert code == 1 and stderr.startswith(f"Error: {scene}: robot.hand: no bundled hand"), stderr
    plan = tmp_path / "box.classify.json"
    plan.write_text(json.dumps(_classified(tmp_path, box_mesh_file, capsys)))
    code, _, stderr = run_main(["adapt", str(plan), "--pose-index", "0", "--scene", str(scene)], capsys)
    assert code == 1 and stderr.startswith(f"Error: {scene}: robot.hand: no bundled hand"), stderr


def test_pose_off_the_table_is_an_input_error(tmp_path, box_mesh_file, tmp_env, capsys):
    plan = tmp_path / "box.classify.json"
    plan.write_text(json.dumps(_classified(tmp_path, box_mesh_file, capsys)))
    keep = tmp_path / "keep.json"
    keep.write_text("PRECIOUS")
    code, _, stderr = run_main(["adapt", str(plan), "--pose", "10,10,0", "-o", str(keep)], capsys)
    assert code == 1 and stderr.startswith("Error: --pose: (10, 10) is not on the table top"), stderr
    code, _, stderr = run_main(["grasp", str(box_mesh_file), "--direct", "--pose", "10,10,0", "-o", str(keep)], capsys)
    assert code == 1 and stderr.startswith("Error: --pose: (10, 10) is not on the table top"), stderr
    assert keep.read_text() == "PRECIOUS"


def test_grasp_hand_without_strategy_is_a_usage_error(tmp_path, box_mesh_file, tmp_env, capsys):
    code, _, stderr = run_main(["grasp", str(tmp_path / "x.json"), "--hand", "three-digit"], capsys)
    assert code == 2 and "--hand needs --strategy" in stderr


def test_templates_import_of_a_folder_without_entries(tmp_path, tmp_env, capsys):
    (tmp_path / "empty").mkdir()
    code, stdout, stderr = run_main(["templates", "import", str(tmp_path / "empty")], capsys)
    assert code == 1 and stdout == "" and stderr.startswith(f"Error: {tmp_path / 'empty'}: folder holds no template")


def test_an_empty_db_file_says_how_to_fill_it(tmp_path, box_mesh_file, tmp_env, capsys):
    db = tmp_path / "sub" / "mine.sqlite"
    code, stdout, stderr = run_main(["classify", str(box_mesh_file), "--db", str(db)], capsys)
    assert code == 1 and stdout == "" and len(stderr.strip().splitlines()) == 1
    assert stderr.startswith(f"Error: {db}: example_object:") and "templates --db FILE import" in stderr


def test_random_bytes_in_a_mesh_file_name_the_file_not_a_module(tmp_path, tmp_env, capsys):
    junk = tmp_path / "junk.stl"
    junk.write_bytes(bytes(range(256)) * 8)
    (tmp_path / "junk.yaml").write_text("mass: 0.2\n")
    code, _, stderr = run_main(["classify", str(junk)], capsys)
    assert code == 1 and stderr.startswith(f"Error: {junk}:") and "Module" not in stderr, stderr


def test_a_sidecar_label_outside_the_database_is_refused(tmp_path, write_object, tmp_env, capsys):
    path = write_object(trimesh.creation.box((0.1, 0.06, 0.04)), "odd", {"mass": 0.2, "category": "banana"})
    code, stdout, stderr = run_main(["classify", str(path)], capsys)
    assert code == 1 and stdout == ""
    assert stderr.startswith(f"Error: {path.with_suffix('.yaml')}: category: 'banana' is not a category"), stderr


def test_verify_reports_a_nan_plan_in_a_folder(tmp_path, box_mesh_file, tmp_env, capsys):
    folder = tmp_path / "plans"
    folder.mkdir()
    text = json.dumps(_classified(tmp_path, box_mesh_file, capsys))
    (folder / "a.json").write_text(text)
    (folder / "b.json").write_text(text.replace('"mass": 0.2', '"mass": NaN'))
    (folder / "c.json").write_text(text.replace('"mass": 0.2', '"mass": 1e999'))
    code, stdout, _ = run_main(["verify", str(folder)], capsys)
    report = json.loads(stdout)
    assert code == 1 and report["counts"] == {"plans": 3, "passed": 1, "failed": 2}


def test_output_folder_of_an_existing_file_is_refused_before_any_work(tmp_path, box_mesh_file, tmp_env, capsys):
    keep = tmp_path / "keep.json"
    keep.write_text("PRECIOUS")
    code, _, stderr = run_main(["classify", str(box_mesh_file), "-o", f"{keep}/"], capsys)
    assert code == 2 and f"{keep} is a file, not a folder" in stderr and keep.read_text() == "PRECIOUS"


def test_adapt_scene_keeps_a_hand_chosen_at_classify(tmp_path, box_mesh_file, tmp_env, capsys):
    plan = tmp_path / "box.classify.json"
    assert run_main(["classify", str(box_mesh_file), "--hand", "three-digit", "-o", str(plan)], capsys)[0] == 0
    out = tmp_path / "box.adapt.json"
    run_main(["adapt", str(plan), "--pose-index", "0", "--scene", str(constants.DEFAULT_SCENE), "-o", str(out)],
             capsys)
    assert json.loads(out.read_text())["robot"]["hand"] == "three-digit"


def test_plan_checks_every_label_before_any_trial(tmp_path, write_object, box_mesh_file, tmp_env, capsys):
    odd = write_object(trimesh.creation.box((0.1, 0.06, 0.04)), "zz_odd", {"mass": 0.2, "category": "banana"})
    out = tmp_path / "out"
    code, _, stderr = run_main(["plan", str(box_mesh_file.parent), "--workers", "1", "-o", str(out)], capsys)
    assert code == 1 and stderr.startswith(f"Error: {odd.with_suffix('.yaml')}: category:"), stderr
    assert not out.exists()  # refused before the box's trial ran


def test_render_of_a_folder_without_plans_names_the_folder(tmp_path, tmp_env, capsys):
    (tmp_path / "empty").mkdir()
    code, _, stderr = run_main(["render", str(tmp_path / "empty")], capsys)
    assert code == 1 and stderr.startswith(f"Error: {tmp_path / 'empty'}: folder holds no pregrasp plan"), stderr


@pytest.mark.parametrize("args, named", [
    (["plan", "--poses", "-1"], "--poses"),
    (["plan", "--no-such-option"], "--no-such-option"),
    (["no-such-command"], "no-such-command"),
    (["grasp", "--hand", "five-finger", "x.json"], "--hand"),
    (["classify"], "PATHS"),
    (["bench", "--trial-timeout", "nan"], "--trial-timeout"),
])
def test_usage_errors_are_one_line_exit_2(args, named, capsys):
    code, stdout, stderr = run_main(args, capsys)
    lines = stderr.strip().splitlines()
    assert code == 2, stderr
    assert len(lines) == 1 and lines[0].startswith("Error: pregrasp") and named in lines[0], stderr
    assert "--help" in lines[0] and stdout == ""


def test_a_group_without_a_command_shows_its_help(capsys):
    code, stdout, stderr = run_main(["templates"], capsys)
    assert "Usage: pregrasp templates" in stdout + stderr and "import" in stdout + stderr


@pytest.mark.parametrize("command", [["plan"], ["bench", "--poses", "1"]])
def test_a_hand_without_preshapes_is_refused_before_any_trial(command, tmp_path, tmp_env, capsys):
    """The shipped templates are for the five-finger hand: `plan --hand three-digit` would fail
    every trial in adapt; it is one error naming --hand instead, with nothing written."""
    out = tmp_path / "out"
    code, stdout, stderr = run_main([*command, "--hand", "three-digit", "-o", str(out)], capsys)
    lines = stderr.strip().splitlines()
    assert code == 1 and len(lines) == 1 and lines[0].startswith("Error: --hand: ") and "'three-digit'" in lines[0]
    assert "five-finger" in lines[0] and not out.exists() and stdout == ""
