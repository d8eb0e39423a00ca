"""Kinematic grasp sampling for one grasp type (method.md A9, after Berenson et al.).

For a grasp type (template) and an object resting at a pose, hand poses are sampled around the
object: the palm approaches along the template's ``approach`` direction (object canonical frame,
:func:`pregrasp_cli.geometry.canonical_frame`), rolled about it by a set of angles, tilted by a few
degrees and shifted sideways. From each start pose the hand (fingers at ``joints_open``) moves
along the approach until it touches the object (conservative advancement: the hand never moves
further than the current hand-object distance, and at least ``APPROACH_STEP``), every step by arm
IK. Then each finger closes on its own along the straight joint-space trajectory from
``joints_open`` to ``joints_closed`` and stops at its first contact. A sample is kept when the
robot is collision-free (table, object, arm and palm; links of two different fingers may touch,
because the hand-authored closed poses let neighbouring fingers brush) and has at least two contacts; it is rated by
:func:`pregrasp_cli.quality.evaluate_grasp`.

Refinement levels (A9, "refine the sampling resolution"): level ``k`` uses ``4 * 2**k`` roll
angles, a ``(2k+1) x (2k+1)`` grid of sideways offsets and, from level 1, tilts of the approach.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pregrasp_cli import constants
from pregrasp_cli.geometry import canonical_frame, hand_rotation, palm_rotation_in_hand, pose_to_matrix
from pregrasp_cli.model import Contact, GraspType, JointState, Pose
from pregrasp_cli.quality import GraspQuality, evaluate_grasp

#: Palm-frame point standing for the palm centre (same as phases.poses.PALM_CENTRE).
PALM_CENTRE = np.array([0.0, 0.0, 0.045])
#: Gap (m) between the object's bounding sphere and the palm centre at a start pose.
STANDOFF = 0.06
#: Joint-space steps of the finger-closing trajectory.
CLOSE_STEPS = 16
#: A link closer than this touches (method.md Part C item 3).
CONTACT_TOL = constants.CONTACT_DISTANCE
#: Contacts closer than this on the same link are merged (m).
CONTACT_MERGE = 0.004
MAX_APPROACH_STEPS = 40
TILTS_DEG = (0.0, 20.0, -20.0)


@dataclass
class GraspSample:
    """One adapted sample: where the hand is, its joints, its contacts and their quality."""

    grasp_type: str
    level: int
    index: int
    roll: float
    tilt: float
    offset: tuple[float, float]
    hand_pose: np.ndarray  # (4, 4) world pose of the palm link
    joints: JointState  # arm and hand
    contacts: list[Contact] = field(default_factory=list)
    quality: GraspQuality | None = None
    reason: str = ""

    @property
    def stable(self) -> bool:
        return self.quality is not None and self.quality.force_closure

    @property
    def epsilon(self) -> float:
        return 0.0 if self.quality is None else float(self.quality.epsilon_l1)


def _perp_basis(d: np.ndarray, hint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (3,) orthogonal to ``d`` and each other; the first along ``hint``'s part."""
    u = hint - (hint @ d) * d
    if np.linalg.norm(u) < 1e-6:
        u = np.eye(3)[int(np.argmin(np.abs(d)))]
        u = u - (u @ d) * d
    u = u / np.linalg.norm(u)
    return u, np.cross(d, u)


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    return (v * np.cos(angle) + np.cross(axis, v) * np.sin(angle)
            + axis * (axis @ v) * (1 - np.cos(angle)))


def sample_specs(level: int, rng: np.random.Generator) -> list[tuple[float, float, tuple[float, float]]]:
    """(roll rad, tilt rad, (offset u, offset v) as fractions of the object's size) of one level.

    Parameters
    ----------
    level : int
        Refinement level, >= 0.
    rng : numpy.random.Generator
        Jitters the roll angles (by up to a quarter of their spacing) so that levels differ.
    """
    n_roll = 4 * 2 ** level
    spacing = 2 * np.pi / n_roll
    rolls = np.arange(n_roll) * spacing + (rng.uniform(-0.25, 0.25) * spacing if level else 0.0)
    tilts = (0.0,) if level == 0 else TILTS_DEG[: 1 + 2 * min(level, 1)]
    grid = np.linspace(-0.3, 0.3, 2 * level + 1) if level else np.zeros(1)
    specs = []
    for ou in grid:
        for ov in grid:
            for t in tilts:
                for r in rolls:
                    specs.append((float(r), float(np.radians(t)), (float(ou), float(ov))))
    # centre offsets and untilted first: the closest to the template is tried first
    specs.sort(key=lambda s: (abs(s[2][0]) + abs(s[2][1]), abs(s[1])))
    return specs


class GraspSampler:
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
                 mu: float, arm_seed: JointState):
        self.world, self.body, self.mu, self.arm_seed = world, body, float(mu), arm_seed
        self.T_world_object = pose_to_matrix(object_pose)
        shoulder = world.link_pose(world.scene.robot.shoulder_link)[:3, 3]
        self.canonical = canonical_frame(self.T_world_object, vertices, shoulder)
        v = np.asarray(vertices, dtype=float)
        self.vertices_world = v @ self.T_world_object[:3, :3].T + self.T_world_object[:3, 3]
        self.center = self.T_world_object[:3, :3] @ np.asarray(center_local, dtype=float) + self.T_world_object[:3, 3]
        self.box_center = self.canonical.T_world_canonical[:3, 3]
        self.radius = float(np.max(np.linalg.norm(self.vertices_world - self.box_center, axis=1)))
        hand = world.hand
        self.R_hand_palm = palm_rotation_in_hand(hand.approach_axis, hand.finger_axis)
        self.hand_links = self._hand_links()
        self.finger_links = self._finger_links()

    # -- links ------------------------------------------------------------------------------

    def _hand_links(self) -> list[str]:
        w = self.world
        names = {i: n for n, i in w.link_index.items()}
        arm_idx = {w.joint_index[n] for n in w.arm_joint_names}
        return [names[i] for i in sorted(names) if i >= 0 and i not in arm_idx and i != w.flange]

    def _finger_links(self) -> dict[str, list[str]]:
        """Finger name -> its links (children of its joints, and links fixed below them)."""
        w = self.world
        names = {i: n for n, i in w.link_index.items()}
        out = {}
        for f in w.hand.fingers:
            own = {w.joint_index[j] for j in f.joints}
            links = set(own)
            changed = True
            while changed:
                changed = False
                for child, parent in w._parent.items():
                    if parent in links and child not in links:
                        links.add(child)
                        changed = True
            out[f.name] = [names[i] for i in sorted(links)]
        return out

    def _finger_pair(self, a: str, b: str) -> bool:
        """True for two links of different fingers (the templates' closed poses let fingers touch)."""
        fa = next((f for f, links in self.finger_links.items() if a in links), None)
        fb = next((f for f, links in self.finger_links.items() if b in links), None)
        return fa is not None and fb is not None and fa != fb

    # -- poses ------------------------------------------------------------------------------

    def approach_world(self, grasp: GraspType) -> np.ndarray:
        """(3,) unit approach direction of ``grasp`` in the world."""
        d = self.canonical.T_world_canonical[:3, :3] @ np.asarray(grasp.approach, dtype=float)
        return d / np.linalg.norm(d)

    def start_pose(self, grasp: GraspType, roll: float, tilt: float, offset: tuple[float, float]) -> np.ndarray:
        """(4, 4) world pose of the palm link at the start of one sample's approach."""
        d = self.approach_world(grasp)
        R_c = self.canonical.T_world_canonical[:3, :3]
        u, v = _perp_basis(d, R_c[:, 0] if abs(d[2]) > 0.7 else np.array([0.0, 0.0, 1.0]))
        if tilt:
            d = _rotate(d, v, tilt)
            u, v = _perp_basis(d, u)
        w = np.cos(roll) * u + np.sin(roll) * v
        R_world_palm = hand_rotation(d, w) @ self.R_hand_palm
        dims = self.canonical.dims
        target = (self.box_center + offset[0] * float(np.max(dims)) * u + offset[1] * float(np.max(dims)) * v
                  - d * (self.radius + STANDOFF))
        T = np.eye(4)
        T[:3, :3] = R_world_palm
        T[:3, 3] = target - R_world_palm @ PALM_CENTRE
        return T

    # -- adaptation -------------------------------------------------------------------------

    def _distance(self, links: list[str] | None = None, limit: float = 0.5) -> float:
        w = self.world
        if links is None:
            rows = w.closest_points(w.robot, self.body, limit)
        else:
            rows = [c for n in links for c in w.closest_points(w.robot, self.body, limit, link_a=n)]
        return min((c.distance for c in rows), default=limit)

    def _ik(self, T: np.ndarray, seed: JointState, tries: int) -> JointState | None:
        res = self.world.arm_ik(self.world.hand.palm_link, T, seed=seed, max_tries=tries, rng=0, apply=True)
        return res.joints if res.success else None

    def adapt(self, grasp: GraspType, level: int, index: int, spec) -> GraspSample:
        """Approach, close the fingers, collect contacts, check collisions and rate one sample."""
        w = self.world
        roll, tilt, offset = spec
        T = self.start_pose(grasp, roll, tilt, offset)
        sample = GraspSample(grasp.name, level, index, roll, tilt, offset, T, w.get_joints())
        w.set_joints(grasp.joints_open)
        q_arm = self._ik(T, self.arm_seed, 3)
        if q_arm is None:
            sample.reason = "start pose unreachable"
            return sample
        d = self.approach_dir_of(T)
        travel, touched = 0.0, False
        max_travel = 2 * self.radius + STANDOFF
        for _ in range(MAX_APPROACH_STEPS):
            dist = self._distance(self.hand_links)
            if dist <= CONTACT_TOL:
                touched = True
                break
            step = max(dist - 0.5 * CONTACT_TOL, constants.APPROACH_STEP)
            if travel + step > max_travel:
                break
            travel += step
            T = T.copy()
            T[:3, 3] += d * step
            q_arm = self._ik(T, q_arm, 1)
            if q_arm is None:
                sample.reason = "approach left the arm's reach"
                return sample
        if not touched:
            sample.reason = "the hand never touched the object"
            return sample
        sample.hand_pose = w.link_pose(w.hand.palm_link)
        self._close_fingers(grasp)
        sample.joints = w.get_joints()
        hits = [h for h in w.robot_collisions() if not self._finger_pair(h[0], h[1])]
        if hits:
            link, other, depth = hits[0]
            sample.reason = f"collision: {link} with {other} ({depth * 1000:.1f} mm)"
            return sample
        sample.contacts = self.contacts()
        if len(sample.contacts) < 2:
            sample.reason = f"{len(sample.contacts)} contact(s)"
            return sample
        sample.quality = evaluate_grasp(sample.contacts, mu=self.mu, center=self.center,
                                        vertices=self.vertices_world, linf=False)
        sample.reason = sample.quality.reason
        return sample

    def approach_dir_of(self, T_world_palm: np.ndarray) -> np.ndarray:
        """(3,) world approach direction of a palm pose (the hand's approach axis)."""
        a = T_world_palm[:3, :3] @ np.asarray(self.world.hand.approach_axis, dtype=float)
        return a / np.linalg.norm(a)

    def _close_fingers(self, grasp: GraspType) -> None:
        """Close each finger along open -> closed; a joint stops once a link at or below it touches.

        Joints of a finger are frozen from the base outwards: when a link touches the object, its
        own joint and every joint nearer the palm stop, the more distal ones keep closing
        (GraspIt-style breakaway), so that a finger wraps instead of stopping at its first touch.
        A step that would push a link through the surface is undone.
        """
        w = self.world
        q_open, q_closed = grasp.joints_open.as_map(), grasp.joints_closed.as_map()
        slaves = {c.joint for c in w.hand.couplings}
        chains = {f.name: [j for j in f.joints if j not in slaves] for f in w.hand.fingers}
        frozen = {name: 0 for name in chains}  # number of frozen joints from the base
        link_of = {name: [self._links_below(j) for j in chain] for name, chain in chains.items()}
        for k in range(1, CLOSE_STEPS + 1):
            a = k / CLOSE_STEPS
            for name, chain in chains.items():
                if frozen[name] >= len(chain):
                    continue
                free = chain[frozen[name]:]
                prev = dict(zip(free, w.get_joints(free).positions))
                w.set_joints({j: q_open.get(j, prev[j]) + a * (q_closed.get(j, prev[j]) - q_open.get(j, prev[j]))
                              for j in free})
                for i in range(frozen[name], len(chain)):
                    dist = self._distance(link_of[name][i], 0.05)
                    if dist < -constants.MAX_PENETRATION:
                        w.set_joints({j: prev[j] for j in chain[i:]})
                    if dist <= CONTACT_TOL:
                        frozen[name] = i + 1
                        break

    def _links_below(self, joint: str) -> list[str]:
        """Links moved by ``joint`` only up to the next free joint (its own segment and fixed children)."""
        w = self.world
        names = {i: n for n, i in w.link_index.items()}
        free = {w.joint_index[j] for j in w.hand_joint_names} - {w.joint_index[c.joint] for c in w.hand.couplings}
        start = w.joint_index[joint]
        links, todo = [start], [start]
        while todo:
            parent = todo.pop()
            for child, par in w._parent.items():
                if par == parent and child not in free:
                    links.append(child)
                    todo.append(child)
        return [names[i] for i in links]

    def contacts(self) -> list[Contact]:
        """Hand links within the contact tolerance of the object: merged closest points (world)."""
        w = self.world
        out: list[Contact] = []
        for name in self.hand_links:
            rows = [c for c in w.closest_points(w.robot, self.body, CONTACT_TOL + 1e-3, link_a=name)
                    if c.distance <= CONTACT_TOL]
            kept: list[Contact] = []
            for c in sorted(rows, key=lambda c: c.distance):
                if all(np.linalg.norm(np.subtract(c.position, k.position)) > CONTACT_MERGE for k in kept):
                    kept.append(c)
            out.extend(kept)
        return out
