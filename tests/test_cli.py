"""The command-line contract: help everywhere, --version, JSON on stdout, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import click
import pytest
from click.testing import CliRunner

from pregrasp_cli import __version__
from pregrasp_cli.cli import cli


def all_commands(group: click.Group, prefix=()):
    for name, cmd in sorted(group.commands.items()):
        yield (*prefix, name), cmd
        if isinstance(cmd, click.Group):
            yield from all_commands(cmd, (*prefix, name))


@pytest.mark.parametrize("path, cmd", list(all_commands(cli)), ids=lambda v: " ".join(v) if isinstance(v, tuple) else "")
def test_every_command_has_help_text(path, cmd):
    assert cmd.help and cmd.help.strip(), f"pregrasp {' '.join(path)} has no help text"
    result = CliRunner().invoke(cli, [*path, "-h"])
    assert result.exit_code == 0
    assert "Usage:" in result.output


def run(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "pregrasp_cli", *args], capture_output=True, text=True,
                          input=stdin, timeout=120)


def test_version_and_usage_error_exit_codes():
    out = run("--version")
    assert out.returncode == 0 and __version__ in out.stdout
    bad = run("no-such-command")
    assert bad.returncode == 2 and bad.stdout == ""


def test_hands_list_and_show_print_json_only():
    listed = run("hands", "list")
    assert listed.returncode == 0
    names = [h["name"] for h in json.loads(listed.stdout)]
    assert names == ["five-finger", "three-digit"]
    shown = run("hands", "show", "three-digit")
    data = json.loads(shown.stdout)
    assert len(data["fingers"]) == 3 and shown.stderr == ""


def test_unknown_hand_is_a_one_line_error_without_traceback():
    out = run("hands", "show", "no-such-hand")
    assert out.returncode == 1 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: hand: no bundled hand or hand spec file named 'no-such-hand'")
    assert "Traceback" not in out.stderr
