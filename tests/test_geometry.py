"""Bounding boxes, canonical frame, starting-pose retargeting and surface projection (geometry.py)."""

from __future__ import annotations

import collections
import math

import numpy as np
import pytest
import trimesh
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pregrasp_cli import geometry as g
from pregrasp_cli.errors import InputError
from pregrasp_cli.model import Pose, StartPoseSpec

FAST = settings(max_examples=40, deadline=None)

dims_st = st.tuples(*[st.floats(0.01, 1.0)] * 3).map(np.array)
angle_st = st.floats(-math.pi, math.pi)
xyz_st = st.tuples(*[st.floats(-2.0, 2.0)] * 3).map(np.array)
unit_st = st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1).map(
    lambda v: np.array(v) / np.linalg.norm(v)
)


def _point_in(dims, frac):
    return (np.asarray(frac) - 0.5) * dims


def _spec(dims=(0.1, 0.2, 0.05), point=(0.05, -0.03, 0.025), offset=(0.02, 0.0, 0.03)):
    return StartPoseSpec(point, offset, dims, (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0))


def _box_vertices(dims):
    return trimesh.creation.box(dims).vertices + np.array([0.3, -0.1, 0.0])  # off-centre mesh frame


def _motion(yaw, shift):
    M = g.yaw_transform(shift[0], shift[1], shift[2], yaw)
    return M


# ----------------------------------------------------------------------------------- combinations


def test_exactly_27_unique_combinations_with_counts_1_6_12_8():
    combos = g.retarget_combinations()
    assert len(combos) == 27
    assert len(set(combos)) == 27
    assert all(len(c) == 3 and set(c) <= set(g.RETARGET_RULES) for c in combos)
    n_abs = [sum(r != "relative" for r in c) for c in combos]
    assert collections.Counter(n_abs) == {0: 1, 1: 6, 2: 12, 3: 8}
    assert n_abs == sorted(n_abs)
    assert combos[0] == ("relative", "relative", "relative")
    assert combos[1:3] == [("relative", "relative", "plus"), ("relative", "relative", "minus")]
    assert combos[-1] == ("minus", "minus", "minus")
    assert g.retarget_combinations() == combos  # fixed order


# ----------------------------------------------------------------------------------- retargeting


@FAST
@given(dims_st, st.tuples(*[st.floats(0.0, 1.0)] * 3))
def test_identity_retargeting_returns_the_example_point(d, frac):
    x_s = _point_in(d, frac)
    for rules in g.retarget_combinations():
        np.testing.assert_allclose(g.retarget_point(x_s, d, d, rules), x_s, atol=1e-12)


@FAST
@given(dims_st, st.tuples(*[st.floats(0.0, 1.0)] * 3), st.integers(0, 2), st.floats(0.2, 5.0))
def test_scaling_one_axis_scales_relative_and_shifts_absolute(d, frac, axis, s):
    x_s = _point_in(d, frac)
    d_t = d.copy()
    d_t[axis] *= s
    others = [i for i in range(3) if i != axis]
    expected = {
        "relative": x_s[axis] * s,
        "plus": x_s[axis] + (s - 1) * d[axis] / 2,
        "minus": x_s[axis] - (s - 1) * d[axis] / 2,
    }
    for rules in g.retarget_combinations():
        p = g.retarget_point(x_s, d, d_t, rules)
        assert p[axis] == pytest.approx(expected[rules[axis]], abs=1e-12)
        np.testing.assert_allclose(p[others], x_s[others], atol=1e-12)


def test_rules_follow_the_formulas_and_keep_side_distances():
    d_e, d_t = np.array([0.2, 0.4, 0.1]), np.array([0.3, 0.2, 0.4])
    x_s = np.array([0.08, -0.15, 0.05])
    rel = g.retarget_point(x_s, d_e, d_t, ("relative",) * 3)
    np.testing.assert_allclose(rel, x_s * d_t / d_e)
    plus = g.retarget_point(x_s, d_e, d_t, ("plus",) * 3)
    np.testing.assert_allclose(d_t / 2 - plus, d_e / 2 - x_s)  # distance to the + sides kept
    minus = g.retarget_point(x_s, d_e, d_t, ("minus",) * 3)
    np.testing.assert_allclose(minus + d_t / 2, x_s + d_e / 2)  # distance to the - sides kept


def test_outside_bbox_is_flagged_not_clamped():
    spec = _spec(dims=(0.4, 0.4, 0.1), point=(-0.18, 0.0, 0.05))
    frame = g.canonical_frame(np.eye(4), trimesh.creation.box((0.1, 0.1, 0.1)).vertices, (1.0, 0.5, 1.0))
    poses = {p.rules: p for p in g.start_poses_world(spec, frame)}
    bad = poses[("plus", "relative", "relative")]
    assert bad.outside_bbox
    assert bad.surface_point_canonical[0] == pytest.approx(0.05 - 0.38)  # the math, not clamped
    assert not poses[("relative", "relative", "relative")].outside_bbox
    assert not poses[("minus", "relative", "relative")].outside_bbox


@FAST
@given(unit_st, unit_st)
def test_hand_rotation_is_right_handed_with_z_roll_and_y_yaw(r, w):
    assume(abs(r @ w) < 0.95)
    R = g.hand_rotation(r, w)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(R[:, 2], r, atol=1e-9)
    y = w - (w @ r) * r
    np.testing.assert_allclose(R[:, 1], y / np.linalg.norm(y), atol=1e-9)
    np.testing.assert_allclose(np.cross(R[:, 0], R[:, 1]), R[:, 2], atol=1e-9)


def test_palm_rotation_maps_palm_axes_onto_roll_and_yaw():
    r, w = np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    approach_palm, fingers_palm = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])  # Shadow-like palm
    R_world_palm = g.hand_rotation(r, w) @ g.palm_rotation_in_hand(approach_palm, fingers_palm)
    np.testing.assert_allclose(R_world_palm @ approach_palm, r, atol=1e-12)
    np.testing.assert_allclose(R_world_palm @ fingers_palm, w, atol=1e-12)
    assert np.linalg.det(R_world_palm) == pytest.approx(1.0)


def test_start_pose_canonical_adds_the_unscaled_offset():
    spec = _spec()
    d_t = np.array([0.3, 0.1, 0.2])
    T = g.start_pose_canonical(spec, d_t, ("relative", "plus", "minus"))
    point = g.retarget_point(spec.surface_point, spec.example_dims, d_t, ("relative", "plus", "minus"))
    np.testing.assert_allclose(T[:3, 3], point + np.array(spec.offset))
    np.testing.assert_allclose(T[:3, 2], spec.roll_axis)
    np.testing.assert_allclose(T[3], [0, 0, 0, 1])


# ----------------------------------------------------------------------------------- canonical frame


def test_canonical_frame_centre_dims_and_quadrant_on_a_known_case():
    verts = _box_vertices((0.4, 0.2, 0.1))  # box centred at (0.3, -0.1, 0) of the mesh frame
    T_wo = g.yaw_transform(1.0, 0.0, 0.8, 0.0)
    frame = g.canonical_frame(T_wo, verts, shoulder_world=(0.0, 0.5, 1.5))  # shoulder at -x, +y of the box
    np.testing.assert_allclose(frame.T_world_canonical[:3, 3], [1.3, -0.1, 0.8])
    assert frame.quarter_turns == 1
    np.testing.assert_allclose(frame.dims, [0.2, 0.4, 0.1])
    np.testing.assert_allclose(frame.shoulder_canonical, [0.6, 1.3, 0.7], atol=1e-12)


@pytest.mark.parametrize(
    ("shoulder", "turns"),
    [((2.0, 0.0, 1.0), 0), ((0.0, 2.0, 1.0), 1), ((-2.0, 0.0, 1.0), 2), ((0.0, -2.0, 1.0), 3), ((0.0, 0.0, 1.0), 0)],
)
def test_shoulder_on_an_axis_goes_onto_canonical_plus_x(shoulder, turns):
    frame = g.canonical_frame(np.eye(4), trimesh.creation.box((0.1, 0.2, 0.3)).vertices, shoulder)
    assert frame.quarter_turns == turns
    assert frame.shoulder_canonical[1] == 0.0
    assert frame.shoulder_canonical[0] >= 0.0


@FAST
@given(dims_st, angle_st, xyz_st, xyz_st)
def test_shoulder_always_in_the_plus_quadrant_and_dims_are_the_box(d, yaw, shift, shoulder):
    T_wo = _motion(yaw, shift)
    frame = g.canonical_frame(T_wo, _box_vertices(d), shoulder)
    assert frame.shoulder_canonical[0] >= 0 and frame.shoulder_canonical[1] >= -1e-9
    expected = d[[1, 0, 2]] if frame.quarter_turns % 2 else d
    np.testing.assert_allclose(frame.dims, expected, rtol=1e-9, atol=1e-12)
    R = frame.T_world_canonical[:3, :3]
    np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(g.transform_points(g.invert(frame.T_world_canonical), [shoulder])[0],
                               frame.shoulder_canonical, atol=1e-9)


def _generic_direction(frame):
    """Hypothesis guard: the shoulder is not within 1e-6 rad of a quadrant boundary."""
    x, y = frame.shoulder_canonical[:2]
    phi = math.atan2(y, x)
    return np.hypot(x, y) > 1e-3 and 1e-6 < phi < math.pi / 2 - 1e-6


@FAST
@given(dims_st, angle_st, xyz_st, angle_st, xyz_st, xyz_st)
def test_world_poses_move_rigidly_when_object_and_shoulder_move_together(d, yaw0, shift0, yaw, shift, shoulder):
    verts = _box_vertices(d)
    T_wo = _motion(yaw0, shift0)
    frame = g.canonical_frame(T_wo, verts, shoulder)
    assume(_generic_direction(frame))
    M = _motion(yaw, shift)
    moved = g.canonical_frame(M @ T_wo, verts, g.transform_points(M, [shoulder])[0])
    assert moved.quarter_turns == frame.quarter_turns
    np.testing.assert_allclose(moved.dims, frame.dims, atol=1e-12)
    np.testing.assert_allclose(moved.T_world_canonical, M @ frame.T_world_canonical, atol=1e-9)
    spec = _spec()
    for a, b in zip(g.start_poses_world(spec, frame), g.start_poses_world(spec, moved)):
        assert a.rules == b.rules
        np.testing.assert_allclose(b.surface_point_canonical, a.surface_point_canonical, atol=1e-12)
        np.testing.assert_allclose(b.T_world_hand, M @ a.T_world_hand, atol=1e-9)


@FAST
@given(dims_st, angle_st, xyz_st, xyz_st)
def test_canonical_points_unchanged_up_to_quarter_turn_relabelling(d, yaw, shift, shoulder):
    """Object turned by any yaw and moved, shoulder fixed: the canonical box (and with it every
    retargeted point) is the same up to swapping x and y when the quarter turn changes parity."""
    verts = _box_vertices(d)
    base = g.canonical_frame(np.eye(4), verts, shoulder)
    moved = g.canonical_frame(_motion(yaw, shift), verts, shoulder)
    relabel = [1, 0, 2] if (moved.quarter_turns - base.quarter_turns) % 2 else [0, 1, 2]
    np.testing.assert_allclose(moved.dims, base.dims[relabel], rtol=1e-9, atol=1e-12)
    spec = _spec()
    base_points = {p.rules: p.surface_point_canonical for p in g.start_poses_world(spec, base)}
    for pose in g.start_poses_world(spec, moved):
        want = g.retarget_point(spec.surface_point, spec.example_dims, base.dims[relabel], pose.rules)
        np.testing.assert_allclose(pose.surface_point_canonical, want, rtol=1e-9, atol=1e-12)
        if not relabel[0]:
            np.testing.assert_allclose(pose.surface_point_canonical, base_points[pose.rules], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(
            pose.T_world_hand,
            moved.T_world_canonical @ g.start_pose_canonical(spec, moved.dims, pose.rules),
            atol=1e-12,
        )


def test_resting_box_turns_with_the_object_and_does_not_grow():
    d = np.array([0.4, 0.1, 0.05])
    T_box, dims = g.resting_box(g.yaw_transform(0.2, 0.3, 0.7, 0.6), trimesh.creation.box(d).vertices)
    np.testing.assert_allclose(dims, d, atol=1e-12)
    np.testing.assert_allclose(T_box[:3, 3], [0.2, 0.3, 0.7], atol=1e-12)
    assert g.heading(T_box[:3, :3]) == pytest.approx(0.6)
    np.testing.assert_allclose(g.resting_dims(np.eye(4), trimesh.creation.box(d).vertices), d)


def test_heading_falls_back_to_y_when_x_is_vertical():
    R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # x axis points down
    assert g.heading(R) == pytest.approx(0.0)


# ----------------------------------------------------------------------------------- boxes, sides


def test_aabb_bbox_dims_and_side_normals():
    lo, hi = g.aabb([[0, 0, 0], [1, -2, 3], [0.5, 1, -1]])
    np.testing.assert_allclose(lo, [0, -2, -1])
    np.testing.assert_allclose(hi, [1, 1, 3])
    np.testing.assert_allclose(g.bbox_dims([[0, 0, 0], [1, -2, 3]]), [1, 2, 3])
    n = g.side_normals()
    assert n.shape == (6, 3) and len(g.SIDE_NAMES) == 6
    for name, normal in zip(g.SIDE_NAMES, n):
        axis = "xyz".index(name[1])
        assert normal[axis] == (1.0 if name[0] == "+" else -1.0) and np.abs(normal).sum() == 1.0
    assert set(g.ROBOT_SIDES) <= set(g.SIDE_NAMES)


# ----------------------------------------------------------------------------------- surface projection


def test_project_to_surface_on_a_box():
    mesh = trimesh.creation.box((0.2, 0.4, 0.1))
    closest, normal, dist = g.project_to_surface(mesh, (0.3, 0.05, 0.01))
    np.testing.assert_allclose(closest, [0.1, 0.05, 0.01], atol=1e-12)
    np.testing.assert_allclose(normal, [1, 0, 0], atol=1e-12)
    assert dist == pytest.approx(0.2)
    closest, normal, dist = g.project_to_surface(mesh, (0.0, 0.0, 0.3))
    np.testing.assert_allclose(normal, [0, 0, 1], atol=1e-12)
    assert dist == pytest.approx(0.25)
    pts = np.array([[0.3, 0.05, 0.01], [0.0, 0.0, 0.3], [0.07, 0.0, 0.0]])
    c, n, d = g.project_to_surface(mesh, pts)
    assert c.shape == (3, 3) and n.shape == (3, 3) and d.shape == (3,)
    assert d[2] == pytest.approx(0.03)  # inside: nearest side is +x, 0.03 away
    np.testing.assert_allclose(n[2], [1, 0, 0], atol=1e-12)


def test_project_to_surface_matches_a_sphere():
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.1)
    closest, normal, dist = g.project_to_surface(mesh, (0.0, 0.3, 0.0))
    assert dist == pytest.approx(0.2, abs=2e-3)
    assert normal @ np.array([0.0, 1.0, 0.0]) > 0.98


# ----------------------------------------------------------------------------------- bad input


def test_bad_input_raises_input_error_naming_the_field():
    with pytest.raises(InputError) as exc:
        g.retarget_point((0, 0, 0), (1, 1, 1), (1, 1, 1), ("relative", "absolute", "plus"))
    assert exc.value.field == "rules"
    with pytest.raises(InputError) as exc:
        g.retarget_point((0, 0, 0), (1, 1, 1), (1, -1, 1), ("relative",) * 3)
    assert exc.value.field == "target_dims"
    with pytest.raises(InputError) as exc:
        g.canonical_frame(np.diag([2.0, 1, 1, 1]), [[0, 0, 0]], (1, 1, 1))
    assert exc.value.field == "T_world_object"
    with pytest.raises(InputError) as exc:
        g.canonical_frame(np.eye(4), [[0, 0, 0]], (1, 1))
    assert exc.value.field == "shoulder_world"
    with pytest.raises(InputError) as exc:
        g.canonical_frame(np.eye(4), np.zeros((0, 3)), (1, 1, 1))
    assert exc.value.field == "vertices"
    with pytest.raises(InputError) as exc:
        g.hand_rotation((0, 0, 1), (0, 0, 2))
    assert exc.value.field == "yaw_axis"


def test_region_polygon_world_follows_the_robot_base():
    from pregrasp_cli.geometry import region_polygon_world
    from pregrasp_cli.model import FinalRegion

    region = FinalRegion(((0.1, 0.0), (0.3, 0.0), (0.3, 0.2)), "robot")
    base = Pose((1.0, 2.0, 0.7), (0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)))  # 90 deg about z
    world = region_polygon_world(region, base)
    assert np.allclose(world, [[1.0, 2.1], [1.0, 2.3], [0.8, 2.3]])
    assert np.allclose(region_polygon_world(FinalRegion(region.polygon, "world"), base), region.polygon)


def test_closed_form_quaternions_match_scipy_and_keep_w_non_negative():
    from scipy.spatial.transform import Rotation

    from pregrasp_cli.geometry import matrix_to_quat, quat_to_matrix

    mats = list(Rotation.random(2000, random_state=7).as_matrix())
    mats += [np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])]
    for R in mats:
        q = matrix_to_quat(R)
        ref = Rotation.from_matrix(R).as_quat()
        ref = -ref if ref[3] < 0 else ref
        assert q[3] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
        assert np.allclose(quat_to_matrix(q), R, atol=1e-12)
        if ref[3] > 1e-9:  # away from w = 0, where q and -q are both canonical
            assert np.allclose(q, ref, atol=1e-12)
    assert np.allclose(quat_to_matrix((0.0, 0.0, 0.0, 2.0)), np.eye(3))  # normalised on the way in
    with pytest.raises(ValueError):
        quat_to_matrix((0.0, 0.0, 0.0, 0.0))


def test_chord_midpoint_lies_on_a_slanted_strip_where_the_vertex_mean_does_not():
    # a 0.3 x 0.03 strip at 36 deg to the x axis; the line x = 0.05 cuts it near one end
    a = np.radians(36.0)
    u, v = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    corners = np.array([s * 0.15 * u + t * 0.015 * v for s in (-1, 1) for t in (-1, 1)])
    mid = g.chord_midpoint(corners, (1.0, 0.0), 0.05)
    assert mid[0] == pytest.approx(0.05)
    assert abs((mid @ v)) < 1e-9  # on the strip's axis
    beyond = corners[corners[:, 0] > 0.0]
    mean = beyond.mean(axis=0)
    off = mean + (0.05 - mean[0]) * np.array([1.0, 0.0])
    assert abs(off @ v) > 0.015  # the vertices' mean, moved to that depth, is off the strip
    assert g.chord_midpoint(corners, (1.0, 0.0), 0.5) is None  # the line misses the strip
    assert g.chord_midpoint(np.zeros((3, 2)), (1.0, 0.0), 0.0) is None  # no area
