"""Summaries of finished plans in the layout of method.md A12 (Tables 2, 4 and 5), and the published numbers.

Pure data: plans (dicts) in, rows out. A row is one category (the objects' ground-truth label when
the sidecar gives one, else the category the plan was classified as) and one method, with the
trial count, the successes and the mean times of the *successful* trials (A10: the paper's means are
over successful trials) of the three columns of the paper:

- ``pregrasp`` = classify + adapt + slide (A10 "Pre-grasp"); absent for the direct baseline;
- ``grasp`` = the final-grasp planner;
- ``trajectory`` = the arm paths.

Times are summed over every attempt a plan made (fallbacks included): that is what planning cost.
:func:`table_csv` gives the CSV text; the caller writes files.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Sequence
from typing import Any

#: Category -> the paper's label and its test objects (A11).
CATEGORY_ORDER = ("flat", "light_box", "heavy_box", "cylinder")
CATEGORY_LABEL = {"flat": "O0", "light_box": "O1", "heavy_box": "O2", "cylinder": "O3"}
COLUMNS = ("pregrasp", "grasp", "trajectory")

#: Published rows of A12: (successes out of 36 (144 total), pre-grasp, grasp, trajectory); None = "–".
PUBLISHED: dict[str, dict[str, dict[str, tuple]]] = {
    "table2": {
        "pregrasp": {"flat": (36, 1.5, 2.0, 15.0), "light_box": (34, 3.4, 15.2, 16.7),
                     "heavy_box": (36, 1.5, 3.2, 17.7), "cylinder": (36, 2.1, 2.5, 18.6),
                     "total": (142, 2.1, 5.6, 17.0)},
        "direct": {"flat": (1, None, 53.4, 0.4), "light_box": (25, None, 15.8, 11.8),
                   "heavy_box": (26, None, 16.5, 8.4), "cylinder": (25, None, 33.6, 9.0),
                   "total": (77, None, 22.3, 9.6)},
    },
    "single-class": {
        "pregrasp": {"flat": (27, 75.7, 124.0, 11.6), "light_box": (36, 16.0, 10.6, 189.7),
                     "heavy_box": (31, 3.2, 83.0, 17.8), "cylinder": (35, 5.8, 25.3, 22.4),
                     "total": (129, 22.7, 55.7, 65.7)},
    },
    "misclassified": {
        "pregrasp": {"flat": (22, 7.4, 220.8, 8.8), "light_box": (31, 16.6, 12.2, 18.2),
                     "heavy_box": (36, 3.3, 2.8, 17.2), "cylinder": (36, 2.1, 2.6, 19.7),
                     "total": (125, 7.0, 43.4, 16.7)},
        "direct": {"flat": (1, None, 111.3, 0.4), "light_box": (30, None, 12.5, 8.8),
                   "heavy_box": (28, None, 22.7, 8.8), "cylinder": (24, None, 30.0, 8.9),
                   "total": (83, None, 22.2, 8.7)},
    },
}
PUBLISHED_TRIALS = {"category": 36, "total": 144}


def category_of(plan: dict[str, Any]) -> str:
    """The row a plan counts in: the object's label, else its (possibly forced) classified category."""
    label = (plan.get("object") or {}).get("category_label")
    if label:
        return label
    return (plan.get("classify") or {}).get("category") or "unknown"


def column_times(plan: dict[str, Any]) -> dict[str, float]:
    """The plan's ``timings`` folded into the paper's three columns (seconds)."""
    t = plan.get("timings") or {}
    out: dict[str, float] = {}
    if (plan.get("plan") or {}).get("mode", "pregrasp") == "pregrasp":
        out["pregrasp"] = sum(float(t.get(k, 0.0)) for k in ("classify", "adapt", "slide"))
    if "grasp" in t:
        out["grasp"] = float(t["grasp"])
    if "trajectory" in t:
        out["trajectory"] = float(t["trajectory"])
    return out


def _row_order(names: Iterable[str]) -> list[str]:
    names = set(names) - {"total"}
    return [c for c in CATEGORY_ORDER if c in names] + sorted(names - set(CATEGORY_ORDER)) + ["total"]


def summarise(plans: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per row (category, and ``total``): trials, successes, objects, mean times of successful trials.

    ``mean_time`` has the paper's columns (:data:`COLUMNS`) and ``mean_phase_time`` every key of
    ``timings``; ``fallbacks`` counts the fallbacks taken, by kind; ``failures`` the failure reasons.
    """
    rows: dict[str, dict[str, Any]] = {}
    for plan in plans:
        for name in (category_of(plan), "total"):
            r = rows.setdefault(name, {"trials": 0, "successes": 0, "objects": set(), "cols": {}, "phases": {},
                                       "fallbacks": {}, "failures": {}, "timeouts": 0})
            r["trials"] += 1
            r["objects"].add(plan["object"]["name"])
            info = plan.get("plan") or {}
            for f in info.get("fallbacks", []):
                r["fallbacks"][f["kind"]] = r["fallbacks"].get(f["kind"], 0) + 1
            r["timeouts"] += bool(info.get("timed_out"))
            if plan["result"]["success"]:
                r["successes"] += 1
                for k, v in column_times(plan).items():
                    r["cols"].setdefault(k, []).append(v)
                for k, v in (plan.get("timings") or {}).items():
                    r["phases"].setdefault(k, []).append(float(v))
            else:
                reason = str(plan["result"].get("reason", ""))[:120]
                r["failures"][reason] = r["failures"].get(reason, 0) + 1
    out = {}
    for name in _row_order(rows):
        r = rows[name]
        out[name] = {
            "label": CATEGORY_LABEL.get(name, name),
            "trials": r["trials"],
            "successes": r["successes"],
            "timeouts": r["timeouts"],
            "objects": sorted(r["objects"]),
            "mean_time": {k: sum(v) / len(v) for k, v in sorted(r["cols"].items())},
            "mean_phase_time": {k: sum(v) / len(v) for k, v in sorted(r["phases"].items())},
            "fallbacks": dict(sorted(r["fallbacks"].items())),
            "failures": dict(sorted(r["failures"].items(), key=lambda kv: (-kv[1], kv[0]))),
        }
    return {"categories": out} if rows else {"categories": {}}


def experiment_table(experiment: str, methods: dict[str, Sequence[dict[str, Any]]]) -> dict[str, Any]:
    """One A12 table: for every method's plans, the measured rows beside the published ones.

    ``methods`` maps a method name (``pregrasp``, ``direct``, ...) to its plans. A published value
    is given per row when the paper has it (:data:`PUBLISHED`), else None.
    """
    published = PUBLISHED.get(experiment, {})
    rows = []
    for method, plans in methods.items():
        summary = summarise(plans)["categories"]
        pub = published.get(method, published.get("direct") if method.startswith("direct") else None) or {}
        for name, r in summary.items():
            p = pub.get(name)
            rows.append({
                "experiment": experiment, "category": name, "label": r["label"], "objects": r["objects"],
                "method": method, "trials": r["trials"], "successes": r["successes"], "timeouts": r["timeouts"],
                **{c: r["mean_time"].get(c) for c in COLUMNS},
                "published_trials": None if p is None else PUBLISHED_TRIALS["total" if name == "total" else "category"],
                "published_successes": None if p is None else p[0],
                **{f"published_{c}": (None if p is None else p[i + 1]) for i, c in enumerate(COLUMNS)},
                "fallbacks": r["fallbacks"],
            })
    return {"experiment": experiment, "rows": rows}


CSV_FIELDS = ("experiment", "label", "category", "objects", "method", "trials", "successes", "timeouts",
              *COLUMNS, "published_trials", "published_successes", *(f"published_{c}" for c in COLUMNS))


def table_csv(tables: Sequence[dict[str, Any]]) -> str:
    """CSV text (header + one line per row) of one or more :func:`experiment_table` results."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_FIELDS)
    for table in tables:
        for row in table["rows"]:
            w.writerow(["; ".join(row[f]) if f == "objects" else
                        ("" if row[f] is None else (f"{row[f]:.3f}" if isinstance(row[f], float) else row[f]))
                        for f in CSV_FIELDS])
    return buf.getvalue()


def fmt_time(value: float | None) -> str:
    """A time cell: ``–`` when absent, else one decimal (the paper's precision)."""
    return "–" if value is None else f"{value:.1f}"
