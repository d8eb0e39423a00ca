"""Typed records of the plan sections that conventions.md names (the phase results).

Each phase writes its section as JSON with at least these fields; phases may add more ("add fields
freely"), so readers parse with ``strict=False`` and keep what they know. :func:`parse_section`
checks one section of a plan against its record and names the offending field, which is how
readers (``verify``, ``render``, the next phase) and the contract tests see that every phase keeps
the contract.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pregrasp_cli.errors import InputError
from pregrasp_cli.model import Contact, JointState, Pose, Record, Vec2


@dataclass(frozen=True)
class PlanResult(Record):
    """``result``: whether the plan (so far) succeeded, and why or why not."""

    success: bool
    reason: str


@dataclass(frozen=True)
class ClassifySection(Record):
    """``classify``: features (named numbers), the category and the classifier's probabilities."""

    features: dict[str, float]
    category: str
    probabilities: dict[str, float]


@dataclass(frozen=True)
class QpRating(Record):
    """``qp`` of an adapted candidate: the total, its four terms and the threshold it is held to."""

    total: float
    terms: dict[str, float]
    threshold: float
    passed: bool


@dataclass(frozen=True)
class AdaptCandidate(Record):
    """One starting pose of one preshape: where the hand starts, how it was retargeted, its rating."""

    preshape: str
    start_pose: Pose | None
    retarget: dict[str, Any]
    joints: JointState | None
    contacts: tuple[Contact, ...]
    qp: QpRating | None
    reachable: bool
    reason: str


@dataclass(frozen=True)
class AdaptSection(Record):
    """``adapt``: candidates best first."""

    candidates: tuple[AdaptCandidate, ...]
    category: str


@dataclass(frozen=True)
class SlideWaypoint(Record):
    """One step of the slide: its time from the start, the commanded joints, the simulated object pose."""

    t: float
    joints: JointState
    object_pose: Pose


@dataclass(frozen=True)
class SlideSection(Record):
    """``slide``: the final region F (world x-y polygon), the path and how the object ended."""

    final_region: tuple[Vec2, ...]
    waypoints: tuple[SlideWaypoint, ...]
    object_pose_final: Pose
    in_final_region: bool
    contact_fraction: float
    max_joint_step: float
    qm: float


@dataclass(frozen=True)
class LiftTest(Record):
    passed: bool
    object_displacement: float | None


@dataclass(frozen=True)
class GraspSection(Record):
    """``grasp``: the chosen grasp (None fields when no grasp was found), its quality and its lift."""

    grasp_type: str | None
    object_pose: Pose | None
    hand_pose: Pose | None
    joints: JointState | None
    contacts: tuple[Contact, ...]
    friction: dict[str, float]
    force_closure: bool
    epsilon: dict[str, Any] | float | None
    lift_test: LiftTest | None


@dataclass(frozen=True)
class TrajectorySegment(Record):
    name: str
    waypoints: tuple[JointState, ...]


@dataclass(frozen=True)
class TrajectorySection(Record):
    """``trajectory``: joint-space segments from home through the slide to the lift."""

    segments: tuple[TrajectorySegment, ...]


SECTIONS: dict[str, type[Record]] = {
    "result": PlanResult,
    "classify": ClassifySection,
    "adapt": AdaptSection,
    "slide": SlideSection,
    "grasp": GraspSection,
    "trajectory": TrajectorySection,
}


def parse_section(plan: dict[str, Any], name: str, *, source: str | None = None) -> Record:
    """The record of section ``name`` of ``plan``; InputError naming ``source`` and the field if it breaks the contract."""
    if name not in plan:
        raise InputError("missing section", file=source, field=name)
    return SECTIONS[name].from_dict(plan[name], file=source, where=name, strict=False)


def parse_sections(plan: dict[str, Any], *, source: str | None = None) -> dict[str, Record]:
    """Every known section the plan has, parsed."""
    return {name: parse_section(plan, name, source=source) for name in SECTIONS if name in plan}
