"""Picture helpers for a :class:`~pregrasp_cli.sim.world.World`: visual-only bodies, hand links, cameras.

Plain functions over a World (they use its client ``_p``), so that ``world.py`` needs no change.
Matrices follow pybullet: ``view`` and ``proj`` are 16 floats in column-major order; as numpy
(4, 4) arrays they are ``np.reshape(view, (4, 4)).T``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet
import trimesh

from pregrasp_cli.sim.dynamics import as_matrix, pq
from pregrasp_cli.sim.shapes import silence_stdout


@dataclass(frozen=True)
class Camera:
    """pybullet view/projection (16 floats each, column-major) for ``width`` x ``height`` pixels."""

    view: list[float]
    proj: list[float]
    width: int
    height: int

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) world points -> (n, 2) pixel coordinates (x right, y down) and (n,) in-front mask."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        V = np.reshape(self.view, (4, 4)).T
        P = np.reshape(self.proj, (4, 4)).T
        clip = (P @ V @ np.c_[pts, np.ones(len(pts))].T).T
        w = clip[:, 3]
        front = w > 1e-9
        ndc = clip[:, :2] / np.where(front, w, 1.0)[:, None]
        px = np.c_[(ndc[:, 0] + 1) * 0.5 * self.width, (1 - ndc[:, 1]) * 0.5 * self.height]
        return px, front


def add_visual_mesh(world, mesh: trimesh.Trimesh, pose, rgba=(0.2, 0.5, 0.8, 1.0)) -> int:
    """A static, collision-free body showing ``mesh`` (object-frame vertices, metres) at ``pose``.

    Cheap to build (no hull, no decomposition); move it with ``world.set_object_pose``-like
    :func:`set_visual_pose`. Returns the body id (the value it takes in segmentation masks).
    """
    p = world._p
    with silence_stdout():
        vis = p.createVisualShape(pybullet.GEOM_MESH, vertices=np.asarray(mesh.vertices, float).tolist(),
                                  indices=np.asarray(mesh.faces, int).reshape(-1).tolist(),
                                  rgbaColor=[float(c) for c in rgba])
    pos, orn = pq(as_matrix(pose))
    return p.createMultiBody(0, -1, vis, pos, orn)


def set_visual_pose(world, body: int, pose) -> None:
    """Move a body made by :func:`add_visual_mesh` so that its mesh frame is at ``pose``."""
    pos, orn = pq(as_matrix(pose))
    world._p.resetBasePositionAndOrientation(body, pos, orn)


def hand_link_ids(world) -> list[int]:
    """Robot link indices below the flange (the mounted hand), flange included."""
    parent = world._parent
    out = []
    for j in sorted(parent):
        k = j
        while k >= 0 and k != world.flange:
            k = parent[k]
        if k == world.flange:
            out.append(j)
    return out


def robot_link_aabbs(world, links) -> np.ndarray:
    """(n, 2, 3) world AABBs (min, max) of robot ``links`` (indices); links without shapes skipped."""
    boxes = []
    for j in links:
        box = world.aabb(world.robot, j)
        if np.all(np.isfinite(box)) and np.all(box[1] >= box[0]) and np.ptp(box) > 0:
            boxes.append(box)
    return np.asarray(boxes, dtype=float).reshape(-1, 2, 3)


def look_at(world, target, radius: float, width: int, height: int, *, azimuth_deg: float = -80.0,
            elevation_deg: float = 32.0, fov_deg: float = 40.0, margin: float = 1.3) -> Camera:
    """Camera from a fixed azimuth/elevation that fits a sphere (centre ``target`` (3,), ``radius`` m).

    ``azimuth_deg`` is the direction from the target to the eye, measured in the world x-y plane
    from +x; ``fov_deg`` the vertical field of view.
    """
    aspect = width / height
    half_v = np.radians(fov_deg) / 2
    half_h = np.arctan(np.tan(half_v) * aspect)
    dist = margin * radius / np.sin(min(half_v, half_h))
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    direction = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    target = np.asarray(target, dtype=float)
    eye = target + dist * direction
    near = max(1e-3, dist - 2 * radius) * 0.5
    far = dist + 4 * radius + 1.0
    return Camera(world.view_matrix(eye, target), world.projection_matrix(fov_deg, aspect, near, far),
                  int(width), int(height))
