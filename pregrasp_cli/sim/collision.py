"""Collision-checker factory for motion planning on a :class:`~pregrasp_cli.sim.world.World`.

As ``get_collision_fn`` in pybullet-planning: :meth:`CollisionMixin.collision_fn` does the set-up
once (joint indices, couplings, which self-collision pairs can change, an attached body's grasp
transform) and returns a fast closure ``collision(q) -> bool`` over a vector of joint values. The
closure calls pybullet directly with the World's client id (the ``BulletClient`` wrapper costs
about 60 us per call) and leaves the robot (and an attached body) at ``q``: wrap planning in
``world.saved()`` or put the robot back afterwards.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence

import numpy as np
import pybullet

from pregrasp_cli import constants
from pregrasp_cli.errors import InputError


def fresh_depth(body_a: int, link_a: int, body_b: int, link_b: int, cid: int) -> float:
    """The deepest penetration (m, negative) between two links now, by a fresh closest-points query;
    0.0 when they do not penetrate.

    ``performCollisionDetection`` keeps a persistent contact manifold per pair and, after the robot is
    set to a far configuration, can report the old points refreshed to the new poses: measured, a
    palm and a little finger touching (0.1 mm) reported 13 mm of penetration once the finger was
    straightened, while the links lay 6.5 mm apart. A penetration it reports is confirmed here.
    """
    rows = pybullet.getClosestPoints(body_a, body_b, 0.0, linkIndexA=link_a, linkIndexB=link_b, physicsClientId=cid)
    return min((r[8] for r in rows), default=0.0)


class CollisionMixin:
    """Collision checking of robot configurations (uses the World's ``_p``, ``robot``, joints, links)."""

    @property
    def driven_joint_names(self) -> tuple[str, ...]:
        """``joint_names`` less the joints a coupling makes follow another: the ones a check or a
        planner sets (:meth:`collision_fn` moves the followers with them)."""
        followers = {c.joint for c in self._couplings}
        return tuple(n for n in self.joint_names if n not in followers)

    def _moving_joints_of_links(self, joint_idx: Iterable[int]) -> dict[int, frozenset[int]]:
        """Robot link -> the joints among ``joint_idx`` on its chain to the base (a link's own joint included)."""
        wanted = set(joint_idx)
        out: dict[int, frozenset[int]] = {-1: frozenset()}
        for link in range(self._p.getNumJoints(self.robot)):
            chain, k = set(), link
            while k >= 0:
                if k in wanted:  # joint k moves link k (pybullet: joint index == child link index)
                    chain.add(k)
                k = self._parent[k]
            out[link] = frozenset(chain)
        return out

    def link_distances(self, body_a: int, body_b: int, max_distance: float) -> dict[str, float]:
        """Link name of ``body_a`` -> its smallest signed distance (m) to ``body_b``, for the links
        within ``max_distance``: the distances of :meth:`World.closest_points` without building a
        Contact per row (a whole-robot query returns a dozen rows; grasp sampling makes 50 000)."""
        best: dict[int, float] = {}
        for row in self._p.getClosestPoints(body_a, body_b, float(max_distance)):
            if row[8] < best.get(row[3], np.inf):
                best[row[3]] = row[8]
        out: dict[str, float] = {}
        for k, d in best.items():  # links without a name share "?": keep their smallest
            name = self.link_name(body_a, k)
            out[name] = min(float(d), out.get(name, np.inf))
        return out

    def collision_fn(self, joint_names: Sequence[str], *, attached: tuple[int, str | int] | None = None,
                     ignore_bodies: Iterable[int] = (), tol: float = constants.MAX_PENETRATION,
                     body_tol: Mapping[int, float] | None = None,
                     self_collisions: bool = True) -> Callable[[np.ndarray], bool]:
        """A closure ``collision(q) -> bool``: True if the robot at ``q`` collides.

        Parameters
        ----------
        joint_names : sequence of str
            The joints that ``q : (len(joint_names),) float`` sets, in order. Joints coupled to one
            of them (``HandSpec.couplings``) follow; every other joint stays where it is now.
        attached : (body, link) or None
            A body rigidly held by robot link ``link`` (name or index): it moves with the link,
            keeping its current pose relative to it, and is checked against everything but the
            robot (it touches the hand by design) and ``ignore_bodies``.
        ignore_bodies : iterable of int
            Bodies never checked (e.g. an object the fingers are allowed to touch).
        tol : float
            m: a penetration deeper than this is a collision (contacts within ``tol`` are not).
        body_tol : mapping body -> float, optional
            Per-body tolerance overriding ``tol`` (for the robot and for the attached body alike).
        self_collisions : bool
            Check pairs of robot links. Pairs whose relative pose ``joint_names`` cannot change (e.g.
            two fingers while only the arm moves) are never checked, nor pairs the World disabled
            (touching at the zero configuration) or parent-child pairs.

        Checked: the robot against the table, the pedestal, the floor and every object, and
        itself; the attached body against all of those except the robot.
        """
        p, robot, cid = self._p, self.robot, self.client_id
        names = tuple(joint_names)
        if not names:
            raise InputError("no joints to check", field="joint_names")
        idx = [self._index(n, "joint_names") for n in names]
        pos_of = {n: k for k, n in enumerate(names)}
        followers = [(self._index(c.joint), pos_of[c.master], float(c.ratio), float(c.offset))
                     for c in self._couplings if c.master in pos_of and c.joint not in pos_of]
        all_idx = idx + [f[0] for f in followers]
        ignore = {int(b) for b in ignore_bodies}
        tols = {int(b): float(v) for b, v in (body_tol or {}).items()}
        default_tol = float(tol)

        moving = self._moving_joints_of_links(all_idx)
        skip_pairs = set(self.disabled_pairs)
        links = list(moving)
        for a in links:
            for b in links:
                if a < b and (moving[a] == moving[b] or self._parent.get(b) == a):
                    skip_pairs.add((a, b))

        held = None
        if attached is not None:
            body, link = int(attached[0]), self.link_id(attached[1])
            if body not in self.objects and body not in (self.table, self.floor, self.pedestal):
                raise InputError(f"unknown body {body}", field="attached")
            ls = p.getLinkState(robot, link, computeForwardKinematics=1)
            obj_pos, obj_orn = p.getBasePositionAndOrientation(body)
            inv_pos, inv_orn = pybullet.invertTransform(ls[4], ls[5])
            rel = pybullet.multiplyTransforms(inv_pos, inv_orn, obj_pos, obj_orn)
            held = (body, link, rel[0], rel[1])

        reset = pybullet.resetJointStatesMultiDof
        detect = pybullet.performCollisionDetection
        contacts = pybullet.getContactPoints
        link_state = pybullet.getLinkState
        multiply = pybullet.multiplyTransforms
        reset_base = pybullet.resetBasePositionAndOrientation

        def penetrates(rows, own: int) -> bool:
            for r in rows:
                other = r[2]
                if other in ignore:
                    continue
                if other == own:
                    if own != robot or not self_collisions:
                        continue
                    pair = (r[3], r[4]) if r[3] < r[4] else (r[4], r[3])
                    if pair in skip_pairs:
                        continue
                limit = -tols.get(other if other != robot else own, default_tol)
                if r[8] < limit and fresh_depth(r[1], r[3], other, r[4], cid) < limit:
                    return True
            return False

        def collision(q: np.ndarray) -> bool:
            values = [[float(v)] for v in q]
            values.extend([[ratio * values[m][0] + offset] for _, m, ratio, offset in followers])
            reset(robot, all_idx, values, physicsClientId=cid)
            if held is not None:
                body, link, rel_pos, rel_orn = held
                ls = link_state(robot, link, computeForwardKinematics=1, physicsClientId=cid)
                pos, orn = multiply(ls[4], ls[5], rel_pos, rel_orn)
                reset_base(body, pos, orn, physicsClientId=cid)
            detect(physicsClientId=cid)
            if penetrates(contacts(bodyA=robot, physicsClientId=cid), robot):
                return True
            if held is not None:
                rows = [r for r in contacts(bodyA=held[0], physicsClientId=cid) if r[2] != robot]
                if penetrates(rows, held[0]):
                    return True
            return False

        return collision


__all__ = ["CollisionMixin", "fresh_depth"]
