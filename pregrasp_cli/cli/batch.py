"""Batch commands: plan (every phase, with fallbacks, for objects x poses) and bench (the paper's experiments)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from pregrasp_cli.cli.base import Number, checked_output, cli, emit_json
from pregrasp_cli.console import get_console
from pregrasp_cli.constants import MAX_MANIPULATIONS, MAX_PRESHAPES, MAX_RESTARTS, MAX_TARGETS, SIM_BUDGET

#: Default seconds after which a `plan` trial is stopped and recorded as failed: a guard against a
#: trial that hangs, well above what the work budget (constants.SIM_BUDGET, about two minutes here) lets
#: a trial run, since a timeout that fires makes the plan depend on the machine's speed and load.
PLAN_TRIAL_TIMEOUT = 300.0
#: Default seconds per `bench` trial (single-class: its cap + 60 s).
BENCH_TRIAL_TIMEOUT = 600.0
SINGLE_CLASS_CAP = 900.0  # s, method.md A10 / Part C 19

EXPERIMENTS = ("table2", "single-class", "misclassified")
FOLDERS = {"pregrasp": "pregrasp", "direct": "direct", "direct (class context)": "direct-context"}
METHODS = ("pregrasp", "direct")  # bench --method: "direct" is every experiment's direct-grasp baseline


def method_kind(method: str) -> str:
    """The ``--method`` choice a bench method belongs to (``pregrasp`` or ``direct``)."""
    return "direct" if method.startswith("direct") else "pregrasp"


def _workers_option(f):
    return click.option("--workers", type=click.IntRange(0, 256), default=None,
                        help="Worker processes (default: the number of cores; 0: in this process). The files do "
                             "not depend on it.")(f)


def _complete(path: Path, job, settings) -> dict | None:
    """The plan in ``path`` when it is a finished trial of this run (same seed, object, pose, mode), else None."""
    from pregrasp_cli.errors import PregraspError
    from pregrasp_cli.planio import read_plan

    if not path.is_file():
        return None
    try:
        plan = read_plan(path, phases=("plan",))
    except PregraspError:
        return None
    info, obj = plan.get("plan") or {}, plan.get("object") or {}
    if not info.get("complete") or info.get("mode") != settings.mode or plan.get("seed") != settings.seed:
        return None
    if obj.get("name") != job.name or obj.get("pose_index") not in (job.pose_index, None):
        return None
    return plan


def run_trials(jobs, settings, out_dir: Path | None, *, workers, timeout, resume=False, render=False,
               label="plan"):
    """Run ``jobs``, writing ``<stem>.json`` (and ``.png``) into ``out_dir`` as each finishes; plans in job order."""
    from pregrasp_cli import planio
    from pregrasp_cli.console import progress
    from pregrasp_cli.phases.plan import default_workers, run_plans

    workers = default_workers() if workers is None else workers
    done: dict = {}
    todo = []
    for job in jobs:
        plan = _complete(out_dir / f"{job.stem}.json", job, settings) if resume and out_dir is not None else None
        if plan is not None:
            done[job] = plan
        else:
            todo.append(job)
    console = get_console()
    if done:
        console.print(f"{label}: resuming, {len(done)} of {len(jobs)} trials already complete")

    with progress(label, len(todo)) as advance:
        def on_done(job, plan):
            if out_dir is not None:
                planio.write_plan(plan, out_dir / f"{job.stem}.json")
                if render:
                    _render(plan, out_dir / f"{job.stem}.png", console)
            advance()

        for job, plan in run_plans(todo, settings, workers=workers, timeout=timeout, on_done=on_done):
            done[job] = plan
    return [done[j] for j in jobs]


def _render(plan, path: Path, console) -> None:
    from pregrasp_cli.errors import PregraspError
    from pregrasp_cli.render import render_plan_png

    try:
        render_plan_png(plan, path, source=str(path.with_suffix(".json")))
    except PregraspError as exc:
        console.print(f"render: {path.name}: {exc}", markup=False)


def _config(sim_budget, max_targets, max_manipulations, max_preshapes, max_restarts, **extra):
    from pregrasp_cli.phases.plan import PlanConfig

    return PlanConfig(max_targets=max_targets, max_manipulations=max_manipulations, max_preshapes=max_preshapes,
                      max_restarts=max_restarts,
                      sim_budget=sim_budget, **extra)


_sim_budget_option = click.option(
    "--sim-budget", type=Number(min=0), default=SIM_BUDGET, show_default=True,
    help="Simulated seconds of physics per trial (every push and lift, 240 steps each) after which no new fallback "
         "attempt starts. Counted in steps, so a plan does not depend on the machine's speed or load (0: none).")


def _config_options(f):
    f = click.option("--max-restarts", type=int, default=MAX_RESTARTS, show_default=True,
                     help="Restarts from where the best slide by Qm left the object, when a slide misses F.")(f)
    f = click.option("--max-preshapes", type=int, default=MAX_PRESHAPES, show_default=True,
                     help="Adapted preshapes tried, best first (fallback 3).")(f)
    f = click.option("--max-manipulations", type=click.IntRange(min=1), default=MAX_MANIPULATIONS, show_default=True,
                     help="Manipulations of M_t tried per preshape (fallback 2).")(f)
    f = click.option("--max-targets", type=click.IntRange(min=1), default=MAX_TARGETS, show_default=True,
                     help="Slides per preshape and manipulation: the first and 'another target in F' (fallback 1).")(f)
    return f


# --------------------------------------------------------------------------------------------
# plan: every phase for a batch of objects
# --------------------------------------------------------------------------------------------


@cli.command("plan")
@click.argument("paths", nargs=-1, type=click.Path(path_type=Path))
@click.option("-o", "--output", callback=checked_output, default="outputs", show_default=True,
              help="Folder for one <object>-<pose>.json plan per object and pose (and summary.json), or - for "
                   "JSON Lines on stdout.")
@click.option("--scene", "scene_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Scene YAML (default: the bundled table scene).")
@click.option("--hand", default=None, help="Hand name or spec path (default: the scene's hand).")
@click.option("--poses", type=click.IntRange(min=1), default=1, show_default=True,
              help="Poses per object: the first N of the scene's seeded reachable placements (the experiment uses "
                   "18; the default is 1 so that the default run stays short: use `pregrasp bench` for the tables).")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True, help="Seed of the whole run.")
@_workers_option
@click.option("--resume", is_flag=True, help="Skip trials whose plan file in the output folder is complete.")
@click.option("--trial-timeout", type=Number(min=0), default=PLAN_TRIAL_TIMEOUT, show_default=True,
              help="Wall-clock seconds after which a trial is stopped and recorded as failed (0: none): a guard against "
                   "hangs; --sim-budget is what bounds a trial's work.")
@_sim_budget_option
@_config_options
@click.option("--category", "force_category", default=None, help="Force this category for every object.")
@click.option("--mass", type=float, default=None, help="Mass in kg for every object (overrides sidecars).")
@click.option("--render", is_flag=True, help="Write a PNG keyframe strip beside each plan.")
@click.option("--db", "db_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Template database file (default: $PREGRASP_DB, else created from the shipped templates).")
def plan_cmd(paths, output, scene_path, hand, poses, seed, workers, resume, trial_timeout, sim_budget, max_targets,
             max_manipulations, max_preshapes, max_restarts, force_category, mass, render, db_path) -> None:
    """Plan the objects (MESH or DIR...; default: the bundled test objects) on a scene, every phase.

    Writes one plan per object and pose with every phase and fallback in it, a summary (JSON on
    stdout and summary.json, a table like Table 2 on stderr). Exit code 3 when a single trial was
    planned and no feasible plan was found.
    """
    from pregrasp_cli import assets, constants, planio
    from pregrasp_cli.classifier import load_classifier
    from pregrasp_cli.errors import NoFeasiblePlan
    from pregrasp_cli.phases.classify import check_category, check_label
    from pregrasp_cli.phases.context import check_hand_templates
    from pregrasp_cli.phases.plan import PlanSettings, jobs_for, summarise
    from pregrasp_cli.store import TemplateStore

    scene_file = scene_path or constants.DEFAULT_SCENE
    scene = assets.load_scene(scene_file)
    objects = assets.discover_objects(paths or [constants.BUNDLED_OBJECTS], mass=mass)
    with TemplateStore.open(db_path) as store:
        check_hand_templates(store, scene, scene_path=scene_file, hand=hand)
        model = load_classifier(store, seed)  # trains (and caches) once before the workers start
    for obj in objects:
        check_label(model, obj)
    if force_category is not None:
        check_category(model, force_category)
    out = str(output)
    if out != "-" and Path(out).exists() and not Path(out).is_dir():
        raise click.UsageError(f"-o {out}: expected a folder or -, and this is a file")
    if resume and out == "-":
        raise click.UsageError("--resume needs an output folder")
    timeout = trial_timeout if trial_timeout and trial_timeout > 0 else None
    config = _config(sim_budget or None, max_targets, max_manipulations, max_preshapes, max_restarts)
    settings = PlanSettings(scene_path=str(scene_file), db_path=None if db_path is None else str(db_path),
                            hand=hand, seed=seed, config=config)
    jobs = jobs_for(objects, poses, scene=scene, mass=mass)
    if force_category is not None:
        import dataclasses

        jobs = [dataclasses.replace(j, force_category=force_category) for j in jobs]
    out_dir = None if out == "-" else Path(out)
    plans = run_trials(jobs, settings, out_dir, workers=workers, timeout=timeout, resume=resume, render=render)
    summary = summarise(plans)
    summary.update(seed=seed, poses=poses, trials=len(plans), scene=str(scene_file))
    if out == "-":
        planio.write_plans_stdout(plans)
    else:
        planio.write_text_atomic(out_dir / "summary.json", json.dumps(summary, sort_keys=True, indent=2) + "\n")
        emit_json(summary)
    _print_summary(summary, f"plan: {len(plans)} trials ({poses} pose(s) per object), seed {seed}")
    if len(plans) == 1 and not plans[0]["result"]["success"]:
        raise NoFeasiblePlan(plans[0]["result"]["reason"], file=None if out_dir is None else
                             str(out_dir / f"{jobs[0].stem}.json"))


def _print_summary(summary, title: str) -> None:
    from rich.table import Table

    from pregrasp_cli.phases.plan_tables import fmt_time

    table = Table(title=title)
    for column in ("category (objects)", "trials", "succ.", "pre-grasp", "grasp", "trajectory", "fallbacks"):
        table.add_column(column, justify="left" if column.startswith("category") else "right")
    for name, r in summary["categories"].items():
        t = r["mean_time"]
        table.add_row(f"{r['label']} {name} ({', '.join(r['objects'])})" if name != "total" else "total",
                      str(r["trials"]), str(r["successes"]), fmt_time(t.get("pregrasp")), fmt_time(t.get("grasp")),
                      fmt_time(t.get("trajectory")), str(sum(r["fallbacks"].values())))
    get_console().print(table)


# --------------------------------------------------------------------------------------------
# bench: the experiments of method.md A10 / A12
# --------------------------------------------------------------------------------------------


@cli.command("bench")
@click.option("--experiment", type=click.Choice([*EXPERIMENTS, "all"]), default="table2", show_default=True,
              help="table2: pre-grasp vs direct grasp; single-class: all examples in one class (Table 4); "
                   "misclassified: O0<->O1, O2<->O3 forced (Table 5).")
@click.option("--poses", type=click.IntRange(min=1), default=18, show_default=True, help="Reachable poses per object.")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True)
@_workers_option
@click.option("-o", "--output", "output", callback=checked_output, type=click.Path(file_okay=False, path_type=Path),
              default="bench",
              show_default=True, help="Folder for the plans (<experiment>/<method>/<object>-<pose>.json) and tables.")
@click.option("--objects", "objects_paths", type=click.Path(exists=True, path_type=Path), multiple=True,
              help="Test objects, a mesh or a folder; repeatable (default: the 8 bundled ones).")
@click.option("--method", "methods_chosen", type=click.Choice(METHODS), multiple=True,
              help="Run only this method: the pre-grasp planner or the direct baseline (Table 2's, or the "
                   "misclassified run's with the class context); repeatable (default: both).")
@click.option("--scene", "scene_path", type=click.Path(dir_okay=False, path_type=Path), default=None)
@click.option("--hand", default=None)
@click.option("--resume", is_flag=True, help="Skip trials whose plan file is complete.")
@click.option("--trial-timeout", type=Number(min=0), default=BENCH_TRIAL_TIMEOUT, show_default=True,
              help="Seconds per trial before it is stopped and recorded as failed (single-class: at least its cap).")
@_sim_budget_option
@click.option("--single-class-cap", type=Number(min=0, min_open=True), default=SINGLE_CLASS_CAP,
              show_default=True,
              help="Work budget of a single-class trial in simulated seconds, as --sim-budget (the paper caps a trial at "
                   "15 min of wall-clock; here 900 simulated s take about 5 min).")
@click.option("--direct-time-cap", type=Number(min=0, min_open=True), default=20.0, show_default=True,
              help="Seconds per grasp type of the direct baseline (the paper: 20 s).")
@_config_options
@click.option("--db", "db_path", type=click.Path(dir_okay=False, path_type=Path), default=None)
def bench_cmd(experiment, poses, seed, workers, output, objects_paths, methods_chosen, scene_path, hand, resume,
              trial_timeout, sim_budget,
              single_class_cap, direct_time_cap, max_targets, max_manipulations, max_preshapes, max_restarts,
              db_path) -> None:
    """Reproduce the experiments (method.md A10, A12): the tables beside the published numbers.

    Every trial's plan is kept under the output folder, so the figures can be checked from the
    plans; the tables go to tables.json and tables.csv there (and JSON on stdout).
    """
    import dataclasses

    from pregrasp_cli import assets, constants, planio
    from pregrasp_cli.classifier import load_classifier
    from pregrasp_cli.phases.classify import check_label
    from pregrasp_cli.phases.context import check_hand_templates
    from pregrasp_cli.phases.plan import PlanSettings, experiment_table, jobs_for, table_csv
    from pregrasp_cli.store import TemplateStore

    scene_file = scene_path or constants.DEFAULT_SCENE
    scene = assets.load_scene(scene_file)
    objects = assets.discover_objects(list(objects_paths) or [constants.BUNDLED_OBJECTS])
    with TemplateStore.open(db_path) as store:
        check_hand_templates(store, scene, scene_path=scene_file, hand=hand)
        model = load_classifier(store, seed)
    for obj in objects:
        check_label(model, obj)
    timeout = trial_timeout if trial_timeout and trial_timeout > 0 else None
    base = _config(sim_budget or None, max_targets, max_manipulations, max_preshapes, max_restarts,
                   direct_time_cap=direct_time_cap)
    settings = PlanSettings(scene_path=str(scene_file), db_path=None if db_path is None else str(db_path), hand=hand,
                            seed=seed, config=base)
    runs = {  # experiment -> method -> (settings, misclassify)
        "table2": {"pregrasp": (settings, False), "direct": (dataclasses.replace(settings, mode="direct"), False)},
        "single-class": {"pregrasp": (dataclasses.replace(settings, config=dataclasses.replace(
            base, single_class=True, preshape_order="random", sim_budget=single_class_cap)), False)},
        "misclassified": {"pregrasp": (settings, True),
                          "direct (class context)": (dataclasses.replace(settings, mode="direct_context"), True)},
    }
    chosen = EXPERIMENTS if experiment == "all" else (experiment,)
    wanted = set(methods_chosen or METHODS)
    chosen = [name for name in chosen if any(method_kind(m) in wanted for m in runs[name])]
    if not chosen:
        raise click.UsageError(f"--experiment {experiment} has no {' or '.join(sorted(wanted))} method")
    tables = []
    for name in chosen:
        methods = {}
        for method, (s, swap) in runs[name].items():
            if method_kind(method) not in wanted:
                continue
            jobs = jobs_for(objects, poses, scene=scene, misclassify=swap)
            t = timeout if not s.config.single_class or timeout is None else max(timeout, single_class_cap + 60.0)
            folder = output / name / FOLDERS[method]
            methods[method] = run_trials(jobs, s, folder, workers=workers, timeout=t, resume=resume,
                                         label=f"{name} {method}")
        tables.append(experiment_table(name, methods))
        _print_table(tables[-1])
    data = {"tables": tables, "poses": poses, "seed": seed, "objects": [o.name for o in objects],
            "notes": ["times are means over successful trials (s), summed over every attempt of a trial",
                      "published successes are out of 36 per category (144 total), with 18 poses per object",
                      "misclassified 'direct (class context)': G_F of the assigned class at the initial pose (Part C "
                      "14); the context-free baseline does not depend on the class, so it equals Table 2's direct"]}
    planio.write_text_atomic(output / "tables.json", json.dumps(data, sort_keys=True, indent=2) + "\n")
    planio.write_text_atomic(output / "tables.csv", table_csv(tables))
    emit_json(data)


def _print_table(table) -> None:
    from rich.table import Table

    from pregrasp_cli.phases.plan_tables import fmt_time

    t = Table(title=f"{table['experiment']}: measured (published)")
    for column in ("objects", "method", "succ.", "pre-grasp", "grasp", "trajectory"):
        t.add_column(column, justify="left" if column in ("objects", "method") else "right")
    for r in table["rows"]:
        pub = r["published_successes"]
        succ = f"{r['successes']}/{r['trials']}" + ("" if pub is None else f" ({pub}/{r['published_trials']})")
        cells = [f"{fmt_time(r[c])} ({fmt_time(r['published_' + c])})" for c in ("pregrasp", "grasp", "trajectory")]
        who = "Total" if r["category"] == "total" else f"{r['label']} ({', '.join(r['objects'])})"
        t.add_row(who, r["method"], succ, *cells)
    get_console().print(t)
