"""Tests for pregrasp_cli.assets and the bundled objects/scene (conventions.md "Objects", "Scenes")."""

from __future__ import annotations

import hashlib
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from pregrasp_cli import assets, constants
from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import pose_to_matrix, transform_points
from pregrasp_cli.model import Scene

# stated real-world bounding boxes (m) from the task brief; test objects, then database examples
TEST_OBJECTS = {
    "cd": ((0.120, 0.120, 0.0012), 0.016, "flat"),
    "ruler": ((0.300, 0.030, 0.003), 0.020, "flat"),
    "baseball_bat": ((0.710, 0.063, 0.063), 0.600, "light_box"),
    "stapler": ((0.160, 0.040, 0.055), 0.300, "light_box"),
    "dictionary": ((0.240, 0.170, 0.060), 1.500, "heavy_box"),
    "food_box": ((0.200, 0.150, 0.090), 0.800, "heavy_box"),
    "cookie_tin": ((0.200, 0.200, 0.090), 0.500, "cylinder"),
    "water_jug": ((None, 0.130, 0.280), 1.200, "cylinder"),  # x includes the handle
}
EXAMPLES = {
    "credit_card": ((0.0856, 0.05398, 0.00076), 0.005, "flat"),
    "house_key": ((0.060, 0.024, 0.0025), 0.008, "flat"),
    "tape_dispenser": ((0.150, 0.060, 0.070), 0.350, "light_box"),
    "cassette_tape": ((0.110, 0.070, 0.017), 0.060, "light_box"),
    "keyboard": ((0.440, 0.130, 0.030), 1.000, "heavy_box"),
    "vga_splitter": ((0.150, 0.100, 0.035), 0.800, "heavy_box"),
    "sugar_canister": ((0.110, 0.110, 0.160), 0.600, "cylinder"),
    "plant_pot": ((0.140, 0.140, 0.130), 1.000, "cylinder"),
}
BUNDLED = {**{k: (constants.BUNDLED_OBJECTS / f"{k}.obj", *v) for k, v in TEST_OBJECTS.items()},
           **{k: (constants.BUNDLED_OBJECTS / "examples" / f"{k}.obj", *v) for k, v in EXAMPLES.items()}}


def expect_error(fn, *args, match: str, field: str | None = None, file: Path | None = None, **kw) -> InputError:
    with pytest.raises(InputError, match=match) as info:
        fn(*args, **kw)
    err = info.value
    if field is not None:
        assert err.field == field
    if file is not None:
        assert err.file == str(file) and str(err).startswith(str(file))
    return err


# ---------------------------------------------------------------------------------------------
# bundled objects
# ---------------------------------------------------------------------------------------------


def test_bundled_folders_hold_exactly_the_named_objects():
    test_names = sorted(p.stem for p in constants.BUNDLED_OBJECTS.glob("*.obj"))
    example_names = sorted(p.stem for p in (constants.BUNDLED_OBJECTS / "examples").glob("*.obj"))
    assert test_names == sorted(TEST_OBJECTS)
    assert example_names == sorted(EXAMPLES)
    assert not set(test_names) & set(example_names)  # disjoint, as in the paper (Part C item 12)


@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_object_loads_with_real_size_and_mass(name):
    path, dims, mass, category = BUNDLED[name]
    obj = assets.load_object(path)
    assert obj.name == name and obj.spec.category == category
    assert obj.mass == pytest.approx(mass) and obj.mesh.mass == pytest.approx(mass, rel=1e-9)
    for got, want in zip(obj.extents, dims):
        if want is not None:
            assert got == pytest.approx(want, rel=0.02), (name, obj.extents)
    assert obj.watertight and obj.mass_source == "mesh" and obj.mesh.is_winding_consistent
    assert obj.volume > 0 and len(obj.mesh.faces) < 5000
    assert abs(obj.resting_offset) < 1e-9  # generated upright with the lowest point at z = 0
    assert "stand-in" in obj.spec.description and obj.spec.units == "m"
    assert np.all(np.linalg.eigvalsh(obj.inertia) > 0)
    assert len(obj.spec.sha256) == 64


def test_water_jug_handle_is_a_separate_closed_part_and_extends_x():
    obj = assets.load_object(constants.BUNDLED_OBJECTS / "water_jug.obj")
    parts = obj.mesh.split(only_watertight=False)
    assert len(parts) == 2 and all(p.is_watertight for p in parts)
    assert 0.15 < obj.extents[0] < 0.20


def test_generator_is_deterministic_and_bundled_files_are_current(tmp_path):
    spec = importlib.util.spec_from_file_location("make_objects", constants.REPO_ROOT / "scripts" / "make_objects.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rows = module.build(tmp_path / "objects")
    assert len(rows) == 16 and all(r["watertight"] for r in rows)
    for name, (path, *_rest) in BUNDLED.items():
        sub = "examples/" if name in EXAMPLES else ""
        for ext in ("obj", "yaml"):
            fresh = (tmp_path / "objects" / f"{sub}{name}.{ext}").read_bytes()
            assert hashlib.sha256(fresh).digest() == hashlib.sha256(path.with_suffix(f".{ext}").read_bytes()).digest()


# ---------------------------------------------------------------------------------------------
# loading: good cases
# ---------------------------------------------------------------------------------------------


def test_box_mass_properties_match_analytic(box_mesh_file):
    obj = assets.load_object(box_mesh_file)
    m, (a, b, c) = 0.2, (0.10, 0.06, 0.04)
    assert obj.mesh.density == pytest.approx(m / (a * b * c))
    assert np.allclose(obj.center_mass, 0, atol=1e-9)
    assert np.allclose(np.diag(obj.inertia), [m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12])
    assert obj.resting_offset == pytest.approx(0.02)
    assert obj.spec.mesh == str(box_mesh_file.resolve())


def test_mass_argument_overrides_sidecar_and_replaces_a_missing_one(box_mesh_file, write_object):
    assert assets.load_object(box_mesh_file, mass=0.5).mass == 0.5
    bare = write_object(trimesh.creation.icosphere(radius=0.03), "ball", None)
    obj = assets.load_object(bare, mass=0.1)
    assert obj.mass == 0.1 and obj.spec.category is None
    expect_error(assets.load_object, bare, match="no sidecar", file=bare)
    expect_error(assets.load_object, bare, mass=0.0, match="> 0", field="mass")


def test_millimetre_mesh_with_units_mm_is_converted(write_object):
    path = write_object(trimesh.creation.box((100.0, 60.0, 40.0)), "mmbox", {"mass": 0.2, "units": "mm"})
    obj = assets.load_object(path)
    assert np.allclose(obj.extents, [0.1, 0.06, 0.04]) and obj.spec.units == "mm"


def test_open_mesh_falls_back_to_convex_hull_volume(write_object):
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2])  # lid removed
    path = write_object(open_box, "open", {"mass": 0.4})
    obj = assets.load_object(path)
    assert not obj.watertight and obj.mass_source == "convex_hull"
    assert obj.volume == pytest.approx(1e-3) and obj.mass_mesh.mass == pytest.approx(0.4)
    assert np.allclose(obj.center_mass, 0, atol=1e-9)


@pytest.mark.parametrize("rel", ["duck_vhacd.obj", "objects/mug.obj"])
def test_real_pybullet_data_meshes_load(rel):
    import pybullet_data  # data files only, pybullet itself is not imported

    obj = assets.load_object(Path(pybullet_data.getDataPath()) / rel, mass=0.3)
    assert obj.mass_mesh.mass == pytest.approx(0.3)
    assert obj.volume > 0 and np.all(obj.extents > 0) and np.all(np.isfinite(obj.inertia))
    if rel == "objects/mug.obj":
        assert obj.mass_source == "convex_hull" and 0.05 < obj.extents.max() < 0.2


# ---------------------------------------------------------------------------------------------
# loading: bad input
# ---------------------------------------------------------------------------------------------


def test_missing_mesh_file(tmp_path):
    err = expect_error(assets.load_object, tmp_path / "nope.obj", match="not found", file=tmp_path / "nope.obj")
    assert "\n" not in str(err)  # one line


@pytest.mark.parametrize("ext, content", [("glb", b"NOTGLTF\x00garbage" * 4), ("stl", b"\x00\x01" * 7)])
def test_unreadable_mesh_is_wrapped_and_silent(tmp_path, capfd, ext, content):
    path = tmp_path / f"bad.{ext}"
    path.write_bytes(content)
    (tmp_path / "bad.yaml").write_text("mass: 1.0\n")
    expect_error(assets.load_object, path, match="cannot read|no faces|no triangle mesh", file=path)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_unknown_extension(tmp_path):
    path = tmp_path / "thing.txt"
    path.write_text("hello")
    err = expect_error(assets.load_object, path, mass=1.0, match="not a mesh file", file=path)
    assert "\n" not in str(err)  # one line


@pytest.mark.parametrize(
    "text, match",
    [
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces|no triangle mesh"),
        ("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0.1 0.1 0\nf 1 2 3\nf 2 4 3\n", "no volume"),
        ("v nan 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n", "NaN"),
    ],
    ids=["no-faces", "zero-volume", "nan-vertex"],
)
def test_degenerate_meshes(tmp_path, capfd, text, match):
    path = tmp_path / "bad.obj"
    path.write_text(text)
    expect_error(assets.load_object, path, mass=1.0, match=match, file=path)
    assert capfd.readouterr() == ("", "")


def test_millimetre_extent_without_units(write_object):
    path = write_object(trimesh.creation.box((100.0, 60.0, 40.0)), "mmbox", {"mass": 0.2})
    err = expect_error(assets.load_object, path, match="units: mm", field="units", file=path)
    assert f"{constants.MAX_OBJECT_EXTENT:g} m" in str(err)


@pytest.mark.parametrize(
    "sidecar, field, match",
    [
        ("category: flat\n", "mass", "missing"),
        ("mass: 0\n", "mass", "> 0"),
        ("mass: -1.5\n", "mass", "> 0"),
        ("mass: heavy\n", "mass", "number"),
        ("mass: 1.0\nunits: inch\n", "units", "m, mm"),
        ("mass: 1.0\nfriction: -0.2\n", "friction", "> 0"),
        ("mass: 1.0\nmas: 2\n", "mas", "unknown field"),
        ("- mass\n- 1.0\n", None, "must be a mapping"),
        ("mass: [1.0\n", None, "invalid YAML at line"),
    ],
)
def test_bad_sidecar(write_object, sidecar, field, match):
    path = write_object(trimesh.creation.box((0.1, 0.1, 0.1)), "b", {})
    side = path.with_suffix(".yaml")
    side.write_text(sidecar)
    err = expect_error(assets.load_object, path, match=match, file=side)
    assert err.field == field


# ---------------------------------------------------------------------------------------------
# batches
# ---------------------------------------------------------------------------------------------


def test_folder_batch_sorted_and_deterministic(write_object, tmp_path):
    folder = tmp_path / "batch"
    write_object(trimesh.creation.box((0.1, 0.1, 0.1)), "zeta", {"mass": 1.0}, folder=folder)
    write_object(trimesh.creation.cylinder(0.03, 0.1), "alpha", {"mass": 0.5}, ext="stl", folder=folder)
    (folder / "notes.txt").write_text("not a mesh")
    (folder / "sub").mkdir()
    write_object(trimesh.creation.box((0.1, 0.1, 0.1)), "nested", {"mass": 1.0}, folder=folder / "sub")
    extra = write_object(trimesh.creation.icosphere(radius=0.02), "mid", {"mass": 0.1})
    objs = assets.discover_objects([folder, extra])
    assert [o.name for o in objs] == ["alpha", "mid", "zeta"]
    assert [o.spec.sha256 for o in objs] == [o.spec.sha256 for o in assets.discover_objects([extra, folder])]


def test_folder_batch_errors(write_object, tmp_path):
    folder = tmp_path / "batch"
    write_object(trimesh.creation.box((0.1, 0.1, 0.1)), "withside", {"mass": 1.0}, folder=folder)
    lonely = write_object(trimesh.creation.box((0.1, 0.1, 0.1)), "lonely", None, folder=folder)
    expect_error(assets.discover_objects, [folder], match="no sidecar", file=lonely)
    assert [o.mass for o in assets.discover_objects([folder], mass=2.0)] == [2.0, 2.0]
    empty = tmp_path / "empty"
    empty.mkdir()
    expect_error(assets.discover_objects, [empty], match="no mesh files", file=empty)
    expect_error(assets.discover_objects, [tmp_path / "missing"], match="not found")
    other = write_object(trimesh.creation.box((0.1, 0.1, 0.1)), "withside", {"mass": 1.0}, folder=tmp_path / "o")
    expect_error(assets.discover_objects, [folder, other], mass=1.0, match="two objects are named")


def test_bundled_objects_folder_is_a_batch():
    objs = assets.discover_objects([constants.BUNDLED_OBJECTS])  # not recursive: examples/ excluded
    assert [o.name for o in objs] == sorted(TEST_OBJECTS)


# ---------------------------------------------------------------------------------------------
# scenes
# ---------------------------------------------------------------------------------------------


def scene_data() -> dict:
    return yaml.safe_load(constants.DEFAULT_SCENE.read_text())


def write_scene(tmp_path, data) -> Path:
    path = tmp_path / "scene.yaml"
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def test_default_scene_reproduces_a10():
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    assert isinstance(scene, Scene)
    assert scene.robot.arm == "pybullet_data:kuka_iiwa/model.urdf"  # kept portable for plans
    assert assets.resolve_resource(scene.robot.arm, constants.DEFAULT_SCENE.parent).is_file()
    pl = scene.placement
    assert sorted(pl.size) == [0.6, 1.2] and pl.count == 18 and pl.reachability == "redraw"
    # shifted to the robot's right (-y); the kuka stands 0.2 m right of the robot centre
    assert pl.center[1] - scene.robot.base_pose.position[1] == pytest.approx(-0.2)
    assert pl.center[0] > scene.robot.base_pose.position[0]
    assert scene.friction.hand_object == 1.0 and scene.friction.object_table == 0.3
    assert 0.7 <= scene.table.height <= 0.75
    # the base stands on a pedestal above the top (the shoulder 0.54 m above it) and 0.25 m behind the near edge
    assert scene.robot.base_pose.position[2] == pytest.approx(scene.table.height + 0.18)
    assert scene.table.center[0] - scene.table.size[0] / 2 == pytest.approx(0.25)


def test_default_scene_region_mostly_within_reach():
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    obj_pose = assets.sample_placements(_box_obj(), scene)
    base = np.array(scene.robot.base_pose.position[:2])
    d = [np.linalg.norm(np.array(p.position[:2]) - base) for p in obj_pose]
    assert np.mean(np.array(d) < 0.8) > 0.5


@pytest.mark.parametrize(
    "edit, field, match",
    [
        (lambda d: d["table"].pop("height"), "table.height", "missing"),
        (lambda d: d["table"].__setitem__("height", "high"), "table.height", "number"),
        (lambda d: d["table"].__setitem__("size", [1.0, -1.6, 0.05]), "table.size[1]", "> 0"),
        (lambda d: d["placement"].__setitem__("count", 0), "placement.count", ">= 1"),
        (lambda d: d["placement"].__setitem__("reachability", "maybe"), "placement.reachability", "redraw"),
        (lambda d: d["placement"].__setitem__("center", [3.0, 0.0]), "placement", "table top"),
        (lambda d: d["friction"].__setitem__("hand_object", 0.2), "friction.hand_object", "exceed"),
        (lambda d: d["robot"].__setitem__("arm", "nowhere/arm.urdf"), "robot.arm", "not found"),
        (lambda d: d.pop("robot"), "robot", "missing"),
        (lambda d: d["robot"]["base_pose"].__setitem__("position", [0, 0]), "robot.base_pose.position", "3"),
    ],
)
def test_bad_scene_fields(tmp_path, edit, field, match):
    data = scene_data()
    edit(data)
    path = write_scene(tmp_path, data)
    err = expect_error(assets.load_scene, path, match=match, field=field, file=path)
    assert field in str(err) and "\n" not in str(err)  # the field named, on one line


@pytest.mark.parametrize("text, match", [("- a\n- b\n", "must be a mapping"), ("table: {size: [1, 2\n", "invalid YAML at line")])
def test_scene_not_mapping_or_bad_syntax(tmp_path, text, match):
    path = write_scene(tmp_path, text)
    err = expect_error(assets.load_scene, path, match=match, file=path)
    assert "\n" not in str(err)  # one line


def test_missing_scene(tmp_path):
    err = expect_error(assets.load_scene, tmp_path / "none.yaml", match="scene not found", file=tmp_path / "none.yaml")
    assert "\n" not in str(err)  # one line


def test_relative_arm_path_resolved_against_scene(tmp_path):
    (tmp_path / "arm.urdf").write_text("<robot name='a'/>")
    data = scene_data()
    data["robot"]["arm"] = "arm.urdf"
    scene = assets.load_scene(write_scene(tmp_path, data))
    assert scene.robot.arm == str((tmp_path / "arm.urdf").resolve())


# ---------------------------------------------------------------------------------------------
# placements
# ---------------------------------------------------------------------------------------------


def _box_obj(name: str = "box") -> assets.LoadedObject:
    mesh = trimesh.creation.box((0.1, 0.06, 0.04))
    mesh.density = 1.0
    spec = assets.ObjectSpec(name=name, mesh=f"{name}.obj", mass=0.2, sha256="0" * 64)
    return assets.LoadedObject(spec=spec, mesh=mesh)


def test_pose_on_table_rests_mesh_on_top():
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    obj = assets.load_object(constants.BUNDLED_OBJECTS / "water_jug.obj")
    pose = assets.object_pose_on_table(obj, scene, 0.5, -0.3, 1.0)
    world = transform_points(pose_to_matrix(pose), obj.mesh.vertices)
    assert world[:, 2].min() == pytest.approx(scene.table.height, abs=1e-9)
    assert pose.position[:2] == pytest.approx((0.5, -0.3))
    assert 2 * math.atan2(pose.quat_xyzw[2], pose.quat_xyzw[3]) == pytest.approx(1.0)


def test_sampling_deterministic_inside_region_and_resting(box_mesh_file):
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    obj = assets.load_object(box_mesh_file)
    a = assets.sample_placements(obj, scene)
    b = assets.sample_placements(obj, scene)
    assert a == b and len(a) == scene.placement.count
    other = assets.sample_placements(_box_obj("other"), scene)
    assert [p.position for p in other] != [p.position for p in a]  # stream depends on the name
    pl = scene.placement
    for p in a:
        for k in range(2):
            assert abs(p.position[k] - pl.center[k]) <= pl.size[k] / 2
        assert p.position[2] == pytest.approx(scene.table.height + 0.02)
        assert p.quat_xyzw[0] == 0.0 and p.quat_xyzw[1] == 0.0
    assert len({round(p.position[0], 9) for p in a}) == len(a)


def _counting_reachable():
    """A reachability test (y > -0.2) and the list of the poses it was asked about."""
    calls = []

    def reachable(pose):
        calls.append(pose)
        return pose.position[1] > -0.2
    return reachable, calls


def test_sampling_redraws_unreachable_and_gives_up():
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    obj = _box_obj()
    reachable, calls = _counting_reachable()
    poses = assets.sample_placements(obj, scene, reachable)
    assert len(poses) == 18 and all(p.position[1] > -0.2 for p in poses) and len(calls) > 18
    expect_error(assets.sample_placements, obj, scene, lambda p: False, scene_file="s.yaml",
                 match="after 1000 draws", field="placement.max_draws")
    import dataclasses

    ignore = dataclasses.replace(scene, placement=dataclasses.replace(scene.placement, reachability="ignore"))
    assert len(assets.sample_placements(obj, ignore, lambda p: False)) == 18


def test_a_mesh_far_from_its_origin_is_named_when_no_placement_is_reachable():
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    near, far = _box_obj(), _box_obj("far")
    far.mesh.apply_translation((1.0, 2.0, 0.0))  # a CAD export: the part 2.2 m from the file's origin
    with pytest.raises(InputError) as info:
        assets.sample_placements(far, scene, lambda p: False)
    assert "lies 2.24 m from its frame's origin" in str(info.value)
    with pytest.raises(InputError) as info:
        assets.sample_placements(near, scene, lambda p: False)
    assert "origin" not in str(info.value)


def test_the_first_placements_are_the_full_lists_first_and_test_fewer_draws():
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    obj = _box_obj()
    reachable, calls = _counting_reachable()
    full = assets.sample_placements(obj, scene, reachable)
    n_full = len(calls)
    calls.clear()
    first = assets.sample_placements(obj, scene, reachable, first=3)
    assert first == full[:3] and len(calls) < n_full
    assert assets.sample_placements(obj, scene, reachable, first=99) == full
