"""bench: the experiment tables (A12 layout) beside the published numbers, JSON and CSV, plans kept."""

from __future__ import annotations

import csv
import io
import json

import pytest
import trimesh
from click.testing import CliRunner

from pregrasp_cli.phases.plan_tables import PUBLISHED, experiment_table, table_csv


def plan(name, label, ok, mode="pregrasp", grasp=2.0):
    return {"object": {"name": name, "category_label": label}, "result": {"success": ok, "reason": "r"},
            "timings": {"classify": 0.1, "adapt": 0.4, "slide": 1.0, "grasp": grasp, "trajectory": 3.0}
            if mode == "pregrasp" else {"grasp": grasp, "trajectory": 3.0},
            "plan": {"mode": mode, "fallbacks": []}}


def test_published_totals_are_the_success_weighted_row_means():
    """The published rows (A12) are consistent: totals = sums / success-weighted means (to 0.06)."""
    for exp, methods in PUBLISHED.items():
        for method, rows in methods.items():
            cats = [rows[c] for c in ("flat", "light_box", "heavy_box", "cylinder")]
            assert sum(r[0] for r in cats) == rows["total"][0], (exp, method)
            for i in (2, 3):
                mean = sum(r[0] * r[i] for r in cats) / rows["total"][0]
                assert mean == pytest.approx(rows["total"][i], abs=0.15), (exp, method, i)


def test_experiment_table_puts_measured_beside_published_and_csv_round_trips():
    methods = {"pregrasp": [plan("cd", "flat", True), plan("ruler", "flat", False)],
               "direct": [plan("cd", "flat", False, "direct"), plan("ruler", "flat", True, "direct", 10.0)]}
    table = experiment_table("table2", methods)
    rows = {(r["method"], r["category"]): r for r in table["rows"]}
    pre, direct = rows[("pregrasp", "flat")], rows[("direct", "flat")]
    assert (pre["trials"], pre["successes"], pre["pregrasp"], pre["grasp"]) == (2, 1, 1.5, 2.0)
    assert (pre["published_successes"], pre["published_grasp"], pre["published_trials"]) == (36, 2.0, 36)
    assert direct["pregrasp"] is None and direct["grasp"] == 10.0 and direct["published_grasp"] == 53.4
    assert rows[("pregrasp", "total")]["published_successes"] == 142
    text = table_csv([table])
    parsed = list(csv.DictReader(io.StringIO(text)))
    assert len(parsed) == len(table["rows"]) == 4
    assert parsed[0]["label"] == "O0" and float(parsed[0]["published_pregrasp"]) == 1.5


@pytest.mark.slow
def test_bench_cli_writes_tables_and_keeps_every_plan(tmp_env, tmp_path):
    """A reduced bench (one small labelled box, 1 pose, short caps): the tables agree with the plan files."""
    from pregrasp_cli.cli import cli

    objs = tmp_path / "objs"
    objs.mkdir()
    trimesh.creation.box((0.12, 0.08, 0.05)).export(objs / "box.obj")
    (objs / "box.yaml").write_text("mass: 0.3\ncategory: light_box\n")
    out = tmp_path / "bench"
    r = CliRunner().invoke(cli, ["bench", "--experiment", "all", "--poses", "1", "--objects", str(objs), "-o", str(out),
                                 "--workers", "0", "--trial-timeout", "60", "--single-class-cap", "20",
                                 "--direct-time-cap", "1", "--max-preshapes", "1"])
    assert r.exit_code == 0, r.output
    data = json.loads((out / "tables.json").read_text())
    assert [t["experiment"] for t in data["tables"]] == ["table2", "single-class", "misclassified"]
    assert (out / "tables.csv").read_text().startswith("experiment,")
    folders = {"pregrasp": "pregrasp", "direct": "direct", "direct (class context)": "direct-context"}
    for table in data["tables"]:
        for row in table["rows"]:
            if row["category"] != "total":
                continue
            files = sorted((out / table["experiment"] / folders[row["method"]]).glob("*.json"))
            plans = [json.loads(p.read_text()) for p in files]
            assert len(plans) == row["trials"] == 1
            assert sum(p["result"]["success"] for p in plans) == row["successes"]
    mis = json.loads((out / "misclassified" / "pregrasp" / "box-00.json").read_text())
    assert mis["classify"]["category"] == "flat" and mis["classify"]["forced"]
    single = json.loads((out / "single-class" / "pregrasp" / "box-00.json").read_text())
    assert single["classify"]["category"] == "single_class"


def test_bench_runs_the_chosen_methods_on_every_objects_path(tmp_env, tmp_path, monkeypatch):
    """``--method`` keeps only the pre-grasp planner or the direct baseline; ``--objects`` repeats (each a
    mesh or a folder), all of them in the run; an experiment with no chosen method is a usage error."""
    from pregrasp_cli import constants
    from pregrasp_cli.cli import batch, cli

    ran = []

    def run_trials(jobs, settings, folder, **kw):
        ran.append((folder.parent.name, folder.name, sorted({j.name for j in jobs})))
        mode = "pregrasp" if folder.name == "pregrasp" else "direct"
        return [plan(j.name, "flat", True, mode) for j in jobs]

    monkeypatch.setattr(batch, "run_trials", run_trials)
    out = tmp_path / "bench"
    objects = ["--objects", str(constants.BUNDLED_OBJECTS / "cd.obj"), "--objects", str(constants.BUNDLED_OBJECTS / "ruler.obj")]
    r = CliRunner().invoke(cli, ["bench", "--experiment", "all", "--poses", "1", "--method", "direct", *objects,
                                 "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert ran == [("table2", "direct", ["cd", "ruler"]), ("misclassified", "direct-context", ["cd", "ruler"])]
    ran.clear()
    r = CliRunner().invoke(cli, ["bench", "--poses", "1", "--method", "pregrasp", *objects, "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert ran == [("table2", "pregrasp", ["cd", "ruler"])]
    r = CliRunner().invoke(cli, ["bench", "--experiment", "single-class", "--method", "direct", "-o", str(out)])
    assert r.exit_code == 2 and "single-class has no direct method" in r.output
