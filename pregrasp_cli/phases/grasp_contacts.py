"""Contact regions: where a hand link lies on the object, as point contacts at the region's extremes.

pybullet's closest-point query returns one point per pair of convex shapes, so a palm lying flat
on a face, or a phalanx along it, counts as a single point contact and cannot resist a torque.
A rigid planar contact region with Coulomb friction transmits exactly the wrenches of frictional
point contacts at the vertices of its convex hull (GraspIt's face contacts, Miller & Allen 2004).
This module finds those regions: every collision shape of a touching link is reduced to *core
points* with a radius (a box: a grid on its faces, radius 0; a capsule: points along its axis,
radius r; a sphere: its centre, radius r), the core points within ``tol`` of the object's
collision hulls are the region, and the region's extreme points in ``N_DIRECTIONS`` directions of
its own plane are the contacts. A point whose projection onto the hull misses the hull's face (past
an edge) is not in contact. With the true mesh given, a point farther than ``surface_tol`` from
it (a hull face bridging a concavity) is dropped.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from pregrasp_cli.geometry import project_to_surface
from pregrasp_cli.model import Contact

#: Grid points per box-face edge, and core points along a capsule's axis.
BOX_GRID = 6
CAPSULE_POINTS = 9
#: Directions (in the region's plane) whose extreme points become contacts.
N_DIRECTIONS = 8


def link_cores(shapes) -> tuple[np.ndarray, np.ndarray]:
    """Core points (n, 3) in the link frame and their radii (n,) from :meth:`World.link_shapes` rows."""
    pts, radii = [], []
    g = np.linspace(-0.5, 0.5, BOX_GRID)
    for kind, dims, T in shapes:
        if kind == "box":
            a, b = np.meshgrid(g, g)
            a, b = a.ravel(), b.ravel()
            local = []
            for axis in range(3):
                for side in (-0.5, 0.5):
                    p = np.zeros((a.size, 3))
                    p[:, axis] = side
                    p[:, (axis + 1) % 3], p[:, (axis + 2) % 3] = a, b
                    local.append(p)
            local = np.unique(np.vstack(local), axis=0) * np.asarray(dims, dtype=float)
            r = np.zeros(len(local))
        elif kind in ("capsule", "cylinder"):
            length, radius = dims
            local = np.zeros((CAPSULE_POINTS, 3))
            local[:, 2] = np.linspace(-0.5 * length, 0.5 * length, CAPSULE_POINTS)
            r = np.full(CAPSULE_POINTS, radius)
        elif kind == "sphere":
            local, r = np.zeros((1, 3)), np.array([dims[0]])
        else:
            continue  # meshes keep pybullet's single closest point
        pts.append(local @ T[:3, :3].T + T[:3, 3])
        radii.append(r)
    if not pts:
        return np.zeros((0, 3)), np.zeros(0)
    return np.vstack(pts), np.concatenate(radii)


def _read_hulls(path: Path) -> list[np.ndarray]:
    """Vertex arrays of the ``o`` groups of a decomposition OBJ."""
    groups: list[list[list[float]]] = []
    for line in Path(path).read_text().splitlines():
        if line.startswith("o ") or (line.startswith("v ") and not groups):
            groups.append([])
        if line.startswith("v "):
            groups[-1].append([float(x) for x in line.split()[1:4]])
    return [np.array(g) for g in groups if len(g) >= 4]


class HullSet:
    """The object's collision hulls as half-space sets (object frame): signed distances and normals.

    Parameters
    ----------
    parts : list of (m, 3) float
        Vertices of each convex hull (object frame).
    """

    def __init__(self, parts):
        self.planes = []
        for v in parts:
            try:
                eq = ConvexHull(np.asarray(v, dtype=float)).equations  # n.x + d <= 0 inside, n unit
            except (QhullError, ValueError):
                continue
            self.planes.append((eq[:, :3], eq[:, 3]))

    @classmethod
    def of_object(cls, mesh, collision: str, decomposition: Path | None = None) -> HullSet:
        """The hulls pybullet collides with: the decomposition's when ``collision == "vhacd"``,
        otherwise the mesh's convex hull."""
        if collision == "vhacd" and decomposition is not None:
            return cls(_read_hulls(decomposition))
        return cls([np.asarray(mesh.convex_hull.vertices, dtype=float)])

    def signed_distance(self, points: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """(n,) signed distances of ``points`` (n, 3) to the nearest hull face whose projection
        lands on the hull (``inf`` where none does) and (n, 3) outward normals there."""
        best = np.full(len(points), np.inf)
        normal = np.zeros((len(points), 3))
        for A, b in self.planes:
            s = points @ A.T + b
            k = np.argmax(s, axis=1)
            d = s[np.arange(len(points)), k]
            n = A[k]
            foot = points - d[:, None] * n
            on = np.max(foot @ A.T + b, axis=1) <= tol  # the foot lies on this hull, not past an edge
            better = on & (d < best)
            best[better], normal[better] = d[better], n[better]
        return best, normal


def region_contacts(link: str, points: np.ndarray, normals: np.ndarray) -> list[Contact]:
    """Extreme points of one link's contact region (points and outward normals, world) as Contacts."""
    if len(points) <= 2:
        idx = list(range(len(points)))
    else:
        centred = points - points.mean(axis=0)
        _, _, vt = np.linalg.svd(centred, full_matrices=False)
        angles = np.linspace(0.0, 2 * np.pi, N_DIRECTIONS, endpoint=False)
        dirs = np.outer(np.cos(angles), vt[0]) + np.outer(np.sin(angles), vt[1])
        idx = sorted(set(int(i) for i in np.argmax(centred @ dirs.T, axis=0)))
    return [Contact(link, tuple(float(x) for x in points[i]), tuple(float(x) for x in normals[i]), 0.0)
            for i in idx]


def link_region(cores: tuple[np.ndarray, np.ndarray], T_world_link: np.ndarray, T_world_object: np.ndarray,
                hulls: HullSet, tol: float, mesh=None, surface_tol: float = np.inf
                ) -> tuple[np.ndarray, np.ndarray]:
    """Contact region of one link: points on the object (n, 3) and outward normals (n, 3), world.

    A core point touches when its distance to the hulls minus its radius is at most ``tol``.
    """
    local, radius = cores
    if len(local) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    world = local @ T_world_link[:3, :3].T + T_world_link[:3, 3]
    R, t = T_world_object[:3, :3], T_world_object[:3, 3]
    obj = (world - t) @ R
    d, n = hulls.signed_distance(obj, tol)
    touch = d - radius <= tol
    if not np.any(touch):
        return np.zeros((0, 3)), np.zeros((0, 3))
    foot = obj[touch] - d[touch, None] * n[touch]
    n = n[touch]
    if mesh is not None and np.isfinite(surface_tol):
        _, _, gap = project_to_surface(mesh, foot)
        keep = np.atleast_1d(gap) <= surface_tol
        foot, n = foot[keep], n[keep]
    return foot @ R.T + t, n @ R.T
