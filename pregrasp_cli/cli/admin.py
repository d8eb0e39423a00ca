"""The template database and the hands: templates {list,show,import,export,validate}, hands {list,show}."""

from __future__ import annotations

from pathlib import Path

import click

from pregrasp_cli.cli.base import cli, emit_json
from pregrasp_cli.console import get_console


# --------------------------------------------------------------------------------------------
# hands {list,show}: the bundled hands and users' hand specs (pregrasp_cli.hands)
# --------------------------------------------------------------------------------------------


@cli.group("hands")
def hands_group() -> None:
    """The hands pregrasp can plan for: bundled ones by name, your own by the path of a spec YAML."""


@hands_group.command("list")
def hands_list() -> None:
    """List the bundled hands (JSON on stdout, a table on stderr)."""
    from rich.table import Table

    from pregrasp_cli import hands

    rows = []
    for name in hands.list_hands():
        spec = hands.load_hand(name)
        rows.append({"name": name, "joints": len(hands.joint_limits(spec)), "fingers": len(spec.fingers),
                     "description": spec.description})
    table = Table("hand", "joints", "fingers", "description")
    for r in rows:
        table.add_row(r["name"], str(r["joints"]), str(r["fingers"]), r["description"])
    get_console().print(table)
    emit_json(rows)


@hands_group.command("show")
@click.argument("name")
def hands_show(name: str) -> None:
    """Show one hand: joints with limits, fingers, couplings (NAME is a bundled hand or a spec path)."""
    from pregrasp_cli import hands

    emit_json(hands.describe_hand(hands.load_hand(name)))


# --------------------------------------------------------------------------------------------
# templates {list,show,import,export,validate}: the template database (pregrasp_cli.store)
# --------------------------------------------------------------------------------------------


@cli.group("templates")
@click.option(
    "--db",
    "db_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Template database file (default: $PREGRASP_DB, else created from the shipped templates).",
)
@click.pass_context
def templates_group(ctx: click.Context, db_path: Path | None) -> None:
    """List, show, import, export and validate template entries (YAML) and the database."""
    ctx.obj = {"db": db_path}


def _open_store(ctx: click.Context):
    from pregrasp_cli.store import TemplateStore

    return TemplateStore.open(ctx.obj["db"])


@templates_group.command("list")
@click.pass_context
def templates_list(ctx: click.Context) -> None:
    """Categories with their number of entries per kind (JSON on stdout, a table on stderr)."""
    from rich.table import Table

    from pregrasp_cli.model import ENTRY_KINDS

    with _open_store(ctx) as store:
        counts = store.counts()
        rows = [
            {"name": c.name, "description": c.description, "counts": counts.get(c.name, {})}
            for c in store.categories()
        ]
        path = str(store.path)
    kinds = [k for k in ENTRY_KINDS if k != "category"]
    table = Table(title=f"templates in {path}")
    table.add_column("category")
    for kind in kinds:
        table.add_column(kind, justify="right")
    for row in rows:
        table.add_row(row["name"], *(str(row["counts"].get(k, 0)) for k in kinds))
    get_console().print(table)
    emit_json({"database": path, "categories": rows})


@templates_group.command("show")
@click.argument("category")
@click.argument("entry", required=False)
@click.pass_context
def templates_show(ctx: click.Context, category: str, entry: str | None) -> None:
    """The YAML of ENTRY of CATEGORY, or a summary of CATEGORY, on stdout."""
    from pregrasp_cli.errors import TemplateError
    from pregrasp_cli.templates_io import dump_yaml

    with _open_store(ctx) as store:
        cat = store.category(category)
        entries = store.entries(category=category)
        path = str(store.path)
    if entry is None:
        summary = {
            "category": cat.name,
            "description": cat.description,
            "preshapes": list(cat.preshapes),
            "manipulations": list(cat.manipulations),
        }
        for kind in ("grasp_type", "example_object"):  # the entries stored in this category's folder
            summary[f"{kind}s"] = [e.name for e in entries if e.kind == kind]
        click.echo(dump_yaml(summary), nl=False)
        return
    match = [e for e in entries if e.name == entry and e.kind != "category"] or [
        e for e in entries if e.name == entry
    ]
    if not match:
        known = ", ".join(e.name for e in entries if e.kind != "category")
        raise TemplateError(f"no entry {entry!r} in category {category!r} (known: {known})", file=path)
    click.echo(match[0].yaml_text, nl=False)


@templates_group.command("import")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.pass_context
def templates_import(ctx: click.Context, paths: tuple[Path, ...]) -> None:
    """Validate entry files (or folders of them) and add them to the database, all or nothing."""
    with _open_store(ctx) as store:
        report = store.import_paths(paths)
        path = str(store.path)
    get_console().print(
        f"{len(report.added)} added, {len(report.updated)} updated, {len(report.unchanged)} unchanged in {path}"
    )
    emit_json({"database": path, **report.to_dict()})


@templates_group.command("export")
@click.argument("directory", type=click.Path(file_okay=False, path_type=Path))
@click.option("--category", default=None, help="Export only this category.")
@click.pass_context
def templates_export(ctx: click.Context, directory: Path, category: str | None) -> None:
    """Write the database as DIRECTORY/<category>/<entry>.yaml (the list of files on stdout)."""
    with _open_store(ctx) as store:
        written = store.export(directory, category=category)
    get_console().print(f"{len(written)} files written to {directory}")
    emit_json({"files": [str(p) for p in written]})


@templates_group.command("validate")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.pass_context
def templates_validate(ctx: click.Context, paths: tuple[Path, ...]) -> None:
    """Check entry files (or folders); names they refer to may also come from the database."""
    from pregrasp_cli.templates_io import validate_paths

    with _open_store(ctx) as store:
        entries = validate_paths(paths, known=store.entries())
    kinds: dict[str, int] = {}
    for e in entries:
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    detail = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items()))
    get_console().print(f"{len(entries)} entries valid ({detail})")
