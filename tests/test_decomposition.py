"""Collision decompositions that follow the object's surface (sim/shapes.py: shells and slabs)."""

from __future__ import annotations

import numpy as np
import trimesh

from pregrasp_cli import assets, constants
from pregrasp_cli.sim import shapes


def _hulls(path):
    return shapes._obj_hulls(path.read_text())


def _worst_gap(mesh, hulls) -> float:
    """Largest distance (m) by which a hull strays outside the shell of ``mesh`` it follows best."""
    shells = mesh.split(only_watertight=False)
    return max(min(shapes.hull_gap(shell, h)[0] for shell in shells) for h in hulls)


def hourglass(r_end=0.05, r_waist=0.015, height=0.12) -> trimesh.Trimesh:
    """A closed solid of revolution about z, wide at both ends and narrow in the middle."""
    z = np.linspace(0.0, height, 13)
    r = r_waist + (r_end - r_waist) * ((2 * z / height - 1) ** 2)
    profile = np.c_[np.r_[0.0, r, 0.0], np.r_[0.0, z, height]]
    return trimesh.creation.revolve(profile, sections=32)


def test_slabs_follow_a_waist_that_one_hull_bridges():
    mesh = hourglass()
    assert mesh.is_watertight
    one = shapes.hull_gap(mesh, mesh.vertices)[0]
    assert one > 0.02  # the hull bridges the 35 mm deep waist
    slabs = shapes.slab_hulls(mesh)
    assert len(slabs) >= 2
    assert _worst_gap(mesh, slabs) <= shapes.SLAB_GAP
    # the slabs cover the whole solid: every vertex lies in some slab
    lo = min(float(np.min(s[:, 2])) for s in slabs)
    hi = max(float(np.max(s[:, 2])) for s in slabs)
    assert lo <= mesh.bounds[0, 2] + 1e-9 and hi >= mesh.bounds[1, 2] - 1e-9


def test_jug_decomposition_keeps_to_its_surface_and_leaves_the_handle_open(tmp_path):
    # the jug's handle is a separate tube sunk into its body: decomposed as one mesh, vhacd filled the
    # handle's loop with one slab and left the body one hull 17-19 mm off its neck and spout
    mesh = assets.load_object(constants.BUNDLED_OBJECTS / "water_jug.obj").mesh
    path = shapes.convex_decomposition(mesh, cache_dir=tmp_path)
    hulls = _hulls(path)
    assert len(hulls) >= 4
    assert _worst_gap(mesh, hulls) <= 1.5 * constants.SURFACE_TOLERANCE_DECOMPOSED
    # the middle of the handle's opening (between the body at x = 65 mm and the handle's inner side)
    # lies in no hull
    probe = np.array([0.082, 0.0, 0.17])
    for h in hulls:
        hull = trimesh.convex.convex_hull(h)
        outside = np.einsum("ij,ij->i", probe - hull.triangles[:, 0], hull.face_normals)
        assert np.max(outside) > 0.003  # at least 3 mm outside one face of every hull


def test_simplified_hull_drops_vertices_within_its_tolerance():
    ring = trimesh.creation.cylinder(radius=0.05, height=0.2, sections=96)
    full = np.asarray(ring.convex_hull.vertices)
    kept = shapes.simplified_hull(full, 0.002)
    assert len(kept) < len(full) / 2
    assert shapes._shrink(full, trimesh.convex.convex_hull(kept)) <= 0.002 + 1e-9
    assert set(map(tuple, kept)) <= set(map(tuple, full))  # a subset: the hull only shrinks
