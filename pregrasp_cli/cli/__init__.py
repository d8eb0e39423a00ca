"""The command line: parse, call the library, format.

Every :class:`~pregrasp_cli.errors.PregraspError` becomes one line ``Error: ...`` on stderr and its
exit code; a traceback is shown only with ``--debug``. The commands live in the submodules, by topic.
"""

from __future__ import annotations

import sys
import traceback

import click

from pregrasp_cli.cli import admin, batch, inspection, phases  # noqa: F401  (registers the commands)
from pregrasp_cli.cli.base import STATE, cli, emit_json
from pregrasp_cli.console import error_console
from pregrasp_cli.errors import EXIT_ERROR, EXIT_USAGE, PregraspError

__all__ = ["cli", "emit_json", "main"]


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``pregrasp`` console script."""
    args = sys.argv[1:] if argv is None else argv
    STATE["debug"] = "--debug" in args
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
        if STATE["debug"]:
            traceback.print_exc()
        error_console().print(f"Error: {exc}", markup=False)
        sys.exit(exc.exit_code)
    except Exception as exc:  # a bug: still one line unless --debug
        if STATE["debug"]:
            traceback.print_exc()
        error_console().print(
            f"Error: internal error: {exc.__class__.__name__}: {exc} (run with --debug for the traceback)",
            markup=False,
        )
        sys.exit(EXIT_ERROR)
    sys.exit(0)
