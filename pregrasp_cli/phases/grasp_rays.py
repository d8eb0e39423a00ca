"""Approach rays over the object's surface (method.md A9: "sample starting poses over the object
surface", after Berenson et al.; OpenRAVE's grasper samples the same way).

A ray is a point on the mesh surface, an approach along its inward normal and a closing
direction (the roll of the hand about the approach). Points are drawn area-weighted from the mesh
with a fixed seed and thinned by farthest-point sampling, so that a few rays already cover the
whole object; each point gets ``n_rolls`` closings evenly spaced about the approach. Points on
faces turned down to the table, and points on the sides lower than ``MIN_SIDE_HEIGHT`` above the
table top (the hand cannot get its palm there), are left out. Template approaches
(:mod:`.grasp_sampling`) come first; rays are the refinement when they find nothing stable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: refinement level -> (surface points, rolls per point)
RAYS_PER_LEVEL = {2: (12, 4)}
#: Side points lower than this above the table top (m) are not approached.
MIN_SIDE_HEIGHT = 0.015
#: Candidate points drawn per kept point before farthest-point thinning.
OVERSAMPLE = 20


@dataclass(frozen=True)
class Ray:
    """One approach: surface ``point`` (3,), unit ``approach`` (3,) into the object, unit ``closing`` (3,)
    orthogonal to it (world)."""

    point: np.ndarray
    approach: np.ndarray
    closing: np.ndarray


def _basis(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors orthogonal to ``d`` and each other; the first horizontal when ``d`` is not vertical."""
    ref = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(d, ref)
    e1 = e1 / np.linalg.norm(e1)
    return e1, np.cross(d, e1)


def surface_rays(mesh, T_world_object: np.ndarray, table_top: float, n_points: int, n_rolls: int,
                 seed: int = 0) -> list[Ray]:
    """Rays over ``mesh`` (object frame) at ``T_world_object`` (4, 4): ``n_points`` points, far apart,
    each with ``n_rolls`` closings; ordered point by point."""
    rng = np.random.default_rng(seed)
    areas = np.asarray(mesh.area_faces, dtype=float)
    if areas.sum() <= 0 or n_points <= 0:
        return []
    faces = rng.choice(len(areas), size=OVERSAMPLE * n_points, p=areas / areas.sum())
    uv = rng.random((len(faces), 2))
    flip = uv.sum(axis=1) > 1
    uv[flip] = 1 - uv[flip]
    tri = np.asarray(mesh.triangles, dtype=float)[faces]
    local = tri[:, 0] + uv[:, :1] * (tri[:, 1] - tri[:, 0]) + uv[:, 1:] * (tri[:, 2] - tri[:, 0])
    R, t = T_world_object[:3, :3], T_world_object[:3, 3]
    points = local @ R.T + t
    normals = np.asarray(mesh.face_normals, dtype=float)[faces] @ R.T
    keep = (normals[:, 2] > -0.3) & ~((np.abs(normals[:, 2]) < 0.7) & (points[:, 2] - table_top < MIN_SIDE_HEIGHT))
    points, normals = points[keep], normals[keep]
    if not len(points):
        return []
    chosen = [int(np.argmax(points[:, 2]))]  # the highest point first, then the farthest from those chosen
    dist = np.linalg.norm(points - points[chosen[0]], axis=1)
    while len(chosen) < min(n_points, len(points)):
        k = int(np.argmax(dist))
        if dist[k] <= 0:
            break
        chosen.append(k)
        dist = np.minimum(dist, np.linalg.norm(points - points[k], axis=1))
    rays = []
    for k in chosen:
        d = -normals[k] / np.linalg.norm(normals[k])
        e1, e2 = _basis(d)
        for r in range(n_rolls):
            a = 2 * np.pi * r / n_rolls
            rays.append(Ray(points[k].copy(), d, np.cos(a) * e1 + np.sin(a) * e2))
    return rays
