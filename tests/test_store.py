"""The shipped templates, templates_io (YAML entries) and the SQLite template store."""

from __future__ import annotations

import importlib.util
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import trimesh

from pregrasp_cli import constants
from pregrasp_cli.errors import TemplateError
from pregrasp_cli.model import GraspType, Preshape
from pregrasp_cli.store import SCHEMA_VERSION, TemplateStore
from pregrasp_cli.templates_io import load_entry_file, validate_paths

TEMPLATES = constants.BUNDLED_TEMPLATES
CATEGORIES = ("flat", "light_box", "heavy_box", "cylinder")


def _generator():
    spec = importlib.util.spec_from_file_location("make_templates", constants.REPO_ROOT / "scripts/make_templates.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def shipped():
    return validate_paths([TEMPLATES])


@pytest.fixture
def store(tmp_path):
    with TemplateStore.open(tmp_path / "t.sqlite", seed=True) as s:
        yield s


def _snapshot(path: Path) -> list[tuple]:
    with sqlite3.connect(path) as conn:
        return sorted(conn.execute("SELECT kind, name, content_hash, source FROM entries").fetchall())


# ------------------------------------------------------------------ shipped templates

#: entries in templates/ (scripts/make_templates.py writes them)
N_SHIPPED = 50


def test_every_shipped_file_validates_and_is_canonical(shipped):
    files = sorted(TEMPLATES.rglob("*.yaml"))
    assert len(files) == len(shipped) == N_SHIPPED
    for entry in shipped:
        path = Path(entry.source)
        assert path.read_text(encoding="utf-8") == entry.yaml_text, path
        assert path.parent.name == entry.category
        assert path.name == entry.file_name


def test_shipped_files_match_the_generator():
    texts = _generator().canonical_texts()
    on_disk = {p.relative_to(TEMPLATES): p.read_text(encoding="utf-8") for p in TEMPLATES.rglob("*.yaml")}
    assert texts == on_disk


def test_four_categories_with_five_preshapes_from_two_examples(store):
    assert [c.name for c in store.categories()] == sorted(CATEGORIES)
    for name in CATEGORIES:
        preshapes = store.preshapes(name)
        assert len(preshapes) == 5 and all(isinstance(p, Preshape) for p in preshapes)
        examples = {e.name for e in store.example_objects(name)}
        assert len(examples) == 2 and {p.example_object for p in preshapes} == examples
        assert any(m.action == "slide" for m in store.manipulations(name))


def test_twelve_grasp_types_two_bimanual_all_reachable(store):
    grasps = store.grasp_types()
    assert len(grasps) == 12 and all(isinstance(g, GraspType) for g in grasps)
    assert sum(g.bimanual for g in grasps) == 2
    used = {g for c in CATEGORIES for p in store.preshapes(c) for g in p.grasp_types}
    assert used == {g.name for g in grasps}  # every grasp type is reachable from some preshape
    manipulations = {m.name: m for c in CATEGORIES for m in store.manipulations(c)}
    for g in grasps:  # a grasp type's final regions list it back
        assert g.final_regions and all(g.name in manipulations[m].grasp_types for m in g.final_regions)


def test_preshape_joints_within_shadow_limits_and_masses(store):
    gen = _generator()
    for c in CATEGORIES:
        for p in store.preshapes(c):
            assert p.hand == "five-finger" and list(p.joints.names) == gen.JOINT_NAMES
            assert "not motion-capture" in p.source
            for name, q in zip(p.joints.names, p.joints.positions):
                lo, hi = gen.limits_of(name)
                assert lo <= q <= hi, (p.name, name, q)
            for s in p.start_poses:  # the hand starts on a side facing the robot, offset away from it
                assert sum(a * b for a, b in zip(s.offset, s.roll_axis)) < 0
                assert 0.01 <= sum(a * a for a in s.offset) ** 0.5 <= 0.08
    masses = {e.name: e.mass for e in store.example_objects()}
    assert masses == {"credit_card": 0.005, "house_key": 0.008, "tape_dispenser": 0.35, "cassette_tape": 0.06,
                      "keyboard": 1.0, "vga_splitter": 0.8, "sugar_canister": 0.6, "plant_pot": 1.0}


def test_example_dims_match_the_example_meshes(store):
    checked = 0
    for ex in store.example_objects():
        mesh_path = constants.BUNDLED_OBJECTS / ex.mesh
        if not mesh_path.exists():
            continue
        extents = trimesh.load(mesh_path, force="mesh").extents
        for p in store.preshapes(ex.category):
            if p.example_object == ex.name:
                for s in p.start_poses:
                    assert s.example_dims == pytest.approx(tuple(extents), abs=1.5e-3), (p.name, ex.name)
        checked += 1
    if checked == 0:
        pytest.skip("objects/examples/ not generated yet")


# ------------------------------------------------------------------ templates_io errors


def test_error_names_file_entry_and_field(tmp_path):
    src = (TEMPLATES / "flat/card_three_finger_press.yaml").read_text()
    bad = tmp_path / "flat" / "card_three_finger_press.yaml"
    bad.parent.mkdir()
    bad.write_text(src.replace("positions: [0.0, 0.0, 0.0, 0.35", "positions: [0.0, 0.0, 0.0, abc"))
    with pytest.raises(TemplateError) as info:
        load_entry_file(bad)
    assert str(info.value).startswith(f"{bad}: preshape card_three_finger_press: joints.positions[3]: expected a number")


def test_dangling_reference_and_grasp_kind_alias(tmp_path, shipped):
    src = (TEMPLATES / "flat/card_three_finger_press.yaml").read_text()
    (tmp_path / "p.yaml").write_text(src.replace("[edge_pinch, prismatic_2_finger_pinch]", "[edge_pinch, nope]"))
    with pytest.raises(TemplateError, match=r"grasp_types\[1\]: no grasp_type named 'nope'"):
        validate_paths([tmp_path / "p.yaml"], known=shipped)  # the file replaces the shipped one
    assert len(validate_paths([TEMPLATES / "flat/card_three_finger_press.yaml"], known=shipped)) == 1
    g = (TEMPLATES / "flat/edge_pinch.yaml").read_text()
    (tmp_path / "g.yaml").write_text(g.replace("grasp_kind: precision", "grasp_kind: gentle"))
    with pytest.raises(TemplateError, match=r"grasp_type edge_pinch: grasp_kind: must be power"):
        load_entry_file(tmp_path / "g.yaml")
    (tmp_path / "h.yaml").write_text(g.replace("hand_approach: fingers", "hand_approach: wrist"))
    with pytest.raises(TemplateError, match=r"grasp_type edge_pinch: hand_approach: must be palm or fingers"):
        load_entry_file(tmp_path / "h.yaml")


def test_category_must_live_in_its_folder(tmp_path):
    (tmp_path / "category.yaml").write_text((TEMPLATES / "flat/category.yaml").read_text())
    with pytest.raises(TemplateError, match="must live in a folder named 'flat'"):
        load_entry_file(tmp_path / "category.yaml")


# ------------------------------------------------------------------ store


def test_round_trips(store, tmp_path):
    out = tmp_path / "export"
    files = store.export(out)
    assert len(files) == N_SHIPPED
    for f in files:  # import then export: the same YAML files byte for byte
        assert f.read_bytes() == (TEMPLATES / f.relative_to(out)).read_bytes()
    with TemplateStore.open(tmp_path / "again.sqlite", seed=False) as other:
        assert other.content_hashes() == {}
        report = other.import_paths([out])
        assert len(report.added) == N_SHIPPED
        assert other.content_hashes() == store.content_hashes()  # export then import: same content
        assert other.examples_hash() == store.examples_hash()
    again = store.import_paths([out])
    assert len(again.unchanged) == N_SHIPPED and not again.added and not again.updated


def test_upsert_changes_hash_and_examples_hash(store, tmp_path):
    before, ex_before = store.content_hashes(), store.examples_hash()
    src = (TEMPLATES / "flat/credit_card.yaml").read_text()
    (tmp_path / "credit_card.yaml").write_text(src.replace("mass: 0.005", "mass: 0.006"))
    report = store.import_paths([tmp_path / "credit_card.yaml"])
    assert report.updated == ("example_object/credit_card",)
    assert store.get("example_object", "credit_card").mass == 0.006
    after = store.content_hashes()
    assert [k for k in after if after[k] != before[k]] == ["example_object/credit_card"]
    assert store.examples_hash() != ex_before


def test_get_sees_another_process_s_import(store, tmp_path):
    # get keeps the records it read while the database files are unchanged; an import by another
    # process (here a second store on the same file, then a real subprocess) must show at once
    assert store.get("example_object", "credit_card").mass == 0.005
    assert store.get("example_object", "credit_card") is store.get("example_object", "credit_card")
    src = (TEMPLATES / "flat/credit_card.yaml").read_text()
    (tmp_path / "credit_card.yaml").write_text(src.replace("mass: 0.005", "mass: 0.006"))
    with TemplateStore.open(store.path) as other:
        other.import_paths([tmp_path / "credit_card.yaml"])
    assert store.get("example_object", "credit_card").mass == 0.006
    (tmp_path / "credit_card.yaml").write_text(src.replace("mass: 0.005", "mass: 0.007"))
    code = ("import sys; from pregrasp_cli.store import TemplateStore; "
            "TemplateStore.open(sys.argv[1]).import_paths([sys.argv[2]])")
    subprocess.run([sys.executable, "-c", code, str(store.path), str(tmp_path / "credit_card.yaml")], check=True)
    assert store.get("example_object", "credit_card").mass == 0.007


def test_invalid_file_writes_nothing(store, tmp_path):
    before = _snapshot(store.path)
    good = tmp_path / "a_good.yaml"
    good.write_text((TEMPLATES / "flat/credit_card.yaml").read_text().replace("credit_card", "credit_card_2"))
    (tmp_path / "b_bad.yaml").write_text("kind: example_object\nname: x\ncategory: flat\nmesh: m.obj\nmass: -1\n")
    with pytest.raises(TemplateError, match="b_bad.yaml: example_object x: mass: must be > 0"):
        store.import_paths([tmp_path])
    assert _snapshot(store.path) == before
    (tmp_path / "b_bad.yaml").write_text("kind: example_object\nname: x\ncategory: nowhere\nmesh: m.obj\nmass: 1\n")
    with pytest.raises(TemplateError, match="no category named 'nowhere'"):  # caught against the database
        store.import_paths([tmp_path])
    assert _snapshot(store.path) == before


def test_missing_entry_and_newer_schema(store, tmp_path):
    with pytest.raises(TemplateError, match="no preshape named 'nope'"):
        store.get("preshape", "nope")
    with sqlite3.connect(store.path) as conn:
        conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION + 1),))
    with pytest.raises(TemplateError, match="newer pregrasp"):
        TemplateStore.open(store.path)
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(TemplateError, match="junk.sqlite"):
        TemplateStore.open(junk)


def test_default_path_is_seeded_once(tmp_path, monkeypatch):
    monkeypatch.delenv("PREGRASP_DB", raising=False)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    with TemplateStore.open() as s:
        assert s.path == tmp_path / "data" / "pregrasp" / "templates.sqlite"
        assert len(s.content_hashes()) == N_SHIPPED
    monkeypatch.setenv("PREGRASP_DB", str(tmp_path / "env.sqlite"))
    with TemplateStore.open() as s:
        assert s.path == tmp_path / "env.sqlite" and len(s.entries(kind="category")) == 4


WORKER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from pregrasp_cli.store import TemplateStore
    db, folder, go = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    while not go.exists():
        time.sleep(0.005)
    store = TemplateStore.open(db, seed=False)
    for path in sorted(folder.glob("*.yaml")):
        store.import_paths([path])
    """
)


def test_two_processes_importing_at_once_lose_nothing(store, tmp_path):
    src = (TEMPLATES / "light_box/cassette_tape.yaml").read_text()
    n = 25
    for tag in ("a", "b"):
        folder = tmp_path / tag
        folder.mkdir()
        for i in range(n):
            (folder / f"{tag}{i:02d}.yaml").write_text(src.replace("name: cassette_tape", f"name: ex_{tag}{i:02d}"))
    go = tmp_path / "go"
    procs = [
        subprocess.Popen([sys.executable, "-c", WORKER, str(store.path), str(tmp_path / t), str(go)],
                         stderr=subprocess.PIPE, text=True)
        for t in ("a", "b")
    ]
    go.touch()
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    names = {e.name for e in store.example_objects("light_box")}
    assert {f"ex_{t}{i:02d}" for t in "ab" for i in range(n)} <= names
    assert len(store.content_hashes()) == N_SHIPPED + 2 * n


def test_a_seeded_database_follows_changed_shipped_templates_but_keeps_user_edits(tmp_path, monkeypatch):
    import shutil

    shipped = tmp_path / "shipped"
    shutil.copytree(TEMPLATES, shipped)
    monkeypatch.setattr(constants, "BUNDLED_TEMPLATES", shipped)
    db = tmp_path / "user.sqlite"
    with TemplateStore.open(db, seed=True) as s:
        assert len(s.content_hashes()) == N_SHIPPED
    # the user edits one shipped entry (imported from their own folder)
    mine = tmp_path / "mine" / "edge_pinch.yaml"
    mine.parent.mkdir()
    mine.write_text((shipped / "flat/edge_pinch.yaml").read_text().replace("description: '", "description: 'MINE "))
    with TemplateStore.open(db, seed=True) as s:
        s.import_paths([mine])
    # a new release changes two shipped entries
    for rel in ("flat/edge_pinch.yaml", "flat/lateral_pinch.yaml"):
        path = shipped / rel
        path.write_text(path.read_text().replace("description: '", "description: 'NEW "))
    with TemplateStore.open(db, seed=True) as s:
        assert s.get("grasp_type", "lateral_pinch").description.startswith("NEW ")
        assert s.get("grasp_type", "edge_pinch").description.startswith("MINE ")
        assert len(s.content_hashes()) == N_SHIPPED
    # a database seeded before the shipped records existed: entries imported from the shipped folder follow
    with sqlite3.connect(db) as conn:
        conn.execute("DELETE FROM meta WHERE key LIKE 'shipped%'")
    path = shipped / "flat/lateral_pinch.yaml"
    path.write_text(path.read_text().replace("description: 'NEW ", "description: 'NEWER "))
    with TemplateStore.open(db, seed=True) as s:
        assert s.get("grasp_type", "lateral_pinch").description.startswith("NEWER ")
        assert s.get("grasp_type", "edge_pinch").description.startswith("MINE ")
    # without changes, opening writes nothing
    with sqlite3.connect(db) as conn:
        before = conn.execute("SELECT kind, name, created FROM entries ORDER BY kind, name").fetchall()
    with TemplateStore.open(db, seed=True):
        pass
    with sqlite3.connect(db) as conn:
        assert conn.execute("SELECT kind, name, created FROM entries ORDER BY kind, name").fetchall() == before
