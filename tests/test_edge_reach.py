"""F of the flat slide keeps the edge pinch, not only the object's centre, where the arm reaches it."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from pregrasp_cli import assets, constants
from pregrasp_cli.geometry import make_transform, transform_points
from pregrasp_cli.model import FinalRegion, Manipulation, ManipulationConstraints
from pregrasp_cli.phases import slide_region as sr

BAND = [(0.18, -0.62), (0.34, -0.62), (0.34, -0.13), (0.18, -0.13)]  # the flat template's F (robot frame)


@pytest.fixture(scope="module")
def scene():
    return assets.load_scene(constants.DEFAULT_SCENE)


def _manip(grasps):
    return Manipulation("m", "flat", "slide", ManipulationConstraints(), FinalRegion(tuple(BAND), "robot", (0.3, 0.48)),
                        grasps, "test")


def _ruler(yaw_deg: float) -> np.ndarray:
    ruler = trimesh.creation.box([0.3, 0.03, 0.003])
    T = make_transform([0.3, -0.3, 0.7215], [0, 0, np.sin(np.radians(yaw_deg) / 2), np.cos(np.radians(yaw_deg) / 2)])
    return transform_points(T, ruler.vertices)


def test_the_pinch_offset_is_where_the_ruler_crosses_halfway_out():
    v = _ruler(110.0)  # 20 deg off the edge, its overhanging end towards +y
    e = sr.extent_across_edge(v, (1.0, 0.0))
    dy = sr.pinch_offset(v, e, 0.39)
    # the ruler's axis at half the overhang's depth: x_min + 0.39 e / 2 lies t along it from the centre
    a = np.radians(110.0)
    x_out = 0.15 * abs(np.cos(a)) + 0.015 * np.sin(a)  # centre -> outermost point along -x
    t = (x_out - 0.5 * 0.39 * e) / abs(np.cos(a))
    assert dy == pytest.approx(t * np.sin(a), abs=0.006)
    assert sr.pinch_offset(_ruler(0.0), 0.3, 0.39) == pytest.approx(0.0, abs=1e-9)  # straight across
    assert sr.pinch_offset(_ruler(70.0), sr.extent_across_edge(_ruler(70.0), (1.0, 0.0)), 0.39) == pytest.approx(-dy)


def test_f_keeps_the_pinch_within_the_templates_range_along_the_edge(scene):
    pinch = _manip(("edge_pinch", "lateral_pinch"))
    ys = {}
    for yaw in (0.0, 110.0, 70.0):
        poly = np.array(sr.final_region(pinch, scene, _ruler(yaw))["polygon"])
        ys[yaw] = (poly[:, 1].min(), poly[:, 1].max())
    assert ys[0.0] == pytest.approx((-0.62, -0.13), abs=1e-9)  # pinched at its centre: F as the template's
    v = _ruler(110.0)
    dy = sr.pinch_offset(v, sr.extent_across_edge(v, (1.0, 0.0)), 0.39)
    assert dy > 0.09
    assert ys[110.0] == pytest.approx((-0.62, -0.13 - dy), abs=1e-9)  # no pinch over the arm's base
    assert ys[70.0] == pytest.approx((-0.62 + dy, -0.13), abs=1e-9)  # nor beyond the far end
    near = np.array(sr.final_region(pinch, scene, _ruler(176.0))["polygon"])  # pinched 1-2 cm off its centre
    assert 0 < abs(sr.pinch_offset(_ruler(176.0), 0.3, 0.39)) <= sr.PINCH_SLACK
    assert (near[:, 1].min(), near[:, 1].max()) == pytest.approx((-0.62, -0.13), abs=1e-9)
    other = np.array(sr.final_region(_manip(("lateral_pinch",)), scene, v)["polygon"])
    assert (other[:, 1].min(), other[:, 1].max()) == pytest.approx((-0.62, -0.13), abs=1e-9)
