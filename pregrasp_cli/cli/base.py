"""The click group, shared helpers and state of the command line.

The ``cli`` package is the only place that imports click and the only one that prints.
"""

from __future__ import annotations

import json
import math

import click

from pregrasp_cli import __version__
from pregrasp_cli.console import set_quiet

STATE = {"debug": False}

CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


@click.group(context_settings=CONTEXT_SETTINGS)
@click.version_option(__version__, "--version", prog_name="pregrasp")
@click.option("--debug", is_flag=True, help="Show tracebacks for errors.")
@click.option("-q", "--quiet", is_flag=True, help="No progress or tables on stderr.")
def cli(debug: bool, quiet: bool) -> None:
    """Plan how a robot arm with a multi-fingered hand acquires objects lying on a table.

    Phases: classify -> adapt -> slide -> grasp; `plan` runs them all.
    """
    STATE["debug"] = debug
    set_quiet(quiet)


class Number(click.FloatRange):
    """A finite number in a range (click's FloatRange lets NaN through its bounds)."""

    name = "number"

    def convert(self, value, param, ctx):
        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return rv


def emit_json(data) -> None:
    """Write one JSON document to stdout (data only)."""
    click.echo(json.dumps(data, sort_keys=True, indent=2, allow_nan=False))


def _blocking_file(path) -> str | None:
    """The first folder on the way to ``path`` that exists as a file (so nothing can be written there)."""
    from pathlib import Path

    as_folder = str(path).endswith(("/", "\\"))  # "notes.json/" names a folder, which Path() drops
    for parent in [*reversed(Path(path).parents), *([Path(path)] if as_folder else [])]:
        if parent.exists() and not parent.is_dir():
            return str(parent)
    return None


def checked_output(ctx, param, value):
    """Callback of every ``-o``: refuse, before any work is done, an output that a file stands in the
    way of (``-o notes.txt/plan.json``): a usage error naming the option."""
    if value is not None and str(value) != "-" and (blocker := _blocking_file(value)):
        raise click.BadParameter(f"{blocker} is a file, not a folder", ctx=ctx, param=param)
    return value


def plan_target(output, plan: dict, phase: str) -> str:
    """Where a phase command writes its one plan: ``-``, the file ``output``, or, for an existing
    folder (or a path ending in ``/``), ``<object>[-<pose index>].<phase>.json`` in it (conventions.md:
    "a folder, one file per object and pose")."""
    import os

    out = str(output)
    if out == "-" or not (os.path.isdir(out) or out.endswith(("/", "\\"))):
        return out
    obj = plan.get("object") or {}
    index = obj.get("pose_index")
    stem = str(obj.get("name") or "object") + ("" if index is None else f"-{int(index):02d}")
    return os.path.join(out, f"{stem}.{phase}.json")
