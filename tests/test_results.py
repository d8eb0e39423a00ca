"""The phase-section records of conventions.md: round trips and contract checks."""

from __future__ import annotations

import json

import pytest

from pregrasp_cli import results
from pregrasp_cli.errors import InputError
from pregrasp_cli.model import Contact, JointState, Pose

JS = JointState(("lbr_iiwa_joint_1", "rh_FFJ3"), (0.1, 0.4))
POSE = Pose((0.4, -0.2, 0.72), (0.0, 0.0, 0.38268343, 0.92387953))
CONTACT = Contact("rh_fftip", (0.4, -0.2, 0.75), (0.0, 0.0, 1.0), -0.0005)
QP = results.QpRating(3.6, {"contacts": 0.8, "region": 0.14, "constraints": 1.0, "comfort": 1.66}, 3.0, True)
CANDIDATE = results.AdaptCandidate("p", POSE, {"spec_index": 0, "rules": ["relative"] * 3}, JS, (CONTACT,), QP,
                                   True, "")
WAYPOINT = results.SlideWaypoint(0.25, JS, POSE)
EXAMPLES = [
    results.PlanResult(True, "ok"),
    results.ClassifySection({"mass": 0.5}, "heavy_box", {"heavy_box": 0.9, "flat": 0.1}),
    QP,
    CANDIDATE,
    results.AdaptSection((CANDIDATE,), "heavy_box"),
    WAYPOINT,
    results.SlideSection(((0.2, -0.5), (0.4, -0.5), (0.4, 0.1)), (WAYPOINT,), POSE, True, 1.0, 0.02, -0.0),
    results.LiftTest(True, 0.003),
    results.GraspSection("medium_wrap", POSE, POSE, JS, (CONTACT,), {"hand_object": 1.0}, True,
                         {"l1": 0.05, "linf": None}, results.LiftTest(True, 0.003)),
    results.GraspSection(None, None, None, None, (), {}, False, None, None),
    results.TrajectorySegment("home->slide", (JS, JS)),
    results.TrajectorySection((results.TrajectorySegment("home->slide", (JS,)),)),
]


def test_every_section_record_has_an_example():
    classes = {obj for obj in vars(results).values()
               if isinstance(obj, type) and issubclass(obj, results.Record) and obj.__module__ == results.__name__}
    assert classes <= {type(e) for e in EXAMPLES}


@pytest.mark.parametrize("record", EXAMPLES, ids=lambda r: type(r).__name__)
def test_round_trip_through_json(record):
    data = json.loads(json.dumps(record.to_dict(), allow_nan=False))
    assert type(record).from_dict(data) == record


def test_extra_fields_are_allowed_in_sections():
    plan = {"result": {"success": False, "reason": "x", "fallbacks": ["next preshape"]}}
    assert results.parse_section(plan, "result") == results.PlanResult(False, "x")


def test_a_section_that_breaks_the_contract_names_the_field():
    section = EXAMPLES[6].to_dict()
    section["final_region"] = {"polygon": section["final_region"]}
    with pytest.raises(InputError) as info:
        results.parse_section({"slide": section}, "slide", source="p.json")
    assert str(info.value).startswith("p.json: slide.final_region: expected a list")
    with pytest.raises(InputError, match="grasp: missing section"):
        results.parse_section({}, "grasp")
