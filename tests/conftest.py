"""Shared pytest fixtures: temporary user folders and small mesh files on disk."""

from __future__ import annotations

from pathlib import Path

import pytest
import trimesh
import yaml


@pytest.fixture
def tmp_env(tmp_path, monkeypatch) -> dict[str, Path]:
    """Point PREGRASP_DB, XDG_DATA_HOME and XDG_CACHE_HOME at fresh folders under ``tmp_path``."""
    paths = {
        "PREGRASP_DB": tmp_path / "env" / "pregrasp.sqlite",
        "XDG_DATA_HOME": tmp_path / "env" / "data",
        "XDG_CACHE_HOME": tmp_path / "env" / "cache",
    }
    for folder in (paths["XDG_DATA_HOME"], paths["XDG_CACHE_HOME"]):
        folder.mkdir(parents=True)
    for key, value in paths.items():
        monkeypatch.setenv(key, str(value))
    return paths


@pytest.fixture
def write_object(tmp_path):
    """Factory: ``write_object(mesh, name="thing", sidecar={...} | None, ext="obj", folder=None) -> Path``.

    Exports a trimesh mesh and, unless ``sidecar`` is None, a sidecar YAML beside it.
    """

    def write(mesh: trimesh.Trimesh, name: str = "thing", sidecar: dict | None = None, ext: str = "obj",
              folder: Path | None = None) -> Path:
        folder = Path(folder or tmp_path / "objects")
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{name}.{ext}"
        mesh.export(path)
        if sidecar is not None:
            (folder / f"{name}.yaml").write_text(yaml.safe_dump(sidecar))
        return path

    return write


@pytest.fixture
def box_mesh_file(write_object) -> Path:
    """A 0.10 x 0.06 x 0.04 m box (``box.obj``) centred at the origin, sidecar mass 0.2 kg, category light_box."""
    return write_object(trimesh.creation.box((0.10, 0.06, 0.04)), "box",
                        {"mass": 0.2, "category": "light_box", "description": "test box"})


@pytest.fixture
def edge_sampler():
    """``make(store, name, x, y, yaw, overhang) -> (world, GraspSampler)``: a bundled object placed so that
    ``overhang`` of its x extent sticks out over the near table edge (None: at x, y on the table)."""
    import sys

    from pregrasp_cli import assets, constants
    from pregrasp_cli.phases.context import make_trial, open_world
    from pregrasp_cli.phases.grasp import _setup
    from pregrasp_cli.phases.grasp_sampling import GraspSampler
    from pregrasp_cli.phases.poses import arm_ready

    sys.path.insert(0, str(constants.REPO_ROOT / "benchmarks"))
    from bench_grasp import place

    def make(store, name, x, y, yaw, overhang):
        scene = assets.load_scene(constants.DEFAULT_SCENE)
        t = make_trial(assets.load_object(constants.BUNDLED_OBJECTS / f"{name}.obj"), scene)
        world = open_world(t)
        pose = (place(t.obj, scene, x, y, yaw, overhang) if overhang
                else assets.object_pose_on_table(t.obj, scene, x, y, yaw))
        body = _setup(world, t, pose)
        s = GraspSampler(world, body, pose, t.obj.mesh.vertices, t.obj.mesh.center_mass, 1.0, arm_ready(world),
                         mesh=t.obj.mesh)
        return world, s
    return make
