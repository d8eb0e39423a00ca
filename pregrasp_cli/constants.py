"""Tolerances, defaults and bundled paths, kept in one place (as trimesh/constants.py)."""

from __future__ import annotations

import os
from pathlib import Path

#: Root of a source checkout (editable install). Bundled objects, scenes and
#: templates live beside the package there.
REPO_ROOT = Path(__file__).resolve().parent.parent
BUNDLED_OBJECTS = REPO_ROOT / "objects"
BUNDLED_SCENES = REPO_ROOT / "scenes"
BUNDLED_TEMPLATES = REPO_ROOT / "templates"
DEFAULT_SCENE = BUNDLED_SCENES / "table.yaml"

#: Plan JSON contract (conventions.md).
PLAN_SCHEMA = "pregrasp.plan"
PLAN_SCHEMA_VERSION = 1
UNITS = {"length": "m", "angle": "rad", "mass": "kg", "time": "s"}
GRAVITY = (0.0, 0.0, -9.81)

#: Contact and reachability tolerances (method.md Part C, items 2 and 3).
CONTACT_DISTANCE = 0.002  # m: a link closer than this touches
CONTACT_QUERY_DISTANCE = 0.003  # m: getClosestPoints search radius for contacts
MAX_PENETRATION = 0.002  # m: deeper than this is a collision
#: fraction of MAX_PENETRATION an arm path may enter the table away from its ends (phases/trajectory.py)
TABLE_MARGIN = 0.5
#: m: an arm trajectory may end in (or start from) a configuration that penetrates the manipulated
#: object this deep, and no deeper (phases/trajectory.py); a slide start deeper is unreachable
CONTACT_END_TOLERANCE = 0.01
IK_POSITION_TOLERANCE = 0.005  # m
IK_ORIENTATION_TOLERANCE = 0.0523598776  # rad (3 deg)
APPROACH_STEP = 0.002  # m
#: A contact point must lie this close to the true mesh surface (m): exactly for one convex hull,
#: within the approximation error of vhacd for a convex decomposition (a hull bridging a concavity,
#: e.g. a stapler's jaw gap, lies further out and is caught).
SURFACE_TOLERANCE = 0.002
SURFACE_TOLERANCE_DECOMPOSED = 0.005

#: Meshes whose largest extent exceeds this (in metres) are taken to be in millimetres.
MAX_OBJECT_EXTENT = 5.0

#: Default work budget of a `plan` trial, in simulated seconds of physics (every push and lift of the
#: trial, 240 steps each): no new fallback attempt starts after it. Counted in physics steps rather
#: than on a clock, so that a plan is the same on any machine under any load. A trial here runs about
#: 3 simulated seconds per wall-clock second (one core), so 300 s take about two minutes. It was 180 s:
#: the dictionary's edge wraps spend up to 100 s of lifts per grasp phase, and at 180 s three Table 2
#: dictionaries stopped before their last fallback; at 300 s one of them succeeds there (17), the
#: other two run out of fallbacks (the trials that succeed never reach either budget).
SIM_BUDGET = 300.0
#: Fallback limits of `plan` (method.md A4; PlanConfig and the CLI options both read these): slides per
#: preshape and manipulation (the first + "another target in F"), manipulations of M_t per preshape,
#: adapted preshapes tried, and restarts from the best slide by Qm.
MAX_TARGETS = 2
MAX_MANIPULATIONS = 2
MAX_PRESHAPES = 3
MAX_RESTARTS = 3


def user_data_dir() -> Path:
    """Per-user data directory (``$XDG_DATA_HOME/pregrasp``), never inside site-packages."""
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "pregrasp"


def user_cache_dir() -> Path:
    """Per-user cache directory (``$XDG_CACHE_HOME/pregrasp``) for convex decompositions etc."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pregrasp"
