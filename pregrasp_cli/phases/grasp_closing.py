"""Finger closing of the grasp sampler (method.md A9; GraspIt's auto-grasp with breakaway).

:class:`FingerClosing` is mixed into :class:`~pregrasp_cli.phases.grasp_sampling.GraspSampler`:
each finger closes from the template's ``joints_open`` towards ``joints_closed`` in
``CLOSE_STEPS`` joint-space steps and stops at the object, the table or another finger.
"""

from __future__ import annotations

from pregrasp_cli import constants
from pregrasp_cli.model import GraspType

#: Joint-space steps of the finger-closing trajectory.
CLOSE_STEPS = 16
#: A link closer than this touches (method.md Part C item 3).
CONTACT_TOL = constants.CONTACT_DISTANCE
#: Halvings of a closing step that would push a finger into the object or the table.
BISECT_STEPS = 4


class FingerClosing:
    """Closing methods; the host class provides ``world``, ``finger_links`` and ``_link_distances`` /
    ``_distance`` (distances of links to the object and the table)."""

    def _finger_links(self) -> dict[str, list[str]]:
        """Finger name -> its links (children of its joints, and links fixed below them)."""
        w = self.world
        names = {i: n for n, i in w.link_index.items()}
        out = {}
        for f in w.hand.fingers:
            own = {w.joint_index[j] for j in f.joints}
            links = set(own)
            changed = True
            while changed:
                changed = False
                for child, parent in w._parent.items():
                    if parent in links and child not in links:
                        links.add(child)
                        changed = True
            out[f.name] = [names[i] for i in sorted(links)]
        return out

    def _close_fingers(self, grasp: GraspType) -> None:
        """Close each finger along open -> closed; a joint stops once a link at or below it touches.

        Joints of a finger are frozen from the base outwards: when a link touches the object, its
        own joint and every joint nearer the palm stop, the more distal ones keep closing
        (GraspIt-style breakaway), so that a finger wraps instead of stopping at its first touch.
        A step that would push any link of the finger into the object or the table is bisected and
        the finger stops there; a finger whose step ends in another finger or the palm is put back
        and stops.
        """
        w = self.world
        q_open, q_closed = grasp.joints_open.as_map(), grasp.joints_closed.as_map()
        slaves = {c.joint for c in w.hand.couplings}
        chains = {f.name: [j for j in f.joints if j not in slaves] for f in w.hand.fingers}
        frozen = {name: 0 for name in chains}  # number of frozen joints from the base
        link_of = {name: [self._links_below(j) for j in chain] for name, chain in chains.items()}
        # the fingers move and are measured together, one distance query a step: a link's distance depends
        # on its own pose alone, and a finger's pose on its own joints; one finger at a time when a coupling
        # ties a finger to another finger's joints (the three-digit hand's F2 spread follows F1's)
        finger_of = {j: f.name for f in w.hand.fingers for j in f.joints}
        crossed = any(finger_of.get(c.joint) != finger_of.get(c.master) for c in w.hand.couplings)
        for k in range(1, CLOSE_STEPS + 1):
            a = k / CLOSE_STEPS
            before, targets = {}, {}
            for name, chain in chains.items():  # every closing finger takes its step
                if frozen[name] >= len(chain):
                    continue
                free = chain[frozen[name]:]
                prev = dict(zip(free, w.get_joints(free).positions))
                before[name] = prev
                targets[name] = {j: q_open.get(j, prev[j]) + a * (q_closed.get(j, prev[j]) - q_open.get(j, prev[j]))
                                 for j in free}
            for group in ([[n] for n in targets] if crossed else [list(targets)] if targets else []):
                for name in group:
                    w.set_joints(targets[name])
                step_dist = self._link_distances([n for name in group for n in self.finger_links[name]], 0.05,
                                                 table=True)
                for name in group:
                    chain, prev, target = chains[name], before[name], targets[name]
                    free = list(target)
                    dist = {n: step_dist[n] for n in self.finger_links[name]}
                    if min(dist.values()) < -constants.MAX_PENETRATION:
                        # the step pushes a link into the object or the table: bisect it, then the finger stops
                        lo, hi = 0.0, 1.0
                        for _ in range(BISECT_STEPS):
                            mid = 0.5 * (lo + hi)
                            w.set_joints({j: prev[j] + mid * (target[j] - prev[j]) for j in free})
                            if self._distance(self.finger_links[name], 0.05, table=True) < -constants.MAX_PENETRATION:
                                hi = mid
                            else:
                                lo = mid
                        w.set_joints({j: prev[j] + lo * (target[j] - prev[j]) for j in free})
                        frozen[name] = len(chain)
                        continue
                    for i in range(frozen[name], len(chain)):  # nothing penetrates here: freeze at a touch
                        if min(dist[n] for n in link_of[name][i]) <= CONTACT_TOL:
                            frozen[name] = i + 1
                            break
            # a finger stops at another finger (or the palm), never through it: one check per step
            for name in self._self_hit_fingers(before):
                w.set_joints(before[name])
                frozen[name] = len(chains[name])

    def _self_hit(self, finger: str) -> bool:
        """True if a link of ``finger`` penetrates another robot link (a finger, the palm) deeper than
        ``MAX_PENETRATION`` (World.robot_collisions, other bodies excluded)."""
        return finger in self._self_hit_fingers([finger])

    def _self_hit_fingers(self, fingers) -> list[str]:
        """The fingers among ``fingers`` with a link in self-collision (one collision query)."""
        w = self.world
        if not fingers:
            return []
        others = [b for b in w.bodies() if b != w.robot]
        hit = {n for a, b, _ in w.robot_collisions(exclude=others) for n in (a, b)}
        return [f for f in fingers if hit & set(self.finger_links[f])]

    def _links_below(self, joint: str) -> list[str]:
        """Links moved by ``joint`` only up to the next free joint (its own segment and fixed children)."""
        w = self.world
        names = {i: n for n, i in w.link_index.items()}
        free = {w.joint_index[j] for j in w.hand_joint_names} - {w.joint_index[c.joint] for c in w.hand.couplings}
        start = w.joint_index[joint]
        links, todo = [start], [start]
        while todo:
            parent = todo.pop()
            for child, par in w._parent.items():
                if par == parent and child not in free:
                    links.append(child)
                    todo.append(child)
        return [names[i] for i in links]
