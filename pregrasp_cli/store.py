"""The template database: SQLite through SQLAlchemy 2 (the only module that imports sqlalchemy).

Tables:

- ``meta`` (key, value): ``schema_version``, and ``seeded`` once the shipped templates went in;
- ``categories`` (name, description, created);
- ``entries`` (id, kind, name, category, source, yaml_text, content_hash, created), unique on
  (kind, name). ``yaml_text`` is the canonical text of the entry (:mod:`pregrasp_cli.templates_io`)
  and ``source`` the file it was imported from.

Every write runs in one ``BEGIN IMMEDIATE`` transaction in WAL mode with a busy timeout and a few
retries, so that several processes may import into one database at once without losing rows.
"""

from __future__ import annotations

import hashlib
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import TypeVar

from sqlalchemy import (
    Column,
    Connection,
    Integer,
    MetaData,
    String,
    Table,
    Text,
    UniqueConstraint,
    create_engine,
    event,
    inspect,
    select,
)
from sqlalchemy.dialects.sqlite import insert as sqlite_insert
from sqlalchemy.exc import DBAPIError, OperationalError
from sqlalchemy.pool import NullPool

from pregrasp_cli import constants
from pregrasp_cli.errors import TemplateError
from pregrasp_cli.model import Category, ExampleObject, GraspType, Manipulation, Preshape, Record
from pregrasp_cli.templates_io import (
    Entry,
    check_references,
    load_paths,
    parse_entry_text,
    validate_paths,
    write_entries,
)

SCHEMA_VERSION = 1
DB_FILE_NAME = "templates.sqlite"
BUSY_TIMEOUT_S = 30.0
WRITE_RETRIES = 5
T = TypeVar("T")

_metadata = MetaData()
meta_table = Table(
    "meta",
    _metadata,
    Column("key", String, primary_key=True),
    Column("value", String, nullable=False),
)
categories_table = Table(
    "categories",
    _metadata,
    Column("name", String, primary_key=True),
    Column("description", Text, nullable=False),
    Column("created", String, nullable=False),
)
entries_table = Table(
    "entries",
    _metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("kind", String, nullable=False),
    Column("name", String, nullable=False),
    Column("category", String, nullable=False, index=True),
    Column("source", Text, nullable=False),
    Column("yaml_text", Text, nullable=False),
    Column("content_hash", String(64), nullable=False),
    Column("created", String, nullable=False),
    UniqueConstraint("kind", "name", name="uq_entries_kind_name"),
)


@dataclass(frozen=True)
class ImportReport:
    """What an import did: entries added, replaced with new content, or already identical."""

    added: tuple[str, ...]
    updated: tuple[str, ...]
    unchanged: tuple[str, ...]

    def to_dict(self) -> dict[str, list[str]]:
        return {"added": list(self.added), "updated": list(self.updated), "unchanged": list(self.unchanged)}


def default_path() -> Path:
    """``$PREGRASP_DB``, else ``user_data_dir()/templates.sqlite``."""
    env = os.environ.get("PREGRASP_DB")
    return Path(env) if env else constants.user_data_dir() / DB_FILE_NAME


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _is_locked(exc: DBAPIError) -> bool:
    text = str(exc.orig).lower()
    return "locked" in text or "busy" in text


class TemplateStore:
    """The template database on one SQLite file. Use :meth:`open`; close with :meth:`close`
    (or use it as a context manager)."""

    def __init__(self, path: Path, engine) -> None:
        self.path = path
        self._engine = engine
        self._parsed: dict[str, Entry] = {}  # content_hash -> parsed entry
        self._got: dict[tuple[str, str], Record] = {}  # (kind, name) -> record, while _stamp holds
        self._stamp: tuple | None = None

    # ---------------------------------------------------------------------------- opening

    @classmethod
    def open(cls, path: str | Path | None = None, *, seed: bool | None = None) -> TemplateStore:
        """Open (creating if needed) the database at ``path``.

        ``path=None`` means :func:`default_path`. ``seed`` (default: True when ``path`` is None)
        imports the shipped templates (``constants.BUNDLED_TEMPLATES``) into a database that never
        had them. A database of a newer schema is refused with a TemplateError.
        """
        if seed is None:
            seed = path is None
        db_path = Path(path) if path is not None else default_path()
        if db_path.exists() and db_path.is_dir():
            raise TemplateError("is a folder, expected a template database file", file=str(db_path))
        try:
            db_path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise TemplateError(f"cannot create the folder: {exc.strerror or exc}", file=str(db_path)) from None
        engine = create_engine(
            f"sqlite:///{db_path}", poolclass=NullPool, connect_args={"timeout": BUSY_TIMEOUT_S}
        )
        event.listen(engine, "connect", _on_connect)
        event.listen(engine, "begin", _on_begin)
        store = cls(db_path, engine)
        try:
            store._initialise(seed)
        except BaseException:
            engine.dispose()
            raise
        return store

    def _initialise(self, seed: bool) -> None:
        self._transaction(lambda conn: self._initialise_in(conn, seed))

    def _initialise_in(self, conn: Connection, seed: bool) -> None:
        if inspect(conn).has_table("meta"):
            row = conn.execute(select(meta_table.c.value).where(meta_table.c.key == "schema_version")).first()
            version = int(row[0]) if row and str(row[0]).isdigit() else None
            if version is None:
                raise TemplateError("not a pregrasp template database (no schema_version)", file=str(self.path))
            if version > SCHEMA_VERSION:
                raise TemplateError(
                    f"written by a newer pregrasp (schema_version {version}, this version reads up to "
                    f"{SCHEMA_VERSION}); upgrade pregrasp or point PREGRASP_DB at another file",
                    file=str(self.path),
                    field="schema_version",
                )
        _metadata.create_all(conn)
        _upsert_meta(conn, "schema_version", str(SCHEMA_VERSION))  # older versions: nothing to migrate yet
        if seed:
            self._seed_in(conn)

    def _seed_in(self, conn: Connection) -> None:
        """Import the shipped templates into a database that never had them, and bring a seeded
        database up to date when the shipped templates changed (a new pregrasp release).

        An entry is refreshed when it is missing, or when it still holds what was shipped before
        (meta ``shipped:<kind>/<name>`` = its hash then; for databases seeded before those records
        existed, an entry whose source is a file of the shipped folder). An entry the user changed
        or imported from elsewhere is kept. Costs one hash over the shipped files per open.
        """
        bundled = constants.BUNDLED_TEMPLATES
        meta = {r.key: r.value for r in conn.execute(select(meta_table.c.key, meta_table.c.value))}
        if "seeded" in meta and not bundled.is_dir():
            return
        if not bundled.is_dir():
            raise TemplateError(
                "the shipped templates are missing; import templates with `pregrasp templates import`",
                file=str(bundled),
            )
        digest = _files_digest(bundled)
        if meta.get("shipped_digest") == digest:
            return
        entries = validate_paths([bundled])
        if "seeded" in meta:
            rows = {(r.kind, r.name): (r.content_hash, r.source) for r in conn.execute(
                select(entries_table.c.kind, entries_table.c.name, entries_table.c.content_hash,
                       entries_table.c.source))}
            root = str(bundled)

            def shipped_before(entry: Entry) -> bool:
                current = rows.get(entry.key)
                if current is None:
                    return True
                recorded = meta.get(f"shipped:{entry.kind}/{entry.name}")
                if recorded is not None:
                    return current[0] == recorded
                return str(current[1]).startswith(root)

            entries_to_write = [e for e in entries if shipped_before(e)]
        else:
            entries_to_write = entries
        self._write_entries(conn, entries_to_write)
        for e in entries:
            _upsert_meta(conn, f"shipped:{e.kind}/{e.name}", e.content_hash)
        _upsert_meta(conn, "seeded", str(bundled))
        _upsert_meta(conn, "shipped_digest", digest)

    def close(self) -> None:
        self._engine.dispose()

    def __enter__(self) -> TemplateStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ---------------------------------------------------------------------------- transactions

    def _transaction(self, body: Callable[[Connection], T]) -> T:
        """Run ``body(conn)`` in one BEGIN IMMEDIATE transaction; retried while another writer
        holds the lock past the busy timeout. ``body`` must touch nothing outside the database."""
        for attempt in range(WRITE_RETRIES):
            try:
                with self._engine.connect() as conn:
                    conn.info["pregrasp_write"] = True
                    with conn.begin():
                        result = body(conn)
                    conn.info.pop("pregrasp_write", None)
                self._stamp = None  # our own write: read again (whatever the file times say)
                return result
            except OperationalError as exc:
                if not _is_locked(exc) or attempt == WRITE_RETRIES - 1:
                    raise self._db_error(exc) from None
                time.sleep(0.05 * (attempt + 1))
            except DBAPIError as exc:
                raise self._db_error(exc) from None
        raise AssertionError("unreachable")

    def _read(self):
        return self._engine.connect()

    def _db_error(self, exc: DBAPIError) -> TemplateError:
        return TemplateError(f"database error: {exc.orig}", file=str(self.path))

    # ---------------------------------------------------------------------------- reading

    def _rows(self, conn: Connection, category: str | None = None, kind: str | None = None):
        query = select(entries_table).order_by(entries_table.c.category, entries_table.c.kind, entries_table.c.name)
        if category is not None:
            query = query.where(entries_table.c.category == category)
        if kind is not None:
            query = query.where(entries_table.c.kind == kind)
        return conn.execute(query).mappings().all()

    def _entry(self, row) -> Entry:
        cached = self._parsed.get(row["content_hash"])
        if cached is None:
            source = f"db:{self.path}"
            entry = parse_entry_text(row["yaml_text"], source=f"{source} ({row['kind']} {row['name']})")
            if entry.content_hash != row["content_hash"]:
                raise TemplateError(
                    "content hash does not match the stored YAML (database edited by hand?)",
                    file=str(self.path),
                    field=f"{row['kind']} {row['name']}",
                )
            cached = Entry(entry.kind, entry.name, entry.category, entry.record, entry.yaml_text,
                           entry.content_hash, row["source"])
            self._parsed[row["content_hash"]] = cached
        return cached

    def entries(self, category: str | None = None, kind: str | None = None) -> list[Entry]:
        """All entries, optionally of one category and/or kind, sorted by (category, kind, name)."""
        try:
            with self._read() as conn:
                rows = self._rows(conn, category, kind)
        except DBAPIError as exc:
            raise self._db_error(exc) from None
        return [self._entry(r) for r in rows]

    def categories(self) -> list[Category]:
        """All categories, by name."""
        return [e.record for e in self.entries(kind="category")]

    def _file_stamp(self) -> tuple:
        """(mtime_ns, size, inode) of the database file and its write-ahead log: any commit, by this process or
        another, changes one of them (a WAL commit appends frames; a checkpoint rewrites the file)."""
        out = []
        for path in (self.path, Path(f"{self.path}-wal")):
            try:
                st = os.stat(path)
                out.append((st.st_mtime_ns, st.st_size, st.st_ino))
            except OSError:
                out.append(None)
        return tuple(out)

    def get(self, kind: str, name: str) -> Record:
        """The model record of one entry; TemplateError if there is none.

        Records read are kept while the database's files are unchanged (:meth:`_file_stamp`): a slide
        reads about 35, and a read costs a new SQLite connection (0.5 ms)."""
        stamp = self._file_stamp()
        if stamp != self._stamp:
            self._got.clear()
            self._stamp = stamp
        record = self._got.get((kind, name))
        if record is None:
            record = self._got[(kind, name)] = self._get(kind, name)
        return record

    def _get(self, kind: str, name: str) -> Record:
        try:
            with self._read() as conn:
                row = conn.execute(
                    select(entries_table).where(entries_table.c.kind == kind, entries_table.c.name == name)
                ).mappings().first()
        except DBAPIError as exc:
            raise self._db_error(exc) from None
        if row is None:
            known = ", ".join(e.name for e in self.entries(kind=kind)) or "none"
            raise TemplateError(f"no {kind} named {name!r} (known: {known})", file=str(self.path))
        return self._entry(row).record

    def category(self, name: str) -> Category:
        return self.get("category", name)

    def preshapes(self, category: str) -> list[Preshape]:
        """The preshapes a category allows, in the category's order."""
        return [self.get("preshape", n) for n in self.category(category).preshapes]

    def manipulations(self, category: str) -> list[Manipulation]:
        """The manipulations a category allows, in the category's order."""
        return [self.get("manipulation", n) for n in self.category(category).manipulations]

    def grasp_types(self, names: Iterable[str] | None = None) -> list[GraspType]:
        """Grasp types by name in the order given (all of them, by name, when ``names`` is None)."""
        if names is None:
            return [e.record for e in sorted(self.entries(kind="grasp_type"), key=lambda e: e.name)]
        return [self.get("grasp_type", n) for n in names]

    def example_objects(self, category: str | None = None) -> list[ExampleObject]:
        """Example objects (of one category), sorted by (category, name)."""
        return [e.record for e in self.entries(category=category, kind="example_object")]

    def content_hashes(self) -> dict[str, str]:
        """``"kind/name" -> sha256`` of every entry."""
        return {f"{e.kind}/{e.name}": e.content_hash for e in self.entries()}

    def examples_hash(self) -> str:
        """One sha256 over the example-object entries (names and content hashes), for caches.

        It changes whenever an example object is added, removed or edited; the mesh files themselves
        are not part of it.
        """
        digest = hashlib.sha256()
        for entry in sorted(self.entries(kind="example_object"), key=lambda e: e.name):
            digest.update(f"{entry.name}\0{entry.content_hash}\n".encode())
        return digest.hexdigest()

    # ---------------------------------------------------------------------------- writing

    def import_paths(self, paths: Iterable[str | Path]) -> ImportReport:
        """Validate every entry file under ``paths`` and upsert them all in one transaction.

        References resolve against the files plus the database. If any file is invalid, nothing
        is written. Entries are matched by (kind, name).
        """
        paths = list(paths)
        entries = load_paths(paths)  # parse errors surface before the write lock is taken

        def body(conn: Connection) -> ImportReport:
            merged = {e.key: e for e in (self._entry(r) for r in self._rows(conn))}
            merged.update({e.key: e for e in entries})
            check_references(merged.values())
            return self._write_entries(conn, entries)

        return self._transaction(body)

    def _write_entries(self, conn: Connection, entries: list[Entry]) -> ImportReport:
        now = _now()
        old = {
            (r.kind, r.name): r.content_hash
            for r in conn.execute(select(entries_table.c.kind, entries_table.c.name, entries_table.c.content_hash))
        }
        added, updated, unchanged = [], [], []
        for entry in entries:
            label = f"{entry.kind}/{entry.name}"
            previous = old.get(entry.key)
            if previous == entry.content_hash:
                unchanged.append(label)
            else:
                (added if previous is None else updated).append(label)
            values = {
                "kind": entry.kind,
                "name": entry.name,
                "category": entry.category,
                "source": entry.source,
                "yaml_text": entry.yaml_text,
                "content_hash": entry.content_hash,
                "created": now,
            }
            stmt = sqlite_insert(entries_table).values(**values)
            update = {k: stmt.excluded[k] for k in ("category", "source", "yaml_text", "content_hash")}
            if previous == entry.content_hash:
                update.pop("yaml_text")
            else:
                update["created"] = stmt.excluded.created  # `created`: when this content was written
            conn.execute(stmt.on_conflict_do_update(index_elements=["kind", "name"], set_=update))
            if entry.kind == "category":
                cstmt = sqlite_insert(categories_table).values(
                    name=entry.name, description=entry.record.description, created=now
                )
                conn.execute(
                    cstmt.on_conflict_do_update(
                        index_elements=["name"], set_={"description": cstmt.excluded.description}
                    )
                )
        return ImportReport(tuple(added), tuple(updated), tuple(unchanged))

    def export(self, directory: str | Path, category: str | None = None) -> list[Path]:
        """Write every entry (of one category) as ``directory/<category>/<name>.yaml``.

        Category entries become ``category.yaml``. Returns the written paths, sorted.
        """
        if category is not None:
            self.category(category)  # a clear error for an unknown category
        return write_entries(self.entries(category=category), directory)

    def counts(self) -> dict[str, dict[str, int]]:
        """``category -> kind -> number of entries``."""
        out: dict[str, dict[str, int]] = {}
        for entry in self.entries():
            kinds = out.setdefault(entry.category, {})
            kinds[entry.kind] = kinds.get(entry.kind, 0) + 1
        return out


def _files_digest(folder: Path) -> str:
    """sha256 over the relative paths and bytes of the YAML files under ``folder`` (sorted)."""
    h = hashlib.sha256()
    for path in sorted(folder.rglob("*.yaml")):
        h.update(path.relative_to(folder).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def _upsert_meta(conn: Connection, key: str, value: str) -> None:
    stmt = sqlite_insert(meta_table).values(key=key, value=value)
    conn.execute(stmt.on_conflict_do_update(index_elements=["key"], set_={"value": stmt.excluded.value}))


def _on_connect(dbapi_connection, _record) -> None:
    # let SQLAlchemy's "begin" event own the transactions (pysqlite would otherwise defer BEGIN)
    dbapi_connection.isolation_level = None
    cursor = dbapi_connection.cursor()
    try:
        cursor.execute(f"PRAGMA busy_timeout = {int(BUSY_TIMEOUT_S * 1000)}")
        cursor.execute("PRAGMA journal_mode = WAL")
        cursor.execute("PRAGMA synchronous = NORMAL")
    finally:
        cursor.close()


def _on_begin(conn: Connection) -> None:
    # writers take the write lock up front (no lock upgrade deadlocks); readers begin deferred
    conn.exec_driver_sql("BEGIN IMMEDIATE" if conn.info.get("pregrasp_write") else "BEGIN")


#: The one class of the single-class ablation (method.md A10 / Table 4)
SINGLE_CLASS = "single_class"


class SingleClassStore:
    """A read-only view of a TemplateStore with one more category, :data:`SINGLE_CLASS`, holding
    every preshape and manipulation of every category (the other categories are unchanged)."""

    def __init__(self, store):
        self._store = store
        cats = store.categories()
        pre = list(dict.fromkeys(n for c in cats for n in c.preshapes))
        man = list(dict.fromkeys(n for c in cats for n in c.manipulations))
        self._category = Category(name=SINGLE_CLASS, description="every example in one class (Table 4 ablation)",
                                  preshapes=tuple(pre), manipulations=tuple(man))

    def __getattr__(self, name):
        return getattr(self._store, name)

    def category(self, name: str) -> Category:
        return self._category if name == SINGLE_CLASS else self._store.category(name)

    def categories(self):
        return [*self._store.categories(), self._category]

    def preshapes(self, category: str):
        return [self._store.get("preshape", n) for n in self.category(category).preshapes]

    def manipulations(self, category: str):
        return [self._store.get("manipulation", n) for n in self.category(category).manipulations]
