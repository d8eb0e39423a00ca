"""Benchmark of `plan` on objects outside the bundled set: ten simple shapes none of the templates,
examples or tests were tuned on, planned and then re-checked by `pregrasp verify`, through the CLI.

The shapes (``SHAPES``, trimesh primitives written with their sidecars into a temporary folder):
a sphere, a standing bottle, a thin plate, a small cube, a long bar, a ring (torus), an L bracket
(two overlapping boxes), a cone, a thick-walled tube (annulus) and a box given in millimetres.
Runs ``pregrasp plan DIR --poses N -o OUT`` (default scene, default seed, ``--workers`` processes)
and ``pregrasp verify OUT``, and prints per trial: the category, success, time and the plan's own
reason, then the counts and the median trial time. Every failure is one the plan reports; the
verify run shows the reports are consistent with the plans' physics.

Run: ``python benchmarks/bench_unseen.py [--poses N] [--workers W] [--keep DIR]``.
A private template database and cache are used (a temporary folder).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: name -> (trimesh.creation call, its arguments, mass kg, extra sidecar keys)
SHAPES = {
    "sphere": ("icosphere", {"subdivisions": 3, "radius": 0.04}, 0.2, {}),
    "bottle": ("cylinder", {"radius": 0.035, "height": 0.22, "sections": 48}, 0.5, {}),
    "plate": ("box", {"extents": (0.15, 0.10, 0.005)}, 0.1, {}),
    "cube": ("box", {"extents": (0.05, 0.05, 0.05)}, 0.1, {}),
    "bar": ("box", {"extents": (0.25, 0.04, 0.04)}, 0.3, {}),
    "ring": ("torus", {"major_radius": 0.05, "minor_radius": 0.012}, 0.1, {}),
    "bracket": (None, {}, 0.2, {}),
    "cone": ("cone", {"radius": 0.05, "height": 0.12}, 0.3, {}),
    "annulus": ("annulus", {"r_min": 0.03, "r_max": 0.045, "height": 0.09}, 0.25, {}),
    "mmbox": ("box", {"extents": (80.0, 60.0, 40.0)}, 0.4, {"units": "mm"}),
}


def write_shapes(folder: Path) -> None:
    import trimesh
    import yaml

    for name, (maker, kwargs, mass, extra) in SHAPES.items():
        if maker is None:  # the L bracket: a 120 mm arm and a 100 mm arm, 30 mm square
            mesh = trimesh.util.concatenate([
                trimesh.creation.box((0.12, 0.03, 0.03)),
                trimesh.creation.box((0.03, 0.10, 0.03)).apply_translation((0.045, 0.035, 0.0))])
        else:
            mesh = getattr(trimesh.creation, maker)(**kwargs)
        mesh.export(folder / f"{name}.{'stl' if extra.get('units') else 'obj'}")
        (folder / f"{name}.yaml").write_text(yaml.safe_dump({"mass": mass, **extra}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--keep", type=Path, default=None, help="write the shapes and plans here (default: a temp folder)")
    args = ap.parse_args()
    root = args.keep or Path(tempfile.mkdtemp(prefix="bench_unseen_"))
    shapes, out = root / "shapes", root / "plans"
    shapes.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault("PREGRASP_DB", str(root / "db.sqlite"))
    env.setdefault("XDG_CACHE_HOME", str(root / "cache"))
    write_shapes(shapes)
    cli = [sys.executable, "-m", "pregrasp_cli", "--quiet"]
    t0 = time.perf_counter()
    subprocess.run([*cli, "plan", str(shapes), "--poses", str(args.poses), "--workers", str(args.workers),
                    "-o", str(out)], env=env, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    times, ok = [], 0
    for f in sorted(out.glob("*-*.json")):
        p = json.loads(f.read_text())
        t = sum(v for v in p.get("timings", {}).values() if isinstance(v, (int, float)))
        times.append(t)
        ok += bool(p["result"]["success"])
        print(f"{f.stem:12s} {str(p.get('classify', {}).get('category')):10s} "
              f"{'ok  ' if p['result']['success'] else 'FAIL'} {t:7.1f} s  {p['result']['reason'][:110]}")
    report = subprocess.run([*cli, "verify", str(out)], env=env, capture_output=True, text=True)
    counts = json.loads(report.stdout)["counts"] if report.stdout.strip() else {}
    print(f"successes {ok} of {len(times)}; median trial {statistics.median(times):.2f} s; batch wall {wall:.0f} s "
          f"with {args.workers} workers; verify: {counts} (exit {report.returncode})")


if __name__ == "__main__":
    main()
