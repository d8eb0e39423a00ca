#!/usr/bin/env python
"""Generate the bundled hand and robot models into ``pregrasp_cli/hands/data/``.

Rerunnable and deterministic: the same checkout writes byte-identical files, every file is
written atomically (temporary file + rename) and left alone when its content is unchanged,
so that concurrent loaders never see a half-written URDF (docs/pybullet-notes.md).

Writes
  five_finger.urdf / .yaml     Shadow Dexterous Hand kinematics (24 joints), simplified shapes
  three_digit.urdf / .yaml     the Wren-Fisher three-digit hand (method.md B1, Part C 15-16)
  kuka_iiwa/model.urdf         pybullet_data's kuka_iiwa/model.urdf with its STL meshes
  kuka_iiwa/meshes/*.stl       copied from pybullet_data (rtkg/lbr_iiwa, BSD licence)
  kuka_iiwa__five-finger.urdf  the arm with each hand fixed to lbr_iiwa_link_7 at mount_pose
  kuka_iiwa__three-digit.urdf

Frames (both hands): in the palm link frame the fingers point along +z when straight, the palm
faces -y (fingers flex towards -y), so ``approach_axis = palm_normal = (0, -1, 0)``. The hand
root sits on the flange face of lbr_iiwa_link_7 (z = 0.045 m in that link's frame, the top of
its mesh) turned so that the palm faces along the flange +z axis and the fingers point along
flange +x: T_flange_root = (xyz 0 0 0.045, quat_xyzw -0.5 0.5 -0.5 0.5).

Usage: python scripts/make_hands.py
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pregrasp_cli.hands import KUKA_NOTICE  # noqa: E402
from pregrasp_cli.hands.urdf import combine_urdf, fmt_vec  # noqa: E402
from pregrasp_cli.model import HandSpec, Pose  # noqa: E402
from pregrasp_cli.planio import write_text_atomic  # noqa: E402

DATA = REPO / "pregrasp_cli" / "hands" / "data"
DEG = math.pi / 180.0

#: hand root in the lbr_iiwa_link_7 frame: root z -> flange x, root -y (palm normal) -> flange z
MOUNT_POSE = Pose((0.0, 0.0, 0.045), (-0.5, 0.5, -0.5, 0.5), "flange")

GREY = ("grey", "0.35 0.35 0.38 1")
LIGHT = ("light_grey", "0.75 0.75 0.78 1")
TIP = ("tip_blue", "0.25 0.45 0.85 1")

# ---------------------------------------------------------------------------------------------
# a tiny URDF builder: shapes with their inertia, links, joints
# ---------------------------------------------------------------------------------------------


@dataclass
class Shape:
    """A collision + visual primitive in its link frame; ``kind`` box | capsule | sphere.

    ``size``: box (x, y, z); capsule (radius, cylinder length) along local z; sphere (radius,).
    """

    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    material: tuple[str, str] = GREY

    def geometry(self) -> str:
        if self.kind == "box":
            return f'<box size="{fmt_vec(self.size)}"/>'
        if self.kind == "capsule":
            return f'<capsule radius="{fmt_vec(self.size[:1])}" length="{fmt_vec(self.size[1:2])}"/>'
        return f'<sphere radius="{fmt_vec(self.size[:1])}"/>'

    def inertia(self, m: float) -> tuple[float, float, float]:
        """Principal moments (kg m^2) of a solid of mass ``m`` (capsule as a cylinder of its full length)."""
        if self.kind == "box":
            x, y, z = self.size
            return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)
        if self.kind == "capsule":
            r, length = self.size
            h = length + 2 * r
            side = m * (3 * r * r + h * h) / 12
            return (side, side, m * r * r / 2)
        r = self.size[0]
        return (0.4 * m * r * r,) * 3


def capsule_between(z0: float, z1: float, r: float, material=GREY) -> Shape:
    """A capsule along local z whose rounded ends reach ``z0`` and ``z1``."""
    return Shape("capsule", (r, z1 - z0 - 2 * r), (0.0, 0.0, (z0 + z1) / 2), material=material)


def box_span(x: tuple[float, float], y: tuple[float, float], z: tuple[float, float], material=GREY) -> Shape:
    """An axis-aligned box covering the given ranges."""
    return Shape(
        "box",
        (x[1] - x[0], y[1] - y[0], z[1] - z[0]),
        ((x[0] + x[1]) / 2, (y[0] + y[1]) / 2, (z[0] + z[1]) / 2),
        material=material,
    )


@dataclass
class Link:
    name: str
    mass: float
    shapes: list[Shape] = field(default_factory=list)
    inertia_shape: Shape | None = None  # defaults to the first shape; a small sphere when empty

    def xml(self) -> str:
        body = self.inertia_shape or (self.shapes[0] if self.shapes else Shape("sphere", (0.005,)))
        ixx, iyy, izz = (max(v, 1e-8) for v in body.inertia(self.mass))
        lines = [
            f'  <link name="{self.name}">',
            "    <inertial>",
            f'      <origin xyz="{fmt_vec(body.xyz)}" rpy="{fmt_vec(body.rpy)}"/>',
            f'      <mass value="{fmt_vec((self.mass,))}"/>',
            f'      <inertia ixx="{fmt_vec((ixx,))}" ixy="0" ixz="0" iyy="{fmt_vec((iyy,))}" iyz="0" izz="{fmt_vec((izz,))}"/>',
            "    </inertial>",
        ]
        for s in self.shapes:
            origin = f'<origin xyz="{fmt_vec(s.xyz)}" rpy="{fmt_vec(s.rpy)}"/>'
            lines += [
                "    <visual>",
                f"      {origin}",
                f"      <geometry>{s.geometry()}</geometry>",
                f'      <material name="{s.material[0]}"/>',
                "    </visual>",
                "    <collision>",
                f"      {origin}",
                f"      <geometry>{s.geometry()}</geometry>",
                "    </collision>",
            ]
        lines.append("  </link>")
        return "\n".join(lines)


@dataclass
class Joint:
    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] | None = None  # None: fixed joint
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 2.0
    velocity: float = 2.0
    damping: float = 0.0  # pybullet applies URDF joint damping explicitly: on these light links
    # Shadow's 0.1 N m s/rad made the fingers oscillate through their limits, so none is written
    comment: str = ""

    def xml(self) -> str:
        kind = "fixed" if self.axis is None else "revolute"
        lines = [f"  <!-- {self.comment} -->"] if self.comment else []
        lines += [
            f'  <joint name="{self.name}" type="{kind}">',
            f'    <parent link="{self.parent}"/>',
            f'    <child link="{self.child}"/>',
            f'    <origin xyz="{fmt_vec(self.xyz)}" rpy="{fmt_vec(self.rpy)}"/>',
        ]
        if self.axis is not None:
            lines += [
                f'    <axis xyz="{fmt_vec(self.axis)}"/>',
                f'    <limit lower="{fmt_vec((self.lower,))}" upper="{fmt_vec((self.upper,))}" '
                f'effort="{fmt_vec((self.effort,))}" velocity="{fmt_vec((self.velocity,))}"/>',
            ]
            if self.damping:
                lines.append(f'    <dynamics damping="{fmt_vec((self.damping,))}"/>')
        lines.append("  </joint>")
        return "\n".join(lines)


def render(name: str, header: str, links: list[Link], joints: list[Joint]) -> str:
    materials = sorted({s.material for link in links for s in link.shapes})
    out = ['<?xml version="1.0"?>', f"<!--\n{header.rstrip()}\n-->", f'<robot name="{name}">']
    out += [f'  <material name="{m}"><color rgba="{rgba}"/></material>' for m, rgba in materials]
    out += [link.xml() for link in links]
    out += [joint.xml() for joint in joints]
    out.append("</robot>")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------------------------
# five-finger hand: Shadow Dexterous Hand (E series) kinematics
# ---------------------------------------------------------------------------------------------

SHADOW_HEADER = """\
Generated by scripts/make_hands.py: do not edit, rerun the script.
five-finger: the kinematics of the Shadow Dexterous Hand E (right hand, prefix rh_).
Source of every joint origin, axis and limit and of the link masses: shadow-robot/sr_common,
sr_description/hand/xacro/ (BSD licence, Shadow Robot Company Ltd):
  hand_e.urdf.xacro (knuckle positions FF 0.033 0 0.095, MF 0.011 0 0.099, RF -0.011 0 0.095,
  J4 axes), wrist/wrist.urdf.xacro (WRJ2 -30..10 deg), palm/palm_e.urdf.xacro (wrist->palm
  0 0 0.034, WRJ1 -40..28 deg), finger/knuckle (J4 +-20 deg), finger/proximal (J3 -15..90 deg,
  45 mm), finger/middle (J2 0..90 deg, 25 mm), finger/distal (J1 0..90 deg, tip at 26 mm),
  finger/lfmetacarpal (LFJ5 at -0.033 0 0.02071, axis 0.5736 0 0.8192, 0..45 deg; LF knuckle
  0 0 0.06579), thumb/thbase (THJ5 at 0.034 -0.00858 0.029 rpy 0 pi/4 0, +-60 deg),
  thumb/thproximal (THJ4 0..70 deg, 38 mm), thumb/thhub (THJ3 +-12 deg), thumb/thmiddle
  (THJ2 +-40 deg, 32 mm), thumb/thdistal (THJ1 -15..90 deg, rpy 0 0 -pi/2, tip at 27.5 mm);
  cross-checked against MuJoCo Menagerie shadow_hand/right_hand.xml.
Simplified here: collision and visual shapes are boxes, capsules and spheres (not Shadow's
meshes); fingertip links carry a contact sphere centred on Shadow's tip point (so the sphere
reaches a few mm past the real fingertip); the 213 mm forearm with its motors is replaced by a
flat mounting plate (rh_forearm) on the arm flange, with WRJ2 placed so that the palm lies over
the flange axis; J1 = J2 is a coupling stated in the hand spec (the real hand couples them with
a tendon), not a URDF mimic; inertias are those of the shapes with Shadow's masses."""

FINGER_KNUCKLES = {  # hand_e.urdf.xacro: knuckle origin in the palm frame, J4 axis
    "FF": ((0.033, 0.0, 0.095), (0.0, -1.0, 0.0)),
    "MF": ((0.011, 0.0, 0.099), (0.0, -1.0, 0.0)),
    "RF": ((-0.011, 0.0, 0.095), (0.0, 1.0, 0.0)),
}
SH_R = 0.009  # finger capsule and fingertip sphere radius
SH_PROX, SH_MID, SH_DIST = 0.045, 0.025, 0.026  # proximal, middle, distal (J1 to tip) lengths
PLATE = 0.010  # mounting plate thickness
PALM_HALF = 0.012  # half thickness of the palm boxes (palm_e collision boxes span y -0.012..0.012)
PALM_DEPTH = 0.026  # palm mid-plane below the flange face: plate + 4 mm gap + half palm
PALM_CENTRE_Z = 0.045  # palm-frame z of the point put on the flange axis


def shadow_finger(prefix: str, parent: str, xyz, axis_j4, links: list[Link], joints: list[Joint]) -> None:
    f = prefix.lower()
    tip = f"rh_{f}tip"
    links += [
        Link(f"rh_{f}knuckle", 0.008),
        Link(f"rh_{f}proximal", 0.030, [capsule_between(0.0, SH_PROX, SH_R)]),
        Link(f"rh_{f}middle", 0.017, [capsule_between(0.0, SH_MID, SH_R)]),
        Link(f"rh_{f}distal", 0.012, [capsule_between(0.0, SH_DIST, SH_R)]),
        Link(tip, 0.001, [Shape("sphere", (SH_R,), material=TIP)]),
    ]
    joints += [
        Joint(f"rh_{prefix}J4", parent, f"rh_{f}knuckle", xyz, axis=axis_j4, lower=-20 * DEG, upper=20 * DEG,
              comment=f"{prefix}: J4 abduction, J3 J2 J1 flexion (sr_description finger/*.urdf.xacro)"),
        Joint(f"rh_{prefix}J3", f"rh_{f}knuckle", f"rh_{f}proximal", axis=(1, 0, 0), lower=-15 * DEG, upper=90 * DEG),
        Joint(f"rh_{prefix}J2", f"rh_{f}proximal", f"rh_{f}middle", (0, 0, SH_PROX), axis=(1, 0, 0), lower=0.0, upper=90 * DEG),
        Joint(f"rh_{prefix}J1", f"rh_{f}middle", f"rh_{f}distal", (0, 0, SH_MID), axis=(1, 0, 0), lower=0.0, upper=90 * DEG),
        Joint(f"rh_{prefix}tip", f"rh_{f}distal", tip, (0, 0, SH_DIST)),
    ]


def five_finger() -> tuple[str, dict]:
    links: list[Link] = []
    joints: list[Joint] = []
    # mounting plate on the flange face (root frame: z towards the fingers, -y out of the palm)
    links.append(Link("rh_forearm", 0.25, [
        box_span((-0.05, 0.05), (-PLATE, 0.0), (-0.11, 0.052), LIGHT),
        box_span((-0.02, 0.02), (-PALM_DEPTH - 0.014, -PLATE), (-0.11, -0.096), LIGHT),  # wrist post
    ]))
    wrist_z = -PALM_CENTRE_Z - 0.034
    links.append(Link("rh_wrist", 0.1, [box_span((-0.015, 0.015), (-0.012, 0.012), (0.0, 0.034))]))
    joints.append(Joint("rh_WRJ2", "rh_forearm", "rh_wrist", (0, -PALM_DEPTH, wrist_z), axis=(0, 1, 0),
                        lower=-30 * DEG, upper=10 * DEG, effort=10, comment="wrist (wrist.urdf.xacro, palm_e.urdf.xacro)"))
    links.append(Link("rh_palm", 0.3, [
        box_span((-0.042, 0.020), (-PALM_HALF, PALM_HALF), (0.0, 0.056)),
        box_span((-0.042, 0.042), (-PALM_HALF, PALM_HALF), (0.056, 0.080)),
    ], inertia_shape=box_span((-0.042, 0.042), (-PALM_HALF, PALM_HALF), (0.0, 0.080))))
    joints.append(Joint("rh_WRJ1", "rh_wrist", "rh_palm", (0, 0, 0.034), axis=(1, 0, 0),
                        lower=-40 * DEG, upper=28 * DEG, effort=30))
    for prefix, (xyz, axis) in FINGER_KNUCKLES.items():
        shadow_finger(prefix, "rh_palm", xyz, axis, links, joints)
    # little finger: metacarpal joint LFJ5, then a standard finger on the metacarpal
    links.append(Link("rh_lfmetacarpal", 0.030, [box_span((-0.009, 0.009), (-0.010, 0.010), (0.0, 0.055))]))
    joints.append(Joint("rh_LFJ5", "rh_palm", "rh_lfmetacarpal", (-0.033, 0, 0.02071), axis=(math.sin(math.radians(35.0)), 0, math.cos(math.radians(35.0))),
                        lower=0.0, upper=45 * DEG, comment="LF: J5 metacarpal (lfmetacarpal.urdf.xacro)"))
    shadow_finger("LF", "rh_lfmetacarpal", (0, 0, 0.06579), (0.0, 1.0, 0.0), links, joints)
    # thumb (thumb/*.urdf.xacro)
    links += [
        Link("rh_thbase", 0.010, [Shape("sphere", (0.011,))]),
        Link("rh_thproximal", 0.040, [capsule_between(0.0, 0.037, 0.0105)]),
        Link("rh_thhub", 0.005),
        Link("rh_thmiddle", 0.020, [capsule_between(0.001, 0.032, 0.0095)]),
        Link("rh_thdistal", 0.016, [capsule_between(0.0, 0.0275, SH_R)]),
        Link("rh_thtip", 0.001, [Shape("sphere", (SH_R,), material=TIP)]),
    ]
    joints += [
        Joint("rh_THJ5", "rh_palm", "rh_thbase", (0.034, -0.00858, 0.029), (0, math.pi / 4, 0), axis=(0, 0, -1),
              lower=-60 * DEG, upper=60 * DEG, effort=5, velocity=4, comment="TH: J5 J4 J3 J2 J1 (thumb/*.urdf.xacro)"),
        Joint("rh_THJ4", "rh_thbase", "rh_thproximal", axis=(1, 0, 0), lower=0.0, upper=70 * DEG, effort=3),
        Joint("rh_THJ3", "rh_thproximal", "rh_thhub", (0, 0, 0.038), axis=(1, 0, 0), lower=-12 * DEG, upper=12 * DEG),
        Joint("rh_THJ2", "rh_thhub", "rh_thmiddle", axis=(0, -1, 0), lower=-40 * DEG, upper=40 * DEG),
        Joint("rh_THJ1", "rh_thmiddle", "rh_thdistal", (0, 0, 0.032), (0, 0, -math.pi / 2), axis=(1, 0, 0),
              lower=-15 * DEG, upper=90 * DEG, effort=1, velocity=4),
        Joint("rh_THtip", "rh_thdistal", "rh_thtip", (0, 0, 0.0275)),
    ]
    urdf = render("five_finger", SHADOW_HEADER, links, joints)
    fingers = [{"name": "th", "role": "thumb", "joints": [f"rh_THJ{i}" for i in (5, 4, 3, 2, 1)], "tip_link": "rh_thtip"}]
    for f in ("FF", "MF", "RF", "LF"):
        js = [f"rh_{f}J{i}" for i in ((5, 4, 3, 2, 1) if f == "LF" else (4, 3, 2, 1))]
        fingers.append({"name": f.lower(), "role": "finger", "joints": js, "tip_link": f"rh_{f.lower()}tip"})
    spec = {
        "name": "five-finger",
        "urdf": "five_finger.urdf",
        "mount_link": "rh_forearm",
        "palm_link": "rh_palm",
        "approach_axis": [0.0, -1.0, 0.0],
        "palm_normal": [0.0, -1.0, 0.0],
        "fingers": fingers,
        "couplings": [{"joint": f"rh_{f}J1", "master": f"rh_{f}J2", "ratio": 1.0, "offset": 0.0} for f in ("FF", "MF", "RF", "LF")],
        "wrist_joints": ["rh_WRJ2", "rh_WRJ1"],
        "tip_radius": SH_R,
        "mount_pose": MOUNT_POSE.to_dict(),
        "description": (
            "Anthropomorphic 24-joint hand with the kinematics of the Shadow Dexterous Hand E (right): "
            "2-DoF wrist, first/middle/ring fingers with J4 abduction and J3-J1 flexion, little finger "
            "with the J5 metacarpal joint, 5-joint thumb. Palm frame: fingers point along +z when "
            "straight, the palm faces -y (approach_axis = palm_normal = -y), the thumb is on the +x side. "
            "Mounted with the back of the hand on the flange: the palm faces along flange +z, fingers "
            "point along flange +x, the palm centre (palm-frame 0 0 0.045) lies on the flange axis."
        ),
        "source": (
            "Joint origins, axes, limits and link masses from shadow-robot/sr_common sr_description "
            "hand/xacro (hand_e, palm_e, wrist, finger/*, thumb/*), cross-checked with MuJoCo Menagerie "
            "shadow_hand. Simplified: primitive collision shapes instead of meshes, fingertip contact "
            "spheres centred on Shadow's tip points, a flat mounting plate instead of the 213 mm forearm, "
            "J1 = J2 as a spec coupling instead of Shadow's tendon."
        ),
    }
    return urdf, spec


# ---------------------------------------------------------------------------------------------
# three-digit hand: Wren & Fisher (method.md B1, Part C items 15-16)
# ---------------------------------------------------------------------------------------------

WF_HEADER = """\
Generated by scripts/make_hands.py: do not edit, rerun the script.
three-digit: the Wren & Fisher hand (Edinburgh, ~1995; method.md Part B1 and Part C 15-16).
From the paper: a thumb and two fingers opposing it, each with proximal, middle and distal
flexion joints alpha, beta, gamma and links 45 / 35 / 25 mm; gamma coupled to beta; one shared
abduction delta of the two fingers about an axis through each finger's proximal joint,
perpendicular to the palm, spreading symmetrically (F2_delta = -F1_delta); no thumb abduction.
Recommended resolutions (method.md Part C): 60 mm from the thumb base to the line through the
finger bases, 45 mm between the finger bases, fingertip spheres of 8 mm radius, angles measured
as flexion from the extended digit lying in the palm plane, alpha 0..100 deg, beta = gamma
0..90 deg, delta -30..30 deg. Not from the paper: masses, the 8 mm capsule thickness of the
digits, the palm plate size and the mounting block td_mount."""

WF_LINKS = (0.045, 0.035, 0.025)
WF_R = 0.008
WF_PALM_HALF = 0.010
WF_DEPTH = 0.022  # palm mid-plane below the flange face: 10 mm block + 2 mm gap + half palm


def wf_digit(d: str, parent: str, xyz, rpy, comment: str, links: list[Link], joints: list[Joint]) -> None:
    """Digit ``d``: alpha at ``xyz``/``rpy`` in ``parent``, then beta, gamma and the tip; local +z along the digit."""
    p, m, t = WF_LINKS
    links += [
        Link(f"td_{d}_proximal", 0.040, [capsule_between(0.0, p, WF_R)]),
        Link(f"td_{d}_middle", 0.030, [capsule_between(0.0, m, WF_R)]),
        Link(f"td_{d}_distal", 0.020, [capsule_between(0.0, t, WF_R)]),
        Link(f"td_{d}_tip", 0.002, [Shape("sphere", (WF_R,), material=TIP)]),
    ]
    joints += [
        Joint(f"td_{d}_alpha", parent, f"td_{d}_proximal", xyz, rpy, axis=(1, 0, 0), lower=0.0, upper=100 * DEG,
              comment=comment),
        Joint(f"td_{d}_beta", f"td_{d}_proximal", f"td_{d}_middle", (0, 0, p), axis=(1, 0, 0), lower=0.0, upper=90 * DEG),
        Joint(f"td_{d}_gamma", f"td_{d}_middle", f"td_{d}_distal", (0, 0, m), axis=(1, 0, 0), lower=0.0, upper=90 * DEG),
        Joint(f"td_{d}_tip_joint", f"td_{d}_distal", f"td_{d}_tip", (0, 0, t)),
    ]


def three_digit() -> tuple[str, dict]:
    links: list[Link] = []
    joints: list[Joint] = []
    links.append(Link("td_mount", 0.10, [box_span((-0.04, 0.04), (-0.010, 0.0), (-0.04, 0.04), LIGHT)]))
    links.append(Link("td_palm", 0.40, [box_span((-0.035, 0.035), (-WF_PALM_HALF, WF_PALM_HALF), (-0.030, 0.018))]))
    joints.append(Joint("td_palm_joint", "td_mount", "td_palm", (0, -WF_DEPTH, 0),
                        comment="palm frame: origin midway between thumb base and finger-base line, "
                                "fingers along +z, palm faces -y"))
    # thumb: base 30 mm below the palm centre, extended along -z, flexing towards -y
    wf_digit("TH", "td_palm", (0, 0, -0.030), (0, math.pi, 0), "thumb: alpha beta gamma, no abduction", links, joints)
    # fingers: bases 30 mm above the palm centre, 45 mm apart, extended along +z
    for d, x in (("F1", 0.0225), ("F2", -0.0225)):
        links.append(Link(f"td_{d}_knuckle", 0.010))
        joints.append(Joint(f"td_{d}_delta", "td_palm", f"td_{d}_knuckle", (x, 0, 0.030), axis=(0, 1, 0),
                            lower=-30 * DEG, upper=30 * DEG,
                            comment=f"{d}: delta abduction about the palm normal, then alpha beta gamma"))
        wf_digit(d, f"td_{d}_knuckle", (0, 0, 0), (0, 0, 0), "", links, joints)
    urdf = render("three_digit", WF_HEADER, links, joints)
    fingers = [{"name": "th", "role": "thumb", "joints": ["td_TH_alpha", "td_TH_beta", "td_TH_gamma"], "tip_link": "td_TH_tip"}]
    for d in ("F1", "F2"):
        fingers.append({"name": d.lower(), "role": "finger",
                        "joints": [f"td_{d}_{a}" for a in ("delta", "alpha", "beta", "gamma")], "tip_link": f"td_{d}_tip"})
    couplings = [{"joint": f"td_{d}_gamma", "master": f"td_{d}_beta", "ratio": 1.0, "offset": 0.0} for d in ("TH", "F1", "F2")]
    couplings.append({"joint": "td_F2_delta", "master": "td_F1_delta", "ratio": -1.0, "offset": 0.0})
    spec = {
        "name": "three-digit",
        "urdf": "three_digit.urdf",
        "mount_link": "td_mount",
        "palm_link": "td_palm",
        "approach_axis": [0.0, -1.0, 0.0],
        "palm_normal": [0.0, -1.0, 0.0],
        "fingers": fingers,
        "couplings": couplings,
        "wrist_joints": [],
        "tip_radius": WF_R,
        "mount_pose": MOUNT_POSE.to_dict(),
        "description": (
            "Wren & Fisher three-digit hand: a thumb and two fingers opposing it across the palm, "
            "links 45/35/25 mm, alpha/beta/gamma flexion with gamma = beta, one shared finger abduction "
            "delta (F2 = -F1). Palm frame: origin midway between the thumb base (0 0 -0.030) and the "
            "finger bases (+-0.0225 0 0.030); fingers extend along +z and the thumb along -z when all "
            "angles are 0 (digits lying in the palm plane); every digit flexes towards -y, the side the "
            "palm faces (approach_axis = palm_normal = -y). Mounted with the back of the palm on the "
            "flange: the palm faces along flange +z, fingers point along flange +x."
        ),
        "source": (
            "Wren & Fisher (~1995) as summarised in method.md Part B1: three digits, 45/35/25 mm links, "
            "beta = gamma coupling, shared symmetric abduction. Resolved per method.md Part C 15-16 "
            "(palm 60 mm thumb-to-finger line and 45 mm finger spacing, 8 mm fingertip spheres, "
            "joint limits, flexion angle convention). Masses, digit thickness and the mount are ours."
        ),
    }
    return urdf, spec


# ---------------------------------------------------------------------------------------------
# arm copy and combined robots
# ---------------------------------------------------------------------------------------------


def write_if_changed(path: Path, text: str) -> bool:
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return False
    write_text_atomic(path, text)
    os.chmod(path, 0o644)
    return True


def copy_if_changed(src: Path, dst: Path) -> bool:
    data = src.read_bytes()
    if dst.exists() and dst.read_bytes() == data:
        return False
    dst.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dst.name}.", suffix=".tmp", dir=dst.parent)
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
    os.chmod(tmp, 0o644)
    os.replace(tmp, dst)
    return True


def kuka_copy(pybullet_data_dir: Path) -> tuple[str, list[str]]:
    """pybullet_data's kuka_iiwa/model.urdf with STL visuals; the STL files it names."""
    text = (pybullet_data_dir / "kuka_iiwa" / "model.urdf").read_text(encoding="utf-8")
    meshes = sorted(set(part.split('"')[0] for part in text.split('filename="meshes/')[1:]))
    for name in meshes:
        if name.endswith(".obj"):
            text = text.replace(f'filename="meshes/{name}"', f'filename="meshes/{name[:-4]}.stl"')
    note = ("<!-- pregrasp: copied from pybullet_data kuka_iiwa/model.urdf by scripts/make_hands.py; "
            "only change: visual meshes/link_N.obj replaced by the collision meshes/link_N.stl "
            "(as in pybullet_data's model_free_base.urdf). -->\n")
    text = text.replace("<robot ", note + "<robot ", 1)
    stls = sorted({n[:-4] + ".stl" for n in meshes})
    return text, stls


def main() -> int:
    import pybullet_data  # scripts may import it; the package locates files without it

    changed = []
    pdata = Path(pybullet_data.getDataPath())
    kuka_text, stls = kuka_copy(pdata)
    for name in stls:
        if copy_if_changed(pdata / "kuka_iiwa" / "meshes" / name, DATA / "kuka_iiwa" / "meshes" / name):
            changed.append(f"kuka_iiwa/meshes/{name}")
    if write_if_changed(DATA / "kuka_iiwa" / "model.urdf", kuka_text):
        changed.append("kuka_iiwa/model.urdf")
    for stem, build in (("five_finger", five_finger), ("three_digit", three_digit)):
        urdf, spec = build()
        HandSpec.from_dict(spec)  # the spec must parse as the contract says
        header = f"# Generated by scripts/make_hands.py: do not edit, rerun the script.\n# Hand spec ({spec['name']}) for pregrasp_cli.model.HandSpec; urdf is relative to this file.\n"
        yaml_text = header + yaml.safe_dump(spec, sort_keys=False, width=100, default_flow_style=None)
        if write_if_changed(DATA / f"{stem}.urdf", urdf):
            changed.append(f"{stem}.urdf")
        if write_if_changed(DATA / f"{stem}.yaml", yaml_text):
            changed.append(f"{stem}.yaml")
        robot = combine_urdf(
            DATA / "kuka_iiwa" / "model.urdf", DATA / f"{stem}.urdf",
            flange_link="lbr_iiwa_link_7", mount_link=spec["mount_link"], mount_pose=MOUNT_POSE,
            out_dir=DATA, robot_name=f"kuka_iiwa__{spec['name']}",
            header=f"Generated by scripts/make_hands.py: do not edit.\nHand: {spec['name']} "
                   f"({stem}.urdf, see its header for sources), fixed to lbr_iiwa_link_7 at mount_pose.\n{KUKA_NOTICE}",
        )
        if write_if_changed(DATA / f"kuka_iiwa__{spec['name']}.urdf", robot):
            changed.append(f"kuka_iiwa__{spec['name']}.urdf")
    for name in changed:
        print(f"wrote {DATA.relative_to(REPO) / name}", file=sys.stderr)
    if not changed:
        print("hand data up to date", file=sys.stderr)
    # a copied mesh directory must not keep files that model.urdf no longer names
    extra = sorted(p.name for p in (DATA / "kuka_iiwa" / "meshes").iterdir() if p.name not in stls)
    for name in extra:
        (DATA / "kuka_iiwa" / "meshes" / name).unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
