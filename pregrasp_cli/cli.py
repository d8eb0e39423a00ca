"""The command line: parse, call the library, format.

This is the only module that imports click and the only one that prints. Every
:class:`~pregrasp_cli.errors.PregraspError` becomes one line ``Error: ...`` on stderr and its
exit code; a traceback is shown only with ``--debug``.
"""

from __future__ import annotations

import json
import sys
import traceback
from pathlib import Path

import click

from pregrasp_cli import __version__
from pregrasp_cli.console import error_console, get_console, set_quiet
from pregrasp_cli.errors import EXIT_ERROR, EXIT_USAGE, PregraspError

_state = {"debug": False}

CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


@click.group(context_settings=CONTEXT_SETTINGS)
@click.version_option(__version__, "--version", prog_name="pregrasp")
@click.option("--debug", is_flag=True, help="Show tracebacks for errors.")
@click.option("-q", "--quiet", is_flag=True, help="No progress or tables on stderr.")
def cli(debug: bool, quiet: bool) -> None:
    """Plan how a robot arm with a multi-fingered hand acquires objects lying on a table.

    Phases: classify -> adapt -> slide -> grasp; `plan` runs them all.
    """
    _state["debug"] = debug
    set_quiet(quiet)


def emit_json(data) -> None:
    """Write one JSON document to stdout (data only)."""
    click.echo(json.dumps(data, sort_keys=True, indent=2, allow_nan=False))


# --------------------------------------------------------------------------------------------
# classify: phase 1 (pregrasp_cli.phases.classify, pregrasp_cli.classifier)
# --------------------------------------------------------------------------------------------


@cli.command("classify")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("-o", "--output", default="-", show_default=True,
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
# command registration lives below; each command is thin and calls into the library.
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# hands {list,show}: the bundled hands and users' hand specs (pregrasp_cli.hands)
# --------------------------------------------------------------------------------------------


@cli.group("hands")
def hands_group() -> None:
    """The hands pregrasp can plan for: bundled ones by name, your own by the path of a spec YAML."""


@hands_group.command("list")
def hands_list() -> None:
    """List the bundled hands (JSON on stdout, a table on stderr)."""
    from rich.table import Table

    from pregrasp_cli import hands

    rows = []
    for name in hands.list_hands():
        spec = hands.load_hand(name)
        rows.append({"name": name, "joints": len(hands.joint_limits(spec)), "fingers": len(spec.fingers),
                     "description": spec.description})
    table = Table("hand", "joints", "fingers", "description")
    for r in rows:
        table.add_row(r["name"], str(r["joints"]), str(r["fingers"]), r["description"])
    get_console().print(table)
    emit_json(rows)


@hands_group.command("show")
@click.argument("name")
def hands_show(name: str) -> None:
    """Show one hand: joints with limits, fingers, couplings (NAME is a bundled hand or a spec path)."""
    from pregrasp_cli import hands

    emit_json(hands.describe_hand(hands.load_hand(name)))


# --------------------------------------------------------------------------------------------
# templates {list,show,import,export,validate}: the template database (pregrasp_cli.store)
# --------------------------------------------------------------------------------------------


@cli.group("templates")
@click.option(
    "--db",
    "db_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Template database file (default: $PREGRASP_DB, else created from the shipped templates).",
)
@click.pass_context
def templates_group(ctx: click.Context, db_path: Path | None) -> None:
    """List, show, import, export and validate template entries (YAML) and the database."""
    ctx.obj = {"db": db_path}


def _open_store(ctx: click.Context):
    from pregrasp_cli.store import TemplateStore

    return TemplateStore.open(ctx.obj["db"])


@templates_group.command("list")
@click.pass_context
def templates_list(ctx: click.Context) -> None:
    """Categories with their number of entries per kind (JSON on stdout, a table on stderr)."""
    from rich.table import Table

    from pregrasp_cli.model import ENTRY_KINDS

    with _open_store(ctx) as store:
        counts = store.counts()
        rows = [
            {"name": c.name, "description": c.description, "counts": counts.get(c.name, {})}
            for c in store.categories()
        ]
        path = str(store.path)
    kinds = [k for k in ENTRY_KINDS if k != "category"]
    table = Table(title=f"templates in {path}")
    table.add_column("category")
    for kind in kinds:
        table.add_column(kind, justify="right")
    for row in rows:
        table.add_row(row["name"], *(str(row["counts"].get(k, 0)) for k in kinds))
    get_console().print(table)
    emit_json({"database": path, "categories": rows})


@templates_group.command("show")
@click.argument("category")
@click.argument("entry", required=False)
@click.pass_context
def templates_show(ctx: click.Context, category: str, entry: str | None) -> None:
    """The YAML of ENTRY of CATEGORY, or a summary of CATEGORY, on stdout."""
    from pregrasp_cli.errors import TemplateError
    from pregrasp_cli.templates_io import dump_yaml

    with _open_store(ctx) as store:
        cat = store.category(category)
        entries = store.entries(category=category)
        path = str(store.path)
    if entry is None:
        summary = {
            "category": cat.name,
            "description": cat.description,
            "preshapes": list(cat.preshapes),
            "manipulations": list(cat.manipulations),
        }
        for kind in ("grasp_type", "example_object"):  # the entries stored in this category's folder
            summary[f"{kind}s"] = [e.name for e in entries if e.kind == kind]
        click.echo(dump_yaml(summary), nl=False)
        return
    match = [e for e in entries if e.name == entry and e.kind != "category"] or [
        e for e in entries if e.name == entry
    ]
    if not match:
        known = ", ".join(e.name for e in entries if e.kind != "category")
        raise TemplateError(f"no entry {entry!r} in category {category!r} (known: {known})", file=path)
    click.echo(match[0].yaml_text, nl=False)


@templates_group.command("import")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.pass_context
def templates_import(ctx: click.Context, paths: tuple[Path, ...]) -> None:
    """Validate entry files (or folders of them) and add them to the database, all or nothing."""
    with _open_store(ctx) as store:
        report = store.import_paths(paths)
        path = str(store.path)
    get_console().print(
        f"{len(report.added)} added, {len(report.updated)} updated, {len(report.unchanged)} unchanged in {path}"
    )
    emit_json({"database": path, **report.to_dict()})


@templates_group.command("export")
@click.argument("directory", type=click.Path(file_okay=False, path_type=Path))
@click.option("--category", default=None, help="Export only this category.")
@click.pass_context
def templates_export(ctx: click.Context, directory: Path, category: str | None) -> None:
    """Write the database as DIRECTORY/<category>/<entry>.yaml (the list of files on stdout)."""
    with _open_store(ctx) as store:
        written = store.export(directory, category=category)
    get_console().print(f"{len(written)} files written to {directory}")
    emit_json({"files": [str(p) for p in written]})


@templates_group.command("validate")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.pass_context
def templates_validate(ctx: click.Context, paths: tuple[Path, ...]) -> None:
    """Check entry files (or folders); names they refer to may also come from the database."""
    from pregrasp_cli.templates_io import validate_paths

    with _open_store(ctx) as store:
        entries = validate_paths(paths, known=store.entries())
    kinds: dict[str, int] = {}
    for e in entries:
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    detail = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items()))
    get_console().print(f"{len(entries)} entries valid ({detail})")


# --------------------------------------------------------------------------------------------
# adapt: phase 2 of the method (pregrasp_cli.phases.adapt)
# --------------------------------------------------------------------------------------------


@cli.command("adapt")
@click.argument("plan_path", metavar="CLASSIFY.json|-")
@click.option("--scene", "scene_path", type=click.Path(dir_okay=False), default=None,
              help="Scene YAML replacing the plan's scene.")
@click.option("--pose", default=None, help="Initial object pose x,y,yaw (m, m, rad) on the table.")
@click.option("--pose-index", type=int, default=None, help="Take the K-th seeded reachable placement of the scene.")
@click.option("--top-k", type=int, default=4, show_default=True, help="Candidates adapted fully after the ranking.")
@click.option("--qp-threshold", type=float, default=0.6, show_default=True,
              help="Pass mark as a fraction of the maximum Qp.")
@click.option("--db", "db_path", type=click.Path(dir_okay=False), default=None, help="Template database file.")
@click.option("-o", "--output", default="-", show_default=True, help="Output plan file, or - for stdout.")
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
@click.option("-o", "--output", default="-", show_default=True, help="Output plan file, or - for stdout.")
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
    planio.write_plan(out, output)
    s = out["slide"]
    get_console().print(f"slide: {out['result']['reason']} (contact {s['contact_fraction']:.0%}, "
                        f"{len(s['trials'])} targets)", markup=False)


# --------------------------------------------------------------------------------------------
# grasp: phase 4 of the method (pregrasp_cli.phases.grasp) and the direct-grasp baseline
# --------------------------------------------------------------------------------------------


@cli.command("grasp")
@click.argument("plan_path", metavar="SLIDE.json|-|CLASSIFY.json|MESH")
@click.option("--direct", is_flag=True,
              help="Context-free baseline (method.md A9): every grasp type in seeded random order at --pose.")
@click.option("--pose", default=None, help="With --direct: object pose x,y,yaw (m, m, rad) on the table.")
@click.option("--time-cap", type=float, default=20.0, show_default=True,
              help="With --direct: seconds per grasp type.")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=None,
              help="Seed (default: the plan's seed, 0 for a mesh).")
@click.option("--scene", "scene_path", type=click.Path(dir_okay=False), default=None,
              help="With --direct and a mesh: scene YAML (default: the bundled table scene).")
@click.option("--db", "db_path", type=click.Path(dir_okay=False), default=None, help="Template database file.")
@click.option("-o", "--output", default="-", show_default=True, help="Output plan file, or - for stdout.")
def grasp_command(plan_path, direct, pose, time_cap, seed, scene_path, db_path, output) -> None:
    """Final grasp with G_F after a slide (writes phase `grasp`); --direct: the context-free baseline."""
    from pregrasp_cli import assets, constants
    from pregrasp_cli.errors import NoFeasiblePlan
    from pregrasp_cli.phases.context import envelope_sections, make_trial, open_world, trial_from_plan
    from pregrasp_cli.phases.grasp import direct_plan, grasp_plan
    from pregrasp_cli.phases.poses import parse_pose
    from pregrasp_cli.planio import new_plan, read_plan, write_plan
    from pregrasp_cli.store import TemplateStore

    source = "<stdin>" if plan_path == "-" else plan_path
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
        x, y, yaw = parse_pose(pose)
        is_mesh = plan_path != "-" and assets.is_mesh_file(Path(plan_path))
        if is_mesh:
            scene = assets.load_scene(scene_path or constants.DEFAULT_SCENE)
            trial = make_trial(assets.load_object(plan_path), scene, scene_path=scene_path or constants.DEFAULT_SCENE,
                               seed=seed or 0)
            s = envelope_sections(trial)
            plan = new_plan("grasp", seed=trial.seed, inputs=s["inputs"], robot=s["robot"],
                            environment=s["environment"], obj=s["object"])
            plan["scene"] = s["scene"]
        else:
            plan = read_plan(plan_path)
            trial = trial_from_plan(plan, source)
        object_pose = assets.object_pose_on_table(trial.obj, trial.scene, x, y, yaw)
        plan["object"]["pose_initial"] = object_pose.to_dict()
        with TemplateStore.open(db_path) as store, open_world(trial) as world:
            out = direct_plan(plan, world, store, trial, object_pose,
                              seed=int(plan.get("seed", 0) if seed is None else seed), time_cap=time_cap)
    write_plan(out, output)
    g = out["grasp"]
    get_console().print(f"grasp ({g['mode']}): {g['reason']}; type {g.get('grasp_type')}, "
                        f"{sum(t['samples'] for t in g['tried'])} samples, {out['timings']['grasp']:.2f} s")
    if not out["result"]["success"]:
        raise NoFeasiblePlan(out["result"]["reason"], file=None if output == "-" else output)


# --------------------------------------------------------------------------------------------
# render: pictures of plans (pregrasp_cli.render)
# --------------------------------------------------------------------------------------------


@cli.command("render")
@click.argument("path", metavar="PLAN.json|DIR", type=click.Path(path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="out.png (keyframe strip) or out.gif (animation); for a folder, the contact sheet (PNG). "
                   "Default: PLAN.png beside the plan, DIR/contact_sheet.png for a folder.")
@click.option("--size", default="320x240", show_default=True,
              help="WIDTHxHEIGHT of one frame (of one tile for a contact sheet).")
def render_cmd(path, output, size) -> None:
    """Render a plan headless (keyframes PNG or GIF), or a folder of plans as a contact sheet."""
    import time

    from pregrasp_cli import render
    from pregrasp_cli.planio import read_plan

    wh = render.parse_size(size)
    t0 = time.perf_counter()
    if path.is_dir():
        out = output or path / "contact_sheet.png"
        if out.suffix.lower() != ".png":
            raise click.UsageError("a contact sheet is a PNG: give -o sheet.png")
        entries = render.render_contact_sheet(render.plan_files(path), out, wh)
        ok = sum(e.success for e in entries)
        for e in entries:
            if e.error:
                error_console().print(f"Warning: {e.path}: {e.error}", markup=False)
        get_console().print(f"render: {len(entries)} plans ({ok} succeeded) -> {out} "
                            f"({time.perf_counter() - t0:.1f} s)", markup=False)
        return
    out = output or path.with_suffix(".png")
    plan = read_plan(path)
    render.render_plan(plan, out, wh, source=str(path))
    get_console().print(f"render: {out} ({time.perf_counter() - t0:.1f} s)", markup=False)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``pregrasp`` console script."""
    args = sys.argv[1:] if argv is None else argv
    _state["debug"] = "--debug" in args
    try:
        cli.main(args=args, prog_name="pregrasp", standalone_mode=False)
    except click.exceptions.Abort:
        error_console().print("Aborted.")
        sys.exit(130)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code if exc.exit_code else EXIT_USAGE)
    except KeyboardInterrupt:
        error_console().print("Interrupted.")
        sys.exit(130)
    except PregraspError as exc:
        if _state["debug"]:
            traceback.print_exc()
        error_console().print(f"Error: {exc}", markup=False)
        sys.exit(exc.exit_code)
    except Exception as exc:  # a bug: still one line unless --debug
        if _state["debug"]:
            traceback.print_exc()
        error_console().print(
            f"Error: internal error: {exc.__class__.__name__}: {exc} (run with --debug for the traceback)",
            markup=False,
        )
        sys.exit(EXIT_ERROR)
    sys.exit(0)
