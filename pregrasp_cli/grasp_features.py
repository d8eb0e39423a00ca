"""Graspable features of a mesh and candidate grasping sets (method.md B3 steps 1-2, Part C 17).

The paper segments laser range images into quadric patches grown from H-K seeds. Part C 17 allows
a first version built from mesh normals, which is what this module does (pure numpy/scipy/trimesh):

1. **Planar patches**: faces joined across edges whose dihedral angle is below ``planar_angle``,
   kept when every normal lies within ``planar_angle`` of the patch's mean normal and the patch
   is at least a fingertip diameter wide (narrower facets of a tessellated curve go to step 2).
2. **Curved patches**: the remaining faces grown across smooth edges (``smooth_angle``), then cut
   into sectors by the nearest world axis (+-x, +-y, +-z) of their normals so that every patch has
   a dominant normal and a closed curved surface yields opposing patches. Each is fitted with a
   sphere and a cylinder (least squares); the better fit gives the kind and the radius.
3. **Erosion**: patches smaller than a fingertip disc (pi r^2) or curved more tightly than the
   fingertip (radius < r) are dropped; planar intersection curves are trimmed by r at both ends.

Candidate grasping sets (B3 step 2) pair a thumb feature with one finger feature (both fingers on
it) or two (one each) whose normals oppose the thumb's and that lie beyond it along the thumb's
closing direction.

All geometry is in the world frame, metres. No pybullet; no rtree (closest points are computed
here in numpy).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from pregrasp_cli.errors import InputError

__all__ = [
    "Feature", "Section", "GraspingSet", "MeshQuery", "closest_points", "extract_features",
    "feature_section", "grasping_sets", "world_mesh", "aperture_height", "offset_segments",
    "line_hits",
]

PLANAR_ANGLE = np.radians(3.0)
SMOOTH_ANGLE = np.radians(30.0)
OPPOSITION_COS = np.cos(np.radians(45.0))  # normals oppose when n_t . n_f <= -cos(45 deg)
SAMPLE_STEP = 0.002  # m between samples of an intersection curve (Part C 18)
_AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


# ---------------------------------------------------------------------------------------------
# distances (numpy, chunked): closest points on triangles and the winding-number inside test
# ---------------------------------------------------------------------------------------------


def _closest_on_pairs(a, b, c, p):
    """Closest points on triangles (k, 3) x3 to points p (k, 3), pairwise (Ericson 5.1.5)."""
    ab, ac = b - a, c - a
    ap, bp, cp = p - a, p - b, p - c
    d1, d2 = (ab * ap).sum(-1), (ac * ap).sum(-1)
    d3, d4 = (ab * bp).sum(-1), (ac * bp).sum(-1)
    d5, d6 = (ab * cp).sum(-1), (ac * cp).sum(-1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        den = va + vb + vc
        v = np.where(den != 0, vb / den, 0.0)
        w = np.where(den != 0, vc / den, 0.0)
        res = a + ab * v[:, None] + ac * w[:, None]
        t_ab = np.nan_to_num(d1 / (d1 - d3))
        t_ac = np.nan_to_num(d2 / (d2 - d6))
        t_bc = np.nan_to_num((d4 - d3) / ((d4 - d3) + (d5 - d6)))
    res = np.where(((vc <= 0) & (d1 >= 0) & (d3 <= 0))[:, None], a + ab * t_ab[:, None], res)
    res = np.where(((vb <= 0) & (d2 >= 0) & (d6 <= 0))[:, None], a + ac * t_ac[:, None], res)
    m = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
    res = np.where(m[:, None], b + (c - b) * t_bc[:, None], res)
    res = np.where(((d1 <= 0) & (d2 <= 0))[:, None], a, res)
    res = np.where(((d3 >= 0) & (d4 <= d3))[:, None], b, res)
    return np.where(((d6 >= 0) & (d5 <= d6))[:, None], c, res)


def closest_points(triangles: np.ndarray, points: np.ndarray, chunk: int = 256):
    """Closest points on a triangle soup (bounding-sphere culling, then exact tests).

    Parameters
    ----------
    triangles : (n, 3, 3) float
    points : (m, 3) float

    Returns
    -------
    closest : (m, 3) float, distance : (m,) float, triangle : (m,) int
    """
    tri = np.asarray(triangles, float)
    pts = np.atleast_2d(np.asarray(points, float))
    centre = tri.mean(1)
    radius = np.linalg.norm(tri - centre[:, None], axis=2).max(1)
    out_p = np.empty_like(pts)
    out_d = np.empty(len(pts))
    out_i = np.empty(len(pts), int)
    for s in range(0, len(pts), chunk):
        p = pts[s:s + chunk]
        dc = np.linalg.norm(p[:, None, :] - centre[None], axis=2)  # (k, n)
        upper = (dc + radius).min(1)
        i, j = np.nonzero(dc - radius <= upper[:, None] + 1e-12)
        q = _closest_on_pairs(tri[j, 0], tri[j, 1], tri[j, 2], p[i])
        d = np.linalg.norm(q - p[i], axis=1)
        order = np.lexsort((d, i))
        first = order[np.r_[True, i[order][1:] != i[order][:-1]]]
        out_p[s + i[first]] = q[first]
        out_d[s + i[first]] = d[first]
        out_i[s + i[first]] = j[first]
    return out_p, out_d, out_i


def _winding(triangles: np.ndarray, points: np.ndarray, chunk: int = 64) -> np.ndarray:
    """(m,) generalised winding numbers of ``points`` (m, 3) w.r.t. ``triangles`` (n, 3, 3)."""
    out = np.empty(len(points))
    for s in range(0, len(points), chunk):
        r = triangles[None, :, :, :] - points[s:s + chunk, None, None, :]  # (k, n, 3, 3)
        a, b, c = r[..., 0, :], r[..., 1, :], r[..., 2, :]
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        num = (a * np.cross(b, c)).sum(-1)
        den = la * lb * lc + (a * b).sum(-1) * lc + (b * c).sum(-1) * la + (c * a).sum(-1) * lb
        out[s:s + chunk] = np.arctan2(num, den).sum(axis=1) / (2 * np.pi)
    return out


class MeshQuery:
    """Signed distances to a world-frame mesh (positive outside).

    The sign comes from the generalised winding number, so a mesh made of several closed,
    overlapping bodies (a cylinder plus a handle) is handled; an open mesh gives unsigned distances.
    """

    def __init__(self, mesh: trimesh.Trimesh):
        self.triangles = np.asarray(mesh.triangles, float)
        self.face_normals = np.asarray(mesh.face_normals, float)
        self.closed = bool(mesh.is_watertight) or _all_bodies_closed(mesh)

    def closest(self, points: np.ndarray):
        """(m, 3) points -> closest (m, 3), distance (m,), outward normal (m, 3)."""
        p, d, i = closest_points(self.triangles, points)
        return p, d, self.face_normals[i]

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """(m, 3) points -> (m,) signed distance, negative inside a closed mesh."""
        pts = np.atleast_2d(np.asarray(points, float))
        cp, d, i = closest_points(self.triangles, pts)
        if not self.closed:
            return d
        side = ((pts - cp) * self.face_normals[i]).sum(1) / np.maximum(d, 1e-12)
        sign = np.sign(side)
        unsure = (np.abs(side) < 0.5) | (d < 1e-9)  # closest point on an edge or vertex
        if unsure.any():
            sign[unsure] = np.where(_winding(self.triangles, pts[unsure]) > 0.5, -1.0, 1.0)
        return sign * d


def _all_bodies_closed(mesh: trimesh.Trimesh) -> bool:
    try:
        bodies = mesh.split(only_watertight=False)
    except Exception:  # noqa: BLE001 - graph back-end missing: treat the mesh as open
        return False
    return len(bodies) > 0 and all(b.is_watertight for b in bodies)


# ---------------------------------------------------------------------------------------------
# features
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Feature:
    """One graspable surface patch in the world frame.

    ``faces`` (k,) int face indices of the world mesh; ``normal`` (3,) area-weighted mean outward
    normal; ``centroid`` (3,); ``kind`` planar | sphere | cylinder; ``radius`` the fitted radius
    of curvature (inf for planar); ``z_range`` (2,) lowest and highest world z of the patch.
    """

    index: int
    kind: str
    faces: np.ndarray
    area: float
    normal: np.ndarray
    centroid: np.ndarray
    radius: float
    z_range: tuple[float, float]

    def to_dict(self) -> dict:
        return {
            "index": self.index, "kind": self.kind, "n_faces": int(len(self.faces)),
            "area": round(float(self.area), 8), "normal": [round(float(c), 6) for c in self.normal],
            "centroid": [round(float(c), 6) for c in self.centroid],
            "radius": None if not np.isfinite(self.radius) else round(float(self.radius), 6),
            "z_range": [round(float(z), 6) for z in self.z_range],
        }


def world_mesh(mesh: trimesh.Trimesh, T_world_object) -> trimesh.Trimesh:
    """A copy of ``mesh`` moved by ``T_world_object`` (4, 4); bad input -> InputError."""
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError("expected a non-empty triangle mesh", field="mesh")
    T = np.asarray(T_world_object, float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InputError("expected a finite (4, 4) transform", field="T_world_object")
    out = mesh.copy()
    out.apply_transform(T)
    out.merge_vertices()  # OBJ files often repeat vertices per face; adjacency needs them shared
    return out


def _components(n: int, pairs: np.ndarray) -> np.ndarray:
    if len(pairs) == 0:
        return np.arange(n)
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[1]


def _min_width(points: np.ndarray, normal: np.ndarray) -> float:
    """Narrowest extent of coplanar ``points`` (k, 3) with plane normal (3,) (PCA minor axis)."""
    q = points - points.mean(0)
    q = q - np.outer(q @ normal, normal)
    axes = np.linalg.eigh(q.T @ q)[1]
    return float(np.ptp(q @ axes[:, 1])) if len(points) >= 3 else 0.0


def _fit_sphere(points: np.ndarray) -> tuple[float, float]:
    """(radius, rms residual) of a least-squares sphere through ``points`` (k, 3)."""
    A = np.c_[2 * points, np.ones(len(points))]
    f = (points ** 2).sum(1)
    sol = np.linalg.lstsq(A, f, rcond=None)[0]
    c = sol[:3]
    r = float(np.sqrt(max(sol[3] + c @ c, 0.0)))
    return r, float(np.sqrt(np.mean((np.linalg.norm(points - c, axis=1) - r) ** 2)))


def _fit_cylinder(points: np.ndarray, normals: np.ndarray) -> tuple[float, float]:
    """(radius, rms residual) of a cylinder: axis = direction least present in the normals."""
    axis = np.linalg.eigh(normals.T @ normals)[1][:, 0]
    u = np.cross(axis, [1.0, 0, 0] if abs(axis[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    q = np.c_[points @ u, points @ v]
    A = np.c_[2 * q, np.ones(len(q))]
    sol = np.linalg.lstsq(A, (q ** 2).sum(1), rcond=None)[0]
    c = sol[:2]
    r = float(np.sqrt(max(sol[2] + c @ c, 0.0)))
    return r, float(np.sqrt(np.mean((np.linalg.norm(q - c, axis=1) - r) ** 2)))


def _make_feature(mesh, faces, kind_hint: str) -> tuple[str, float]:
    normals = mesh.face_normals[faces]
    mean = normals.mean(0) / max(np.linalg.norm(normals.mean(0)), 1e-12)
    if kind_hint == "planar" or np.all(normals @ mean >= np.cos(PLANAR_ANGLE)):
        return "planar", float("inf")
    pts = np.unique(mesh.faces[faces].ravel())
    points = mesh.vertices[pts]
    if len(points) < 5:
        return "sphere", 0.0  # too few points to fit: treated as too curved below
    ev = np.linalg.eigvalsh(normals.T @ normals)
    rc, ec = _fit_cylinder(points, normals)
    if ev[0] <= 0.01 * ev.sum():  # every normal is perpendicular to one axis: a cylinder
        return "cylinder", rc
    rs, es = _fit_sphere(points)
    return ("sphere", rs) if es <= ec else ("cylinder", rc)


def extract_features(
    mesh: trimesh.Trimesh, T_world_object=None, *, tip_radius: float = 0.008
) -> list[Feature]:
    """Graspable features of ``mesh`` placed at ``T_world_object`` (4, 4; identity when None).

    Returns features sorted by decreasing area; ``Feature.faces`` index the world mesh
    ``world_mesh(mesh, T_world_object)`` (same face order as ``mesh``).
    """
    m = world_mesh(mesh, np.eye(4) if T_world_object is None else T_world_object)
    n = len(m.faces)
    adj = np.asarray(m.face_adjacency, int).reshape(-1, 2)
    ang = np.asarray(m.face_adjacency_angles, float)
    normals = m.face_normals
    areas = m.area_faces
    groups: list[tuple[np.ndarray, str]] = []
    labels = _components(n, adj[ang < PLANAR_ANGLE])
    curved = np.zeros(n, bool)
    for lab in np.unique(labels):
        faces = np.flatnonzero(labels == lab)
        mean = (normals[faces] * areas[faces, None]).sum(0)
        mean /= max(np.linalg.norm(mean), 1e-12)
        flat = np.all(normals[faces] @ mean >= np.cos(PLANAR_ANGLE))
        if flat and _min_width(m.vertices[np.unique(m.faces[faces])], mean) >= 2 * tip_radius:
            groups.append((faces, "planar"))
        else:
            curved[faces] = True
    sector = np.argmax(normals @ _AXES.T, axis=1)
    keep = curved[adj[:, 0]] & curved[adj[:, 1]] & (ang < SMOOTH_ANGLE)
    keep &= sector[adj[:, 0]] == sector[adj[:, 1]]
    labels = _components(n, adj[keep])
    for lab in np.unique(labels[curved]):
        groups.append((np.flatnonzero((labels == lab) & curved), "curved"))
    features = []
    for faces, hint in groups:
        area = float(areas[faces].sum())
        if area < np.pi * tip_radius ** 2:
            continue  # eroded: smaller than a fingertip disc
        kind, radius = _make_feature(m, faces, hint)
        if radius < tip_radius:
            continue  # eroded: curved more tightly than the fingertip
        normal = (normals[faces] * areas[faces, None]).sum(0)
        if np.linalg.norm(normal) < 1e-9:
            continue
        z = m.vertices[m.faces[faces].ravel(), 2]
        centroid = (m.triangles_center[faces] * areas[faces, None]).sum(0) / area
        features.append((area, faces, kind, normal / np.linalg.norm(normal), centroid, radius,
                         (float(z.min()), float(z.max()))))
    features.sort(key=lambda f: (-round(f[0], 9), int(f[1][0])))
    return [Feature(i, f[2], f[1], f[0], f[3], f[4], f[5], f[6]) for i, f in enumerate(features)]


# ---------------------------------------------------------------------------------------------
# intersection with a horizontal plane
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Section:
    """A feature cut by the plane z = h: ``segments`` (k, 2, 2) world xy, ``normals2d`` (k, 2)
    unit in-plane outward normals, ``normals3d`` (k, 3), ``samples`` (s, 2) every 2 mm with
    ``sample_normals3d`` (s, 3) and ``sample_normals2d`` (s, 2)."""

    segments: np.ndarray
    normals2d: np.ndarray
    normals3d: np.ndarray
    samples: np.ndarray
    sample_normals3d: np.ndarray
    sample_normals2d: np.ndarray

    @property
    def empty(self) -> bool:
        return len(self.segments) == 0


def feature_section(mesh_w: trimesh.Trimesh, feature: Feature, h: float, *, trim: float = 0.0) -> Section:
    """The intersection curve of ``feature`` with the plane z = ``h``.

    Planar features are merged into one straight segment and trimmed by ``trim`` (the fingertip
    radius: erosion) at both ends; curved features keep their per-face segments.
    """
    tri = mesh_w.triangles[feature.faces]
    n3 = mesh_w.face_normals[feature.faces]
    d = tri[:, :, 2] - h
    d = np.where(np.abs(d) < 1e-12, 1e-12, d)
    pos = d > 0
    cut = pos.any(1) & ~pos.all(1)
    segs, nn = [], []
    for t, dd, nrm in zip(tri[cut], d[cut], n3[cut]):
        pts = []
        for i, j in ((0, 1), (1, 2), (2, 0)):
            if (dd[i] > 0) != (dd[j] > 0):
                s = dd[i] / (dd[i] - dd[j])
                pts.append(t[i] + s * (t[j] - t[i]))
        if len(pts) == 2:
            segs.append([pts[0][:2], pts[1][:2]])
            nn.append(nrm)
    e0 = np.zeros((0, 2))
    if not segs:
        return Section(np.zeros((0, 2, 2)), e0, np.zeros((0, 3)), e0, np.zeros((0, 3)), e0)
    segs = np.asarray(segs)
    n3c = np.asarray(nn)
    n2 = n3c[:, :2].copy()
    norm = np.linalg.norm(n2, axis=1)
    ok = norm > 1e-6
    segs, n3c, n2 = segs[ok], n3c[ok], n2[ok] / norm[ok, None]
    if len(segs) and feature.kind == "planar":
        nrm = n2.mean(0)
        nrm /= np.linalg.norm(nrm)
        t = np.array([-nrm[1], nrm[0]])
        pts = segs.reshape(-1, 2)
        s = pts @ t
        lo, hi = s.min() + trim, s.max() - trim
        if hi <= lo:
            segs = segs[:0]
        else:
            off = float(np.mean(pts @ nrm))
            segs = np.array([[lo * t + off * nrm, hi * t + off * nrm]])
            n3c = n3c.mean(0, keepdims=True) / np.linalg.norm(n3c.mean(0))
            n2 = nrm[None]
    samples, sn3, sn2 = [], [], []
    for (a, b), m3, m2 in zip(segs, n3c, n2):
        k = max(1, int(np.ceil(np.linalg.norm(b - a) / SAMPLE_STEP)))
        f = (np.arange(k) + 0.5) / k
        samples.append(a + f[:, None] * (b - a))
        sn3.append(np.repeat(m3[None], k, 0))
        sn2.append(np.repeat(m2[None], k, 0))
    if not samples:
        return Section(np.zeros((0, 2, 2)), e0, np.zeros((0, 3)), e0, np.zeros((0, 3)), e0)
    return Section(segs, n2, n3c, np.vstack(samples), np.vstack(sn3), np.vstack(sn2))


# ---------------------------------------------------------------------------------------------
# grasping sets
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GraspingSet:
    """Thumb feature index and finger feature indices (one: both fingers on it; two: one each)."""

    thumb: int
    fingers: tuple[int, ...]

    def to_dict(self) -> dict:
        return {"thumb": self.thumb, "fingers": list(self.fingers)}


def _opposes(t: Feature, f: Feature) -> bool:
    if float(t.normal @ f.normal) > -OPPOSITION_COS:
        return False
    return float((f.centroid - t.centroid) @ -t.normal) > 0.0  # f lies beyond t along its closing


def grasping_sets(features: list[Feature], *, hook_centre=None) -> list[GraspingSet]:
    """All sets of 2 or 3 features where the finger feature(s) oppose the thumb feature.

    With ``hook_centre`` (3,) (the object's centroid) only finger features whose outward normal
    faces that centre are kept: the fingers pull on the inside of a handle (HOOK).
    """
    out = []
    for t in features:
        opp = [f.index for f in features if f.index != t.index and _opposes(t, f)]
        if hook_centre is not None:
            c = np.asarray(hook_centre, float)
            opp = [i for i in opp if float((c - features[i].centroid) @ features[i].normal) > 0]
        out.extend(GraspingSet(t.index, (f,)) for f in opp)
        out.extend(GraspingSet(t.index, pair) for pair in itertools.combinations(opp, 2))
    return out


# ---------------------------------------------------------------------------------------------
# aperture plane (B3 step 5.3-5.4, Part C 18) and 2-D ray casts in it
# ---------------------------------------------------------------------------------------------


def aperture_height(mesh_w: trimesh.Trimesh, feats: list[Feature], z_min: float, *, trim: float,
                    step: float = 0.001):
    """Height of the horizontal aperture plane for a set of features.

    The plane must cut every feature (and lie at or above ``z_min``); among the heights of that
    range, in ``step`` steps, it maximises the mean over features (equal weights) of the mean
    cos^2 of the angle between the plane and the surface normals sampled every 2 mm along the cut
    curves. When every feature is planar, or several heights tie, the middle is taken.

    Returns (h, cos2, sections) or (None, reason, None).
    """
    lo = max(max(f.z_range[0] for f in feats), z_min)
    hi = min(f.z_range[1] for f in feats)
    if hi - lo < 1e-6:
        return None, "the features share no plane height above the table clearance", None
    hs = np.arange(lo + step / 2, hi, step) if hi - lo > step else np.array([(lo + hi) / 2])
    scores = np.full(len(hs), -1.0)
    for k, h in enumerate(hs):
        vals = []
        for f in feats:
            sec = feature_section(mesh_w, f, float(h), trim=trim)
            if sec.empty:
                break
            vals.append(float(np.mean(1.0 - sec.sample_normals3d[:, 2] ** 2)))
        else:
            scores[k] = float(np.mean(vals))
    valid = np.flatnonzero(scores >= 0)
    if len(valid) == 0:
        return None, "no plane height cuts every (eroded) feature", None
    if all(f.kind == "planar" for f in feats):
        pick = valid
    else:
        pick = valid[scores[valid] >= scores[valid].max() - 1e-9]
    h = float(0.5 * (hs[pick[0]] + hs[pick[-1]]))
    secs = [feature_section(mesh_w, f, h, trim=trim) for f in feats]
    if any(s.empty for s in secs):  # middle of a split tie: fall back to the best sample
        h = float(hs[pick[len(pick) // 2]])
        secs = [feature_section(mesh_w, f, h, trim=trim) for f in feats]
    cos2 = float(np.mean([np.mean(1.0 - s.sample_normals3d[:, 2] ** 2) for s in secs]))
    return h, cos2, secs


def offset_segments(sec: Section, offset: float, extend: float = 0.0) -> np.ndarray:
    """(k, 2, 2) segments moved ``offset`` along their normals (3-D distance) and lengthened."""
    if sec.empty:
        return np.zeros((0, 2, 2))
    scale = offset / np.maximum(np.linalg.norm(sec.normals3d[:, :2], axis=1), 1e-6)
    segs = sec.segments + (sec.normals2d * scale[:, None])[:, None, :]
    d = segs[:, 1] - segs[:, 0]
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    return np.stack([segs[:, 0] - extend * d, segs[:, 1] + extend * d], axis=1)


def line_hits(p0, w, segs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameters t (all real t) where the line p0 + t w (2,) crosses segments (k, 2, 2).

    Returns (t, segment index), sorted by t.
    """
    p0, w = np.asarray(p0, float), np.asarray(w, float)
    if len(segs) == 0:
        return np.zeros(0), np.zeros(0, int)
    a, e = segs[:, 0], segs[:, 1] - segs[:, 0]
    den = w[0] * e[:, 1] - w[1] * e[:, 0]
    r = a - p0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (r[:, 0] * e[:, 1] - r[:, 1] * e[:, 0]) / den
        s = (r[:, 0] * w[1] - r[:, 1] * w[0]) / den
    ok = (np.abs(den) > 1e-12) & (s >= -1e-9) & (s <= 1 + 1e-9)
    idx = np.flatnonzero(ok)
    order = np.argsort(t[idx], kind="stable")
    return t[idx][order], idx[order]
