"""Frozen dataclasses for the domain (method.md A2, conventions.md).

Every record derives from :class:`Record`, whose ``to_dict`` / ``from_dict``
pair is driven by the type hints, so that the round trip holds for every
class and a malformed input names the offending field (``preshapes[2].joints``).

Quaternions are ``[x, y, z, w]`` (pybullet, scipy), normalised with ``w >= 0``.
All lengths are metres, angles radians, masses kilograms.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar, Union

from pregrasp_cli.errors import InputError

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


# ---------------------------------------------------------------------------------------------
# generic (de)serialisation
# ---------------------------------------------------------------------------------------------


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp)


def _is_record(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, Record)


def _encode(value: Any) -> Any:
    if isinstance(value, Record):
        return value.to_dict()
    if isinstance(value, tuple | list):
        return [_encode(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _encode(v) for k, v in value.items()}
    if isinstance(value, float):
        return float(value)
    return value


#: item checks that pass exactly the values _decode takes unchanged (any other goes the slow way, to its error)
_FAST_ITEMS = {
    float: lambda v: type(v) is int or (type(v) is float and math.isfinite(v)),
    str: lambda v: type(v) is str,
}


def _decode(tp: Any, value: Any, where: str, file: str | None, strict: bool) -> Any:
    """Turn JSON/YAML data ``value`` into type ``tp``; raise InputError naming ``where``."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)

    def fail(expected: str) -> InputError:
        return InputError(f"expected {expected}, got {value!r:.60}", file=file, field=where)

    if tp is Any:
        return value
    if origin in (Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        errors = []
        for option in options:
            try:
                return _decode(option, value, where, file, strict)
            except InputError as exc:
                errors.append(exc)
        raise errors[0]
    if _is_record(tp):
        if not isinstance(value, dict):
            raise fail("a mapping")
        return tp.from_dict(value, file=file, where=where, strict=strict)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise fail("a list")
        if len(args) == 2 and args[1] is Ellipsis:
            fast = _FAST_ITEMS.get(args[0])  # a joint state's 30 names and positions: no per-item call
            if fast is not None and all(map(fast, value)):
                return tuple(float(v) for v in value) if args[0] is float else tuple(value)
            return tuple(_decode(args[0], v, f"{where}[{i}]", file, strict) for i, v in enumerate(value))
        if len(value) != len(args):
            raise fail(f"a list of {len(args)} numbers")
        return tuple(_decode(a, v, f"{where}[{i}]", file, strict) for i, (a, v) in enumerate(zip(args, value)))
    if origin is dict:
        if not isinstance(value, dict):
            raise fail("a mapping")
        key_tp, val_tp = args
        return {
            _decode(key_tp, k, where, file, strict): _decode(val_tp, v, f"{where}.{k}", file, strict)
            for k, v in value.items()
        }
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise fail("a number")
        if not math.isfinite(value):
            raise fail("a finite number")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise fail("an integer")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise fail("true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise fail("a string")
        return value
    raise TypeError(f"model: no decoder for {_type_name(tp)} at {where}")  # programming error


@dataclass(frozen=True)
class Record:
    """Base class: ``to_dict`` and ``from_dict`` from the dataclass fields and their type hints."""

    _hints: ClassVar[dict[type, dict[str, Any]]] = {}

    @classmethod
    def _field_types(cls) -> dict[str, Any]:
        if cls not in Record._hints:
            Record._hints[cls] = typing.get_type_hints(cls)
        return Record._hints[cls]

    def to_dict(self) -> dict[str, Any]:
        return {f.name: _encode(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(
        cls, data: dict[str, Any], *, file: str | None = None, where: str = "", strict: bool = True
    ):
        """Build from a mapping. ``strict`` refuses unknown keys (typos in hand-written YAML)."""
        prefix = f"{where}." if where else ""
        if not isinstance(data, dict):
            raise InputError(f"expected a mapping, got {data!r:.60}", file=file, field=where or None)
        hints = cls._field_types()
        names = {f.name for f in dataclasses.fields(cls)}
        if strict:
            unknown = sorted(set(data) - names)
            if unknown:
                raise InputError(
                    f"unknown field (expected one of {', '.join(sorted(names))})",
                    file=file,
                    field=prefix + str(unknown[0]),
                )
        kwargs = {}
        for f in dataclasses.fields(cls):
            if f.name not in data:
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                    raise InputError("missing required field", file=file, field=prefix + f.name)
                continue
            kwargs[f.name] = _decode(hints[f.name], data[f.name], prefix + f.name, file, strict)
        try:
            return cls(**kwargs)
        except (ValueError, InputError) as exc:
            if isinstance(exc, InputError):
                if exc.file is None:
                    exc.file = file
                if where and exc.field:
                    exc.field = prefix + exc.field
                elif where:
                    exc.field = where
                raise
            raise InputError(str(exc), file=file, field=where or None) from None


def _check(condition: bool, field_name: str, message: str) -> None:
    if not condition:
        raise InputError(message, field=field_name)


def _unit(v: tuple[float, ...], field_name: str) -> tuple[float, ...]:
    n = math.sqrt(sum(c * c for c in v))
    _check(n > 1e-12, field_name, "must be a non-zero vector")
    return tuple(c / n for c in v)


# ---------------------------------------------------------------------------------------------
# poses, joint states, contacts (conventions.md)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Pose(Record):
    """The pose of a thing in ``frame_id``; ``quat_xyzw`` is normalised with w >= 0."""

    position: Vec3
    quat_xyzw: Quat = (0.0, 0.0, 0.0, 1.0)
    frame_id: str = "world"

    def __post_init__(self) -> None:
        q = _unit(tuple(float(c) for c in self.quat_xyzw), "quat_xyzw")
        if q[3] < 0:
            q = tuple(-c for c in q)
        object.__setattr__(self, "quat_xyzw", tuple(c + 0.0 for c in q))  # + 0.0 folds -0.0
        object.__setattr__(self, "position", tuple(float(c) + 0.0 for c in self.position))


@dataclass(frozen=True)
class JointState(Record):
    """Named joint positions, like ``sensor_msgs/JointState``."""

    names: tuple[str, ...]
    positions: tuple[float, ...]

    def __post_init__(self) -> None:
        _check(len(self.names) == len(self.positions), "positions", "must have one value per name")
        _check(len(set(self.names)) == len(self.names), "names", "must not repeat a joint")
        object.__setattr__(self, "positions", tuple(float(p) for p in self.positions))

    def as_map(self) -> dict[str, float]:
        return dict(zip(self.names, self.positions))

    @classmethod
    def from_map(cls, values: dict[str, float]) -> JointState:
        return cls(tuple(values), tuple(float(v) for v in values.values()))


@dataclass(frozen=True)
class Contact(Record):
    """A contact in world coordinates; ``normal`` is the object's outward normal, ``distance`` the signed gap."""

    link: str
    position: Vec3
    normal: Vec3
    distance: float


# ---------------------------------------------------------------------------------------------
# templates (method.md A2)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StartPoseSpec(Record):
    """A starting hand pose in scale- and rotation-invariant form (Eq. 4: x_s, f, d, r, w).

    All vectors are in the *canonical frame* of the example object: origin at the centre of its
    axis-aligned bounding box in the resting pose, z up, turned about z so that the robot
    shoulder lies in the +x/+y quadrant (method.md A3 step 1).
    """

    surface_point: Vec3  # x_s: hand reference point on the example's surface
    offset: Vec3  # f: free-space offset from x_s (not scaled), metres
    example_dims: Vec3  # d: bounding-box dimensions of the example object
    roll_axis: Vec3  # r: the hand's roll axis (approach direction of the palm)
    yaw_axis: Vec3  # w: the hand's yaw axis (from wrist towards the fingers)

    def __post_init__(self) -> None:
        _check(all(d > 0 for d in self.example_dims), "example_dims", "must be positive")
        r = _unit(self.roll_axis, "roll_axis")
        w = _unit(self.yaw_axis, "yaw_axis")
        _check(abs(sum(a * b for a, b in zip(r, w))) < 1e-3, "yaw_axis", "must be orthogonal to roll_axis")
        object.__setattr__(self, "roll_axis", r)
        object.__setattr__(self, "yaw_axis", w)


@dataclass(frozen=True)
class PreshapeConstraints(Record):
    """C_S: what an adapted preshape must satisfy before it may slide."""

    min_finger_contacts: int = 2
    collision_free_arm: bool = True
    max_contact_force: float = 10.0  # N: sliding must need well below the fingers' maximum

    def __post_init__(self) -> None:
        _check(self.min_finger_contacts >= 1, "min_finger_contacts", f"must be >= 1, got {self.min_finger_contacts}")
        _check(self.max_contact_force > 0, "max_contact_force", f"must be > 0, got {self.max_contact_force}")


@dataclass(frozen=True)
class Preshape(Record):
    """S = (c, P, C_S, G, M)."""

    name: str
    category: str
    hand: str
    joints: JointState  # c
    start_poses: tuple[StartPoseSpec, ...]  # P
    constraints: PreshapeConstraints  # C_S
    grasp_types: tuple[str, ...]  # G
    manipulations: tuple[str, ...]  # M
    example_object: str
    source: str
    description: str = ""

    def __post_init__(self) -> None:
        _check(len(self.start_poses) > 0, "start_poses", "needs at least one starting pose")


@dataclass(frozen=True)
class FinalRegion(Record):
    """F: a polygon on the support surface, in ``frame_id`` (``robot``: the robot base frame).

    ``overhang`` bounds, for regions at the table edge, how far the object may stick out over the
    edge, as a fraction (min, max) of its extent across the edge; None where the region is inland.
    """

    polygon: tuple[Vec2, ...]
    frame_id: str = "robot"
    overhang: Vec2 | None = None

    def __post_init__(self) -> None:
        _check(len(self.polygon) >= 3, "polygon", "needs at least three corners")
        if self.overhang is not None:
            lo, hi = self.overhang
            _check(0.0 <= lo <= hi < 1.0, "overhang", "must satisfy 0 <= min <= max < 1")


@dataclass(frozen=True)
class ManipulationConstraints(Record):
    """C_M for sliding (method.md A8, Part C item 8)."""

    min_contact_fraction: float = 0.95
    max_joint_step: float = 0.1  # rad between consecutive waypoints
    step_length: float = 0.01  # m between interpolated hand poses
    step_angle: float = 0.0872664626  # rad (5 deg)
    max_targets: int = 50


@dataclass(frozen=True)
class Manipulation(Record):
    """M = (a, C_M, F)."""

    name: str
    category: str
    action: str
    constraints: ManipulationConstraints
    final_region: FinalRegion
    grasp_types: tuple[str, ...]  # templates feasible in F (the statistical model of Eq. 6)
    source: str
    description: str = ""

    def __post_init__(self) -> None:
        _check(self.action in ACTIONS, "action", f"must be one of {', '.join(ACTIONS)}")


ACTIONS = ("slide", "topple", "tumble", "rotate")


@dataclass(frozen=True)
class GraspType(Record):
    """A final-grasp template from a published taxonomy (method.md Part C item 10).

    ``closing`` is the finger trajectory: fingers move linearly from ``joints_open`` towards
    ``joints_closed`` and each stops at contact. ``approach`` is the approach direction of the
    palm in the object's canonical frame. ``hand_approach`` says which hand axis moves along it:
    ``palm`` (the palm normal, as in a wrap or a pinch from above) or ``fingers`` (the hand slides
    in along its extended fingers, as under the overhang of a flat object at the table edge).
    ``squeeze`` names the digits that squeeze in the lift test (empty: every digit); the others
    hold their contact configuration, as the fingers lying on a flat object do while the thumb
    presses it up against them. When the hand is turned thumb-up (the thumb's tip above the others,
    ``grasp_lift.thumb_on_top``) every digit squeezes, whatever ``squeeze`` names: the fingers are
    then the digits under the object.
    """

    name: str
    category: str
    taxonomy: str  # e.g. "Feix et al. 2016 GRASP taxonomy #9"
    grasp_kind: str  # power | precision | intermediate
    hand: str
    joints_open: JointState
    joints_closed: JointState
    approach: Vec3
    bimanual: bool = False
    final_regions: tuple[str, ...] = ()
    source: str = ""
    description: str = ""
    hand_approach: str = "palm"
    squeeze: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        _check(self.grasp_kind in ("power", "precision", "intermediate"), "grasp_kind", "must be power, precision or intermediate")
        _check(self.hand_approach in ("palm", "fingers"), "hand_approach", "must be palm or fingers")
        object.__setattr__(self, "squeeze", tuple(str(d) for d in self.squeeze))
        object.__setattr__(self, "approach", _unit(self.approach, "approach"))


@dataclass(frozen=True)
class ExampleObject(Record):
    """A database example object: trains the classifier and anchors the preshapes taken from it."""

    name: str
    category: str
    mesh: str  # path relative to the objects folder of the checkout, or absolute
    mass: float
    source: str = ""
    description: str = ""

    def __post_init__(self) -> None:
        _check(self.mass > 0, "mass", "must be > 0")


@dataclass(frozen=True)
class Category(Record):
    """O = (S, M): the preshapes and manipulations allowed for a category."""

    name: str
    description: str
    preshapes: tuple[str, ...]
    manipulations: tuple[str, ...]


ENTRY_KINDS: dict[str, type[Record]] = {
    "category": Category,
    "preshape": Preshape,
    "manipulation": Manipulation,
    "grasp_type": GraspType,
    "example_object": ExampleObject,
}


# ---------------------------------------------------------------------------------------------
# hands
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FingerSpec(Record):
    """One finger chain: its joints from the palm outwards and the link whose origin is the tip."""

    name: str
    role: str  # thumb | finger
    joints: tuple[str, ...]
    tip_link: str


@dataclass(frozen=True)
class Coupling(Record):
    """``joint = ratio * master + offset`` (e.g. distal = middle)."""

    joint: str
    master: str
    ratio: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class HandSpec(Record):
    """A hand: its URDF plus what planning needs to know about it.

    ``approach_axis`` (the direction the palm moves towards the object), ``palm_normal`` (outward
    normal of the palm surface) and ``finger_axis`` (from the wrist towards the fingertips of the
    extended hand) are unit vectors in the frame of ``palm_link``. The hand frame H of
    ``geometry.hand_rotation`` maps z to ``approach_axis`` and y to ``finger_axis``.
    ``urdf`` is resolved relative to the spec file when not absolute.
    """

    name: str
    urdf: str
    mount_link: str  # root link of the hand URDF, fixed to the arm flange
    palm_link: str
    approach_axis: Vec3
    palm_normal: Vec3
    fingers: tuple[FingerSpec, ...]
    couplings: tuple[Coupling, ...] = ()
    wrist_joints: tuple[str, ...] = ()
    finger_axis: Vec3 = (0.0, 0.0, 1.0)
    tip_radius: float = 0.008
    mount_pose: Pose = field(default_factory=lambda: Pose((0.0, 0.0, 0.0)))  # hand root in flange frame
    description: str = ""
    source: str = ""


# ---------------------------------------------------------------------------------------------
# objects and scenes (conventions.md)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ObjectSpec(Record):
    """A mesh plus its sidecar, as loaded: ``mesh`` is the path, ``sha256`` its content hash."""

    name: str
    mesh: str
    mass: float
    sha256: str
    friction: float | None = None
    category: str | None = None
    units: str = "m"
    description: str = ""


@dataclass(frozen=True)
class Table(Record):
    size: Vec3  # x, y, thickness
    height: float  # z of the table top
    center: Vec2  # x, y of the table centre in the world (its friction is FrictionSpec.object_table)


@dataclass(frozen=True)
class RobotSpec(Record):
    arm: str  # URDF path, or "pybullet_data:kuka_iiwa/model.urdf"
    hand: str  # hand name or path of a hand spec
    base_pose: Pose
    shoulder_link: str = "lbr_iiwa_link_2"
    flange_link: str = "lbr_iiwa_link_7"
    home: JointState | None = None


@dataclass(frozen=True)
class PlacementRegion(Record):
    """Where objects are placed: a rectangle of ``size`` centred at ``center`` (world x-y)."""

    center: Vec2
    size: Vec2
    count: int = 18
    seed: int = 0
    yaw_range: Vec2 = (-math.pi, math.pi)
    reachability: str = "redraw"  # out-of-reach poses are redrawn
    max_draws: int = 1000


@dataclass(frozen=True)
class FrictionSpec(Record):
    hand_object: float = 1.0
    object_table: float = 0.3


@dataclass(frozen=True)
class Scene(Record):
    name: str
    table: Table
    robot: RobotSpec
    placement: PlacementRegion
    friction: FrictionSpec
    gravity: Vec3 = (0.0, 0.0, -9.81)
    description: str = ""
