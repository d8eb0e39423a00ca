"""What every phase knows about one trial, and the plan envelope built from it.

A *trial* is one object at one initial pose on one scene with one hand. :class:`Trial` holds the
loaded inputs; :func:`envelope` turns it into the conventions.md envelope, and :func:`trial_from_plan`
rebuilds it from a plan file alone (the plan carries the whole scene and the object's mesh path,
hash, mass and pose), so that the next phase, or anyone replaying, needs nothing else.
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pregrasp_cli import assets, hands
from pregrasp_cli.errors import HandError, InputError
from pregrasp_cli.model import HandSpec, Pose, Scene
from pregrasp_cli.planio import input_ref, sha256_file

#: Entries kept per memo of :func:`cached_hand`, :func:`cached_robot_urdf` and :func:`cached_object`.
CACHE_SIZE = 32
_CACHES: dict[str, OrderedDict] = {"hand": OrderedDict(), "urdf": OrderedDict(), "object": OrderedDict()}


def _file_key(path: str | Path) -> tuple[str, str] | None:
    """(absolute path, sha256) of a file, or None if it does not exist."""
    path = Path(path)
    return (str(path.resolve()), sha256_file(path)) if path.is_file() else None


def _memo(kind: str, key, make):
    cache = _CACHES[kind]
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    value = make()
    cache[key] = value
    while len(cache) > CACHE_SIZE:
        cache.popitem(last=False)
    return value


def clear_caches() -> None:
    """Forget every memoised hand spec, robot URDF path and loaded object."""
    for cache in _CACHES.values():
        cache.clear()


def cached_hand(name_or_path: str | Path) -> HandSpec:
    """:func:`hands.load_hand`, memoised by the spec file's path + sha256 and its URDF's sha256.

    A changed file (either) misses the memo, so an edited hand is reloaded and re-validated.
    """
    spec_key = _file_key(hands.hand_spec_path(name_or_path))
    if spec_key is None:
        return hands.load_hand(name_or_path)  # raises the usual HandError
    hit = _CACHES["hand"].get(spec_key)
    if hit is not None and hit[0] == _file_key(hit[1].urdf):
        return _memo("hand", spec_key, lambda: hit)[1]
    spec = hands.load_hand(name_or_path)
    _CACHES["hand"].pop(spec_key, None)
    return _memo("hand", spec_key, lambda: (_file_key(spec.urdf), spec))[1]


def cached_robot_urdf(spec: HandSpec, arm: str | Path) -> Path:
    """:func:`hands.robot_urdf`, memoised by (hand spec, arm) while the returned file exists."""
    key = (spec, str(arm))
    path = _CACHES["urdf"].get(key)
    if path is not None and Path(path).is_file():
        return _memo("urdf", key, lambda: path)
    _CACHES["urdf"].pop(key, None)
    return _memo("urdf", key, lambda: hands.robot_urdf(spec, arm))


def cached_object(path: str | Path, *, mass: float | None = None) -> assets.LoadedObject:
    """:func:`assets.load_object`, memoised by the mesh's path + sha256, the sidecar's sha256 and ``mass``.

    The returned object (and its trimesh mesh) is shared between callers: treat it as read-only.
    """
    mesh_key = _file_key(path)
    if mesh_key is None:
        return assets.load_object(path, mass=mass)  # raises the usual InputError
    sidecar = assets.sidecar_path(path)
    key = (mesh_key, _file_key(sidecar), mass)
    return _memo("object", key, lambda: assets.load_object(path, mass=mass))


@dataclass(frozen=True)
class Trial:
    """One object, one initial pose (None until a pose is chosen), one scene, one hand."""

    scene: Scene
    scene_path: str | None
    hand: HandSpec
    hand_ref: str  # the name or path the hand was loaded from
    robot_urdf: str
    obj: assets.LoadedObject
    pose_initial: Pose | None
    pose_index: int | None
    seed: int

    def with_pose(self, pose: Pose, index: int | None = None) -> Trial:
        return dataclasses.replace(self, pose_initial=pose, pose_index=index)


def _hand_source(scene_path, hand, hand_from) -> tuple[str | None, str]:
    return hand_from or ((None, "--hand") if hand else (scene_path and str(scene_path), "robot.hand"))


def trial_hand(scene: Scene, *, scene_path: str | Path | None = None, hand: str | None = None,
               hand_from: tuple[str | None, str] | None = None) -> HandSpec:
    """The hand a trial plans with (``hand``, else the scene's), an unknown name reported as
    coming from ``hand_from`` (see :func:`make_trial`)."""
    try:
        return cached_hand(hand or scene.robot.hand)
    except HandError as exc:
        if exc.field == "hand" and exc.file is None:  # an unknown name: say where it came from
            exc.file, exc.field = _hand_source(scene_path, hand, hand_from)
        raise


def check_hand_templates(store, scene: Scene, *, scene_path: str | Path | None = None,
                         hand: str | None = None) -> None:
    """InputError, before any trial of ``plan`` or ``bench``, when the template database holds no
    preshape for the hand the trials would plan with: every trial's adapt would find none."""
    spec = trial_hand(scene, scene_path=scene_path, hand=hand)
    made_for = {p.hand for c in store.categories() for p in store.preshapes(c.name)}
    if spec.name not in made_for:
        where = _hand_source(scene_path, hand, None)
        raise InputError(f"the template database has no preshape for the hand {spec.name!r} (its preshapes are "
                         f"for {', '.join(sorted(made_for)) or 'no hand'}): import templates for it with "
                         f"'pregrasp templates import', or plan single grasps with 'pregrasp grasp --strategy'",
                         file=where[0], field=where[1])


def make_trial(
    obj: assets.LoadedObject,
    scene: Scene,
    *,
    scene_path: str | Path | None = None,
    hand: str | None = None,
    seed: int = 0,
    pose: Pose | None = None,
    pose_index: int | None = None,
    hand_from: tuple[str | None, str] | None = None,
) -> Trial:
    """A Trial for ``obj`` on ``scene``; ``hand`` overrides the scene's hand (a name or a spec path).

    ``hand_from`` (file, field) is where an unknown hand name is reported to come from (default:
    ``--hand`` when ``hand`` is given, else the scene file's ``robot.hand``).
    """
    hand_ref = hand or scene.robot.hand
    spec = trial_hand(scene, scene_path=scene_path, hand=hand, hand_from=hand_from)
    urdf = cached_robot_urdf(spec, scene.robot.arm)
    return Trial(
        scene=scene,
        scene_path=None if scene_path is None else str(Path(scene_path).resolve()),
        hand=spec,
        hand_ref=hand_ref,
        robot_urdf=str(urdf),
        obj=obj,
        pose_initial=pose,
        pose_index=pose_index,
        seed=int(seed),
    )


def table_pose(scene: Scene) -> Pose:
    """Pose of the table box's centre in the world (its top is at ``table.height``)."""
    t = scene.table
    return Pose((t.center[0], t.center[1], t.height - t.size[2] / 2.0))


def envelope_sections(trial: Trial) -> dict[str, Any]:
    """The ``inputs``, ``robot``, ``environment``, ``object`` and ``scene`` sections of a plan."""
    scene, spec = trial.scene, trial.obj.spec
    friction = spec.friction if spec.friction is not None else scene.friction.hand_object
    return {
        "inputs": {
            "mesh": input_ref(spec.mesh, spec.sha256),
            "scene": input_ref(trial.scene_path),
        },
        "robot": {
            "urdf": trial.robot_urdf,
            "arm": scene.robot.arm,
            "hand": trial.hand.name,
            "hand_ref": trial.hand_ref,
            "base_pose": scene.robot.base_pose.to_dict(),
            "flange_link": scene.robot.flange_link,
        },
        "environment": {
            "gravity": list(scene.gravity),
            "table": {"pose": table_pose(scene).to_dict(), "size": list(scene.table.size)},
            "friction": {
                "hand_object": scene.friction.hand_object,
                "object_table": scene.friction.object_table,
            },
        },
        "object": {
            "name": spec.name,
            "mesh": spec.mesh,
            "sha256": spec.sha256,
            "mass": spec.mass,
            "friction": friction,
            "category_label": spec.category,
            "pose_initial": None if trial.pose_initial is None else trial.pose_initial.to_dict(),
            "pose_index": trial.pose_index,
        },
        "scene": scene.to_dict(),
    }


def new_trial_plan(trial: Trial, phase: str, *, inputs: dict[str, Any] | None = None) -> dict[str, Any]:
    """A fresh plan for ``trial`` at ``phase``: the envelope of conventions.md plus the whole scene."""
    from pregrasp_cli.planio import new_plan

    sections = envelope_sections(trial)
    plan = new_plan(phase, seed=trial.seed, inputs={**sections["inputs"], **(inputs or {})},
                    robot=sections["robot"], environment=sections["environment"], obj=sections["object"])
    plan["scene"] = sections["scene"]
    return plan


def trial_from_plan(plan: dict[str, Any], source: str) -> Trial:
    """Rebuild the Trial of a plan from the plan alone (mesh file checked against its sha256)."""
    try:
        scene = Scene.from_dict(plan["scene"], file=source, where="scene")
        assets.check_scene(scene, source, where="scene")
        obj_section = plan["object"]
        mesh_path = obj_section["mesh"]
        robot = plan["robot"]
    except KeyError as exc:
        raise InputError("missing required field", file=source, field=str(exc.args[0])) from None
    obj = cached_object(mesh_path, mass=obj_section.get("mass"))
    if obj_section.get("sha256") and obj.spec.sha256 != obj_section["sha256"]:
        raise InputError(
            f"mesh {mesh_path} has changed since the plan was written (sha256 differs)",
            file=source,
            field="object.sha256",
        )
    pose = obj_section.get("pose_initial")
    pose = None if pose is None else Pose.from_dict(pose, file=source, where="object.pose_initial")
    return make_trial(
        obj,
        scene,
        scene_path=(plan.get("inputs", {}).get("scene") or {}).get("path"),
        hand=robot.get("hand_ref") or robot.get("hand"),
        seed=int(plan.get("seed", 0)),
        pose=pose,
        pose_index=obj_section.get("pose_index"),
        hand_from=(source, "robot.hand"),
    )


def open_world(trial: Trial):
    """A kinematic-planning World for ``trial``'s scene and hand (arm + hand URDF); the caller closes it."""
    from pregrasp_cli.sim import World  # the pybullet boundary, imported only when a World is needed

    return World(trial.scene, trial.hand, robot_urdf=trial.robot_urdf)
