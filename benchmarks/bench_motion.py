"""Benchmark of the arm trajectories: median planning time per segment kind on the default scene.

Ten random reachable goals (seeded) for each kind, the kuka with the five-finger hand:
- ``home->pre-slide``: home to the palm facing down 8-15 cm above a random point of the placement
  region, random yaw;
- ``slide-end->grasp``: a 0.10 x 0.06 x 0.06 m box at that point; from the palm touching the box
  top to the palm origin 4-7 cm above it turned by 0.5-1.5 rad (the box is ``object_body``);
- ``grasp->lift``: the vertical 0.10 m lift from that grasp with the box held;
- ``around-pillar``: a harder query that needs the tree (the straight path is blocked): the palm
  0.18 m above the table on either side of a 0.5 m pillar, 10 seeds.

    python benchmarks/bench_motion.py [--goals 10] [--seed 0]
"""

from __future__ import annotations

import argparse
import statistics
import sys

import numpy as np
import trimesh

from pregrasp_cli import assets, constants, hands
from pregrasp_cli.geometry import make_transform
from pregrasp_cli.phases.trajectory import home_configuration, plan_lift, plan_segment
from pregrasp_cli.sim import World

BOX = (0.10, 0.06, 0.06)


def palm_target(world, home, xy, z, yaw, rng):
    """Arm joints putting the palm (home orientation turned by ``yaw`` about z) at (x, y, z), or None."""
    with world.saved():
        world.set_joints(home)
        T = world.link_pose(world.hand.palm_link)
        c, s = np.cos(yaw), np.sin(yaw)
        T = make_transform((xy[0], xy[1], z)) @ np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) \
            @ np.block([[T[:3, :3], np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]])
        ik = world.arm_ik(world.hand.palm_link, T, collision_free=True, max_tries=10, rng=rng)
    return ik.joints if ik.success else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--goals", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    rng = np.random.default_rng(args.seed)
    top = scene.table.height
    reg_c, reg_s = np.array(scene.placement.center), np.array(scene.placement.size)
    stats: dict[str, list] = {"home->pre-slide": [], "slide-end->grasp": [], "grasp->lift": [], "around-pillar": []}
    with World(scene, hands.load_hand(scene.robot.hand)) as world:
        home = home_configuration(world)
        box = world.add_object(trimesh.creation.box(BOX), 0.3, ((0.0, 0.0, -1.0), (0, 0, 0, 1)), name="box")
        done = draws = 0
        while done < args.goals and draws < 50 * args.goals:
            draws += 1
            xy = reg_c + (rng.random(2) - 0.5) * reg_s
            yaw = float(rng.uniform(-np.pi / 2, np.pi / 2))
            world.set_object_pose(box, ((0.0, 0.0, -1.0), (0, 0, 0, 1)))
            pre = palm_target(world, home, xy, top + BOX[2] + rng.uniform(0.08, 0.15), yaw, rng)
            world.set_object_pose(box, ((xy[0], xy[1], top + BOX[2] / 2), (0, 0, 0, 1)))
            end = palm_target(world, home, xy, top + BOX[2] + 0.021, yaw, rng)  # palm surface ~2 cm below its origin
            turn = float(rng.choice([-1, 1]) * rng.uniform(0.5, 1.5))
            grasp = palm_target(world, home, xy, top + BOX[2] + rng.uniform(0.04, 0.07), yaw + turn, rng)
            if pre is None or end is None or grasp is None:
                continue
            done += 1
            world.set_object_pose(box, ((0.0, 0.0, -1.0), (0, 0, 0, 1)))
            segs = [plan_segment(world, home, pre, seed=done, name="home->pre-slide", max_time=1.0)]
            world.set_object_pose(box, ((xy[0], xy[1], top + BOX[2] / 2), (0, 0, 0, 1)))
            segs.append(plan_segment(world, end, grasp, seed=done, name="slide-end->grasp", max_time=1.0,
                                     object_body=box))
            segs.append(plan_lift(world, grasp, seed=done, object_body=box))
            for seg in segs:
                stats[seg.name].append(seg)
                print(f"{seg.name:17s} goal {done:2d} success={seg.success} t={seg.time * 1e3:7.1f} ms "
                      f"iter={seg.iterations:4d} checks={seg.collision_checks:5d} waypoints={len(seg.waypoints):3d} "
                      f"length {seg.raw_length:.2f} -> {seg.smoothed_length:.2f} rad {seg.reason}", file=sys.stderr)
        world.set_object_pose(box, ((0.0, 0.0, -1.0), (0, 0, 0, 1)))
        pillar = world.add_object(trimesh.creation.box((0.08, 0.08, 0.5)), 1.0, ((0.55, -0.05, top + 0.25), (0, 0, 0, 1)))
        a = palm_target(world, home, (0.55, -0.30), top + 0.18, 0.0, rng)
        b = palm_target(world, home, (0.55, 0.20), top + 0.18, 0.0, rng)
        for k in range(args.goals if a is not None and b is not None else 0):
            seg = plan_segment(world, a, b, seed=k, name="around-pillar", max_time=1.0)
            stats[seg.name].append(seg)
            print(f"{seg.name:17s} seed {k:2d} success={seg.success} t={seg.time * 1e3:7.1f} ms iter={seg.iterations:4d} "
                  f"checks={seg.collision_checks:5d} waypoints={len(seg.waypoints):3d} "
                  f"length {seg.raw_length:.2f} -> {seg.smoothed_length:.2f} rad {seg.reason}", file=sys.stderr)
        world.remove_body(pillar)
    for name, segs in stats.items():
        if not segs:
            continue
        times = [s.time * 1e3 for s in segs]
        print(f"{name:17s} n={len(segs)} successes={sum(s.success for s in segs)} median {statistics.median(times):.1f} ms"
              f" max {max(times):.1f} ms median checks {statistics.median(s.collision_checks for s in segs):.0f}",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
