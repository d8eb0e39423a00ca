"""Looking at plans: render (and verify)."""

from __future__ import annotations

from pathlib import Path

import click

from pregrasp_cli.cli.base import checked_output, cli
from pregrasp_cli.console import error_console, get_console


# --------------------------------------------------------------------------------------------
# render: pictures of plans (pregrasp_cli.render)
# --------------------------------------------------------------------------------------------


@cli.command("render")
@click.argument("path", metavar="PLAN.json|DIR", type=click.Path(path_type=Path))
@click.option("-o", "--output", callback=checked_output, type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="out.png (keyframe strip) or out.gif (animation); for a folder, the contact sheet (PNG). "
                   "Default: PLAN.png beside the plan, DIR/contact_sheet.png for a folder.")
@click.option("--size", default="320x240", show_default=True,
              help="WIDTHxHEIGHT of one frame (of one tile for a contact sheet).")
def render_cmd(path, output, size) -> None:
    """Render a plan headless (keyframes PNG or GIF), or a folder of plans as a contact sheet."""
    import time

    from pregrasp_cli import render
    from pregrasp_cli.planio import plan_files, read_plan

    wh = render.parse_size(size)
    t0 = time.perf_counter()
    if path.is_dir():
        out = output or path / "contact_sheet.png"
        if out.suffix.lower() != ".png":
            raise click.UsageError("a contact sheet is a PNG: give -o sheet.png")
        plans = plan_files(path)
        if not plans:
            from pregrasp_cli.errors import InputError

            raise InputError("folder holds no pregrasp plan files (*.json) to render", file=path)
        entries = render.render_contact_sheet(plans, out, wh)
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


# --------------------------------------------------------------------------------------------
# verify: re-check plans from their files alone (pregrasp_cli.verify)
# --------------------------------------------------------------------------------------------


@cli.command("verify")
@click.argument("path", metavar="PLAN.json|DIR|-", type=click.Path(path_type=Path, allow_dash=True))
@click.option("--db", "db_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Template database for the grasp type of the lift test (default: $PREGRASP_DB, else the shipped one).")
@click.option("--strict", is_flag=True, help="Count skipped checks (sections the plan lacks) as failures.")
def verify_cmd(path, db_path, strict) -> None:
    """Replay a plan (or every plan in DIR) and check it; JSON report on stdout, exit 1 if a check fails."""
    from pregrasp_cli.cli.base import emit_json
    from pregrasp_cli.errors import PregraspError
    from pregrasp_cli.store import TemplateStore
    from pregrasp_cli.verify import verify_path

    with TemplateStore.open(db_path) as store:
        report = verify_path(path, store=store, strict=strict)
    emit_json(report)
    reports = report.get("plans", [report])
    for r in reports:
        marks = ", ".join(f"{c['name']} {c['status']}" for c in r["checks"])
        get_console().print(f"verify: {r['plan']}: {'passed' if r['passed'] else 'FAILED'} ({marks})", markup=False)
    if not report["passed"]:
        failed = [f"{r['plan']}: " + ", ".join(c["name"] for c in r["checks"] if c["status"] == "fail" or
                                                 (strict and c["status"] == "skipped"))
                  for r in reports if not r["passed"]]
        raise PregraspError(f"{len(failed)} of {len(reports)} plans failed verification ({'; '.join(failed)[:300]})",
                            field="verify")
