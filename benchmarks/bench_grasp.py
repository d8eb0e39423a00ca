"""Benchmark of phase 4: per-trial grasp time (median) and successes on the 8 test objects.

Objects are placed directly at final-region poses (until slide plans are available):
    python benchmarks/bench_grasp.py [--max-level N] [--direct]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from pregrasp_cli import assets, constants
from pregrasp_cli.phases.context import make_trial, open_world
from pregrasp_cli.phases.grasp import direct_grasp, grasp_phase
from pregrasp_cli.store import TemplateStore

#: object -> (category, [(x, y, yaw)] in its final region); the flat ones overhang the near edge (x = 0.15).
POSES = {
    "cd": ("flat", [(0.15 + 0.06 - 0.042, -0.2, 0.0), (0.17, -0.3, 0.5)]),
    "ruler": ("flat", [(0.155, -0.2, 1.5708), (0.16, -0.1, 1.4)]),
    "stapler": ("light_box", [(0.4, -0.2, 0.0), (0.45, -0.1, 0.8)]),
    "baseball_bat": ("light_box", [(0.45, -0.2, 1.5708)]),
    "dictionary": ("heavy_box", [(0.35, -0.1, 0.0)]),
    "food_box": ("heavy_box", [(0.35, -0.2, 0.3)]),
    "cookie_tin": ("cylinder", [(0.45, -0.2, 0.0)]),
    "water_jug": ("cylinder", [(0.45, -0.1, 0.0)]),
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-level", type=int, default=2)
    ap.add_argument("--direct", action="store_true", help="direct baseline on flat objects mid-table")
    ap.add_argument("--time-cap", type=float, default=20.0)
    args = ap.parse_args(argv)
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    times, ok, n = [], 0, 0
    with TemplateStore.open() as store:
        for name, (category, poses) in POSES.items():
            if args.direct and category != "flat":
                continue
            trial = make_trial(assets.load_object(constants.BUNDLED_OBJECTS / f"{name}.obj"), scene)
            with open_world(trial) as world:
                for x, y, yaw in ([(0.5, -0.2, 0.0)] if args.direct else poses):
                    pose = assets.object_pose_on_table(trial.obj, scene, x, y, yaw)
                    t0 = time.perf_counter()
                    if args.direct:
                        sec = direct_grasp(world, store, trial, pose, time_cap=args.time_cap,
                                           max_level=args.max_level)
                    else:
                        sec = grasp_phase(world, store, trial, pose, category=category, max_level=args.max_level)
                    dt = time.perf_counter() - t0
                    times.append(dt)
                    n += 1
                    ok += bool(sec["success"])
                    print(f"{name:13s} ({x:.3f},{y:.3f},{yaw:.2f}) {dt:7.2f} s success={sec['success']} "
                          f"type={sec.get('grasp_type')} {sec['reason']}", file=sys.stderr)
    print(f"trials {n}, successes {ok}, median grasp time {statistics.median(times):.2f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
