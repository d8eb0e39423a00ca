"""Round trips and validation of the domain records (model.py)."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from pregrasp_cli import model
from pregrasp_cli.errors import InputError
from pregrasp_cli.model import (
    Category,
    Contact,
    Coupling,
    ExampleObject,
    FinalRegion,
    FingerSpec,
    FrictionSpec,
    GraspType,
    HandSpec,
    JointState,
    Manipulation,
    ManipulationConstraints,
    ObjectSpec,
    PlacementRegion,
    Pose,
    Preshape,
    PreshapeConstraints,
    RobotSpec,
    Scene,
    StartPoseSpec,
    Table,
)

JS = JointState(("rh_FFJ3", "rh_FFJ2"), (0.3, 0.5))
SPEC = StartPoseSpec((0.01, 0.0, 0.005), (0.0, 0.0, 0.03), (0.0856, 0.054, 0.00076), (0, 0, -1), (1, 0, 0))
REGION = FinalRegion(((0.3, -0.5), (0.45, -0.5), (0.45, 0.1), (0.3, 0.1)), overhang=(0.2, 0.45))

EXAMPLES = [
    Pose((0.1, 0.2, 0.3), (0.0, 0.0, 0.38268343, 0.92387953)),
    JS,
    Contact("rh_fftip", (0.1, 0.2, 0.7), (0.0, 0.0, 1.0), -0.0004),
    SPEC,
    PreshapeConstraints(),
    Preshape("flat_pinch", "flat", "five-finger", JS, (SPEC,), PreshapeConstraints(3), ("edge_pinch",), ("slide_to_edge",), "credit_card", "hand-authored"),
    REGION,
    ManipulationConstraints(),
    Manipulation("slide_to_edge", "flat", "slide", ManipulationConstraints(), REGION, ("edge_pinch",), "hand-authored"),
    GraspType("edge_pinch", "flat", "Feix GRASP", "precision", "five-finger", JS, JS, (0, 0, -1), final_regions=("slide_to_edge",)),
    ExampleObject("credit_card", "flat", "examples/credit_card.obj", 0.005),
    Category("flat", "thin flat objects", ("flat_pinch",), ("slide_to_edge",)),
    FingerSpec("ff", "finger", ("rh_FFJ4", "rh_FFJ3"), "rh_fftip"),
    Coupling("rh_FFJ1", "rh_FFJ2"),
    HandSpec("h", "h.urdf", "rh_mount", "rh_palm", (0, 0, 1), (0, -1, 0), (FingerSpec("ff", "finger", ("a",), "t"),)),
    ObjectSpec("cd", "objects/cd.obj", 0.016, "ab" * 32, category="flat"),
    Table((1.6, 1.0, 0.05), 0.73, (0.9, -0.3)),
    RobotSpec("pybullet_data:kuka_iiwa/model.urdf", "five-finger", Pose((0, 0, 0.73))),
    PlacementRegion((0.7, -0.4), (0.6, 1.2)),
    FrictionSpec(),
]


def test_every_record_class_has_an_example():
    records = {
        obj
        for obj in vars(model).values()
        if isinstance(obj, type) and issubclass(obj, model.Record) and obj is not model.Record
    }
    covered = {type(e) for e in EXAMPLES} | {Scene}
    assert records <= covered, sorted(c.__name__ for c in records - covered)


@pytest.mark.parametrize("record", EXAMPLES, ids=lambda r: type(r).__name__)
def test_round_trip_through_json(record):
    data = json.loads(json.dumps(record.to_dict(), allow_nan=False))
    back = type(record).from_dict(data)
    assert back == record
    assert back.to_dict() == record.to_dict()


def test_scene_round_trip():
    scene = Scene("s", EXAMPLES[16], EXAMPLES[17], EXAMPLES[18], EXAMPLES[19])
    assert Scene.from_dict(json.loads(json.dumps(scene.to_dict()))) == scene


def test_pose_normalises_quaternion_to_w_non_negative():
    p = Pose((0, 0, 0), (0.0, 0.0, 0.0, -2.0))
    assert p.quat_xyzw == (0.0, 0.0, 0.0, 1.0)
    assert all(not (c == 0 and math.copysign(1, c) < 0) for c in p.quat_xyzw)  # no -0.0


def test_pose_rejects_zero_quaternion():
    with pytest.raises(InputError, match="quat_xyzw"):
        Pose((0, 0, 0), (0, 0, 0, 0))


def test_missing_field_is_named_with_its_path():
    with pytest.raises(InputError) as info:
        Scene.from_dict({"name": "s", "table": {"size": [1, 1, 0.05], "center": [0, 0]}}, file="t.yaml")
    assert str(info.value) == "t.yaml: table.height: missing required field"


def test_mistyped_nested_field_is_named():
    data = EXAMPLES[5].to_dict()
    data["joints"]["positions"][1] = "x"
    with pytest.raises(InputError) as info:
        Preshape.from_dict(data, file="p.yaml")
    assert str(info.value).startswith("p.yaml: joints.positions[1]: expected a number")


def test_unknown_field_refused_when_strict_and_kept_out_when_not():
    data = dict(EXAMPLES[4].to_dict(), min_fnger_contacts=3)
    with pytest.raises(InputError, match="min_fnger_contacts"):
        PreshapeConstraints.from_dict(data)
    assert PreshapeConstraints.from_dict(data, strict=False) == EXAMPLES[4]


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), True, None])
def test_non_finite_and_non_numbers_refused(bad):
    with pytest.raises(InputError, match="position"):
        Pose.from_dict({"position": [0.0, bad, 0.0]})


@pytest.mark.parametrize("bad", [float("nan"), float("-inf"), True, None, "0.1"])
def test_a_bad_item_of_a_long_tuple_is_named_by_index(bad):
    # tuples of any length (a joint state's 30 positions) take a fast path when every item is plain
    with pytest.raises(InputError, match=r"^j.json: joints.positions\[2\]: expected a"):
        JointState.from_dict({"names": ["a", "b", "c"], "positions": [0.0, 1, bad]}, file="j.json", where="joints")
    with pytest.raises(InputError, match=r"joints.names\[1\]: expected a string"):
        JointState.from_dict({"names": ["a", 3, "c"], "positions": [0.0, 1, 2.0]}, file="j.json", where="joints")
    ok = JointState.from_dict({"names": ["a", "b", "c"], "positions": [0.0, 1, 2.5]})
    assert ok.positions == (0.0, 1.0, 2.5) and all(type(v) is float for v in ok.positions)


def test_validation_in_post_init_reports_the_field():
    with pytest.raises(InputError, match="mass"):
        ExampleObject.from_dict({"name": "x", "category": "flat", "mesh": "x.obj", "mass": 0.0}, file="x.yaml")
    with pytest.raises(InputError, match="yaw_axis"):
        StartPoseSpec((0, 0, 0), (0, 0, 0), (1, 1, 1), (0, 0, 1), (0, 0.5, 1))
    with pytest.raises(InputError, match="polygon"):
        FinalRegion(((0, 0), (1, 0)))
    with pytest.raises(InputError, match="positions"):
        JointState(("a", "b"), (1.0,))


def test_records_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        EXAMPLES[0].position = (1, 1, 1)
