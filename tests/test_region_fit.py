"""Which final regions hold a grasp that spans the object (pregrasp_cli.phases.region_fit)."""

from __future__ import annotations

import numpy as np
import pytest

from pregrasp_cli import assets, constants
from pregrasp_cli.phases.context import make_trial, open_world
from pregrasp_cli.phases.region_fit import PAD, aperture, footprint_width, region_fit
from pregrasp_cli.phases.plan import PlanConfig, _combos
from pregrasp_cli.phases.slide import choose_manipulation
from pregrasp_cli.store import TemplateStore


@pytest.fixture
def store(tmp_env):
    with TemplateStore.open(tmp_env["PREGRASP_DB"], seed=True) as s:
        yield s


def _bundled(name: str):
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    t = make_trial(assets.load_object(constants.BUNDLED_OBJECTS / f"{name}.obj"), scene)
    return t, assets.object_pose_on_table(t.obj, scene, 0.5, -0.2, 0.7)


def test_footprint_width_is_the_smallest_caliper_width():
    a = np.radians(30.0)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    rect = np.array([[-0.1, -0.03], [0.1, -0.03], [0.1, 0.03], [-0.1, 0.03], [0.0, 0.0]]) @ R.T
    assert footprint_width(rect) == pytest.approx(0.06)
    assert footprint_width([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]) == pytest.approx(0.0, abs=1e-12)
    assert footprint_width([[0.3, 0.4]]) == 0.0


@pytest.mark.parametrize("name,category,fits", [
    # the 200 mm tin is wider than the large-diameter wrap opens; at the edge the medium wrap closes
    # across its 90 mm height, fingers under the overhang
    ("cookie_tin", "cylinder", {"cylinder_slide_to_reach": False, "cylinder_slide_to_edge": True}),
    ("water_jug", "cylinder", {"cylinder_slide_to_reach": True, "cylinder_slide_to_edge": True}),
    # a book lying flat: 170 mm across, no wrap spans it inland; its 60 mm height at the edge
    ("dictionary", "heavy_box", {"heavy_box_slide_to_body": False, "heavy_box_slide_to_edge": True}),
])
def test_a_region_fits_when_a_grasp_of_it_opens_past_the_object(store, name, category, fits):
    t, pose = _bundled(name)
    world = open_world(t)
    try:
        q0 = world.get_joints().positions
        got = {m.name: region_fit(world, store, m, t.obj.mesh, pose) for m in store.manipulations(category)}
        assert world.get_joints().positions == pytest.approx(q0)  # the robot is put back
        assert {n: ok for n, (ok, _) in got.items()} == fits
        for n, (ok, why) in got.items():
            assert why.startswith(n) and ("opens" in why)
        # the chosen manipulation: the first that fits, in the category's order
        chosen = choose_manipulation(store, category, fit=lambda m: region_fit(world, store, m, t.obj.mesh, pose)[0])
        assert fits[chosen.name]
    finally:
        world.close()


def test_the_measure_is_the_open_aperture_less_two_pads_and_two_hands_never_fit(store):
    t, pose = _bundled("cookie_tin")
    world = open_world(t)
    try:
        wrap = store.get("grasp_type", "large_diameter_wrap")
        reach = store.get("manipulation", "cylinder_slide_to_reach")
        ok, why = region_fit(world, store, reach, t.obj.mesh, pose)
        assert not ok and f"opens {(aperture(world, wrap) - 2 * PAD) * 1000:.0f} mm" in why and "200 mm" in why
        # keyboard_end_push allows only the bimanual side squeeze in the body region
        body = store.get("manipulation", "heavy_box_slide_to_body")
        ok, why = region_fit(world, store, body, t.obj.mesh, pose, "keyboard_end_push")
        assert not ok and "no one-handed grasp type" in why
    finally:
        world.close()


def test_plan_fallbacks_go_only_to_fitting_regions_when_there_are_any(store):
    q = {"names": ["rh_FFJ3"], "positions": [0.0]}
    usable = [{"preshape": p, "reachable": True, "joints": q}
              for p in ("vga_top_spread_press", "keyboard_end_push", "keyboard_flat_hand_press")]
    adapted = {"adapt": {"candidates": usable}}
    plain = _combos(adapted, store, "heavy_box", PlanConfig(max_preshapes=3), 0)
    assert {m.name for _, m in plain} == {"heavy_box_slide_to_edge", "heavy_box_slide_to_body"}
    edge_only = _combos(adapted, store, "heavy_box", PlanConfig(max_preshapes=3), 0,
                        lambda m, p: m.name == "heavy_box_slide_to_edge")
    assert edge_only == [km for km in plain if km[1].name == "heavy_box_slide_to_edge"] and edge_only
    assert _combos(adapted, store, "heavy_box", PlanConfig(max_preshapes=3), 0, lambda m, p: False) == plain


def test_the_one_handed_edge_wraps_keep_away_from_the_arms_base(store):
    """The medium wrap over the near edge (fingers under the overhang, thumb on top) holds a heavy
    box where the arm reaches the edge from its side, not close to its own base: the book's 18 Table 2
    slide-end poses were grasped at 12 of 18 when moved to y = -0.45 m and at 5 of 18 at -0.35 m (the
    food box's at 12 and 10). The edge regions of heavy boxes and of the cookie tin end on the robot's
    right (scripts/make_templates.py)."""
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    base_y = scene.robot.base_pose.position[1]
    for name, y_max in (("heavy_box_slide_to_edge", -0.40), ("cylinder_slide_to_edge", -0.28)):
        m = store.get("manipulation", name)
        ys = [v[1] for v in m.final_region.polygon]
        assert "medium_wrap" in m.grasp_types
        assert max(ys) == pytest.approx(y_max) and max(ys) - base_y <= -0.28
        assert min(ys) >= -0.6  # beyond, the wrap is out of the arm's reach
