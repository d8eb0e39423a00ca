"""Object meshes with their sidecars, and scene YAML files, turned into model objects.

An object is a mesh file that trimesh reads plus a sidecar ``NAME.yaml`` beside it
(conventions.md, "Objects"). The object frame is the mesh file's own frame after unit
conversion; nothing here moves the mesh. A scene is a YAML mapping that parses as
:class:`pregrasp_cli.model.Scene` and passes the semantic checks of :func:`check_scene`.

Every problem a user can cause raises :class:`~pregrasp_cli.errors.InputError` naming the file
and, where there is one, the field. trimesh's own exceptions, log records and warnings never
reach the user. This module does not import pybullet.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import logging
import math
import os
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
import yaml

from pregrasp_cli import constants
from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import matrix_to_pose, yaw_transform
from pregrasp_cli.model import ObjectSpec, Pose, Scene
from pregrasp_cli.planio import sha256_file

#: File name endings read as meshes (conventions.md); matched case-insensitively.
MESH_EXTENSIONS = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")
#: Keys a sidecar may hold.
SIDECAR_FIELDS = ("mass", "friction", "category", "units", "description", "source")
#: Length units a sidecar may declare, with their factor to metres.
UNIT_SCALE = {"m": 1.0, "mm": 0.001}
#: Reachability rules a scene may name: redraw out-of-reach poses, or keep every draw.
REACHABILITY_RULES = ("redraw", "ignore")
#: A mesh (or its hull) enclosing less than this many cubic metres has no usable volume.
MIN_VOLUME = 1e-10
PYBULLET_DATA_PREFIX = "pybullet_data:"


# ---------------------------------------------------------------------------------------------
# objects
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LoadedObject:
    """An object ready for planning: its spec and its mesh in metres, in the file's own frame.

    ``mesh.density`` is set so that the mass properties match ``spec.mass``. ``mass_source`` is
    ``"mesh"`` when the mesh is watertight, else ``"convex_hull"``: the volume, centre of mass and
    inertia then come from the convex hull, because an open surface encloses no volume.
    """

    spec: ObjectSpec
    mesh: trimesh.Trimesh
    mass_source: str = "mesh"

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def mass(self) -> float:
        return self.spec.mass

    @property
    def watertight(self) -> bool:
        return bool(self.mesh.is_watertight)

    @property
    def mass_mesh(self) -> trimesh.Trimesh:
        """The closed mesh the mass properties are computed from (the mesh or its hull)."""
        if self.mass_source == "mesh":
            return self.mesh
        hull = self.mesh.convex_hull
        hull.density = self.spec.mass / hull.volume
        return hull

    @property
    def volume(self) -> float:
        """Enclosed volume (m^3) of :attr:`mass_mesh`."""
        return float(self.mass_mesh.volume)

    @property
    def center_mass(self) -> np.ndarray:
        """(3,) centre of mass in the object frame, uniform density."""
        return np.asarray(self.mass_mesh.center_mass, dtype=float)

    @property
    def inertia(self) -> np.ndarray:
        """(3, 3) inertia tensor (kg m^2) about the centre of mass, in object-frame axes."""
        return np.asarray(self.mass_mesh.moment_inertia, dtype=float)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) min and max corner of the axis-aligned bounding box in the object frame."""
        return np.asarray(self.mesh.bounds, dtype=float)

    @property
    def extents(self) -> np.ndarray:
        """(3,) bounding-box size along the object frame's x, y, z."""
        return np.asarray(self.mesh.extents, dtype=float)

    @property
    def resting_offset(self) -> float:
        """Height of the object frame above the support plane when the mesh rests on it (-min z)."""
        return float(-self.mesh.bounds[0, 2]) + 0.0


@contextlib.contextmanager
def _quiet_trimesh() -> Iterator[None]:
    """Keep trimesh's log records and warnings away from the user for the duration."""
    logger = logging.getLogger("trimesh")
    handler = logging.NullHandler()
    logger.addHandler(handler)
    propagate, logger.propagate = logger.propagate, False
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with np.errstate(all="ignore"):
                yield
    finally:
        logger.propagate = propagate
        logger.removeHandler(handler)


def read_yaml(path: str | Path, *, what: str = "file") -> Any:
    """Parse a YAML file safely; syntax errors become InputError with the line number."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{what} not found", file=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {what} ({exc.__class__.__name__}: {exc})", file=path) from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"invalid YAML{where}: {problem}", file=path) from None


def sidecar_path(mesh_path: str | Path) -> Path:
    """The sidecar beside a mesh: same folder, same stem, ``.yaml``."""
    mesh_path = Path(mesh_path)
    return mesh_path.with_name(mesh_path.stem + ".yaml")


def _read_sidecar(path: Path) -> dict[str, Any]:
    data = read_yaml(path, what="sidecar")
    if not isinstance(data, dict):
        raise InputError(f"sidecar must be a mapping of fields, got {type(data).__name__}", file=path)
    unknown = sorted(str(k) for k in data if k not in SIDECAR_FIELDS)
    if unknown:
        raise InputError(f"unknown field (expected one of {', '.join(SIDECAR_FIELDS)})", file=path, field=unknown[0])
    return data


def _positive_number(value: Any, *, file: Path, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"must be a number, got {value!r:.40}", file=file, field=field)
    if value <= 0:
        raise InputError(f"must be > 0, got {value}", file=file, field=field)
    return float(value)


def _optional_str(data: dict[str, Any], key: str, file: Path) -> str | None:
    value = data.get(key)
    if value is not None and not isinstance(value, str):
        raise InputError(f"must be a string, got {value!r:.40}", file=file, field=key)
    return value


def _read_mesh(path: Path) -> trimesh.Trimesh:
    """Load one mesh file as a single Trimesh without processing; wrap every trimesh failure."""
    if path.suffix.lower() not in MESH_EXTENSIONS:
        raise InputError(f"not a mesh file (expected one of {', '.join(MESH_EXTENSIONS)})", file=path)
    try:
        with _quiet_trimesh():
            mesh = trimesh.load(str(path), force="mesh", process=False)
    except ImportError:  # trimesh reached for an optional decoder: the bytes are no mesh it knows
        raise InputError(f"not a readable {path.suffix.lower()} mesh (trimesh does not recognise its contents)",
                         file=path) from None
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise InputError(f"trimesh cannot read this mesh ({exc.__class__.__name__}: {str(exc)[:120]})",
                         file=path) from None
    if not isinstance(mesh, trimesh.Trimesh):
        raise InputError(f"file holds no triangle mesh (got {type(mesh).__name__})", file=path)
    return mesh


def _validated_mesh(mesh: trimesh.Trimesh, path: Path, scale: float, units_given: bool) -> tuple[trimesh.Trimesh, str]:
    """Check and clean a raw mesh; return it in metres with the source of its mass properties."""
    if len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise InputError("mesh has no faces", file=path)
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise InputError("mesh has faces that refer to vertices it does not have", file=path)
    if not np.all(np.isfinite(vertices)):
        bad = int(np.count_nonzero(~np.all(np.isfinite(vertices), axis=1)))
        raise InputError(f"mesh has {bad} vertices with NaN or infinite coordinates", file=path)
    with _quiet_trimesh():
        mesh = trimesh.Trimesh(vertices * scale, faces, process=True, validate=True)
        mesh.merge_vertices(merge_tex=True, merge_norm=True)
    if len(mesh.faces) == 0:
        raise InputError("mesh has no faces that are not degenerate", file=path)
    extent = float(np.max(mesh.extents))
    if extent > constants.MAX_OBJECT_EXTENT:
        hint = "" if units_given else "; if it is in millimetres, add 'units: mm' to its sidecar"
        raise InputError(
            f"mesh is {extent:g} m across, more than {constants.MAX_OBJECT_EXTENT:g} m{hint}", file=path, field="units"
        )
    with _quiet_trimesh():
        if mesh.is_watertight:
            if not mesh.is_winding_consistent:
                trimesh.repair.fix_winding(mesh)
            if mesh.volume < 0:
                mesh.invert()
            volume, source = float(mesh.volume), "mesh"
        else:
            try:
                volume = float(mesh.convex_hull.volume)
            except Exception:  # qhull refuses flat or degenerate point sets
                volume = 0.0
            source = "convex_hull"
    if not math.isfinite(volume) or volume < MIN_VOLUME:
        what = "encloses" if source == "mesh" else "and its convex hull enclose"
        raise InputError(f"mesh {what} no volume ({volume:.3g} m^3)", file=path)
    return mesh, source


def load_object(path: str | Path, *, mass: float | None = None) -> LoadedObject:
    """Load a mesh and its sidecar (conventions.md, "Objects").

    Parameters
    ----------
    path : mesh file (``.obj .stl .ply .off .glb .gltf``).
    mass : kg; overrides the sidecar's mass, and makes a sidecar optional.

    Returns
    -------
    LoadedObject with the mesh in metres in the file's own frame and ``mesh.density`` set so that
    the mass properties give ``mass``.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("mesh file not found" if not path.exists() else "not a file", file=path)
    side = sidecar_path(path)
    data = _read_sidecar(side) if side.is_file() else None
    if mass is not None:
        mass = _positive_number(mass, file=path, field="mass")
    elif data is None:
        raise InputError(f"no sidecar {side.name} beside the mesh and no mass given", file=path)
    elif "mass" not in data:
        raise InputError("missing required field (kg)", file=side, field="mass")
    else:
        mass = _positive_number(data["mass"], file=side, field="mass")
    data = data or {}
    units = data.get("units", "m")
    if units not in UNIT_SCALE:
        raise InputError(f"must be one of {', '.join(UNIT_SCALE)}, got {units!r:.20}", file=side, field="units")
    friction = data.get("friction")
    if friction is not None:
        friction = _positive_number(friction, file=side, field="friction")
    category = _optional_str(data, "category", side)
    description = _optional_str(data, "description", side) or ""
    _optional_str(data, "source", side)

    mesh, source = _validated_mesh(_read_mesh(path), path, UNIT_SCALE[units], "units" in data)
    mesh.density = mass / (float(mesh.volume) if source == "mesh" else float(mesh.convex_hull.volume))
    spec = ObjectSpec(
        name=path.stem,
        mesh=str(path.resolve()),
        mass=mass,
        sha256=sha256_file(path),
        friction=friction,
        category=category,
        units=units,
        description=description,
    )
    return LoadedObject(spec=spec, mesh=mesh, mass_source=source)


def is_mesh_file(path: Path) -> bool:
    return path.is_file() and path.suffix.lower() in MESH_EXTENSIONS and not path.name.startswith(".")


def discover_objects(paths: Iterable[str | Path], *, mass: float | None = None) -> list[LoadedObject]:
    """Load meshes and folders of meshes (a folder: every mesh directly in it), sorted by name.

    A mesh without a sidecar is an error unless ``mass`` is given. Two objects with the same name
    are an error (their outputs would collide).
    """
    files: list[Path] = []
    paths = list(paths)
    if not paths:
        raise InputError("no mesh files or folders given")
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            found = sorted(f for f in p.iterdir() if is_mesh_file(f))
            if not found:
                raise InputError(f"folder holds no mesh files ({', '.join(MESH_EXTENSIONS)})", file=p)
            files.extend(found)
        elif p.exists():
            files.append(p)
        else:
            raise InputError("mesh file or folder not found", file=p)
    objects = [load_object(f, mass=mass) for f in dict.fromkeys(f.resolve() for f in files)]
    objects.sort(key=lambda o: (o.name, o.spec.mesh))
    for a, b in zip(objects, objects[1:]):
        if a.name == b.name:
            raise InputError(f"two objects are named {a.name!r} (also {a.spec.mesh})", file=b.spec.mesh)
    return objects


# ---------------------------------------------------------------------------------------------
# scenes
# ---------------------------------------------------------------------------------------------


def resolve_resource(value: str, base: Path) -> Path:
    """``pybullet_data:REL`` -> pybullet_data path; a relative path -> relative to ``base``."""
    if value.startswith(PYBULLET_DATA_PREFIX):
        import pybullet_data  # the data package only; it does not import pybullet

        return Path(pybullet_data.getDataPath()) / value[len(PYBULLET_DATA_PREFIX):]
    p = Path(os.path.expanduser(value))
    return p if p.is_absolute() else (base / p).resolve()


def check_scene(scene: Scene, file: str | Path | None = None, *, where: str = "") -> None:
    """Semantic checks a well-typed scene must also pass; raise InputError naming the field
    (prefixed by ``where.``: the scene embedded in a plan is ``scene``)."""

    def need(cond: bool, field: str, message: str) -> None:
        if not cond:
            raise InputError(message, file=file, field=f"{where}.{field}" if where else field)

    t, pl, fr = scene.table, scene.placement, scene.friction
    for i, s in enumerate(t.size):
        need(s > 0, f"table.size[{i}]", f"must be > 0, got {s}")
    need(t.height > 0, "table.height", f"must be > 0, got {t.height}")
    for i, s in enumerate(pl.size):
        need(s > 0, f"placement.size[{i}]", f"must be > 0, got {s}")
    need(pl.count >= 1, "placement.count", f"must be >= 1, got {pl.count}")
    need(pl.max_draws >= pl.count, "placement.max_draws", f"must be >= placement.count ({pl.count})")
    need(pl.yaw_range[0] <= pl.yaw_range[1], "placement.yaw_range", "must be [min, max] with min <= max")
    need(pl.seed >= 0, "placement.seed", "must be >= 0")
    need(pl.reachability in REACHABILITY_RULES, "placement.reachability",
         f"must be one of {', '.join(REACHABILITY_RULES)}, got {pl.reachability!r}")
    half_t = np.asarray(t.size[:2]) / 2
    lo = np.asarray(pl.center) - np.asarray(pl.size) / 2
    hi = np.asarray(pl.center) + np.asarray(pl.size) / 2
    inside = np.all(lo >= np.asarray(t.center) - half_t - 1e-9) and np.all(hi <= np.asarray(t.center) + half_t + 1e-9)
    need(bool(inside), "placement", "the placement region must lie on the table top")
    need(fr.object_table > 0, "friction.object_table", f"must be > 0, got {fr.object_table}")
    need(fr.hand_object > fr.object_table, "friction.hand_object",
         f"must exceed friction.object_table ({fr.object_table}) or the hand cannot slide the object")
    need(scene.gravity[2] < 0, "gravity", "must point down (negative z)")
    need(bool(scene.robot.hand), "robot.hand", "must name a hand or a hand spec file")


def load_scene(path: str | Path) -> Scene:
    """Read a scene YAML, check it, and resolve ``robot.arm`` (and a hand given as a path).

    ``robot.arm`` may be ``pybullet_data:REL`` (kept as written, so that plans stay portable
    between machines) or a path relative to the scene file (made absolute). A ``robot.hand`` that names an existing file
    relative to the scene folder is made absolute too; a bare hand name is kept.
    """
    path = Path(path)
    data = read_yaml(path, what="scene")
    if not isinstance(data, dict):
        raise InputError(f"scene must be a mapping of fields, got {type(data).__name__}", file=path)
    scene = Scene.from_dict(data, file=str(path))
    check_scene(scene, path)
    arm = resolve_resource(scene.robot.arm, path.parent)
    if not arm.is_file():
        raise InputError(f"arm URDF not found: {arm}", file=path, field="robot.arm")
    hand = scene.robot.hand
    if hand.startswith(PYBULLET_DATA_PREFIX) or any(c in hand for c in "/\\") or hand.endswith((".yaml", ".urdf")):
        hand_path = resolve_resource(hand, path.parent)
        if not hand_path.is_file():
            raise InputError(f"hand spec not found: {hand_path}", file=path, field="robot.hand")
        hand = str(hand_path)
    arm_ref = scene.robot.arm if scene.robot.arm.startswith(PYBULLET_DATA_PREFIX) else str(arm)
    robot = dataclasses.replace(scene.robot, arm=arm_ref, hand=hand)
    return dataclasses.replace(scene, robot=robot)


# ---------------------------------------------------------------------------------------------
# placements
# ---------------------------------------------------------------------------------------------


def object_pose_on_table(obj: LoadedObject, scene: Scene, x: float, y: float, yaw: float) -> Pose:
    """World pose of the object frame at (x, y), turned by ``yaw`` about z, mesh resting on the table top."""
    z = scene.table.height + obj.resting_offset
    return matrix_to_pose(yaw_transform(float(x), float(y), z, float(yaw)))


def placement_rng(obj_name: str, seed: int) -> np.random.Generator:
    """A Generator seeded by the scene seed and a stable (sha256) hash of the object name."""
    digest = hashlib.sha256(obj_name.encode("utf-8")).digest()
    return np.random.default_rng([int(seed), int.from_bytes(digest[:8], "little")])


#: A mesh whose footprint centre lies farther than this (m) from its frame's origin gets a hint in
#: the placement error: placements put the frame's origin, not the mesh, in the rectangle.
OFF_ORIGIN_HINT = 0.1


def _off_origin_hint(obj: LoadedObject) -> str:
    lo, hi = obj.mesh.bounds
    d = float(np.hypot(*((lo + hi)[:2] / 2)))
    if d <= OFF_ORIGIN_HINT:
        return ""
    return (f" (the mesh lies {d:.2f} m from its frame's origin in x-y, and placements put that origin in "
            f"the placement rectangle: centre the mesh on its origin)")


def sample_placements(
    obj: LoadedObject,
    scene: Scene,
    reachable: Callable[[Pose], bool] | None = None,
    *,
    scene_file: str | Path | None = None,
    first: int | None = None,
) -> list[Pose]:
    """Draw ``scene.placement.count`` resting poses uniformly in the placement rectangle and yaw range.

    With reachability ``redraw`` and a ``reachable`` test, poses it refuses are drawn again; after
    ``placement.max_draws`` draws in all an InputError names ``placement.max_draws``. The draws
    depend only on the seed and the object's name, never on the order objects are processed.
    ``first``: only the first that many poses (at most ``count``), the same as the full list's
    first ones, drawn (and tested) without the rest.
    """
    pl = scene.placement
    rng = placement_rng(obj.name, pl.seed)
    cx, cy = pl.center
    sx, sy = pl.size
    test = reachable if pl.reachability == "redraw" else None
    wanted = pl.count if first is None else min(int(first), pl.count)
    poses: list[Pose] = []
    draws = 0
    while len(poses) < wanted:
        if draws >= pl.max_draws:
            raise InputError(
                f"only {len(poses)} of {wanted} poses for {obj.name!r} were reachable after {draws} draws"
                + _off_origin_hint(obj),
                file=scene_file,
                field="placement.max_draws",
            )
        draws += 1
        x = cx + rng.uniform(-sx / 2, sx / 2)
        y = cy + rng.uniform(-sy / 2, sy / 2)
        yaw = rng.uniform(pl.yaw_range[0], pl.yaw_range[1])
        pose = object_pose_on_table(obj, scene, x, y, yaw)
        if test is None or test(pose):
            poses.append(pose)
    return poses
