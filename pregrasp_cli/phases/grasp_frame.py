"""Grasp frames of the grasp-type templates (method.md A9): where a template holds an object.

A template's grasp frame lives in the palm-link frame: a grasp centre (where the object's target
point goes), a closing axis from the thumb to the active fingertips and an approach axis.
``hand_approach: palm`` (wraps, pinches from above): the closing axis runs from the open thumb tip
to the open fingertips, the approach is the hand's palm normal made orthogonal to it, the centre
lies midway between thumb and fingers half-closed. ``hand_approach: fingers`` (the edge pinch):
the fingers point along the approach, thumb and fingers close across the palm normal, and the
centre lies between the closed thumb tip and the open finger pads above it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pregrasp_cli.geometry import invert
from pregrasp_cli.model import GraspType

# -- grasp frames of the templates -------------------------------------------------------

#: A digit whose tip moves more than this (m) from open to closed takes part in the grasp.
ACTIVE_MOTION = 0.015


@dataclass(frozen=True)
class GraspFrame:
    """Where a template holds an object, in the palm-link frame (metres, unit vectors).

    Attributes
    ----------
    centre : (3,) float
        Grasp centre: the object's target point sits here.
    closing : (3,) float
        Unit closing axis, thumb tip -> active fingertips.
    approach : (3,) float
        Unit approach axis, orthogonal to ``closing``.
    aperture : float
        Thumb-to-fingers distance at ``joints_open``.
    active : tuple of str
        Names of the digits taking part.
    reach : float
        ``hand_approach: fingers``: centre -> open fingertips along ``approach`` (m).
    heel : float
        ``hand_approach: fingers``: how far the origins of the links the thumb's joints move lie
        behind the centre along ``approach`` (m), open or closed.
    """

    centre: np.ndarray
    closing: np.ndarray
    approach: np.ndarray
    aperture: float
    active: tuple[str, ...]
    reach: float = 0.0
    heel: float = 0.0

    def rotation_to(self, closing_world: np.ndarray, approach_world: np.ndarray) -> np.ndarray:
        """(3, 3) palm rotation in the world mapping ``closing`` -> ``closing_world`` and
        ``approach`` -> ``approach_world`` (both (3,), made orthonormal, closing kept exact)."""
        c = np.asarray(closing_world, dtype=float)
        c = c / np.linalg.norm(c)
        a = np.asarray(approach_world, dtype=float)
        a = a - (a @ c) * c
        a = a / np.linalg.norm(a)
        world = np.column_stack((c, a, np.cross(c, a)))
        palm = np.column_stack((self.closing, self.approach, np.cross(self.closing, self.approach)))
        return world @ palm.T


def _in_palm(world, joints, links) -> list[np.ndarray]:
    """Origins (palm frame) of ``links`` (names) at ``joints``."""
    world.set_joints(joints)
    T_palm_world = invert(world.link_pose(world.hand.palm_link))
    return [(T_palm_world @ np.r_[world.link_pose(n)[:3, 3], 1.0])[:3] for n in links]


def _tips_in_palm(world, joints) -> dict[str, np.ndarray]:
    fingers = world.hand.fingers
    return dict(zip((f.name for f in fingers), _in_palm(world, joints, [f.tip_link for f in fingers])))


def _thumb_joints_in_palm(world, joints, thumb) -> list[np.ndarray]:
    """Origins (palm frame) of the links the thumb's joints move, at ``joints``."""
    return _in_palm(world, joints, [world.link_name(world.robot, world.joint_index[j]) for j in thumb.joints])


def grasp_frame(world, grasp: GraspType) -> GraspFrame:
    """The :class:`GraspFrame` of ``grasp`` on ``world``'s hand (the hand joints are left at ``joints_open``)."""
    hand = world.hand
    thumb = next(f.name for f in hand.fingers if f.role == "thumb")
    closed = _tips_in_palm(world, grasp.joints_closed)
    half_state = {n: 0.5 * (a + b) for n, a, b in zip(grasp.joints_open.names, grasp.joints_open.positions,
                                                       grasp.joints_closed.as_map().values())} \
        if grasp.joints_open.names == grasp.joints_closed.names else grasp.joints_closed
    half = _tips_in_palm(world, half_state)
    opened = _tips_in_palm(world, grasp.joints_open)
    moving = [f.name for f in hand.fingers if f.name != thumb
              and np.linalg.norm(closed[f.name] - opened[f.name]) > ACTIVE_MOTION]
    fingers = moving or [f.name for f in hand.fingers if f.name != thumb]
    f_open = np.mean([opened[n] for n in fingers], axis=0)
    f_half = np.mean([half[n] for n in fingers], axis=0)
    closing = f_open - opened[thumb]
    aperture = float(np.linalg.norm(closing))
    closing = closing / aperture
    if grasp.hand_approach == "fingers":
        # palm over the object, fingers along the approach, thumb below: thumb and fingers close
        # across the palm normal; the object is held between the closed thumb and the finger pads
        a = np.asarray(hand.finger_axis, dtype=float)
        a = a / np.linalg.norm(a)
        n = np.asarray(hand.approach_axis, dtype=float)
        n = n - (n @ a) * a
        n = n / np.linalg.norm(n)
        closing = n if closing @ n > 0 else -n
        aperture = float(abs((f_open - opened[thumb]) @ n))
        centre = closed[thumb] + 0.5 * ((f_open - closed[thumb]) @ closing) * closing
        spec = next(f for f in hand.fingers if f.name == thumb)
        links = [q for js in (grasp.joints_open, grasp.joints_closed) for q in _thumb_joints_in_palm(world, js, spec)]
        heel = max(float((centre - q) @ a) for q in links)
        world.set_joints(grasp.joints_open)
        return GraspFrame(centre, closing, a, aperture, (thumb, *fingers), float((f_open - centre) @ a), heel)
    a = np.asarray(hand.approach_axis, dtype=float)
    a = a - (a @ closing) * closing
    a = a / np.linalg.norm(a)
    centre = 0.5 * (half[thumb] + f_half)
    return GraspFrame(centre, closing, a, aperture, (thumb, *fingers))
