"""Joint-space motion planning: pregrasp_cli.motion on toys, phases.trajectory on the kuka scene."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
import trimesh

from pregrasp_cli import motion
from pregrasp_cli.assets import load_scene
from pregrasp_cli.constants import DEFAULT_SCENE
from pregrasp_cli.hands import load_hand
from pregrasp_cli.model import JointState
from pregrasp_cli.phases.trajectory import (
    RESOLUTION, TrajectorySegment, dense_check, home_configuration, plan_lift, plan_segment,
)
from pregrasp_cli.sim import World

# -- 2-D toy: a wall at |x| < 0.3 with a gap only below y = -2 -----------------------------------

LO, HI = np.array([-3.0, -3.0]), np.array([3.0, 3.0])
START, GOAL = np.array([-2.0, 1.0]), np.array([2.0, 1.0])


def wall_free(q) -> bool:
    return not (abs(q[0]) < 0.3 and q[1] > -2.0)


def box_trap(q) -> bool:
    """Free except a closed square ring around (2, 2): its inside is valid but unreachable."""
    x, y = abs(q[0] - 2.0), abs(q[1] - 2.0)
    return not (max(x, y) < 0.6 and max(x, y) > 0.4)


def toy(seed, is_valid=wall_free, **kw):
    return motion.plan_path(START, GOAL, is_valid, LO, HI, rng=seed, **kw)


def test_rrt_connect_finds_a_valid_path_around_the_wall():
    res = toy(0)
    assert res.success, res.reason
    assert res.iterations > 0  # the straight segment crosses the wall
    assert np.allclose(res.path[0], START) and np.allclose(res.path[-1], GOAL)
    assert motion.max_step(res.path) <= RESOLUTION + 1e-12
    assert all(wall_free(q) and motion.within_limits(q, LO, HI) for q in res.path)
    assert min(q[1] for q in res.path) < -2.0  # it went through the gap
    assert res.smoothed_length <= res.raw_length + 1e-12


def test_toy_planning_is_deterministic_per_seed():
    a, b, c = toy(7), toy(7), toy(8)
    assert np.array_equal(a.path, b.path) and a.checks == b.checks and a.iterations == b.iterations
    assert not (a.path.shape == c.path.shape and np.array_equal(a.path, c.path))


@pytest.mark.parametrize("seed", range(5))
def test_shortcut_never_lengthens_and_keeps_validity(seed):
    rng = np.random.default_rng(seed)
    counter = motion.Counter(wall_free)
    raw = motion.rrt_connect(START, GOAL, counter, LO, HI, rng=rng).path
    assert raw is not None
    smooth = motion.shortcut(raw, counter, rng, iterations=80)
    assert motion.path_length(smooth) <= motion.path_length(raw) + 1e-12
    assert np.allclose(smooth[0], START) and np.allclose(smooth[-1], GOAL)
    assert all(wall_free(q) for q in motion.interpolate_path(smooth))


def test_interpolation_bounds_every_joint_step():
    path = np.array([[0.0, 0.0, 0.0], [1.0, -0.3, 0.02], [1.0, -0.3, 0.02], [-0.7, 2.0, 0.5]])
    dense = motion.interpolate_path(path, 0.05)
    assert np.all(np.abs(np.diff(dense, axis=0)) <= 0.05 + 1e-12)
    assert np.array_equal(dense[0], path[0]) and np.array_equal(dense[-1], path[-1])
    for q in path:  # every original waypoint is kept
        assert np.min(np.max(np.abs(dense - q), axis=1)) < 1e-12


def test_invalid_ends_and_limits_give_reasons_not_exceptions():
    res = motion.plan_path(START, np.array([0.0, 1.0]), wall_free, LO, HI, rng=0)
    assert not res.success and "goal" in res.reason and "collision" in res.reason and len(res.path) == 0
    res = motion.plan_path(START, np.array([4.0, 1.0]), wall_free, LO, HI, rng=0)
    assert not res.success and "limits" in res.reason


def test_time_cap_is_respected_for_an_unreachable_goal():
    goal = np.array([2.0, 2.0])
    assert box_trap(goal)
    t0 = time.perf_counter()
    res = motion.plan_path(START, goal, box_trap, LO, HI, rng=0, max_iterations=10**7, max_time=0.2)
    elapsed = time.perf_counter() - t0
    assert not res.success and "time" in res.reason
    assert elapsed < 0.5
    res = motion.plan_path(START, goal, box_trap, LO, HI, rng=0, max_iterations=50)
    assert not res.success and "50 iterations" in res.reason


# -- the kuka on the bundled scene ---------------------------------------------------------------

BOX_POSE = ((0.55, -0.30, 0.72 + 0.03), (0.0, 0.0, 0.0, 1.0))


@pytest.fixture(scope="module")
def world():
    w = World(load_scene(DEFAULT_SCENE), load_hand("five-finger"))
    w.box = w.add_object(trimesh.creation.box((0.10, 0.06, 0.06)), 0.3, BOX_POSE, name="box")
    yield w
    w.close()


def palm_goal(world, position, seed=0, collision_free=True) -> JointState:
    """Arm joints putting the palm at ``position`` with the home orientation (palm down)."""
    home = home_configuration(world)
    with world.saved():
        world.set_joints(home)
        T = world.link_pose(world.hand.palm_link)
        T[:3, 3] = position
        ik = world.arm_ik(world.hand.palm_link, T, collision_free=collision_free, max_tries=20, rng=seed)
    assert ik.success, ik.reason
    return ik.joints


def check_segment(world, seg: TrajectorySegment, ignore=()):
    """Independent re-check: steps, limits and World.robot_in_collision at every waypoint."""
    assert seg.success, seg.reason
    names = world.joint_names
    q = np.array([w.positions for w in seg.waypoints])
    assert all(w.names == names for w in seg.waypoints)
    assert np.max(np.abs(np.diff(q, axis=0))) <= RESOLUTION + 1e-9
    with world.saved():
        for w in seg.waypoints:
            assert world.within_limits(w)
            world.set_joints(w, couple=False)
            assert not world.robot_in_collision(exclude=ignore), world.robot_collisions(exclude=ignore)


def test_home_configuration_is_collision_free_above_the_table(world):
    home = home_configuration(world)
    assert home.names == world.joint_names
    with world.saved():
        world.set_joints(home)
        assert not world.robot_in_collision()
        palm = world.link_pose(world.hand.palm_link)[:3, 3]
        assert palm[2] > world.scene.table.height + 0.3


def test_kuka_segment_home_to_above_the_box_is_collision_free(world):
    goal = palm_goal(world, (0.55, -0.30, 0.72 + 0.06 + 0.10))
    seg = plan_segment(world, home_configuration(world), goal, seed=0, name="home->pre-slide")
    check_segment(world, seg)
    assert np.allclose(seg.waypoints[-1].as_map()[goal.names[0]], goal.positions[0])
    d = seg.to_dict()
    assert d["planner"]["collision_checks"] > 0 and "time" not in d["planner"]
    assert "time" in seg.to_dict(include_time=True)["planner"]


def test_kuka_segment_around_an_obstacle_uses_the_tree_and_is_deterministic(world):
    # a tall pillar between the hand over the box and the hand over a point 0.45 m to its left
    pillar = world.add_object(trimesh.creation.box((0.08, 0.08, 0.5)), 1.0, ((0.55, -0.05, 0.72 + 0.25), (0, 0, 0, 1)))
    try:
        a = palm_goal(world, (0.55, -0.30, 0.90))
        b = palm_goal(world, (0.55, 0.20, 0.90))
        segs = [plan_segment(world, a, b, seed=3, name="around", max_time=2.0) for _ in range(2)]
        check_segment(world, segs[0])
        assert segs[0].iterations > 0 and segs[0].smoothed_length <= segs[0].raw_length + 1e-9
        assert json.dumps(segs[0].to_dict(), sort_keys=True) == json.dumps(segs[1].to_dict(), sort_keys=True)
    finally:
        world.remove_body(pillar)


def test_dense_check_finds_what_lies_between_free_waypoints(world):
    """The straight line between two free configurations on either side of a pillar runs through it:
    the dense check catches it at the first interval; the planner's own path around it passes."""
    pillar = world.add_object(trimesh.creation.box((0.08, 0.08, 0.5)), 1.0, ((0.55, -0.05, 0.72 + 0.25), (0, 0, 0, 1)))
    try:
        a = palm_goal(world, (0.55, -0.30, 0.90))
        b = palm_goal(world, (0.55, 0.20, 0.90))
        full = [JointState.from_map(dict(world.get_joints().as_map(), **q.as_map())) for q in (a, b)]
        before = world.get_joints()
        assert dense_check(world, full) == 0
        assert world.get_joints() == before
        seg = plan_segment(world, a, b, seed=3, name="around", max_time=2.0)
        assert seg.success and dense_check(world, seg.waypoints) is None
    finally:
        world.remove_body(pillar)


def test_goal_in_collision_fails_with_a_reason(world):
    into_table = JointState(world.arm_joint_names, (0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    with world.saved():
        world.set_joints(into_table)
        assert world.robot_in_collision()
    seg = plan_segment(world, home_configuration(world), into_table, seed=0, name="bad")
    assert not seg.success and "goal" in seg.reason and "collision" in seg.reason and seg.waypoints == ()
    beyond = JointState(("lbr_iiwa_joint_2",), (3.0,))
    seg = plan_segment(world, home_configuration(world), beyond, seed=0, name="bad")
    assert not seg.success and "limits" in seg.reason


def test_time_cap_on_the_kuka(world):
    pillar = world.add_object(trimesh.creation.box((0.08, 0.08, 0.5)), 1.0, ((0.55, -0.05, 0.72 + 0.25), (0, 0, 0, 1)))
    try:
        a = palm_goal(world, (0.55, -0.30, 0.90))
        b = palm_goal(world, (0.55, 0.20, 0.90))
        t0 = time.perf_counter()
        seg = plan_segment(world, a, b, seed=3, name="around", max_time=0.005)
        assert time.perf_counter() - t0 < 0.3
        assert not seg.success and "time" in seg.reason
    finally:
        world.remove_body(pillar)


def test_world_state_is_put_back(world):
    before = world.get_joints()
    plan_segment(world, home_configuration(world), palm_goal(world, (0.5, -0.2, 0.95)), seed=1, name="x")
    assert world.get_joints() == before


def test_contact_ends_and_the_vertical_lift_with_the_object_held(world):
    # a grasp-like end pressing 5 mm into the box: only reachable with the object_body allowance
    top = 0.72 + 0.06
    pressing = palm_goal(world, (0.55, -0.30, top + 0.015), collision_free=False)
    with world.saved():
        world.set_joints(pressing)
        depth = min(c.distance for c in world.closest_points(world.robot, world.box, 0.01))
        assert -0.01 < depth < -0.003
        assert not world.robot_in_collision(exclude=(world.box,))
    pre = palm_goal(world, (0.55, -0.30, top + 0.15))
    strict = plan_segment(world, pre, pressing, seed=0, name="slide-end->grasp")
    assert not strict.success and "goal" in strict.reason
    seg = plan_segment(world, pre, pressing, seed=0, name="slide-end->grasp", object_body=world.box)
    check_segment(world, seg, ignore=(world.box,))
    goal_q = np.array(pressing.positions)
    with world.saved():  # away from the contact end the box is not penetrated
        for w in seg.waypoints:
            q = np.array([w.as_map()[n] for n in pressing.names])
            world.set_joints(w, couple=False)
            if np.max(np.abs(q - goal_q)) > 0.15:
                assert not world.in_collision(world.robot, world.box)
    lift = plan_lift(world, pre, seed=0, object_body=None)
    check_segment(world, lift)
    with world.saved():
        world.set_joints(lift.waypoints[0])
        p0 = world.link_pose(world.hand.palm_link)[:3, 3]
        world.set_joints(lift.waypoints[-1])
        p1 = world.link_pose(world.hand.palm_link)[:3, 3]
    assert p1[2] - p0[2] == pytest.approx(0.10, abs=0.006)
    assert np.linalg.norm(p1[:2] - p0[:2]) < 0.006  # vertical
    # holding a long bar under the palm: it moves with the palm, so a block above its far end
    # (clear of the hand) stops the held lift but not the empty one
    bar_pose = ((0.55 + 0.15, -0.30, 1.0), (0.0, 0.0, 0.0, 1.0))
    bar = world.add_object(trimesh.creation.box((0.40, 0.03, 0.03)), 0.2, bar_pose, name="bar")
    block = world.add_object(trimesh.creation.box((0.06, 0.10, 0.04)), 0.2, ((0.82, -0.30, 1.0), (0, 0, 0, 1)))
    try:
        with world.saved():
            world.set_joints(pre)
            palm = world.link_pose(world.hand.palm_link)[:3, 3]
        bottom = palm[2] - 0.03
        world.set_object_pose(bar, ((0.55 + 0.15, -0.30, bottom - 0.015), (0, 0, 0, 1)))
        world.set_object_pose(block, ((0.82, -0.30, bottom + 0.05), (0, 0, 0, 1)))
        assert not world.in_collision(bar, block)
        free = plan_lift(world, pre, seed=0, object_body=None)
        assert free.success, free.reason
        blocked = plan_lift(world, pre, seed=0, object_body=bar)
        assert not blocked.success and "collision" in blocked.reason
        assert world.object_pose(bar).position[2] == pytest.approx(bottom - 0.015, abs=1e-6)  # put back
    finally:
        world.remove_body(bar)
        world.remove_body(block)


def test_a_push_start_with_no_straight_path_is_approached_from_its_standoff(world, monkeypatch):
    """_to_push: the path straight to the push's first waypoint when RRT-Connect finds one; else a path
    to PUSH_STANDOFF back against the press and the straight approach from there, ending at the push."""
    import math

    from pregrasp_cli.phases import trajectory as Tr

    top = 0.72 + 0.06
    pressing = palm_goal(world, (0.55, -0.30, top + 0.015), collision_free=False)  # touching the box top
    home, slide = home_configuration(world), {"press_direction": [0.0, 0.0, -1.0]}
    direct = Tr._to_push(world, home, pressing, slide, 0, "home", "slide", world.box, math.inf)
    assert [s.name for s in direct] == ["home->slide"] and direct[0].success
    real = Tr.plan_segment

    def no_straight_path(w, start, goal, **kw):
        if kw["name"] == "home->slide":
            return Tr._failed(kw["name"], "no path within 2000 iterations", "rrt_connect", 0, time.perf_counter())
        return real(w, start, goal, **kw)
    monkeypatch.setattr(Tr, "plan_segment", no_straight_path)
    segs = Tr._to_push(world, home, pressing, slide, 0, "home", "slide", world.box, math.inf)
    assert [s.name for s in segs] == ["home->pre-slide", "pre-slide->slide"] and all(s.success for s in segs)
    check_segment(world, segs[0])
    check_segment(world, segs[1], ignore=(world.box,))
    assert segs[0].waypoints[-1].as_map() == pytest.approx(segs[1].waypoints[0].as_map())
    end = segs[1].waypoints[-1].as_map()
    assert all(end[n] == pytest.approx(v) for n, v in pressing.as_map().items())
    with world.saved():
        world.set_joints(segs[1].waypoints[0], couple=False)
        p0 = world.link_pose(world.hand.palm_link)[:3, 3]
        world.set_joints(pressing)
        p1 = world.link_pose(world.hand.palm_link)[:3, 3]
    assert p0 - p1 == pytest.approx([0.0, 0.0, Tr.PUSH_STANDOFF], abs=0.006)  # straight back up the press


def test_a_path_that_fails_the_dense_check_is_planned_again_at_the_dense_resolution(world, monkeypatch):
    """The retry checks at DENSE_RESOLUTION: at RESOLUTION the same straight path would come back."""
    from pregrasp_cli.phases import trajectory as Tr

    a, b = palm_goal(world, (0.55, -0.30, 0.90)), palm_goal(world, (0.55, 0.20, 0.90))
    steps, real = [], Tr.dense_check

    def step(seg_waypoints):
        q = np.array([w.positions for w in seg_waypoints])
        return float(np.max(np.abs(np.diff(q, axis=0))))

    def first_fails(w, waypoints, **kw):
        steps.append(step(waypoints))
        return 0 if len(steps) == 1 else real(w, waypoints, **kw)
    monkeypatch.setattr(Tr, "dense_check", first_fails)
    seg = Tr.plan_segment(world, a, b, seed=3, name="straight", max_time=2.0)
    assert seg.success and len(steps) == 2
    assert steps[0] > 2 * Tr.DENSE_RESOLUTION and steps[1] <= Tr.DENSE_RESOLUTION + 1e-9
    assert seg.to_dict()["planner"]["resolution"] == Tr.DENSE_RESOLUTION  # the record says so
