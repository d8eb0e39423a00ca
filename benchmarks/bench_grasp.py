"""Benchmark of phase 4: per-object successes, the median grasp time per trial (wall and this
process's CPU time, which a loaded machine inflates less) and the work (physics steps, simulation
resets, adapted samples and lift tests, which do not depend on the machine's load).

Objects are placed directly at poses inside their final regions (default scene, near edge at
x = 0.25 m): flat objects overhanging the edge by about a third (flat_slide_to_edge), heavy boxes
overhanging it by a third (heavy_box_slide_to_edge) and the cookie tin by 31% (cylinder_slide_to_edge),
light boxes and the water jug in the reach regions. ``--direct`` runs the context-free baseline on the flat objects in the middle of the table.

    python benchmarks/bench_grasp.py [--max-level N] [--direct] [--time-cap S] [--only NAME] [--scene S]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from pregrasp_cli import assets, constants
from pregrasp_cli.geometry import pose_to_matrix, resting_box
from pregrasp_cli.phases.context import make_trial, open_world
from pregrasp_cli.phases.grasp import direct_grasp, grasp_phase
from pregrasp_cli.store import TemplateStore

#: object -> (category, overhang fraction or None, [(x, y, yaw)]); with an overhang, x is replaced so that
#: that fraction of the object's x extent lies beyond the near edge.
POSES = {
    "cd": ("flat", 0.35, [(0.0, -0.2, 0.0), (0.0, -0.3, 0.5), (0.0, -0.45, 0.0)]),
    # across the edge or diagonal: lying along it, 35% of the ruler's 30 mm is 10.5 mm, below the 25 mm
    # that F asks for (slide_region.MIN_OVERHANG)
    "ruler": ("flat", 0.35, [(0.0, -0.2, 0.0), (0.0, -0.45, -0.6), (0.0, -0.3, 0.6)]),
    "stapler": ("light_box", None, [(0.50, -0.2, 0.0), (0.55, -0.1, 0.8), (0.45, -0.3, -0.4)]),
    "baseball_bat": ("light_box", None, [(0.55, -0.2, 1.5708), (0.50, -0.1, 1.3), (0.60, -0.25, 1.8)]),
    # heavy boxes across heavy_box_slide_to_edge (30-40% overhanging, y from -0.58 to -0.40), each with its
    # long side across the edge, along it, and between
    "dictionary": ("heavy_box", 0.33, [(0.0, -0.54, 0.0), (0.0, -0.47, 1.5708), (0.0, -0.42, 0.8)]),
    "food_box": ("heavy_box", 0.33, [(0.0, -0.54, 1.5708), (0.0, -0.47, 0.0), (0.0, -0.42, 0.8)]),
    # the tin is wider than any wrap opens: cylinder_slide_to_edge (25-38% overhanging, y -0.58 to -0.28)
    "cookie_tin": ("cylinder", 0.31, [(0.0, -0.52, 0.0), (0.0, -0.42, 0.0), (0.0, -0.32, 0.0)]),
    "water_jug": ("cylinder", None, [(0.55, -0.1, 0.0), (0.50, -0.2, 0.5), (0.60, -0.3, -0.3)]),
}


def near_edge(scene) -> float:
    """x (m, world) of the table's near edge."""
    return float(scene.table.center[0] - scene.table.size[0] / 2)


def place(obj, scene, x, y, yaw, overhang):
    """Pose on the table; with ``overhang``, x is moved so that fraction of the x extent overhangs."""
    pose = assets.object_pose_on_table(obj, scene, x, y, yaw)
    if overhang is None:
        return pose
    T_box, dims = resting_box(pose_to_matrix(pose), obj.mesh.vertices)
    lo = T_box[:3, 3] - 0.5 * abs(T_box[:3, :3]) @ dims
    hi = T_box[:3, 3] + 0.5 * abs(T_box[:3, :3]) @ dims
    shift = near_edge(scene) - overhang * (hi[0] - lo[0]) - lo[0]
    return assets.object_pose_on_table(obj, scene, x + shift, y, yaw)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-level", type=int, default=2)
    ap.add_argument("--direct", action="store_true", help="direct baseline on flat objects mid-table")
    ap.add_argument("--time-cap", type=float, default=20.0)
    ap.add_argument("--only", default=None)
    ap.add_argument("--scene", type=Path, default=constants.DEFAULT_SCENE)
    ap.add_argument("-v", "--verbose", action="store_true", help="each grasp type's reasons")
    args = ap.parse_args(argv)
    scene = assets.load_scene(args.scene)
    times, cpus, ok, n, work, counts = [], [], 0, 0, Counter(), Counter()
    # a fresh database seeded from templates/ (the user's database keeps whatever it was seeded with)
    with tempfile.TemporaryDirectory() as tmp, TemplateStore.open(Path(tmp) / "bench.sqlite", seed=True) as store:
        for name, (category, overhang, poses) in POSES.items():
            if (args.direct and category != "flat") or (args.only and name != args.only):
                continue
            trial = make_trial(assets.load_object(constants.BUNDLED_OBJECTS / f"{name}.obj"), scene)
            wins = 0
            with open_world(trial) as world:
                for x, y, yaw in ([(0.5, -0.2, 0.0)] if args.direct else poses):
                    pose = (assets.object_pose_on_table(trial.obj, scene, x, y, yaw) if args.direct
                            else place(trial.obj, scene, x, y, yaw, overhang))
                    t0, c0 = time.perf_counter(), time.process_time()
                    if args.direct:
                        sec = direct_grasp(world, store, trial, pose, time_cap=args.time_cap,
                                           max_level=args.max_level)
                    else:
                        sec = grasp_phase(world, store, trial, pose, category=category, max_level=args.max_level)
                    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
                    times.append(dt)
                    cpus.append(cpu)
                    n += 1
                    wins += bool(sec["success"])
                    x0, y0 = pose.position[:2]
                    samples = sum(e["samples"] for e in sec["tried"])
                    lifts = sum(e["lifts"] for e in sec["tried"])
                    counts.update(samples=samples, lifts=lifts)
                    print(f"{name:13s} ({x0:.3f},{y0:.3f},{yaw:.2f}) {dt:7.2f} s (cpu {cpu:6.2f} s) "
                          f"success={sec['success']} type={sec.get('grasp_type')} samples={samples} "
                          f"lifts={lifts} {sec['reason'][:60]}", file=sys.stderr)
                    for entry in sec["tried"] if args.verbose else ():
                        print(f"    {entry['grasp_type']}: {entry['reason']}", file=sys.stderr)
                work.update(world.stats)
            ok += wins
            print(f"  {name}: {wins}/{len(poses) if not args.direct else 1}", file=sys.stderr)
    print(f"trials {n}, successes {ok}, median grasp time {statistics.median(times):.2f} s "
          f"(cpu {statistics.median(cpus):.2f} s, total cpu {sum(cpus):.1f} s), "
          f"physics steps {work['steps']}, simulation resets {work['resets']}, samples {counts['samples']}, "
          f"lift tests {counts['lifts']} (simulated lifts, shifted replicas included: {work['lift_runs']})",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
