"""Contact regions (phases/grasp_contacts.py) and surface rays (phases/grasp_rays.py)."""

from __future__ import annotations

import numpy as np
import trimesh

from pregrasp_cli import assets, constants
from pregrasp_cli.phases.grasp_contacts import HullSet, link_cores, link_region, region_contacts
from pregrasp_cli.phases.context import make_trial, open_world
from pregrasp_cli.phases.grasp_rays import surface_rays
from pregrasp_cli.quality import evaluate_grasp


def _plate_hulls():
    plate = trimesh.creation.box(extents=(0.1, 0.1, 0.004))
    return plate, HullSet.of_object(plate, "convex")


def test_hull_distance_is_signed_and_misses_past_an_edge():
    _, hulls = _plate_hulls()
    pts = np.array([[0.0, 0.0, 0.012], [0.01, 0.0, 0.0], [0.08, 0.0, 0.012]])
    d, n = hulls.signed_distance(pts, 0.002)
    assert np.isclose(d[0], 0.010) and np.allclose(n[0], (0, 0, 1))
    assert d[1] < 0  # inside
    assert np.isinf(d[2])  # its foot on the top plane lies past the plate's edge


def test_a_box_lying_on_a_face_touches_with_its_whole_bottom_and_keeps_its_corners():
    plate, hulls = _plate_hulls()
    pad = [("box", (0.04, 0.02, 0.01), np.eye(4))]
    T_link = np.eye(4)
    T_link[2, 3] = 0.002 + 0.005  # bottom face of the pad on the plate's top
    points, normals = link_region(link_cores(pad), T_link, np.eye(4), hulls, 0.001, plate, 0.002)
    assert len(points) > 4 and np.allclose(points[:, 2], 0.002) and np.allclose(normals, (0, 0, 1))
    contacts = region_contacts("pad", points, normals)
    corners = {(round(c.position[0], 4), round(c.position[1], 4)) for c in contacts}
    assert {(-0.02, -0.01), (0.02, -0.01), (-0.02, 0.01), (0.02, 0.01)} <= corners
    lifted = T_link.copy()
    lifted[2, 3] += 0.005
    assert len(link_region(link_cores(pad), lifted, np.eye(4), hulls, 0.001)[0]) == 0


def test_opposing_face_contacts_hold_a_plate_where_two_point_contacts_cannot():
    """A planar region transmits the wrenches of point contacts at its corners (GraspIt face contacts):
    two pads squeezing a plate are force closure; their centre points alone leave the torque about
    the line between them free."""
    plate, hulls = _plate_hulls()
    pad = link_cores([("box", (0.03, 0.03, 0.01), np.eye(4))])
    top, bottom = np.eye(4), np.eye(4)
    top[2, 3], bottom[2, 3] = 0.007, -0.007
    contacts = []
    for T in (top, bottom):
        contacts += region_contacts("pad", *link_region(pad, T, np.eye(4), hulls, 0.001))
    kw = dict(mu=0.5, center=np.zeros(3), vertices=plate.vertices)
    assert evaluate_grasp(contacts, **kw).force_closure
    centres = np.array([[0, 0, 0.002, 0, 0, 1], [0, 0, -0.002, 0, 0, -1]], dtype=float)
    assert not evaluate_grasp(centres, **kw).force_closure


def test_link_shapes_agree_with_pybullet_distances():
    """Core points built from World.link_shapes sit where pybullet's collision shapes are."""
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    trial = make_trial(assets.load_object(constants.BUNDLED_OBJECTS / "stapler.obj"), scene)
    box = trimesh.creation.box(extents=(0.3, 0.3, 0.3))
    with open_world(trial) as world:
        palm = world.link_pose(world.hand.palm_link)
        pose = np.eye(4)
        pose[:3, 3] = palm[:3, 3] + (0.0, 0.0, -0.2)  # a big box under the palm
        body = world.add_object(box, 1.0, pose, name="box", visual=False)
        hulls = HullSet.of_object(box, "convex")
        checked = 0
        for link in ("rh_palm", "rh_ffproximal", "rh_thdistal", "rh_fftip"):
            cores, radii = link_cores(world.link_shapes(link))
            T = world.link_pose(link)
            world_pts = cores @ T[:3, :3].T + T[:3, 3]
            d, _ = hulls.signed_distance((world_pts - pose[:3, 3]) @ pose[:3, :3], 0.001)
            ours = float(np.min(d - radii))
            theirs = min(c.distance for c in world.closest_points(world.robot, body, 1.0, link_a=link))
            if np.isfinite(ours):
                checked += 1
                assert abs(ours - theirs) < 0.002, link  # the grid's resolution, pybullet's margin
    assert checked >= 2


def test_surface_rays_cover_the_object_and_are_reproducible():
    mesh = trimesh.creation.box(extents=(0.2, 0.1, 0.06))
    T = np.eye(4)
    T[2, 3] = 0.75 + 0.03
    rays = surface_rays(mesh, T, 0.75, 10, 4)
    again = surface_rays(mesh, T, 0.75, 10, 4)
    assert len(rays) == 40
    assert all(np.array_equal(a.point, b.point) and np.array_equal(a.closing, b.closing) for a, b in zip(rays, again))
    for r in rays:
        assert abs(np.linalg.norm(r.approach) - 1) < 1e-9 and abs(r.approach @ r.closing) < 1e-9
        assert r.approach[2] < 0.3  # never from under the object
        assert r.point[2] >= 0.75 + 0.015 - 1e-9 or r.approach[2] < -0.7  # low sides are left out
    spread = np.ptp(np.array([r.point for r in rays]), axis=0)
    assert spread[0] > 0.15 and spread[1] > 0.07  # farthest-point thinning covers the object
