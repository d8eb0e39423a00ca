"""Hand and robot models: registry, specs, URDF kinematics checked in pybullet, user hands, errors."""

from __future__ import annotations

import dataclasses
import importlib.util
import itertools
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pybullet as p
import pybullet_data
import pytest
import yaml

from pregrasp_cli.errors import HandError
from pregrasp_cli.hands import (
    BUNDLED_ARMS,
    BUNDLED_HANDS,
    BUNDLED_ROBOTS,
    DATA_DIR,
    DEFAULT_ARM,
    apply_couplings,
    describe_hand,
    hand_urdf,
    joint_limits,
    list_hands,
    load_hand,
    resolve_arm,
    robot_urdf,
)
from pregrasp_cli.hands.urdf import combine_urdf, parse_urdf, read_urdf
from pregrasp_cli.model import HandSpec, Pose

DEG = math.pi / 180
FIVE_FINGER_JOINTS = (
    ["rh_WRJ2", "rh_WRJ1"]
    + [f"rh_{f}J{i}" for f in ("FF", "MF", "RF") for i in (4, 3, 2, 1)]
    + [f"rh_LFJ{i}" for i in (5, 4, 3, 2, 1)]
    + [f"rh_THJ{i}" for i in (5, 4, 3, 2, 1)]
)
THREE_DIGIT_JOINTS = ["td_TH_alpha", "td_TH_beta", "td_TH_gamma"] + [
    f"td_{d}_{a}" for d in ("F1", "F2") for a in ("delta", "alpha", "beta", "gamma")
]
TIPS = {
    "five-finger": {"rh_fftip", "rh_mftip", "rh_rftip", "rh_lftip", "rh_thtip"},
    "three-digit": {"td_TH_tip", "td_F1_tip", "td_F2_tip"},
}


@pytest.fixture
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


def load_body(cid, path):
    body = p.loadURDF(str(path), useFixedBase=True, physicsClientId=cid)
    joints = {}
    links = {}
    for i in range(p.getNumJoints(body, physicsClientId=cid)):
        info = p.getJointInfo(body, i, physicsClientId=cid)
        joints[info[1].decode()] = i
        links[info[12].decode()] = i
    return body, joints, links


def link_pose(cid, body, index):
    state = p.getLinkState(body, index, computeForwardKinematics=True, physicsClientId=cid)
    R = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    return np.array(state[4]), R


def joint_world(cid, body, joint_index):
    """World position of a joint's axis point (child link frame origin == joint frame in URDF)."""
    return link_pose(cid, body, joint_index)[0]


# ---------------------------------------------------------------------------------------------
# registry and specs
# ---------------------------------------------------------------------------------------------


def test_registered_paths_exist():
    assert list_hands() == ["five-finger", "three-digit"]
    for name in BUNDLED_HANDS:
        spec = load_hand(name)
        assert Path(spec.urdf).is_absolute() and Path(spec.urdf).is_file()
    for path in [*BUNDLED_ARMS.values(), *BUNDLED_ROBOTS.values()]:
        assert path.is_file(), path
        for link in read_urdf(path).links.values():
            for mesh in link.meshes:
                assert not Path(mesh).is_absolute(), f"{path.name} names an absolute mesh path"
                assert (path.parent / mesh).is_file(), f"{path.name}: {mesh} missing"


def test_meshes_shipped_are_small():
    total = sum(f.stat().st_size for f in (DATA_DIR / "kuka_iiwa" / "meshes").iterdir())
    assert 0 < total < 1.5e6


@pytest.mark.parametrize("name,expected", [("five-finger", FIVE_FINGER_JOINTS), ("three-digit", THREE_DIGIT_JOINTS)])
def test_spec_names_exist_in_urdf(name, expected):
    spec = load_hand(name)
    assert isinstance(spec, HandSpec) and spec.name == name
    urdf = hand_urdf(spec)
    assert sorted(urdf.movable_joints) == sorted(expected)
    spec_joints = [j for f in spec.fingers for j in f.joints] + list(spec.wrist_joints)
    assert sorted(spec_joints) == sorted(expected)
    assert {f.tip_link for f in spec.fingers} == TIPS[name]
    assert spec.palm_link in urdf.links and urdf.root == spec.mount_link
    for c in spec.couplings:
        assert c.joint in urdf.joints and c.master in urdf.joints
    assert [f.role for f in spec.fingers].count("thumb") == 1


def test_spec_yaml_round_trips():
    for name, file in BUNDLED_HANDS.items():
        data = yaml.safe_load((DATA_DIR / file).read_text())
        assert HandSpec.from_dict(data).to_dict() == HandSpec.from_dict(HandSpec.from_dict(data).to_dict()).to_dict()
        assert data["name"] == name


def test_couplings_match_the_brief():
    ff = {(c.joint, c.master, c.ratio) for c in load_hand("five-finger").couplings}
    assert ff == {(f"rh_{f}J1", f"rh_{f}J2", 1.0) for f in ("FF", "MF", "RF", "LF")}
    td = {(c.joint, c.master, c.ratio) for c in load_hand("three-digit").couplings}
    assert ("td_F2_delta", "td_F1_delta", -1.0) in td
    assert {("td_TH_gamma", "td_TH_beta", 1.0), ("td_F1_gamma", "td_F1_beta", 1.0)} <= td
    q = apply_couplings(load_hand("three-digit"), {"td_F1_delta": 0.2, "td_F1_beta": 0.5})
    assert q["td_F2_delta"] == pytest.approx(-0.2) and q["td_F1_gamma"] == pytest.approx(0.5)


def test_generated_files_are_up_to_date(monkeypatch):
    """The shipped data is what scripts/make_hands.py writes (rerun it after editing the script)."""
    spec = importlib.util.spec_from_file_location("make_hands", Path(__file__).resolve().parents[1] / "scripts" / "make_hands.py")
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "make_hands", module)
    spec.loader.exec_module(module)
    for stem, build in (("five_finger", module.five_finger), ("three_digit", module.three_digit)):
        urdf_text, spec_dict = build()
        assert (DATA_DIR / f"{stem}.urdf").read_text() == urdf_text
        assert yaml.safe_load((DATA_DIR / f"{stem}.yaml").read_text()) == spec_dict
        assert build()[0] == urdf_text  # deterministic


# ---------------------------------------------------------------------------------------------
# kinematics in pybullet
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["five-finger", "three-digit"])
def test_reader_and_fk_agree_with_pybullet(client, name):
    spec = load_hand(name)
    urdf = hand_urdf(spec)
    body, joints, links = load_body(client, spec.urdf)
    for jname, idx in joints.items():
        info = p.getJointInfo(body, idx, physicsClientId=client)
        j = urdf.joints[jname]
        assert (info[2] == p.JOINT_FIXED) == (not j.movable)
        if j.movable:
            assert info[8] == pytest.approx(j.lower) and info[9] == pytest.approx(j.upper)
            assert info[10] > 0 and info[11] > 0  # effort, velocity
    rng = np.random.default_rng(0)
    limits = joint_limits(spec)
    for _ in range(5):
        q = {n: float(rng.uniform(lo, hi)) for n, (lo, hi) in limits.items()}
        for n, v in q.items():
            p.resetJointState(body, joints[n], v, physicsClientId=client)
        for f in spec.fingers:
            pos, R = link_pose(client, body, links[f.tip_link])
            T = urdf.link_transform(f.tip_link, q)
            assert np.allclose(pos, T[:3, 3], atol=1e-6) and np.allclose(R, T[:3, :3], atol=1e-6)


def test_published_joint_limits():
    ff = joint_limits(load_hand("five-finger"))
    assert ff["rh_FFJ3"] == pytest.approx((-15 * DEG, 90 * DEG), abs=1e-6)
    assert ff["rh_FFJ4"] == pytest.approx((-20 * DEG, 20 * DEG), abs=1e-6)
    assert ff["rh_LFJ5"] == pytest.approx((0.0, 45 * DEG), abs=1e-6)
    assert ff["rh_THJ5"] == pytest.approx((-60 * DEG, 60 * DEG), abs=1e-6)
    assert ff["rh_THJ4"] == pytest.approx((0.0, 70 * DEG), abs=1e-6)
    assert ff["rh_WRJ1"] == pytest.approx((-40 * DEG, 28 * DEG), abs=1e-6)
    assert ff["rh_WRJ2"] == pytest.approx((-30 * DEG, 10 * DEG), abs=1e-6)
    td = joint_limits(load_hand("three-digit"))
    assert td["td_F1_alpha"] == pytest.approx((0.0, 100 * DEG), abs=1e-6)
    assert td["td_TH_beta"] == td["td_TH_gamma"] == pytest.approx((0.0, 90 * DEG), abs=1e-6)
    assert td["td_F2_delta"] == pytest.approx((-30 * DEG, 30 * DEG), abs=1e-6)


@pytest.mark.parametrize("name", ["five-finger", "three-digit"])
def test_joint_limits_hold_in_simulation(client, name):
    spec = load_hand(name)
    body, joints, _ = load_body(client, spec.urdf)
    limits = joint_limits(spec)
    for n, (lo, hi) in limits.items():  # kinematic set and read back at both limits
        for v in (lo, hi):
            p.resetJointState(body, joints[n], v, physicsClientId=client)
            assert p.getJointState(body, joints[n], physicsClientId=client)[0] == pytest.approx(v)
        p.resetJointState(body, joints[n], 0.5 * (lo + hi), physicsClientId=client)
    # motors commanded 0.5 rad past the upper limit must be stopped by the URDF limit
    names = list(limits)
    p.setGravity(0, 0, 0, physicsClientId=client)
    p.setJointMotorControlArray(
        body, [joints[n] for n in names], p.POSITION_CONTROL,
        targetPositions=[limits[n][1] + 0.5 for n in names], forces=[0.5] * len(names), physicsClientId=client,
    )
    for _ in range(240):
        p.stepSimulation(physicsClientId=client)
    for n in names:
        q = p.getJointState(body, joints[n], physicsClientId=client)[0]
        assert limits[n][0] - 0.02 <= q <= limits[n][1] + 0.02, (n, q, limits[n])


def test_three_digit_geometry(client):
    spec = load_hand("three-digit")
    body, joints, links = load_body(client, spec.urdf)
    _, R_palm = link_pose(client, body, links["td_palm"])
    normal = R_palm @ np.array(spec.palm_normal)
    along = R_palm[:, 2]  # fingers point along palm +z
    base = {d: joint_world(client, body, joints[f"td_{d}_alpha"]) for d in ("TH", "F1", "F2")}
    assert np.linalg.norm(base["F1"] - base["F2"]) == pytest.approx(0.045, abs=1e-6)
    assert np.linalg.norm(base["TH"] - 0.5 * (base["F1"] + base["F2"])) == pytest.approx(0.060, abs=1e-6)
    for d, sign in (("TH", -1), ("F1", 1), ("F2", 1)):
        tip = link_pose(client, body, links[f"td_{d}_tip"])[0]
        assert np.allclose(tip - base[d], sign * 0.105 * along, atol=1e-6)  # 45 + 35 + 25 mm, extended
        p.resetJointState(body, joints[f"td_{d}_alpha"], math.pi / 2, physicsClientId=client)
        tip = link_pose(client, body, links[f"td_{d}_tip"])[0]
        assert np.allclose(tip - base[d], 0.105 * normal, atol=1e-6)  # flexes out of the palm
    # alpha = 90 deg on all digits: thumb and fingers oppose each other across the palm
    th = link_pose(client, body, links["td_TH_tip"])[0]
    f1 = link_pose(client, body, links["td_F1_tip"])[0]
    assert np.dot(f1 - th, along) == pytest.approx(0.060, abs=1e-6)
    # shared abduction spreads the extended fingers symmetrically in the palm plane
    q = apply_couplings(spec, {"td_F1_delta": 20 * DEG})
    for n in ("td_F1_delta", "td_F2_delta", "td_F1_alpha", "td_F2_alpha"):
        p.resetJointState(body, joints[n], q.get(n, 0.0), physicsClientId=client)
    f1 = link_pose(client, body, links["td_F1_tip"])[0]
    f2 = link_pose(client, body, links["td_F2_tip"])[0]
    mid = 0.5 * (base["F1"] + base["F2"])
    assert np.linalg.norm(f1 - f2) == pytest.approx(0.045 + 2 * 0.105 * math.sin(20 * DEG), abs=1e-6)
    assert abs(np.dot(f1 - f2, normal)) < 1e-6
    assert np.linalg.norm(f1 - mid) == pytest.approx(np.linalg.norm(f2 - mid), abs=1e-6)


def test_five_finger_lengths(client):
    spec = load_hand("five-finger")
    body, joints, links = load_body(client, spec.urdf)
    _, R_palm = link_pose(client, body, links["rh_palm"])
    normal = R_palm @ np.array(spec.palm_normal)
    for f in ("ff", "mf", "rf", "lf"):
        j3 = joint_world(client, body, joints[f"rh_{f.upper()}J3"])
        tip = link_pose(client, body, links[f"rh_{f}tip"])[0]
        assert np.allclose(tip - j3, 0.096 * R_palm[:, 2], atol=1e-6)  # 45 + 25 + 26 mm, straight
    p.resetJointState(body, joints["rh_FFJ3"], math.pi / 2, physicsClientId=client)
    j3 = joint_world(client, body, joints["rh_FFJ3"])
    tip = link_pose(client, body, links["rh_fftip"])[0]
    assert np.allclose(tip - j3, 0.096 * normal, atol=1e-6)
    thj4 = joint_world(client, body, joints["rh_THJ4"])
    assert np.linalg.norm(link_pose(client, body, links["rh_thtip"])[0] - thj4) == pytest.approx(0.0975, abs=1e-6)
    d = describe_hand(spec)
    assert {f["name"]: f["length"] for f in d["fingers"]}["ff"] == pytest.approx(0.096)
    assert 0.12 < d["tip_span"] < 0.25


def closest_nonadjacent(cid, spec, body, links, distance=0.01):
    urdf = hand_urdf(spec)
    index = dict(links)
    index[urdf.root] = -1
    adjacent = urdf.adjacent_pairs()
    best = (math.inf, None)
    for a, b in itertools.combinations(sorted(urdf.links), 2):
        if frozenset((a, b)) in adjacent:
            continue
        pts = p.getClosestPoints(body, body, distance, linkIndexA=index[a], linkIndexB=index[b], physicsClientId=cid)
        for pt in pts:
            best = min(best, (pt[8], (a, b)))
    return best


@pytest.mark.parametrize("name", ["five-finger", "three-digit"])
def test_open_hand_has_no_self_collision(client, name):
    spec = load_hand(name)
    body, joints, links = load_body(client, spec.urdf)
    gap, pair = closest_nonadjacent(client, spec, body, links)
    assert gap > 0.001, (gap, pair)


def test_self_collision_check_can_fail(client):
    spec = load_hand("five-finger")
    body, joints, links = load_body(client, spec.urdf)
    p.resetJointState(body, joints["rh_FFJ4"], 20 * DEG, physicsClientId=client)  # first finger towards middle
    p.resetJointState(body, joints["rh_MFJ4"], -20 * DEG, physicsClientId=client)
    gap, pair = closest_nonadjacent(client, spec, body, links)
    assert gap < 0 and set(pair) <= {l for l in links if l.startswith(("rh_ff", "rh_mf"))}


# ---------------------------------------------------------------------------------------------
# combined robots
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name,n_hand", [("five-finger", 24), ("three-digit", 11)])
def test_combined_robot(client, name, n_hand):
    spec = load_hand(name)
    path = robot_urdf(spec)
    assert path == BUNDLED_ROBOTS[(DEFAULT_ARM, name)]
    body, joints, links = load_body(client, path)
    movable = [n for n, i in joints.items() if p.getJointInfo(body, i, physicsClientId=client)[2] != p.JOINT_FIXED]
    assert len(movable) == 7 + n_hand
    assert movable[:7] == [f"lbr_iiwa_joint_{i}" for i in range(1, 8)]
    # mount convention: palm faces along flange +z, fingers point along flange +x
    pos7, R7 = link_pose(client, body, links["lbr_iiwa_link_7"])
    pos_palm, R_palm = link_pose(client, body, links[spec.palm_link])
    assert np.allclose(R_palm @ np.array(spec.palm_normal), R7[:, 2], atol=1e-6)
    assert np.allclose(R_palm[:, 2], R7[:, 0], atol=1e-6)
    assert (R7.T @ (pos_palm - pos7))[2] > 0.045  # in front of the flange face
    assert link_pose(client, body, links[spec.mount_link])[0] == pytest.approx(pos7 + 0.045 * R7[:, 2], abs=1e-6)
    # at the home configuration no hand link touches an arm link (the flange-mount pair excepted)
    index = dict(links, lbr_iiwa_link_0=-1)
    for arm_link, hand_link in itertools.product([l for l in index if l.startswith("lbr_")], hand_urdf(spec).links):
        if (arm_link, hand_link) == ("lbr_iiwa_link_7", spec.mount_link):
            continue
        pts = p.getClosestPoints(body, body, 0.005, linkIndexA=index[arm_link], linkIndexB=index[hand_link],
                                 physicsClientId=client)
        assert not pts, (arm_link, hand_link)


def test_kuka_copy_keeps_joints_and_inertias():
    original = read_urdf(Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf")
    for path in [BUNDLED_ARMS[DEFAULT_ARM], *BUNDLED_ROBOTS.values()]:
        copy = read_urdf(path)
        for name, joint in original.joints.items():
            assert copy.joints[name] == joint
        for name, link in original.links.items():
            assert copy.links[name].mass == link.mass
    text = BUNDLED_ROBOTS[(DEFAULT_ARM, "five-finger")].read_text()
    assert "rtkg/lbr_iiwa" in text and "Robert Krug" in text
    assert 'ixx="0.1"' in text  # link_1 inertia carried over verbatim


def test_resolve_arm():
    assert resolve_arm(DEFAULT_ARM) == BUNDLED_ARMS[DEFAULT_ARM]
    assert resolve_arm("pybullet_data:kuka_iiwa/model_free_base.urdf").is_file()
    with pytest.raises(HandError) as exc:
        resolve_arm("pybullet_data:nope/none.urdf")
    assert exc.value.field == "arm"


# ---------------------------------------------------------------------------------------------
# user hands and errors
# ---------------------------------------------------------------------------------------------


def user_hand(tmp_path, **changes) -> Path:
    shutil.copy(DATA_DIR / "three_digit.urdf", tmp_path / "my_hand.urdf")
    data = yaml.safe_load((DATA_DIR / "three_digit.yaml").read_text())
    data.update(name="my-hand", urdf="my_hand.urdf")
    data.update(changes)
    path = tmp_path / "my_hand.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_user_hand_loads_and_gets_a_robot(client, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    spec = load_hand(str(user_hand(tmp_path)))
    assert spec.urdf == str(tmp_path / "my_hand.urdf")
    out = robot_urdf(spec)
    assert out.parent == tmp_path / "xdg" / "pregrasp" / "robots"
    assert out.name.startswith("kuka_iiwa__my-hand__")
    mtime = out.stat().st_mtime_ns
    assert robot_urdf(spec) == out and out.stat().st_mtime_ns == mtime  # same content: same file, untouched
    body, joints, _ = load_body(client, out)
    assert len([n for n in joints if p.getJointInfo(body, joints[n], physicsClientId=client)[2] != p.JOINT_FIXED]) == 18
    moved = dataclasses.replace(spec, mount_pose=Pose((0.0, 0.0, 0.05), spec.mount_pose.quat_xyzw, "flange"))
    assert robot_urdf(moved, out_dir=tmp_path / "r") != out


def test_modified_bundled_hand_is_not_the_shipped_robot(tmp_path):
    spec = dataclasses.replace(load_hand("five-finger"), mount_pose=Pose((0.0, 0.0, 0.1), (0.0, 0.0, 0.0, 1.0), "flange"))
    out = robot_urdf(spec, out_dir=tmp_path)
    assert out.parent == tmp_path and out not in BUNDLED_ROBOTS.values()
    assert "../" not in out.read_text()  # meshes outside out_dir are named by absolute paths


@pytest.mark.parametrize(
    "changes,field",
    [
        ({"fingers": [{"name": "th", "role": "thumb", "joints": ["td_TH_alpha", "td_TH_nope"], "tip_link": "td_TH_tip"}]},
         "fingers[0].joints[1]"),
        ({"urdf": "missing.urdf"}, "urdf"),
        ({"palm_link": "td_hand"}, "palm_link"),
        ({"mount_link": "td_palm"}, "mount_link"),
        ({"couplings": [{"joint": "td_F1_gamma", "master": "td_F9_beta"}]}, "couplings[0].master"),
        ({"wrist_joints": ["td_wrist"]}, "wrist_joints[0]"),
        ({"tip_radius": "big"}, "tip_radius"),
        ({"colour": "red"}, "colour"),
        ({"fingers": [{"name": "th", "role": "thumb", "joints": ["td_F1_alpha"], "tip_link": "td_TH_tip"}]},
         "fingers[0].joints[0]"),
        ({"fingers": [{"name": "f", "role": "finger", "joints": ["td_F1_beta", "td_F1_alpha"], "tip_link": "td_F1_tip"}]},
         "fingers[0].joints"),
    ],
)
def test_broken_user_hand_names_the_field(tmp_path, changes, field):
    path = user_hand(tmp_path, **changes)
    with pytest.raises(HandError) as exc:
        load_hand(str(path))
    assert exc.value.field == field
    assert exc.value.file == str(path)
    assert str(exc.value).startswith(f"{path}: {field}: ")


def test_missing_nonmapping_and_invalid_files(tmp_path):
    with pytest.raises(HandError) as exc:
        load_hand(str(tmp_path / "nothere.yaml"))
    assert "nothere.yaml" in str(exc.value) and "five-finger" in str(exc.value)
    for text in ("- a\n- b\n", "just a string\n", "a: [1, 2\n"):
        path = tmp_path / "bad.yaml"
        path.write_text(text)
        with pytest.raises(HandError) as exc:
            load_hand(str(path))
        assert exc.value.file == str(path)


def test_broken_urdf_is_reported(tmp_path):
    path = user_hand(tmp_path)
    (tmp_path / "my_hand.urdf").write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>")
    with pytest.raises(HandError) as exc:
        load_hand(str(path))
    assert exc.value.field == "urdf" and "XML" in str(exc.value)
    with pytest.raises(HandError, match="parent link"):
        parse_urdf("<robot name='x'><link name='a'/><joint name='j' type='fixed'><parent link='b'/>"
                   "<child link='a'/></joint></robot>")
    with pytest.raises(HandError, match="limit"):
        parse_urdf("<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
                   "<parent link='a'/><child link='b'/><axis xyz='0 0 1'/></joint></robot>")


def test_combine_refuses_name_clashes(tmp_path):
    hand = DATA_DIR / "three_digit.urdf"
    with pytest.raises(HandError, match="names used by both"):
        combine_urdf(hand, hand, flange_link="td_F1_tip", mount_link="td_mount", mount_pose=Pose((0.0, 0.0, 0.0)))
    with pytest.raises(HandError) as exc:
        combine_urdf(BUNDLED_ARMS[DEFAULT_ARM], hand, flange_link="nope", mount_link="td_mount",
                     mount_pose=Pose((0.0, 0.0, 0.0)))
    assert exc.value.field == "flange_link"


def test_describe_hand_is_json_ready():
    for name, dof, free in (("five-finger", 24, 20), ("three-digit", 11, 7)):
        d = describe_hand(load_hand(name))
        json.dumps(d, allow_nan=False)
        assert d["dof"] == dof and d["independent_dof"] == free
        assert all(j["lower"] < j["upper"] for j in d["joints"])
        assert len(d["couplings"]) == dof - free
        assert {j["name"] for j in d["joints"] if j["coupled_to"]} == {c["joint"] for c in d["couplings"]}
    td = describe_hand(load_hand("three-digit"))
    assert [f["length"] for f in td["fingers"]] == pytest.approx([0.105, 0.105, 0.105])


@pytest.mark.parametrize("seed", range(5))
def test_pose_rpy_round_trip(seed):
    from pregrasp_cli.hands.urdf import pose_to_rpy, rpy_to_pose

    rng = np.random.default_rng(seed)
    q = rng.normal(size=4)
    pose = Pose(tuple(rng.uniform(-1, 1, 3)), tuple(q / np.linalg.norm(q)), "flange")
    xyz, rpy = pose_to_rpy(pose)
    back = rpy_to_pose(xyz, rpy, "flange")
    assert np.allclose(back.position, pose.position) and np.allclose(back.quat_xyzw, pose.quat_xyzw, atol=1e-9)
