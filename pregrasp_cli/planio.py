"""Plan JSON files: the envelope of conventions.md, schema versions, atomic writes, ``-``.

A plan is a plain ``dict`` that follows the envelope; phases add their own section
(``classify``, ``adapt``, ``slide``, ``grasp``, ``trajectory``). Files are written with sorted
keys and ``allow_nan=False`` through a temporary file and a rename, so that a reader never sees
half a plan and an interrupted run leaves nothing behind.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from pregrasp_cli import __version__
from pregrasp_cli.constants import PLAN_SCHEMA, PLAN_SCHEMA_VERSION, UNITS
from pregrasp_cli.errors import InputError, SchemaError

PHASES = ("classify", "adapt", "slide", "grasp", "plan")
SECTIONS = ("classify", "adapt", "slide", "grasp", "trajectory")
TIMING_KEYS = ("classify", "adapt", "slide", "grasp", "trajectory")

#: Migrations from version N to N + 1, keyed by N. Each takes and returns a plan dict.
MIGRATIONS: dict[int, Callable[[dict], dict]] = {}


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def input_ref(path: str | Path | None, sha256: str | None = None) -> dict[str, Any] | None:
    """``{"path", "sha256"}`` for one input file (hashing it unless given)."""
    if path is None:
        return None
    path = str(path)
    if sha256 is None and path != "-" and os.path.isfile(path):
        sha256 = sha256_file(path)
    return {"path": path, "sha256": sha256}


def new_plan(
    phase: str,
    *,
    seed: int,
    inputs: dict[str, Any],
    robot: dict[str, Any],
    environment: dict[str, Any],
    obj: dict[str, Any],
) -> dict[str, Any]:
    """A fresh plan envelope (conventions.md); ``result`` starts as not yet successful."""
    if phase not in PHASES:
        raise ValueError(f"unknown phase {phase!r}")
    return {
        "schema": PLAN_SCHEMA,
        "schema_version": PLAN_SCHEMA_VERSION,
        "phase": phase,
        "generator": f"pregrasp {__version__}",
        "seed": int(seed),
        "units": dict(UNITS),
        "inputs": inputs,
        "robot": robot,
        "environment": environment,
        "object": obj,
        "timings": {},
        "result": {"success": False, "reason": "not run"},
    }


def advance(plan: dict[str, Any], phase: str) -> dict[str, Any]:
    """A copy of ``plan`` relabelled as the output of ``phase`` (sections of earlier phases kept)."""
    out = json.loads(json.dumps(plan))
    out["phase"] = phase
    out["generator"] = f"pregrasp {__version__}"
    return out


def dumps(plan: dict[str, Any]) -> str:
    """Canonical JSON text: sorted keys, no NaN, two-space indent, trailing newline."""
    try:
        return json.dumps(plan, sort_keys=True, allow_nan=False, indent=2) + "\n"
    except ValueError as exc:  # NaN or inf slipped in: a bug upstream, never write it
        raise InputError(f"plan holds a value JSON cannot represent ({exc})", field="plan") from None


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_plan(plan: dict[str, Any], path: str | Path) -> None:
    """Write one plan to ``path`` atomically, or to stdout for ``-``."""
    text = dumps(plan)
    if str(path) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        write_text_atomic(path, text)


def write_plans_stdout(plans: Iterable[dict[str, Any]]) -> None:
    """Several plans to stdout as JSON Lines (one compact object per line)."""
    for plan in plans:
        sys.stdout.write(json.dumps(plan, sort_keys=True, allow_nan=False) + "\n")
    sys.stdout.flush()


#: The fields of a plan that the phases and ``verify`` read, and what each must be (JSON Schema,
#: checked by :func:`check_fields` on every plan read): a hand-edited or damaged plan fails with the
#: field's path in the file instead of deep inside a phase. Fields not named here are not checked.
_NUMBER = {"type": "number"}
#: A plan's quaternions are unit ones (conventions.md); the writers' are within 1e-15 of it.
UNIT_TOLERANCE = 1e-6
_POSE = {"type": "object", "required": ["position"], "properties": {
    "position": {"type": "array", "items": _NUMBER, "minItems": 3, "maxItems": 3},
    "quat_xyzw": {"type": "array", "items": _NUMBER, "minItems": 4, "maxItems": 4, "unitNorm": UNIT_TOLERANCE},
    "frame_id": {"type": "string"}}}
_POSITIVE = {"type": "number", "exclusiveMinimum": 0}
FIELDS_SCHEMA = {
    "type": "object",
    "properties": {
        "phase": {"enum": list(PHASES)},
        "seed": {"type": "integer", "minimum": 0, "maximum": 2**32 - 1},
        "object": {"type": "object", "properties": {
            "name": {"type": "string"}, "mesh": {"type": "string"}, "mass": _POSITIVE, "friction": _POSITIVE,
            "sha256": {"type": ["string", "null"]}, "pose_index": {"type": ["integer", "null"], "minimum": 0},
            "pose_initial": dict(_POSE, type=["object", "null"]),  # (properties apply to objects only)
            "pose_current": dict(_POSE, type=["object", "null"])}},
        "environment": {"type": "object", "properties": {
            "friction": {"type": "object", "properties": {"hand_object": _POSITIVE, "object_table": _POSITIVE}}}},
        "robot": {"type": "object", "properties": {"hand": {"type": "string"}, "urdf": {"type": "string"}}},
        "scene": {"type": "object"},
        "adapt": {"type": "object", "properties": {"candidates": {"type": "array", "items": {
            "type": "object", "properties": {"reachable": {"type": "boolean"},
                                             "joints": {"type": ["object", "null"]}}}}}},
        "slide": {"type": "object", "properties": {"object_pose_final": _POSE, "waypoints": {"type": "array", "items": {
            "type": "object", "properties": {"hand_pose": _POSE, "hand_pose_commanded": _POSE,
                                             "object_pose": _POSE}}}}},
        "grasp": {"type": "object", "properties": {"hand_pose": dict(_POSE, type=["object", "null"]),
                                                   "object_pose": dict(_POSE, type=["object", "null"])}},
        "trajectory": {"type": "object"},
    },
}


def _field_path(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def check_fields(data: dict[str, Any], source: str) -> None:
    """Refuse a plan whose fields in :data:`FIELDS_SCHEMA` have the wrong type or range (InputError
    naming the file and the field's path, e.g. ``object.mass``)."""
    errors = sorted(_validator().iter_errors(data), key=lambda e: (list(map(str, e.absolute_path)), e.message))
    if errors:
        e = errors[0]
        message = e.message if len(e.message) <= 120 else e.message[:117] + "..."
        raise InputError(message, file=source, field=_field_path(e.absolute_path) or None)


@functools.lru_cache(maxsize=1)
def _validator():
    from jsonschema import Draft202012Validator, ValidationError, validators  # 75 ms to import: when a plan is read

    def unit_norm(validator, tolerance, instance, schema):
        if validator.is_type(instance, "array") and all(validator.is_type(v, "number") for v in instance):
            norm = math.sqrt(sum(float(v) * float(v) for v in instance))
            if abs(norm - 1.0) > tolerance:
                yield ValidationError(f"must be a unit quaternion (its norm is {norm:.6g})")
    checker = validators.extend(Draft202012Validator, {"unitNorm": unit_norm})
    return checker(FIELDS_SCHEMA)


def check_plan(data: Any, source: str, *, phases: Iterable[str] | None = None) -> dict[str, Any]:
    """Validate the envelope, refuse newer versions, migrate older ones; return the plan."""
    if not isinstance(data, dict):
        raise InputError("expected a JSON object", file=source)
    if data.get("schema") != PLAN_SCHEMA:
        raise SchemaError(f"not a pregrasp plan (expected {PLAN_SCHEMA!r})", file=source, field="schema")
    version = data.get("schema_version")
    if not isinstance(version, int) or isinstance(version, bool):
        raise SchemaError("expected an integer", file=source, field="schema_version")
    if version > PLAN_SCHEMA_VERSION:
        raise SchemaError(
            f"written by a newer pregrasp (schema version {version}, this one reads up to "
            f"{PLAN_SCHEMA_VERSION}); upgrade pregrasp",
            file=source,
            field="schema_version",
        )
    while version < PLAN_SCHEMA_VERSION:
        if version not in MIGRATIONS:
            raise SchemaError(f"no migration from schema version {version}", file=source, field="schema_version")
        data = MIGRATIONS[version](data)
        version += 1
        data["schema_version"] = version
    for key in ("phase", "seed", "object", "environment", "robot"):
        if key not in data:
            raise InputError("missing required field", file=source, field=key)
    if phases is not None and data["phase"] not in tuple(phases):
        raise InputError(
            f"is {data['phase']!r}, expected one of {', '.join(phases)}", file=source, field="phase"
        )
    check_fields(data, source)
    return data


def read_plan(path: str | Path, *, phases: Iterable[str] | None = None) -> dict[str, Any]:
    """Read one plan from a file or ``-`` (stdin); a clear InputError names file and field."""
    data, source = load_json(path)
    return check_plan(data, source, phases=phases)


def load_json(path: str | Path) -> tuple[Any, str]:
    """The JSON value of a file or ``-`` (stdin) and the name errors give it (``<stdin>`` for ``-``),
    by :func:`parse_json`; InputError when the file is missing or unreadable."""
    source = "<stdin>" if str(path) == "-" else str(path)
    try:
        text = sys.stdin.read() if str(path) == "-" else Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such file", file=source) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read ({exc.__class__.__name__})", file=source) from None
    return parse_json(text, source), source


def parse_json(text: str, source: str) -> Any:
    """The JSON value of a plan's text; InputError naming ``source`` when it is empty, not JSON, or
    holds NaN or Infinity (plans are written without them, ``allow_nan=False``)."""
    if not text.strip():
        raise InputError("empty input, expected a plan JSON object", file=source)
    try:
        return json.loads(text, parse_constant=_no_constant, parse_float=_finite_float)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})", file=source) from None
    except ValueError as exc:
        raise InputError(f"not valid JSON ({exc})", file=source) from None


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):  # 1e999: JSON's grammar allows it, its value is no number
        raise ValueError(f"{text} is not a finite number")
    return value


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def plan_files(folder: str | Path) -> list[Path]:
    """``*.json`` files in ``folder`` (sorted) whose top-level ``schema`` is a pregrasp plan."""
    return [p for p, data, _ in scan_folder(folder) if data is not None]


def scan_folder(folder: str | Path):
    """``(path, plan, None)`` for each plan file of ``folder`` (as :func:`plan_files`, parsed once) and
    ``(path, None, why)`` for each ``*.json`` file that could not be read as JSON at all (a truncated or
    empty plan is one of these, not a non-plan), in file order; other JSON files are left out. A
    generator: one parsed plan is held at a time."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError("not a folder", file=str(folder))
    for p in sorted(folder.glob("*.json")):
        try:
            data, _ = load_json(p)
        except InputError as exc:
            yield p, None, exc.message
            continue
        if isinstance(data, dict) and data.get("schema") == PLAN_SCHEMA:
            yield p, data, None
