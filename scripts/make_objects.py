#!/usr/bin/env python
"""Generate the bundled object meshes and sidecars (deterministic, boolean-free).

Writes ``objects/NAME.obj`` + ``objects/NAME.yaml`` for the 8 test objects of method.md A11 and
``objects/examples/NAME.obj`` + ``.yaml`` for the 8 database examples. Every mesh is a procedurally
generated stand-in with the real object's dimensions (metres), standing upright with its own z up,
built as a single closed surface from revolved profiles, extruded polygons (own ear clipping, no
shapely) and lofted cross-section rings. The water jug's handle is the one exception: a separate
closed tube whose ends are sunk into the body (noted in its sidecar).

Run from the checkout root::

    python scripts/make_objects.py [--out objects]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import trimesh
import yaml

ROOT = Path(__file__).resolve().parent.parent

# ---------------------------------------------------------------------------------------------
# construction helpers
# ---------------------------------------------------------------------------------------------


def _finish(vertices, faces) -> trimesh.Trimesh:
    """Build a mesh, orient it outwards and check that it is a closed, consistent surface."""
    mesh = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces, np.int64), process=True)
    if mesh.volume < 0:
        mesh.invert()
    if not (mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0):
        raise RuntimeError("construction produced an open or inconsistent mesh")
    return mesh


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _ccw(poly, ccw: bool = True) -> np.ndarray:
    poly = np.asarray(poly, float)
    return poly if (_signed_area(poly) > 0) == ccw else poly[::-1]


def _point_in_triangle(p, a, b, c) -> bool:
    def cross(o, u, v):
        return (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])

    d1, d2, d3 = cross(a, b, p), cross(b, c, p), cross(c, a, p)
    return d1 >= -1e-15 and d2 >= -1e-15 and d3 >= -1e-15


def ear_clip(points: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangulate a simple CCW polygon (n, 2); bridged duplicate points are allowed."""
    idx = list(range(len(points)))
    tris = []
    while len(idx) > 3:
        m = len(idx)
        for k in range(m):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % m]
            a, b, c = points[i0], points[i1], points[i2]
            if (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) <= 1e-14:
                continue  # reflex or degenerate corner
            corners = (a, b, c)
            blocked = False
            for j in idx:
                if j in (i0, i1, i2):
                    continue
                p = points[j]
                if any(np.allclose(p, q, atol=1e-12) for q in corners):
                    continue
                if _point_in_triangle(p, a, b, c):
                    blocked = True
                    break
            if not blocked:
                tris.append((i0, i1, i2))
                idx.pop(k)
                break
        else:
            raise RuntimeError("ear clipping failed: polygon not simple")
    tris.append(tuple(idx))
    return tris


def _bridge(outer: np.ndarray, hole: np.ndarray) -> np.ndarray:
    """Join a CW hole to a CCW outer loop by a zero-width bridge (one polygon)."""
    i = int(np.argmax(hole[:, 0]))  # rightmost hole vertex
    right = outer[:, 0] > hole[i, 0]
    d = np.where(right, np.linalg.norm(outer - hole[i], axis=1), np.inf)
    j = int(np.argmin(d))
    hole_loop = np.vstack([hole[i:], hole[: i + 1]])
    return np.vstack([outer[: j + 1], hole_loop, outer[j:]])


def prism(outer, height: float, holes=()) -> trimesh.Trimesh:
    """Extrude a polygon (n, 2) in x-y from z = 0 to ``height`` (holes allowed)."""
    outer = _ccw(outer, True)
    holes = [_ccw(h, False) for h in holes]
    loops = [outer, *holes]
    flat = np.vstack(loops)
    n = len(flat)
    verts = np.vstack([np.c_[flat, np.zeros(n)], np.c_[flat, np.full(n, height)]])
    faces = []
    start = 0
    for loop in loops:
        k = len(loop)
        for i in range(k):
            a, b = start + i, start + (i + 1) % k
            faces += [(a, b, b + n), (a, b + n, a + n)]
        start += k
    cap = outer
    for h in holes:
        cap = _bridge(cap, h)
    # map cap points back to vertex indices
    lookup = {tuple(np.round(p, 12)): i for i, p in enumerate(flat)}
    ids = [lookup[tuple(np.round(p, 12))] for p in cap]
    for t in ear_clip(cap):
        i0, i1, i2 = (ids[v] for v in t)
        faces.append((i0 + n, i1 + n, i2 + n))  # top, CCW seen from +z
        faces.append((i2, i1, i0))  # bottom
    return _finish(verts, faces)


def loft(rings: list[np.ndarray]) -> trimesh.Trimesh:
    """Close a stack of rings (each (n, 3), corresponding points) with quads and two fan caps."""
    rings = [np.asarray(r, float) for r in rings]
    n = len(rings[0])
    verts = np.vstack([*rings, rings[0].mean(axis=0), rings[-1].mean(axis=0)])
    c0, c1 = len(verts) - 2, len(verts) - 1
    faces = []
    for r in range(len(rings) - 1):
        for i in range(n):
            a, b = r * n + i, r * n + (i + 1) % n
            faces += [(a, b, b + n), (a, b + n, a + n)]
    last = (len(rings) - 1) * n
    for i in range(n):
        faces.append((c0, (i + 1) % n, i))
        faces.append((c1, last + i, last + (i + 1) % n))
    return _finish(verts, faces)


def rounded_rect(w: float, d: float, r: float, k: int = 6) -> np.ndarray:
    """(4k, 2) CCW rounded rectangle centred at the origin; corner radius ``r``."""
    r = max(min(r, w / 2 - 1e-6, d / 2 - 1e-6), 1e-5)
    pts = []
    centres = [(w / 2 - r, d / 2 - r), (-w / 2 + r, d / 2 - r), (-w / 2 + r, -d / 2 + r), (w / 2 - r, -d / 2 + r)]
    for q, (cx, cy) in enumerate(centres):
        for t in np.linspace(0, math.pi / 2, k):
            a = q * math.pi / 2 + t
            pts.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    return np.array(pts)


def rounded_slab(w, d, h, r_corner, r_edge, k=6, m=4) -> trimesh.Trimesh:
    """A box w x d x h (z from 0) with rounded vertical corners and rounded top/bottom edges."""
    rings = []
    phis = np.linspace(0, math.pi / 2, m)
    levels = [(r_edge * (1 - math.sin(p)), r_edge * (1 - math.cos(p))) for p in phis]
    levels += [(inset, h - z) for inset, z in reversed(levels)]
    for inset, z in levels:
        ring = rounded_rect(w - 2 * inset, d - 2 * inset, r_corner - inset, k)
        rings.append(np.c_[ring, np.full(len(ring), z)])
    return loft(rings)


def revolve(profile, sections: int = 48) -> trimesh.Trimesh:
    """Revolve a (radius, z) profile about z; ends on the axis give a closed solid."""
    mesh = trimesh.creation.revolve(np.asarray(profile, float), sections=sections)
    return _finish(mesh.vertices, mesh.faces)


def arc(cx, cy, r, a0, a1, n):
    t = np.linspace(a0, a1, n)
    return np.c_[cx + r * np.cos(t), cy + r * np.sin(t)]


def to_xz(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Turn a prism extruded along z of a profile drawn in (x, z) into one extruded along y."""
    # (x, y, z) -> (x, -z, y) maps profile-y to world z; shift to centre the width on y = 0
    R = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)
    mesh = mesh.copy()
    mesh.apply_transform(R)
    mesh.apply_translation([0, -mesh.bounds[:, 1].mean(), 0])
    return mesh


def center_xy(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Centre the bounding box in x-y and put the lowest point at z = 0."""
    b = mesh.bounds
    mesh.apply_translation([-(b[0, 0] + b[1, 0]) / 2, -(b[0, 1] + b[1, 1]) / 2, -b[0, 2]])
    return mesh


# ---------------------------------------------------------------------------------------------
# the objects
# ---------------------------------------------------------------------------------------------


def make_cd():
    r_in, r_out, t = 0.0075, 0.060, 0.0012
    return revolve([(r_in, 0), (r_out, 0), (r_out, t), (r_in, t), (r_in, 0)], sections=64)


def make_ruler():
    # cross-section in (y, z): 30 mm wide, 3 mm thick, one long edge bevelled to 1 mm
    section = [(-0.015, 0), (0.015, 0), (0.015, 0.001), (0.007, 0.003), (-0.015, 0.003)]
    mesh = prism(section, 0.300)  # extruded along z, section in x-y
    R = np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)  # (x,y,z)->(z,x,y)
    mesh.apply_transform(R)
    return center_xy(mesh)


def make_baseball_bat():
    # (radius, s) along the bat axis: knob, 25 mm handle, taper, 63 mm barrel, rounded end cap
    L = 0.71
    prof = [(0.0, 0.0), (0.018, 0.0), (0.0215, 0.004), (0.0215, 0.010), (0.016, 0.016), (0.0125, 0.022)]
    prof += [(0.0125, 0.20), (0.0135, 0.28), (0.017, 0.36), (0.024, 0.43), (0.029, 0.48), (0.0315, 0.52)]
    cap = [(0.0315 * math.cos(a), L - 0.012 + 0.012 * math.sin(a)) for a in np.linspace(0.0, math.pi / 2, 6)]
    prof += [(0.0315, L - 0.012), *cap[1:-1], (0.0, L)]
    mesh = revolve(prof, sections=32)
    R = np.array([[0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1]], float)  # axis z -> x
    mesh.apply_transform(R)
    return center_xy(mesh)


def make_stapler():
    # side profile in (x, z): base plate with anvil, hinge block at the back, top arm over a gap
    p = [(0.003, 0.0), (0.157, 0.0), (0.160, 0.003), (0.160, 0.006), (0.156, 0.009), (0.030, 0.009)]
    p += [(0.030, 0.024), (0.150, 0.026), (0.156, 0.028), (0.158, 0.034), (0.157, 0.044)]
    p += [(0.150, 0.049), (0.120, 0.052), (0.080, 0.054), (0.040, 0.055), (0.015, 0.054)]
    p += [(0.006, 0.050), (0.001, 0.042), (0.0, 0.030), (0.0, 0.003)]
    return center_xy(to_xz(prism(p, 0.040)))


def make_dictionary():
    # cross-section in (y, z): covers overhang the page block at the fore-edge, rounded spine at -y
    spine = arc(-0.079, 0.030, 0.030, math.pi / 2, 3 * math.pi / 2, 11)
    spine[:, 0] = -0.079 + (spine[:, 0] + 0.079) * 0.2  # 6 mm deep bulge
    sec = [(-0.079, 0.0), (0.085, 0.0), (0.085, 0.003), (0.082, 0.0035), (0.082, 0.0565), (0.085, 0.057)]
    sec += [(0.085, 0.060), *map(tuple, spine[:-1])]
    mesh = prism(sec, 0.240)
    R = np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)
    mesh.apply_transform(R)
    return center_xy(mesh)


def make_food_box():
    levels = [  # z, width, depth, corner radius: tapered tub, lid lip, lid top
        (0.000, 0.176, 0.126, 0.016),
        (0.004, 0.184, 0.134, 0.020),
        (0.072, 0.194, 0.144, 0.024),
        (0.073, 0.200, 0.150, 0.027),
        (0.083, 0.200, 0.150, 0.027),
        (0.086, 0.196, 0.146, 0.025),
        (0.090, 0.188, 0.138, 0.021),
    ]
    rings = [np.c_[rounded_rect(w, d, r, 8), np.full(32, z)] for z, w, d, r in levels]
    return loft(rings)


def make_cookie_tin():
    prof = [(0, 0), (0.0960, 0), (0.0970, 0.0012), (0.0970, 0.0740), (0.1000, 0.0750), (0.1000, 0.0890)]
    prof += [(0.0985, 0.0900), (0.0, 0.0900)]
    return revolve(prof, sections=64)


def _superellipse(a: float, p: float, n: int, spout: float = 0.0) -> np.ndarray:
    t = np.linspace(0, 2 * math.pi, n, endpoint=False)
    r = a / (np.abs(np.cos(t)) ** p + np.abs(np.sin(t)) ** p) ** (1 / p)
    r = r + spout * np.clip(-np.cos(t), 0, None) ** 12  # a pouring lip towards -x
    return np.c_[r * np.cos(t), r * np.sin(t)]


def make_water_jug():
    n = 48
    levels = [  # z, half-size, superellipse exponent (5: rounded square, 2: circle), spout
        (0.000, 0.061, 5.0, 0), (0.004, 0.065, 5.0, 0), (0.140, 0.065, 5.0, 0), (0.175, 0.061, 3.5, 0),
        (0.205, 0.054, 2.4, 0), (0.230, 0.043, 2.0, 0), (0.250, 0.033, 2.0, 0), (0.262, 0.030, 2.0, 0.004),
        (0.274, 0.031, 2.0, 0.012), (0.280, 0.029, 2.0, 0.014),
    ]
    rings = [np.c_[_superellipse(a, p, n, s), np.full(n, z)] for z, a, p, s in levels]
    body = loft(rings)
    # handle: a 22 mm tube along a cubic Bezier in the x-z plane, both ends sunk into the body
    P = np.array([(0.030, 0.232), (0.125, 0.250), (0.135, 0.110), (0.045, 0.105)])
    t = np.linspace(0, 1, 24)[:, None]
    path = (1 - t) ** 3 * P[0] + 3 * (1 - t) ** 2 * t * P[1] + 3 * (1 - t) * t**2 * P[2] + t**3 * P[3]
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    rings = []
    for (x, z), (tx, tz) in zip(path, tangent):
        normal = np.array([-tz, 0, tx])  # in the x-z plane, perpendicular to the path
        binormal = np.array([0.0, 1.0, 0.0])
        a = np.linspace(0, 2 * math.pi, 12, endpoint=False)[:, None]
        rx, ry = 0.011, 0.009  # oval section
        rings.append(np.array([x, 0, z]) + rx * np.cos(a) * normal + ry * np.sin(a) * binormal)
    handle = loft(rings)
    return trimesh.util.concatenate([body, handle])


def make_credit_card():
    ring = rounded_rect(0.0856, 0.05398, 0.00318, 8)
    return loft([np.c_[ring, np.zeros(32)], np.c_[ring, np.full(32, 0.00076)]])


def make_house_key():
    # outline in (x, y): round bow with a 6 mm hole, blade with cuts along its lower edge
    th = math.asin(0.004 / 0.012)
    bow = arc(0.012, 0.0, 0.012, th, 2 * math.pi - math.asin(0.0045 / 0.012), 28)
    cuts_x = np.linspace(0.026, 0.052, 8)
    lower = [(x, -0.0045 if i % 2 == 0 else -0.0025) for i, x in enumerate(cuts_x)]
    outline = [*map(tuple, bow), (0.0235, -0.0045), *lower, (0.0565, -0.0030), (0.0600, 0.0010)]
    outline += [(0.0580, 0.0040), (0.0235, 0.0040)]
    hole = arc(0.008, 0.0, 0.003, 0, 2 * math.pi, 17)[:-1]
    return center_xy(prism(np.array(outline), 0.0025, holes=[hole]))


def make_tape_dispenser():
    # side profile in (x, z): heavy base, round hump holding the roll at the back, cutter nose in front
    hump = arc(0.045, 0.035, 0.035, math.radians(50), math.pi, 12)
    p = [(0.004, 0.0), (0.146, 0.0), (0.150, 0.004), (0.150, 0.030), (0.146, 0.037), (0.130, 0.041)]
    p += [(0.095, 0.050), *map(tuple, hump), (0.0, 0.030), (0.0, 0.004)]
    return center_xy(to_xz(prism(p, 0.060)))


def make_cassette_tape():
    return center_xy(rounded_slab(0.110, 0.070, 0.017, 0.003, 0.0015))


def make_keyboard():
    # wedge section in (y, z): 18 mm at the front (-y), 30 mm at the back, rounded edges
    sec = [(-0.061, 0.0), (0.060, 0.0), (0.065, 0.005), (0.065, 0.026), (0.061, 0.030), (-0.059, 0.018)]
    sec += [(-0.063, 0.016), (-0.065, 0.012), (-0.065, 0.004)]
    mesh = prism(np.array(sec), 0.440)
    R = np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)
    mesh.apply_transform(R)
    return center_xy(mesh)


def make_vga_splitter():
    return center_xy(rounded_slab(0.150, 0.100, 0.035, 0.004, 0.002))


def make_sugar_canister():
    prof = [(0, 0), (0.0540, 0), (0.0550, 0.0015), (0.0550, 0.1340), (0.0552, 0.1345), (0.0552, 0.1460)]
    prof += [(0.0500, 0.1500), (0.0300, 0.1520), (0.0120, 0.1525), (0.0120, 0.1590), (0.0100, 0.1600)]
    prof += [(0.0, 0.1600)]
    return revolve(prof, sections=48)


def make_plant_pot():
    # tapered pot (110 mm base, 140 mm rim), rolled rim, filled with soil 15 mm below the rim
    prof = [(0, 0), (0.0540, 0), (0.0550, 0.0015), (0.0672, 0.1180), (0.0700, 0.1190), (0.0700, 0.1300)]
    prof += [(0.0640, 0.1300), (0.0625, 0.1150), (0.0, 0.1150)]
    return revolve(prof, sections=48)


STANDIN = "Procedurally generated stand-in (scripts/make_objects.py) with the real object's dimensions"

# name: (builder, mass kg, category, subfolder, dimensions note)
OBJECTS = {
    "cd": (make_cd, 0.016, "flat", "", "120 mm disc, 15 mm centre hole, 1.2 mm thick"),
    "ruler": (make_ruler, 0.020, "flat", "", "30 cm ruler, 300 x 30 x 3 mm, one bevelled edge"),
    "baseball_bat": (make_baseball_bat, 0.600, "light_box", "",
                     "youth aluminium bat, 0.71 m, 63 mm barrel, 25 mm handle with knob, lying on the table"),
    "stapler": (make_stapler, 0.300, "light_box", "", "desk stapler, 160 x 40 x 55 mm, base plate and top arm"),
    "dictionary": (make_dictionary, 1.500, "heavy_box", "", "book 240 x 170 x 60 mm with a rounded spine"),
    "food_box": (make_food_box, 0.800, "heavy_box", "",
                 "food-storage container 200 x 150 x 90 mm, tapered walls, lid lip"),
    "cookie_tin": (make_cookie_tin, 0.500, "cylinder", "", "round tin 200 mm diameter, 90 mm high, lid rim"),
    "water_jug": (make_water_jug, 1.200, "cylinder", "",
                  "jug 280 mm high, 130 mm rounded-square lower half blending into a round top with a spout; "
                  "the handle is a separate closed tube whose ends are sunk into the body (the mesh volume "
                  "counts the sunk ends twice, about 0.4% of the total)"),
    "credit_card": (make_credit_card, 0.005, "flat", "examples", "ISO/IEC 7810 ID-1 card, 85.60 x 53.98 x 0.76 mm"),
    "house_key": (make_house_key, 0.008, "flat", "examples", "house key 60 x 24 x 2.5 mm, round bow with hole"),
    "tape_dispenser": (make_tape_dispenser, 0.350, "light_box", "examples",
                       "desk tape dispenser 150 x 60 x 70 mm"),
    "cassette_tape": (make_cassette_tape, 0.060, "light_box", "examples", "audio cassette in its case, 110 x 70 x 17 mm"),
    "keyboard": (make_keyboard, 1.000, "heavy_box", "examples", "computer keyboard 440 x 130 x 30 mm, wedge"),
    "vga_splitter": (make_vga_splitter, 0.800, "heavy_box", "examples", "VGA splitter, metal box 150 x 100 x 35 mm"),
    "sugar_canister": (make_sugar_canister, 0.600, "cylinder", "examples",
                       "sugar canister 110 mm diameter, 160 mm high with lid and knob"),
    "plant_pot": (make_plant_pot, 1.000, "cylinder", "examples",
                  "tapered plant pot, 110 mm base, 140 mm rim, 130 mm high, filled with soil"),
}


def sidecar_text(name: str, mass: float, category: str, note: str) -> str:
    data = {
        "mass": mass,
        "category": category,
        "units": "m",
        "description": f"{note}. {STANDIN}.",
        "source": "scripts/make_objects.py",
    }
    return yaml.safe_dump(data, sort_keys=False, width=100)


def _write(path: Path, text: str) -> None:
    if path.exists() and path.read_text() == text:
        return
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def build(out: Path) -> list[dict]:
    """Write all meshes and sidecars below ``out``; return one summary row per object."""
    rows = []
    for name, (builder, mass, category, sub, note) in OBJECTS.items():
        mesh = builder()
        if len(mesh.faces) >= 5000:
            raise RuntimeError(f"{name}: {len(mesh.faces)} faces")
        folder = out / sub if sub else out
        folder.mkdir(parents=True, exist_ok=True)
        obj = trimesh.exchange.obj.export_obj(mesh, include_normals=False, include_texture=False,
                                              header=f"{name}: {STANDIN}", digits=7)
        _write(folder / f"{name}.obj", obj)
        _write(folder / f"{name}.yaml", sidecar_text(name, mass, category, note))
        rows.append({"name": name, "folder": str(folder), "extents": mesh.extents.round(4).tolist(), "mass": mass,
                     "watertight": bool(mesh.is_watertight), "faces": len(mesh.faces),
                     "volume": float(mesh.volume), "components": len(mesh.split(only_watertight=False))})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "objects")
    args = ap.parse_args(argv)
    for r in build(args.out.resolve()):
        ext = " x ".join(f"{e:.4f}" for e in r["extents"])
        sys.stderr.write(f"{r['name']:15s} {ext} m  {r['mass']:.3f} kg  watertight={r['watertight']}  "
                         f"faces={r['faces']}  parts={r['components']}  "
                         f"density={r['mass'] / r['volume']:.0f} kg/m3\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
