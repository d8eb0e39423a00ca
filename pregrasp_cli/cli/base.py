"""The click group, shared helpers and state of the command line.

The ``cli`` package is the only place that imports click and the only one that prints.
"""

from __future__ import annotations

import json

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


def emit_json(data) -> None:
    """Write one JSON document to stdout (data only)."""
    click.echo(json.dumps(data, sort_keys=True, indent=2, allow_nan=False))
