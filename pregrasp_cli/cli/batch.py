"""Batch commands: plan (and bench)."""

from __future__ import annotations

from pathlib import Path

import click

from pregrasp_cli.cli.base import cli, emit_json
from pregrasp_cli.console import get_console


# --------------------------------------------------------------------------------------------
# plan: every phase for a batch of objects
# --------------------------------------------------------------------------------------------


@cli.command("plan")
@click.argument("paths", nargs=-1, type=click.Path(path_type=Path))
@click.option("-o", "--output", default="outputs", show_default=True,
              help="Folder for one <object>.json plan per object (and pose), or - for JSON Lines on stdout.")
@click.option("--scene", "scene_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Scene YAML (default: the bundled table scene).")
@click.option("--hand", default=None, help="Hand name or spec path (default: the scene's hand).")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True, help="Seed of the whole run.")
@click.option("--category", "force_category", default=None, help="Force this category for every object.")
@click.option("--mass", type=float, default=None, help="Mass in kg for every object (overrides sidecars).")
@click.option("--db", "db_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Template database file (default: $PREGRASP_DB, else created from the shipped templates).")
def plan_cmd(paths, output, scene_path, hand, seed, force_category, mass, db_path) -> None:
    """Plan the objects (MESH or DIR...; default: the bundled test objects) on a scene.

    Writes one plan per object with every phase that ran, and prints a summary (JSON on stdout, a
    table on stderr).
    """
    from rich.table import Table

    from pregrasp_cli import assets, constants, planio
    from pregrasp_cli.classifier import load_classifier
    from pregrasp_cli.console import progress
    from pregrasp_cli.phases.classify import check_category
    from pregrasp_cli.phases.plan import jobs_for, run_plans, summarise
    from pregrasp_cli.store import TemplateStore

    scene_file = scene_path or constants.DEFAULT_SCENE
    scene = assets.load_scene(scene_file)
    objects = assets.discover_objects(paths or [constants.BUNDLED_OBJECTS], mass=mass)
    with TemplateStore.open(db_path) as store:
        model = load_classifier(store, seed)
    if force_category is not None:
        check_category(model, force_category)
    out = str(output)
    if out != "-" and Path(out).exists() and not Path(out).is_dir():
        raise click.UsageError(f"-o {out}: expected a folder or -, and this is a file")
    jobs = jobs_for(objects, None)
    plans = []
    with progress("plan", len(jobs)) as advance:
        for job, plan in run_plans(jobs, scene, classifier=model, scene_path=str(scene_file), hand=hand,
                                   seed=seed, force_category=force_category):
            if out != "-":
                planio.write_plan(plan, Path(out) / f"{job.stem}.json")
            plans.append(plan)
            advance()
    summary = summarise(plans)
    if out == "-":
        planio.write_plans_stdout(plans)
    else:
        emit_json(summary)
    table = Table(title=f"plan: phases run {', '.join(summary['phases_run'])}")
    for column in ("category", "objects", "trials", "successes"):
        table.add_column(column)
    for name, r in summary["categories"].items():
        table.add_row(name, ", ".join(r["objects"]), str(r["trials"]), str(r["successes"]))
    get_console().print(table)
