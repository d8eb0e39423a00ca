"""The World: one pybullet DIRECT client with a table, a robot (arm + hand) and objects.

Frames: every pose given to or returned by the World is the pose of a *link frame* (the URDF
link frame, or for objects the mesh file's own frame) in the world. pybullet itself reports
bodies by their centre-of-mass frame; the conversion happens here and nowhere else.

Friction: Bullet combines two bodies' lateral friction by multiplying the coefficients. The World
sets the table (and floor) to ``scene.friction.object_table``, every robot link to
``scene.friction.hand_object`` and objects to 1.0 (or their own ``friction``), so that the
effective coefficients are hand-object = ``hand_object`` and object-table = ``object_table``.
``scene.table.friction`` is not used (``scene.friction.object_table`` stands for it).
"""

from __future__ import annotations

import contextlib
import functools
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet
import pybullet_data
import trimesh
from pybullet_utils import bullet_client

from pregrasp_cli import constants
from pregrasp_cli.errors import HandError, InputError, SimulationError
from pregrasp_cli.geometry import invert, make_transform, matrix_to_pose
from pregrasp_cli.model import Contact, FingerSpec, HandSpec, JointState, Pose, Scene
from pregrasp_cli.sim import shapes
from pregrasp_cli.sim.collision import CollisionMixin, fresh_depth
from pregrasp_cli.sim.dynamics import DynamicsMixin, as_matrix, pq as _pq
from pregrasp_cli.sim.ik import IKResult, arm_ik, finger_ik
from pregrasp_cli.sim.shapes import silence_stdout

TIME_STEP = 1.0 / 240.0
SOLVER_ITERATIONS = 50
PEDESTAL_HALF_WIDTH = 0.09  # m
#: Bullet pads convex-hull shapes by a 1 mm margin, which biases every distance; primitives are exact.
COLLISION_MARGIN = 1e-4  # m
_MOVABLE = (pybullet.JOINT_REVOLUTE, pybullet.JOINT_PRISMATIC)


class _Client(bullet_client.BulletClient):
    """``BulletClient`` that keeps each bound function after its first lookup.

    The stock wrapper builds a new ``functools.partial`` on every attribute access; a slide makes
    about 80 000 pybullet calls, and the lookups alone cost about 80 ms of it.
    """

    def __getattr__(self, name):
        attribute = super().__getattr__(name)
        if name != "disconnect" and isinstance(attribute, functools.partial):
            self.__dict__[name] = attribute
        return attribute


def resolve_urdf(spec: str | Path) -> Path:
    """``pybullet_data:REL`` or a path -> an existing absolute path."""
    text = str(spec)
    path = Path(pybullet_data.getDataPath()) / text.split(":", 1)[1] if text.startswith("pybullet_data:") else Path(text)
    if not path.is_file():
        raise InputError(f"URDF not found: {path}", field="robot.arm")
    return path.resolve()


@dataclass(frozen=True)
class ObjectInfo:
    """What the World knows about a dynamic object body."""

    name: str
    mass: float
    T_link_com: np.ndarray  # (4, 4) centre-of-mass frame in the mesh frame
    collision: str  # "convex" | "vhacd" | "convex_fallback"
    hulls: int
    mesh_sha256: str | None
    decomposition: Path | None = None  # the convex decomposition's OBJ when collision == "vhacd"


class World(DynamicsMixin, CollisionMixin):
    """One pybullet client owning the scene; use as a context manager.

    Parameters
    ----------
    scene : Scene
        Table, robot base pose, friction and gravity.
    hand : HandSpec or None
        The mounted hand; None for the bare arm.
    robot_urdf : str or Path, optional
        URDF of the whole robot (arm with the hand mounted). Default: ``scene.robot.arm`` without a
        hand, else ``pregrasp_cli.hands.robot_urdf(hand)``.
    gui : bool
        Connect with the pybullet GUI instead of DIRECT.
    floor : bool
        Add a ground plane at z = 0.
    visuals : bool
        Load visual shapes (pictures need them; physics does not).

    Attributes
    ----------
    stats : collections.Counter
        Physics work done: ``"steps"`` (:meth:`step`) and ``"resets"`` (:meth:`reset_simulation`),
        shared with the :meth:`scratch` World.
    """

    def __init__(self, scene: Scene, hand: HandSpec | None = None, *, robot_urdf: str | Path | None = None,
                 gui: bool = False, floor: bool = True, visuals: bool = True):
        self.scene = scene
        self.hand = hand
        self.stats: Counter = Counter()
        self._scratch: World | None = None
        if robot_urdf is None:
            if hand is None:
                robot_urdf = resolve_urdf(scene.robot.arm)
            else:
                from pregrasp_cli.hands import robot_urdf as _combined  # same layer; only when needed

                robot_urdf = _combined(hand)
        self.robot_urdf = Path(robot_urdf).resolve()
        if not self.robot_urdf.is_file():
            raise HandError(f"robot URDF not found: {self.robot_urdf}", field="robot_urdf")
        self._floor = floor
        self._visuals = visuals
        with silence_stdout():
            self._p = _Client(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        self.client_id: int = self._p._client
        try:
            self._build()
        except Exception:
            self.close()
            raise

    # -- life cycle -------------------------------------------------------------------------

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def connected(self) -> bool:
        return self.client_id >= 0 and pybullet.isConnected(physicsClientId=self.client_id)

    def close(self) -> None:
        """Disconnect the client and the :meth:`scratch` World's (idempotent)."""
        if self._scratch is not None:
            self._scratch.close()
            self._scratch = None
        if self.client_id >= 0:
            with contextlib.suppress(pybullet.error):
                pybullet.disconnect(physicsClientId=self.client_id)
            self._p._client = -1
            self.client_id = -1

    def reset_simulation(self, *, robot: bool = True) -> None:
        """Empty the client and rebuild table and robot; added objects and constraints are gone.

        ``robot=False`` leaves the robot out (``robot`` is then -1): a physics-only World, whose
        state after the reset depends on nothing done in it before (a push replayed on a new World
        repeats the slide's push bit for bit).
        """
        self.stats["resets"] += 1
        self._p.resetSimulation()
        self._build(robot=robot)

    def clear(self) -> None:
        """Remove the added objects and constraints, the robot back home: :meth:`reset_simulation` without
        reloading the robot (30 ms), for kinematic use only (its contact manifolds persist: pushes reset)."""
        for cid in list(self._constraints):
            self.remove_constraint(cid)
        for body in list(self.objects):
            self.remove_body(body)
        if self.robot >= 0:
            self._go_home()

    def _go_home(self) -> None:
        """The robot at the scene's home joints, or at zero (as loaded) when the scene has none."""
        home = self.scene.robot.home
        self.set_joints(home if home is not None else {n: 0.0 for n in self.joint_names}, couple=home is not None)

    def scratch(self) -> World:
        """A second World with this one's scene and robot, on its own client without visual shapes,
        for simulations that must leave this World's state alone (the lift test empties its World).

        Made on first use, closed with this World; it shares :attr:`stats`.
        """
        if self._scratch is None:
            self._scratch = World(self.scene, self.hand, robot_urdf=self.robot_urdf, floor=self._floor, visuals=False)
            self._scratch.stats = self.stats
        return self._scratch

    def _build(self, robot: bool = True) -> None:
        p, scene = self._p, self.scene
        p.setTimeStep(TIME_STEP)
        p.setPhysicsEngineParameter(numSolverIterations=SOLVER_ITERATIONS)
        p.setGravity(*scene.gravity)
        fr = scene.friction
        self.objects: dict[int, ObjectInfo] = {}
        self._constraints: dict[int, np.ndarray] = {}  # constraint id -> child COM offset
        self.floor = -1
        with silence_stdout():
            if self._floor:
                self.floor = p.loadURDF(str(Path(pybullet_data.getDataPath()) / "plane.urdf"))
                p.changeDynamics(self.floor, -1, lateralFriction=fr.object_table)
            t = scene.table
            if min(t.size) <= 0:
                raise InputError("must be positive", field="table.size")
            half = [s / 2 for s in t.size]
            col = p.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
            vis = p.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=[0.6, 0.45, 0.3, 1]) \
                if self._visuals else -1
            self.table = p.createMultiBody(0, col, vis, [t.center[0], t.center[1], t.height - t.size[2] / 2])
            p.changeDynamics(self.table, -1, lateralFriction=fr.object_table)
            base = scene.robot.base_pose
            self.pedestal = -1
            if base.position[2] > 0.01:  # a static pedestal from the floor up to the arm base
                ph = [PEDESTAL_HALF_WIDTH, PEDESTAL_HALF_WIDTH, base.position[2] / 2]
                col = p.createCollisionShape(pybullet.GEOM_BOX, halfExtents=ph)
                vis = p.createVisualShape(pybullet.GEOM_BOX, halfExtents=ph, rgbaColor=[0.3, 0.3, 0.3, 1]) \
                    if self._visuals else -1
                self.pedestal = p.createMultiBody(0, col, vis, [base.position[0], base.position[1], ph[2]])
            if not robot:
                self.robot = -1
                return
            flags = (pybullet.URDF_USE_SELF_COLLISION | pybullet.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
                     | pybullet.URDF_USE_INERTIA_FROM_FILE)  # links without shapes keep their inertia
            if not self._visuals:
                flags |= pybullet.URDF_IGNORE_VISUAL_SHAPES
            try:
                self.robot = p.loadURDF(str(self.robot_urdf), list(base.position), list(base.quat_xyzw),
                                        useFixedBase=True, flags=flags)
            except pybullet.error as exc:
                raise HandError(f"pybullet cannot load the robot URDF: {exc}", file=self.robot_urdf) from None
        self._index_robot()
        for link in [-1, *range(p.getNumJoints(self.robot))]:
            # two calls: pybullet 3.2.7 drops lateralFriction when collisionMargin is in the same call
            p.changeDynamics(self.robot, link, collisionMargin=COLLISION_MARGIN)
            p.changeDynamics(self.robot, link, lateralFriction=fr.hand_object)
        self._self_collision_pairs()
        self._go_home()

    def _index_robot(self) -> None:
        p, r = self._p, self.robot
        self.link_index: dict[str, int] = {p.getBodyInfo(r)[0].decode(): -1}
        self._link_names: dict[int, str] | None = None
        self.joint_index: dict[str, int] = {}
        self._parent: dict[int, int] = {}
        limits: dict[str, tuple[float, float]] = {}
        movable: list[int] = []
        for j in range(p.getNumJoints(r)):
            info = p.getJointInfo(r, j)
            self.link_index[info[12].decode()] = j
            self._parent[j] = info[16]
            if info[2] in _MOVABLE:
                name = info[1].decode()
                self.joint_index[name] = j
                lo, hi = info[8], info[9]
                limits[name] = (lo, hi) if lo < hi else (-np.pi, np.pi)  # continuous joints
                movable.append(j)
        self._limits = limits
        self._movable = movable  # pybullet's order of DoFs (IK, Jacobians)
        self._dof_of = {j: k for k, j in enumerate(movable)}
        flange = self.scene.robot.flange_link
        if flange not in self.link_index:
            raise HandError(f"link {flange!r} not in {self.robot_urdf.name}", field="robot.flange_link")
        self.flange = self.link_index[flange]
        chain, link = set(), self.flange
        while link >= 0:
            chain.add(link)
            link = self._parent[link]
        names = {j: n for n, j in self.joint_index.items()}
        self.arm_joint_names: tuple[str, ...] = tuple(names[j] for j in movable if j in chain)
        self.hand_joint_names: tuple[str, ...] = tuple(names[j] for j in movable if j not in chain)
        self._couplings = self.hand.couplings if self.hand else ()
        if self.hand is not None:
            self._check_hand(self.hand)

    def _check_hand(self, hand: HandSpec) -> None:
        for i, f in enumerate(hand.fingers):
            for name in f.joints:
                if name not in self.joint_index:
                    raise HandError(f"joint {name!r} not in the robot URDF", field=f"fingers[{i}].joints")
            if f.tip_link not in self.link_index:
                raise HandError(f"link {f.tip_link!r} not in the robot URDF", field=f"fingers[{i}].tip_link")
        for i, c in enumerate(hand.couplings):
            for key in ("joint", "master"):
                if getattr(c, key) not in self.joint_index:
                    raise HandError(f"joint {getattr(c, key)!r} not in the robot URDF", field=f"couplings[{i}].{key}")
        if hand.palm_link not in self.link_index:
            raise HandError(f"link {hand.palm_link!r} not in the robot URDF", field="palm_link")

    def _self_collision_pairs(self) -> None:
        """Disable self-collision for link pairs that already touch at the zero configuration.

        Those are links joined through fixed joints or overlapping by design; parent-child pairs
        are excluded by pybullet (URDF_USE_SELF_COLLISION_EXCLUDE_PARENT).
        """
        p, r = self._p, self.robot
        saved = self.get_joints()
        zero = {n: float(np.clip(0.0, *self._limits[n])) for n in self.joint_index}
        self.set_joints(zero, couple=False)
        links = [-1, *range(p.getNumJoints(r))]
        self.disabled_pairs: set[tuple[int, int]] = set()
        for a in links:
            for b in links:
                if b <= a or self._parent.get(b) == a:
                    continue
                if p.getClosestPoints(r, r, 0.0, a, b):
                    p.setCollisionFilterPair(r, r, a, b, 0)
                    self.disabled_pairs.add((a, b))
        self.set_joints(saved, couple=False)

    # -- joints -----------------------------------------------------------------------------

    @property
    def joint_names(self) -> tuple[str, ...]:
        """All movable joints, arm first."""
        return self.arm_joint_names + self.hand_joint_names

    def _index(self, name: str, field: str = "joints") -> int:
        try:
            return self.joint_index[name]
        except KeyError:
            raise InputError(f"unknown joint {name!r}", field=field) from None

    def joint_limits(self, names: Iterable[str] | None = None) -> np.ndarray:
        """(n, 2) lower and upper limits of ``names`` (default: all joints); continuous = +-pi."""
        names = self.joint_names if names is None else tuple(names)
        for n in names:
            self._index(n)
        return np.array([self._limits[n] for n in names], dtype=float).reshape(-1, 2)

    def couple(self, values: Mapping[str, float]) -> dict[str, float]:
        """Apply the hand's couplings to ``values``: each coupled joint follows its master.

        A coupling applies when its joint or its master is in ``values``; a master not in
        ``values`` is read from the robot. Chains (a -> b -> c) are followed.
        """
        out = dict(values)
        for _ in range(3):
            changed = False
            for c in self._couplings:
                if c.joint in out or c.master in out:
                    master = out[c.master] if c.master in out else self._p.getJointState(
                        self.robot, self.joint_index[c.master])[0]
                    v = c.ratio * master + c.offset
                    if out.get(c.joint) != v:
                        out[c.joint], changed = v, True
            if not changed:
                break
        return out

    def set_joints(self, joints: JointState | Mapping[str, float], *, couple: bool = True) -> None:
        """Kinematically set joint positions (zero velocity), applying couplings unless told not to."""
        values = joints.as_map() if isinstance(joints, JointState) else dict(joints)
        if couple:
            values = self.couple(values)
        if values:  # one call for all joints
            self._p.resetJointStatesMultiDof(self.robot, [self._index(n) for n in values],
                                             [[float(q)] for q in values.values()], [[0.0]] * len(values))

    def get_joints(self, names: Iterable[str] | None = None) -> JointState:
        """Current positions of ``names`` (default: all joints, arm first)."""
        names = self.joint_names if names is None else tuple(names)
        idx = [self._index(n) for n in names]
        states = self._p.getJointStates(self.robot, idx) if idx else []
        return JointState(tuple(names), tuple(s[0] for s in states))

    def within_limits(self, joints: JointState | Mapping[str, float], eps: float = 1e-6) -> bool:
        """True if every value lies within its joint's limits (+- eps)."""
        values = joints.as_map() if isinstance(joints, JointState) else joints
        return all(self._limits[n][0] - eps <= q <= self._limits[n][1] + eps for n, q in values.items())

    # -- kinematics -------------------------------------------------------------------------

    def link_id(self, link: str | int) -> int:
        """Robot link name (or index) -> pybullet link index (-1 = base)."""
        if isinstance(link, int):
            return link
        try:
            return self.link_index[link]
        except KeyError:
            raise InputError(f"unknown link {link!r}", field="link") from None

    def link_name(self, body: int, link: int) -> str:
        """Name of ``link`` of ``body``: URDF link names for the robot, object names for objects."""
        if body == self.robot:
            names = self._link_names
            if names is None:  # index -> name (the first name of an index), built once per robot
                names = self._link_names = {i: n for n, i in reversed(list(self.link_index.items()))}
            return names.get(link, "?")
        if body in self.objects:
            return self.objects[body].name
        return {self.table: "table", self.floor: "floor", self.pedestal: "pedestal"}.get(body, f"body{body}")

    def _com_offset(self, body: int, link: int) -> np.ndarray:
        """(4, 4) pose of ``link``'s centre-of-mass frame in its link frame."""
        if body in self.objects and link == -1:
            return self.objects[body].T_link_com
        info = self._p.getDynamicsInfo(body, link)
        return make_transform(info[3], info[4])

    def body_link_pose(self, body: int, link: int = -1) -> np.ndarray:
        """(4, 4) world pose of a body's link frame (``link = -1``: the base)."""
        if link == -1:
            pos, orn = self._p.getBasePositionAndOrientation(body)
            return make_transform(pos, orn) @ invert(self._com_offset(body, -1))
        state = self._p.getLinkState(body, link, computeForwardKinematics=1)
        return make_transform(state[4], state[5])

    def link_pose(self, link: str | int) -> np.ndarray:
        """(4, 4) world pose of a robot link frame, by forward kinematics."""
        return self.body_link_pose(self.robot, self.link_id(link))

    def tip_positions(self) -> dict[str, np.ndarray]:
        """Finger name -> (3,) world position of its tip link origin."""
        if self.hand is None:
            return {}
        return {f.name: self.link_pose(f.tip_link)[:3, 3] for f in self.hand.fingers}

    def arm_ik(self, link: str, target, *, seed: JointState | None = None, max_tries: int = 5,
               rng: np.random.Generator | int | None = None, collision_free: bool = False,
               apply: bool = False, fail_fast: bool = False) -> IKResult:
        """Arm joints that put ``link`` at ``target`` ((4, 4), Pose or (position, quat)); see ``ik.arm_ik``."""
        return arm_ik(self, link, as_matrix(target), seed=seed, max_tries=max_tries, rng=rng,
                      collision_free=collision_free, apply=apply, fail_fast=fail_fast)

    def finger_ik(self, finger: FingerSpec, target_point, *, iterations: int = 30,
                  apply: bool = False) -> tuple[JointState, float]:
        """Finger joints bringing its tip to ``target_point`` (3,); returns (joints, error m)."""
        return finger_ik(self, finger, np.asarray(target_point, dtype=float), iterations=iterations, apply=apply)

    # -- objects ----------------------------------------------------------------------------

    def add_object(self, mesh: trimesh.Trimesh, mass: float, pose, *, name: str = "object",
                   friction: float | None = None, mesh_sha256: str | None = None,
                   visual: bool = True) -> int:
        """Add a dynamic rigid body built from ``mesh`` (vertices in the object frame, metres).

        Convex meshes get one convex hull, others a cached convex decomposition
        (:func:`shapes.convex_decomposition`). Mass and inertia come from the mesh with uniform
        density; the inertial frame is its principal frame. ``friction`` is the object's own
        lateral-friction coefficient (default 1.0, so the scene's pair values hold exactly).
        Returns the body id.
        """
        shapes.check_mesh(mesh, name)
        if not (mass > 0 and np.isfinite(mass)):
            raise InputError("must be > 0", field=f"{name}.mass")
        p = self._p
        props = shapes.mass_properties(mesh, mass)
        T_link_com = np.eye(4)
        T_link_com[:3, :3], T_link_com[:3, 3] = props.principal_axes, props.center
        collision, hulls, path = "convex", 1, None
        if not shapes.is_convex(mesh):
            path = shapes.convex_decomposition(mesh)
            collision, hulls = ("vhacd", shapes.count_hulls(path)) if path else ("convex_fallback", 1)
        with silence_stdout():
            if path is not None:
                col = p.createCollisionShape(pybullet.GEOM_MESH, fileName=str(path))
            else:
                col = p.createCollisionShape(pybullet.GEOM_MESH, vertices=mesh.convex_hull.vertices.tolist())
            vis = -1
            if visual:
                vis = p.createVisualShape(pybullet.GEOM_MESH, vertices=mesh.vertices.tolist(),
                                          indices=mesh.faces.reshape(-1).tolist(), rgbaColor=[0.2, 0.5, 0.8, 1])
        if col < 0:
            raise SimulationError(f"pybullet refused the collision shape of {name!r}")
        com_pos, com_orn = _pq(T_link_com)
        pos, orn = _pq(as_matrix(pose))  # createMultiBody takes the link frame (it reports the COM frame)
        body = p.createMultiBody(mass, col, vis, pos, orn, baseInertialFramePosition=com_pos,
                                 baseInertialFrameOrientation=com_orn)
        p.changeDynamics(body, -1, collisionMargin=COLLISION_MARGIN)  # separate call (see _build)
        p.changeDynamics(body, -1, localInertiaDiagonal=props.principal_inertia.tolist(),
                         lateralFriction=1.0 if friction is None else float(friction))
        self.objects[body] = ObjectInfo(name, float(mass), T_link_com, collision, hulls, mesh_sha256,
                                        path if collision == "vhacd" else None)
        return body

    def object_pose(self, body: int) -> Pose:
        """World pose of the object's mesh frame."""
        return matrix_to_pose(self.body_link_pose(body, -1))

    def set_object_pose(self, body: int, pose) -> None:
        """Teleport an object (set-up only: teleporting while stepping breaks the physics)."""
        pos, orn = _pq(as_matrix(pose) @ self._com_offset(body, -1))
        self._p.resetBasePositionAndOrientation(body, pos, orn)
        self._p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])

    def remove_body(self, body: int) -> None:
        self._p.removeBody(body)
        self.objects.pop(body, None)

    # -- queries ----------------------------------------------------------------------------

    def _contact(self, row) -> Contact:
        return Contact(self.link_name(row[1], row[3]), tuple(row[6]), tuple(row[7]), float(row[8]))

    def closest_points(self, body_a: int, body_b: int, max_distance: float,
                       link_a: str | int | None = None) -> list[Contact]:
        """Closest points of ``body_a`` (one link or all) to ``body_b`` within ``max_distance``.

        Each Contact names the link of ``body_a``; ``position`` is the point on ``body_b``'s
        surface and ``normal`` body_b's outward normal there (world); ``distance`` is signed
        (negative = penetration).
        """
        kw = {} if link_a is None else {"linkIndexA": self.link_id(link_a) if body_a == self.robot else int(link_a)}
        rows = self._p.getClosestPoints(body_a, body_b, float(max_distance), **kw)
        return [self._contact(r) for r in rows]

    def link_shapes(self, link: str | int, body: int | None = None) -> list[tuple[str, tuple, np.ndarray]]:
        """Collision shapes of a link: ``(kind, dims, T_link_shape)`` with kind ``box`` (dims: full
        extents, m), ``sphere`` (radius), ``capsule`` / ``cylinder`` (length along the shape's z,
        radius) or ``mesh`` (no dims); ``T_link_shape`` (4, 4) in the URDF link frame (pybullet
        reports it in the link's inertial frame)."""
        body = self.robot if body is None else body
        index = self.link_id(link) if body == self.robot else int(link)
        kinds = {pybullet.GEOM_BOX: "box", pybullet.GEOM_SPHERE: "sphere", pybullet.GEOM_CAPSULE: "capsule",
                 pybullet.GEOM_CYLINDER: "cylinder"}
        T_link_com = self._com_offset(body, index)
        out = []
        for row in self._p.getCollisionShapeData(body, index):
            kind = kinds.get(row[2], "mesh")
            dims = {"box": tuple(row[3]), "sphere": (row[3][0],), "mesh": ()}.get(kind, tuple(row[3][:2]))
            out.append((kind, tuple(float(x) for x in dims), T_link_com @ make_transform(row[5], row[6])))
        return out

    def link_contacts(self, link_names: Iterable[str], body: int,
                      tol: float = constants.CONTACT_DISTANCE) -> dict[str, Contact]:
        """Robot links among ``link_names`` within ``tol`` of ``body`` -> their nearest Contact."""
        radius = max(tol, constants.CONTACT_QUERY_DISTANCE)
        out: dict[str, Contact] = {}
        for name in link_names:
            rows = self._p.getClosestPoints(self.robot, body, radius, linkIndexA=self.link_id(name))
            if rows:
                best = min(rows, key=lambda r: r[8])
                if best[8] <= tol:
                    out[name] = self._contact(best)
        return out

    def bodies(self) -> list[int]:
        """All bodies: floor, pedestal, table, robot, objects."""
        return [b for b in (self.floor, self.pedestal, self.table, self.robot, *self.objects) if b >= 0]

    def in_collision(self, body_a: int, body_b: int | None = None,
                     tol: float = constants.MAX_PENETRATION) -> bool:
        """True if ``body_a`` penetrates ``body_b`` (default: any other body) deeper than ``tol``."""
        others = [body_b] if body_b is not None else [b for b in self.bodies() if b != body_a]
        return any(r[8] < -tol for b in others for r in self._p.getClosestPoints(body_a, b, 0.0))

    def robot_collisions(self, exclude: Iterable[int] = (), tol: float = constants.MAX_PENETRATION
                         ) -> list[tuple[str, str, float]]:
        """Robot penetrations deeper than ``tol``: (robot link, other link or body, distance).

        Covers the table, the floor, objects (bodies in ``exclude`` skipped) and self-collision of
        non-adjacent links (pairs touching at the zero configuration are never checked).
        """
        exclude = set(exclude)
        self._p.performCollisionDetection()
        hits = []
        for r in self._p.getContactPoints(bodyA=self.robot):
            other, (a, b) = r[2], sorted((r[3], r[4]))
            if r[8] >= -tol or other in exclude or (other == self.robot and (
                    (a, b) in self.disabled_pairs or self._parent.get(b) == a)):
                continue
            if (depth := fresh_depth(self.robot, r[3], other, r[4], self.client_id)) < -tol:  # not a stale point
                hits.append((self.link_name(self.robot, r[3]), self.link_name(other, r[4]), float(depth)))
        return hits

    def robot_in_collision(self, exclude: Iterable[int] = (), tol: float = constants.MAX_PENETRATION) -> bool:
        """True if the robot penetrates the table, floor, an object or itself (see robot_collisions)."""
        return bool(self.robot_collisions(exclude, tol))

    # -- state ------------------------------------------------------------------------------

    def snapshot(self) -> int:
        """Save the whole simulation state in memory (~4 ms); returns an id for :meth:`restore`."""
        return self._p.saveState()

    def restore(self, state_id: int) -> None:
        """Restore a :meth:`snapshot` (bodies added since then must be removed first)."""
        self._p.restoreState(stateId=state_id)

    def discard(self, state_id: int) -> None:
        self._p.removeState(state_id)

    @contextlib.contextmanager
    def saved(self) -> Iterator[int]:
        """``with world.saved():`` probe freely; the state is restored on exit."""
        sid = self.snapshot()
        try:
            yield sid
        finally:
            self.restore(sid)
            self.discard(sid)
