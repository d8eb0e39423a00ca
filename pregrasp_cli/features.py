"""Mesh features for the object classifier (method.md A7, Part C item 13).

:func:`object_features` turns a mesh in its resting pose (its own z axis up, conventions.md) and
the object's mass into a dict of named, unstandardised numbers. Every feature is invariant to
translating the mesh and to turning it about z (yaw); only ``mass`` and ``density`` depend on the
mass. Standardisation is the classifier's job.

Curvature is measured on the triangle edges. For an interior edge of length l between two faces
whose normals differ by the dihedral angle theta, the integral of the mean curvature H over the
surface near the edge is ``theta * l / 2``; so ``sum(theta * l) / (2 * area)`` is the area-weighted
mean |H| of the mesh (1/m). A box has all of its curvature on its sharp edges and none on its
faces, a cylinder has it spread over its side; summing over every edge would give the two about the
same value (both equal pi * mean width / area for convex bodies), so the edges are split at
:data:`SHARP_EDGE_ANGLE` into *smooth* curvature (surfaces that bend) and *edge* curvature (creases).
Both are made dimensionless by the minor dimension of the object (for a cylinder's side, H times
the diameter is 1).
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError

from pregrasp_cli.errors import InputError

#: Dihedral angle (rad) from which an edge counts as a crease (sharp edge) rather than a sampled
#: smooth bend. 40 deg: a 32-section cylinder bends by 11.25 deg per edge, a box edge is 90 deg;
#: prisms with up to 8 sides (45 deg) count as boxes.
SHARP_EDGE_ANGLE = np.radians(40.0)
#: Faces joined by edges bending less than this (rad) are grown into one candidate planar region.
PLANAR_MERGE_ANGLE = np.radians(1.0)
#: A region is flat if every face normal is within this angle (rad) of the region's mean normal.
PLANAR_SPREAD_ANGLE = np.radians(3.0)
#: A flat region counts as planar only if its width (area / (2 * largest distance of a vertex from its
#: centroid)) is at least this fraction of the minor dimension: the narrow facets that sample a
#: curved side do not count, while every face of a box does (its width >= minor / sqrt(2)).
PLANAR_MIN_WIDTH = 0.35
#: Dihedral angles below this (rad) are rounding noise of coplanar faces (arccos near 1) and count as 0.
ANGLE_NOISE = 1e-6

#: The keys of :func:`object_features`, in a stable order; :data:`FEATURE_DOCS` explains each.
FEATURE_NAMES = (
    "dim_major",
    "dim_middle",
    "dim_minor",
    "footprint_major",
    "footprint_minor",
    "height",
    "mass",
    "volume",
    "density",
    "fill_ratio",
    "mean_curvature",
    "edge_curvature",
    "planar_share",
    "flatness",
    "elongation",
    "height_ratio",
)

FEATURE_DOCS = {
    "dim_major": "largest of (footprint_major, footprint_minor, height), m",
    "dim_middle": "middle of the three, m",
    "dim_minor": "smallest of the three, m",
    "footprint_major": "longer side of the minimum-area rectangle around the x-y projection, m",
    "footprint_minor": "shorter side of that rectangle, m",
    "height": "z extent in the resting pose, m",
    "mass": "kg, as given",
    "volume": "mesh volume if it is a closed volume, else its convex hull's volume, m^3",
    "density": "mass / volume, kg/m^3",
    "fill_ratio": "volume / (footprint_major * footprint_minor * height): 1 for a box, pi/4 for an upright cylinder",
    "mean_curvature": "area-weighted mean |H| over smooth bends (edges below SHARP_EDGE_ANGLE) * dim_minor",
    "edge_curvature": "the same over sharp edges (creases) * dim_minor",
    "planar_share": "share of the surface area in planar regions (0..1)",
    "flatness": "dim_minor / dim_major (small = flat)",
    "elongation": "1 - dim_middle / dim_major (large = stick-like)",
    "height_ratio": "height / footprint_major (small = lying flat)",
}


def _check_mesh(mesh) -> None:
    if not isinstance(mesh, trimesh.Trimesh):
        raise InputError(f"expected a trimesh.Trimesh, got {type(mesh).__name__}", field="mesh")
    if len(mesh.faces) == 0:
        raise InputError("mesh has no faces", field="mesh")
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError("mesh has non-finite vertices", field="mesh")
    if not mesh.area > 0:
        raise InputError("mesh has zero surface area", field="mesh")


def min_area_rectangle(points_xy) -> tuple[float, float]:
    """Sides (major, minor) of the minimum-area rectangle around (n, 2) points.

    Rotating calipers on the convex hull: the best rectangle has a side on a hull edge
    (Freeman and Shapira 1975); the four extreme hull vertices for every edge direction are found by
    binary search on the monotone edge angles, so the cost is O(h log h) for h hull vertices
    (``trimesh.bounds.oriented_bounds_2D`` is O(h^2): 70 ms for a 1250-section cylinder).
    """
    xy = np.asarray(points_xy, dtype=float)
    try:
        hull = ConvexHull(xy)
    except QhullError:
        raise InputError("mesh footprint is degenerate (no area in x-y)", field="mesh") from None
    v = xy[hull.vertices]  # counter-clockwise
    e = np.roll(v, -1, axis=0) - v
    keep = np.linalg.norm(e, axis=1) > 1e-15
    v, e = v[keep], e[keep]
    alpha = np.arctan2(e[:, 1], e[:, 0])
    alpha = alpha[0] + (alpha - alpha[0]) % (2 * np.pi)  # increasing from alpha[0]
    h = len(v)

    def extreme(direction_angle: np.ndarray) -> np.ndarray:
        """Index of the hull vertex furthest along each direction (edges turn away there)."""
        beta = alpha[0] + (direction_angle + np.pi / 2 - alpha[0]) % (2 * np.pi)
        return np.searchsorted(alpha, beta) % h

    u = e / np.linalg.norm(e, axis=1)[:, None]
    n = np.column_stack((-u[:, 1], u[:, 0]))
    hi_u = np.einsum("ij,ij->i", v[extreme(alpha)], u)
    lo_u = np.einsum("ij,ij->i", v[extreme(alpha + np.pi)], u)
    hi_n = np.einsum("ij,ij->i", v[extreme(alpha + np.pi / 2)], n)
    lo_n = np.einsum("ij,ij->i", v, n)  # the edge itself is the extreme against n (n points inwards)
    width, depth = hi_u - lo_u, hi_n - lo_n
    best = int(np.argmin(width * depth))
    major, minor = sorted((float(width[best]), float(depth[best])), reverse=True)
    return major, minor


def footprint_dims(vertices) -> tuple[float, float]:
    """Sides (major, minor) of the minimum-area rectangle around the x-y projection of (n, 3) vertices.

    Independent of the mesh's yaw, unlike the axis-aligned footprint.
    """
    return min_area_rectangle(np.asarray(vertices, dtype=float)[:, :2])


def _planar_share(mesh: trimesh.Trimesh, angles: np.ndarray, length: float) -> float:
    """Share of the area in flat regions at least ``PLANAR_MIN_WIDTH * length`` wide."""
    n_faces = len(mesh.faces)
    pairs = mesh.face_adjacency[angles < PLANAR_MERGE_ANGLE]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n_faces, n_faces))
    n_regions, labels = connected_components(graph, directed=False)
    area_f = mesh.area_faces
    area_r = np.bincount(labels, area_f, n_regions)
    normals = mesh.face_normals
    sum_n = np.column_stack([np.bincount(labels, area_f * normals[:, i], n_regions) for i in range(3)])
    norm = np.linalg.norm(sum_n, axis=1)
    mean_n = sum_n / np.where(norm > 0, norm, 1.0)[:, None]
    cos_f = np.einsum("ij,ij->i", normals, mean_n[labels])
    min_cos = np.ones(n_regions)
    np.minimum.at(min_cos, labels, cos_f)
    flat = (norm > 0.5 * area_r) & (min_cos >= np.cos(PLANAR_SPREAD_ANGLE))
    centres = mesh.triangles_center
    centroid = np.column_stack([np.bincount(labels, area_f * centres[:, i], n_regions) for i in range(3)])
    centroid /= np.where(area_r > 0, area_r, 1.0)[:, None]
    tri = mesh.triangles
    reach_f = np.linalg.norm(tri - centroid[labels][:, None, :], axis=2).max(axis=1)
    reach = np.zeros(n_regions)
    np.maximum.at(reach, labels, reach_f)
    width = area_r / (2 * np.where(reach > 0, reach, np.inf))
    planar = flat & (width >= PLANAR_MIN_WIDTH * length)
    return float(area_r[planar].sum() / mesh.area)


def object_features(mesh: trimesh.Trimesh, mass: float) -> dict[str, float]:
    """Named classifier features of an object (keys and order: :data:`FEATURE_NAMES`).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        In its resting pose: z up (conventions.md). Any translation or yaw.
    mass : float
        kg, > 0.

    Returns
    -------
    dict[str, float]
        See :data:`FEATURE_DOCS` for each key. Deterministic; the mesh is not modified apart from
        trimesh's caches.
    """
    if isinstance(mass, bool) or not isinstance(mass, int | float | np.floating | np.integer):
        raise InputError(f"expected a number, got {mass!r:.40}", field="mass")
    mass = float(mass)
    if not np.isfinite(mass) or mass <= 0:
        raise InputError("must be a finite number > 0", field="mass")
    _check_mesh(mesh)
    vertices = np.asarray(mesh.vertices, dtype=float)
    height = float(np.ptp(vertices[:, 2]))
    fp_major, fp_minor = footprint_dims(vertices)
    dim_major, dim_middle, dim_minor = sorted((fp_major, fp_minor, height), reverse=True)
    if dim_minor <= 1e-9 * dim_major:
        raise InputError("mesh is flat along one axis (no thickness)", field="mesh")

    volume = float(mesh.volume) if mesh.is_volume else float(mesh.convex_hull.volume)
    if not volume > 0:
        raise InputError("mesh encloses no volume", field="mesh")

    angles = np.asarray(mesh.face_adjacency_angles, dtype=float)
    angles = np.where(angles < ANGLE_NOISE, 0.0, angles)
    edges = mesh.face_adjacency_edges
    lengths = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    bend = 0.5 * angles * lengths
    sharp = angles >= SHARP_EDGE_ANGLE
    area = float(mesh.area)
    mean_curvature = float(bend[~sharp].sum()) / area * dim_minor
    edge_curvature = float(bend[sharp].sum()) / area * dim_minor

    features = {
        "dim_major": dim_major,
        "dim_middle": dim_middle,
        "dim_minor": dim_minor,
        "footprint_major": fp_major,
        "footprint_minor": fp_minor,
        "height": height,
        "mass": mass,
        "volume": volume,
        "density": mass / volume,
        "fill_ratio": volume / (fp_major * fp_minor * height),
        "mean_curvature": mean_curvature,
        "edge_curvature": edge_curvature,
        "planar_share": _planar_share(mesh, angles, dim_minor),
        "flatness": dim_minor / dim_major,
        "elongation": 1.0 - dim_middle / dim_major,
        "height_ratio": height / fp_major,
    }
    return {name: float(features[name]) for name in FEATURE_NAMES}
