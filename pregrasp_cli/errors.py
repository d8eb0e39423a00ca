"""The exception hierarchy of pregrasp.

Every error a user can cause is a :class:`PregraspError`. It carries the file
and the field it is about, so that the CLI can print one line
``Error: <file>: <field>: <what is wrong>`` and exit with :attr:`exit_code`.
"""

from __future__ import annotations

from pathlib import Path

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_USAGE = 2
EXIT_INFEASIBLE = 3


class PregraspError(Exception):
    """Base class: a message plus the file and field it concerns."""

    exit_code = EXIT_ERROR

    def __init__(self, message: str, *, file: str | Path | None = None, field: str | None = None):
        super().__init__(message)
        self.message = message
        self.file = None if file is None else str(file)
        self.field = field

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.field) if p]
        return ": ".join([*parts, self.message])


class InputError(PregraspError):
    """A mesh, sidecar, scene or plan file that cannot be used as given."""


class SchemaError(InputError):
    """A plan or database written by a newer pregrasp, or of an unknown schema."""


class TemplateError(InputError):
    """A template YAML entry or template database that is invalid."""


class HandError(InputError):
    """A hand description (URDF + spec) that is missing or inconsistent."""


class SimulationError(PregraspError):
    """pybullet refused a body or a query, or the simulation diverged."""


class NoFeasiblePlan(PregraspError):
    """The run was correct but found no feasible plan (exit code 3)."""

    exit_code = EXIT_INFEASIBLE
