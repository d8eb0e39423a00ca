#!/usr/bin/env python3
"""Benchmark: classify + adapt over the bundled objects x the scene's seeded poses (one core).

Usage: ``python benchmarks/bench_adapt.py [--hand five-finger] [--poses 18] [--objects a,b] [-o out.json]``

Per trial (one object at one pose) the time of ``classify_plan`` + ``adapt_plan`` is measured with
``time.perf_counter``; one World is reused for all trials (``adapt.prepare_world`` resets it).
The 18 placements per object (``poses.select_pose`` / ``assets.sample_placements`` with the
reachability rule of ``phases/poses.py``) are drawn once per object beforehand; that time is
reported separately (``placement_s``). Loading meshes and (cached) convex decompositions is
outside the trial time too. Prints a JSON summary on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pregrasp_cli import assets, constants  # noqa: E402
from pregrasp_cli.classifier import load_classifier  # noqa: E402
from pregrasp_cli.phases import adapt, context, poses  # noqa: E402
from pregrasp_cli.phases.classify import classify_plan  # noqa: E402
from pregrasp_cli.sim import silence_stdout  # noqa: E402
from pregrasp_cli.store import TemplateStore  # noqa: E402


def bundled() -> list[Path]:
    files = sorted(constants.BUNDLED_OBJECTS.glob("*.obj")) + sorted((constants.BUNDLED_OBJECTS / "examples").glob("*.obj"))
    return files


def _shares(rows: list[dict]) -> dict[str, float]:
    """Share of the summed trial time per step: classify, the adapt steps, and the rest of adapt_plan."""
    total = sum(r["trial_s"] for r in rows) or 1.0
    out = {"classify": sum(r["classify_s"] for r in rows) / total}
    steps = sorted({k for r in rows for k in r["steps"]})
    for k in steps:
        out[f"adapt.{k}"] = sum(r["steps"].get(k, 0.0) for r in rows) / total
    out["adapt.other (plan I/O, pose, trial rebuild)"] = 1.0 - sum(out.values())
    return {k: round(v, 4) for k, v in out.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hand", default="five-finger")
    ap.add_argument("--poses", type=int, default=18)
    ap.add_argument("--objects", default=None, help="comma-separated object names (default: all 16)")
    ap.add_argument("--top-k", type=int, default=4)
    ap.add_argument("-o", "--output", default=None, help="also write the per-trial rows here")
    args = ap.parse_args()
    db = Path(tempfile.mkdtemp()) / "bench.sqlite"
    store = TemplateStore.open(db, seed=True)
    clf = load_classifier(store)
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    files = bundled()
    if args.objects:
        wanted = set(args.objects.split(","))
        files = [f for f in files if f.stem in wanted]
    config = adapt.AdaptConfig(top_k=args.top_k)
    world = None
    rows = []
    placement_s = {}
    for f in files:
        obj = assets.load_object(f)
        trial = context.make_trial(obj, scene, scene_path=constants.DEFAULT_SCENE, hand=args.hand)
        if world is None:
            world = context.open_world(trial)
        adapt.prepare_world(world, trial)
        t0 = time.perf_counter()
        with silence_stdout():
            placements = assets.sample_placements(obj, scene, poses.reachable_test(world, obj))[: args.poses]
        placement_s[obj.name] = time.perf_counter() - t0
        for k, pose in enumerate(placements):
            tk = trial.with_pose(pose, k)
            t0 = time.perf_counter()
            plan = classify_plan(tk, clf)
            t1 = time.perf_counter()
            steps: dict[str, float] = {}
            out = adapt.adapt_plan(plan, f"{obj.name}#{k}", store, world=world, config=config, step_timings=steps)
            t2 = time.perf_counter()
            a = out["adapt"]
            rows.append({"object": obj.name, "pose_index": k, "category": a["category"], "label": obj.spec.category,
                         "classify_s": t1 - t0, "adapt_s": t2 - t1, "trial_s": t2 - t0,
                         "candidates": a["counts"]["candidates"], "adapted": a["counts"]["adapted"],
                         "steps": steps,
                         "success": out["result"]["success"], "branch_2c": a["branch_2c"]["used"]})
            print(f"{obj.name:16s} {k:2d} {a['category']:10s} {t2 - t0:6.3f}s success={out['result']['success']}",
                  file=sys.stderr)
    world.close()
    store.close()
    by_obj = {}
    for r in rows:
        by_obj.setdefault(r["object"], []).append(r["success"])
    summary = {
        "hand": args.hand,
        "trials": len(rows),
        "median_trial_s": statistics.median(r["trial_s"] for r in rows),
        "median_classify_s": statistics.median(r["classify_s"] for r in rows),
        "median_adapt_s": statistics.median(r["adapt_s"] for r in rows),
        "median_adapt_per_candidate_s": statistics.median(r["adapt_s"] / max(1, r["candidates"]) for r in rows),
        "p90_trial_s": sorted(r["trial_s"] for r in rows)[int(0.9 * (len(rows) - 1))],
        "step_share": _shares(rows),
        "successes_by_object": {k: f"{sum(v)}/{len(v)}" for k, v in by_obj.items()},
        "success_rate": sum(r["success"] for r in rows) / max(1, len(rows)),
        "success_rate_by_object": {k: sum(v) / len(v) for k, v in by_obj.items()},
        "branch_2c_rate": sum(r["branch_2c"] for r in rows) / max(1, len(rows)),
        "placement_s": placement_s,
        "cpu": os.cpu_count(),
    }
    if args.output:
        Path(args.output).write_text(json.dumps({"summary": summary, "rows": rows}, indent=2, sort_keys=True))
    print(json.dumps(summary, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
