"""Plan files: envelope, canonical JSON, atomic writes, schema versions, stdin/stdout."""

from __future__ import annotations

import io
import json
import os

import pytest

from pregrasp_cli import planio
from pregrasp_cli.constants import PLAN_SCHEMA_VERSION
from pregrasp_cli.errors import InputError, SchemaError


def make_plan(**extra):
    plan = planio.new_plan(
        "classify",
        seed=7,
        inputs={"mesh": {"path": "objects/cd.obj", "sha256": "0" * 64}},
        robot={"urdf": "robot.urdf", "hand": "five-finger", "base_pose": None},
        environment={"gravity": [0, 0, -9.81]},
        obj={"name": "cd"},
    )
    plan.update(extra)
    return plan


def test_envelope_has_the_contract_fields():
    plan = make_plan()
    for key in ("schema", "schema_version", "phase", "generator", "seed", "units", "inputs", "robot",
                "environment", "object", "timings", "result"):
        assert key in plan
    assert plan["schema"] == "pregrasp.plan"
    assert plan["units"] == {"length": "m", "angle": "rad", "mass": "kg", "time": "s"}


def test_dumps_is_canonical_and_refuses_nan():
    a = planio.dumps({"b": 1, "a": [1.5, 2]})
    assert a == planio.dumps({"a": [1.5, 2], "b": 1})
    assert a.index('"a"') < a.index('"b"')
    with pytest.raises(InputError):
        planio.dumps({"x": float("nan")})


def test_write_and_read_round_trip(tmp_path):
    path = tmp_path / "sub" / "p.json"
    planio.write_plan(make_plan(), path)
    assert planio.read_plan(path) == make_plan()
    assert [p.name for p in path.parent.iterdir()] == ["p.json"]  # no temporary file left


def test_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    path = tmp_path / "p.json"
    planio.write_plan(make_plan(), path)
    before = path.read_text()
    with pytest.raises(InputError):
        planio.write_plan(make_plan(bad=float("inf")), path)
    assert path.read_text() == before
    assert os.listdir(tmp_path) == ["p.json"]


def test_read_refuses_newer_schema_version(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(make_plan(schema_version=PLAN_SCHEMA_VERSION + 1)))
    with pytest.raises(SchemaError) as info:
        planio.read_plan(path)
    assert "schema_version" in str(info.value) and str(path) in str(info.value)


def test_read_migrates_older_versions(tmp_path, monkeypatch):
    monkeypatch.setattr(planio, "PLAN_SCHEMA_VERSION", PLAN_SCHEMA_VERSION + 1)
    monkeypatch.setitem(planio.MIGRATIONS, PLAN_SCHEMA_VERSION, lambda d: dict(d, migrated=True))
    path = tmp_path / "p.json"
    path.write_text(json.dumps(make_plan(schema_version=PLAN_SCHEMA_VERSION)))
    plan = planio.read_plan(path)
    assert plan["migrated"] is True and plan["schema_version"] == PLAN_SCHEMA_VERSION + 1


@pytest.mark.parametrize(
    "text, field",
    [("", "empty"), ("{not json", "not valid JSON"), ("[1, 2]", "JSON object"),
     (json.dumps({"schema": "other"}), "schema"), (json.dumps(dict(make_plan(), schema_version="1")), "schema_version")],
)
def test_bad_plan_files_name_file_and_field(tmp_path, text, field):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        planio.read_plan(path)
    assert str(path) in str(info.value) and field in str(info.value)


def test_missing_file_and_wrong_phase(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        planio.read_plan(tmp_path / "nope.json")
    path = tmp_path / "p.json"
    planio.write_plan(make_plan(), path)
    with pytest.raises(InputError, match="phase"):
        planio.read_plan(path, phases=("adapt",))


def test_dash_reads_stdin_and_writes_stdout(monkeypatch, capsys):
    monkeypatch.setattr("sys.stdin", io.StringIO(planio.dumps(make_plan())))
    plan = planio.read_plan("-")
    planio.write_plan(plan, "-")
    assert json.loads(capsys.readouterr().out) == make_plan()
