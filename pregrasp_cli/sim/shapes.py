"""Collision geometry for dynamic objects: mass properties, convexity, cached convex decomposition.

pybullet gives a concave trimesh body with mass > 0 zero inertia (it cannot rotate), so a
dynamic object gets either one convex hull (convex meshes) or a compound of convex hulls from
``pybullet.vhacd``. The decomposition costs about a second, so it is cached on disk by a hash of
the geometry in ``constants.user_cache_dir() / "vhacd"``. ``p.vhacd`` segfaults on some inputs
(for instance pybullet_data's multi-object ``duck_vhacd.obj``) and prints to the C-level stdout,
so it runs in a child process with its output discarded; the result is moved into the cache
with an atomic rename so that concurrent workers never see half a file.

Two rules keep the hulls on the object's surface, where fingers touch it (a contact more than
``constants.SURFACE_TOLERANCE_DECOMPOSED`` off the mesh does not count for a grasp):

- a mesh made of a few closed shells (a jug whose handle is a separate tube sunk into the body) is
  decomposed shell by shell: vhacd voxelises overlapping shells as one solid and fills the loop
  they close, so the handle became one slab and the body's hull took in the handle's roots;
- a shell that vhacd leaves as one hull straying more than :data:`SLAB_GAP` from the shell's
  surface (vhacd does not split the jug's body, whose spout and neck lie up to 17 mm inside its
  hull) is cut into horizontal slabs (:func:`slab_hulls`; z is the object's upright axis), each
  cut at the height where the slab's hull strays most.

The hulls of such a decomposition are thinned (:func:`simplified_hull`, at most :data:`SLAB_SIMPLIFY`
inwards); a mesh neither rule applies to keeps vhacd's file byte for byte.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from pregrasp_cli import constants
from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import project_to_surface

log = logging.getLogger(__name__)

#: Parameters of ``pybullet.vhacd``; part of the cache key, so changing them invalidates the cache.
VHACD_PARAMS = {"resolution": 100000, "concavity": 0.0025, "maxNumVerticesPerCH": 64, "minVolumePerCH": 0.0001}
VHACD_TIMEOUT = 60.0  # s; a failure is cached, so no later trial waits again
#: Meshes thinner than this (smallest extent, m) get their convex hull: vhacd's voxel grid cannot
#: resolve them (it stalls on a 1.2 mm CD), and a fingertip cannot feel their holes anyway.
THIN_EXTENT = 0.005
#: A mesh whose volume is within this fraction of its convex hull's counts as convex.
CONVEX_TOLERANCE = 0.01
#: A mesh of 2 .. MAX_SHELLS closed shells is decomposed shell by shell (more: as one mesh).
MAX_SHELLS = 8
#: A single hull straying farther than this (m) from its shell's surface is refined into slabs.
SLAB_GAP = 0.010
#: Cuts into slabs at most this deep; a slab is never thinner than MIN_SLAB (m).
SLAB_DEPTH = 4
MIN_SLAB = 0.01
#: Points sampled on a hull's surface to measure how far it strays from the shell.
GAP_SAMPLES = 500
#: A hull of a split or refined decomposition drops the vertices it can lose while shrinking by at
#: most this (m): fewer vertices, cheaper distance queries (a slab of the jug's body has 318).
SLAB_SIMPLIFY = 0.003

_VHACD_SCRIPT = (
    "import sys, json, pybullet as p\n"
    "p.connect(p.DIRECT)\n"
    "p.vhacd(sys.argv[1], sys.argv[2], sys.argv[3], **json.loads(sys.argv[4]))\n"
)


@contextlib.contextmanager
def silence_stdout(stderr: bool = False) -> Iterator[None]:
    """Redirect the C-level file descriptor 1 (and 2 if ``stderr``) to ``/dev/null``.

    pybullet's loaders print from C, below ``sys.stdout``; without this a JSON stream on
    stdout breaks. Python-level buffers are flushed first so that nothing is lost or reordered.
    """
    fds = [1, 2] if stderr else [1]
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved = []
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
    except OSError:  # pragma: no cover - no /dev/null
        yield
        return
    try:
        for fd in fds:
            try:
                saved.append((fd, os.dup(fd)))
            except OSError:  # fd not open (e.g. a daemon): nothing to silence
                continue
            os.dup2(devnull, fd)
        yield
    finally:
        _flush_c_stdio()
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def _flush_c_stdio() -> None:
    """fflush(NULL): C stdio buffers output to a pipe; flush it while fd 1 still points at /dev/null."""
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None).fflush(None)


@dataclass(frozen=True)
class MassProperties:
    """Mass properties in the mesh frame.

    Attributes
    ----------
    mass : float
    center : (3,) float
        Centre of mass in the mesh frame.
    principal_axes : (3, 3) float
        Rotation whose columns are the principal axes (a right-handed frame).
    principal_inertia : (3,) float
        Principal moments of inertia (kg m^2) about ``center``.
    """

    mass: float
    center: np.ndarray
    principal_axes: np.ndarray
    principal_inertia: np.ndarray


def geometry_hash(mesh: trimesh.Trimesh) -> str:
    """sha256 of the vertices and faces (as float64 / int64 bytes) and of :data:`VHACD_PARAMS`."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype="<i8").tobytes())
    h.update(repr(sorted(VHACD_PARAMS.items())).encode())
    h.update(repr(("shells", MAX_SHELLS, "slabs", SLAB_GAP, SLAB_DEPTH, MIN_SLAB, GAP_SAMPLES,
                   SLAB_SIMPLIFY)).encode())
    return h.hexdigest()


def check_mesh(mesh: trimesh.Trimesh, name: str) -> None:
    """Raise InputError unless ``mesh`` has faces and a 3-D extent."""
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError("mesh has no faces", field=f"{name}.mesh")
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError("mesh has non-finite vertices", field=f"{name}.mesh")
    if np.min(mesh.extents) <= 0:
        raise InputError("mesh is flat (zero extent along an axis)", field=f"{name}.mesh")


def is_convex(mesh: trimesh.Trimesh, tolerance: float = CONVEX_TOLERANCE) -> bool:
    """True if the mesh is convex, or watertight with a volume within ``tolerance`` of its hull."""
    if mesh.is_convex:
        return True
    if not mesh.is_watertight:
        return False
    hull = mesh.convex_hull.volume
    return hull > 0 and mesh.volume >= (1.0 - tolerance) * hull


def mass_properties(mesh: trimesh.Trimesh, mass: float) -> MassProperties:
    """Mass properties of ``mesh`` with total ``mass`` (uniform density).

    A mesh that is not watertight (or has no positive volume) uses its convex hull instead.
    """
    solid = mesh if (mesh.is_watertight and mesh.volume > 1e-12) else mesh.convex_hull
    if solid.volume < 0:  # inverted winding
        solid = solid.copy()
        solid.invert()
    scale = mass / solid.mass  # trimesh uses density 1
    inertia = np.asarray(solid.moment_inertia, dtype=float) * scale
    values, vectors = np.linalg.eigh(inertia)
    if np.linalg.det(vectors) < 0:
        vectors[:, 2] = -vectors[:, 2]
    values = np.maximum(values, 1e-9 * max(mass, 1e-9))
    return MassProperties(float(mass), np.asarray(solid.center_mass, dtype=float), vectors, values)


def vhacd_cache_dir() -> Path:
    """Folder of cached decompositions."""
    return constants.user_cache_dir() / "vhacd"


def convex_decomposition(mesh: trimesh.Trimesh, *, cache_dir: Path | None = None) -> Path | None:
    """Path of an OBJ file holding a convex decomposition of ``mesh`` (one ``o`` group per hull).

    The file is ``<cache_dir>/<geometry_hash>.obj`` and is computed only if it is missing.
    Returns None if ``pybullet.vhacd`` failed (the caller then falls back to one convex hull).
    """
    if float(np.min(mesh.extents)) < THIN_EXTENT:
        return None
    folder = Path(cache_dir) if cache_dir is not None else vhacd_cache_dir()
    target = folder / f"{geometry_hash(mesh)}.obj"
    failed = target.with_suffix(".failed")
    if target.is_file() and target.stat().st_size > 0:
        return target
    if failed.is_file():
        return None
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".vhacd-") as tmp:
        shells = _shells(mesh)
        hulls: list[np.ndarray] = []
        changed = len(shells) > 1
        for i, shell in enumerate(shells):
            if changed and is_convex(shell):
                hulls.append(np.asarray(shell.convex_hull.vertices, dtype=float))
                continue
            part = _vhacd(shell, Path(tmp), str(i))
            if part is None:
                _mark_failed(failed, "vhacd failed")
                return None
            refined = _refined(shell, part)
            changed = changed or refined is not part
            hulls += refined
        out = Path(tmp) / "out0.obj"  # vhacd's own file when nothing was split or refined
        if changed:
            out = Path(tmp) / "out.obj"
            out.write_text(_hulls_obj([simplified_hull(h) for h in hulls]))
        os.replace(out, target)  # atomic within one file system
    return target


def _shells(mesh: trimesh.Trimesh) -> list[trimesh.Trimesh]:
    """The mesh's closed shells when it has 2 .. MAX_SHELLS of them, else the mesh itself."""
    parts = mesh.split(only_watertight=False)
    if 2 <= len(parts) <= MAX_SHELLS and all(p.is_watertight for p in parts):
        return list(parts)
    return [mesh]


def _vhacd(mesh: trimesh.Trimesh, tmp: Path, tag: str) -> list[np.ndarray] | None:
    """The hulls' vertices ((k, 3) arrays) of ``pybullet.vhacd`` on ``mesh`` (a child process writing
    ``tmp / f"out{tag}.obj"``); None when vhacd failed."""
    src, out = tmp / f"in{tag}.obj", tmp / f"out{tag}.obj"
    src.write_text(trimesh.exchange.obj.export_obj(mesh, include_normals=False, include_texture=False))
    import json  # local: only needed here

    cmd = [sys.executable, "-c", _VHACD_SCRIPT, str(src), str(out), str(tmp / f"log{tag}.txt"),
           json.dumps(VHACD_PARAMS)]
    try:
        proc = subprocess.run(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, timeout=VHACD_TIMEOUT, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        log.warning("vhacd failed (%s); using the convex hull", exc)
        return None
    if proc.returncode != 0 or not out.is_file() or "\nv " not in "\n" + out.read_text()[:4096]:
        log.warning("vhacd exited with %s; using the convex hull", proc.returncode)
        return None
    return _obj_hulls(out.read_text())


def _obj_hulls(text: str) -> list[np.ndarray]:
    """Vertices of each ``o`` group of a decomposition OBJ."""
    groups: list[list[list[float]]] = []
    for line in text.splitlines():
        if line.startswith("o ") or (line.startswith("v ") and not groups):
            groups.append([])
        if line.startswith("v "):
            groups[-1].append([float(v) for v in line.split()[1:4]])
    return [np.asarray(g, dtype=float) for g in groups if g]


def _hulls_obj(hulls: list[np.ndarray]) -> str:
    """An OBJ with one ``o`` group (the convex hull's vertices and faces) per hull."""
    lines, base = [], 1
    for i, v in enumerate(hulls):
        h = trimesh.convex.convex_hull(np.asarray(v, dtype=float))
        lines.append(f"o convex_{i}")
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in h.vertices]
        lines += [f"f {a + base} {b + base} {c + base}" for a, b, c in h.faces]
        base += len(h.vertices)
    return "\n".join(lines) + "\n"


def hull_gap(shell: trimesh.Trimesh, vertices: np.ndarray) -> tuple[float, float]:
    """How far (m) the convex hull of ``vertices`` strays outside ``shell``'s surface at most, and the
    height z (m) where it does (points of the hull inside the shell do not count)."""
    hull = trimesh.convex.convex_hull(np.asarray(vertices, dtype=float))
    pts = np.asarray(trimesh.sample.sample_surface(hull, GAP_SAMPLES, seed=0)[0], dtype=float)
    closest, normal, dist = project_to_surface(shell, pts)
    outside = np.einsum("ij,ij->i", pts - closest, normal) > 0
    gap = np.where(outside, dist, 0.0)
    k = int(np.argmax(gap))
    return float(gap[k]), float(pts[k, 2])


def _slab_points(shell: trimesh.Trimesh, z0: float, z1: float) -> np.ndarray:
    """Vertices of ``shell`` between heights z0 and z1 and the points of its sections at both."""
    v = np.asarray(shell.vertices, dtype=float)
    pts = [v[(v[:, 2] >= z0) & (v[:, 2] <= z1)]]
    for z in (z0, z1):
        seg = trimesh.intersections.mesh_plane(shell, (0.0, 0.0, 1.0), (0.0, 0.0, z))
        if len(seg):
            pts.append(np.asarray(seg, dtype=float).reshape(-1, 3))
    return np.concatenate(pts)


def slab_hulls(shell: trimesh.Trimesh, z0: float | None = None, z1: float | None = None,
               depth: int = SLAB_DEPTH) -> list[np.ndarray]:
    """Hulls ((k, 3) vertex arrays) of horizontal slabs of ``shell`` between z0 and z1 (default: all of
    it): the slab's hull if it strays at most :data:`SLAB_GAP` from the shell (or ``depth`` is spent),
    else the slabs below and above the height where it strays most."""
    lo, hi = float(shell.bounds[0, 2]), float(shell.bounds[1, 2])
    z0 = lo if z0 is None else z0
    z1 = hi if z1 is None else z1
    pts = _slab_points(shell, z0, z1)
    gap, z = hull_gap(shell, pts)
    if gap <= SLAB_GAP or depth <= 0 or z1 - z0 < 2 * MIN_SLAB:
        return [pts]
    z = min(max(z, z0 + MIN_SLAB), z1 - MIN_SLAB)
    return slab_hulls(shell, z0, z, depth - 1) + slab_hulls(shell, z, z1, depth - 1)


def _shrink(full: np.ndarray, hull: trimesh.Trimesh) -> float:
    """How far (m) the points ``full`` (n, 3) lie outside ``hull`` at most."""
    offsets = np.einsum("ij,ij->i", hull.face_normals, hull.triangles[:, 0])
    return float(np.max(full @ hull.face_normals.T - offsets))


def simplified_hull(points: np.ndarray, tolerance: float = SLAB_SIMPLIFY) -> np.ndarray:
    """Vertices (k, 3) of the convex hull of ``points`` less those it can lose while it shrinks by at
    most ``tolerance`` (m): rounds of dropping non-adjacent vertices that lie within ``tolerance`` of
    the plane of their neighbours, kept only while every original vertex stays that close."""
    full = np.asarray(trimesh.convex.convex_hull(np.asarray(points, dtype=float)).vertices)
    v = full
    while len(v) > 4:
        h = trimesh.convex.convex_hull(v)
        hv = np.asarray(h.vertices)
        neighbours = [set(h.faces[f[f >= 0]].ravel().tolist()) - {i} for i, f in enumerate(h.vertex_faces)]
        cost = np.full(len(hv), np.inf)
        for i, nb in enumerate(neighbours):
            ring = hv[sorted(nb)]
            if len(ring) >= 3:
                centre = ring.mean(axis=0)
                normal = np.linalg.svd(ring - centre)[2][-1]
                cost[i] = abs((hv[i] - centre) @ normal)
        drop, used = [], set()
        for i in np.argsort(cost, kind="stable"):
            if cost[i] > tolerance:
                break
            if i in used or neighbours[i] & used:
                continue
            drop.append(int(i))
            used |= neighbours[i] | {int(i)}
        if not drop:
            break
        candidate = np.delete(hv, drop, axis=0)
        if _shrink(full, trimesh.convex.convex_hull(candidate)) > tolerance:
            break
        v = candidate
    return v


def _refined(shell: trimesh.Trimesh, hulls: list[np.ndarray]) -> list[np.ndarray]:
    """``hulls`` of one shell, or its slabs (:func:`slab_hulls`) when they are a single hull straying
    more than :data:`SLAB_GAP` from the shell."""
    if len(hulls) != 1 or not shell.is_watertight or hull_gap(shell, hulls[0])[0] <= SLAB_GAP:
        return hulls
    return slab_hulls(shell)


def _mark_failed(path: Path, why: str) -> None:
    """Remember that vhacd failed on this geometry (atomic, best effort)."""
    with contextlib.suppress(OSError):
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".failed-")
        with os.fdopen(fd, "w") as fh:
            fh.write(why + "\n")
        os.replace(tmp, path)


def count_hulls(obj_path: Path) -> int:
    """Number of ``o`` groups in a decomposition OBJ."""
    with open(obj_path) as fh:
        return sum(1 for line in fh if line.startswith("o "))
