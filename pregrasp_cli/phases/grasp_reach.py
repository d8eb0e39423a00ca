"""A cheap, exact necessary condition for arm IK: which flange poses an SRS arm cannot reach.

A 7-DoF arm with a spherical shoulder (joints 1-3 meet at the shoulder point ``S``), an elbow
(joint 4) and a spherical wrist (joints 5-7 meet at the wrist point ``W``), as the KUKA iiwa of the
default scene, puts its wrist point a fixed distance ``d`` back along the flange axis:
``W = F - d * z_F``. With the upper arm ``a`` = |SE| and the forearm ``b`` = |EW| the elbow angle
alone sets |SW| (law of cosines), so the joint-4 limits bound |SW| to ``[r_min, r_max]``. The elbow
lies on the circle of radius ``r`` about the line SW (the swivel circle); joint 2 bounds the angle
between the upper arm and joint 1's axis and joint 6 the angle between the forearm and the flange
axis, and each is a test whether SOME elbow on that circle satisfies it (both tests are necessary,
not sufficient: they are checked separately).

A flange pose failing any test by more than the IK tolerances cannot be solved by any IK, so a
sampler may skip the solver for it (the answer is the same, only cheaper: 1-2 us against the
solver's milliseconds). :meth:`ArmReach.of_world` measures the structure by forward kinematics on a
few seeded configurations and returns ``None`` for an arm that is not of this kind (then nothing is
filtered).

:func:`free_approach_start` picks the configuration a grasp's approach starts from for the arm planner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pregrasp_cli import constants

#: Extra slack (m) on every test beyond the IK tolerances.
REACH_SLACK = 0.002
#: Configurations probed to confirm the arm's structure, and how exactly it must hold (m, rad).
PROBES = 6
STRUCTURE_TOL = 1e-5


@dataclass(frozen=True)
class ArmReach:
    """The SRS arm's dimensions (m), limits (rad) and joint axes, world frame."""

    shoulder: np.ndarray  # (3,) S
    axis1: np.ndarray  # (3,) unit axis of joint 1 (through S)
    upper: float  # a = |SE|
    fore: float  # b = |EW|
    wrist: float  # d: W = F - d * z_F
    r_min: float
    r_max: float
    max2: float  # largest |q2| (rad): angle of the upper arm from axis1
    max6: float  # largest |q6| (rad): angle of the flange axis from the forearm
    slack: float  # m

    @staticmethod
    def of_world(world) -> ArmReach | None:
        """The structure of ``world``'s arm, or None when it is not a spherical-shoulder,
        spherical-wrist 7-DoF arm whose link frames sit on the joint centres (the arm joints are
        put back as they were)."""
        arm = list(world.arm_joint_names)
        if len(arm) != 7:
            return None
        names = {i: n for n, i in world.link_index.items()}
        links = [names[world.joint_index[n]] for n in arm]
        limits = world.joint_limits(arm)
        keep = world.get_joints(arm)
        rng = np.random.default_rng(0)
        rows = []
        try:
            for k in range(PROBES):
                q = np.zeros(7) if k == 0 else rng.uniform(limits[:, 0], limits[:, 1])
                world.set_joints(dict(zip(arm, q.tolist())))
                rows.append((q, [world.link_pose(n) for n in links] + [world.link_pose(world.flange)]))
        finally:
            world.set_joints(keep)
        S = [T[1][:3, 3] for _, T in rows]
        E = [T[3][:3, 3] for _, T in rows]
        W = [T[5][:3, 3] for _, T in rows]
        F = [(T[7][:3, 3], T[7][:3, :3]) for _, T in rows]  # the flange the samplers test (world.flange)
        a = float(np.linalg.norm(E[0] - S[0]))
        b = float(np.linalg.norm(W[0] - E[0]))
        v = F[0][1].T @ (F[0][0] - W[0])
        d = float(np.linalg.norm(v))
        axis1 = rows[0][1][0][:3, 2]
        tol = STRUCTURE_TOL
        ok = d > 0 and np.allclose(v / d, (0.0, 0.0, 1.0), atol=tol)
        for (q, T), s, e, w, (f, R) in zip(rows, S, E, W, F):
            ok = ok and np.allclose(s, S[0], atol=tol) and np.allclose(T[0][:3, 2], axis1, atol=tol)
            ok = ok and abs(np.linalg.norm(e - s) - a) < tol and abs(np.linalg.norm(w - e) - b) < tol
            ok = ok and np.allclose(R.T @ (f - w), v, atol=tol)
            ok = ok and abs(_angle(e - s, axis1) - abs(q[1])) < 1e-4
            ok = ok and abs(_angle(f - w, w - e) - abs(q[5])) < 1e-4
            ok = ok and abs(_angle(e - s, w - e) - abs(q[3])) < 1e-4
        if not ok:
            return None
        lo4, hi4 = limits[3]
        far = max(abs(lo4), abs(hi4))  # the most bent elbow
        near = 0.0 if lo4 <= 0.0 <= hi4 else min(abs(lo4), abs(hi4))
        r = lambda t: float(np.sqrt(a * a + b * b + 2 * a * b * np.cos(min(t, np.pi))))  # noqa: E731
        slack = constants.IK_POSITION_TOLERANCE + d * constants.IK_ORIENTATION_TOLERANCE + REACH_SLACK
        return ArmReach(S[0].copy(), axis1 / np.linalg.norm(axis1), a, b, d, r(far), r(near),
                        float(max(abs(limits[1][0]), abs(limits[1][1]))),
                        float(max(abs(limits[5][0]), abs(limits[5][1]))), slack)

    def reachable(self, T_flange: np.ndarray) -> bool:
        """False only when no arm configuration puts the flange within the IK tolerances of
        ``T_flange`` (4, 4)."""
        z = T_flange[:3, 2]
        w = T_flange[:3, 3] - self.wrist * z
        sw = w - self.shoulder
        dist = float(np.linalg.norm(sw))
        if not self.r_min - self.slack <= dist <= self.r_max + self.slack:
            return False
        if dist < 1e-9:
            return True
        n = sw / dist
        a, b = self.upper, self.fore
        # The swivel circle: centre S + x n, radius r, with x = (a^2 - b^2 + D^2) / 2D for |SW| = D.
        # An IK solution may put the wrist anywhere within the slack of w, so D spans
        # [dist - slack, dist + slack]; near a stretched arm r changes fast with D (9 mm of D take r
        # from 61 mm to 0), so both tests bound their maximum over that window, not at D = dist:
        # x and y = D - x over the window's ends (and their turning points), r by the smallest |x|.
        lo, hi = max(dist - self.slack, 1e-9), dist + self.slack
        ds = [lo, hi] + [t for t in (np.sqrt(abs(a * a - b * b)),) if lo < t < hi]
        xs = [float(np.clip((a * a - b * b + t * t) / (2 * t), -a, a)) for t in ds]
        ys = [t - x for t, x in zip(ds, xs)]
        x_near = 0.0 if min(xs) <= 0.0 <= max(xs) else min(abs(v) for v in xs)
        r = float(np.sqrt(max(a * a - x_near * x_near, 0.0)))
        # joint 2: some elbow with angle(E - S, axis1) <= max2  <=>  max over the circle of
        # (E - S) . axis1 >= a cos(max2); (E - S) = x n + r (circle), the max is x n.axis1 + r |axis1 perp n|
        u = self.axis1
        c2 = float(n @ u)
        best2 = max(x * c2 for x in xs) + r * float(np.linalg.norm(u - c2 * n))
        # joint 6: angle(W - E, z) <= max6; W - E = y n - r (circle)
        c6 = float(n @ z)
        best6 = max(y * c6 for y in ys) + r * float(np.linalg.norm(z - c6 * n))
        # rad of slack on each angle: the IK's orientation error, and how far n turns within the slack
        tol = self.slack / min(a, b) + self.slack / lo + constants.IK_ORIENTATION_TOLERANCE
        return (best2 >= a * np.cos(min(self.max2 + tol, np.pi)) - self.slack
                and best6 >= b * np.cos(min(self.max6 + tol, np.pi)) - self.slack)


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    c = float(u @ v) / (float(np.linalg.norm(u)) * float(np.linalg.norm(v)))
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def free_approach_start(world, joints_open, first, later, back):
    """The grasp's approach start for the arm planner: ``first`` (the start pose's arm and open hand),
    or else the first of ``later`` (the arm's configurations along the approach, with ``joints_open``)
    that passes the check of the planner's approach (``phases/trajectory.py``: nothing deeper than
    ``MAX_PENETRATION``, the table half that); None when none does. The sampler checks only the hand at
    its start pose: an arm folded onto its own wrist there (Table 2's dictionary 15: link 5 14 mm into
    link 7) made the planner's approach fail. ``first``, ``back`` and the result are JointStates; the robot is
    put back at ``back``."""
    names = world.driven_joint_names
    tol = constants.MAX_PENETRATION
    collide = world.collision_fn(names, tol=tol, body_tol={world.table: constants.TABLE_MARGIN * tol})
    try:
        for k, q in enumerate([first, *later]):
            if k:
                world.set_joints(joints_open)
            world.set_joints(q)
            if not collide(np.array(world.get_joints(names).positions)):
                return first if k == 0 else world.get_joints()
        return None
    finally:
        world.set_joints(back)
