"""Slide start configuration: a top drag's press is centred over the object (phases/slide_start.py)."""

from __future__ import annotations

from contextlib import contextmanager
from types import SimpleNamespace

import numpy as np
import pytest

from pregrasp_cli import assets, constants, hands
from pregrasp_cli.geometry import make_transform, matrix_to_pose, transform_points
from pregrasp_cli.phases import slide as S
from pregrasp_cli.phases import slide_start as ss
from pregrasp_cli.phases.slide_region import support_reach


@pytest.fixture(scope="module")
def scene():
    return assets.load_scene(constants.DEFAULT_SCENE)


@pytest.fixture(scope="module")
def tin():
    return assets.load_object(constants.BUNDLED_OBJECTS / "cookie_tin.obj")


#: how far (m) the press configuration is moved towards the base for a press at the lid's near edge: without
#: centring the tin then stays behind (measured: 0.50 m outside F; 0.15 m back, 72% of the radius off, still reached F)
EDGE_BACK = 0.17


def _worlds(scene):
    from pregrasp_cli.sim import World

    hand = hands.load_hand("five-finger")
    urdf = hands.robot_urdf(hand)
    return World(scene, hand, robot_urdf=urdf), World(scene, hand, robot_urdf=urdf)


def test_top_contact_offset_ignores_side_contacts():
    c = SimpleNamespace
    touching = {"a": c(position=(0.1, 0.0, 0.1), normal=(0.0, 0.0, 1.0)),
                "b": c(position=(0.2, 0.0, 0.1), normal=(0.0, 0.0, 1.0)),
                "side": c(position=(0.9, 0.9, 0.05), normal=(1.0, 0.0, 0.0))}
    assert np.allclose(ss.top_contact_offset(touching, (0.0, 0.0)), (-0.15, 0.0))
    assert ss.top_contact_offset({"side": touching["side"]}, (0.0, 0.0)) is None


@contextmanager
def _tin_on_table(scene, tin):
    """(kinematic World, physics World, tin body, (4, 4) tin pose): the tin far from the table's near edge."""
    T0 = make_transform([0.6, 0.2, 0.72])
    w, pw = _worlds(scene)
    with w, pw:
        yield w, pw, w.add_object(tin.mesh, tin.mass, T0), T0


def _edge_press(w, b, T0, mesh, back: float):
    """A press configuration moved ``back`` m towards the robot base and lowered onto the top again."""
    joints = ss.press_configuration(w, b, T0, mesh)
    assert joints is not None
    w.set_joints(joints)
    palm = w.hand.palm_link
    u = np.asarray(w.scene.robot.base_pose.position[:2]) - T0[:2, 3]
    u /= np.linalg.norm(u)
    T = w.link_pose(palm)
    T[:2, 3] += back * u
    links = ss.finger_links(w)
    for _ in range(40):
        assert w.arm_ik(palm, T, seed=w.get_joints(w.arm_joint_names), max_tries=3, rng=0, apply=True).success
        if w.link_contacts(links, b):
            return w.get_joints(), links
        T[2, 3] -= 0.002
    raise AssertionError("no contact")


def _offset_share(w, b, T0, mesh, links):
    c = transform_points(T0, np.asarray(mesh.centroid, float)[None])[0]
    d = ss.top_contact_offset(w.link_contacts(links, b), c[:2])
    return float(np.linalg.norm(d)) / support_reach(transform_points(T0, mesh.vertices), c, -d)


def test_centre_press_moves_an_edge_press_over_the_lid_and_keeps_a_centred_one(scene, tin):
    mesh = tin.mesh
    with _tin_on_table(scene, tin) as (w, _, b, T0):
        joints, links = _edge_press(w, b, T0, mesh, EDGE_BACK)
        assert _offset_share(w, b, T0, mesh, links) > 0.8  # the fingers press at the lid's near edge
        moved = ss.centre_press(w, b, T0, mesh, joints, links)
        assert not np.allclose(moved.positions, joints.positions)
        assert _offset_share(w, b, T0, mesh, links) <= 0.3  # now about the centre ...
        assert any(c.normal[2] >= ss.MIN_UP for c in w.link_contacts(links, b).values())  # ... and still on top
        assert not [h for h in w.robot_collisions(exclude=[b]) if h[1] == "table"]
        again = ss.centre_press(w, b, T0, mesh, moved, links)  # a centred press stays as it is
        assert np.allclose(again.positions, moved.positions)


def test_an_edge_press_drags_the_tin_into_the_edge_region(scene, tin):
    """Pressed at the near edge of its lid the tin is left behind on a long drag (without centring this one
    ended 0.50 m outside F); centred, the same press drags it into cylinder_slide_to_edge."""
    from pregrasp_cli.store import TemplateStore

    mesh = tin.mesh
    with TemplateStore.open(None) as store, _tin_on_table(scene, tin) as (w, pw, b, T0):
        manip = store.get("manipulation", "cylinder_slide_to_edge")
        joints, _ = _edge_press(w, b, T0, mesh, EDGE_BACK)
        sec = S.slide(w, pw, manip, mesh, tin.mass, matrix_to_pose(T0), joints, seed=0, max_simulations=2)
    assert sec["success"], sec["reason"]


def test_a_hovering_press_is_lowered_onto_the_top(scene, tin, monkeypatch):
    with _tin_on_table(scene, tin) as (w, _, b, T0):
        joints = ss.press_configuration(w, b, T0, tin.mesh)
        w.set_joints(joints)
        links = ss.finger_links(w)
        palm = w.hand.palm_link
        T = w.link_pose(palm)
        T[2, 3] += 0.04
        assert w.arm_ik(palm, T, seed=w.get_joints(w.arm_joint_names), max_tries=3, rng=0, apply=True).success
        assert not w.link_contacts(links, b)  # 40 mm above the lid
        gap = min(c.distance for c in w.closest_points(w.robot, b, ss.LOWER))
        calls = []
        real_ik = w.arm_ik
        monkeypatch.setattr(w, "arm_ik", lambda *a, **k: calls.append(1) or real_ik(*a, **k))
        lowered = ss.lower_onto_top(w, b, links)
        monkeypatch.setattr(w, "arm_ik", real_ik)
        assert lowered is not None
        # the descent above the hand's distance to the lid (less the slack) is skipped: not one IK per 2 mm of 40 mm
        assert 0.03 < gap < 0.045
        assert len(calls) <= (ss.LOWER_SLACK + 0.004) / ss.RAISE_STEP + 2 < 0.04 / ss.RAISE_STEP
        assert any(c.normal[2] >= ss.MIN_UP for c in w.link_contacts(links, b).values())
        assert abs(w.link_pose(palm)[2, 3] - (T[2, 3] - 0.04)) < 0.005  # about where the press touched
        T[1, 3] -= 0.3  # beside the tin, 40 mm above its lid's height
        assert w.arm_ik(palm, T, seed=w.get_joints(w.arm_joint_names), max_tries=3, rng=0, apply=True).success
        q = w.get_joints()
        assert ss.lower_onto_top(w, b, links) is None  # nothing under the hand: left as it was
        assert np.allclose(w.get_joints().positions, q.positions)
