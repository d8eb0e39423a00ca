"""Benchmark + acceptance count of the slide phase: 8 bundled test objects x 18 seeded poses.

Adapted contact configurations come from :func:`pregrasp_cli.phases.slide.press_configuration`
(a top press), not from the adapt phase. Prints per-object and per-category success counts
(object in F, upright, finger contact >= 95% of the path) and the median slide time per trial.
Run: ``python benchmarks/bench_slide.py [--poses N] [OBJECT ...]`` (minutes for the full set).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from pregrasp_cli import assets, constants, hands
from pregrasp_cli.geometry import pose_to_matrix
from pregrasp_cli.phases import slide as S
from pregrasp_cli.phases.poses import reachable_test
from pregrasp_cli.sim import World
from pregrasp_cli.store import TemplateStore

OBJECTS = ["cd", "ruler", "baseball_bat", "stapler", "dictionary", "food_box", "cookie_tin", "water_jug"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("objects", nargs="*", default=OBJECTS)
    ap.add_argument("--poses", type=int, default=18)
    args = ap.parse_args(argv)
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    hand = hands.load_hand(scene.robot.hand)
    urdf = hands.robot_urdf(hand, scene.robot.arm)
    counts: dict[str, list[int]] = {}
    times: list[float] = []
    with TemplateStore.open(None) as store, World(scene, hand, robot_urdf=urdf) as w, \
            World(scene, hand, robot_urdf=urdf) as pw:
        for name in args.objects:
            obj = assets.load_object(constants.BUNDLED_OBJECTS / f"{name}.obj")
            cat = obj.spec.category
            manip = S.choose_manipulation(store, cat)
            w.reset_simulation()
            poses = assets.sample_placements(obj, scene, reachable_test(w, obj))[: args.poses]
            ok = 0
            for i, pose in enumerate(poses):
                w.reset_simulation()
                T0 = pose_to_matrix(pose)
                body = w.add_object(obj.mesh, obj.mass, T0, visual=False)
                joints = S.press_configuration(w, body, T0, obj.mesh)
                if joints is None:
                    print(f"{name} pose {i}: no press configuration", file=sys.stderr)
                    continue
                t0 = time.perf_counter()
                sec = S.slide(w, pw, manip, obj.mesh, obj.mass, pose, joints, seed=i)
                times.append(time.perf_counter() - t0)
                ok += bool(sec["success"])
                print(f"{name} pose {i}: {sec['success']} {times[-1]:.2f}s {sec['reason'][:100]}", file=sys.stderr)
            counts.setdefault(cat, [0, 0])
            counts[cat][0] += ok
            counts[cat][1] += len(poses)
            print(f"{name} ({cat}): {ok}/{len(poses)}")
    for cat, (ok, n) in sorted(counts.items()):
        print(f"category {cat}: {ok}/{n}")
    if times:
        print(f"median slide time per trial: {statistics.median(times):.3f} s over {len(times)} trials")
    return 0


if __name__ == "__main__":
    sys.exit(main())
