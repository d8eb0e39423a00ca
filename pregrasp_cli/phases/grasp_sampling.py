"""Kinematic grasp sampling for one grasp type (method.md A9, after Berenson et al.).

Every template has a grasp frame (:mod:`pregrasp_cli.phases.grasp_frame`): a grasp centre
between the thumb and the active fingertips, a closing axis from thumb to fingers and an approach
axis. A sample maps that frame onto the object: the template's ``approach`` (object canonical
frame, :func:`pregrasp_cli.geometry.canonical_frame`) gives the approach direction, a *closing
direction* across the object is one of the object's box axes orthogonal to it (the shortest ones
first, so that boxes are taken across their short dimension and flat objects at the table edge
with the thumb under and the fingers on top), the approach is swung about the closing direction
and pitched by a few degrees, and the grasp point is shifted along the remaining axis. The hand,
fingers at ``joints_open``, starts ``STANDOFF`` back along the approach from the pose that puts
the grasp centre ``GRASP_DEPTH`` inside the face met along the approach (from the side and from
above alike: a tall object's top is far above its box centre), and moves forward (conservative
advancement, every step by arm IK) until a hand link touches the object or the table, or, from
above, the grasp centre reaches the box centre. Each finger then closes from ``joints_open``
towards ``joints_closed`` and stops at the object, the table or another finger (a step that would
push it in is bisected).

At a table edge (the object overhangs it by more than ``EDGE_OVERHANG``) side approaches come
from the overhang first: straight across the edge, then along it both ways. A ``fingers``
template (the edge pinch) puts the closed thumb tip under the middle of the overhang, closes
straight up (thumb below, fingers on top) and lowers the palm onto the object instead of moving
along the approach. A sample is kept when the robot is collision-free
(table, object and self-collision of every link pair, finger on finger included: the arm
trajectory planner refuses such a goal) and has at least two contacts; it is
rated by :func:`pregrasp_cli.quality.evaluate_grasp`, a link lying on the object by the extreme
points of its contact region (:mod:`.grasp_contacts`). A stable sample keeps where its approach
starts for the arm planner (``GraspSample.pregrasp``: the start pose, else the approach's first
configuration where the whole robot is free, else none; :func:`.grasp_reach.free_approach_start`).
Finger closing is :mod:`.grasp_closing`.

Refinement levels (A9, "refine the sampling resolution"): level 0 tries the two best
(approach, closing) directions straight; level 1 adds every direction but the mirrored template
approach, swings of +-25 deg and offsets of +-25%; level 2 all directions, swings of +-50 deg,
pitches of +-20 deg and offsets of +-40%, then the approach rays over the mesh surface of
:mod:`.grasp_rays` (``palm`` templates).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.geometry import canonical_frame, chord_midpoint, pose_to_matrix, project_to_surface
from pregrasp_cli.model import Contact, GraspType, JointState, Pose
from pregrasp_cli.phases.grasp_closing import CONTACT_TOL, FingerClosing
from pregrasp_cli.phases.grasp_contacts import HullSet, link_cores, link_region, region_contacts
from pregrasp_cli.phases.grasp_frame import GraspFrame, grasp_frame
from pregrasp_cli.phases.grasp_reach import ArmReach, free_approach_start
from pregrasp_cli.phases.grasp_rays import RAYS_PER_LEVEL, Ray, surface_rays
from pregrasp_cli.quality import GraspQuality, evaluate_grasp

# -- sampling ---------------------------------------------------------------------------------

#: Distance (m) the hand starts back along the approach from its target pose.
STANDOFF = 0.08
#: Contacts closer than this on the same link are merged (m).
CONTACT_MERGE = 0.004
MAX_APPROACH_STEPS = 40
#: Farthest hand-object (and hand-table) distance the approach asks pybullet for (m).
APPROACH_RANGE = 0.5
#: Rate a link lying on the object by its whole contact region (:mod:`.grasp_contacts`), not one point.
CONTACT_REGIONS = True
#: Skip the arm IK of start poses the arm cannot reach (:mod:`.grasp_reach`; same answers, faster).
REACH_PREFILTER = True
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


@dataclass
class GraspSample:
    """One adapted sample: where the hand is, its joints, its contacts and their quality."""

    grasp_type: str
    level: int
    index: int
    closing: int  # index into GraspSampler.directions(grasp)
    swing: float  # rad about the closing direction
    pitch: float  # rad about the third axis
    offset: float  # fraction of the object's extent along the third axis
    hand_pose: np.ndarray  # (4, 4) world pose of the palm link
    joints: JointState  # arm and hand
    contacts: list[Contact] = field(default_factory=list)
    quality: GraspQuality | None = None
    reason: str = ""
    closing_world: tuple[float, float, float] = (0.0, 0.0, 0.0)
    approach_world: tuple[float, float, float] = (0.0, 0.0, 0.0)
    surface_gap: float = 0.0  # m: largest distance of a contact from the true mesh surface
    surface_tolerance: float = constants.SURFACE_TOLERANCE
    pregrasp: JointState | None = None  # the approach's start, hand at joints_open (free_approach_start)

    @property
    def stable(self) -> bool:
        """Force closure, with every contact on the object's real surface (not only its collision hulls)."""
        return (self.quality is not None and self.quality.force_closure
                and self.surface_gap <= self.surface_tolerance)

    @property
    def epsilon(self) -> float:
        return 0.0 if self.quality is None else float(self.quality.epsilon_l1)

    def describe(self) -> dict:
        return {"level": self.level, "index": self.index, "closing": list(self.closing_world),
                "approach": list(self.approach_world),
                "swing": self.swing, "pitch": self.pitch, "offset": self.offset}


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


class GraspSampler(FingerClosing):
    """Samples and adapts one grasp type on a World whose object is ``body`` at ``object_pose``.

    Parameters
    ----------
    world : pregrasp_cli.sim.World
        Robot (arm + hand) and the object ``body``; the World is left with the last sample's joints.
    body : int
        Object body id.
    object_pose : Pose
        Pose of the object (mesh frame).
    vertices : (n, 3) float
        Object mesh vertices in the object frame.
    center_local : (3,) float
        Centre of mass in the object frame.
    mu : float
        Friction coefficient of the quality metric.
    arm_seed : JointState
        Arm configuration the first IK of every sample starts from.
    """

    def __init__(self, world, body: int, object_pose: Pose, vertices: np.ndarray, center_local: np.ndarray,
                 mu: float, arm_seed: JointState, mesh=None):
        self.world, self.body, self.mu, self.arm_seed = world, body, float(mu), arm_seed
        self.mesh = mesh  # the true mesh (object frame): contacts must lie on it, not only on the hulls
        decomposed = getattr(world.objects.get(body), "collision", "convex") == "vhacd"
        self.surface_tolerance = (constants.SURFACE_TOLERANCE_DECOMPOSED if decomposed
                                  else constants.SURFACE_TOLERANCE)
        self.T_world_object = pose_to_matrix(object_pose)
        shoulder = world.link_pose(world.scene.robot.shoulder_link)[:3, 3]
        self.canonical = canonical_frame(self.T_world_object, vertices, shoulder)
        v = np.asarray(vertices, dtype=float)
        self.vertices_world = v @ self.T_world_object[:3, :3].T + self.T_world_object[:3, 3]
        self.center = self.T_world_object[:3, :3] @ np.asarray(center_local, dtype=float) + self.T_world_object[:3, 3]
        self.box_center = self.canonical.T_world_canonical[:3, 3]
        self.radius = float(np.max(np.linalg.norm(self.vertices_world - self.box_center, axis=1)))
        self.hand_links = self._hand_links()
        self.finger_links = self._finger_links()
        self._frames: dict[str, GraspFrame] = {}
        # grasp type -> its (approach, closing) pairs and how many come before the mirrored approach
        self._closings: dict[str, tuple[list[tuple[np.ndarray, np.ndarray]], int]] = {}
        (self.edge_normal, self.overhang_vertices, self.overhang_centre, self.edge_line,
         self.edge_outer) = self._edge()
        info = world.objects.get(body)
        self.hulls = (HullSet.of_object(mesh, info.collision, info.decomposition)
                      if CONTACT_REGIONS and mesh is not None and info is not None else None)
        self._cores: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._rays: dict[int, list[Ray]] = {}
        self._last_start: JointState | None = None  # arm joints of the last start pose reached
        #: the arm's exact reach test (None: not an SRS arm): start poses it rules out skip the IK
        self.reach = ArmReach.of_world(world) if REACH_PREFILTER else None

    # -- links ------------------------------------------------------------------------------

    def _hand_links(self) -> list[str]:
        w = self.world
        names = {i: n for n, i in w.link_index.items()}
        arm_idx = {w.joint_index[n] for n in w.arm_joint_names}
        return [names[i] for i in sorted(names) if i >= 0 and i not in arm_idx and i != w.flange]

    # -- poses ------------------------------------------------------------------------------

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

    # -- adaptation -------------------------------------------------------------------------

    def _distance(self, links: list[str] | None = None, limit: float = 0.5, table: bool = False) -> float:
        if links is not None:
            return min(self._link_distances(links, limit, table).values(), default=limit)
        w = self.world
        bodies = (self.body, w.table) if table else (self.body,)
        return min((d for b in bodies for d in w.link_distances(w.robot, b, limit).values()), default=limit)

    def _link_distances(self, links: list[str], limit: float = 0.5, table: bool = False) -> dict[str, float]:
        """Link -> its smallest distance to the object (and the table), ``limit`` when farther."""
        w = self.world
        out = dict.fromkeys(links, limit)
        # one query per body for the whole robot (a query per link costs a call each, ~20 per step)
        for b in (self.body, w.table) if table else (self.body,):
            for link, d in w.link_distances(w.robot, b, limit).items():
                if link in out and d < out[link]:
                    out[link] = d
        return out

    def _may_reach(self, T_palm: np.ndarray) -> bool:
        """False when no arm configuration puts the palm at ``T_palm`` (4, 4) with the hand as it is
        now (:class:`~.grasp_reach.ArmReach`; True when the arm's structure is unknown)."""
        if self.reach is None:
            return True
        w = self.world
        T_flange_palm = np.linalg.solve(w.link_pose(w.flange), w.link_pose(w.hand.palm_link))
        return self.reach.reachable(T_palm @ np.linalg.inv(T_flange_palm))

    def _ik(self, T: np.ndarray, seed: JointState, tries: int) -> JointState | None:
        res = self.world.arm_ik(self.world.hand.palm_link, T, seed=seed, max_tries=tries, rng=0, apply=True,
                                fail_fast=True)
        return res.joints if res.success else None

    def adapt(self, grasp: GraspType, level: int, index: int, spec) -> GraspSample:
        """Approach, close the fingers, collect contacts, check collisions and rate one sample."""
        w = self.world
        ray = spec if isinstance(spec, Ray) else None
        if ray is not None:
            k, swing, pitch, offset = -1, 0.0, 0.0, 0.0
            approach, closing = ray.approach, ray.closing
            T_goal = self.ray_pose(grasp, ray)
        else:
            k, swing, pitch, offset = spec
            approach, closing = self.directions(grasp)[k]
            T_goal = self.target_pose(grasp, closing, swing, pitch, offset, approach)
        d = T_goal[:3, :3] @ self.frame(grasp).approach
        if grasp.hand_approach == "fingers":  # the palm comes down onto the top, the thumb clear below
            d = -(T_goal[:3, :3] @ self.frame(grasp).closing)
        T = T_goal.copy()
        T[:3, 3] -= d * STANDOFF
        sample = GraspSample(grasp.name, level, index, k, swing, pitch, offset, T, w.get_joints(),
                             closing_world=tuple(float(x) for x in closing),
                             approach_world=tuple(float(x) for x in approach))
        w.set_joints(grasp.joints_open)
        if not self._may_reach(T):
            sample.reason = "start pose unreachable"
            return sample
        q_arm = self._ik(T, self.arm_seed, 3)
        if q_arm is None and self._last_start is not None:  # neighbouring samples: the last reached start pose
            q_arm = self._ik(T, self._last_start, 1)
        if q_arm is not None:
            self._last_start = q_arm
        if q_arm is None:
            sample.reason = "start pose unreachable"
            return sample
        if self._distance(self.hand_links, 0.05, table=True) < -constants.MAX_PENETRATION:
            sample.reason = "start pose in collision"
            return sample
        sample.pregrasp, starts = w.get_joints(), []  # starts: the approach's arm configurations
        travel = 0.0
        # a top approach ends with the grasp centre on the box centre at the latest (an edge pinch's
        # centre is at the box centre's height already)
        down = 0.0 if grasp.hand_approach == "fingers" else self.near_part(d)
        limit = STANDOFF + (2 * self.radius if abs(d[2]) < 0.7 or ray is not None else down)
        for _ in range(MAX_APPROACH_STEPS):
            # a query range just past the travel left: a farther hand moves by ``limit - travel`` anyway
            reach = min(APPROACH_RANGE, max(limit - travel, 0.0) + CONTACT_TOL + 1e-3)
            dist = self._distance(self.hand_links, reach, table=True)
            if dist <= CONTACT_TOL or travel >= limit - 1e-9:
                break
            step = min(max(dist - 0.5 * CONTACT_TOL, constants.APPROACH_STEP), limit - travel)
            travel += step
            T = T.copy()
            T[:3, 3] += d * step
            q_arm = self._ik(T, q_arm, 1)
            if q_arm is None:
                sample.reason = "approach left the arm's reach"
                return sample
            starts.append(q_arm)
        sample.hand_pose = w.link_pose(w.hand.palm_link)
        self._close_fingers(grasp)
        sample.joints = w.get_joints()
        hits = w.robot_collisions()  # every pair, finger on finger too (the arm planner refuses those)
        if hits:
            link, other, depth = hits[0]
            sample.reason = f"collision: {link} with {other} ({depth * 1000:.1f} mm)"
            return sample
        sample.contacts = self.contacts()
        if len(sample.contacts) < 2:
            sample.reason = f"{len(sample.contacts)} contact(s)"
            return sample
        sample.quality = evaluate_grasp(sample.contacts, mu=self.mu, center=self.center,
                                        vertices=self.vertices_world, linf=False, quick_reject=True)
        sample.reason = sample.quality.reason
        if sample.quality.force_closure and self.mesh is not None:
            sample.surface_gap = self.surface_gap(sample.contacts)
            sample.surface_tolerance = self.surface_tolerance
            if sample.surface_gap > self.surface_tolerance:
                sample.reason = (f"a contact is {sample.surface_gap * 1000:.1f} mm off the mesh surface "
                                 "(it touches a convex hull bridging a concavity)")
        if sample.stable:
            sample.pregrasp = free_approach_start(w, grasp.joints_open, sample.pregrasp, starts, sample.joints)
        return sample

    def surface_gap(self, contacts: list[Contact]) -> float:
        """Largest distance (m) of the contact points from the true mesh surface (trimesh, object frame)."""
        points = np.array([c.position for c in contacts], dtype=float)
        local = (points - self.T_world_object[:3, 3]) @ self.T_world_object[:3, :3]
        _, _, distance = project_to_surface(self.mesh, local)
        return float(np.max(distance))

    def contacts(self) -> list[Contact]:
        """Hand links within the contact tolerance of the object: merged closest points (world), and
        the extreme points of each touching link's contact region (:mod:`.grasp_contacts`)."""
        w = self.world
        out: list[Contact] = []
        for name in self.hand_links:
            rows = [c for c in w.closest_points(w.robot, self.body, CONTACT_TOL + 1e-3, link_a=name)
                    if c.distance <= CONTACT_TOL]
            if rows and self.hulls is not None:
                rows += self._region(name)
            kept: list[Contact] = []
            for c in sorted(rows, key=lambda c: c.distance):
                if all(np.linalg.norm(np.subtract(c.position, k.position)) > CONTACT_MERGE for k in kept):
                    kept.append(c)
            out.extend(kept)
        return out

    def _region(self, link: str) -> list[Contact]:
        """Extreme points of ``link``'s contact region on the object."""
        if link not in self._cores:
            self._cores[link] = link_cores(self.world.link_shapes(link))
        points, normals = link_region(self._cores[link], self.world.link_pose(link), self.T_world_object,
                                      self.hulls, CONTACT_TOL, self.mesh, self.surface_tolerance)
        return region_contacts(link, points, normals)
