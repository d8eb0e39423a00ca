"""The pybullet boundary (pregrasp_cli.sim): World set-up, queries, IK, state, objects, friction."""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

from pregrasp_cli import constants
from pregrasp_cli.geometry import make_transform, rotation_angle
from pregrasp_cli.model import (
    Coupling, FingerSpec, FrictionSpec, HandSpec, JointState, PlacementRegion, Pose, RobotSpec, Scene, Table,
)
from pregrasp_cli.sim import World, resolve_urdf

TABLE_HEIGHT = 0.72


def make_scene(hand_object: float = 1.0, object_table: float = 0.3) -> Scene:
    return Scene(
        name="test",
        table=Table(size=(1.0, 1.6, 0.05), height=TABLE_HEIGHT, center=(0.65, -0.2)),
        robot=RobotSpec(arm="pybullet_data:kuka_iiwa/model.urdf", hand="tiny", base_pose=Pose((0.0, 0.0, 0.72))),
        placement=PlacementRegion(center=(0.5, -0.2), size=(0.6, 1.2)),
        friction=FrictionSpec(hand_object=hand_object, object_table=object_table),
    )


# a two-finger hand: palm box, each finger abduction + proximal + distal (distal = proximal)
TINY_HAND_LINKS = """
  <link name="th_mount"><inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="th_mount_palm" type="fixed"><parent link="th_mount"/><child link="th_palm"/><origin xyz="0 0 0.01"/></joint>
  <link name="th_palm">
    <inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.08 0.08 0.02"/></geometry></collision>
  </link>
{fingers}
"""
FINGER = """
  <joint name="{f}_abd" type="revolute"><parent link="th_palm"/><child link="{f}_base"/>
    <origin xyz="{x} 0 0.01"/><axis xyz="1 0 0"/><limit lower="-0.3" upper="0.3" effort="5" velocity="2"/></joint>
  <link name="{f}_base"><inertial><mass value="0.01"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="{f}_prox" type="revolute"><parent link="{f}_base"/><child link="{f}_l1"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="5" velocity="2"/></joint>
  <link name="{f}_l1">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.012 0.012 0.03"/></geometry></collision>
  </link>
  <joint name="{f}_dist" type="revolute"><parent link="{f}_l1"/><child link="{f}_l2"/>
    <origin xyz="0 0 0.04"/><axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="5" velocity="2"/></joint>
  <link name="{f}_l2">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.012 0.012 0.03"/></geometry></collision>
  </link>
  <joint name="{f}_tipj" type="fixed"><parent link="{f}_l2"/><child link="{f}_tip"/><origin xyz="0 0 0.04"/></joint>
  <link name="{f}_tip">
    <inertial><mass value="0.005"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
"""


def tiny_hand(tmp_path: Path) -> tuple[HandSpec, Path]:
    """Write kuka + tiny hand as one URDF (absolute mesh paths) and return its HandSpec."""
    arm = resolve_urdf("pybullet_data:kuka_iiwa/model.urdf")
    text = arm.read_text()
    text = re.sub(r'filename="([^"]+)"', lambda m: f'filename="{(arm.parent / m.group(1)).as_posix()}"', text)
    fingers = FINGER.format(f="fa", x=0.025) + FINGER.format(f="fb", x=-0.025)
    mount = ('<joint name="flange_mount" type="fixed"><parent link="lbr_iiwa_link_7"/><child link="th_mount"/>'
             '<origin xyz="0 0 0.045"/></joint>')
    text = text.replace("</robot>", TINY_HAND_LINKS.format(fingers=fingers) + mount + "\n</robot>")
    path = tmp_path / "kuka_tiny.urdf"
    path.write_text(text)
    spec = HandSpec(
        name="tiny", urdf=str(path), mount_link="th_mount", palm_link="th_palm",
        approach_axis=(0.0, 0.0, 1.0), palm_normal=(0.0, 0.0, 1.0),
        fingers=tuple(FingerSpec(f, "finger", (f"{f}_abd", f"{f}_prox", f"{f}_dist"), f"{f}_tip") for f in ("fa", "fb")),
        couplings=tuple(Coupling(f"{f}_dist", f"{f}_prox") for f in ("fa", "fb")),
    )
    return spec, path


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))


@pytest.fixture
def world():
    w = World(make_scene(), None)
    yield w
    w.close()


@pytest.fixture
def hand_world(tmp_path):
    spec, path = tiny_hand(tmp_path)
    w = World(make_scene(), spec, robot_urdf=path)
    yield w
    w.close()


def l_shape() -> trimesh.Trimesh:
    """A concave L of two touching boxes (watertight, 1.3e-3... m^3)."""
    a = trimesh.creation.box((0.16, 0.04, 0.04))
    b = trimesh.creation.box((0.04, 0.04, 0.12))
    b.apply_translation((-0.06, 0.0, 0.08))
    return trimesh.util.concatenate([a, b])


def test_connect_close_leaves_no_client():
    with World(make_scene(), None) as w:
        assert w.connected
        cid = w.client_id
    assert not w.connected and w.client_id == -1
    w.close()  # idempotent
    w2 = World(make_scene(), None)
    assert w2.connected and w2.client_id != -1
    w2.close()
    assert not w2.connected and cid >= 0


def test_scratch_world_is_a_twin_on_its_own_client_sharing_the_work_counters(hand_world):
    w = hand_world
    s = w.scratch()
    assert s is w.scratch() and s.client_id != w.client_id and s.connected
    assert s.joint_names == w.joint_names and s.disabled_pairs == w.disabled_pairs
    files = [[v[4] for v in x._p.getVisualShapeData(x.robot)] for x in (w, s)]
    assert files[0] != files[1]  # the twin loads no visual meshes (pybullet draws its collision shapes)
    w.set_joints({"lbr_iiwa_joint_2": 0.4})
    s.reset_simulation()
    s.step(7)
    assert w.get_joints(["lbr_iiwa_joint_2"]).positions == (0.4,)  # the twin leaves this World alone
    assert w.stats["steps"] == 7 and w.stats["resets"] == 1 and s.stats is w.stats
    w.close()
    assert not s.connected


def test_table_top_is_at_table_height(world):
    lo, hi = world.aabb(world.table)
    assert hi[2] == pytest.approx(TABLE_HEIGHT, abs=1e-6)
    assert lo[2] == pytest.approx(TABLE_HEIGHT - 0.05, abs=1e-6)
    assert (lo[0] + hi[0]) / 2 == pytest.approx(0.65, abs=1e-6)
    assert world.arm_joint_names == tuple(f"lbr_iiwa_joint_{i}" for i in range(1, 8))
    assert world.hand_joint_names == ()


def test_clear_removes_objects_and_constraints_and_sends_the_robot_home(hand_world):
    w = hand_world
    home = w.get_joints()
    table, robot = w.table, w.robot
    box = trimesh.creation.box((0.05, 0.05, 0.05))
    a = w.add_object(box, 0.2, Pose((0.6, 0.0, TABLE_HEIGHT + 0.03)))
    b = w.add_object(box, 0.2, Pose((0.6, 0.2, TABLE_HEIGHT + 0.03)))
    w.create_fixed_constraint(a, -1, b, -1)
    w.set_joints({"lbr_iiwa_joint_2": 0.4})
    w.clear()
    assert w.objects == {} and w._constraints == {} and w._p.getNumConstraints() == 0
    assert sorted(w.bodies()) == sorted(x for x in (w.floor, w.pedestal, table, robot) if x >= 0)
    assert w._p.getNumBodies() == len(w.bodies())
    assert w.get_joints() == home and w.robot == robot and w.stats["resets"] == 0
    c = w.add_object(box, 0.2, Pose((0.6, 0.0, TABLE_HEIGHT + 0.03)))  # usable again
    assert set(w.objects) == {c}


def test_box_dropped_on_table_rests_on_top(world):
    box = trimesh.creation.box((0.10, 0.08, 0.06))
    body = world.add_object(box, 0.5, Pose((0.6, -0.2, TABLE_HEIGHT + 0.1)), name="box")
    assert world.objects[body].collision == "convex"
    world.step(360)
    pose = world.object_pose(body)
    assert pose.position[2] == pytest.approx(TABLE_HEIGHT + 0.03, abs=2e-3)
    assert pose.position[0] == pytest.approx(0.6, abs=2e-3) and pose.position[1] == pytest.approx(-0.2, abs=2e-3)
    lin, ang = world.body_velocity(body)
    assert np.linalg.norm(lin) < 1e-2 and np.linalg.norm(ang) < 1e-1
    assert not world.in_collision(body)


def test_weight_applied_as_a_force_with_gravity_off_is_gravity_exactly(world):
    # the push (slide_physics.push) turns the client's gravity off and applies the object's weight itself:
    # a box tipping over the table's edge must move bit for bit as under gravity
    box = trimesh.creation.box((0.10, 0.08, 0.06))

    def drop(own_weight: bool) -> list:
        world.reset_simulation()
        body = world.add_object(box, 0.5, Pose((0.6, -0.2, TABLE_HEIGHT + 0.1), (0.1, 0.2, 0.3, 0.927)))
        world.set_body_velocity(body, (0.3, 0.0, 0.0), (0.0, 2.0, 0.0))
        if own_weight:
            world.set_gravity((0.0, 0.0, 0.0))
        weight = world.dynamics(body)["mass"] * np.asarray(world.scene.gravity, float)
        poses = []
        for _ in range(240):
            if own_weight:
                world.apply_force(body, weight)
            world.step()
            poses.append(world.body_link_pose(body, -1).tolist())
        world.set_gravity()
        return poses

    under_gravity = drop(False)
    assert under_gravity == drop(True)
    assert under_gravity[-1][2][3] < TABLE_HEIGHT + 0.05  # it fell and landed: the test saw contacts


def test_object_pose_is_the_mesh_frame_not_the_com(world):
    mesh = trimesh.creation.box((0.1, 0.1, 0.1))
    mesh.apply_translation((0.2, 0.0, 0.0))  # mesh frame 0.2 m from the centroid
    q = (0.0, 0.0, np.sin(0.3), np.cos(0.3))
    body = world.add_object(mesh, 1.0, Pose((0.5, 0.0, 1.0), q), name="off")
    pose = world.object_pose(body)
    assert np.allclose(pose.position, (0.5, 0.0, 1.0), atol=1e-9)
    assert np.allclose(pose.quat_xyzw, q, atol=1e-9)
    world.set_object_pose(body, ((0.4, 0.1, 1.2), (0, 0, 0, 1)))
    assert np.allclose(world.object_pose(body).position, (0.4, 0.1, 1.2), atol=1e-9)


def test_concave_mesh_gets_cached_decomposition_and_rotates(world, tmp_path):
    mesh = l_shape()
    t0 = time.perf_counter()
    body = world.add_object(mesh, 0.4, Pose((0.6, 0.0, 1.2)), name="L")
    first = time.perf_counter() - t0
    info = world.objects[body]
    assert info.collision == "vhacd" and info.hulls >= 2
    cached = list((tmp_path / "cache" / "pregrasp" / "vhacd").glob("*.obj"))
    assert len(cached) == 1
    t0 = time.perf_counter()
    body2 = world.add_object(mesh, 0.4, Pose((0.3, 0.3, 1.2)), name="L2")
    second = time.perf_counter() - t0
    assert world.objects[body2].collision == "vhacd" and second < first / 3
    # not one hull: a point inside the L's convex hull but in its notch is clear of the body
    probe = world.add_object(trimesh.creation.icosphere(2, 0.005), 0.01, Pose((0.30, 0.3, 1.26)), name="p")
    assert world.closest_points(probe, body2, 0.1)[0].distance > 0.02
    inertia = world.dynamics(body)["inertia"]
    assert min(inertia) > 1e-6
    q0 = np.array(world.object_pose(body).quat_xyzw)
    world.set_body_velocity(body, angular=(0.0, 0.0, 3.0))
    world.step(24)
    q1 = np.array(world.object_pose(body).quat_xyzw)
    assert 2 * np.arccos(min(1.0, abs(q0 @ q1))) > 0.2  # it turned (a zero-inertia body does not)


def test_closest_points_sign_and_normal(world):
    box = world.add_object(trimesh.creation.box((0.1, 0.1, 0.1)), 1.0, Pose((0.5, 0.0, 1.2)), name="box")
    ball = world.add_object(trimesh.creation.icosphere(3, 0.01), 0.05, Pose((0.58, 0.0, 1.2)), name="ball")
    (c,) = world.closest_points(ball, box, 0.05)
    assert c.link == "ball"
    assert c.distance == pytest.approx(0.02, abs=1e-3)
    assert np.allclose(c.normal, (1, 0, 0), atol=1e-3)  # box's outward normal
    assert c.position[0] == pytest.approx(0.55, abs=1e-3)  # on the box surface
    world.set_object_pose(ball, Pose((0.555, 0.0, 1.2)))
    (c,) = world.closest_points(ball, box, 0.05)
    assert c.distance == pytest.approx(-0.005, abs=1e-3)
    assert np.allclose(c.normal, (1, 0, 0), atol=1e-3)
    assert world.in_collision(ball, box) and not world.in_collision(ball, world.table)
    assert world.closest_points(ball, world.table, 0.05) == []


def test_link_distances_are_the_per_link_minima_of_closest_points(hand_world):
    w = hand_world
    box = w.add_object(trimesh.creation.box((0.1, 0.1, 0.1)), 1.0, Pose((0.5, 0.0, 1.2)), name="box")
    palm = w.link_pose(w.hand.palm_link)[:3, 3]
    depths = []
    for dx in (0.2, 0.12, 0.08, 0.0):  # the box's centre beside the palm: apart, near, penetrating
        w.set_object_pose(box, Pose(tuple(palm + (dx, 0.0, 0.0))))
        expected: dict[str, float] = {}
        for c in w.closest_points(w.robot, box, 0.2):
            expected[c.link] = min(c.distance, expected.get(c.link, np.inf))
        got = w.link_distances(w.robot, box, 0.2)
        assert got == expected and got
        assert w.link_distances(w.robot, box, 0.0) == {k: d for k, d in expected.items() if d <= 0.0}
        depths.append(min(got.values()))
    assert depths[0] > 0.0 > depths[-1]


def reachable_targets(w: World, n: int, rng) -> list[np.ndarray]:
    lim = w.joint_limits(w.arm_joint_names)
    out = []
    with w.saved():
        while len(out) < n:
            q = rng.uniform(lim[:, 0] * 0.8, lim[:, 1] * 0.8)
            w.set_joints(dict(zip(w.arm_joint_names, q)))
            T = w.link_pose("lbr_iiwa_link_7")
            if T[2, 3] > TABLE_HEIGHT + 0.2 and not w.robot_in_collision():
                out.append(T)
    return out


def test_arm_ik_reaches_reports_failure_and_is_deterministic(world):
    rng = np.random.default_rng(7)
    targets = reachable_targets(world, 10, rng)
    before = world.get_joints()
    successes, times = 0, []
    for k, T in enumerate(targets):
        t0 = time.perf_counter()
        r = world.arm_ik("lbr_iiwa_link_7", T, rng=k, max_tries=8)
        times.append(time.perf_counter() - t0)
        assert world.get_joints() == before  # not left moved
        if r.success:
            successes += 1
            with world.saved():
                world.set_joints(r.joints)
                T_fk = world.link_pose("lbr_iiwa_link_7")
            assert np.linalg.norm(T_fk[:3, 3] - T[:3, 3]) <= constants.IK_POSITION_TOLERANCE
            assert rotation_angle(T_fk[:3, :3], T[:3, :3]) <= constants.IK_ORIENTATION_TOLERANCE
            assert world.within_limits(r.joints)
    assert successes >= 9
    far = make_transform((3.0, 0.0, 1.0))
    bad = world.arm_ik("lbr_iiwa_link_7", far, rng=0)
    assert not bad.success and bad.reason.startswith("not reached") and bad.position_error > 1.0
    a = world.arm_ik("lbr_iiwa_link_7", targets[0], rng=3, seed=JointState.from_map(
        dict(zip(world.arm_joint_names, [0.3] * 7))))
    b = world.arm_ik("lbr_iiwa_link_7", targets[0], rng=3, seed=JointState.from_map(
        dict(zip(world.arm_joint_names, [0.3] * 7))))
    assert a == b
    r = world.arm_ik("lbr_iiwa_link_7", targets[0], rng=1, apply=True, max_tries=8)
    assert r.success and world.get_joints(world.arm_joint_names) == r.joints
    print(f"\narm IK median {np.median(times) * 1e3:.2f} ms")


def test_snapshot_restore_is_exact(hand_world):
    w = hand_world
    w.set_joints({"lbr_iiwa_joint_2": 0.4, "fa_prox": 0.5})
    box = w.add_object(trimesh.creation.box((0.05, 0.05, 0.05)), 0.2, Pose((0.5, -0.2, 0.9)), name="b")
    sid = w.snapshot()
    joints, pose = w.get_joints(), w.object_pose(box)
    w.set_joints({"lbr_iiwa_joint_2": -0.4, "fa_prox": 1.0, "fb_abd": 0.2})
    w.step(50)
    assert w.get_joints() != joints and w.object_pose(box) != pose
    w.restore(sid)
    assert w.get_joints() == joints and w.object_pose(box) == pose
    with w.saved():
        w.set_joints({"lbr_iiwa_joint_3": 1.0})
    assert w.get_joints() == joints


def test_set_joints_applies_couplings_and_hand_indexing(hand_world):
    w = hand_world
    assert set(w.hand_joint_names) == {f"{f}_{j}" for f in ("fa", "fb") for j in ("abd", "prox", "dist")}
    w.set_joints({"fa_prox": 0.7, "fb_prox": -0.3})
    q = w.get_joints().as_map()
    assert q["fa_dist"] == pytest.approx(0.7) and q["fb_dist"] == pytest.approx(-0.3)
    w.set_joints(JointState(("fa_dist",), (1.2,)))  # a coupled joint follows its master
    assert w.get_joints(["fa_dist"]).positions[0] == pytest.approx(0.7)
    assert w.joint_limits(["fa_abd"]).tolist() == [[-0.3, 0.3]]
    tips = w.tip_positions()
    assert set(tips) == {"fa", "fb"} and np.linalg.norm(tips["fa"] - tips["fb"]) > 0.03
    with pytest.raises(Exception, match="unknown joint"):
        w.set_joints({"nope": 0.0})


def test_finger_ik_respects_coupling_and_limits(hand_world):
    w = hand_world
    finger = w.hand.fingers[0]
    rng = np.random.default_rng(1)
    times = []
    for _ in range(10):
        goal = {"fa_abd": rng.uniform(-0.25, 0.25), "fa_prox": rng.uniform(-1.0, 1.0)}
        with w.saved():
            w.set_joints(goal)
            target = w.tip_positions()["fa"]
        before = w.get_joints()
        t0 = time.perf_counter()
        joints, err = w.finger_ik(finger, target)
        times.append(time.perf_counter() - t0)
        assert err < 1e-3
        m = joints.as_map()
        assert m["fa_dist"] == pytest.approx(m["fa_prox"]) and w.within_limits(joints)
        assert w.get_joints() == before
    joints, err = w.finger_ik(finger, w.tip_positions()["fa"] + np.array([0.0, 0.0, 0.5]), apply=True)
    assert err > 0.3 and w.within_limits(joints)  # unreachable: best effort within limits
    print(f"\nfinger IK median {np.median(times) * 1e6:.0f} us")


def test_arm_ik_for_a_hand_link_keeps_the_hand(hand_world):
    w = hand_world
    w.set_joints({"fa_prox": 0.4})
    hand = w.get_joints(w.hand_joint_names)
    T = reachable_targets(w, 1, np.random.default_rng(3))[0] @ make_transform((0, 0, 0.055))  # ~ palm pose
    with w.saved():
        w.set_joints(w.arm_ik("lbr_iiwa_link_7", T @ make_transform((0, 0, -0.055)), rng=0).joints)
        T_palm = w.link_pose("th_palm")
    r = w.arm_ik("th_palm", T_palm, rng=5, collision_free=True, apply=True)
    assert r.success
    assert np.linalg.norm(w.link_pose("th_palm")[:3, 3] - T_palm[:3, 3]) < constants.IK_POSITION_TOLERANCE
    assert w.get_joints(w.hand_joint_names) == hand


def test_collisions_table_and_self(hand_world):
    w = hand_world
    assert not w.robot_in_collision()
    w.set_joints({"lbr_iiwa_joint_2": 2.0, "lbr_iiwa_joint_4": -1.5})  # reaching down through the table
    assert w.link_pose("th_palm")[2, 3] < TABLE_HEIGHT
    assert any(other == "table" for _, other, _ in w.robot_collisions())
    assert w.in_collision(w.robot, w.table)
    assert not w.robot_in_collision(exclude=[w.table])
    w.set_joints({"lbr_iiwa_joint_2": 0.0, "lbr_iiwa_joint_4": 2.09, "lbr_iiwa_joint_6": 2.09})  # folded
    hits = w.robot_collisions()
    assert hits and all(other.startswith(("lbr", "th_", "fa_", "fb_")) for _, other, _ in hits)


def test_stdout_stays_clean(capfd, tmp_path):
    spec, path = tiny_hand(tmp_path)
    with World(make_scene(), spec, robot_urdf=path) as w:
        w.add_object(l_shape(), 0.3, Pose((0.5, 0.0, 1.0)), name="L")
        w.add_object(trimesh.creation.cylinder(0.03, 0.1), 0.3, Pose((0.5, 0.3, 1.0)), name="c")
        w.step(10)
    out, _ = capfd.readouterr()
    assert out == ""


def critical_push(w: World, body: int, force: float, axis: int = 0, ref: str | None = None) -> float:
    """Displacement of ``body`` along world ``axis`` (relative to robot link ``ref``) under a
    constant horizontal force for 0.5 s."""
    def where() -> float:
        x = w.object_pose(body).position[axis]
        return x - (w.link_pose(ref)[axis, 3] if ref else 0.0)

    x0, f = where(), np.zeros(3)
    f[axis] = force
    for _ in range(120):
        w.apply_force(body, f)
        w.step()
    return where() - x0


@pytest.mark.parametrize("mu_table", [0.3, 0.6])
def test_friction_object_table_is_the_scene_value(tmp_path, mu_table):
    m, g = 0.5, 9.81
    with World(make_scene(object_table=mu_table), None) as w:
        box = w.add_object(trimesh.creation.box((0.1, 0.1, 0.05)), m, Pose((0.6, -0.2, TABLE_HEIGHT + 0.026)))
        w.step(120)
        with w.saved():
            held = critical_push(w, box, 0.8 * mu_table * m * g)
        slid = critical_push(w, box, 1.2 * mu_table * m * g)
    assert abs(held) < 2e-3
    assert slid > 0.01


def test_friction_hand_object_is_the_scene_value(tmp_path):
    """A box lying on the upward-facing palm of the tiny hand: it slides at mu_hand_object * m g."""
    m, g = 0.2, 9.81
    spec, path = tiny_hand(tmp_path)
    with World(make_scene(hand_object=0.8, object_table=0.3), spec, robot_urdf=path) as w:
        w.drive_joints(w.get_joints(), 500.0)  # hold the straight-up arm; fingers upright at x = +-25 mm
        palm_top = w.link_pose("th_palm")[2, 3] + 0.01
        box = w.add_object(trimesh.creation.box((0.03, 0.04, 0.02)), m, Pose((0.0, 0.0, palm_top + 0.011)))
        w.step(120)
        assert w.object_pose(box).position[2] == pytest.approx(palm_top + 0.01, abs=3e-3)
        with w.saved():
            held = critical_push(w, box, 0.7 * 0.8 * m * g, axis=1, ref="th_palm")
        slid = critical_push(w, box, 1.3 * 0.8 * m * g, axis=1, ref="th_palm")
    assert abs(held) < 3e-3
    assert slid > 0.005


def test_measure_costs(tmp_path):
    """Timing figures for the report (asserts only generous bounds)."""
    t0 = time.perf_counter()
    spec, path = tiny_hand(tmp_path)
    with World(make_scene(), spec, robot_urdf=path) as w:
        build = time.perf_counter() - t0
        box = w.add_object(trimesh.creation.box((0.1, 0.1, 0.1)), 1.0, Pose((0.6, 0.0, 1.0)))
        t0 = time.perf_counter()
        n = 500
        for _ in range(n):
            w.closest_points(w.robot, box, 0.05)
        rate = n / (time.perf_counter() - t0)
    print(f"\nworld build {build * 1e3:.0f} ms, closest points {rate:.0f} queries/s")
    assert build < 2.0 and rate > 500


@pytest.mark.parametrize("hand_name", ["five-finger", "three-digit"])
def test_real_hands_load_and_solve(hand_name, capfd, tmp_path, monkeypatch):
    hands = pytest.importorskip("pregrasp_cli.hands")
    assets = pytest.importorskip("pregrasp_cli.assets")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    spec = hands.load_hand(hand_name)
    with World(assets.load_scene(constants.DEFAULT_SCENE), spec) as w:
        assert len(w.arm_joint_names) == 7 and set(w.hand_joint_names) >= {j for f in spec.fingers for j in f.joints}
        assert not w.robot_in_collision()
        rng = np.random.default_rng(0)
        for finger in spec.fingers:
            lim = w.joint_limits(finger.joints)
            with w.saved():
                w.set_joints(dict(zip(finger.joints, (lim[:, 0] + lim[:, 1]) / 2 + rng.uniform(-0.1, 0.1, len(lim)))))
                target = w.tip_positions()[finger.name]
            joints, err = w.finger_ik(finger, target)
            assert err < 1e-3 and w.within_limits(joints)
        T = reachable_targets(w, 1, rng)[0]
        with w.saved():
            w.set_joints(w.arm_ik("lbr_iiwa_link_7", T, rng=0).joints)
            T_palm = w.link_pose(spec.palm_link)
        r = w.arm_ik(spec.palm_link, T_palm, rng=1)
        assert r.success and r.position_error < constants.IK_POSITION_TOLERANCE
    assert capfd.readouterr().out == ""


def test_rigid_free_hand_has_the_jointed_hands_links_where_its_joints_put_them(tmp_path, monkeypatch):
    """FreeHand(rigid=True): every link where the jointed hand at the same joints has it, no movable joint."""
    hands = pytest.importorskip("pregrasp_cli.hands")
    assets = pytest.importorskip("pregrasp_cli.assets")
    from pregrasp_cli.sim.free_hand import FreeHand

    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    spec = hands.load_hand("five-finger")
    with World(assets.load_scene(constants.DEFAULT_SCENE), spec) as w:
        rng = np.random.default_rng(3)
        joints = {}
        for finger in spec.fingers:
            lim = w.joint_limits(finger.joints)
            joints.update(zip(finger.joints, rng.uniform(lim[:, 0], lim[:, 1])))
        w.reset_simulation(robot=False)
        T = make_transform([0.3, 0.1, 1.2], [0.2, -0.4, 0.1, 0.89])
        jointed = FreeHand(w, T, joints, max_force=5.0)
        rigid = FreeHand(w, T, joints, max_force=5.0, rigid=True)
        assert set(rigid.links) == set(jointed.links) and not rigid.joints and len(jointed.joints) >= 22
        p = w._p
        assert all(p.getJointInfo(rigid.body, j)[2] == 4 for j in range(p.getNumJoints(rigid.body)))  # JOINT_FIXED
        for name in jointed.links:
            a = w.body_link_pose(jointed.body, jointed.links[name])
            b = w.body_link_pose(rigid.body, rigid.links[name])
            assert np.allclose(a[:3, 3], b[:3, 3], atol=1e-9), name
            assert rotation_angle(a[:3, :3], b[:3, :3]) < 1e-7, name
        assert np.allclose(rigid.palm_pose(), T, atol=1e-9)
