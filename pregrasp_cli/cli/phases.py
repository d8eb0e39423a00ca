"""The phase commands: classify, adapt, slide, grasp."""

from __future__ import annotations

from pathlib import Path

import click

from pregrasp_cli.cli.base import Number, checked_output, cli, plan_target
from pregrasp_cli.console import get_console


# --------------------------------------------------------------------------------------------
# classify: phase 1 (pregrasp_cli.phases.classify, pregrasp_cli.classifier)
# --------------------------------------------------------------------------------------------


@cli.command("classify")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("-o", "--output", callback=checked_output, default="-", show_default=True,
              help="A file (one object), a folder (one <object>.classify.json per object) or - for stdout "
                   "(JSON Lines when there are several objects).")
@click.option("--scene", "scene_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Scene YAML (default: the bundled table scene).")
@click.option("--hand", default=None, help="Hand name or spec path (default: the scene's hand).")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True,
              help="Seed of the classifier's training (and of the plan).")
@click.option("--category", "force_category", default=None,
              help="Force this category instead of the predicted one (misclassification experiment).")
@click.option("--mass", type=float, default=None, help="Mass in kg for every object (overrides sidecars).")
@click.option("--db", "db_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Template database file (default: $PREGRASP_DB, else created from the shipped templates).")
def classify_cmd(paths, output, scene_path, hand, seed, force_category, mass, db_path) -> None:
    """Classify meshes (MESH or DIR...) into categories; write one classify plan per object."""
    from pregrasp_cli import assets, constants, planio
    from pregrasp_cli.classifier import load_classifier
    from pregrasp_cli.console import progress
    from pregrasp_cli.phases.classify import check_category, classify_plan
    from pregrasp_cli.phases.context import make_trial
    from pregrasp_cli.store import TemplateStore

    scene_file = scene_path or constants.DEFAULT_SCENE
    scene = assets.load_scene(scene_file)
    objects = assets.discover_objects(paths, mass=mass)
    with TemplateStore.open(db_path) as store:
        model = load_classifier(store, seed)
    if force_category is not None:
        check_category(model, force_category)
    out = str(output)
    to_folder = out != "-" and (len(objects) > 1 or Path(out).is_dir() or out.endswith(("/", "\\")))
    if to_folder and (Path(out).is_file() or (not Path(out).is_dir() and Path(out).suffix.lower() == ".json")):
        raise click.UsageError(f"-o {out}: {len(objects)} objects need a folder (or -), not a file")
    plans = []
    with progress("classify", len(objects)) as advance:
        for obj in objects:
            trial = make_trial(obj, scene, scene_path=scene_file, hand=hand, seed=seed)
            plan = classify_plan(trial, model, force_category=force_category)
            if to_folder:
                planio.write_plan(plan, Path(out) / f"{obj.name}.classify.json")
            plans.append(plan)
            advance()
    if out == "-":
        if len(plans) == 1:
            planio.write_plan(plans[0], "-")
        else:
            planio.write_plans_stdout(plans)
    elif not to_folder:
        planio.write_plan(plans[0], out)
    from rich.table import Table

    table = Table(title=f"classify (model: {model.source}, {len(model.examples)} examples, seed {seed})")
    for column in ("object", "category", "p", "label"):
        table.add_column(column)
    for plan in plans:
        c = plan["classify"]
        mark = " (forced)" if c["forced"] else ""
        table.add_row(plan["object"]["name"], c["category"] + mark, f"{c['probabilities'][c['predicted']]:.2f}",
                      plan["object"]["category_label"] or "")
    get_console().print(table)


# --------------------------------------------------------------------------------------------
# adapt: phase 2 of the method (pregrasp_cli.phases.adapt)
# --------------------------------------------------------------------------------------------


@cli.command("adapt")
@click.argument("plan_path", metavar="CLASSIFY.json|-")
@click.option("--scene", "scene_path", type=click.Path(dir_okay=False), default=None,
              help="Scene YAML replacing the plan's scene.")
@click.option("--pose", default=None, help="Initial object pose x,y,yaw (m, m, rad) on the table.")
@click.option("--pose-index", type=click.IntRange(min=0), default=None,
              help="Take the K-th seeded reachable placement of the scene.")
@click.option("--top-k", type=click.IntRange(min=1), default=4, show_default=True,
              help="Candidates adapted fully after the ranking.")
@click.option("--qp-threshold", type=Number(0, 1), default=0.6, show_default=True,
              help="Pass mark as a fraction of the maximum Qp.")
@click.option("--db", "db_path", type=click.Path(dir_okay=False), default=None, help="Template database file.")
@click.option("-o", "--output", callback=checked_output, default="-", show_default=True,
              help="Output plan file, a folder (<object>-<pose>.<phase>.json in it) or - for stdout.")
def adapt_command(plan_path, scene_path, pose, pose_index, top_k, qp_threshold, db_path, output) -> None:
    """Starting poses, finger adaptation and Qp for a classified object (writes phase `adapt`)."""
    from pregrasp_cli.errors import NoFeasiblePlan
    from pregrasp_cli.phases.adapt import AdaptConfig, adapt_plan
    from pregrasp_cli.planio import read_plan, write_plan
    from pregrasp_cli.qp import QpWeights
    from pregrasp_cli.store import TemplateStore

    if pose is not None and pose_index is not None:
        raise click.UsageError("give --pose or --pose-index, not both")
    config = AdaptConfig(top_k=top_k, weights=QpWeights(threshold_fraction=qp_threshold))
    source = "<stdin>" if plan_path == "-" else plan_path
    plan = read_plan(plan_path, phases=("classify", "adapt", "plan"))
    with TemplateStore.open(db_path) as store:
        out = adapt_plan(plan, source, store, scene_path=scene_path, pose=pose, pose_index=pose_index, config=config)
    output = plan_target(output, out, "adapt")
    write_plan(out, output)
    n = out["adapt"]["counts"]
    get_console().print(f"adapt: {n['candidates']} candidates, {n['reachable']} reachable, {n['adapted']} adapted, "
                        f"{n['passed']} passed")
    if not out["result"]["success"]:
        raise NoFeasiblePlan(out["result"]["reason"], file=None if output == "-" else output)


# --------------------------------------------------------------------------------------------
# slide: phase 3 (pregrasp_cli.phases.slide)
# --------------------------------------------------------------------------------------------


@cli.command("slide")
@click.argument("plan_path", metavar="ADAPT.json|-", type=click.Path(path_type=Path, allow_dash=True))
@click.option("-o", "--output", callback=checked_output, default="-", show_default=True,
              help="Output plan file, a folder (<object>-<pose>.<phase>.json in it) or - for stdout.")
@click.option("--db", "db_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Template database file (default: $PREGRASP_DB, else created from the shipped templates).")
def slide_cmd(plan_path, output, db_path) -> None:
    """Slide the object into its final region F (reads an adapt plan, writes phase `slide`)."""
    from pregrasp_cli import planio
    from pregrasp_cli.phases.context import open_world, trial_from_plan
    from pregrasp_cli.phases.slide import slide_plan
    from pregrasp_cli.store import TemplateStore

    source = "<stdin>" if str(plan_path) == "-" else str(plan_path)
    plan = planio.read_plan(plan_path, phases=("adapt",))
    trial = trial_from_plan(plan, source)
    with TemplateStore.open(db_path) as store, open_world(trial) as world, open_world(trial) as physics:
        out = slide_plan(plan, world, physics, store, source=source)
    output = plan_target(output, out, "slide")
    planio.write_plan(out, output)
    s = out["slide"]
    get_console().print(f"slide: {out['result']['reason']} (contact {s['contact_fraction']:.0%}, "
                        f"{len(s['trials'])} targets)", markup=False)
    if not out["result"]["success"]:
        from pregrasp_cli.errors import NoFeasiblePlan

        raise NoFeasiblePlan(out["result"]["reason"], file=None if output == "-" else output)


# --------------------------------------------------------------------------------------------
# grasp: phase 4 of the method (pregrasp_cli.phases.grasp) and the direct-grasp baseline
# --------------------------------------------------------------------------------------------


def _finish_grasp(out, output, summary: str) -> None:
    """Write the grasp plan, say how it went on stderr, and exit 3 when no grasp was found."""
    from pregrasp_cli.errors import NoFeasiblePlan
    from pregrasp_cli.planio import write_plan

    output = plan_target(output, out, "grasp")
    write_plan(out, output)
    get_console().print(f"{summary}; {out['timings']['grasp']:.2f} s")
    if not out["result"]["success"]:
        raise NoFeasiblePlan(out["result"]["reason"], file=None if output == "-" else output)


def _mesh_grasp_plan(mesh_path, scene_path, seed, hand=None):
    """The trial and a fresh grasp plan for a mesh given on the command line (``--direct``, ``--strategy``
    with its ``hand``)."""
    from pregrasp_cli import assets, constants
    from pregrasp_cli.phases.context import make_trial, new_trial_plan

    scene_file = scene_path or constants.DEFAULT_SCENE
    trial = make_trial(assets.load_object(mesh_path), assets.load_scene(scene_file), scene_path=scene_file,
                       seed=seed or 0, hand=hand)
    return trial, new_trial_plan(trial, "grasp")


@cli.command("grasp")
@click.argument("plan_path", metavar="SLIDE.json|-|CLASSIFY.json|MESH")
@click.option("--direct", is_flag=True,
              help="Context-free baseline (method.md A9): every grasp type in seeded random order at --pose.")
@click.option("--pose", default=None, help="With --direct: object pose x,y,yaw (m, m, rad) on the table.")
@click.option("--time-cap", type=Number(min=0, min_open=True), default=20.0, show_default=True,
              help="With --direct: seconds per grasp type.")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=None,
              help="Seed (default: the plan's seed, 0 for a mesh).")
@click.option("--scene", "scene_path", type=click.Path(dir_okay=False), default=None,
              help="With --direct and a mesh: scene YAML (default: the bundled table scene).")
@click.option("--db", "db_path", type=click.Path(dir_okay=False), default=None, help="Template database file.")
@click.option("-o", "--output", callback=checked_output, default="-", show_default=True,
              help="Output plan file, a folder (<object>-<pose>.<phase>.json in it) or - for stdout.")
@click.option("--hand", "hand_name", default=None, help="Hand for --strategy (three-digit).")
@click.option("--strategy", default=None,
              help="Wren-Fisher strategy (e.g. precision-proximal) planned with --hand at the slide's final pose "
                   "(or at --pose on a mesh).")
def grasp_command(plan_path, direct, pose, time_cap, seed, scene_path, db_path, output, hand_name,
                  strategy) -> None:
    """Final grasp with G_F after a slide (writes phase `grasp`); --direct: the context-free baseline."""
    from pregrasp_cli import assets
    from pregrasp_cli.phases.context import open_world, trial_from_plan
    from pregrasp_cli.phases.grasp import direct_plan, grasp_plan
    from pregrasp_cli.phases.poses import parse_pose, pose_on_table
    from pregrasp_cli.planio import read_plan
    from pregrasp_cli.store import TemplateStore

    source = "<stdin>" if plan_path == "-" else plan_path
    if hand_name is not None and strategy is None:
        raise click.UsageError("--hand needs --strategy (without it, the grasp is planned with the plan's hand)")
    if strategy is not None:
        from pregrasp_cli import hands
        from pregrasp_cli.model import Pose
        from pregrasp_cli.phases.grasp import metric_mu, strategy_plan

        if direct:
            raise click.UsageError("--strategy and --direct exclude each other")
        spec = hands.load_hand(hand_name or "three-digit")
        if plan_path != "-" and assets.is_mesh_file(Path(plan_path)):
            if pose is None:
                raise click.UsageError("--strategy on a mesh needs --pose x,y,yaw")
            # the plan's robot is the strategy's hand, and the object starts at --pose: the plan replays
            trial, plan = _mesh_grasp_plan(plan_path, scene_path, seed, hand=hand_name or "three-digit")
            object_pose = pose_on_table(trial.obj, trial.scene, pose)
            plan["object"].update(pose_initial=object_pose.to_dict(), pose_index=None)
        else:
            plan = read_plan(plan_path, phases=("slide", "grasp", "plan"))
            trial = trial_from_plan(plan, source)
            object_pose = Pose.from_dict((plan.get("slide") or {}).get("object_pose_final"), file=source,
                                         where="slide.object_pose_final")
        out = strategy_plan(plan, trial.obj, object_pose, spec, strategy, table_height=trial.scene.table.height,
                            mu=metric_mu(trial))
        _finish_grasp(out, output, f"grasp (strategy {strategy}, {spec.name}): {out['grasp']['reason']}")
        return
    if not direct:
        if pose is not None:
            raise click.UsageError("--pose needs --direct (the context planner grasps where the slide left the object)")
        plan = read_plan(plan_path, phases=("slide", "grasp", "plan"))
        trial = trial_from_plan(plan, source)
        with TemplateStore.open(db_path) as store, open_world(trial) as world:
            out = grasp_plan(plan, source, world, store, trial, seed=seed)
    else:
        if pose is None:
            raise click.UsageError("--direct needs --pose x,y,yaw")
        xyz = parse_pose(pose)  # before the mesh is loaded: a bad --pose fails at once
        is_mesh = plan_path != "-" and assets.is_mesh_file(Path(plan_path))
        if is_mesh:
            trial, plan = _mesh_grasp_plan(plan_path, scene_path, seed)
        else:
            plan = read_plan(plan_path)
            trial = trial_from_plan(plan, source)
        object_pose = pose_on_table(trial.obj, trial.scene, xyz)
        plan["object"].update(pose_initial=object_pose.to_dict(), pose_index=None)  # --pose: no placement
        with TemplateStore.open(db_path) as store, open_world(trial) as world:
            out = direct_plan(plan, world, store, trial, object_pose,
                              seed=int(plan.get("seed", 0) if seed is None else seed), time_cap=time_cap)
    g = out["grasp"]
    _finish_grasp(out, output, f"grasp ({g['mode']}): {g['reason']}; type {g.get('grasp_type')}, "
                               f"{sum(t['samples'] for t in g['tried'])} samples")
