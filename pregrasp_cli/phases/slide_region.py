"""The final region F of a slide in world x-y (method.md A2, Part C item 6) and Qm (Part C item 5).

F comes from a manipulation template (a polygon in the robot base frame), is mapped to the world,
clipped to the table top and to the arm's workspace (a disc of :data:`REACH` around the base
axis, as a 32-gon), and, for templates with an ``overhang`` bound (flat objects at the table's near
edge), clipped to the band of centroid positions whose overhang over that edge lies within the
bounds for the object's extent across the edge (and sticks out at least :data:`MIN_OVERHANG`). An
object is in F when the centroid of its mesh, projected on the table, lies inside the polygon and, for
an overhang template, its own overhang is within those bounds.

``Qm(p) = -(d(p, F) + lambda * d(p, C))`` with lambda = 1: d(p, F) is the Euclidean distance of the
centroid to the polygon (0 inside), d(p, C) the violation of the pose constraints: tilt of the
up axis beyond :data:`MAX_TILT` (radians) plus the overhang outside its bounds (metres).
"""

from __future__ import annotations

import functools

import numpy as np

from pregrasp_cli.geometry import chord_midpoint, region_polygon_world, transform_points
from pregrasp_cli.model import FinalRegion, Manipulation, Pose, Scene, Table
from pregrasp_cli.qp import clip_to_rectangle, polygon_area

REACH = 0.78  # m, horizontal radius around the base axis where the hand works on the table
MAX_TILT = np.deg2rad(10.0)
QM_LAMBDA = 1.0
SUPPORT_BAND = 0.003  # m: vertices this close to the lowest one form the support footprint
#: An overhang band also sticks out at least this far (m): the edge pinch's thumb tip (9 mm radius)
#: passes under the object clear of the table's edge face. 30-48% of a ruler lying along the edge
#: is 9-14 mm, which nothing can grasp.
MIN_OVERHANG = 0.025
#: F is clipped along the edge only when the edge pinch lies farther than this (m) along it from the
#: object's centre (:func:`pinch_offset`): the template's ends were measured on a CD to a few cm.
PINCH_SLACK = 0.02
#: A band narrower than this (m) across the edge is empty: no slide places an object that finely.
MIN_BAND = 0.003
#: A slide's final pose is in F only this far (m) inside its boundary (polygon and overhang bounds):
#: the push amplifies last-bit differences (a quaternion round trip of the commanded poses moved a
#: CD's final pose 0.3-3.2 mm), so a pose on the boundary may replay outside F elsewhere.
IN_REGION_MARGIN = 0.002
#: Slide targets lie at least this far (m) from F's ends along the near edge (:func:`along_edge`): a push
#: stops a few mm off its target, and edge grasps of a 30 cm ruler 20 mm from the flat F's end by the arm's
#: base were mostly out of reach (start pose unreachable 208 times against 61 at 120 mm from it).
EDGE_END_MARGIN = 0.04
#: A side push's closed-loop correction runs at most this far off its press direction (rad), aims this
#: far (m) into F and scales its share across the press by this gain (the water jug followed about 65%
#: of a hand motion across the press): see ``slide._corrector``.
SIDE_CORRECT_ANGLE = np.deg2rad(45.0)
SIDE_CORRECT_DEPTH = 0.02
SIDE_LATERAL_GAIN = 1.5


def clip_convex(polygon, clip) -> np.ndarray:
    """Sutherland-Hodgman clip of a (k, 2) polygon by a convex counter-clockwise (j, 2) polygon."""
    out = [np.asarray(v, float) for v in np.asarray(polygon, float).reshape(-1, 2)]
    clip = np.asarray(clip, float).reshape(-1, 2)
    for i in range(len(clip)):
        a, b = clip[i - 1], clip[i]
        if not out:
            break
        src, out = out, []

        def side(v, a=a, b=b):
            return (b[0] - a[0]) * (v[1] - a[1]) - (b[1] - a[1]) * (v[0] - a[0])

        for k, cur in enumerate(src):
            prev = src[k - 1]
            sc, sp = side(cur), side(prev)
            if (sc >= 0) != (sp >= 0):
                t = sp / (sp - sc)
                out.append(prev + t * (cur - prev))
            if sc >= 0:
                out.append(cur)
    return np.asarray(out, float).reshape(-1, 2)


def _ccw(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    signed = np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))
    return poly if signed >= 0 else poly[::-1]


def table_rectangle(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(2,) lower and upper world x-y corners of the table top."""
    return _table_corners(scene.table)


def _table_corners(table: Table) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.asarray(table.center, float), np.asarray(table.size[:2], float)
    return c - s / 2, c + s / 2


def extent_across_edge(vertices_world, axis) -> float:
    """Extent (m) of (n, 3) world vertices along the horizontal unit ``axis`` (2,)."""
    d = np.asarray(vertices_world, float)[:, :2] @ np.asarray(axis, float)
    return float(d.max() - d.min())


def final_region(manip: Manipulation, scene: Scene, vertices_world=None, *, least: bool = True) -> dict:
    """F in world x-y for ``manip`` on ``scene`` (object vertices (n, 3) in the world for overhangs).

    ``least=False`` leaves the band uncapped by :data:`MIN_OVERHANG` (the slide's first look at F, for
    an object that it will turn across the edge); the region still records ``min_overhang``, so that
    :func:`pose_checks` applies it either way. A template whose grasps include the edge pinch has F
    clipped along the edge as well, so that the pinch (not only the centre) lies where the
    template's F reaches (:func:`_pinch_within_reach`; only when the pinch lies more than
    :data:`PINCH_SLACK` from the centre, so F steps by that much at the threshold).

    Returns ``polygon`` ((k, 2) list, counter-clockwise), ``size`` (area over the placement area,
    capped at 1), ``template``, ``overhang`` (bounds or None), ``min_overhang`` (m, or None), ``edge``
    (x of the near table edge used for the overhang, or None) and ``extent`` (object extent across it).
    """
    fr = manip.final_region
    lo, hi = table_rectangle(scene)
    poly = np.array(_within_reach(fr, scene.robot.base_pose, scene.table), float).reshape(-1, 2)
    edge = extent = None
    if fr.overhang is not None and vertices_world is not None and len(poly) >= 3:
        # the near edge: the table side closest to the robot base (the region straddles it)
        edge = float(lo[0])
        extent = extent_across_edge(vertices_world, (1.0, 0.0))
        o_lo, o_hi = fr.overhang
        # centroid x for an overhang fraction f of a centred extent e: edge + e/2 - f e
        x_min, x_max = edge + extent * (0.5 - o_hi), edge + extent * (0.5 - o_lo)
        if least:
            x_max = min(x_max, edge + 0.5 * extent - MIN_OVERHANG)
        poly = (clip_to_rectangle(poly, (x_min, lo[1] - 1.0), (x_max, hi[1] + 1.0)) if x_max - x_min >= MIN_BAND
                else np.zeros((0, 2)))
        if "edge_pinch" in manip.grasp_types and len(poly) >= 3:
            poly = _pinch_within_reach(poly, vertices_world, extent, 0.5 * (o_lo + o_hi))
    area = polygon_area(poly) if len(poly) >= 3 else 0.0
    place = float(np.prod(scene.placement.size))
    return {
        "polygon": [[float(a), float(b)] for a, b in poly],
        "size": float(min(1.0, area / place)) if place > 0 else 0.0,
        "template": manip.name,
        "frame_id": "world",
        "overhang": None if fr.overhang is None else list(fr.overhang),
        "min_overhang": None if fr.overhang is None else MIN_OVERHANG,
        "edge_x": edge,
        "extent": extent,
    }


@functools.lru_cache(maxsize=256)
def _within_reach(fr: FinalRegion, base: Pose, table: Table) -> tuple:
    """The template's F in world x-y clipped to the table top and the arm's reach (a disc of
    :data:`REACH`), as a tuple of (x, y) pairs: the part of :func:`final_region` that does not depend
    on the object, memoised (a slide asks for it twice per target)."""
    poly = region_polygon_world(fr, base)
    poly = _ccw(clip_to_rectangle(_ccw(poly), *_table_corners(table))) if len(poly) else poly
    centre = np.asarray(base.position[:2], float)
    ang = np.linspace(0, 2 * np.pi, 32, endpoint=False)
    disc = centre + REACH * np.column_stack([np.cos(ang), np.sin(ang)])
    if len(poly) >= 3:
        poly = clip_convex(poly, disc)
    return tuple((float(x), float(y)) for x, y in np.asarray(poly, float).reshape(-1, 2))


def pinch_offset(vertices_world, extent: float, overhang: float) -> float:
    """How far (m, world y) the middle of the overhang lies from the centre of the object's box when
    ``overhang`` (fraction of ``extent``, along x) of it sticks out over the near edge (towards -x): where
    the edge pinch takes it. 0 for an object whose overhang is centred on it (a CD). The box's middle is
    the mesh centroid (which F tests) for a symmetric object such as the ruler, not for a lopsided one;
    the offset is taken at the middle of the overhang band, not at the slide's actual overhang."""
    v = np.asarray(vertices_world, float)
    middle = 0.5 * (v[:, :2].min(axis=0) + v[:, :2].max(axis=0))
    x_min = float(v[:, 0].min())
    # the object placed so that `overhang` of it lies beyond the edge; the chord halfway out
    chord = chord_midpoint(v, (-1.0, 0.0), -(x_min + 0.5 * overhang * extent))
    return 0.0 if chord is None else float(chord[1] - middle[1])


def _pinch_within_reach(poly: np.ndarray, vertices_world, extent: float, overhang: float) -> np.ndarray:
    """``poly`` clipped along the edge so that the edge pinch, at :func:`pinch_offset` from the
    object's centre, stays within the y range the template's F gives the centre: that range is where
    the pinch is within the arm's reach (measured on a CD, whose pinch is at its centre). A 30 cm ruler
    lying 20 deg off the edge pinches 10 cm from its centre; at the end of F by the arm's base that is
    over the base, where the start poses were out of reach 300 times in 413 (Table 2 at 7db760b)."""
    dy = pinch_offset(vertices_world, extent, overhang)
    if abs(dy) <= PINCH_SLACK:
        return poly
    y_lo, y_hi = float(poly[:, 1].min()) + max(0.0, -dy), float(poly[:, 1].max()) - max(0.0, dy)
    if y_hi - y_lo < MIN_BAND:
        return np.zeros((0, 2))
    return clip_to_rectangle(poly, (float(poly[:, 0].min()) - 1.0, y_lo), (float(poly[:, 0].max()) + 1.0, y_hi))


def inside(polygon, point) -> bool:
    """True if the (2,) ``point`` lies inside (or on) the convex counter-clockwise (k, 2) polygon."""
    poly = np.asarray(polygon, float).reshape(-1, 2)
    if len(poly) < 3:
        return False
    p = np.asarray(point, float)[:2]
    for i in range(len(poly)):
        a, b = poly[i - 1], poly[i]
        if (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) < -1e-12:
            return False
    return True


def distance(polygon, point) -> float:
    """Euclidean distance (m) of the (2,) ``point`` to the polygon (0 inside; inf for an empty F)."""
    poly = np.asarray(polygon, float).reshape(-1, 2)
    if len(poly) < 3:
        return float("inf")
    if inside(poly, point):
        return 0.0
    return edge_distance(poly, point)


def sample_inside(polygon, rng: np.random.Generator, margin: float = 0.0) -> np.ndarray:
    """A (2,) point drawn uniformly inside the polygon (rejection from its bounds), ``margin`` inland."""
    poly = np.asarray(polygon, float).reshape(-1, 2)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    for _ in range(200):
        q = rng.uniform(lo, hi)
        if inside(poly, q) and (margin <= 0 or edge_distance(poly, q) >= margin):
            return q
    return poly.mean(axis=0)


def _nearest_on_boundary(poly: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, float]:
    """The point of the (k, 2) polygon's boundary nearest to ``q`` (2,), and its distance (m)."""
    best, out = np.inf, q.copy()
    for i in range(len(poly)):
        a, b = poly[i - 1], poly[i]
        ab = b - a
        t = np.clip(np.dot(q - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0)
        c = a + t * ab
        d = float(np.linalg.norm(q - c))
        if d < best:
            best, out = d, c
    return out, best


def edge_distance(poly, q) -> float:
    """Distance (m) of the (2,) point ``q`` to the nearest edge of the (k, 2) polygon."""
    return _nearest_on_boundary(np.asarray(poly, float).reshape(-1, 2), np.asarray(q, float)[:2])[1]


def pose_checks(region: dict, T_world_object: np.ndarray, mesh, margin: float = 0.0) -> dict:
    """Where an object pose stands with respect to F and the pose constraints, and its Qm.

    ``in_region`` needs the centroid at least ``margin`` (m) inside the polygon and the overhang at
    least ``margin`` inside its bounds (:data:`IN_REGION_MARGIN` for a slide's result); Qm ignores it.
    Returns ``centroid`` (3,), ``in_region``, ``tilt`` (rad), ``upright`` (tilt <= 10 deg),
    ``overhang`` (fraction over the near edge or None), ``off_band`` (m the overhang misses its bounds
    by, 0 without a band), ``d_region``, ``inland`` (m inside F: the smaller of the centroid's distance
    to the polygon's boundary and the overhang's to its bounds; negative outside), ``d_constraints``, ``qm``.
    """
    from pregrasp_cli.geometry import tilt_angle

    c = transform_points(T_world_object, np.asarray(mesh.centroid, float)[None])[0]
    tilt = float(tilt_angle(T_world_object[:3, :3]))
    d_f = distance(region["polygon"], c[:2])
    inland = -d_f if d_f > 0.0 or len(region["polygon"]) < 3 else edge_distance(region["polygon"], c[:2])
    d_c = max(0.0, tilt - MAX_TILT)
    over, off_band = None, 0.0
    if region.get("edge_x") is not None:  # the final pose's own overhang, whatever yaw the band was made for
        verts = transform_points(T_world_object, mesh.vertices)
        e = extent_across_edge(verts, (1.0, 0.0))
        over = float(np.clip((region["edge_x"] - verts[:, 0].min()) / max(e, 1e-9), 0.0, 1.0))
        o_lo, o_hi = region["overhang"]
        band = min((over - o_lo) * e, (o_hi - over) * e, over * e - (region.get("min_overhang") or 0.0))
        off_band = max(0.0, -band)
        inland = min(inland, band)
        d_c += off_band
    d_f = float(min(d_f, 10.0))
    return {
        "centroid": [float(v) for v in c],
        "in_region": bool(d_f == 0.0 and off_band == 0.0 and inland >= margin),
        "inland": float(max(inland, -10.0)),
        "off_band": float(off_band),
        "tilt": tilt,
        "upright": bool(tilt <= MAX_TILT),
        "overhang": over,
        "d_region": d_f,
        "d_constraints": float(d_c),
        "qm": float(-(d_f + QM_LAMBDA * d_c)),
    }


def nearest_point(polygon, point) -> np.ndarray:
    """(2,) point of the convex (k, 2) polygon nearest to the (2,) ``point`` (the point itself inside)."""
    poly = np.asarray(polygon, float).reshape(-1, 2)
    p = np.asarray(point, float)[:2]
    if len(poly) < 3 or inside(poly, p):
        return p.copy()
    return _nearest_on_boundary(poly, p)[0]


def support_reach(vertices_world, centroid, direction, band: float = SUPPORT_BAND) -> float:
    """Distance (m) from the centroid's vertical to the support footprint's edge along ``direction`` (2,).

    The footprint is the set of (n, 3) world vertices within ``band`` of the lowest one.
    """
    v = np.asarray(vertices_world, float)
    low = v[v[:, 2] <= v[:, 2].min() + band][:, :2]
    u = np.asarray(direction, float)[:2]
    u = u / max(float(np.linalg.norm(u)), 1e-12)
    return max(0.0, float(((low - np.asarray(centroid, float)[:2]) @ u).max()))


def tip_ratio(vertices_world, centroid, direction, push_height: float, mu_table: float) -> float:
    """``mu_t z / r``: above 1 a push at height ``z`` (m above the table) along ``direction`` tips the object.

    Dragging against table friction ``mu_t N`` at height ``z`` turns the object about the leading
    edge of its footprint (``r`` from the centroid, :func:`support_reach`) once ``mu_t N z > N r``;
    for a press from above ``z`` is the object's height, for a side push the contact height.
    """
    r = support_reach(vertices_world, centroid, direction)
    return float(mu_table * max(0.0, push_height) / max(r, 1e-6))


def along_edge(polygon, point, margin: float = EDGE_END_MARGIN) -> np.ndarray:
    """(2,) ``point`` with its y moved at least ``margin`` (m; at most a quarter of F's extent in y)
    inside the (k, 2) polygon's y range: F's ends along the near edge, where a push that stops a few
    millimetres short of its target ends less than :data:`IN_REGION_MARGIN` inside F."""
    poly = np.asarray(polygon, float).reshape(-1, 2)
    lo, hi = float(poly[:, 1].min()), float(poly[:, 1].max())
    m = min(margin, 0.25 * (hi - lo))
    return np.array([float(point[0]), float(np.clip(point[1], lo + m, hi - m))])


def overhang_aim(region: dict, vertices_world, centroid, aim: float) -> float | None:
    """World x (m) of the centroid that puts the object, as its (n, 3) world ``vertices_world`` lie, at
    the overhang ``aim`` of the way across the region's band (0: most overhang, 1: least, the least
    also sticking out ``min_overhang``); None without an overhang band or when the band is empty for
    this extent. Unlike the band of :func:`final_region` (which assumes the centroid halfway across the
    extent), the overhang is measured on the vertices as :func:`pose_checks` measures it."""
    if region.get("edge_x") is None or region.get("overhang") is None:
        return None
    v = np.asarray(vertices_world, float)
    e = extent_across_edge(v, (1.0, 0.0))
    if e <= 0.0:
        return None
    o_lo, o_hi = region["overhang"]
    o_lo = max(o_lo, (region.get("min_overhang") or 0.0) / e)
    if o_hi - o_lo < MIN_BAND / e:
        return None
    f = o_hi - aim * (o_hi - o_lo)
    # overhang f = (edge - x_min) / e: move the object by edge - f e - x_min
    return float(centroid[0] + region["edge_x"] - f * e - float(v[:, 0].min()))


def near_goal(polygon, centroid, goal, depth: float | None = None, n: int = 40) -> np.ndarray:
    """(3,) the first point on the segment from ``centroid`` (3,) to ``goal`` (2,) that lies ``depth`` (m,
    default :data:`SIDE_CORRECT_DEPTH`) inside the convex (k, 2) ``polygon``; ``goal`` itself if none does."""
    depth = SIDE_CORRECT_DEPTH if depth is None else depth
    c = np.asarray(centroid, float)
    g = np.array([goal[0], goal[1], c[2]], float)
    poly = np.asarray(polygon, float)
    for s in np.linspace(0.0, 1.0, n + 1):
        q = c + s * (g - c)
        if inside(poly, q[:2]) and edge_distance(poly, q[:2]) >= depth:
            return q
    return g


def side_correction(shift, press_dir, centroid, polygon) -> np.ndarray:
    """(3,) ``shift`` of a side push's correction bent towards the unit ``press_dir`` (see ``slide._corrector``).

    Across the press the shift is scaled by :data:`SIDE_LATERAL_GAIN`; along it, it is at least the
    lateral part over ``tan(SIDE_CORRECT_ANGLE)``. The original shift is kept when the bent one would
    move the ``centroid`` (3,) out of the (k, 2) ``polygon``.
    """
    p = np.array([press_dir[0], press_dir[1], 0.0], float)
    p /= max(float(np.linalg.norm(p)), 1e-12)
    d = np.asarray(shift, float)
    along = float(d @ p)
    lat = SIDE_LATERAL_GAIN * (d - along * p)
    along = max(along, float(np.linalg.norm(lat)) / np.tan(SIDE_CORRECT_ANGLE))
    bent = lat + along * p
    if not inside(np.asarray(polygon, float), np.asarray(centroid, float)[:2] + bent[:2]):
        return d
    return bent
