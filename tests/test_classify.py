"""Phase 1, classify: the MLP classifier (pregrasp_cli.classifier), the phase and `pregrasp classify`."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from pregrasp_cli import assets, classifier, constants, planio
from pregrasp_cli.classifier import Classifier, load_classifier
from pregrasp_cli.errors import InputError
from pregrasp_cli.features import FEATURE_NAMES
from pregrasp_cli.phases.classify import classify, classify_plan
from pregrasp_cli.phases.context import make_trial
from pregrasp_cli.store import TemplateStore

#: The method's assignment of the eight test objects (method.md A11).
EXPECTED = {
    "cd": "flat", "ruler": "flat", "baseball_bat": "light_box", "stapler": "light_box",
    "dictionary": "heavy_box", "food_box": "heavy_box", "cookie_tin": "cylinder", "water_jug": "cylinder",
}
CATEGORIES = ["cylinder", "flat", "heavy_box", "light_box"]


# ---------------------------------------------------------------------------------------------
# fixtures
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def seeded_db(tmp_path_factory) -> Path:
    """A template database seeded from the shipped templates (closed; copy it to modify it)."""
    path = tmp_path_factory.mktemp("db") / "templates.sqlite"
    TemplateStore.open(path, seed=True).close()
    return path


@pytest.fixture
def db_copy(seeded_db, tmp_path) -> Path:
    path = tmp_path / "templates.sqlite"
    shutil.copy(seeded_db, path)
    return path


@pytest.fixture(scope="module")
def model(seeded_db) -> Classifier:
    with TemplateStore.open(seeded_db) as store:
        return load_classifier(store, 0, cache=False)


@pytest.fixture(scope="module")
def bundled():
    return assets.discover_objects([constants.BUNDLED_OBJECTS])


def lognormal_range(rng, lo, hi) -> float:
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def varied_objects(seed: int = 2024, per_category: int = 8):
    """Procedurally varied objects: (name, category, mesh, mass), never the training examples.

    flat: thin plates (cards, rulers, keys) and discs (CDs, coasters), 0.6-4 mm thick, 3-60 g;
    light_box: boxes 8-25 cm long, 1.5-8 cm high, 40-400 g; heavy_box: boxes 15-45 cm long,
    3-15 cm high, 0.8-3 kg; cylinder: upright cylinders 6-20 cm across, 6-30 cm high, 0.25-1.5 kg.
    Each mesh is turned by a random yaw and moved off the origin.
    """
    rng = np.random.default_rng(seed)
    lu = lambda lo, hi: lognormal_range(rng, lo, hi)  # noqa: E731
    out = []
    for i in range(per_category):
        if i % 2 == 0:
            length = lu(0.05, 0.32)
            mesh = trimesh.creation.box((length, lu(0.02, min(length, 0.15)), lu(0.0006, 0.004)))
        else:
            mesh = trimesh.creation.cylinder(lu(0.025, 0.08), lu(0.0008, 0.003), sections=int(rng.integers(24, 97)))
        out.append((f"flat_{i}", "flat", mesh, lu(0.003, 0.06)))
    for i in range(per_category):
        length = lu(0.08, 0.25)
        mesh = trimesh.creation.box((length, lu(0.03, min(length, 0.10)), lu(0.015, 0.08)))
        out.append((f"light_{i}", "light_box", mesh, lu(0.04, 0.4)))
    for i in range(per_category):
        length = lu(0.15, 0.45)
        mesh = trimesh.creation.box((length, lu(0.10, min(length, 0.30)), lu(0.03, 0.15)))
        out.append((f"heavy_{i}", "heavy_box", mesh, lu(0.8, 3.0)))
    for i in range(per_category):
        mesh = trimesh.creation.cylinder(lu(0.03, 0.10), lu(0.06, 0.30), sections=int(rng.integers(24, 97)))
        out.append((f"cyl_{i}", "cylinder", mesh, lu(0.25, 1.5)))
    for _, _, mesh, _ in out:
        yaw = trimesh.transformations.rotation_matrix(rng.uniform(0, 2 * np.pi), (0, 0, 1))
        yaw[:3, 3] = rng.uniform(-0.5, 0.5, 3)
        mesh.apply_transform(yaw)
    return out


def write_mesh(folder: Path, name: str, mesh: trimesh.Trimesh, sidecar: dict | None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.obj"
    mesh.export(path)
    if sidecar is not None:
        (folder / f"{name}.yaml").write_text(yaml.safe_dump(sidecar))
    return path


def run_cli(*args: str):
    proc = subprocess.run([sys.executable, "-m", "pregrasp_cli", *args], capture_output=True, text=True, timeout=120)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture
def cli_env(tmp_path, monkeypatch, seeded_db, tmp_path_factory):
    """PREGRASP_DB on a seeded copy; a cache folder shared by the CLI tests (one training)."""
    db = tmp_path / "cli.sqlite"
    shutil.copy(seeded_db, db)
    monkeypatch.setenv("PREGRASP_DB", str(db))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    cache = Path(str(tmp_path_factory.getbasetemp())) / "shared-cache"
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))
    return tmp_path


# ---------------------------------------------------------------------------------------------
# accuracy
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1])
def test_bundled_test_objects_at_least_7_of_8(seeded_db, bundled, seed):
    with TemplateStore.open(seeded_db) as store:
        model = load_classifier(store, seed, cache=False)
    assert sorted(o.name for o in bundled) == sorted(EXPECTED)
    got = {o.name: classify(o, model).category for o in bundled}
    right = sum(got[n] == EXPECTED[n] for n in EXPECTED)
    wrong = {n: got[n] for n in EXPECTED if got[n] != EXPECTED[n]}
    print(f"\nbundled test objects, seed {seed}: {right}/8 as in the method; differing: {wrong}")
    assert right >= 7, got


def test_varied_objects_at_least_85_percent(model, tmp_path):
    objs = varied_objects()
    folder = tmp_path / "varied"
    for name, category, mesh, mass in objs:
        write_mesh(folder, name, mesh, {"mass": mass, "category": category})
    loaded = assets.discover_objects([folder])
    assert len(loaded) == len(objs) >= 24
    assert min(Counter(o.spec.category for o in loaded).values()) >= 6
    assert not set(model.examples) & {o.name for o in loaded}
    confusion = Counter((o.spec.category, classify(o, model).category) for o in loaded)
    right = sum(n for (truth, got), n in confusion.items() if truth == got)
    accuracy = right / len(loaded)
    errors = {f"{t}->{g}": n for (t, g), n in sorted(confusion.items()) if t != g}
    print(f"\nvaried objects: {right}/{len(loaded)} = {accuracy:.1%} correct; errors: {errors}")
    assert accuracy >= 0.85


# ---------------------------------------------------------------------------------------------
# determinism, cache, retraining
# ---------------------------------------------------------------------------------------------


def test_same_seed_same_probabilities_bitwise(seeded_db, bundled):
    with TemplateStore.open(seeded_db) as store:
        a = load_classifier(store, 3, cache=False)
        b = load_classifier(store, 3, cache=False)
        c = load_classifier(store, 4, cache=False)
    assert a is not b and a.source == b.source == "trained"
    assert a.to_json() == b.to_json()
    for obj in bundled:
        assert classify(obj, a).probabilities == classify(obj, b).probabilities  # exact equality
    assert a.to_json()["coefs"] != c.to_json()["coefs"]


def test_forward_pass_matches_sklearn():
    from sklearn.neural_network import MLPClassifier

    rng = np.random.default_rng(0)
    n_in = len(classifier.INPUT_NAMES)
    x = rng.normal(size=(60, n_in))
    for n_classes in (2, 3):
        y = np.array([f"c{i % n_classes}" for i in range(60)])
        sk = MLPClassifier(hidden_layer_sizes=(8,), solver="lbfgs", max_iter=200, random_state=0).fit(x, y)
        ours = Classifier(
            classes=tuple(sk.classes_), categories=tuple(sk.classes_), mean=np.zeros(n_in), scale=np.ones(n_in),
            coefs=tuple(sk.coefs_), intercepts=tuple(sk.intercepts_), examples=(), examples_hash="", seed=0,
            fingerprint="",
        )
        np.testing.assert_allclose(ours.forward(x), sk.predict_proba(x), rtol=1e-10, atol=1e-12)


def test_json_cache_round_trip_and_corrupt_file(seeded_db, bundled, tmp_path):
    classifier.clear_memo()
    cache = tmp_path / "cache"
    with TemplateStore.open(seeded_db) as store:
        fresh = load_classifier(store, 0, cache_dir=cache)
        path = classifier.cache_path(store.examples_hash(), 0, cache)
        assert fresh.source == "trained" and path.is_file()
        assert load_classifier(store, 0, cache_dir=cache).source == "memo"
        classifier.clear_memo()
        cached = load_classifier(store, 0, cache_dir=cache)
        assert cached.source == "cache"
        for obj in bundled:
            assert classify(obj, cached).probabilities == classify(obj, fresh).probabilities
        classifier.clear_memo()
        path.write_text('{"format": "pregrasp.classifier", "coefs": "nonsense"')
        assert load_classifier(store, 0, cache_dir=cache).source == "trained"
        assert json.loads(path.read_text())["fingerprint"] == fresh.fingerprint  # rewritten
    classifier.clear_memo()


def test_changed_examples_change_the_hash_and_retrain(db_copy, tmp_path):
    classifier.clear_memo()
    cache = tmp_path / "cache"
    with TemplateStore.open(db_copy) as store:
        before = load_classifier(store, 0, cache_dir=cache)
        entry = yaml.safe_load((constants.BUNDLED_TEMPLATES / "heavy_box/keyboard.yaml").read_text())
        entry["mass"] = 1.3
        (tmp_path / "keyboard.yaml").write_text(yaml.safe_dump(entry, sort_keys=False))
        store.import_paths([tmp_path / "keyboard.yaml"])
        after = load_classifier(store, 0, cache_dir=cache)
        assert after.examples_hash == store.examples_hash() != before.examples_hash
        assert after.source == "trained" and after.fingerprint != before.fingerprint
        assert after.to_json()["coefs"] != before.to_json()["coefs"]
        assert sorted(p.name for p in cache.glob("*.json")) == sorted(
            [f"{before.examples_hash}-0.json", f"{after.examples_hash}-0.json"])
    classifier.clear_memo()


def _add_ball_category(store: TemplateStore, folder: Path) -> None:
    """A fifth category `ball` with two example objects (icospheres, meshes in ``folder/meshes``)."""
    meshes = folder / "meshes"
    entries = {
        "category.yaml": {"kind": "category", "name": "ball", "description": "balls (user-added)",
                          "preshapes": [], "manipulations": []},
        "tennis_ball.yaml": {"kind": "example_object", "name": "tennis_ball", "category": "ball",
                             "mesh": str(write_mesh(meshes, "tennis_ball", trimesh.creation.icosphere(3, 0.033), None)),
                             "mass": 0.058},
        "football.yaml": {"kind": "example_object", "name": "football", "category": "ball",
                          "mesh": str(write_mesh(meshes, "football", trimesh.creation.icosphere(3, 0.11), None)),
                          "mass": 0.43},
    }
    for name, data in entries.items():
        (folder / name).write_text(yaml.safe_dump(data, sort_keys=False))
    store.import_paths([folder / n for n in entries])


def test_user_added_category_is_learnt(db_copy, tmp_path, bundled):
    folder = tmp_path / "ball"
    folder.mkdir()
    with TemplateStore.open(db_copy) as store:
        _add_ball_category(store, folder)
        model = load_classifier(store, 0, cache=False)
    assert model.classes == ("ball", *CATEGORIES)
    assert {"tennis_ball", "football"} <= set(model.examples)
    path = write_mesh(tmp_path / "test", "handball", trimesh.creation.icosphere(3, 0.09), {"mass": 0.45})
    result = classify(assets.load_object(path), model)
    print(f"\nhandball with a user-added 'ball' category: {result.category} {result.probabilities}")
    assert result.category == "ball"
    assert set(result.probabilities) == set(model.classes)
    assert sum(result.probabilities.values()) == pytest.approx(1.0, abs=1e-12)
    others = {o.name: classify(o, model).category for o in bundled}
    print(f"bundled objects with 'ball' in the database: {others}")
    # the flat and box objects keep their classes; the round ones may move (the jug, the roundest
    # object there is, becomes a ball at seed 0: a known effect reported with the classifier)
    for name in ("cd", "ruler", "stapler", "dictionary", "food_box"):
        assert others[name] == EXPECTED[name], name


# ---------------------------------------------------------------------------------------------
# the phase
# ---------------------------------------------------------------------------------------------


def test_forced_category(model, bundled):
    cd = next(o for o in bundled if o.name == "cd")
    free = classify(cd, model)
    forced = classify(cd, model, force_category="heavy_box")
    assert (free.category, free.forced) == ("flat", False)
    assert (forced.category, forced.forced, forced.predicted) == ("heavy_box", True, "flat")
    assert forced.probabilities == free.probabilities
    with pytest.raises(InputError) as info:
        classify(cd, model, force_category="sphere")
    assert info.value.field == "--category" and "heavy_box" in str(info.value)


def test_result_fields(model, bundled):
    result = classify(bundled[0], model)
    d = result.to_dict()
    assert list(d["features"]) == list(FEATURE_NAMES)
    assert list(d["standardised"]) == list(classifier.INPUT_NAMES)
    assert sorted(d["probabilities"]) == CATEGORIES
    assert sum(d["probabilities"].values()) == pytest.approx(1.0, abs=1e-12)
    assert d["category"] == max(d["probabilities"], key=d["probabilities"].get)
    training = d["training"]
    assert training["seed"] == 0 and len(training["hash"]) == 64
    assert sorted(training["examples"]) == sorted(
        ["credit_card", "house_key", "tape_dispenser", "cassette_tape", "keyboard", "vga_splitter",
         "sugar_canister", "plant_pot"])
    assert training["augmentation"]["copies_per_example"] == classifier.JITTER_COPIES


def test_classify_plan_envelope(model, bundled):
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    trial = make_trial(next(o for o in bundled if o.name == "stapler"), scene, scene_path=constants.DEFAULT_SCENE)
    plan = classify_plan(trial, model)
    planio.check_plan(json.loads(planio.dumps(plan)), "test", phases=["classify"])
    assert plan["phase"] == "classify" and plan["seed"] == 0
    assert plan["object"]["pose_initial"] is None and plan["object"]["name"] == "stapler"
    assert plan["classify"]["category"] == "light_box"
    assert plan["result"]["success"] is True and "light_box" in plan["result"]["reason"]
    assert 0 < plan["timings"]["classify"] < 1.0
    assert plan["inputs"]["templates"]["examples_hash"] == model.examples_hash
    again = classify_plan(trial, model)
    plan.pop("timings"), again.pop("timings")
    assert planio.dumps(plan) == planio.dumps(again)


# ---------------------------------------------------------------------------------------------
# the command
# ---------------------------------------------------------------------------------------------


def test_cli_single_object_stdout_is_json(cli_env):
    code, out, err = run_cli("classify", str(constants.BUNDLED_OBJECTS / "ruler.obj"))
    assert code == 0, err
    plan = json.loads(out)
    assert plan["phase"] == "classify" and plan["classify"]["category"] == "flat"
    code, out, err = run_cli("classify", str(constants.BUNDLED_OBJECTS / "ruler.obj"), "--category", "cylinder")
    assert code == 0, err
    assert json.loads(out)["classify"]["category"] == "cylinder"


def test_cli_folder_to_jsonl_and_to_folder(cli_env):
    code, out, err = run_cli("classify", str(constants.BUNDLED_OBJECTS), "--seed", "0")
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == 8
    got = {p["object"]["name"]: p["classify"]["category"] for p in map(json.loads, lines)}
    assert sum(got[n] == EXPECTED[n] for n in EXPECTED) >= 7
    target = cli_env / "plans"
    code, out, err = run_cli("classify", str(constants.BUNDLED_OBJECTS), "-o", str(target))
    assert code == 0 and out == "", err
    files = sorted(p.name for p in target.iterdir())
    assert files == sorted(f"{n}.classify.json" for n in EXPECTED)
    plan = planio.read_plan(target / "cd.classify.json", phases=["classify"])
    assert plan["classify"]["category"] == got["cd"]


def test_cli_errors(cli_env, tmp_path):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "broken.obj").write_text("v 0 0 nan\nf 1 2 3\n")
    (bad / "broken.yaml").write_text("mass: 0.1\n")
    code, out, err = run_cli("classify", str(bad / "broken.obj"))
    assert code == 1 and out == ""
    assert err.startswith("Error: ") and "broken.obj" in err and "Traceback" not in err
    code, out, err = run_cli("classify", str(constants.BUNDLED_OBJECTS), "-o", str(tmp_path / "x.json"))
    assert code == 2 and out == "" and "folder" in err
    code, out, err = run_cli("classify", str(constants.BUNDLED_OBJECTS / "cd.obj"), "--category", "nope")
    assert code == 1 and out == ""
    assert err.startswith("Error: ") and "--category" in err and "nope" in err


def test_an_added_example_teaches_the_classifier_a_thin_heavy_object(db_copy, tmp_path, bundled):
    """The README's recipe: a 170 g phone is a light box to the shipped examples (all flat ones weigh
    under 10 g); with it imported as a flat example, a 5 mm plate and a coaster come out flat too,
    and the bundled objects keep their categories."""
    phone = write_mesh(tmp_path / "meshes", "phone", trimesh.creation.box((0.147, 0.071, 0.0078)), None)
    plate = write_mesh(tmp_path / "test", "plate", trimesh.creation.box((0.15, 0.10, 0.005)), {"mass": 0.1})
    coaster = write_mesh(tmp_path / "test", "coaster", trimesh.creation.cylinder(0.05, 0.005, sections=64),
                         {"mass": 0.02})
    with TemplateStore.open(db_copy) as store:
        before = load_classifier(store, 0, cache=False)
        entry = {"kind": "example_object", "name": "phone", "category": "flat", "mesh": str(phone), "mass": 0.17}
        (tmp_path / "phone.yaml").write_text(yaml.safe_dump(entry))
        store.import_paths([tmp_path / "phone.yaml"])
        after = load_classifier(store, 0, cache=False)
    objs = {p.stem: assets.load_object(p) for p in (plate, coaster)}
    assert {n: classify(o, before).category for n, o in objs.items()} == {"plate": "light_box", "coaster": "light_box"}
    assert {n: classify(o, after).category for n, o in objs.items()} == {"plate": "flat", "coaster": "flat"}
    assert {o.name: classify(o, after).category for o in bundled} == {o.name: classify(o, before).category
                                                                      for o in bundled}
