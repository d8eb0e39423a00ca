"""A small pure-python URDF reader, forward kinematics and arm + hand merging (xml.etree only).

Enough of URDF for validating hand specs, for tests and for mounting a hand on an arm:
links, joints (type, parent, child, origin, axis, limits), mesh file names. Transforms are
(4, 4) numpy arrays named by their frames: ``T_parent_child`` is the pose of the child frame in
the parent frame. URDF ``rpy`` is roll-pitch-yaw about the fixed x, y, z axes (scipy ``"xyz"``).
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from pregrasp_cli.errors import HandError
from pregrasp_cli.geometry import make_transform, matrix_to_quat, quat_to_matrix
from pregrasp_cli.model import Pose

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>``: ``origin_xyz`` (3,), ``origin_rpy`` (3,), ``axis`` (3,) in the joint frame."""

    name: str
    type: str
    parent: str
    child: str
    origin_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    origin_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float | None = None
    upper: float | None = None
    effort: float | None = None
    velocity: float | None = None
    mimic: str | None = None

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE_TYPES

    def origin_matrix(self) -> np.ndarray:
        """(4, 4) pose of the joint frame in the parent link frame."""
        return rpy_transform(self.origin_xyz, self.origin_rpy)

    def motion_matrix(self, q: float) -> np.ndarray:
        """(4, 4) transform of the child link in the joint frame at position ``q``."""
        T = np.eye(4)
        if self.type in ("revolute", "continuous"):
            T[:3, :3] = Rotation.from_rotvec(np.asarray(self.axis) * q).as_matrix()
        elif self.type == "prismatic":
            T[:3, 3] = np.asarray(self.axis) * q
        return T


@dataclass(frozen=True)
class UrdfLink:
    """One ``<link>``: its mass (0 when absent), number of collision shapes and mesh file names."""

    name: str
    mass: float = 0.0
    n_collisions: int = 0
    meshes: tuple[str, ...] = ()


@dataclass(frozen=True)
class Urdf:
    """A parsed URDF: links and joints by name, in file order."""

    name: str
    links: dict[str, UrdfLink]
    joints: dict[str, UrdfJoint]
    file: str | None = None
    _child_joint: dict[str, str] = field(default_factory=dict, repr=False)

    @property
    def root(self) -> str:
        """The one link that is no joint's child."""
        roots = [name for name in self.links if name not in self._child_joint]
        return roots[0]

    @property
    def movable_joints(self) -> list[str]:
        return [j.name for j in self.joints.values() if j.movable]

    def parent_joint(self, link: str) -> UrdfJoint | None:
        name = self._child_joint.get(link)
        return None if name is None else self.joints[name]

    def chain(self, link: str) -> list[UrdfJoint]:
        """Joints from the root down to ``link``, root first."""
        out = []
        joint = self.parent_joint(link)
        while joint is not None:
            out.append(joint)
            joint = self.parent_joint(joint.parent)
        return out[::-1]

    def link_transform(self, link: str, q: dict[str, float] | None = None) -> np.ndarray:
        """(4, 4) pose of ``link`` in the root link frame; joints missing from ``q`` are at 0."""
        q = q or {}
        T = np.eye(4)
        for joint in self.chain(link):
            T = T @ joint.origin_matrix() @ joint.motion_matrix(q.get(joint.name, 0.0))
        return T

    def adjacent_pairs(self) -> set[frozenset[str]]:
        """Link pairs joined by one joint (pybullet never collides these with each other)."""
        return {frozenset((j.parent, j.child)) for j in self.joints.values()}


def rpy_transform(xyz, rpy) -> np.ndarray:
    """(3,) xyz and (3,) URDF rpy -> (4, 4) transform."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", np.asarray(rpy, dtype=float)).as_matrix()
    T[:3, 3] = np.asarray(xyz, dtype=float)
    return T


def pose_to_rpy(pose: Pose) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Pose -> ((3,) xyz, (3,) URDF rpy)."""
    rpy = Rotation.from_matrix(quat_to_matrix(pose.quat_xyzw)).as_euler("xyz")
    return tuple(float(c) for c in pose.position), tuple(float(c) for c in rpy)


def rpy_to_pose(xyz, rpy, frame_id: str = "world") -> Pose:
    """(3,) xyz and (3,) URDF rpy -> Pose."""
    T = rpy_transform(xyz, rpy)
    return Pose(tuple(T[:3, 3]), tuple(matrix_to_quat(T[:3, :3])), frame_id)


# ---------------------------------------------------------------------------------------------
# parsing
# ---------------------------------------------------------------------------------------------


def _floats(text: str | None, n: int, default, where: str, file) -> tuple[float, ...]:
    if text is None:
        return tuple(default)
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        values = ()
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise HandError(f"expected {n} numbers, got {text!r:.60}", file=file, field=where)
    return values


def _opt_float(elem: ET.Element | None, key: str, where: str, file) -> float | None:
    if elem is None or elem.get(key) is None:
        return None
    return _floats(elem.get(key), 1, (0.0,), f"{where}.{key}", file)[0]


def parse_urdf(text: str, file: str | Path | None = None) -> Urdf:
    """Parse URDF text; malformed XML or a broken tree -> HandError naming ``file``."""
    file = None if file is None else str(file)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise HandError(f"not valid XML ({exc})", file=file) from None
    if root.tag != "robot":
        raise HandError(f"root element is <{root.tag}>, expected <robot>", file=file)
    links: dict[str, UrdfLink] = {}
    for elem in root.findall("link"):
        name = elem.get("name")
        if not name:
            raise HandError("a <link> has no name", file=file, field="link")
        if name in links:
            raise HandError("link defined twice", file=file, field=f"link[{name}]")
        mass_elem = elem.find("inertial/mass")
        mass = _opt_float(mass_elem, "value", f"link[{name}].inertial.mass", file) or 0.0
        meshes = tuple(m.get("filename", "") for m in elem.iter("mesh"))
        links[name] = UrdfLink(name, mass, len(elem.findall("collision")), meshes)
    joints: dict[str, UrdfJoint] = {}
    child_joint: dict[str, str] = {}
    for elem in root.findall("joint"):
        name = elem.get("name")
        where = f"joint[{name}]"
        if not name:
            raise HandError("a <joint> has no name", file=file, field="joint")
        if name in joints:
            raise HandError("joint defined twice", file=file, field=where)
        jtype = elem.get("type", "")
        if jtype not in (*MOVABLE_TYPES, "fixed", "floating", "planar"):
            raise HandError(f"unknown joint type {jtype!r}", file=file, field=f"{where}.type")
        parent = elem.find("parent")
        child = elem.find("child")
        if parent is None or child is None:
            raise HandError("needs <parent> and <child>", file=file, field=where)
        parent_name, child_name = parent.get("link", ""), child.get("link", "")
        for role, link in (("parent", parent_name), ("child", child_name)):
            if link not in links:
                raise HandError(f"{role} link {link!r} is not defined", file=file, field=f"{where}.{role}")
        if child_name in child_joint:
            raise HandError(f"link {child_name!r} has two parent joints", file=file, field=where)
        origin = elem.find("origin")
        xyz = _floats(None if origin is None else origin.get("xyz"), 3, (0, 0, 0), f"{where}.origin.xyz", file)
        rpy = _floats(None if origin is None else origin.get("rpy"), 3, (0, 0, 0), f"{where}.origin.rpy", file)
        axis_elem = elem.find("axis")
        axis = _floats(None if axis_elem is None else axis_elem.get("xyz"), 3, (1, 0, 0), f"{where}.axis", file)
        norm = math.sqrt(sum(a * a for a in axis))
        if jtype in MOVABLE_TYPES and norm < 1e-12:
            raise HandError("axis must be non-zero", file=file, field=f"{where}.axis")
        axis = tuple(a / norm for a in axis) if norm > 0 else axis
        limit = elem.find("limit")
        mimic = elem.find("mimic")
        joint = UrdfJoint(
            name, jtype, parent_name, child_name, xyz, rpy, axis,
            _opt_float(limit, "lower", f"{where}.limit", file),
            _opt_float(limit, "upper", f"{where}.limit", file),
            _opt_float(limit, "effort", f"{where}.limit", file),
            _opt_float(limit, "velocity", f"{where}.limit", file),
            None if mimic is None else mimic.get("joint"),
        )
        if jtype in ("revolute", "prismatic") and (joint.lower is None or joint.upper is None):
            raise HandError("needs <limit lower= upper=>", file=file, field=f"{where}.limit")
        if joint.lower is not None and joint.upper is not None and joint.lower > joint.upper:
            raise HandError("lower limit above upper limit", file=file, field=f"{where}.limit")
        joints[name] = joint
        child_joint[child_name] = name
    if not links:
        raise HandError("has no links", file=file)
    urdf = Urdf(root.get("name", ""), links, joints, file, child_joint)
    roots = [n for n in links if n not in child_joint]
    if len(roots) != 1:
        raise HandError(f"must have exactly one root link, found {roots}", file=file)
    for name in links:  # every link must reach the root without a cycle
        seen = set()
        link = name
        while link in child_joint:
            if link in seen:
                raise HandError(f"joint loop through link {name!r}", file=file)
            seen.add(link)
            link = joints[child_joint[link]].parent
    return urdf


def read_urdf(path: str | Path) -> Urdf:
    """Read and parse a URDF file; a missing or unreadable file -> HandError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise HandError("URDF file not found", file=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise HandError(f"cannot read URDF ({exc})", file=path) from None
    return parse_urdf(text, file=path)


# ---------------------------------------------------------------------------------------------
# mounting a hand on an arm
# ---------------------------------------------------------------------------------------------


def _fmt(x: float) -> str:
    s = f"{x:.15g}"  # enough digits that unit axes stay unit for Bullet (warns at ~1e-10)
    return "0" if s in ("-0", "0") else s


def fmt_vec(values) -> str:
    """Numbers as URDF attribute text, deterministic ('-0' folded to '0')."""
    return " ".join(_fmt(float(v)) for v in values)


def _rebase_meshes(tree: ET.Element, src_dir: Path, out_dir: Path | None) -> None:
    """Make mesh file names valid from ``out_dir``: relative when below it, else absolute."""
    for mesh in tree.iter("mesh"):
        name = mesh.get("filename", "")
        if name.startswith("package://") or not name:
            continue
        if name.startswith("file://"):
            name = name[len("file://"):]
        path = Path(name) if os.path.isabs(name) else (src_dir / name)
        path = Path(os.path.normpath(path))
        if out_dir is not None:
            try:
                mesh.set("filename", path.relative_to(out_dir).as_posix())
                continue
            except ValueError:
                pass
        mesh.set("filename", path.as_posix())


def combine_urdf(
    arm_path: str | Path,
    hand_path: str | Path,
    *,
    flange_link: str,
    mount_link: str,
    mount_pose: Pose,
    out_dir: str | Path | None = None,
    robot_name: str | None = None,
    header: str = "",
) -> str:
    """URDF text of the arm with the hand fixed to ``flange_link`` at ``mount_pose``.

    Mesh file names are rebased so that the text is valid when written into ``out_dir``
    (relative below ``out_dir``, absolute otherwise). Link or joint names present in both
    files, an unknown flange link or a mount link that is not the hand's root -> HandError.
    ``header`` goes into a leading XML comment (licence and origin notes).
    """
    arm_path, hand_path = Path(arm_path), Path(hand_path)
    out = None if out_dir is None else Path(os.path.normpath(Path(out_dir).resolve()))
    arm = read_urdf(arm_path)
    hand = read_urdf(hand_path)
    if flange_link not in arm.links:
        raise HandError(f"flange link {flange_link!r} is not in the arm", file=arm_path, field="flange_link")
    if hand.root != mount_link:
        raise HandError(f"mount link must be the hand's root link ({hand.root!r})", file=hand_path, field="mount_link")
    clash = sorted((set(arm.links) & set(hand.links)) | (set(arm.joints) & set(hand.joints)))
    if clash:
        raise HandError(f"names used by both arm and hand: {', '.join(clash)}", file=hand_path)
    arm_tree = ET.fromstring(arm_path.read_text(encoding="utf-8"))
    hand_tree = ET.fromstring(hand_path.read_text(encoding="utf-8"))
    _rebase_meshes(arm_tree, arm_path.resolve().parent, out)
    _rebase_meshes(hand_tree, hand_path.resolve().parent, out)

    robot = ET.Element("robot", {"name": robot_name or f"{arm.name}__{hand.name}"})
    if header:
        robot.append(ET.Comment(f" {header.strip()} "))
    materials = {}
    for tree in (arm_tree, hand_tree):
        for elem in tree.findall("material"):
            materials.setdefault(elem.get("name"), elem)
    for elem in materials.values():
        robot.append(elem)
    for tree in (arm_tree, hand_tree):
        for elem in tree:
            if elem.tag in ("link", "joint"):
                robot.append(elem)
    xyz, rpy = pose_to_rpy(mount_pose)
    joint = ET.SubElement(robot, "joint", {"name": f"{flange_link}__{mount_link}", "type": "fixed"})
    ET.SubElement(joint, "parent", {"link": flange_link})
    ET.SubElement(joint, "child", {"link": mount_link})
    ET.SubElement(joint, "origin", {"xyz": fmt_vec(xyz), "rpy": fmt_vec(rpy)})
    ET.indent(robot, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def mount_transform(pose: Pose) -> np.ndarray:
    """(4, 4) ``T_flange_mount`` of a mount pose."""
    return make_transform(pose.position, pose.quat_xyzw)


# ---------------------------------------------------------------------------------------------
# a hand frozen at one configuration
# ---------------------------------------------------------------------------------------------


def fixed_joints_urdf(path: str | Path, joints) -> str:
    """The URDF text of ``path`` with every movable joint made ``fixed`` at ``joints`` (name -> rad or m).

    A joint missing from ``joints`` is frozen at 0. Each frozen joint's origin takes in its motion
    (``origin * rotation(axis, q)``, or ``origin * translation(q axis)`` for a prismatic joint), so
    every link lies where the jointed URDF at ``joints`` puts it; mesh file names become absolute,
    so the text can be written anywhere. pybullet then simulates the hand as one rigid multibody
    with no degrees of freedom in its fingers.
    """
    path = Path(path)
    tree = ET.parse(path)
    root = tree.getroot()
    for joint in root.iter("joint"):
        jtype = joint.get("type")
        if jtype not in MOVABLE_TYPES:
            continue
        q = float(joints.get(joint.get("name"), 0.0))
        axis_elem = joint.find("axis")
        axis = np.array(_floats(None if axis_elem is None else axis_elem.get("xyz"), 3, (1, 0, 0),
                                f"joint {joint.get('name')}.axis", path))
        axis = axis / max(float(np.linalg.norm(axis)), 1e-12)
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        xyz = _floats(origin.get("xyz"), 3, (0, 0, 0), "origin.xyz", path)
        rpy = _floats(origin.get("rpy"), 3, (0, 0, 0), "origin.rpy", path)
        T = rpy_transform(xyz, rpy)
        motion = np.eye(4)
        if jtype == "prismatic":
            motion[:3, 3] = q * axis
        else:
            motion[:3, :3] = Rotation.from_rotvec(q * axis).as_matrix()
        T = T @ motion
        origin.set("xyz", fmt_vec(T[:3, 3]))
        origin.set("rpy", fmt_vec(Rotation.from_matrix(T[:3, :3]).as_euler("xyz")))
        joint.set("type", "fixed")
        for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
            for elem in joint.findall(tag):
                joint.remove(elem)
    _rebase_meshes(root, path.parent, None)
    return ET.tostring(root, encoding="unicode")
