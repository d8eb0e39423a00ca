"""Shared pieces of ``pregrasp verify``: tolerances, the :class:`Check` record, the context, helpers."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.geometry import pose_to_matrix, rotation_angle
from pregrasp_cli.model import Pose

RESOLUTION = 0.01  # rad, max-norm interpolation step of the trajectory collision check
LIMIT_EPS = 1e-6  # rad
POSITION_TOLERANCE = 0.01  # m, replayed vs recorded object pose
ANGLE_TOLERANCE = math.radians(5.0)  # rad
MAX_TILT = math.radians(10.0)  # rad, upright in F
SURFACE_TOLERANCE = constants.SURFACE_TOLERANCE  # m, contact to mesh surface (convex collision shape)
SURFACE_TOLERANCE_CONCAVE = constants.SURFACE_TOLERANCE_DECOMPOSED  # m, for a convex decomposition
LINK_TOLERANCE = 0.004  # m, contact link to object at the grasp joints
OBJECT_TOLERANCE = 0.01  # m, penetration of the manipulated object allowed along the trajectory
#: m and rad: the grasp's object pose against where the slide left the object (the phases copy it;
#: a JSON round trip changes the last bits of a quaternion)
CONTINUITY_TOLERANCE = 1e-6
EPSILON_ABS, EPSILON_REL = 1e-6, 1e-3
CHECKS = ("envelope", "sections", "trajectory.limits", "trajectory.continuity", "trajectory.collision", "slide.replay",
          "slide.in_region", "grasp.contacts_on_surface", "grasp.epsilon", "grasp.lift")
PASS, FAIL, SKIPPED = "pass", "fail", "skipped"


@dataclass
class Check:
    """One verified property: ``status`` is ``pass``, ``fail`` or ``skipped``; ``value`` the measurement."""

    name: str
    status: str
    value: Any = None
    tolerance: Any = None
    method: str = ""
    detail: str = ""
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "status": self.status, "value": _jsonable(self.value),
                "tolerance": _jsonable(self.tolerance), "method": self.method, "detail": self.detail,
                "seconds": round(self.seconds, 4)}


def _jsonable(v: Any) -> Any:
    """Numbers, arrays, dicts and lists -> JSON-safe values (NaN/inf become None)."""
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_jsonable(x) for x in (v.tolist() if isinstance(v, np.ndarray) else v)]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v


@dataclass
class _Ctx:
    """What the checks share: the plan, its source, the rebuilt trial (None if it cannot be built)."""

    plan: dict[str, Any]
    source: str
    trial: Any = None
    why_no_trial: str = ""
    store: Any = None
    extra: dict[str, Any] = field(default_factory=dict)


def _fail(name: str, detail: str, **kw) -> Check:
    return Check(name, FAIL, detail=detail, **kw)


def _skip(name: str, detail: str) -> Check:
    return Check(name, SKIPPED, detail=detail)


def _pose(d: Any, where: str, source: str) -> np.ndarray:
    return pose_to_matrix(Pose.from_dict(d, file=source, where=where))


def _pose_error(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    return float(np.linalg.norm(A[:3, 3] - B[:3, 3])), float(rotation_angle(A[:3, :3], B[:3, :3]))



def _world(ctx: _Ctx):
    """A fresh World of the plan's scene, hand and robot URDF (the caller closes it)."""
    from pregrasp_cli.sim import World

    return World(ctx.trial.scene, ctx.trial.hand, robot_urdf=ctx.plan["robot"]["urdf"])
