"""Which adapted configurations and targets a slide tries first (slide phase, method.md A8).

:func:`candidate_ranks` checks each adapted contact configuration kinematically towards its F, so that
``slide_plan`` simulates the promising ones first and at most ``slide.MAX_CANDIDATES`` of them:
no finger contact, or a hand too deep in the object, is worst; a side push that would have to pull
or a push that would tip the object over (:func:`slide_region.tip_ratio` above :data:`TIP_RATIO`)
comes next; a side push far off the way to F after the rest. ``slide._slide`` orders the targets of
one configuration with the same measures (:func:`cosine`, :func:`push_height`, the two cosine bounds).
"""

from __future__ import annotations

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.geometry import pose_to_matrix, transform_points
from pregrasp_cli.model import Pose
from pregrasp_cli.phases import slide_physics as sp
from pregrasp_cli.phases import slide_region as sr
from pregrasp_cli.phases.slide_start import finger_links, lower_onto_top

PUSH_COS = 0.7  # a side push tries targets within about 45 deg of its push direction first
PULL_COS = -0.2  # ... and none more than about 100 deg away from it
TIP_RATIO = 0.8  # a push whose tipping ratio (slide_region.tip_ratio) exceeds this comes after all others


def push_height(verts, touching: dict, side: bool) -> float:
    """Height (m) above the object's lowest point at which the hand drags it: the top, or the side contacts'."""
    z0 = float(np.min(verts[:, 2]))
    if not side or not touching:
        return float(np.max(verts[:, 2])) - z0
    return float(np.mean([c.position[2] for c in touching.values()])) - z0


def rank_candidates(world, manips: list, mesh, mass: float, pose_initial: Pose, joint_states: list,
                    friction: float | None = None, first: int | None = None) -> list[int]:
    """Indices of the contact configurations ``joint_states`` in the order to try them (:func:`candidate_ranks`).

    With ``first``, only the first ``first`` indices of the order are wanted: ranking stops once that
    many configurations have rank 0 (ties keep the given order, so no later one could come before
    them), and the rest are left out.
    """
    ranks = candidate_ranks(world, manips, mesh, mass, pose_initial, joint_states, friction, enough=first)
    order = sorted(range(len(ranks)), key=lambda i: ranks[i])
    kept = [i for i in order if ranks[i] < 3]
    return kept or order[:1]


def candidate_ranks(world, manips: list, mesh, mass: float, pose_initial: Pose, joint_states: list,
                    friction: float | None = None, enough: int | None = None) -> list[int]:
    """Rank 0 (best) .. 3 of each contact configuration in ``joint_states`` (JointState each), in order;
    with ``enough``, only up to the one that makes ``enough`` of rank 0 (a shorter list).

    Each configuration is checked kinematically towards the nearest point of its F (from the
    ``manips``): no finger contact is worst (rank 3, left out unless every one has it), and so is a
    hand penetrating the object deeper than ``constants.CONTACT_END_TOLERANCE`` (adapt's "collides at
    the start pose"): the arm trajectory home -> slide refuses that goal, so a slide from it can never
    become a plan (the water jug's lid press, a middle finger 13 mm inside the handle's root); a side
    push whose contacts face towards F (it would have to pull) or a push that would tip the object
    (:func:`slide_region.tip_ratio` above :data:`TIP_RATIO`: a tall object pressed on top) is rank 2;
    a side push more than about 45 deg off the way to F rank 1; the rest rank 0. Ties keep the given
    (adapt's) order.

    ``world`` is cleared first (:meth:`World.clear`, the robot kept: a reload costs 30 ms), not reset:
    it is only queried here (closest points, IK), and a query depends on the bodies' poses alone.
    """
    world.clear()
    T0 = pose_to_matrix(pose_initial)
    body = world.add_object(mesh, mass, T0, friction=friction, visual=False)
    links = finger_links(world)
    verts = transform_points(T0, mesh.vertices)
    c0 = transform_points(T0, np.asarray(mesh.centroid, float)[None])[0]
    mu_t = float(world.scene.friction.object_table)
    ranks = []
    for manip, joints in zip(manips, joint_states):
        if enough is not None and ranks.count(0) >= enough:
            break
        world.set_joints(joints)
        touching = world.link_contacts(links, body)
        if not touching and lower_onto_top(world, body, links) is not None:  # a hovering press (see _slide)
            touching = world.link_contacts(links, body)
        deepest = min((c.distance for c in world.closest_points(world.robot, body, 0.0)), default=0.0)
        if not touching or deepest < -constants.CONTACT_END_TOLERANCE:
            ranks.append(3)
            continue
        press = sp.press_direction([c.normal for c in touching.values()])
        region = sr.final_region(manip, world.scene, verts, least=False)
        d = sr.nearest_point(region["polygon"], c0[:2]) - c0[:2]
        if len(region["polygon"]) < 3 or np.linalg.norm(d) < 1e-3:
            ranks.append(0)
            continue
        side = press[2] > -0.5
        cos = cosine(d, press[:2]) if side else 1.0
        tip = sr.tip_ratio(verts, c0, d, push_height(verts, touching, side), mu_t) > TIP_RATIO
        ranks.append(2 if (cos < PULL_COS or tip) else 1 if cos < PUSH_COS else 0)
    return ranks


def cosine(u, v) -> float:
    """Cosine of the angle between the vectors ``u`` and ``v`` (0 when either is zero)."""
    return float(np.dot(u, v) / max(np.linalg.norm(u) * np.linalg.norm(v), 1e-12))
