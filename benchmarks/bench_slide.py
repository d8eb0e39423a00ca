"""Benchmark + acceptance count of the slide phase: 8 bundled test objects x 18 seeded poses.

Each trial runs the pipeline as ``plan`` does: classify (the classifier's category, not the
sidecar's) -> adapt (:func:`pregrasp_cli.phases.adapt.adapt_plan`, ``--pose-index K``) -> slide
(:func:`pregrasp_cli.phases.slide.slide_plan`). A trial succeeds when the object ends in F,
upright, with finger contact over at least 95% of the path. Prints one line per trial on stderr,
then per-object and per-category counts and the median slide time per trial (the ``slide``
timing of the plan, i.e. without classify and adapt; and the same in this process's CPU time) on stdout.

Run: ``python benchmarks/bench_slide.py [--poses N] [--workers W] [--db FILE] [OBJECT ...]``.
Without ``--db`` a private template database is built in a temporary folder, so a lock held on
the user's database by another process cannot stall the run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

OBJECTS = ["cd", "ruler", "baseball_bat", "stapler", "dictionary", "food_box", "cookie_tin", "water_jug"]


def run_object(name: str, poses: list[int], db: str | None) -> list[dict]:
    """Classify ``name`` once, then adapt + slide at each pose index; one result dict per pose."""
    from pregrasp_cli import assets, constants
    from pregrasp_cli.classifier import load_classifier
    from pregrasp_cli.errors import PregraspError
    from pregrasp_cli.phases.adapt import adapt_plan
    from pregrasp_cli.phases.classify import classify_plan
    from pregrasp_cli.phases.context import make_trial, open_world
    from pregrasp_cli.phases.slide import slide_plan
    from pregrasp_cli.store import TemplateStore

    scene = assets.load_scene(constants.DEFAULT_SCENE)
    obj = assets.load_object(constants.BUNDLED_OBJECTS / f"{name}.obj")
    out = []
    with TemplateStore.open(db) as store:
        model = load_classifier(store, 0)
        trial = make_trial(obj, scene, scene_path=constants.DEFAULT_SCENE, seed=0)
        plan = classify_plan(trial, model)
        category = plan["classify"]["category"]
        with open_world(trial) as world, open_world(trial) as physics:
            for k in poses:
                row = {"object": name, "category": category, "pose": k, "success": False, "slide_time": None}
                t0 = time.perf_counter()
                try:
                    adapted = adapt_plan(plan, name, store, world=world, pose_index=k)
                    row["adapt_time"] = time.perf_counter() - t0
                    c0 = time.process_time()
                    slid = slide_plan(adapted, world, physics, store, source=name)
                    row["slide_cpu"] = time.process_time() - c0
                except PregraspError as exc:
                    row["reason"] = f"{type(exc).__name__}: {exc}"
                    out.append(row)
                    continue
                s = slid["slide"]
                row.update(success=bool(slid["result"]["success"]), reason=slid["result"]["reason"],
                           slide_time=slid["timings"]["slide"], contact=s["contact_fraction"],
                           targets=len(s["trials"]), already=s.get("already_in_region", False))
                out.append(row)
                print(f"{name} pose {k}: {row['success']} slide {row['slide_time']:.2f}s "
                      f"adapt {row['adapt_time']:.2f}s {row['reason'][:110]}", file=sys.stderr, flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("objects", nargs="*", default=OBJECTS)
    ap.add_argument("--poses", type=int, default=18)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--db", default=None, help="template database (default: a private temporary one)")
    args = ap.parse_args(argv)
    tmp = None
    if args.db is None:
        tmp = tempfile.TemporaryDirectory(prefix="bench_slide_")
        os.environ.setdefault("XDG_CACHE_HOME", os.path.join(tmp.name, "cache"))
        args.db = os.path.join(tmp.name, "templates.sqlite")
        from pregrasp_cli.store import TemplateStore

        TemplateStore.open(args.db, seed=True).close()  # seed it once, before any worker opens it
    jobs = [(name, list(range(args.poses))) for name in args.objects]
    t0 = time.perf_counter()
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            results = list(pool.map(run_object, [j[0] for j in jobs], [j[1] for j in jobs], [args.db] * len(jobs)))
    else:
        results = [run_object(name, poses, args.db) for name, poses in jobs]
    counts: dict[str, list[int]] = {}
    times: list[float] = []
    cpus: list[float] = []
    for rows in results:
        name, cat = rows[0]["object"], rows[0]["category"]
        ok = sum(r["success"] for r in rows)
        print(f"{name} ({cat}): {ok}/{len(rows)}")
        counts.setdefault(cat, [0, 0])
        counts[cat][0] += ok
        counts[cat][1] += len(rows)
        slid = [r for r in rows if r["slide_time"] is not None and not r.get("already")]
        times += [r["slide_time"] for r in slid]
        cpus += [r["slide_cpu"] for r in slid]
    for cat, (ok, n) in sorted(counts.items()):
        print(f"category {cat}: {ok}/{n}")
    if times:
        print(f"median slide time per trial: {statistics.median(times):.3f} s over {len(times)} slides "
              f"(mean {statistics.mean(times):.3f} s; wall {time.perf_counter() - t0:.0f} s, {args.workers} worker(s)); "
              f"in this process's CPU time, which another process on the machine inflates less: median "
              f"{statistics.median(cpus):.3f} s")
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
