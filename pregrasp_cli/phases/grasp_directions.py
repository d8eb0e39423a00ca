"""Where a grasp sample puts the hand (method.md A9): approach and closing directions, target poses.

The :class:`GraspDirections` half of :class:`~pregrasp_cli.phases.grasp_sampling.GraspSampler`: from
the object's canonical frame and the template's grasp frame (:mod:`.grasp_frame`), the approach
directions to try (the template's, its mirror, and at a table edge the overhang's first), the
closing directions across the object for each (:meth:`GraspDirections.directions`), the palm pose of
one sample (:meth:`GraspDirections.target_pose`) or of a surface ray (:meth:`GraspDirections.ray_pose`),
and what one refinement level tries (:func:`sample_specs`, :data:`LEVELS`). The host class sets
``world``, ``canonical``, ``vertices_world``, ``box_center``, ``T_world_object``, ``mesh`` and the
caches ``_frames``, ``_closings``, ``_rays`` before it uses these, and ``edge_normal`` ..
``edge_outer`` from :meth:`GraspDirections._edge`.
"""

from __future__ import annotations

import numpy as np

from pregrasp_cli.geometry import chord_midpoint
from pregrasp_cli.model import GraspType
from pregrasp_cli.phases.grasp_frame import GraspFrame, grasp_frame
from pregrasp_cli.phases.grasp_rays import RAYS_PER_LEVEL, Ray, surface_rays

#: An object sticking out this far (m) over a table edge is grasped from that edge first.
EDGE_OVERHANG = 0.01
#: The grasp centre is aimed this far (m) into the face met along the approach (the near face from
#: the side, the top from above); the hand then keeps approaching until it touches the object or
#: the table (from the side at most the object's size, from above down to the box centre).
GRASP_DEPTH = 0.02
#: An edge pinch also comes along the object's long axis from its overhanging end
#: (:meth:`GraspSampler.long_axis_in`) when that axis points this much (cosine) across the edge ...
LONG_AXIS_ACROSS = 0.2
#: ... and is at least this many times the next longest (a ruler, not a CD).
LONG_AXIS_RATIO = 2.0
#: (swings deg, pitches deg, offsets as fractions of the object's extent, all closings?) per level
LEVELS = (
    ((0.0,), (0.0,), (0.0,), False),
    ((0.0, 25.0, -25.0), (0.0,), (0.0, 0.25, -0.25), True),
    ((0.0, 25.0, -25.0, 50.0, -50.0), (0.0, 20.0, -20.0), (0.0, 0.2, -0.2, 0.4, -0.4), True),
)


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    return (v * np.cos(angle) + np.cross(axis, v) * np.sin(angle)
            + axis * (axis @ v) * (1 - np.cos(angle)))


def sample_specs(level: int, n_closings: int) -> list[tuple[int, float, float, float]]:
    """(closing index, swing rad, pitch rad, offset fraction) of one refinement level.

    Parameters
    ----------
    level : int
        Refinement level, 0 .. len(LEVELS) - 1 (larger values use the last level).
    n_closings : int
        Number of closing directions of the grasp type on this object (ordered, best first).
    """
    swings, pitches, offsets, every = LEVELS[min(int(level), len(LEVELS) - 1)]
    ks = range(n_closings if every else min(2, n_closings))
    specs = [(k, float(np.radians(s)), float(np.radians(p)), float(o))
             for o in offsets for p in pitches for s in swings for k in ks]
    # nearest to the template first: small offsets, pitches and swings, then the closing order
    specs.sort(key=lambda s: (abs(s[3]) + abs(s[2]) + abs(s[1]), s[0]))
    return specs


class GraspDirections:
    """Approach and closing directions and target poses of one object's grasp samples (a mixin)."""

    def frame(self, grasp: GraspType) -> GraspFrame:
        """The template's grasp frame (cached per grasp type)."""
        if grasp.name not in self._frames:
            keep = self.world.get_joints(self.world.hand_joint_names)
            self._frames[grasp.name] = grasp_frame(self.world, grasp)
            self.world.set_joints(keep)
        return self._frames[grasp.name]

    def approach_world(self, grasp: GraspType) -> np.ndarray:
        """(3,) unit approach direction of ``grasp`` in the world: the template's, from the object's
        canonical frame."""
        d = self.canonical.T_world_canonical[:3, :3] @ np.asarray(grasp.approach, dtype=float)
        return d / np.linalg.norm(d)

    def approaches(self, grasp: GraspType) -> list[np.ndarray]:
        """World approach directions (3,) to try, best first.

        A side approach (``|d_z| < 0.7``) is tried at the overhang first when the object sticks out
        over a table edge: straight into the table across that edge, then along the edge both ways
        (the forearm then lies along the edge instead of reaching back past the robot's base;
        :meth:`target_pose` centres these on the overhang), then the template's, then its mirror
        about the canonical x = y plane (the canonical quadrant puts the shoulder between +x and +y,
        so the template's "away from the shoulder" side is either of the two; used from refinement
        level 2 on, :meth:`n_directions`). Before all of these, a fingers-first approach (the edge
        pinch) also runs along a long object's axis from its overhanging end (:meth:`long_axis_in`),
        unless one of them already runs within 10 deg of it. A top approach is the template's only.
        """
        return self._approaches(grasp)[0]

    def _approaches(self, grasp: GraspType) -> tuple[list[np.ndarray], bool]:
        """:meth:`approaches`, and whether its last one is the mirrored template approach."""
        d = self.approach_world(grasp)
        out = [d]
        mirror = None
        if abs(d[2]) < 0.7:
            a = np.asarray(grasp.approach, dtype=float)
            mirror = self.canonical.T_world_canonical[:3, :3] @ np.array([a[1], a[0], a[2]])
            mirror = mirror / np.linalg.norm(mirror)
            out.append(mirror)
            if self.edge_normal is not None:
                n, h = self.edge_normal, np.linalg.norm(d[:2])
                along = np.cross((0.0, 0.0, 1.0), n)
                edge = [-n * h, along * h, -along * h]
                if grasp.hand_approach == "fingers" and self._outward_fits(grasp):
                    edge.append(n * h)  # also from the table: palm inland, fingers outwards
                for v in edge:
                    v[2] = d[2]
                out[:0] = [v / np.linalg.norm(v) for v in edge]
        kept: list[np.ndarray] = []
        for v in out:
            if all(v @ k < np.cos(np.radians(10.0)) for k in kept):
                kept.append(v)
        inward = self.long_axis_in() if grasp.hand_approach == "fingers" and mirror is not None else None
        if inward is not None:
            inward = inward * np.linalg.norm(d[:2])
            inward[2] = d[2]
            inward = inward / np.linalg.norm(inward)
            if all(inward @ k < np.cos(np.radians(10.0)) for k in kept):
                kept.insert(0, inward)  # fingers along the object from its overhanging end, first
        return kept, kept[-1] is mirror

    def long_axis_in(self) -> np.ndarray | None:
        """(3,) horizontal unit vector along the object's longest box axis from its overhanging end
        towards the table, or None (no edge, no axis twice as long as the others, the axis is vertical
        or runs along the edge)."""
        dims = np.sort(np.asarray(self.canonical.dims, dtype=float))
        if self.edge_normal is None or dims[2] < LONG_AXIS_RATIO * dims[1]:
            return None
        ax = self.canonical.T_world_canonical[:3, :3][:, int(np.argmax(self.canonical.dims))].copy()
        ax[2] = 0.0
        if np.linalg.norm(ax) < 0.5:
            return None
        ax = ax / np.linalg.norm(ax)
        across = float(ax @ self.edge_normal)
        if abs(across) < LONG_AXIS_ACROSS:
            return None
        return -ax if across > 0 else ax

    def _outward_fits(self, grasp: GraspType) -> bool:
        """Whether the object sticks out far enough for a ``fingers`` template pointing outwards: the
        thumb's joints (``heel`` behind the grasp centre) clear the edge face and its tip is still under
        the object."""
        r = self.world.hand.tip_radius
        return self.edge_line + max(self.frame(grasp).heel, 0.0) + r <= self.edge_outer - r

    def directions(self, grasp: GraspType) -> list[tuple[np.ndarray, np.ndarray]]:
        """(approach, closing) world pairs of ``grasp`` (cached): each approach of :meth:`approaches`
        in turn, with its closing directions in the order of :meth:`closings`."""
        if grasp.name not in self._closings:
            approaches, last_is_mirror = self._approaches(grasp)
            pairs, early = [], 0
            for i, d in enumerate(approaches):
                rows = self._closings_for(grasp, d)
                rows.sort(key=lambda t: t[:3])
                pairs += [(d, t[3]) for t in rows]
                if not (last_is_mirror and i == len(approaches) - 1):
                    early = len(pairs)
            self._closings[grasp.name] = (pairs, early)
        return self._closings[grasp.name][0]

    def n_directions(self, grasp: GraspType, level: int) -> int:
        """How many of :meth:`directions` a refinement ``level`` uses: the mirrored template approach
        (last) only from level 2 on."""
        pairs = self.directions(grasp)
        return len(pairs) if level >= 2 else self._closings[grasp.name][1]

    def closings(self, grasp: GraspType) -> list[np.ndarray]:
        """World closing directions (3,) of the first approach: the object's box axes (both signs)
        orthogonal to it, those whose extent fits the open hand first, shortest first; for a vertical
        axis the thumb-under sign (+z) first. A side approach between two box axes (a diagonal wrap)
        also closes horizontally across the approach.
        """
        first = self.directions(grasp)[0][0] if self.directions(grasp) else None
        return [c for d, c in self.directions(grasp) if d is first]

    def _edge(self) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None, float, float]:
        """The table edge the object overhangs most, by more than ``EDGE_OVERHANG``: its outward
        horizontal normal (3,), the object's vertices beyond it (n, 3), the overhang's centre (3,)
        (halfway between the edge and the object's outermost point, at the box centre's height) and
        the offsets along the normal of the edge and of the object's outermost point (m); Nones and 0s
        when the object overhangs no edge. The
        centre lies on the middle of the chord the object's footprint has at that depth."""
        table = self.world.scene.table
        lo = np.asarray(table.center, dtype=float) - 0.5 * np.asarray(table.size[:2], dtype=float)
        hi = np.asarray(table.center, dtype=float) + 0.5 * np.asarray(table.size[:2], dtype=float)
        xy = self.vertices_world[:, :2]
        beyond = [(float(np.max(lo[0] - xy[:, 0])), (-1.0, 0.0)), (float(np.max(xy[:, 0] - hi[0])), (1.0, 0.0)),
                  (float(np.max(lo[1] - xy[:, 1])), (0.0, -1.0)), (float(np.max(xy[:, 1] - hi[1])), (0.0, 1.0))]
        depth, normal = max(beyond)
        if depth <= EDGE_OVERHANG:
            return None, None, None, 0.0, 0.0
        n = np.array([*normal, 0.0])
        outer = float(np.max(self.vertices_world @ n))
        edge = outer - depth
        overhang = self.vertices_world[self.vertices_world @ n > edge]
        middle = 0.5 * (edge + outer)
        # on the object at that depth (for a ruler lying across the edge the vertices' mean is off it)
        chord = chord_midpoint(self.vertices_world, n, middle)
        if chord is None:
            centre = overhang.mean(axis=0)
            chord = (centre + n * (middle - centre @ n))[:2]
        centre = np.array([chord[0], chord[1], self.box_center[2]])
        return n, overhang, centre, float(edge), outer

    def _closings_for(self, grasp: GraspType, d: np.ndarray) -> list[tuple[bool, float, float, np.ndarray]]:
        R = self.canonical.T_world_canonical[:3, :3]
        aperture = self.frame(grasp).aperture
        if grasp.hand_approach == "fingers":  # palm over the top, thumb below: closing straight up
            return [(False, float(self.canonical.dims[2]), 0.0, np.array([0.0, 0.0, 1.0]))]
        out = []
        for i in range(3):
            axis = R[:, i]
            if abs(axis @ d) > 0.5:
                continue
            extent = float(self.canonical.dims[i])
            for sign in ((1.0, -1.0) if i == 2 else (-1.0, 1.0)):
                out.append((extent > aperture - 0.01, extent, -sign if i == 2 else sign, sign * axis))
        if abs(d[2]) < 0.7 and not any(abs(R[:, i] @ d) > 0.95 for i in range(2)):
            # a side approach between two box axes (a wrap from the diagonal): close horizontally across it
            across = np.cross((0.0, 0.0, 1.0), d)
            across = across / np.linalg.norm(across)
            extent = float(np.abs(R.T @ across) @ self.canonical.dims)
            out += [(extent > aperture - 0.01, extent, sign, sign * across) for sign in (-1.0, 1.0)]
        return out

    def target_pose(self, grasp: GraspType, closing: np.ndarray, swing: float, pitch: float,
                    offset: float, approach: np.ndarray | None = None) -> np.ndarray:
        """(4, 4) palm pose putting the grasp centre ``GRASP_DEPTH`` inside the face met along the
        approach (an edge pinch: under the overhang's centre), shifted by ``offset`` (``approach``
        defaults to the template's)."""
        fr = self.frame(grasp)
        d = self.approach_world(grasp) if approach is None else np.asarray(approach, dtype=float)
        c = np.asarray(closing, dtype=float)
        d = d - (d @ c) * c
        d = d / np.linalg.norm(d)
        third = np.cross(c, d)
        if swing:
            d = _rotate(d, c, swing)
        if pitch:
            c, d = _rotate(c, third, pitch), _rotate(d, third, pitch)
        R = fr.rotation_to(c, d)
        R_c = self.canonical.T_world_canonical[:3, :3]
        extent = float(np.abs(R_c.T @ third) @ self.canonical.dims)
        point = self.box_center.copy()
        if grasp.hand_approach == "fingers":
            if self.edge_normal is not None:  # the thumb's closed tip under the middle of the overhang,
                n = self.edge_normal  # clear of the table's edge face by the tip's radius
                point = self.overhang_centre.copy()
                r = self.world.hand.tip_radius
                clear = self.edge_line + r + 0.001
                if d @ n > 0.5 and self._outward_fits(grasp):
                    # fingers outwards from the table: the thumb's joints behind the centre, which close
                    # down past the top, must clear the edge face as well
                    clear = max(clear, self.edge_line + fr.heel + r)
                    chord = chord_midpoint(self.vertices_world, n, clear)
                    if chord is not None:
                        point[:2] = chord
                point = point + n * max(0.0, clear - point @ n)
        elif abs(d[2]) < 0.7:  # from the side: aim at the near part (the overhang at a table edge)
            point = point - d * self.near_part(d)
            if self.edge_normal is not None and abs(d @ self.edge_normal) < 0.3:
                # along the edge: the grasp centre on the middle of the overhang
                n = self.edge_normal
                point = point + n * ((self.overhang_centre - point) @ n)
        else:  # from above: GRASP_DEPTH under the top, so that a tall object's start pose clears it
            point = point - d * self.near_part(d)
        point = point + offset * extent * third
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = point - R @ fr.centre
        return T

    def near_part(self, d: np.ndarray) -> float:
        """How far (m) the grasp centre is moved from the box centre towards the face met along the
        approach ``d`` (3,): half the box's depth along ``d`` less ``GRASP_DEPTH``."""
        depth = float(np.abs(self.canonical.T_world_canonical[:3, :3].T @ d) @ self.canonical.dims) / 2
        return max(0.0, depth - GRASP_DEPTH)

    def specs(self, grasp: GraspType, level: int) -> list:
        """What one refinement ``level`` tries, in order: the template approaches
        (:func:`sample_specs`), then at level 2 the surface rays of :mod:`.grasp_rays` (a
        ``palm`` template with the true mesh known)."""
        out: list = sample_specs(level, self.n_directions(grasp, level))
        if grasp.hand_approach == "palm" and self.mesh is not None:
            out += self.rays(min(int(level), max(RAYS_PER_LEVEL)))
        return out

    def rays(self, level: int) -> list[Ray]:
        """The surface rays of ``level`` (cached; none below level 1)."""
        if level not in self._rays:
            n = RAYS_PER_LEVEL.get(level)
            top = float(self.world.scene.table.height)
            self._rays[level] = [] if n is None else surface_rays(self.mesh, self.T_world_object, top, *n)
        return self._rays[level]

    def ray_pose(self, grasp: GraspType, ray: Ray) -> np.ndarray:
        """(4, 4) palm pose with the grasp centre ``GRASP_DEPTH`` inside the surface along the ray."""
        fr = self.frame(grasp)
        T = np.eye(4)
        T[:3, :3] = fr.rotation_to(ray.closing, ray.approach)
        T[:3, 3] = ray.point + GRASP_DEPTH * ray.approach - T[:3, :3] @ fr.centre
        return T
