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
Where the hand goes (approach and closing directions, target poses, refinement levels) is
:mod:`.grasp_directions`; finger closing is :mod:`.grasp_closing`.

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
from pregrasp_cli.geometry import canonical_frame, pose_to_matrix, project_to_surface
from pregrasp_cli.model import Contact, GraspType, JointState, Pose
from pregrasp_cli.phases.grasp_closing import CONTACT_TOL, FingerClosing
from pregrasp_cli.phases.grasp_contacts import HullSet, link_cores, link_region, region_contacts
from pregrasp_cli.phases.grasp_directions import GraspDirections
from pregrasp_cli.phases.grasp_frame import GraspFrame
from pregrasp_cli.phases.grasp_reach import ArmReach, free_approach_start
from pregrasp_cli.phases.grasp_rays import Ray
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


class GraspSampler(GraspDirections, FingerClosing):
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
