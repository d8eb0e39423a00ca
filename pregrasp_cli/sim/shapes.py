"""Collision geometry for dynamic objects: mass properties, convexity, cached convex decomposition.

pybullet gives a concave trimesh body with mass > 0 zero inertia (it cannot rotate), so a
dynamic object gets either one convex hull (convex meshes) or a compound of convex hulls from
``pybullet.vhacd``. The decomposition costs about a second, so it is cached on disk by a hash of
the geometry in ``constants.user_cache_dir() / "vhacd"``. ``p.vhacd`` segfaults on some inputs
(for instance pybullet_data's multi-object ``duck_vhacd.obj``) and prints to the C-level stdout,
so it runs in a child process with its output discarded; the result is moved into the cache
with an atomic rename so that concurrent workers never see half a file.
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

log = logging.getLogger(__name__)

#: Parameters of ``pybullet.vhacd``; part of the cache key, so changing them invalidates the cache.
VHACD_PARAMS = {"resolution": 100000, "concavity": 0.0025, "maxNumVerticesPerCH": 64, "minVolumePerCH": 0.0001}
VHACD_TIMEOUT = 60.0  # s; a failure is cached, so no later trial waits again
#: Meshes thinner than this (smallest extent, m) get their convex hull: vhacd's voxel grid cannot
#: resolve them (it stalls on a 1.2 mm CD), and a fingertip cannot feel their holes anyway.
THIN_EXTENT = 0.005
#: A mesh whose volume is within this fraction of its convex hull's counts as convex.
CONVEX_TOLERANCE = 0.01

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
        src = Path(tmp) / "in.obj"
        out = Path(tmp) / "out.obj"
        src.write_text(trimesh.exchange.obj.export_obj(mesh, include_normals=False, include_texture=False))
        import json  # local: only needed here

        cmd = [sys.executable, "-c", _VHACD_SCRIPT, str(src), str(out), str(Path(tmp) / "log.txt"),
               json.dumps(VHACD_PARAMS)]
        try:
            proc = subprocess.run(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL, timeout=VHACD_TIMEOUT, check=False)
        except (OSError, subprocess.TimeoutExpired) as exc:
            log.warning("vhacd failed (%s); using the convex hull", exc)
            _mark_failed(failed, str(exc))
            return None
        if proc.returncode != 0 or not out.is_file() or "\nv " not in "\n" + out.read_text()[:4096]:
            log.warning("vhacd exited with %s; using the convex hull", proc.returncode)
            _mark_failed(failed, f"exit code {proc.returncode}")
            return None
        os.replace(out, target)  # atomic within one file system
    return target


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
