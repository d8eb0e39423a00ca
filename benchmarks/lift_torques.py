"""How hard the lift test's hand joints work: on every simulated lift of ``bench_grasp.py``, the
largest motor torque of the held joints (those the squeeze leaves at their grasp value: the digits
outside ``grasp.squeeze``, the wrist, and the joints a grasp type opens and closes alike, such as
most abductions) as a fraction of their torque bound, and how many lifts drive one of them to its
bound. Run by hand, it takes bench_grasp's arguments:

    python benchmarks/lift_torques.py [--only NAME] [--max-level N]

Why it exists: a hand whose held joints are frozen (rigid links instead of joints under motors)
steps 40-60% faster, which tempted a cheaper lift test. The held digits touch the object (6 in 10
within 2 mm at the start), and the held joints' motors reach their bounds in most lifts of the
heavier objects, passing lifts included: frozen, they would carry loads the hand's motors cannot.
Its output per object, then in all (stdout; bench_grasp's own lines go to stderr): lifts, lifts
that held, lifts with a held joint at its bound, those of them that held, and the median over lifts
of the largest held-joint torque (fraction of its bound).
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_grasp  # noqa: E402

from pregrasp_cli.phases import grasp_lift  # noqa: E402
from pregrasp_cli.sim.dynamics import DynamicsMixin  # noqa: E402

SATURATED = 0.99  # a motor torque at this fraction of its bound or more counts as at the bound


def held_joints(path) -> set[str]:
    """Hand joints that the lift's squeeze holds at the grasp configuration."""
    return {n for n, q in path.squeeze.items() if abs(q - path.hand_joints[n]) < 1e-9}


class Probe:
    """Watches the motors of the hand of the lift running now (set by :meth:`start`)."""

    def __init__(self):
        self.lift = None
        self.rows = defaultdict(list)  # object -> [(passed, max held ratio, held saturated)]

    def start(self, path, finger_torque: float) -> None:
        held = held_joints(path)
        self.lift = {"held": held, "bounds": grasp_lift.torque_bounds(held, finger_torque), "max": 0.0,
                     "saturated": False, "hand": None}

    def after_step(self, world) -> None:
        lift = self.lift
        if lift is None:
            return
        p = world._p
        if lift["hand"] is None:  # the lift's hand: the one body that is no object and no fixture
            fixed = {world.table, world.floor, world.pedestal, world.robot, *world.objects}
            ids = [p.getBodyUniqueId(i) for i in range(p.getNumBodies())]
            hand = next((b for b in ids if b not in fixed), None)
            if hand is None:
                return
            names = {p.getJointInfo(hand, j)[1].decode(): j for j in range(p.getNumJoints(hand))}
            lift["hand"] = (hand, {n: names[n] for n in lift["held"] if n in names})
        hand, joints = lift["hand"]
        for name, j in joints.items():
            ratio = abs(p.getJointState(hand, j)[3]) / lift["bounds"][name]
            lift["max"] = max(lift["max"], ratio)
            lift["saturated"] |= ratio >= SATURATED

    def finish(self, name: str, passed: bool) -> None:
        self.rows[name].append((passed, self.lift["max"], self.lift["saturated"]))
        self.lift = None


def main(argv=None) -> int:
    probe = Probe()
    free_lift_once, step = grasp_lift.free_lift_once, DynamicsMixin.step

    def watched_lift(world, obj, object_pose, path, **kw):
        probe.start(path, kw.get("finger_torque", grasp_lift.FINGER_TORQUE))
        result = free_lift_once(world, obj, object_pose, path, **kw)
        probe.finish(obj.name, result.passed)
        return result

    def watched_step(self, n: int = 1) -> None:
        for _ in range(int(n)):
            step(self, 1)
            probe.after_step(self)

    grasp_lift.free_lift_once, DynamicsMixin.step = watched_lift, watched_step
    try:
        bench_grasp.main(argv)
    finally:
        grasp_lift.free_lift_once, DynamicsMixin.step = free_lift_once, step
    print(f"{'object':13s} {'lifts':>5s} {'held':>5s} {'at bound':>8s} {'held, at bound':>14s} {'median max':>10s}")
    every = []
    for name, rows in [*probe.rows.items(), ("all", None)]:
        rows = every if rows is None else rows
        if rows is not every:
            every.extend(rows)
        ratios = sorted(r[1] for r in rows)
        median = ratios[len(ratios) // 2] if ratios else float("nan")
        print(f"{name:13s} {len(rows):5d} {sum(r[0] for r in rows):5d} {sum(r[2] for r in rows):8d} "
              f"{sum(r[0] and r[2] for r in rows):14d} {median:10.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
