"""Template entries as YAML files: read, validate, cross-check and write (conventions.md "Templates").

One file holds one entry: a mapping ``{kind: <kind>, ...fields}`` whose fields parse with
``ENTRY_KINDS[kind].from_dict``. The *canonical text* of an entry is the YAML dump of
``{"kind": kind, **record.to_dict()}`` (block mappings, lists of scalars in flow style, no key
sorting); its content hash is the sha256 of that text. Shipped files are canonical, so that
import followed by export reproduces them byte for byte.

``kind`` at the top of a file is the entry kind (a grasp type's power/precision class is
``grasp_kind``).

This module knows nothing about the database (see :mod:`pregrasp_cli.store`).
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from pregrasp_cli.errors import InputError, TemplateError
from pregrasp_cli.model import ENTRY_KINDS, Record

#: the file that holds a category entry inside its folder
CATEGORY_FILE = "category.yaml"
YAML_SUFFIXES = (".yaml", ".yml")
#: entry names become file names on export
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")

#: (kind, field) -> kind of the entries that field names
REFERENCES: dict[str, dict[str, str]] = {
    "category": {"preshapes": "preshape", "manipulations": "manipulation"},
    "preshape": {
        "category": "category",
        "grasp_types": "grasp_type",
        "manipulations": "manipulation",
        "example_object": "example_object",
    },
    "manipulation": {"category": "category", "grasp_types": "grasp_type"},
    "grasp_type": {"category": "category", "final_regions": "manipulation"},
    "example_object": {"category": "category"},
}


#: entry kind -> {record field: key in the file}, for record fields that clash with ``kind``


# ---------------------------------------------------------------------------------------------
# canonical YAML
# ---------------------------------------------------------------------------------------------


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """Safe loader that also reads ``1e-3`` as a float (YAML 1.1 wants ``1.0e-3``)."""


class _Dumper(yaml.SafeDumper):
    """Pure-Python safe dumper (identical output everywhere): flow style for lists of scalars."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


_FLOAT_E = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")
for _cls in (_Loader, _Dumper):  # the dumper quotes strings that the loader would read as floats
    _cls.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_E, list("-+0123456789"))
del _cls


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(not isinstance(v, dict | list | tuple) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _represent_list)
_Dumper.add_representer(tuple, _represent_list)


def dump_yaml(data: Mapping[str, Any]) -> str:
    """The canonical YAML text of a mapping (stable: same data, same bytes)."""
    return yaml.dump(
        dict(data), Dumper=_Dumper, sort_keys=False, default_flow_style=False, allow_unicode=True, width=100
    )


def load_yaml(text: str, *, file: str | Path | None = None) -> Any:
    """Parse YAML text; a syntax error becomes a TemplateError with the line number."""
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise TemplateError(f"invalid YAML: {problem}", file=file, field=where) from None


def content_hash(text: str) -> str:
    """sha256 (hex) of the canonical YAML text."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


# ---------------------------------------------------------------------------------------------
# entries
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Entry:
    """One template entry.

    ``source`` says where it came from: the file path it was read from, or ``db:<path>`` for a row
    of a database. ``yaml_text`` is the canonical text and ``content_hash`` its sha256.
    """

    kind: str
    name: str
    category: str
    record: Record
    yaml_text: str
    content_hash: str
    source: str

    @property
    def key(self) -> tuple[str, str]:
        return (self.kind, self.name)

    @property
    def label(self) -> str:
        return f"{self.kind} {self.name}"

    @property
    def file_name(self) -> str:
        """The file name of this entry inside its category folder on export."""
        return CATEGORY_FILE if self.kind == "category" else f"{self.name}.yaml"


def entry_mapping(kind: str, record: Record) -> dict[str, Any]:
    """The mapping stored in a file: ``kind`` first, then the record's fields."""
    return {"kind": kind, **record.to_dict()}


def make_entry(kind: str, record: Record, source: str = "") -> Entry:
    """Wrap a model record as an Entry with its canonical text and hash."""
    if ENTRY_KINDS.get(kind) is not type(record):
        raise TemplateError(f"a {type(record).__name__} is not a {kind} entry", file=source or None, field="kind")
    text = dump_yaml(entry_mapping(kind, record))
    category = record.name if kind == "category" else record.category
    return Entry(kind, record.name, category, record, text, content_hash(text), source)


def parse_entry(data: Any, *, source: str) -> Entry:
    """Validate one parsed file mapping and return its Entry; errors name file, entry and field."""
    if not isinstance(data, dict):
        raise TemplateError(f"expected a mapping with a 'kind', got {data!r:.60}", file=source)
    kind = data.get("kind")
    raw_name = data.get("name")
    label = f"{kind} {raw_name}" if isinstance(raw_name, str) else str(kind)
    if kind is None:
        raise TemplateError("missing required field", file=source, field="kind")
    if kind not in ENTRY_KINDS:
        raise TemplateError(
            f"unknown kind {kind!r} (expected one of {', '.join(ENTRY_KINDS)})", file=source, field="kind"
        )
    fields = {key: value for key, value in data.items() if key != "kind"}
    try:
        record = ENTRY_KINDS[kind].from_dict(fields, file=source)
    except InputError as exc:
        name = exc.field
        field = f"{label}: {name}" if name else label
        raise TemplateError(exc.message, file=source, field=field) from None
    if not NAME_PATTERN.match(record.name):
        raise TemplateError(
            "must start with a letter or digit and hold only letters, digits, '_', '-', '.'",
            file=source,
            field=f"{label}: name",
        )
    if kind != "category" and record.name == Path(CATEGORY_FILE).stem:
        raise TemplateError(f"'{record.name}' is reserved for category files", file=source, field=f"{label}: name")
    return make_entry(kind, record, source)


def parse_entry_text(text: str, *, source: str) -> Entry:
    """Parse and validate the YAML text of one entry."""
    return parse_entry(load_yaml(text, file=source), source=source)


def load_entry_file(path: str | Path) -> Entry:
    """Read one entry file; a category file must sit in the folder named after its category."""
    path_str = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise TemplateError(f"cannot read: {exc.__class__.__name__}: {exc}", file=path_str) from None
    entry = parse_entry_text(text, source=path_str)
    folder = Path(path).resolve().parent.name
    if entry.kind == "category" and entry.name != folder:
        raise TemplateError(
            f"category {entry.name!r} must live in a folder named {entry.name!r}, not {folder!r}",
            file=path_str,
            field=f"{entry.label}: name",
        )
    return entry


def iter_entry_files(paths: Iterable[str | Path]) -> list[Path]:
    """Files named by ``paths``: files as given, folders searched recursively; sorted, no repeats."""
    found: dict[Path, Path] = {}
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            subs = [sub for sub in path.rglob("*")
                    if sub.is_file() and sub.suffix in YAML_SUFFIXES and not sub.name.startswith(".")]
            if not subs:
                raise TemplateError(f"folder holds no template entries ({', '.join(YAML_SUFFIXES)} files)",
                                    file=str(path))
            for sub in subs:
                found.setdefault(sub.resolve(), sub)
        elif path.is_file():
            found.setdefault(path.resolve(), path)
        else:
            raise TemplateError("no such file or folder", file=str(path))
    return [found[k] for k in sorted(found, key=lambda p: str(p))]


# ---------------------------------------------------------------------------------------------
# cross references
# ---------------------------------------------------------------------------------------------


def _names(value: Any) -> tuple[str, ...]:
    if value is None:
        return ()
    return (value,) if isinstance(value, str) else tuple(value)


def check_references(entries: Iterable[Entry]) -> None:
    """Check that every name an entry refers to exists, across the whole set of entries.

    Also checks that a category lists only its own preshapes and manipulations, and that no two
    entries of one category would share a file name on export.
    """
    entries = list(entries)
    index = {e.key: e for e in entries}
    files: dict[tuple[str, str], Entry] = {}
    for entry in entries:
        for field, target_kind in REFERENCES[entry.kind].items():
            for i, name in enumerate(_names(getattr(entry.record, field))):
                where = field if isinstance(getattr(entry.record, field), str) else f"{field}[{i}]"
                target = index.get((target_kind, name))
                if target is None:
                    raise TemplateError(
                        f"no {target_kind} named {name!r}", file=entry.source, field=f"{entry.label}: {where}"
                    )
                if entry.kind == "category" and target.category != entry.name:
                    raise TemplateError(
                        f"{target_kind} {name!r} belongs to category {target.category!r}",
                        file=entry.source,
                        field=f"{entry.label}: {where}",
                    )
        slot = (entry.category, entry.file_name)
        other = files.setdefault(slot, entry)
        if other is not entry:
            raise TemplateError(
                f"{other.label} ({other.source}) has the same name in category {entry.category!r}; "
                "names must be unique within a category",
                file=entry.source,
                field=f"{entry.label}: name",
            )


def load_paths(paths: Iterable[str | Path]) -> list[Entry]:
    """Load every entry file under ``paths`` (files or folders, recursive, sorted); no two may
    define the same (kind, name). References are not checked (see :func:`validate_paths`)."""
    entries: list[Entry] = []
    seen: dict[tuple[str, str], Entry] = {}
    for path in iter_entry_files(paths):
        entry = load_entry_file(path)
        if entry.key in seen:
            raise TemplateError(
                f"{entry.label} is also defined in {seen[entry.key].source}",
                file=entry.source,
                field=f"{entry.label}: name",
            )
        seen[entry.key] = entry
        entries.append(entry)
    return entries


def validate_paths(paths: Iterable[str | Path], known: Iterable[Entry] = ()) -> list[Entry]:
    """Load and validate every entry file under ``paths`` (files or folders, recursive, sorted).

    References resolve against the files themselves plus ``known`` (e.g. a database's entries;
    the files win where both hold the same kind and name). Raises TemplateError naming the file,
    the entry and the field of the first problem.
    """
    entries = load_paths(paths)
    merged = {e.key: e for e in known}
    merged.update({e.key: e for e in entries})
    check_references(merged.values())
    check_hands(entries)
    return entries


def check_hands(entries: Iterable[Entry]) -> None:
    """The joint configurations (``joints``, ``joints_open``, ``joints_closed``) of every entry whose
    ``hand`` is a bundled hand or a hand spec file (as given, or beside the entry's file) name joints
    of that hand within their URDF limits. Any other ``hand`` is taken for a user hand's name (the
    planner matches templates to a hand by its spec's name) and left unchecked. Raises TemplateError
    naming the file, entry and field."""
    from pregrasp_cli import hands
    from pregrasp_cli.errors import HandError

    limits: dict[str, dict[str, tuple[float, float]]] = {}
    for entry in entries:
        hand = getattr(entry.record, "hand", None)
        if not isinstance(hand, str):
            continue
        beside = Path(entry.source).parent / hand if entry.source else None
        ref = str(beside) if beside is not None and beside.is_file() else hand
        if ref not in hands.list_hands() and not Path(ref).is_file():
            continue  # a user hand's name
        if ref not in limits:
            try:
                limits[ref] = hands.joint_limits(hands.load_hand(ref))
            except HandError as exc:
                raise TemplateError(exc.message, file=entry.source, field=f"{entry.label}: hand") from None
        for field in ("joints", "joints_open", "joints_closed"):
            state = getattr(entry.record, field, None)
            where = f"{entry.label}: {field}"
            for name, q in zip(getattr(state, "names", ()), getattr(state, "positions", ())):
                if name not in limits[ref]:
                    raise TemplateError(f"{name!r} is not a joint of hand {hand!r}", file=entry.source, field=where)
                lo, hi = limits[ref][name]
                if not lo - 1e-6 <= q <= hi + 1e-6:
                    raise TemplateError(f"{name} = {q:g} rad lies outside the hand's limits [{lo:g}, {hi:g}]",
                                        file=entry.source, field=where)


# ---------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------


def _write_text_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_entries(entries: Iterable[Entry], directory: str | Path) -> list[Path]:
    """Write entries as ``directory/<category>/<name>.yaml`` (category entries as ``category.yaml``).

    Each file is written atomically and holds the entry's canonical text. Returns the paths, sorted.
    """
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise TemplateError("exists and is not a folder", file=str(directory))
    written = []
    for entry in entries:
        path = directory / entry.category / entry.file_name
        try:
            _write_text_atomic(path, entry.yaml_text)
        except OSError as exc:
            raise TemplateError(f"cannot write: {exc.strerror or exc}", file=str(path)) from None
        written.append(path)
    return sorted(written)
