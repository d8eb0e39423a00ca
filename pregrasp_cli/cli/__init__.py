"""The command line: parse, call the library, format.

Every :class:`~pregrasp_cli.errors.PregraspError` becomes one line ``Error: ...`` on stderr and its
exit code, and so does a usage error of click (exit 2); a traceback is shown only with ``--debug``.
The commands live in the submodules, by topic.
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

#: click >= 8.2 raises this usage error (exit 2) for a group called without a command; 8.1 printed
#: the help and exited 0 itself.
NO_ARGS_IS_HELP = getattr(click.exceptions, "NoArgsIsHelpError", ())


def usage_line(exc: click.ClickException) -> str:
    """Click's error as one line (conventions.md): its message, and for a usage error the command
    whose ``--help`` explains the usage (click prints the usage block and a blank line first)."""
    message = exc.format_message()
    ctx = getattr(exc, "ctx", None)
    if isinstance(exc, click.UsageError) and ctx is not None:
        return f"{ctx.command_path}: {message} (see '{ctx.command_path} --help')"
    return message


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
    except NO_ARGS_IS_HELP as exc:  # bare `pregrasp` / `pregrasp templates`: click shows the help
        exc.show()
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        error_console().print(f"Error: {usage_line(exc)}", markup=False)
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
