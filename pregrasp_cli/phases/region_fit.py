"""Does a final region hold a grasp that can close across the object? (G_F before a slide)

A slide into F is worth its time only if some grasp type of F (the preshape's, Eq. 6) can close
across the object once it is there; method.md A6 names the opposite as a limitation of the method
("an object can be inside F yet not graspable by some grasp type"). The test is geometric and
cheap, and narrows M_t (:func:`fit_memo`, used by the slide phase and the plan): a grasp type fits when its open aperture
(thumb to the mean of the active fingertips, :func:`~pregrasp_cli.phases.grasp_frame.grasp_frame`)
less a fingertip pad on each side (:data:`PAD`) is at least the object's span there:

- inland, the footprint's smallest width: the thumb cannot get under an object resting on the
  table, so a grasp closes across it horizontally;
- at a table edge (a region with an ``overhang`` bound), also the object's height: the thumb or the
  fingers go under the overhang.

Two-handed types and types for another hand never fit. The measure says nothing about
reachability or the lift; it only rules out grasps that cannot open wide enough (a 200 mm cookie
tin in a 182 mm large-diameter wrap, a 170 mm book lying flat in a medium wrap).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from pregrasp_cli.errors import PregraspError
from pregrasp_cli.geometry import pose_to_matrix, transform_points
from pregrasp_cli.phases.grasp_frame import grasp_frame

PAD = 0.01  # m: a fingertip pad's radius, taken off the aperture on each side

_APERTURES: dict[tuple, float] = {}


def footprint_width(points_xy) -> float:
    """Smallest width (m) of (n, 2) points: the least distance between two parallel support lines."""
    pts = np.asarray(points_xy, float).reshape(-1, 2)
    try:
        hull = pts[ConvexHull(pts).vertices]
    except (QhullError, ValueError):  # collinear or too few points: the extent across their line
        if len(pts) < 2:
            return 0.0
        d = pts - pts.mean(axis=0)
        axis = np.linalg.svd(d, full_matrices=False)[2][-1]
        return float(np.ptp(d @ axis))
    best = np.inf
    for i in range(len(hull)):
        e = hull[(i + 1) % len(hull)] - hull[i]
        n = np.array([-e[1], e[0]]) / max(np.linalg.norm(e), 1e-12)
        best = min(best, float(np.ptp(hull @ n)))
    return best


def object_spans(mesh, pose) -> tuple[float, float]:
    """(footprint width, height) in m of ``mesh`` at ``pose`` (a Pose or a (4, 4) matrix)."""
    T = pose_to_matrix(pose) if not isinstance(pose, np.ndarray) else pose
    v = transform_points(T, np.asarray(mesh.vertices, float))
    return footprint_width(v[:, :2]), float(np.ptp(v[:, 2]))


def aperture(world, grasp) -> float:
    """Open aperture (m) of ``grasp`` on ``world``'s hand (cached; the robot's joints are put back)."""
    key = (world.hand.name, grasp.name, grasp.joints_open.positions, grasp.joints_closed.positions)
    if key not in _APERTURES:
        saved = world.get_joints()
        try:
            _APERTURES[key] = float(grasp_frame(world, grasp).aperture)
        finally:
            world.set_joints(saved, couple=False)
    return _APERTURES[key]


def region_fit(world, store, manip, mesh, pose, preshape: str | None = None, spans=None) -> tuple[bool, str]:
    """Whether a one-handed grasp type of ``manip``'s F (those ``preshape`` allows) spans the object.

    ``spans`` is :func:`object_spans` of ``mesh`` at ``pose`` when the caller has it already.
    Returns (fits, why): why names the widest grasp type and the span it was measured against.
    """
    width, height = object_spans(mesh, pose) if spans is None else spans
    edge = manip.final_region.overhang is not None
    span = min(width, height) if edge else width
    try:
        allowed = None if preshape is None else set(store.get("preshape", preshape).grasp_types)
    except PregraspError:  # an unknown preshape: all of F's grasp types
        allowed = None
    names = [g for g in manip.grasp_types if allowed is None or g in allowed]
    best, best_name = -np.inf, None
    for g in store.grasp_types(names):
        if g.bimanual or g.hand != world.hand.name:
            continue
        a = aperture(world, g) - 2 * PAD
        if a > best:
            best, best_name = a, g.name
    what = f"{'height or width' if edge else 'footprint width'} {span * 1000:.0f} mm"
    if best_name is None:
        return False, f"{manip.name}: no one-handed grasp type for this hand ({what})"
    if best >= span:
        return True, f"{manip.name}: {best_name} opens {best * 1000:.0f} mm over the object's {what}"
    return False, f"{manip.name}: its widest grasp, {best_name}, opens {best * 1000:.0f} mm, under the object's {what}"


def fit_memo(world, store, mesh, pose):
    """A memoised :func:`region_fit` for one object pose: ``fit(manipulation, preshape) -> (fits, why)``."""
    memo: dict[tuple, tuple[bool, str]] = {}
    spans = object_spans(mesh, pose)  # the object's, once for every (manipulation, preshape)

    def fit(manip, preshape: str | None = None) -> tuple[bool, str]:
        if (preshape, manip.name) not in memo:
            memo[preshape, manip.name] = region_fit(world, store, manip, mesh, pose, preshape, spans)
        return memo[preshape, manip.name]

    return fit
