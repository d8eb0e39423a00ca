#!/usr/bin/env python3
"""Write the shipped template database ``templates/`` as canonical YAML (one file per entry).

The data below is hand-authored from the demonstrations described in method.md A2/A10 (the
paper's motion-capture data is not available). Every vector of a starting pose is in the
canonical frame of its example object (model.StartPoseSpec): bounding-box centred, z up, the
robot shoulder in the +x/+y quadrant, so the hand works on the +x, +y and +z sides.
Joint angles are radians within the Shadow Dexterous Hand limits (``SHADOW_LIMITS``).

Usage: ``python scripts/make_templates.py [--check] [OUT_DIR]`` (default: templates/ of the
checkout). ``--check`` writes nothing and exits 1 if a shipped file differs.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pregrasp_cli.model import (  # noqa: E402
    Category, ExampleObject, FinalRegion, GraspType, JointState, Manipulation, ManipulationConstraints,
    Preshape, PreshapeConstraints, StartPoseSpec,
)
from pregrasp_cli.templates_io import make_entry, parse_entry_text  # noqa: E402

HAND = "five-finger"
SOURCE = "hand-authored from the demonstrations described in method.md A2/A10; not motion-capture data"
R2 = math.sqrt(0.5)

#: Shadow Dexterous Hand joint limits (rad), per joint suffix
SHADOW_LIMITS = {
    "WRJ2": (-0.524, 0.175), "WRJ1": (-0.698, 0.489),
    "J4": (-0.349, 0.349), "J3": (-0.262, 1.571), "J2": (0.0, 1.571), "J1": (0.0, 1.571),
    "LFJ5": (0.0, 0.785),
    "THJ5": (-1.047, 1.047), "THJ4": (0.0, 1.222), "THJ3": (-0.209, 0.209), "THJ2": (-0.698, 0.698),
    "THJ1": (-0.262, 1.571),
}
JOINT_NAMES = (
    ["rh_WRJ2", "rh_WRJ1"]
    + [f"rh_{f}J{j}" for f in ("FF", "MF", "RF") for j in (4, 3, 2, 1)]
    + [f"rh_LFJ{j}" for j in (5, 4, 3, 2, 1)]
    + [f"rh_THJ{j}" for j in (5, 4, 3, 2, 1)]
)


def limits_of(joint: str) -> tuple[float, float]:
    """Shadow limits of a joint name like ``rh_FFJ3``."""
    short = joint.removeprefix("rh_")
    return SHADOW_LIMITS.get(short) or SHADOW_LIMITS[short[-2:]]


def hand(ff=(0.0, 0.0, 0.0), mf=(0.0, 0.0, 0.0), rf=(0.0, 0.0, 0.0), lf=(0.0, 0.0, 0.0, 0.0),
         th=(0.0, 0.0, 0.0, 0.0, 0.0), wrist=(0.0, 0.0)) -> JointState:
    """A five-finger joint state. ff/mf/rf = (J4, J3, J2), lf = (J5, J4, J3, J2), th = (J5..J1),
    wrist = (WRJ2, WRJ1). J1 = J2 on the four fingers (coupled distal joint)."""
    values = list(wrist)
    for j4, j3, j2 in (ff, mf, rf):
        values += [j4, j3, j2, j2]
    values += [lf[0], lf[1], lf[2], lf[3], lf[3]]
    values += list(th)
    state = JointState(tuple(JOINT_NAMES), tuple(float(v) for v in values))
    for name, q in zip(state.names, state.positions):
        lo, hi = limits_of(name)
        assert lo <= q <= hi, f"{name} = {q} outside the Shadow limits [{lo}, {hi}]"
    return state


# finger postures reused below
CURLED = (0.0, 1.3, 1.3)  # a finger folded out of the way
THUMB_TUCKED = (0.3, 0.5, 0.0, 0.3, 0.5)
THUMB_RAISED = (0.0, 0.25, 0.0, 0.0, 0.1)  # kept off the surface, along the index
# The little finger folded flat (no palm cup, LFJ5 = 0): cupped, it folds into the curled ring finger.
LF_CURLED = (0.0, 0.0, 1.3, 1.3)
# Abduction (J4) spreading a finger away from the middle finger. In this hand's URDF FFJ4 turns about
# -y and RFJ4/LFJ4 about +y, so a positive J4 moves each of them towards the middle finger (measured:
# the index at +0.25 meets the middle finger, the ring at +0.25 too): spread is negative J4, the
# little finger at its negative limit and with no palm cup (cupped, it crosses under the ring one).
SPREAD = (-0.25,)
LF_SPREAD = (0.0, -0.349)


def pose(point, offset, dims, roll, yaw) -> StartPoseSpec:
    return StartPoseSpec(tuple(point), tuple(offset), tuple(dims), tuple(roll), tuple(yaw))


def down(point, dims, yaw, lift=0.04) -> StartPoseSpec:
    """A palm-down start above ``point`` on the top face (approach -z)."""
    return pose(point, (0.0, 0.0, lift), dims, (0.0, 0.0, -1.0), yaw)


def side(point, dims, roll, yaw, gap=0.04) -> StartPoseSpec:
    """A start in front of a side face; the hand approaches along ``roll``."""
    n = math.sqrt(sum(c * c for c in roll))
    return pose(point, tuple(-gap * c / n for c in roll), dims, roll, yaw)


def preshape(name, category, example, joints, starts, grasps, manips, description, contacts=2, force=10.0):
    return Preshape(
        name=name, category=category, hand=HAND, joints=joints, start_poses=tuple(starts),
        constraints=PreshapeConstraints(min_finger_contacts=contacts, collision_free_arm=True, max_contact_force=force),
        grasp_types=tuple(grasps), manipulations=tuple(manips), example_object=example, source=SOURCE,
        description=description,
    )


def rect(x0, x1, y0, y1):
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


FRAME_NOTE = (
    "Final regions are polygons in the robot base frame (metres), written for the default scene "
    "scenes/table.yaml: arm base above the world origin facing +x, on a pedestal 0.18 m above the table "
    "top, the table's near edge at x = 0.25 m; the slide phase clips them to the actual table."
)
FEIX = "Feix et al. 2016, The GRASP Taxonomy of Human Grasp Types (IEEE THMS 46(1))"
CUTKOSKY = "Cutkosky 1989 (IEEE TRA 5(3))"

# example-object dimensions (m): bounding boxes of objects/examples/*.obj (scripts/make_objects.py)
DIMS = {
    "credit_card": (0.0856, 0.05398, 0.00076), "house_key": (0.060, 0.024, 0.0025),
    "tape_dispenser": (0.150, 0.060, 0.070), "cassette_tape": (0.110, 0.070, 0.017),
    "keyboard": (0.440, 0.130, 0.030), "vga_splitter": (0.150, 0.100, 0.035),
    "sugar_canister": (0.1104, 0.1104, 0.160), "plant_pot": (0.140, 0.140, 0.130),
}
EXAMPLES = {  # name: (category, mass kg, description)
    "credit_card": ("flat", 0.005, "ISO/IEC 7810 ID-1 card, 85.60 x 53.98 x 0.76 mm"),
    "house_key": ("flat", 0.008, "house key 60 x 24 x 2.5 mm with a round bow"),
    "tape_dispenser": ("light_box", 0.35, "desk tape dispenser 150 x 60 x 70 mm, roll housing at the back"),
    "cassette_tape": ("light_box", 0.06, "audio cassette in its case, 110 x 70 x 17 mm"),
    "keyboard": ("heavy_box", 1.0, "computer keyboard 440 x 130 x 30 mm, wedge section"),
    "vga_splitter": ("heavy_box", 0.8, "VGA splitter, metal box 150 x 100 x 35 mm"),
    "sugar_canister": ("cylinder", 0.6, "sugar canister 110 mm diameter, 160 mm high with lid and knob"),
    "plant_pot": ("cylinder", 1.0, "tapered plant pot, 110-140 mm diameter, 130 mm high, filled with soil"),
}


def build() -> list[tuple[str, object]]:
    """Every shipped entry as (kind, record)."""
    out: list[tuple[str, object]] = []
    add = out.append
    for name, (cat, mass, desc) in EXAMPLES.items():
        add(("example_object", ExampleObject(name, cat, f"examples/{name}.obj", mass,
                                             source="procedural stand-in, scripts/make_objects.py", description=desc)))
    slide = ManipulationConstraints()

    # ------------------------------------------------------------------ flat
    d = DIMS["credit_card"]
    k = DIMS["house_key"]
    flat_pre = [
        preshape("card_three_finger_press", "flat", "credit_card",
                 hand(ff=(0.0, 0.35, 0.45), mf=(0.0, 0.35, 0.45), rf=(0.0, 0.35, 0.45), lf=(0.0, -0.2, 1.3, 1.3),
                      th=THUMB_RAISED),
                 [down((0.0, 0.0, d[2] / 2), d, (-1.0, 0.0, 0.0))],
                 ["edge_pinch", "prismatic_2_finger_pinch"], ["flat_slide_to_edge"],
                 "Index, middle and ring fingertips press on top of the card; with hand-object friction above "
                 "object-table friction the 5 g card follows the hand to the table edge.", contacts=3, force=5.0),
        preshape("card_two_finger_corner_drag", "flat", "credit_card",
                 hand(ff=(0.0, 0.4, 0.3), mf=(0.0, 0.4, 0.3), rf=CURLED, lf=(0.0, -0.2, 1.3, 1.3), th=THUMB_TUCKED),
                 [down((d[0] / 4, d[1] / 4, d[2] / 2), d, (-R2, -R2, 0.0))],
                 ["edge_pinch", "lateral_pinch"], ["flat_slide_to_edge"],
                 "Two fingertips on the quarter of the card nearest the robot, hand turned diagonally: pulling "
                 "from the near half keeps the card from pivoting about the contacts.", contacts=2, force=5.0),
        preshape("card_thumb_finger_press", "flat", "credit_card",
                 hand(ff=(0.0, 0.5, 0.5), mf=(0.0, 0.5, 0.5), rf=CURLED, lf=(0.0, -0.2, 1.3, 1.3),
                      th=(0.4, 1.0, 0.0, 0.2, 0.3)),
                 [down((0.0, d[1] / 4, d[2] / 2), d, (0.0, -1.0, 0.0))],
                 ["edge_pinch", "prismatic_2_finger_pinch", "lateral_pinch"], ["flat_slide_to_edge"],
                 "Thumb and two fingertips press a triangle of contacts on the card: it slides without turning "
                 "and the thumb is already placed to go under the overhang.", contacts=3, force=5.0),
        preshape("key_bow_two_finger_press", "flat", "house_key",
                 hand(ff=(0.0, 0.45, 0.4), mf=(0.0, 0.45, 0.4), rf=CURLED, lf=(0.0, -0.2, 1.3, 1.3), th=THUMB_RAISED),
                 [down((-0.018, 0.0, k[2] / 2), k, (-1.0, 0.0, 0.0))],
                 ["lateral_pinch", "edge_pinch"], ["flat_slide_to_edge"],
                 "Index and middle fingertips on the round bow, the key's largest flat pad: pressing there "
                 "cannot flip the light key over its blade.", contacts=2, force=3.0),
        preshape("key_index_press", "flat", "house_key",
                 hand(ff=(0.0, 0.5, 0.35), mf=CURLED, rf=CURLED, lf=(0.0, -0.2, 1.3, 1.3), th=THUMB_TUCKED),
                 [down((0.012, 0.0, k[2] / 2), k, (-R2, -R2, 0.0))],
                 ["lateral_pinch", "prismatic_2_finger_pinch"], ["flat_slide_to_edge"],
                 "One index fingertip on the blade: the 8 g key needs only one contact's friction, and the "
                 "other fingers stay clear of the table.", contacts=1, force=3.0),
    ]
    flat_manip = Manipulation(
        "flat_slide_to_edge", "flat", "slide", slide,
        # y from -0.62 to -0.13 m: where the edge pinch is reachable. Measured on the CD at the edge (35%
        # overhang, yaw 0 and 0.7): grasped at y = -0.6, -0.5, -0.4, -0.2, -0.15 (9 of 10), at none of
        # y = -0.7, -0.1, 0.0, 0.1, 0.2 (the arm reaches over its own base), once of 2 at y = 0.3.
        FinalRegion(rect(0.18, 0.34, -0.62, -0.13), "robot", (0.3, 0.48)),
        ("edge_pinch", "prismatic_2_finger_pinch", "lateral_pinch"), SOURCE,
        "Slide the flat object to the table's near edge until 30-48% of its extent across the edge sticks out: "
        "enough to pinch the overhang, little enough that its centre of mass stays over the table. The "
        "polygon straddles the near edge (x = 0.25 m in the default scene) on the robot's right, from 0.13 to "
        "0.62 m, where the edge pinch is within the arm's reach; the slide phase clips it to the table and "
        "the arm's reach.")
    add(("category", Category("flat", "O0 flat shapes (cards, keys, CDs, rulers): too thin to grasp on the table; "
                              "slid to the table edge first. " + FRAME_NOTE,
                              tuple(p.name for p in flat_pre), (flat_manip.name,))))
    out += [("preshape", p) for p in flat_pre] + [("manipulation", flat_manip)]

    # ------------------------------------------------------------------ light box
    t = DIMS["tape_dispenser"]
    c = DIMS["cassette_tape"]
    lb_pre = [
        preshape("tape_top_hook_drag", "light_box", "tape_dispenser",
                 hand(ff=(0.0, 0.6, 0.6), mf=(0.0, 0.6, 0.6), rf=(0.0, 0.6, 0.6), lf=(0.0, -0.2, 1.2, 1.2),
                      th=THUMB_RAISED),
                 [down((-0.03, 0.0, t[2] / 2), t, (-1.0, 0.0, 0.0))],
                 ["tripod", "prismatic_3_finger_pinch", "medium_wrap"], ["light_box_slide_to_reach"],
                 "Three fingertips hooked over the roll housing, the dispenser's highest point: pressing down and "
                 "pulling moves the weighted base towards the robot without lifting it.", contacts=3),
        preshape("tape_side_palm_push", "light_box", "tape_dispenser",
                 hand(ff=(0.0, 0.2, 0.2), mf=(0.0, 0.2, 0.2), rf=(0.0, 0.2, 0.2), lf=(0.1, 0.0, 0.2, 0.2),
                      th=(0.0, 0.2, 0.0, 0.0, 0.0)),
                 [side((0.0, t[1] / 2, -0.015), t, (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))],
                 ["medium_wrap", "prismatic_3_finger_pinch", "small_diameter_wrap"], ["light_box_slide_to_reach"],
                 "Flat fingers against the broad +y side below the centre of mass: a sideways push that cannot "
                 "tip the 70 mm high dispenser.", contacts=3),
        preshape("tape_nose_fingertip_push", "light_box", "tape_dispenser",
                 hand(ff=(0.0, 0.3, 0.3), mf=(0.0, 0.3, 0.3), rf=CURLED, lf=(0.0, -0.2, 1.3, 1.3), th=THUMB_TUCKED),
                 [side((t[0] / 2, 0.0, -0.02), t, (-1.0, 0.0, 0.0), (0.0, 0.0, -1.0))],
                 ["tripod", "prismatic_2_finger_pinch"], ["light_box_slide_to_reach"],
                 "Fingertips pointing down against the low cutter nose: pushing along the long axis through the "
                 "centre line slides the dispenser without turning it.", contacts=2),
        preshape("cassette_four_finger_press", "light_box", "cassette_tape",
                 hand(ff=(0.0, 0.45, 0.4), mf=(0.0, 0.45, 0.4), rf=(0.0, 0.45, 0.4), lf=(0.2, 0.0, 0.45, 0.4),
                      th=THUMB_RAISED),
                 [down((0.0, 0.0, c[2] / 2), c, (-R2, -R2, 0.0))],
                 ["prismatic_2_finger_pinch", "tripod", "prismatic_3_finger_pinch"], ["light_box_slide_to_reach"],
                 "Four fingertips spread over the case top: the light, low case is dragged in any direction by "
                 "friction with no tipping moment.", contacts=3),
        preshape("cassette_thumb_side_finger_top", "light_box", "cassette_tape",
                 hand(ff=(0.0, 0.5, 0.4), mf=(0.0, 0.5, 0.4), rf=CURLED, lf=(0.0, -0.2, 1.3, 1.3),
                      th=(0.2, 1.1, 0.0, 0.0, 0.4)),
                 [down((c[0] / 2 - 0.02, 0.0, c[2] / 2), c, (-1.0, 0.0, 0.0))],
                 ["prismatic_2_finger_pinch", "prismatic_3_finger_pinch"], ["light_box_slide_to_reach"],
                 "Fingertips on top near the +x edge and the thumb against the +x side: a partial pinch that keeps "
                 "contact when the slide changes direction and closes into a prismatic pinch.", contacts=2),
    ]
    lb_manip = Manipulation(
        "light_box_slide_to_reach", "light_box", "slide", slide,
        FinalRegion(rect(0.40, 0.65, -0.45, 0.15)),
        ("tripod", "prismatic_2_finger_pinch", "prismatic_3_finger_pinch", "medium_wrap", "small_diameter_wrap"),
        SOURCE,
        "Slide the box into the comfortable part of the workspace, 15-40 cm in from the near edge and right "
        "of the robot, where top-down pinches and wraps are reachable with a wide range of wrist angles.")
    add(("category", Category("light_box", "O1 light boxes (staplers, dispensers, bats): graspable once in a "
                              "comfortable place; pushed from the side or dragged from the top. " + FRAME_NOTE,
                              tuple(p.name for p in lb_pre), (lb_manip.name,))))
    out += [("preshape", p) for p in lb_pre] + [("manipulation", lb_manip)]

    # ------------------------------------------------------------------ heavy box
    kb = DIMS["keyboard"]
    v = DIMS["vga_splitter"]
    hb_pre = [
        preshape("keyboard_flat_hand_press", "heavy_box", "keyboard",
                 hand(ff=(-0.1, 0.15, 0.1), mf=(0.0, 0.15, 0.1), rf=(-0.1, 0.15, 0.1), lf=(0.0, -0.15, 0.15, 0.1),
                      th=(0.0, 0.1, 0.0, 0.0, 0.1)),
                 [down((kb[0] / 2 - 0.07, 0.0, kb[2] / 2), kb, (0.0, -1.0, 0.0))],
                 ["bimanual_underside_lift", "medium_wrap"], ["heavy_box_slide_to_edge", "heavy_box_slide_to_body"],
                 "Four extended fingers pressing flat near the +x end: the normal force needed to drag 1 kg "
                 "(about 3 N of table friction) is shared by four pads, each well below its limit.",
                 contacts=4, force=25.0),
        preshape("keyboard_end_push", "heavy_box", "keyboard",
                 hand(ff=(0.0, 0.3, 0.3), mf=(0.0, 0.3, 0.3), rf=(0.0, 0.3, 0.3), lf=(0.1, 0.0, 0.3, 0.3),
                      th=THUMB_TUCKED),
                 [side((kb[0] / 2, 0.0, 0.005), kb, (-1.0, 0.0, 0.0), (0.0, 0.0, -1.0))],
                 ["bimanual_side_squeeze"], ["heavy_box_slide_to_body"],
                 "Fingertips against the short +x end, pushing along the long axis through the centre line, so "
                 "the 44 cm board slides without turning.", contacts=3, force=25.0),
        preshape("keyboard_side_palm_push", "heavy_box", "keyboard",
                 hand(ff=(0.0, 0.1, 0.1), mf=(0.0, 0.1, 0.1), rf=(0.0, 0.1, 0.1), lf=(0.1, 0.0, 0.1, 0.1),
                      th=(0.0, 0.2, 0.0, 0.0, 0.0)),
                 [side((0.08, kb[1] / 2, 0.005), kb, (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))],
                 ["bimanual_side_squeeze", "bimanual_underside_lift"],
                 ["heavy_box_slide_to_edge", "heavy_box_slide_to_body"],
                 "Palm and fingers along the tall +y side, off centre towards +x: a broad push that both slides "
                 "and turns the board parallel to the table edge.", contacts=3, force=25.0),
        preshape("vga_top_spread_press", "heavy_box", "vga_splitter",
                 hand(ff=(-0.25, 0.5, 0.4), mf=(0.0, 0.5, 0.4), rf=(-0.25, 0.5, 0.4), lf=(0.0, -0.3, 0.5, 0.4),
                      th=(0.3, 0.9, 0.0, 0.2, 0.3)),
                 [down((0.0, 0.0, v[2] / 2), v, (-R2, -R2, 0.0))],
                 ["medium_wrap", "bimanual_side_squeeze"], ["heavy_box_slide_to_edge", "heavy_box_slide_to_body"],
                 "Five spread fingertips on the metal lid: the dense 0.8 kg box needs the normal force of all "
                 "five, and the spread resists yaw while dragging.", contacts=4, force=25.0),
        preshape("vga_corner_push", "heavy_box", "vga_splitter",
                 hand(ff=(0.0, 0.5, 0.4), mf=(0.0, 0.5, 0.4), rf=(0.0, 0.5, 0.4), lf=(0.1, 0.0, 0.5, 0.4),
                      th=(0.2, 0.6, 0.0, 0.2, 0.2)),
                 [side((v[0] / 2, v[1] / 2, 0.003), v, (-R2, -R2, 0.0), (0.0, 0.0, -1.0))],
                 ["medium_wrap", "bimanual_side_squeeze"], ["heavy_box_slide_to_body"],
                 "Curled fingers against the +x/+y vertical edge: one push slides the box and turns it into a "
                 "yaw a power grasp can take.", contacts=2, force=25.0),
    ]
    hb_body = Manipulation(
        "heavy_box_slide_to_body", "heavy_box", "slide", slide,
        FinalRegion(rect(0.35, 0.55, -0.35, 0.15)),
        ("medium_wrap", "bimanual_side_squeeze"), SOURCE,
        "Slide the heavy box close to the robot and in front of its centre, where a power or two-handed "
        "lift has the shortest lever arm.")
    hb_edge = Manipulation(
        "heavy_box_slide_to_edge", "heavy_box", "slide", slide,
        # measured (benchmarks/bench_grasp.py poses, the one-handed medium wrap over the edge): no grasp of
        # 20 held the book or the food box with 40 mm overhanging; with 55-70 mm, 11 of 40 held. The fingers
        # under the overhang and the thumb on top hold the box's weight against the lever to its centre of
        # mass, so the overhang is the lever arm of the grip. The wrap is out of the arm's reach beyond
        # y = -0.6 m. Closer to the arm's base fewer approaches are reachable: at the 18 slide-end poses of
        # the book in Table 2 (y -0.58 to -0.18, 8 grasped), the same poses moved to y = -0.45 m were
        # grasped at 12 of 18 (one grasp phase each, no fallback), moved to y = -0.35 m at 5 of 18; the food
        # box's 18 (14 grasped in Table 2) at 12 of 18 at y = -0.45 m and 10 of 18 at -0.35 m. So F ends at
        # y = -0.40 m.
        FinalRegion(rect(0.18, 0.38, -0.58, -0.40), "robot", (0.30, 0.40)),
        ("bimanual_underside_lift", "medium_wrap"), SOURCE,
        "Slide the heavy box to the near edge until 30-40% of it overhangs, so that fingers and thumb get "
        "under it for an underside lift or a wrap over the edge, to the robot's right where the arm reaches "
        "the edge.")
    add(("category", Category("heavy_box", "O2 heavy boxes (books, keyboards, filled boxes): too heavy for a "
                              "precision grasp; pushed with broad contacts into place for a power or two-handed "
                              "lift. " + FRAME_NOTE,
                              tuple(p.name for p in hb_pre), (hb_edge.name, hb_body.name))))
    out += [("preshape", p) for p in hb_pre] + [("manipulation", hb_body), ("manipulation", hb_edge)]

    # ------------------------------------------------------------------ cylinder
    s = DIMS["sugar_canister"]
    pp = DIMS["plant_pot"]
    rs = s[0] / 2
    cy_pre = [
        preshape("canister_side_cup", "cylinder", "sugar_canister",
                 hand(ff=(0.0, 0.5, 0.6), mf=(0.0, 0.5, 0.6), rf=(0.0, 0.5, 0.6), lf=(0.1, 0.0, 0.5, 0.6),
                      th=(0.3, 1.0, 0.0, 0.3, 0.3)),
                 [side((rs * R2, rs * R2, -0.03), s, (-R2, -R2, 0.0), (0.0, 0.0, -1.0))],
                 ["large_diameter_wrap", "medium_wrap"], ["cylinder_slide_to_reach"],
                 "A cupped hand on the side facing the robot, below mid-height: the push acts under the centre "
                 "of mass and the cupping keeps contact when the slide turns.", contacts=3),
        preshape("canister_low_fingertip_push", "cylinder", "sugar_canister",
                 hand(ff=(0.0, 0.3, 0.3), mf=(0.0, 0.3, 0.3), rf=(0.0, 0.3, 0.3), lf=(0.0, -0.2, 1.2, 1.2),
                      th=THUMB_TUCKED),
                 [side((0.0, rs, -0.05), s, (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))],
                 ["medium_wrap", "small_diameter_wrap", "large_diameter_wrap"], ["cylinder_slide_to_reach"],
                 "Fingertips pointing down on the +y side close to the table: the low contact gives the tall "
                 "canister (height 1.45 diameters) almost no tipping moment.", contacts=2),
        preshape("canister_lid_press", "cylinder", "sugar_canister",
                 hand(ff=(-0.2, 0.7, 0.6), mf=(0.0, 0.7, 0.6), rf=(-0.2, 0.7, 0.6), lf=(0.0, -0.25, 0.7, 0.6),
                      th=(0.3, 1.1, 0.0, 0.2, 0.3)),
                 [down((0.0, 0.0, s[2] / 2), s, (-1.0, 0.0, 0.0))],
                 ["precision_sphere", "power_sphere", "medium_wrap"], ["cylinder_slide_to_reach", "cylinder_slide_to_edge"],
                 "Fingertips spread around the knob on the flat lid: pressing down drags the canister in any "
                 "direction with no sideways force high up.", contacts=4),
        preshape("pot_side_palm_push", "cylinder", "plant_pot",
                 hand(ff=(0.0, 0.4, 0.5), mf=(0.0, 0.4, 0.5), rf=(0.0, 0.4, 0.5), lf=(0.1, 0.0, 0.4, 0.5),
                      th=(0.3, 0.9, 0.0, 0.2, 0.2)),
                 [side((0.06, 0.0, -0.02), pp, (-1.0, 0.0, 0.0), (0.0, 0.0, -1.0))],
                 # medium_wrap as in every other cylinder preshape: the jug pushed into reach by this preshape
                 # (whole trials 0 and 7 at d3d9786) had only the two types, and failed
                 ["large_diameter_wrap", "power_sphere", "medium_wrap"], ["cylinder_slide_to_reach"],
                 "Palm and curved fingers on the +x side below the rim: a broad contact for the 1 kg pot of soil, "
                 "pushed below its centre of mass.", contacts=3, force=20.0),
        preshape("pot_rim_hook", "cylinder", "plant_pot",
                 hand(ff=(0.0, 0.9, 1.0), mf=(0.0, 0.9, 1.0), rf=(0.0, 0.9, 1.0), lf=(0.0, -0.2, 1.2, 1.2),
                      th=(0.2, 0.9, 0.0, 0.2, 0.3)),
                 [down((0.07 * R2, 0.07 * R2, pp[2] / 2), pp, (-R2, -R2, 0.0), lift=0.05)],
                 ["power_sphere", "precision_sphere", "large_diameter_wrap", "medium_wrap"],
                 ["cylinder_slide_to_reach", "cylinder_slide_to_edge"],
                 "Fingertips hooked over the rolled rim on the near side, thumb outside: the rim transmits a pull "
                 "towards the robot that friction alone could not.", contacts=2, force=20.0),
    ]
    cy_manip = Manipulation(
        "cylinder_slide_to_reach", "cylinder", "slide", slide,
        FinalRegion(rect(0.40, 0.65, -0.45, 0.10)),
        ("large_diameter_wrap", "medium_wrap", "small_diameter_wrap", "power_sphere", "precision_sphere"), SOURCE,
        "Slide the upright cylinder into the comfortable workspace where the hand can wrap it from the side "
        "facing the robot or take it from above.")
    cy_edge = Manipulation(
        "cylinder_slide_to_edge", "cylinder", "slide", slide,
        # measured on the 200 mm cookie tin (wider than any wrap opens): the medium wrap over the edge, fingers
        # under the overhang and thumb on the lid, held 4 of 4 times with 55-70 mm overhanging at y = -0.45 and
        # -0.35 m, none at y = -0.25 m
        FinalRegion(rect(0.15, 0.40, -0.58, -0.28), "robot", (0.25, 0.38)),
        ("medium_wrap",), SOURCE,
        "Drag a low, wide cylinder (a tin too wide for the hand to wrap) to the near edge until a quarter to "
        "a third of it overhangs, for a wrap over the edge: fingers under the overhang, thumb on the lid.")
    add(("category", Category("cylinder", "O3 cylinders (tins, jugs, pots, canisters): pushed with side contacts "
                              "below the centre of mass or dragged from the top. " + FRAME_NOTE,
                              tuple(p.name for p in cy_pre), (cy_manip.name, cy_edge.name))))
    out += [("preshape", p) for p in cy_pre] + [("manipulation", cy_manip), ("manipulation", cy_edge)]

    out += [("grasp_type", g) for g in grasp_types()]
    return out


def grasp(name, category, taxonomy, kind, open_, closed, approach, regions, description, bimanual=False,
          hand_approach="palm", squeeze=()):
    return GraspType(name, category, taxonomy, kind, HAND, open_, closed, tuple(approach), bimanual,
                     tuple(regions), SOURCE, description, hand_approach, tuple(squeeze))


def grasp_types() -> list[GraspType]:
    wide_thumb = (0.0, 1.2, 0.0, 0.0, 0.0)
    open_power = hand(ff=(0.0, 0.2, 0.2), mf=(0.0, 0.2, 0.2), rf=(0.0, 0.2, 0.2), lf=(0.2, 0.0, 0.2, 0.2),
                      th=wide_thumb)
    # wrap: fingers nearly straight and the thumb low beside the palm, so that nothing but the palm
    # meets a large object first; closing, the fingers curl round it and the thumb swings across
    open_wrap = hand(ff=(0.0, 0.0, 0.1), mf=(0.0, 0.0, 0.1), rf=(0.0, 0.0, 0.1), lf=(0.1, 0.0, 0.0, 0.1),
                     th=(-1.0, 0.7, 0.0, -0.5, 0.0))
    open_pinch = hand(ff=(0.0, 0.3, 0.2), mf=CURLED, rf=CURLED, lf=LF_CURLED, th=(0.3, 1.1, 0.0, 0.0, 0.0))
    reach = ["light_box_slide_to_reach", "cylinder_slide_to_reach"]
    return [
        grasp("large_diameter_wrap", "cylinder", f"{FEIX}: Large Diameter; {CUTKOSKY}: large diameter heavy wrap",
              "power", open_wrap,
              hand(ff=(0.0, 1.4, 1.0), mf=(0.0, 1.4, 1.0), rf=(0.0, 1.4, 1.0), lf=(0.3, 0.0, 1.4, 1.0),
                   th=(-0.5, 1.2, 0.0, 0.5, 0.8)),
              (-R2, -R2, 0.0), ["cylinder_slide_to_reach"],
              "Palm and all fingers around a large cylinder from the side facing the robot. Lifts: cylinder."),
        grasp("small_diameter_wrap", "cylinder", f"{FEIX}: Small Diameter; {CUTKOSKY}: small diameter heavy wrap",
              "power", open_power,
              hand(ff=(0.0, 1.4, 1.4), mf=(0.0, 1.4, 1.4), rf=(0.0, 1.4, 1.4), lf=(0.4, 0.0, 1.4, 1.4),
                   th=(0.8, 1.2, 0.0, 0.5, 1.0)),
              (0.0, 0.0, -1.0), reach,
              "Fist around a thin handle (a bat lying on the table), taken from above. Lifts: light_box, cylinder."),
        grasp("medium_wrap", "heavy_box", f"{FEIX}: Medium Wrap; {CUTKOSKY}: medium wrap", "power", open_power,
              hand(ff=(0.0, 1.1, 1.0), mf=(0.0, 1.1, 1.0), rf=(0.0, 1.1, 1.0), lf=(0.3, 0.0, 1.1, 1.0),
                   th=(0.6, 1.2, 0.0, 0.4, 0.6)),
              (-1.0, 0.0, 0.0), ["heavy_box_slide_to_body", "heavy_box_slide_to_edge", *reach, "cylinder_slide_to_edge"],
              # only the thumb squeezes, the fingers hold where they touched: at the table edge the four
              # fingers' squeeze (about 55 N down and inland on the top) tipped a heavy box 9-17 deg on the
              # table before the lift and it slipped 2-3 cm; the thumb alone pinches it against them
              "Fingers over the top and thumb on the far face of a box or around a cylinder, palm in contact; "
              "at the table edge the thumb goes under the overhang. Only the thumb squeezes: the fingers hold "
              "where they touched. Lifts: light_box, heavy_box, cylinder.", squeeze=("th",)),
        grasp("power_sphere", "cylinder", f"{FEIX}: Power Sphere; {CUTKOSKY}: power sphere", "power",
              hand(ff=SPREAD + (0.3, 0.3), mf=(0.0, 0.3, 0.3), rf=SPREAD + (0.3, 0.3), lf=LF_SPREAD + (0.3, 0.3),
                   th=wide_thumb),
              hand(ff=SPREAD + (0.9, 0.9), mf=(0.0, 0.9, 0.9), rf=SPREAD + (0.9, 0.9), lf=LF_SPREAD + (0.9, 0.9),
                   th=(0.6, 1.2, 0.0, 0.4, 0.6)),
              (0.0, 0.0, -1.0), ["cylinder_slide_to_reach"],
              "Spread fingers and palm over the top of a squat cylinder (pot, tin). Lifts: cylinder."),
        grasp("precision_sphere", "cylinder", f"{FEIX}: Precision Sphere; {CUTKOSKY}: precision sphere", "precision",
              hand(ff=SPREAD + (0.3, 0.2), mf=(0.0, 0.3, 0.2), rf=SPREAD + (0.3, 0.2), lf=LF_SPREAD + (0.3, 0.2),
                   th=wide_thumb),
              hand(ff=SPREAD + (0.8, 0.7), mf=(0.0, 0.8, 0.7), rf=SPREAD + (0.8, 0.7), lf=LF_SPREAD + (0.8, 0.7),
                   th=(0.5, 1.2, 0.0, 0.3, 0.4)),
              (0.0, 0.0, -1.0), ["cylinder_slide_to_reach"],
              "Five fingertips around a lid or knob, palm clear of the object. Lifts: cylinder."),
        grasp("tripod", "light_box", f"{FEIX}: Tripod; {CUTKOSKY}: tripod", "precision",
              hand(ff=(-0.1, 0.3, 0.2), mf=(0.0, 0.3, 0.2), rf=CURLED, lf=LF_CURLED,
                   th=(0.3, 1.1, 0.0, 0.0, 0.0)),
              hand(ff=(-0.1, 0.8, 0.6), mf=(0.0, 0.8, 0.6), rf=CURLED, lf=LF_CURLED,
                   th=(0.5, 1.2, 0.0, 0.3, 0.5)),
              (0.0, 0.0, -1.0), ["light_box_slide_to_reach"],
              "Thumb, index and middle fingertips from above on a small box. Lifts: light_box."),
        grasp("prismatic_2_finger_pinch", "flat", f"{FEIX}: Prismatic 2 Finger; {CUTKOSKY}: thumb-index finger",
              "precision", open_pinch,
              hand(ff=(0.0, 0.8, 0.5), mf=CURLED, rf=CURLED, lf=LF_CURLED, th=(0.5, 1.2, 0.0, 0.3, 0.4)),
              (-1.0, 0.0, 0.0), ["flat_slide_to_edge", "light_box_slide_to_reach"],
              "Thumb and index tips pinch the overhanging part of a flat object, or the sides of a small box. "
              "Lifts: flat, light_box."),
        grasp("prismatic_3_finger_pinch", "light_box", f"{FEIX}: Prismatic 3 Finger; {CUTKOSKY}: thumb-2 finger",
              "precision",
              hand(ff=(0.0, 0.3, 0.2), mf=(0.0, 0.3, 0.2), rf=CURLED, lf=LF_CURLED, th=(0.3, 1.1, 0.0, 0.0, 0.0)),
              hand(ff=(0.0, 0.8, 0.5), mf=(0.0, 0.8, 0.5), rf=CURLED, lf=LF_CURLED,
                   th=(0.5, 1.2, 0.0, 0.3, 0.4)),
              (0.0, 0.0, -1.0), ["light_box_slide_to_reach"],
              "Thumb against index and middle tips across a box, from above. Lifts: light_box."),
        grasp("lateral_pinch", "flat", f"{FEIX}: Lateral; {CUTKOSKY}: lateral pinch", "intermediate",
              hand(ff=(0.0, 1.0, 1.2), mf=CURLED, rf=CURLED, lf=LF_CURLED, th=(0.0, 0.3, 0.0, 0.0, 0.0)),
              hand(ff=(0.0, 1.0, 1.2), mf=CURLED, rf=CURLED, lf=LF_CURLED, th=(0.2, 0.5, 0.0, 0.3, 0.5)),
              (-1.0, 0.0, 0.0), ["flat_slide_to_edge"],
              "Key grip: the thumb pad presses the overhanging object against the side of the flexed index. "
              "Lifts: flat."),
        grasp("edge_pinch", "flat", f"{FEIX}: Parallel Extension, taken at the table edge (pre-grasp sliding, "
              "Kappler et al.)", "precision",
              # a flat hand: straight fingers; the thumb open beside the index knuckle and below the finger
              # pads, closed with its tip under the index-middle knuckles (finger IK on the hand)
              hand(ff=(0.0, 0.0, 0.0), mf=(0.0, 0.0, 0.0), rf=(0.0, 0.0, 0.0), lf=(0.0, 0.0, 0.0, 0.0),
                   th=(-0.754, 0.263, -0.209, 0.605, 0.334)),
              hand(ff=(0.0, 0.3, 0.2), mf=(0.0, 0.3, 0.2), rf=(0.0, 0.3, 0.2), lf=(0.0, 0.0, 0.3, 0.2),
                   th=(0.484, 0.734, -0.103, 0.698, 1.254)),
              (-1.0, 0.0, 0.0), ["flat_slide_to_edge"],
              "Flat hand on top of the overhang, the thumb swinging in under it below the knuckles; only the "
              "thumb squeezes, the palm and the fingers hold the object against it: the only lift for objects "
              "too thin to pinch on the table. Lifts: flat.", hand_approach="fingers", squeeze=("th",)),
        grasp("bimanual_side_squeeze", "heavy_box", "bimanual; outside the single-hand taxonomies of "
              f"{FEIX} and {CUTKOSKY} (method.md Part C item 10)", "power",
              hand(ff=(0.0, 0.1, 0.05), mf=(0.0, 0.1, 0.05), rf=(0.0, 0.1, 0.05), lf=(0.0, 0.0, 0.1, 0.05),
                   th=(0.0, 0.2, 0.0, 0.0, 0.0)),
              hand(ff=(0.0, 0.3, 0.2), mf=(0.0, 0.3, 0.2), rf=(0.0, 0.3, 0.2), lf=(0.0, 0.0, 0.3, 0.2),
                   th=(0.0, 0.3, 0.0, 0.1, 0.1)),
              (0.0, -1.0, 0.0), ["heavy_box_slide_to_body"],
              "Two flat hands squeeze opposite side faces (this hand on +y, the other mirrored on -y) and lift "
              "by friction. Lifts: heavy_box.", bimanual=True),
        grasp("bimanual_underside_lift", "heavy_box", "bimanual; outside the single-hand taxonomies of "
              f"{FEIX} and {CUTKOSKY} (method.md Part C item 10)", "power",
              hand(ff=(0.0, 0.0, 0.0), mf=(0.0, 0.0, 0.0), rf=(0.0, 0.0, 0.0), lf=(0.0, 0.0, 0.0, 0.0),
                   th=(0.0, 0.3, 0.0, 0.0, 0.0)),
              hand(ff=(0.0, 0.6, 0.5), mf=(0.0, 0.6, 0.5), rf=(0.0, 0.6, 0.5), lf=(0.0, 0.0, 0.6, 0.5),
                   th=(0.0, 0.5, 0.0, 0.2, 0.2)),
              (0.0, 0.0, 1.0), ["heavy_box_slide_to_edge"],
              "Both hands palm up under the overhanging part, fingers curling round the far edge. Lifts: heavy_box.",
              bimanual=True),
    ]


def canonical_texts() -> dict[Path, str]:
    """Relative path -> canonical text, iterated to a fixed point (unit vectors re-normalise)."""
    texts = {}
    for kind, record in build():
        entry = make_entry(kind, record)
        for _ in range(5):
            again = parse_entry_text(entry.yaml_text, source="<generated>")
            if again.yaml_text == entry.yaml_text:
                break
            entry = again
        else:
            raise SystemExit(f"{entry.label}: canonical text does not settle")
        texts[Path(entry.category) / entry.file_name] = entry.yaml_text
    return texts


def main(argv: list[str]) -> int:
    check = "--check" in argv
    args = [a for a in argv if a != "--check"]
    out = Path(args[0]) if args else ROOT / "templates"
    texts = canonical_texts()
    stale = []
    for rel, text in sorted(texts.items()):
        path = out / rel
        if path.exists() and path.read_text(encoding="utf-8") == text:
            continue
        stale.append(rel)
        if not check:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8", newline="\n")
    extra = sorted(p.relative_to(out) for p in out.rglob("*.yaml") if p.relative_to(out) not in texts) if out.is_dir() else []
    for rel in stale:
        print(f"{'stale' if check else 'wrote'}: {out / rel}", file=sys.stderr)
    for rel in extra:
        print(f"not generated (remove or add to the script): {out / rel}", file=sys.stderr)
    print(f"{len(texts)} entries, {len(stale)} {'stale' if check else 'written'}", file=sys.stderr)
    return 1 if check and (stale or extra) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
