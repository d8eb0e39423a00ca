"""The whole pipeline for a batch of objects (method.md A4): one plan per object and pose.

:func:`run_plans` calls the phases in order for every trial and yields each finished plan (phase
``plan``) with the path stem it should be written under; the caller writes the files, so this
module does no file IO. :func:`summarise` aggregates finished plans per category the way Table 2 of
the method lays them out (successes and mean times of the successful trials).

Phases run so far: classify. The adapt, slide and grasp phases join here as they land.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from pregrasp_cli.assets import LoadedObject
from pregrasp_cli.model import Scene
from pregrasp_cli.phases.classify import classify_plan
from pregrasp_cli.phases.context import make_trial
from pregrasp_cli.planio import advance

PHASES_RUN = ("classify",)


@dataclass(frozen=True)
class PlanJob:
    """One trial of a batch: the object, its pose index (None: no pose yet) and the file stem."""

    obj: LoadedObject
    pose_index: int | None
    stem: str


def jobs_for(objects: Sequence[LoadedObject], poses: int | None) -> list[PlanJob]:
    """The batch's trials in a fixed order: objects by name, then pose index."""
    jobs = []
    for obj in sorted(objects, key=lambda o: o.name):
        if poses is None:
            jobs.append(PlanJob(obj, None, obj.name))
        else:
            jobs.extend(PlanJob(obj, k, f"{obj.name}-{k:02d}") for k in range(poses))
    return jobs


def run_plans(
    jobs: Sequence[PlanJob],
    scene: Scene,
    *,
    classifier,
    scene_path: str | None = None,
    hand: str | None = None,
    seed: int = 0,
    force_category: str | None = None,
    on_done: Callable[[PlanJob, dict[str, Any]], None] | None = None,
) -> Iterator[tuple[PlanJob, dict[str, Any]]]:
    """Run every job through the phases that exist; yield (job, plan) in job order."""
    for job in jobs:
        trial = make_trial(job.obj, scene, scene_path=scene_path, hand=hand, seed=seed, pose_index=job.pose_index)
        plan = advance(classify_plan(trial, classifier, force_category=force_category), "plan")
        plan["phases_run"] = list(PHASES_RUN)
        if on_done is not None:
            on_done(job, plan)
        yield job, plan


def summarise(plans: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Successes and mean phase times (over successful trials) per category and in total."""
    rows: dict[str, dict[str, Any]] = {}

    def row(name: str) -> dict[str, Any]:
        return rows.setdefault(name, {"trials": 0, "successes": 0, "times": {}, "objects": set()})

    for plan in plans:
        category = plan.get("classify", {}).get("category", "unknown")
        for r in (row(category), row("total")):
            r["trials"] += 1
            r["objects"].add(plan["object"]["name"])
            if plan["result"]["success"]:
                r["successes"] += 1
                for key, value in plan.get("timings", {}).items():
                    r["times"].setdefault(key, []).append(value)
    out = {}
    for name, r in rows.items():
        out[name] = {
            "trials": r["trials"],
            "successes": r["successes"],
            "objects": sorted(r["objects"]),
            "mean_time": {k: sum(v) / len(v) for k, v in sorted(r["times"].items())},
        }
    return {"phases_run": list(PHASES_RUN), "categories": out}
