"""Benchmark of `plan` (every phase, with fallbacks) and an extrapolation of the whole Table 2 run.

Runs the 8 bundled test objects x ``--poses`` poses (default 1: a reduced run) through
:func:`pregrasp_cli.phases.plan.run_plans` twice: the pre-grasp planner and the direct-grasp
baseline, with ``--workers`` processes (default 2) and the bench's defaults (work budget
``constants.SIM_BUDGET`` simulated s, trial timeout 600 s, direct cap 20 s per grasp type). Prints on stdout: the median and mean wall time per trial of each
method (from the plans' timings), the batch's wall time, successes, and the extrapolated wall time of
the full Table 2 (8 x 18 trials per method) with the same number of workers:
``batch wall time x 18 / poses``. The extrapolation assumes the other poses cost what the measured
ones did; it is an estimate, not a measurement.

Run: ``python benchmarks/bench_plan.py [--poses N] [--workers W] [--direct-time-cap S]``.
A private template database and cache are used (a temporary folder).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--direct-time-cap", type=float, default=20.0)
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--sim-budget", type=float, default=None, help="simulated s per trial (default: SIM_BUDGET)")
    ap.add_argument("--skip-direct", action="store_true")
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="bench_plan_")
    os.environ.setdefault("PREGRASP_DB", os.path.join(tmp, "db.sqlite"))
    os.environ.setdefault("XDG_CACHE_HOME", os.path.join(tmp, "cache"))

    import dataclasses

    from pregrasp_cli import assets, constants
    from pregrasp_cli.classifier import load_classifier
    from pregrasp_cli.phases.plan import PlanConfig, PlanSettings, jobs_for, run_plans, summarise
    from pregrasp_cli.store import TemplateStore

    with TemplateStore.open(None) as store:
        load_classifier(store, 0)
    scene = assets.load_scene(constants.DEFAULT_SCENE)
    objects = assets.discover_objects([constants.BUNDLED_OBJECTS])
    jobs = jobs_for(objects, args.poses, scene=scene)
    config = PlanConfig(sim_budget=args.sim_budget or constants.SIM_BUDGET, direct_time_cap=args.direct_time_cap)
    base = PlanSettings(scene_path=str(constants.DEFAULT_SCENE), config=config)
    modes = ["pregrasp"] + ([] if args.skip_direct else ["direct"])
    for mode in modes:
        settings = dataclasses.replace(base, mode=mode)
        t0 = time.perf_counter()
        done = run_plans(jobs, settings, workers=args.workers, timeout=args.timeout,
                         on_done=lambda j, p: print(f"{j.stem}: {p['result']['success']} "
                                                    f"{p['result']['reason'][:100]}", file=sys.stderr))
        wall = time.perf_counter() - t0
        plans = [p for _, p in done]
        per_trial = [sum(v for k, v in p.get("timings", {}).items()) for p in plans]
        s = summarise(plans)["categories"]["total"]
        print(f"{mode}: {len(plans)} trials, {s['successes']} successes, {s['timeouts']} timeouts; "
              f"per trial median {statistics.median(per_trial):.1f} s, mean {statistics.mean(per_trial):.1f} s, "
              f"max {max(per_trial):.1f} s; batch wall {wall:.1f} s with {args.workers} workers; "
              f"full Table 2 (144 trials) extrapolated: {wall * 18 / args.poses / 60:.1f} min")


if __name__ == "__main__":
    main()
