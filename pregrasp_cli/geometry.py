"""Pure numpy/scipy geometry: pose algebra, bounding boxes, retargeting, features.

Quaternions are ``[x, y, z, w]`` everywhere; conversion to any other order happens only here.
A transform named ``T_a_b`` is the pose of frame ``b`` in frame ``a`` as a (4, 4) matrix.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.transform import Rotation

from pregrasp_cli.errors import InputError
from pregrasp_cli.model import Pose, StartPoseSpec


def quat_to_matrix(quat_xyzw) -> np.ndarray:
    """(4,) xyzw (normalised here) -> (3, 3) rotation matrix.

    Closed form rather than scipy's Rotation: this runs at every physics step of a push, where
    the scipy object costs about ten times as much.
    """
    x, y, z, w = (float(v) for v in quat_xyzw)
    n = x * x + y * y + z * z + w * w
    if not n > 0.0 or not np.isfinite(n):
        raise ValueError(f"not a quaternion: {quat_xyzw!r}")
    s = 2.0 / n
    return np.array([
        [1.0 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
        [s * (x * y + z * w), 1.0 - s * (x * x + z * z), s * (y * z - x * w)],
        [s * (x * z - y * w), s * (y * z + x * w), 1.0 - s * (x * x + y * y)],
    ])


def matrix_to_quat(R) -> np.ndarray:
    """(3, 3) rotation matrix -> (4,) unit xyzw with w >= 0 (Shepperd's method, closed form)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = np.asarray(R, dtype=float)
    tr = m00 + m11 + m22
    if tr > 0.0:
        t = 2.0 * np.sqrt(1.0 + tr)
        q = np.array([(m21 - m12) / t, (m02 - m20) / t, (m10 - m01) / t, 0.25 * t])
    elif m00 >= m11 and m00 >= m22:
        t = 2.0 * np.sqrt(max(1.0 + m00 - m11 - m22, 1e-300))
        q = np.array([0.25 * t, (m01 + m10) / t, (m02 + m20) / t, (m21 - m12) / t])
    elif m11 >= m22:
        t = 2.0 * np.sqrt(max(1.0 + m11 - m00 - m22, 1e-300))
        q = np.array([(m01 + m10) / t, 0.25 * t, (m12 + m21) / t, (m02 - m20) / t])
    else:
        t = 2.0 * np.sqrt(max(1.0 + m22 - m00 - m11, 1e-300))
        q = np.array([(m02 + m20) / t, (m12 + m21) / t, 0.25 * t, (m10 - m01) / t])
    q = q / np.linalg.norm(q)
    return -q if q[3] < 0 else q


def pose_to_matrix(pose: Pose) -> np.ndarray:
    """Pose -> (4, 4) homogeneous transform."""
    return make_transform(pose.position, pose.quat_xyzw)


def make_transform(position, quat_xyzw=(0.0, 0.0, 0.0, 1.0)) -> np.ndarray:
    """(3,) position and (4,) xyzw quaternion -> (4, 4) transform."""
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(quat_xyzw)
    T[:3, 3] = np.asarray(position, dtype=float)
    return T


def matrix_to_pose(T, frame_id: str = "world") -> Pose:
    """(4, 4) transform -> Pose."""
    T = np.asarray(T, dtype=float)
    return Pose(tuple(T[:3, 3]), tuple(matrix_to_quat(T[:3, :3])), frame_id)


def invert(T) -> np.ndarray:
    """Inverse of a rigid (4, 4) transform."""
    T = np.asarray(T, dtype=float)
    inv = np.eye(4)
    inv[:3, :3] = T[:3, :3].T
    inv[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return inv


def transform_points(T, points) -> np.ndarray:
    """Apply (4, 4) ``T`` to (n, 3) points."""
    points = np.asarray(points, dtype=float)
    return points @ np.asarray(T)[:3, :3].T + np.asarray(T)[:3, 3]


def yaw_transform(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """Transform of a frame at (x, y, z) turned by ``yaw`` about world z."""
    return make_transform((x, y, z), Rotation.from_euler("z", yaw).as_quat())


def rotation_angle(R_a, R_b) -> float:
    """Angle (rad) of the relative rotation between two (3, 3) rotation matrices."""
    return float(Rotation.from_matrix(np.asarray(R_a).T @ np.asarray(R_b)).magnitude())


def outward(axis_xy, point_xy) -> np.ndarray:
    """(2,) horizontal unit vector from a vertical axis at ``axis_xy`` (2,) towards ``point_xy`` (2,)
    (zero when the point lies on the axis)."""
    d = np.asarray(point_xy, dtype=float)[:2] - np.asarray(axis_xy, dtype=float)[:2]
    return d / max(float(np.linalg.norm(d)), 1e-9)


def chord_midpoint(points_xy, normal_xy, offset: float) -> np.ndarray | None:
    """(2,) midpoint of the chord that the line ``p . normal_xy = offset`` cuts from the convex hull of
    ``points_xy`` ((n, 2), or (n, 3) world points whose x-y is used); None when the line misses the
    hull (or the points span no area)."""
    pts = np.asarray(points_xy, dtype=float)[:, :2]
    n = np.asarray(normal_xy, dtype=float)[:2]
    try:
        ring = pts[ConvexHull(pts).vertices]
    except (QhullError, ValueError):  # collinear or too few points
        return None
    d = ring @ n - float(offset)
    cuts = []
    for i in range(len(ring)):
        j = (i + 1) % len(ring)
        if (d[i] <= 0.0 < d[j]) or (d[j] <= 0.0 < d[i]):
            cuts.append(ring[i] + (ring[j] - ring[i]) * (d[i] / (d[i] - d[j])))
    return 0.5 * (cuts[0] + cuts[1]) if len(cuts) == 2 else None


def tilt_angle(R) -> float:
    """Angle (rad) between a frame's z axis and world z."""
    return float(np.arccos(np.clip(np.asarray(R)[2, 2], -1.0, 1.0)))


# ---------------------------------------------------------------------------------------------
# input checks (bad input -> InputError naming the field)
# ---------------------------------------------------------------------------------------------


def _array(value, shape: tuple[int | None, ...], name: str) -> np.ndarray:
    """``value`` as a finite float array of ``shape`` (None: any length), else InputError."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"expected numbers of shape {shape}", field=name) from None
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        raise InputError(f"expected shape {shape}, got {arr.shape}", field=name)
    if not np.all(np.isfinite(arr)):
        raise InputError("must be finite", field=name)
    return arr


def _rigid(T, name: str) -> np.ndarray:
    T = _array(T, (4, 4), name)
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0 or not np.allclose(
        T[3], (0.0, 0.0, 0.0, 1.0)
    ):
        raise InputError("must be a rigid transform (rotation + translation)", field=name)
    return T


def _positive_dims(d, name: str) -> np.ndarray:
    d = _array(d, (3,), name)
    if np.any(d <= 0):
        raise InputError("must be positive", field=name)
    return d


# ---------------------------------------------------------------------------------------------
# bounding boxes and object sides
# ---------------------------------------------------------------------------------------------

#: Names of the six sides of a box, in the order of :func:`side_normals`.
SIDE_NAMES = ("+x", "-x", "+y", "-y", "+z", "-z")
#: The sides of the canonical box that face the robot (method.md A3 step 1).
ROBOT_SIDES = ("+x", "+y", "+z")


def aabb(vertices) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounding box of points in their own frame.

    Parameters
    ----------
    vertices : (n, 3) float, n >= 1

    Returns
    -------
    lo, hi : (3,) float
        Componentwise minimum and maximum.
    """
    v = _array(vertices, (None, 3), "vertices")
    if len(v) == 0:
        raise InputError("needs at least one vertex", field="vertices")
    return v.min(axis=0), v.max(axis=0)


def bbox_dims(vertices) -> np.ndarray:
    """(3,) extents ``hi - lo`` of the axis-aligned box of (n, 3) ``vertices``, in x, y, z order (not sorted)."""
    lo, hi = aabb(vertices)
    return hi - lo


def side_normals() -> np.ndarray:
    """(6, 3) outward unit normals of a box's sides, in :data:`SIDE_NAMES` order (+x, -x, +y, -y, +z, -z)."""
    return np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)


def heading(R_world_object) -> float:
    """Yaw (rad, in (-pi, pi]) of an object's x axis projected on the world x-y plane.

    If the x axis is (nearly) vertical, the heading of the y axis minus pi/2 is used instead.
    """
    R = np.asarray(R_world_object, dtype=float)
    if np.hypot(R[0, 0], R[1, 0]) > 1e-9:
        return float(np.arctan2(R[1, 0], R[0, 0]))
    return float(np.arctan2(R[1, 1], R[0, 1]) - np.pi / 2)


def _rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _quarter_turn(k: int) -> np.ndarray:
    """Exact (3, 3) rotation by k * 90 deg about z (integer entries, no rounding noise)."""
    c, s = ((1, 0), (0, 1), (-1, 0), (0, -1))[k % 4]
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float)


def resting_box(T_world_object, vertices) -> tuple[np.ndarray, np.ndarray]:
    """The object's box in its resting pose: z along world z, x along the object's heading.

    Parameters
    ----------
    T_world_object : (4, 4) float
    vertices : (n, 3) float
        Mesh vertices in the object frame.

    Returns
    -------
    T_world_box : (4, 4) float
        Frame at the box centre, turned by :func:`heading` about world z.
    dims : (3,) float
        Box extents along that frame's x, y, z (not sorted).
    """
    T = _rigid(T_world_object, "T_world_object")
    R0 = _rot_z(heading(T[:3, :3]))
    lo, hi = aabb(transform_points(T, _array(vertices, (None, 3), "mesh_vertices")) @ R0)
    T_box = np.eye(4)
    T_box[:3, :3] = R0
    T_box[:3, 3] = R0 @ ((lo + hi) / 2)
    return T_box, hi - lo


def resting_dims(T_world_object, vertices) -> np.ndarray:
    """(3,) extents of :func:`resting_box`: x along the object's heading, y, then height z. Not sorted."""
    return resting_box(T_world_object, vertices)[1]


# ---------------------------------------------------------------------------------------------
# canonical object frame (method.md A3 step 1)
# ---------------------------------------------------------------------------------------------

#: Angular tolerance (rad) of the quadrant choice: a shoulder this close to a quadrant boundary
#: counts as lying on it.
QUADRANT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class CanonicalFrame:
    """The canonical frame of an object for one robot shoulder.

    Attributes
    ----------
    T_world_canonical : (4, 4) float
        Origin at the centre of the resting box (:func:`resting_box`), z = world z, x/y turned so the
        shoulder lies in the closed +x/+y quadrant.
    quarter_turns : int
        0..3: turns of +90 deg about z from the resting box frame (x along the object's heading).
    dims : (3,) float
        Box extents along the canonical x, y, z (the resting dims with x and y swapped for odd turns).
    shoulder_canonical : (3,) float
        The shoulder in the canonical frame: x > 0, y >= 0 (z > 0 when the shoulder is above the centre).
    """

    T_world_canonical: np.ndarray
    quarter_turns: int
    dims: np.ndarray
    shoulder_canonical: np.ndarray


def _quadrant_turns(x: float, y: float) -> int:
    """Number k of +90 deg turns that brings direction (x, y) into angle [0, pi/2).

    A direction on a quadrant boundary (within :data:`QUADRANT_TOLERANCE`) goes onto the new +x
    axis; a zero direction gives k = 0.
    """
    if np.hypot(x, y) < 1e-12:
        return 0
    phi = np.arctan2(y, x) % (2 * np.pi)
    return int(np.floor((phi + QUADRANT_TOLERANCE) / (np.pi / 2))) % 4


def canonical_frame(T_world_object, mesh_vertices, shoulder_world) -> CanonicalFrame:
    """The canonical frame of an object resting on the table (method.md A3 step 1).

    1. The resting box is the bounding box of the mesh with z along world z and x along the
       object's heading (its own x axis projected on the table, :func:`heading`), so that it turns
       with the object and does not grow when the object is yawed. Its centre is the origin.
    2. Of the four frames turned by k * 90 deg (k = 0..3) about z from the resting box frame, the
       one is chosen in which the shoulder's horizontal direction from the origin has angle in
       [0, 90 deg): x > 0 and y >= 0.
    3. Ties: a shoulder on a boundary between two quadrants (within 1e-9 rad) is put on the
       canonical +x axis (y = 0); a shoulder right above the origin gives k = 0.

    Parameters
    ----------
    T_world_object : (4, 4) float
        Pose of the object (mesh) frame in the world.
    mesh_vertices : (n, 3) float
        Vertices in the object frame.
    shoulder_world : (3,) float
        Robot shoulder position in the world.

    Returns
    -------
    CanonicalFrame
    """
    shoulder = _array(shoulder_world, (3,), "shoulder_world")
    T_box, dims0 = resting_box(T_world_object, mesh_vertices)
    s_box = T_box[:3, :3].T @ (shoulder - T_box[:3, 3])
    k = _quadrant_turns(s_box[0], s_box[1])
    T_c = T_box.copy()
    T_c[:3, :3] = T_box[:3, :3] @ _quarter_turn(k)
    dims = dims0[[1, 0, 2]] if k % 2 else dims0.copy()
    s_c = _quarter_turn(k).T @ s_box
    for arr in (T_c, dims, s_c):
        arr.setflags(write=False)
    return CanonicalFrame(T_c, k, dims, s_c)


# ---------------------------------------------------------------------------------------------
# starting-pose retargeting (method.md A3 steps 2-4)
# ---------------------------------------------------------------------------------------------

#: Per-axis rules: ``relative`` a_t = a_e * d_t / d_e; ``plus`` keeps the distance to the + side,
#: a_t = d_t/2 - (d_e/2 - a_e); ``minus`` keeps the distance to the - side, a_t = -d_t/2 + (a_e + d_e/2).
RETARGET_RULES = ("relative", "plus", "minus")

#: Tolerance (m) of the ``outside_bbox`` flag.
BBOX_TOLERANCE = 1e-9


def retarget_combinations() -> list[tuple[str, str, str]]:
    """All 27 rule triples (x, y, z rule), in a fixed order.

    Sorted by the number of absolute axes (0, 1, 2, 3: counts 1, 6, 12, 8); within a group in
    ``itertools.product`` order over :data:`RETARGET_RULES` with x most significant. So the list
    starts ``(relative, relative, relative), (relative, relative, plus), (relative, relative, minus),
    (relative, plus, relative), ...`` and ends ``..., (minus, minus, minus)``.
    """
    combos = list(itertools.product(RETARGET_RULES, repeat=3))
    return sorted(combos, key=lambda c: sum(rule != "relative" for rule in c))


def _check_rules(rule_triple) -> tuple[str, str, str]:
    rules = tuple(rule_triple)
    if len(rules) != 3 or any(r not in RETARGET_RULES for r in rules):
        raise InputError(f"expected three of {', '.join(RETARGET_RULES)}, got {rules!r:.80}", field="rules")
    return rules


def retarget_point(x_s, d_e, d_t, rule_triple) -> np.ndarray:
    """Carry the example's surface point to the target, one rule per axis.

    Parameters
    ----------
    x_s : (3,) float
        Surface point in the example's canonical frame (normally within +-d_e/2).
    d_e, d_t : (3,) float
        Canonical box dims of the example and of the target (positive).
    rule_triple : three of :data:`RETARGET_RULES`

    Returns
    -------
    (3,) float
        The point in the target's canonical frame. Nothing is clamped: see :func:`inside_box`.
    """
    rules = _check_rules(rule_triple)
    a = _array(x_s, (3,), "surface_point")
    d_e = _positive_dims(d_e, "example_dims")
    d_t = _positive_dims(d_t, "target_dims")
    out = np.empty(3)
    for i, rule in enumerate(rules):
        if rule == "relative":
            out[i] = a[i] * d_t[i] / d_e[i]
        elif rule == "plus":
            out[i] = d_t[i] / 2 - (d_e[i] / 2 - a[i])
        else:
            out[i] = -d_t[i] / 2 + (a[i] + d_e[i] / 2)
    return out


def inside_box(point, dims, tol: float = BBOX_TOLERANCE) -> bool:
    """Whether (3,) ``point`` lies in the centred box of (3,) ``dims`` (boundary included, +- ``tol``)."""
    return bool(np.all(np.abs(np.asarray(point, dtype=float)) <= np.asarray(dims, dtype=float) / 2 + tol))


def hand_rotation(roll_axis, yaw_axis) -> np.ndarray:
    """(3, 3) rotation of the hand frame H from its roll and yaw axes.

    Convention (used for every ``T_*_hand`` in pregrasp): the columns are H's axes,
    ``z_H = r`` (roll axis = approach direction of the palm), ``y_H = w`` made orthogonal to r
    (yaw axis = from the wrist towards the fingers), ``x_H = y_H x z_H``. The frame is
    right-handed (det = +1). A hand's palm link is tied to H by :func:`palm_rotation_in_hand`.
    """
    z = _array(roll_axis, (3,), "roll_axis")
    w = _array(yaw_axis, (3,), "yaw_axis")
    nz = np.linalg.norm(z)
    if nz < 1e-12:
        raise InputError("must be a non-zero vector", field="roll_axis")
    z = z / nz
    y = w - (w @ z) * z
    ny = np.linalg.norm(y)
    if ny < 1e-6:
        raise InputError("must not be parallel to roll_axis", field="yaw_axis")
    y = y / ny
    return np.column_stack((np.cross(y, z), y, z))


def palm_rotation_in_hand(approach_axis_palm, yaw_axis_palm) -> np.ndarray:
    """(3, 3) rotation ``R_hand_palm`` of a hand's palm link in the hand frame H.

    ``approach_axis_palm`` (the palm's approach direction, ``HandSpec.approach_axis``) and
    ``yaw_axis_palm`` (wrist-to-fingers direction) are given in the palm-link frame. Then
    ``R_world_palm = R_world_hand @ R_hand_palm`` maps them onto the world r and w.
    """
    return hand_rotation(approach_axis_palm, yaw_axis_palm).T


def start_pose_canonical(spec: StartPoseSpec, d_t, rule_triple) -> np.ndarray:
    """(4, 4) ``T_canonical_hand`` for one rule triple (method.md A3 step 4).

    Position = :func:`retarget_point` of ``spec.surface_point`` + ``spec.offset`` (not scaled);
    rotation = :func:`hand_rotation` (``spec.roll_axis``, ``spec.yaw_axis``).
    ``d_t`` is the (3,) canonical box dims of the target.
    """
    T = np.eye(4)
    T[:3, :3] = hand_rotation(spec.roll_axis, spec.yaw_axis)
    T[:3, 3] = retarget_point(spec.surface_point, spec.example_dims, d_t, rule_triple) + np.asarray(spec.offset)
    return T


@dataclass(frozen=True)
class RetargetedPose:
    """One of the 27 starting hand poses.

    Attributes
    ----------
    rules : (str, str, str)
        Rule per canonical axis (x, y, z).
    T_world_hand : (4, 4) float
        Hand frame H (:func:`hand_rotation`) in the world.
    surface_point_canonical : (3,) float
        The retargeted surface point (without the offset) in the target's canonical frame.
    outside_bbox : bool
        True when that point lies outside the target's canonical box (an absolute rule on a target
        smaller than the example); the pose is kept, not clamped.
    T_canonical_hand : (4, 4) float
    """

    rules: tuple[str, str, str]
    T_world_hand: np.ndarray
    surface_point_canonical: np.ndarray
    outside_bbox: bool
    T_canonical_hand: np.ndarray


def start_poses_world(spec: StartPoseSpec, canonical: CanonicalFrame) -> list[RetargetedPose]:
    """The 27 starting poses of ``spec`` on the target described by ``canonical``.

    In :func:`retarget_combinations` order; the target dims are ``canonical.dims``.
    """
    poses = []
    R = hand_rotation(spec.roll_axis, spec.yaw_axis)
    for rules in retarget_combinations():
        point = retarget_point(spec.surface_point, spec.example_dims, canonical.dims, rules)
        T_ch = np.eye(4)
        T_ch[:3, :3] = R
        T_ch[:3, 3] = point + np.asarray(spec.offset)
        T_wh = canonical.T_world_canonical @ T_ch
        for arr in (point, T_ch, T_wh):
            arr.setflags(write=False)
        poses.append(RetargetedPose(rules, T_wh, point, not inside_box(point, canonical.dims), T_ch))
    return poses


# ---------------------------------------------------------------------------------------------
# surface projection
# ---------------------------------------------------------------------------------------------


def project_to_surface(mesh: trimesh.Trimesh, point) -> tuple[np.ndarray, np.ndarray, float | np.ndarray]:
    """Closest point on a mesh's surface, the normal there, and the distance.

    Exact: the distance to the nearest vertex bounds the answer from above and each triangle's
    bounding sphere bounds its distance from below, so only the triangles that can win go to
    ``trimesh.triangles.closest_point``. (``trimesh.proximity.closest_point`` would need the
    optional ``rtree`` package.)

    Parameters
    ----------
    mesh : trimesh.Trimesh
    point : (3,) or (n, 3) float
        Query point(s) in the mesh frame.

    Returns
    -------
    closest : (3,) or (n, 3) float
    normal : (3,) or (n, 3) float
        Outward unit normal of the triangle holding the closest point. Where several triangles
        tie (an edge or a corner), the one whose normal points most towards the query point wins.
    distance : float or (n,) float
        Unsigned Euclidean distance.
    """
    pts = np.asarray(point, dtype=float)
    single = pts.ndim == 1
    pts = _array(pts.reshape(1, -1) if single else pts, (None, 3), "point")
    if len(mesh.faces) == 0:
        raise InputError("mesh has no faces", field="mesh")
    tris = np.asarray(mesh.triangles)
    normals = np.asarray(mesh.face_normals)
    centres = tris.mean(axis=1)
    radii = np.linalg.norm(tris - centres[:, None, :], axis=2).max(axis=1)
    vertices = np.asarray(mesh.vertices)
    closest = np.empty_like(pts)
    best_normal = np.empty_like(pts)
    dist = np.empty(len(pts))
    for i, p in enumerate(pts):
        upper = np.sqrt(((vertices - p) ** 2).sum(axis=1).min())
        lower = np.linalg.norm(centres - p, axis=1) - radii
        cand = np.flatnonzero(lower <= upper + 1e-12)
        q = trimesh.triangles.closest_point(tris[cand], np.repeat(p[None], len(cand), axis=0))
        diff = p - q
        d2 = np.einsum("ij,ij->i", diff, diff)
        tie = d2 <= d2.min() * (1 + 1e-12) + 1e-18
        j = int(np.argmax(np.where(tie, np.einsum("ij,ij->i", diff, normals[cand]), -np.inf)))
        closest[i], best_normal[i], dist[i] = q[j], normals[cand[j]], np.sqrt(d2[j])
    if single:
        return closest[0], best_normal[0], float(dist[0])
    return closest, best_normal, dist


def region_polygon_world(region, base_pose: Pose) -> np.ndarray:
    """(k, 2) world x-y corners of a ``model.FinalRegion`` stored in ``robot`` (base) or ``world`` frame."""
    poly = np.asarray(region.polygon, dtype=float).reshape(-1, 2)
    if region.frame_id != "robot":
        return poly
    pts = np.column_stack([poly, np.zeros(len(poly))])
    return transform_points(pose_to_matrix(base_pose), pts)[:, :2]


def origin_separated(points: np.ndarray, separation: float = 1e-6, iterations: int = 40) -> bool:
    """Whether the origin lies more than ``separation`` outside the convex hull of ``points`` (m, k),
    shown by a plane that Gilbert's minimum-norm iteration (Frank-Wolfe on the hull) finds within
    ``iterations``: microseconds where a 6-D Qhull takes milliseconds. False proves nothing."""
    p = np.asarray(points, dtype=float)
    x = p[int(np.argmin(np.einsum("ij,ij->i", p, p)))].copy()
    for _ in range(iterations):
        norm = float(np.linalg.norm(x))
        if norm <= separation:
            return False
        dots = p @ x
        i = int(np.argmin(dots))
        if dots[i] > separation * norm:
            return True  # every point lies beyond the plane normal to x at distance dots[i] / |x|
        step = p[i] - x
        x = x + float(np.clip(-(x @ step) / max(float(step @ step), 1e-300), 0.0, 1.0)) * step
    return False
