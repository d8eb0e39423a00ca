"""`pregrasp templates {list,show,import,export,validate}`: exit codes, JSON on stdout, errors on stderr."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import yaml
from click.testing import CliRunner

from pregrasp_cli import constants
from pregrasp_cli.cli import cli

TEMPLATES = constants.BUNDLED_TEMPLATES


@pytest.fixture
def env(tmp_path, monkeypatch):
    monkeypatch.setenv("PREGRASP_DB", str(tmp_path / "db.sqlite"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    return tmp_path


def run(*args: str):
    """The real entry point in a subprocess: exit code, stdout, stderr."""
    proc = subprocess.run([sys.executable, "-m", "pregrasp_cli", *args], capture_output=True, text=True, timeout=60)
    return proc.returncode, proc.stdout, proc.stderr


def test_list_prints_json_counts(env):
    code, out, err = run("templates", "list")
    assert code == 0, err
    data = json.loads(out)
    assert data["database"] == str(env / "db.sqlite")
    counts = {c["name"]: c["counts"] for c in data["categories"]}
    assert sorted(counts) == ["cylinder", "flat", "heavy_box", "light_box"]
    assert all(c["preshape"] == 5 and c["example_object"] == 2 for c in counts.values())
    assert sum(c.get("grasp_type", 0) for c in counts.values()) == 12


def test_show_entry_and_summary(env):
    result = CliRunner().invoke(cli, ["templates", "show", "flat", "edge_pinch"])
    assert result.exit_code == 0, result.output
    assert result.stdout == (TEMPLATES / "flat/edge_pinch.yaml").read_text()
    result = CliRunner().invoke(cli, ["templates", "show", "cylinder"])
    summary = yaml.safe_load(result.stdout)
    assert summary["category"] == "cylinder" and len(summary["preshapes"]) == 5
    assert summary["example_objects"] == ["plant_pot", "sugar_canister"]


def test_show_unknown_entry_is_one_error_line(env):
    code, out, err = run("templates", "show", "flat", "nope")
    assert code == 1 and out == ""
    assert err.startswith("Error: ") and "no entry 'nope' in category 'flat'" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_validate_ok_and_bad(env, tmp_path):
    code, out, err = run("templates", "validate", str(TEMPLATES))
    assert code == 0, err
    bad = tmp_path / "bad.yaml"
    bad.write_text((TEMPLATES / "flat/house_key.yaml").read_text().replace("mass: 0.008", "mass: heavy"))
    code, out, err = run("templates", "validate", str(bad))
    assert code == 1 and out == ""
    assert err.strip() == f"Error: {bad}: example_object house_key: mass: expected a number, got 'heavy'"


def test_export_then_import_via_cli(env, tmp_path):
    out_dir = tmp_path / "exported"
    code, out, err = run("templates", "export", str(out_dir), "--category", "heavy_box")
    assert code == 0, err
    files = json.loads(out)["files"]
    assert len(files) == 13 and all(f.startswith(str(out_dir / "heavy_box")) for f in files)
    code, out, err = run("templates", "--db", str(tmp_path / "other.sqlite"), "import", str(TEMPLATES))
    assert code == 0, err
    assert len(json.loads(out)["added"]) == len(list(TEMPLATES.rglob("*.yaml")))
    code, out, err = run("templates", "--db", str(tmp_path / "other.sqlite"), "import", str(out_dir))
    assert code == 0 and len(json.loads(out)["unchanged"]) == 13


def test_import_bad_file_exit_1_and_usage_error_exit_2(env, tmp_path):
    (tmp_path / "x.yaml").write_text("kind: teapot\nname: x\n")
    code, out, err = run("templates", "import", str(tmp_path / "x.yaml"))
    assert code == 1 and out == "" and err.startswith(f"Error: {tmp_path / 'x.yaml'}: kind: unknown kind 'teapot'")
    code, _, err = run("templates", "import")
    assert code == 2
    result = CliRunner().invoke(cli, ["templates", "--help"])
    assert result.exit_code == 0 and "validate" in result.output


@pytest.mark.parametrize("old, new, message", [
    ("min_finger_contacts: 3", "min_finger_contacts: -3",
     "preshape card_three_finger_press: constraints.min_finger_contacts: must be >= 1, got -3"),
    ("names: [rh_WRJ2,", "names: [rh_XXJ2,", "preshape card_three_finger_press: joints: 'rh_XXJ2' is not a joint"),
])
def test_validate_checks_the_hand_and_ranges(old, new, message, env, tmp_path):
    text = (TEMPLATES / "flat/card_three_finger_press.yaml").read_text()
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new, 1))
    code, out, err = run("templates", "validate", str(bad))
    assert code == 1 and out == "" and err.startswith(f"Error: {bad}: {message}"), err


def test_validate_refuses_a_joint_outside_its_limits(env, tmp_path):
    data = yaml.safe_load((TEMPLATES / "flat/card_three_finger_press.yaml").read_text())
    data["joints"]["positions"][data["joints"]["names"].index("rh_WRJ2")] = 99.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    code, out, err = run("templates", "validate", str(bad))
    assert code == 1 and "rh_WRJ2 = 99 rad lies outside the hand's limits" in err, err


def test_validate_leaves_a_user_hand_by_name_alone(env, tmp_path):
    """A template for a user hand names it by its spec's name, which only the planner can resolve."""
    bad = tmp_path / "mine.yaml"
    bad.write_text((TEMPLATES / "flat/card_three_finger_press.yaml").read_text()
                   .replace("hand: five-finger", "hand: my-hand", 1))
    code, out, err = run("templates", "validate", str(bad))
    assert code == 0, err
