"""The plan phase: control flow with fallbacks, trajectories, batches (workers, timeouts, resume, Ctrl-C)."""

from __future__ import annotations

import copy
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pregrasp_cli import assets, constants
from pregrasp_cli.errors import NoFeasiblePlan
from pregrasp_cli.phases import plan as P
from pregrasp_cli.phases.plan_tables import summarise

OBJ = constants.BUNDLED_OBJECTS
FALLBACK_KINDS = ("initial", "another_target", "another_manipulation", "next_preshape")


def strip(x):
    """A plan without wall-clock values (conventions.md: files identical apart from timings)."""
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in P.VOLATILE}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x


@pytest.fixture
def settings(tmp_env):
    return P.PlanSettings(scene_path=str(constants.DEFAULT_SCENE), seed=0,
                          config=P.PlanConfig(sim_budget=90.0, max_preshapes=2))


@pytest.fixture
def state(settings):
    st = P.init_worker(settings)
    yield st
    st["store"].close()


def job(name: str, k: int = 0) -> P.PlanJob:
    obj = assets.load_object(OBJ / f"{name}.obj")
    return P.jobs_for([obj], k + 1)[k]


def test_trial_seed_is_sha256_of_the_inputs_and_stable():
    a = P.trial_seed(0, "cd", 3, "target", 1)
    assert a == P.trial_seed(0, "cd", 3, "target", 1)
    assert 0 <= a < 2**31
    others = {P.trial_seed(1, "cd", 3, "target", 1), P.trial_seed(0, "ruler", 3, "target", 1),
              P.trial_seed(0, "cd", 4, "target", 1), P.trial_seed(0, "cd", 3, "direct")}
    assert a not in others and len(others) == 4
    # pinned: the value must not depend on the process (PYTHONHASHSEED) or the platform
    assert P.trial_seed(0, "cd", 0, "direct") == P.trial_seed(0, "cd", 0, "direct")
    code = "from pregrasp_cli.phases.plan import trial_seed; print(trial_seed(7, 'cd', 2, 'x'))"
    env = {**os.environ, "PYTHONHASHSEED": "123"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout
    assert int(out) == P.trial_seed(7, "cd", 2, "x")


def test_jobs_for_orders_objects_and_poses_and_swaps_labels():
    objs = [assets.load_object(OBJ / f"{n}.obj") for n in ("ruler", "cd", "dictionary")]
    jobs = P.jobs_for(objs, 2, misclassify=True)
    assert [j.stem for j in jobs] == ["cd-00", "cd-01", "dictionary-00", "dictionary-01", "ruler-00", "ruler-01"]
    assert {j.name: j.force_category for j in jobs} == {"cd": "light_box", "dictionary": "cylinder",
                                                        "ruler": "light_box"}
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    with pytest.raises(Exception, match="--poses|placement.count"):
        P.jobs_for(objs, scene.placement.count + 1, scene=scene)


def test_plan_config_rejects_bad_bounds():
    with pytest.raises(Exception, match="max-targets"):
        P.PlanConfig(max_targets=0)
    with pytest.raises(Exception, match="sim-budget"):
        P.PlanConfig(sim_budget=-1.0)


def test_single_class_store_holds_every_preshape(state):
    store = state["store"]
    view = P.SingleClassStore(store)
    every = {n for c in store.categories() for n in c.preshapes}
    assert set(view.category(P.SINGLE_CLASS).preshapes) == every
    assert {m.name for m in view.manipulations(P.SINGLE_CLASS)} == {n for c in store.categories()
                                                                    for n in c.manipulations}
    assert view.category("flat") == store.category("flat")  # the other categories are untouched


def test_each_preshape_is_tried_with_a_candidate_whose_fingers_touch(state):
    touch = [{"link": "rh_fftip", "position": [0.5, 0.0, 0.75], "normal": [0.0, 0.0, 1.0], "distance": 0.001}]
    joints = {"names": ["a"], "positions": [0.0]}
    adapt = {"candidates": [
        {"preshape": "card_three_finger_press", "joints": joints, "contacts": []},
        {"preshape": "card_three_finger_press", "joints": joints, "contacts": touch},
        {"preshape": "card_thumb_finger_press", "joints": joints, "contacts": []},
        {"preshape": "card_thumb_finger_press", "joints": joints, "reachable": False, "contacts": touch},
    ]}
    combos = P._combos({"adapt": adapt}, state["store"], "flat", P.PlanConfig(max_manipulations=1), 0)
    # the first preshape's touching candidate; the second has none that is reachable and touches: its first
    assert [k for k, _ in combos] == [1, 2]


def test_after_the_pipeline_s_attempt_its_target_then_every_untried_preshape(state, monkeypatch):
    # as the ruler at Table 2 pose 13 (at 7762774): the pipeline's slide pushed one candidate, not the first
    # (here 3, the 4th preshape's), into F and its grasp failed; every candidate up to it was then taken as
    # tried, so no fallback ran. Only the candidates a slide pushed are tried; its own gets another target
    from types import SimpleNamespace

    names = ["key_bow_two_finger_press", "card_two_finger_corner_drag", "card_thumb_finger_press",
             "card_three_finger_press", "card_thumb_finger_press"]
    touch = [{"link": "rh_fftip", "position": [0.5, 0.0, 0.75], "normal": [0.0, 0.0, 1.0], "distance": 0.001}]
    joints = {"names": ["a"], "positions": [0.0]}
    adapted = {"object": {"pose_initial": None, "pose_index": 6}, "timings": {"classify": 0.0, "adapt": 0.0},
               "adapt": {"candidates": [{"preshape": n, "joints": joints, "contacts": touch} for n in names]}}
    manip = state["store"].get("manipulation", "flat_slide_to_edge")

    def slid(k, tried):
        return {"slide": {"candidate": k, "manipulation": manip.name, "reason": "reached F", "in_final_region": True,
                          "candidates_tried": tried}, "result": {"success": True, "reason": ""},
                "timings": {"slide": 0.0}, "object": adapted["object"]}

    def failed_grasp(s_plan, rec, *args):
        rec["grasp"] = {"success": False, "reason": "no lift held", "grasp_type": None}
        return {**s_plan, "result": {"success": False, "reason": "no lift held"}}

    monkeypatch.setattr(P, "slide_plan", lambda *a, **k: slid(3, [[3, manip.name]]))
    monkeypatch.setattr(P, "_slide_attempt", lambda adapted, k, m, *a: slid(k, None))
    monkeypatch.setattr(P, "_grasp_attempt", failed_grasp)
    monkeypatch.setattr(P, "fit_memo", lambda *a: (lambda m, p: (True, {})))
    trial = SimpleNamespace(obj=SimpleNamespace(name="ruler", mesh=None), pose_index=6, seed=0, pose_initial=None)
    run = P._Run(first=adapted)
    assert P._pass(adapted, trial, state["store"], "flat", P.PlanConfig(), None, None, 0.0, lambda p: None,
                   "ruler", run) is None
    got = [(a["kind"], a["candidate"], a["target"]) for a in run.attempts]
    assert got == [("initial", 3, 0), ("another_target", 3, 1), ("next_preshape", 0, 0), ("another_target", 0, 1),
                   ("next_preshape", 1, 0), ("another_target", 1, 1), ("next_preshape", 2, 0),
                   ("another_target", 2, 1)]
    check_control_flow({"plan": {"attempts": run.attempts, "fallbacks": run.fallbacks,
                                 "config": P.PlanConfig().to_dict()},
                        "timings": {"classify": 0, "adapt": 0, "slide": 0.0}, "result": {"success": False}})


def check_control_flow(plan):
    info = plan["plan"]
    attempts, fallbacks = info["attempts"], info["fallbacks"]
    assert attempts and attempts[0]["kind"] == "initial"
    assert [f["attempt"] for f in fallbacks if f["kind"] != "budget"] == list(range(1, len(attempts)))
    for prev, a in zip(attempts, attempts[1:]):
        assert not prev["success"]  # no fallback after a success
        assert a["kind"] in FALLBACK_KINDS[1:]
        same_pre = a["candidate"] == prev["candidate"]
        if a["kind"] == "another_target":
            assert same_pre and a["manipulation"] == prev["manipulation"] and prev["slide"]["success"]
        elif a["kind"] == "another_manipulation":
            assert same_pre and a["manipulation"] != prev["manipulation"]
        else:
            assert not same_pre
    assert len({a["preshape"] for a in attempts}) <= plan["plan"]["config"]["max_preshapes"] + 1
    assert set(plan["timings"]) >= {"classify", "adapt", "slide"}
    assert plan["timings"]["slide"] == pytest.approx(sum(a["timings"]["slide"] for a in attempts))
    assert plan["result"]["success"] == any(a["success"] for a in attempts)
    if plan["result"]["success"]:
        assert "trajectory" in plan and plan["grasp"]["success"]


@pytest.mark.slow
def test_plan_trial_runs_every_phase_and_records_fallbacks(state):
    plan = P.run_job(state, job("cookie_tin"), lambda p: None)
    assert plan["phase"] == "plan" and plan["schema"] == "pregrasp.plan"
    assert {"classify", "adapt", "slide"} <= set(plan)
    assert plan["object"]["pose_index"] == 0 and plan["object"]["pose_initial"] is not None
    check_control_flow(plan)
    assert plan["plan"]["complete"] is True and plan["plan"]["mode"] == "pregrasp"


def test_a_grasp_with_a_pregrasp_is_reached_by_a_path_to_it_and_its_own_approach(state):
    """With ``pregrasp_joints`` the arm plans to the open-hand start pose, then the approach segment moves
    the arm (hand open) and closes the hand, densely."""
    from pregrasp_cli.model import JointState
    from pregrasp_cli.phases.adapt import adapt_plan
    from pregrasp_cli.phases.classify import classify_plan
    from pregrasp_cli.phases.context import open_world, trial_from_plan

    trial = P._trial(state, job("dictionary"))
    adapted = adapt_plan(classify_plan(trial, state["classifier"]), "t", state["store"], pose_index=0)
    cand = next(c for c in adapted["adapt"]["candidates"] if c["collision_free"])
    trial = trial_from_plan(adapted, "t")
    goal = JointState.from_dict(cand["joints"])
    with open_world(trial) as world:
        arm = set(world.arm_joint_names)
        pre = goal.as_map()
        for n in world.arm_joint_names[1:3]:
            pre[n] -= 0.12  # the arm a little way back
        for n in world.hand_joint_names:
            pre[n] = 0.0 if world.within_limits({n: 0.0}) else pre[n]  # the hand open
        grasp = {"joints": cand["joints"], "object_pose": adapted["object"]["pose_initial"],
                 "pregrasp_joints": JointState(tuple(pre), tuple(pre.values())).to_dict()}
        section, ok, why = P.plan_trajectory(world, trial, {}, grasp, seed=3)
    assert ok, why
    assert [s["name"] for s in section["segments"]] == ["home->pregrasp", "pregrasp->grasp", "grasp->lift"]
    seg = section["segments"][1]
    names = seg["waypoints"][0]["names"]
    q = np.array([w["positions"] for w in seg["waypoints"]])
    assert np.max(np.abs(np.diff(q, axis=0))) <= 0.05 + 1e-9 and seg["planner"]["algorithm"] == "approach"
    assert np.allclose(q[0], [pre[n] for n in names]) and np.allclose(q[-1], [goal.as_map()[n] for n in names])
    moving_arm = np.any(np.abs(np.diff(q[:, [i for i, n in enumerate(names) if n in arm]], axis=0)) > 1e-12, axis=1)
    moving_hand = np.any(np.abs(np.diff(q[:, [i for i, n in enumerate(names) if n not in arm]], axis=0)) > 1e-12,
                         axis=1)
    assert not np.any(moving_arm & moving_hand)  # the arm arrives first, then the hand closes
    assert np.argmax(moving_hand) > np.max(np.nonzero(moving_arm))


def test_trajectory_segments_are_dense_inside_limits_and_collision_checked(state):
    """plan_trajectory from home to an adapted contact configuration and the lift."""
    from pregrasp_cli.model import JointState
    from pregrasp_cli.phases.adapt import adapt_plan
    from pregrasp_cli.phases.classify import classify_plan
    from pregrasp_cli.phases.context import open_world, trial_from_plan

    trial = P._trial(state, job("dictionary"))
    adapted = adapt_plan(classify_plan(trial, state["classifier"]), "t", state["store"], pose_index=0)
    cand = next(c for c in adapted["adapt"]["candidates"] if c["collision_free"])
    trial = trial_from_plan(adapted, "t")
    grasp = {"joints": cand["joints"], "object_pose": adapted["object"]["pose_initial"]}
    with open_world(trial) as world:
        section, ok, why = P.plan_trajectory(world, trial, {}, grasp, seed=3)
        assert [s["name"] for s in section["segments"]] == ["home->grasp", "grasp->lift"]
        seg = section["segments"][0]
        assert ok and seg["success"], why
        names = seg["waypoints"][0]["names"]
        q = np.array([w["positions"] for w in seg["waypoints"]])
        assert np.max(np.abs(np.diff(q, axis=0))) <= 0.05 + 1e-9
        limits = world.joint_limits(names)
        assert np.all(q >= limits[:, 0] - 1e-6) and np.all(q <= limits[:, 1] + 1e-6)
        assert seg["planner"]["algorithm"] == "rrt_connect"
        assert np.allclose(q[0], [section["home"]["positions"][section["home"]["names"].index(n)] for n in names])
        target = JointState.from_dict(cand["joints"]).as_map()
        assert np.allclose(q[-1], [target.get(n, q[-1][i]) for i, n in enumerate(names)])
        # re-check the waypoints against the world: nothing but the target object is touched
        world.reset_simulation()
        for w in seg["waypoints"][:-10:5]:
            world.set_joints(JointState.from_dict(w), couple=False)
            assert not world.robot_in_collision(), w


def test_in_process_timeout_records_a_failed_plan(settings):
    got = P.run_plans([job("cookie_tin")], settings, workers=0, timeout=0.6)
    assert len(got) == 1
    plan = got[0][1]
    assert plan["result"]["success"] is False and plan["result"]["reason"].startswith("trial timeout")
    assert plan["plan"]["timed_out"] is True and plan["plan"]["complete"] is True
    assert "classify" in plan  # the phases finished before the timeout are kept


def test_the_in_process_timeout_is_not_swallowed_by_code_that_tolerates_errors():
    """A trial whose code catches ``Exception`` where the alarm strikes (trimesh's mesh.split fallback does)
    still stops at its timeout."""
    from pregrasp_cli.phases import plan_batch as PB

    def run(state, job, report):
        report({"partial": job})
        try:
            time.sleep(2.0)
        except Exception:  # noqa: BLE001 - what the test is about
            pass
        return {"result": "finished"}

    got = []
    PB._run_here(["j"], lambda: {"run_fn": run}, (), lambda state, job, partial, reason: {"result": reason,
                 "partial": partial}, lambda job, plan: got.append(plan), 0.2)
    assert got == [{"result": "trial timeout: stopped after 0.2 s", "partial": {"partial": "j"}}]


def test_worker_timeout_kills_and_replaces_the_worker(settings):
    t0 = time.monotonic()
    got = P.run_plans([job("water_jug"), job("cd")], settings, workers=1, timeout=4.0)
    assert time.monotonic() - t0 < 60
    (_, a), (_, b) = got
    assert a["result"]["reason"].startswith("trial timeout") and a["plan"]["timed_out"]
    assert "classify" in a and a["phase"] == "plan"
    assert b["object"]["name"] == "cd"  # the next trial ran in a fresh worker


def test_summary_means_over_successful_trials():
    def plan(name, cat, ok, t):
        return {"object": {"name": name, "category_label": cat}, "result": {"success": ok, "reason": "r"},
                "timings": {"classify": 0.5, "adapt": 1.0, "slide": t, "grasp": 2 * t, "trajectory": 1.0},
                "plan": {"mode": "pregrasp", "fallbacks": [{"kind": "next_preshape"}] if not ok else []}}

    s = summarise([plan("cd", "flat", True, 1.0), plan("ruler", "flat", False, 50.0),
                   plan("tin", "cylinder", True, 3.0)])["categories"]
    assert list(s) == ["flat", "cylinder", "total"]
    assert s["flat"]["trials"] == 2 and s["flat"]["successes"] == 1
    assert s["flat"]["mean_time"] == {"pregrasp": 2.5, "grasp": 2.0, "trajectory": 1.0}
    assert s["total"]["mean_time"]["grasp"] == pytest.approx(4.0)
    assert s["total"]["fallbacks"] == {"next_preshape": 1} and s["flat"]["label"] == "O0"


def test_cli_plan_writes_files_resumes_and_skips_complete_trials(tmp_env, tmp_path):
    from pregrasp_cli.cli import cli

    out = tmp_path / "out"
    args = ["plan", str(OBJ / "cookie_tin.obj"), "-o", str(out), "--workers", "0", "--trial-timeout", "6"]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 0 or isinstance(r.exception, NoFeasiblePlan), r.output
    files = sorted(p.name for p in out.iterdir())
    assert files == ["cookie_tin-00.json", "summary.json"]
    plan = json.loads((out / "cookie_tin-00.json").read_text())
    check_control_flow(plan) if not plan["plan"]["timed_out"] else None
    assert plan["phase"] == "plan" and plan["plan"]["complete"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["categories"]["total"]["trials"] == 1
    stamp = (out / "cookie_tin-00.json").stat().st_mtime_ns
    t0 = time.monotonic()
    r = CliRunner().invoke(cli, [*args, "--resume"])
    assert time.monotonic() - t0 < 3.0
    assert (out / "cookie_tin-00.json").stat().st_mtime_ns == stamp  # skipped, not rewritten
    (out / "cookie_tin-00.json").write_text("{half a plan")
    r = CliRunner().invoke(cli, [*args, "--resume"])
    assert json.loads((out / "cookie_tin-00.json").read_text())["phase"] == "plan"  # re-run


def test_cli_plan_to_stdout_is_json_lines(tmp_env):
    from pregrasp_cli.cli import cli

    r = CliRunner().invoke(cli, ["plan", str(OBJ / "dictionary.obj"), "-o", "-", "--workers", "0",
                                                 "--max-preshapes", "1", "--trial-timeout", "4"])
    assert r.exit_code == 0 or isinstance(r.exception, NoFeasiblePlan), r.stderr
    lines = [json.loads(x) for x in r.stdout.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0]["phase"] == "plan"


@pytest.mark.slow
def test_workers_give_the_same_files_as_one_worker(settings):
    # the work budget counts physics steps, so it cuts every run at the same attempt: the bat at pose 1
    # fails its first attempt (8505 physics steps, 35 simulated s, when this test was written) and the
    # budget stops it there
    import dataclasses

    settings = dataclasses.replace(settings, config=P.PlanConfig(sim_budget=30.0, max_preshapes=2))
    jobs = [job("cookie_tin", 0), job("dictionary", 1), job("baseball_bat", 1)]
    one = P.run_plans(jobs, settings, workers=1, timeout=120)
    two = P.run_plans(jobs, settings, workers=2, timeout=120)
    here = P.run_plans(jobs, settings, workers=0)
    for (j1, a), (j2, b), (j3, c) in zip(one, two, here):
        assert j1 == j2 == j3
        assert strip(a) == strip(b) == strip(c)
        info = a["plan"]
        assert sum(x["physics_steps"] for x in info["attempts"]) <= info["physics_steps"]
    bat = one[2][1]["plan"]
    assert [f["kind"] for f in bat["fallbacks"]] == ["budget"] and len(bat["attempts"]) == 1
    assert bat["physics_steps"] * P.TIME_STEP > 30.0


def _env(tmp_env):
    return {**os.environ, **{k: str(v) for k, v in tmp_env.items()}}


@pytest.mark.slow
def test_ctrl_c_leaves_no_partial_file(tmp_env, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "pregrasp_cli", "plan", "-o", str(out), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env(tmp_env),
                            start_new_session=True)
    time.sleep(12)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    leftovers = [p.name for p in out.iterdir() if not p.name.endswith(".json")] if out.exists() else []
    assert leftovers == []
    for p in out.glob("*.json") if out.exists() else []:
        assert json.loads(p.read_text())["phase"] == "plan"


@pytest.mark.slow
def test_shell_pipe_gives_the_plan_of_plan(tmp_env, tmp_path):
    """classify | adapt - | slide - | grasp - == attempt 0 of `plan` (same pose and seed), through a real pipe."""
    mesh = OBJ / "stapler.obj"
    pipe = (f"pregrasp classify {mesh} --seed 0 | pregrasp adapt - --pose-index 0 | pregrasp slide - "
            f"| pregrasp grasp - > {tmp_path / 'chain.json'}")
    env = {**_env(tmp_env), "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"}
    subprocess.run(["bash", "-c", pipe], env=env, capture_output=True, text=True, timeout=600)
    chain = json.loads((tmp_path / "chain.json").read_text())
    out = tmp_path / "out"
    subprocess.run([sys.executable, "-m", "pregrasp_cli", "plan", str(mesh), "-o", str(out), "--seed", "0",
                    "--workers", "1", "--trial-timeout", "0"], env=env, capture_output=True, timeout=600)
    plan = json.loads((out / "stapler-00.json").read_text())
    assert strip(chain["classify"]) == strip(plan["classify"])
    restarts = plan["plan"]["restarts"]
    if not restarts:
        assert strip(chain["adapt"]) == strip(plan["adapt"])
    else:  # the plan's adapt is its last round's: adapted where the round before left the object
        assert restarts[0]["object_pose"] == chain["slide"]["object_pose_final"]  # the chain's slide is round 0's
        assert restarts[-1]["object_pose"] == plan["adapt"]["pose_initial"]
    first = plan["plan"]["attempts"][0]
    assert first["kind"] == "initial"
    assert first["sections_sha256"]["slide"] == P.section_digest(chain["slide"])
    if first["slide"]["success"]:
        assert first["sections_sha256"]["grasp"] == P.section_digest(chain["grasp"])
    if not plan["plan"]["fallbacks"]:
        assert strip(chain["slide"]) == strip(plan["slide"]) and strip(chain["grasp"]) == strip(plan["grasp"])


def test_cli_plan_render_writes_a_picture_beside_each_plan(tmp_env, tmp_path):
    from PIL import Image

    from pregrasp_cli.cli import cli

    out = tmp_path / "out"
    r = CliRunner().invoke(cli, ["plan", str(OBJ / "stapler.obj"), "-o", str(out), "--workers", "0",
                                 "--trial-timeout", "6", "--render"])
    assert r.exit_code == 0 or isinstance(r.exception, NoFeasiblePlan), r.output
    picture = out / "stapler-00.png"
    assert picture.is_file()
    with Image.open(picture) as im:
        assert im.size[1] == 240 and im.size[0] >= 320  # a strip of 320 x 240 keyframes
        lo, hi = im.convert("L").getextrema()
        assert hi - lo > 50  # not blank


def test_only_a_performed_upright_slide_that_gained_qm_restarts():
    def s_plan(success=False, waypoints=1, upright=True, qm=-0.02, qm0=-0.2, already=False):
        s = {"waypoints": [{}] * waypoints, "performed_trial": 3, "trials": [{"index": 3, "upright": upright}],
             "qm": qm, "qm_initial": qm0, "already_in_region": already}
        return {"slide": s, "result": {"success": success}}

    assert P._restartable(s_plan())
    assert not P._restartable(s_plan(success=True))
    assert not P._restartable(s_plan(already=True))
    assert not P._restartable(s_plan(waypoints=0))  # nothing performed: the object did not move
    assert not P._restartable(s_plan(upright=False))  # toppled
    assert not P._restartable(s_plan(qm=-0.195))  # no nearer to F than where it started
    assert P._restartable(s_plan(qm=-0.19))


def test_a_restarts_trajectory_runs_through_its_push_and_records_where_the_object_rests(state):
    """plan_trajectory with a restart slide before an already-in-F slide: home -> the restart's push,
    the push, its end -> grasp, lift; every segment between pushes records the object's resting pose."""
    from pregrasp_cli.model import JointState
    from pregrasp_cli.phases.adapt import adapt_plan
    from pregrasp_cli.phases.classify import classify_plan
    from pregrasp_cli.phases.context import open_world, trial_from_plan
    from pregrasp_cli.verify.replay import _object_rule

    trial = P._trial(state, job("dictionary"))
    adapted = adapt_plan(classify_plan(trial, state["classifier"]), "t", state["store"], pose_index=0)
    cand = next(c for c in adapted["adapt"]["candidates"] if c["collision_free"])
    trial = trial_from_plan(adapted, "t")
    goal = JointState.from_dict(cand["joints"]).as_map()
    back = dict(goal)
    with open_world(trial) as world:
        for n in world.arm_joint_names[1:3]:
            back[n] -= 0.15  # the arm a little way back from the contact
        p0 = adapted["object"]["pose_initial"]
        p1 = copy.deepcopy(p0)  # where the restart's push left the object (here: where it was)
        push = {"object_pose_initial": p0, "object_pose_final": p1,
                "waypoints": [{"joints": JointState.from_map(back).to_dict()},
                              {"joints": JointState.from_map(goal).to_dict()}]}
        slide = {"object_pose_initial": p1, "object_pose_final": p1, "waypoints": [], "already_in_region": True}
        grasp = {"joints": cand["joints"], "object_pose": p1}
        section, ok, why = P.plan_trajectory(world, trial, slide, grasp, seed=3, restart_slides=(push,))
    names = [s["name"] for s in section["segments"]]
    assert names == ["home->restart-slide-0", "restart-slide-0", "restart-slide-0->grasp", "grasp->lift"], names
    assert ok, why
    assert section["segments"][0]["object_pose"] == p0 and section["segments"][2]["object_pose"] == p1
    assert "object_pose" not in section["segments"][1] and "object_pose" not in section["segments"][3]
    assert _object_rule("restart-slide-0") == "ignored" and _object_rule("restart-slide-0->grasp", True) == "recorded"


class _NoSlideSucceeds:
    """The store with every slide's C_M asking finger contact over more than the whole path: no slide
    trial can succeed, so the best by Qm is performed (a real push) and the plan must restart."""

    def __init__(self, store):
        self._store = store

    def __getattr__(self, name):
        return getattr(self._store, name)

    @staticmethod
    def _strict(m):
        return dataclasses.replace(m, constraints=dataclasses.replace(m.constraints, min_contact_fraction=1.01))

    def get(self, kind, name):
        e = self._store.get(kind, name)
        return self._strict(e) if kind == "manipulation" else e

    def manipulations(self, category):
        return [self._strict(m) for m in self._store.manipulations(category)]


def test_a_slide_that_misses_its_constraints_restarts_from_where_it_left_the_object(state):
    """A4 step 3 end to end on the CD: the performed push leaves the CD in F (only its contact constraint
    fails), the plan adapts again there and grasps it without another slide; the plan keeps the push,
    starts from the initial pose and verifies (the restart's push replayed, the trajectory through it)."""
    from pregrasp_cli.verify import verify_plan

    trial = P._trial(state, job("cd"))
    config = P.PlanConfig(max_preshapes=1, max_manipulations=1, max_targets=1)
    plan = P.plan_trial(trial, state["classifier"], _NoSlideSucceeds(state["store"]), config, source="t")
    info = plan["plan"]
    first = info["attempts"][0]
    assert not first["success"] and "performed the best by Qm" in first["slide"]["reason"], first
    assert info["fallbacks"][0]["kind"] == "restart" and info["attempts"][1]["kind"] == "restart"
    assert info["attempts"][1]["restart"] == 1 and info["attempts"][1]["slide"]["already_in_region"]
    assert plan["result"]["success"], plan["result"]["reason"]
    assert "1 restart(s)" in plan["result"]["reason"]
    (restart,) = info["restarts"]
    assert plan["object"]["pose_index"] == 0  # the trial's pose, not the restart's
    assert restart["slide"]["object_pose_initial"] == plan["object"]["pose_initial"]
    assert plan["slide"]["object_pose_initial"] == restart["object_pose"] == restart["slide"]["object_pose_final"]
    names = [s["name"] for s in plan["trajectory"]["segments"]]
    assert names[:2] == ["home->restart-slide-0", "restart-slide-0"] and names[-1] == "grasp->lift", names
    report = verify_plan(plan, "restarted.json")
    assert report["passed"], [c for c in report["checks"] if c["status"] == "fail"]
    replay = next(c for c in report["checks"] if c["name"] == "slide.replay")
    assert replay["value"]["restarts"] == 1 and replay["value"]["restart_position_error"] < 1e-9
