"""Every bad input of the foundation issue, through the real entry point: one `Error:` line naming
the file (and the field), exit 1, no traceback, no output file."""

from __future__ import annotations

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
