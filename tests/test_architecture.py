"""The layering of style.md, checked by walking the imports of every module."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "pregrasp_cli"
MODULES = sorted(p for p in PKG.rglob("*.py"))

#: foreign library -> the only modules (relative to the package) allowed to import it
EXCLUSIVE = {
    "pybullet": ("sim",),
    "pybullet_data": ("sim", "hands", "assets"),  # the data package only (no pybullet import)
    "pybullet_utils": ("sim",),
    "sqlalchemy": ("store",),
    "click": ("cli",),
}

#: a module may import pregrasp modules of its own level or below, never above
LEVELS = {
    "errors": 0, "constants": 0, "model": 1, "results": 1, "geometry": 2, "features": 3,
    "assets": 3, "planio": 3, "store": 3, "templates_io": 3, "classifier": 3, "qp": 3,
    "grasp_features": 3, "motion": 3, "strategies": 4, "sim": 3, "quality": 3, "hands": 3,
    "console": 4, "phases": 5, "render": 5, "verify": 6, "cli": 7, "__main__": 8, "__init__": 0,
}


def module_name(path: Path) -> str:
    rel = path.relative_to(PKG).with_suffix("")
    return ".".join(rel.parts)


def imports_of(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def top(name: str) -> str:
    return name.split(".")[0]


@pytest.mark.parametrize("path", MODULES, ids=module_name)
def test_foreign_libraries_stay_behind_their_boundary(path):
    own = top(module_name(path))
    for name in imports_of(path):
        allowed = EXCLUSIVE.get(top(name))
        if allowed is not None:
            assert own in allowed, f"{module_name(path)} imports {name}; only {allowed} may"


@pytest.mark.parametrize("path", MODULES, ids=module_name)
def test_imports_flow_one_way(path):
    own = top(module_name(path))
    level = LEVELS.get(own)
    assert level is not None, f"add {own} to LEVELS in this test"
    for name in imports_of(path):
        if not name.startswith("pregrasp_cli."):
            continue
        dep = name.split(".")[1]
        if dep == own:
            continue
        assert LEVELS.get(dep, 99) <= level, f"{module_name(path)} (level {level}) imports {name}"


@pytest.mark.parametrize("path", MODULES, ids=module_name)
def test_modules_stay_small(path):
    assert len(path.read_text().splitlines()) <= 600


#: modules of phases/ that every phase may use (not phases themselves): the trial context, poses, a
#: grasp type's frame on the hand, and whether a final region holds a grasp that spans the object
SHARED_PHASE_MODULES = {"context", "poses", "grasp_frame", "region_fit"}


def test_phases_do_not_import_each_other_or_the_cli():
    for path in (PKG / "phases").glob("*.py"):
        for name in imports_of(path):
            assert not name.startswith(("click", "rich", "pregrasp_cli.cli", "pregrasp_cli.console"))
            if name.startswith("pregrasp_cli.phases.") and path.stem != "plan":
                other = name.split(".")[2]
                same_phase = other.split("_")[0] == path.stem.split("_")[0]  # grasp_sampling -> grasp_lift
                assert other in SHARED_PHASE_MODULES or same_phase, (
                    f"{path.name} imports another phase: {name}")
