"""The rich console on stderr and progress bars that fall silent with --quiet or without a TTY.

stdout carries data only; everything meant for people goes through :func:`get_console`.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

_state = {"quiet": False}


def set_quiet(quiet: bool) -> None:
    _state["quiet"] = bool(quiet)


def is_interactive() -> bool:
    """True when messages for people should be shown: not --quiet and stderr is a terminal."""
    return not _state["quiet"] and sys.stderr.isatty()


def get_console() -> Console:
    """A Console on stderr, quiet when not interactive."""
    return Console(stderr=True, quiet=not is_interactive(), highlight=False)


def error_console() -> Console:
    """A Console on stderr for error lines: always shown, never styled."""
    return Console(stderr=True, highlight=False, soft_wrap=True, no_color=True)


@contextlib.contextmanager
def progress(description: str, total: int) -> Iterator[callable]:
    """A progress bar on stderr; yields ``advance(n=1)``. Silent when not interactive."""
    if not is_interactive():
        yield lambda n=1: None
        return
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=get_console(),
        transient=True,
    ) as bar:
        task = bar.add_task(description, total=total)
        yield lambda n=1: bar.advance(task, n)
