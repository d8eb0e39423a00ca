"""Looking at plans: render (and verify)."""

from __future__ import annotations

from pathlib import Path

import click

from pregrasp_cli.cli.base import cli
from pregrasp_cli.console import error_console, get_console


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
