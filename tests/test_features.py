"""Classifier features of meshes (features.py)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from pregrasp_cli import geometry as g
from pregrasp_cli.errors import InputError
from pregrasp_cli.features import FEATURE_DOCS, FEATURE_NAMES, object_features

MASS_FREE = [n for n in FEATURE_NAMES if n not in ("mass", "density")]


def _box(d=(0.1, 0.1, 0.1)):
    return trimesh.creation.box(d)


def _cylinder(radius=0.05, height=0.1, sections=32):
    return trimesh.creation.cylinder(radius=radius, height=height, sections=sections)


def test_keys_are_the_documented_feature_names_in_order():
    f = object_features(_box(), 1.0)
    assert tuple(f) == FEATURE_NAMES
    assert set(FEATURE_DOCS) == set(FEATURE_NAMES)
    assert all(isinstance(v, float) and math.isfinite(v) for v in f.values())


def test_box_dimensions_volume_and_ratios():
    f = object_features(_box((0.3, 0.1, 0.05)), 1.5)
    assert (f["dim_major"], f["dim_middle"], f["dim_minor"]) == pytest.approx((0.3, 0.1, 0.05))
    assert (f["footprint_major"], f["footprint_minor"], f["height"]) == pytest.approx((0.3, 0.1, 0.05))
    assert f["volume"] == pytest.approx(0.0015)
    assert f["density"] == pytest.approx(1000.0)
    assert f["fill_ratio"] == pytest.approx(1.0)
    assert f["flatness"] == pytest.approx(0.05 / 0.3)
    assert f["elongation"] == pytest.approx(1 - 0.1 / 0.3)
    assert f["height_ratio"] == pytest.approx(0.05 / 0.3)


def test_box_cylinder_and_plate_of_one_footprint_differ():
    box = object_features(_box((0.1, 0.1, 0.1)), 0.5)
    cyl = object_features(_cylinder(0.05, 0.1), 0.5)
    plate = object_features(_box((0.1, 0.1, 0.004)), 0.5)
    # a cylinder bends smoothly; boxes and plates only crease
    assert cyl["mean_curvature"] == pytest.approx(2 / 3, rel=0.02)  # side H * diameter = 1, caps 0
    assert box["mean_curvature"] == 0.0 and plate["mean_curvature"] == 0.0
    assert box["planar_share"] == pytest.approx(1.0) and plate["planar_share"] == pytest.approx(1.0)
    assert cyl["planar_share"] == pytest.approx(1 / 3, abs=0.02)  # the two caps of 6 pi R^2
    assert cyl["fill_ratio"] == pytest.approx(math.pi / 4, rel=0.01)
    # a plate is flat: thin, and its creases are short relative to its thickness
    assert plate["flatness"] < 0.05 < box["flatness"]
    assert plate["edge_curvature"] < 0.2 * box["edge_curvature"]
    assert box["edge_curvature"] == pytest.approx(math.pi / 2)  # pi (a+b+c) / area * minor


def test_curvature_and_planar_share_do_not_depend_on_tessellation():
    coarse = object_features(_cylinder(sections=32), 1.0)
    fine = object_features(_cylinder(sections=256), 1.0)
    for name in ("mean_curvature", "edge_curvature", "planar_share", "fill_ratio"):
        assert fine[name] == pytest.approx(coarse[name], rel=0.02), name
    sphere = object_features(trimesh.creation.icosphere(subdivisions=4, radius=0.05), 1.0)
    assert sphere["mean_curvature"] == pytest.approx(2.0, rel=0.02)  # H = 1/R times diameter 2R
    assert sphere["planar_share"] == 0.0


def test_a_subdivided_box_stays_planar():
    mesh = _box((0.2, 0.1, 0.05)).subdivide().subdivide()
    f = object_features(mesh, 1.0)
    assert f["planar_share"] == pytest.approx(1.0)
    assert f["mean_curvature"] == pytest.approx(0.0, abs=1e-12)


MESHES = {
    "box": lambda: _box((0.25, 0.12, 0.06)),
    "cylinder": lambda: _cylinder(0.04, 0.15),
    "plate": lambda: _box((0.09, 0.05, 0.002)),
}


@settings(max_examples=20, deadline=None)
@given(st.sampled_from(sorted(MESHES)), st.floats(-math.pi, math.pi), st.tuples(*[st.floats(-3, 3)] * 3))
def test_features_invariant_to_translation_and_yaw(name, yaw, shift):
    mesh = MESHES[name]()
    moved = mesh.copy()
    moved.apply_transform(g.yaw_transform(shift[0], shift[1], shift[2], yaw))
    a, b = object_features(mesh, 0.7), object_features(moved, 0.7)
    for key in FEATURE_NAMES:
        assert b[key] == pytest.approx(a[key], rel=1e-6, abs=1e-9), key


@pytest.mark.parametrize("s", [0.1, 3.0])
def test_dimensionless_features_invariant_to_scale(s):
    mesh = _cylinder(0.04, 0.15)
    a = object_features(mesh, 1.0)
    b = object_features(mesh.copy().apply_scale(s), 1.0)
    for key in ("mean_curvature", "edge_curvature", "planar_share", "fill_ratio", "flatness", "elongation"):
        assert b[key] == pytest.approx(a[key], rel=1e-6), key
    assert b["dim_major"] == pytest.approx(s * a["dim_major"])
    assert b["volume"] == pytest.approx(s**3 * a["volume"])


def test_mass_enters_only_mass_and_density():
    mesh = _cylinder()
    light, heavy = object_features(mesh, 0.2), object_features(mesh, 2.0)
    for key in MASS_FREE:
        assert light[key] == heavy[key], key
    assert heavy["mass"] == 2.0 and light["mass"] == 0.2
    assert heavy["density"] == pytest.approx(10 * light["density"])


def test_open_mesh_uses_the_convex_hull_volume():
    mesh = _box((0.2, 0.1, 0.1))
    opened = trimesh.Trimesh(mesh.vertices, mesh.faces[:-2], process=False)
    assert not opened.is_volume
    assert object_features(opened, 1.0)["volume"] == pytest.approx(0.002)


def test_deterministic():
    a = object_features(_cylinder(), 1.0)
    b = object_features(_cylinder(), 1.0)
    assert a == b


@pytest.mark.parametrize("mass", [0.0, -1.0, float("nan"), float("inf"), True, "1"])
def test_bad_mass_is_an_input_error(mass):
    with pytest.raises(InputError) as exc:
        object_features(_box(), mass)
    assert exc.value.field == "mass"


def test_degenerate_meshes_are_input_errors():
    with pytest.raises(InputError):
        object_features(trimesh.Trimesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=int)), 1.0)
    flat = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    with pytest.raises(InputError) as exc:
        object_features(flat, 1.0)
    assert exc.value.field == "mesh"
    with pytest.raises(InputError):
        object_features("not a mesh", 1.0)


def test_fast_on_a_5k_face_mesh():
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=0.05)  # 5120 faces
    assert len(mesh.faces) == 5120
    times = []
    for _ in range(5):
        fresh = mesh.copy()  # no cached adjacency
        t0 = time.perf_counter()
        object_features(fresh, 1.0)
        times.append(time.perf_counter() - t0)
    assert min(times) < 0.1  # target 30 ms; generous for a shared 2-core machine
