"""A free-floating copy of the mounted hand, moved by a force-limited constraint (pybullet-notes).

Driving the kuka by position control with IK every tick drifts; a free hand moved by a
force-limited base constraint, with the arm checked by IK along the path, is stable. The
:class:`FreeHand` is that hand: the hand URDF loaded as its own body (``hands/data/<hand>.urdf``),
its finger joints held by position control, its base fixed to the world by a constraint whose
child frame follows the commanded palm pose each tick. The hand has no weight: the push runs with
the client's gravity off and applies the object's weight itself (``phases/slide_physics.py``,
:meth:`World.set_gravity`), and the constraint's target is offset by ``press`` metres into the object,
so that the constraint saturates at ``max_force``: the normal force on the object is then about
``max_force`` (see ``phases/slide_physics.py``). The robot body itself is made non-colliding
(:func:`ghost_robot`) so that only the free hand touches the object.

The lift test (``phases/grasp_lift.py``) uses it too, with gravity on and the robot left out: the
hand with the robot's self-collisions and collision margin, its joints driven with bounded torques
(:meth:`FreeHand.drive`), carried up by a constraint strong enough for hand and object.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pybullet

from pregrasp_cli.errors import HandError
from pregrasp_cli.geometry import invert
from pregrasp_cli.hands.urdf import fixed_joints_urdf
from pregrasp_cli.sim.dynamics import as_matrix, pq
from pregrasp_cli.sim.shapes import silence_stdout

FINGER_FORCE = 20.0  # N m per finger joint (position control, the URDF limits are soft under torque)


def hand_urdf_path(world) -> Path:
    """The stand-alone URDF of the World's hand (``hands/data/<name with _>.urdf``)."""
    from pregrasp_cli.hands import DATA_DIR  # same layer, no pybullet there

    path = DATA_DIR / f"{world.hand.name.replace('-', '_')}.urdf"
    if not path.is_file():
        raise HandError(f"no stand-alone URDF for hand {world.hand.name!r}: {path}", field="robot.hand")
    return path


def ghost_robot(world) -> None:
    """Let no link of the World's robot collide with anything (it stays a visual of the arm path)."""
    for link in [-1, *range(world._p.getNumJoints(world.robot))]:
        world._p.setCollisionFilterGroupMask(world.robot, link, 0, 0)


def stiff_contacts(world, erp: float) -> None:
    """Set the error reduction of contacts and constraints of ``world``'s client (until the next reset)."""
    world._p.setPhysicsEngineParameter(contactERP=float(erp), erp=float(erp))


def load_rigid(p, path: Path, joints: Mapping[str, float]) -> int:
    """Load the URDF ``path`` into client ``p`` with every movable joint fixed at ``joints``.

    pybullet loads URDFs from files only: the frozen text (:func:`fixed_joints_urdf`) goes to a
    private temporary folder, which is gone again once the body is loaded.
    """
    text = fixed_joints_urdf(path, joints)
    with tempfile.TemporaryDirectory(prefix="pregrasp-hand-") as tmp:
        frozen = Path(tmp) / path.name
        frozen.write_text(text, encoding="utf-8")
        with silence_stdout():
            return p.loadURDF(str(frozen), [0, 0, 0], [0, 0, 0, 1], useFixedBase=False,
                              flags=pybullet.URDF_USE_INERTIA_FROM_FILE)


class FreeHand:
    """The hand as a free body in ``world``, palm at ``T_world_palm`` (4, 4), joints ``joints``.

    ``mass_scale`` scales every link's mass and inertia: the free hand stands for a hand held by a
    position-controlled arm, and a lighter body lets the force-limited constraint follow the path
    closely (a 1 kg hand under a 1 N limit lags by centimetres when it starts moving).
    ``rigid`` freezes every hand joint at ``joints`` (:func:`load_rigid`): the hand is then one rigid
    body of the same links, instead of one whose joints are held by motors of :data:`FINGER_FORCE`.
    ``self_collision``: link-name pairs that may not collide with each other; given (even empty), the
    hand's other links collide with each other as the World's robot's do (its ``disabled_pairs``),
    parents and children excepted. ``margin``: the collision margin (m) of every link, as the
    World gives its robot's (``None``: pybullet's default).
    """

    def __init__(self, world, T_world_palm, joints: Mapping[str, float], *, max_force: float,
                 urdf: str | Path | None = None, mass_scale: float = 1.0, rigid: bool = False,
                 self_collision: Iterable[tuple[str, str]] | None = None, margin: float | None = None):
        self.world = world
        p = world._p
        path = Path(urdf) if urdf is not None else hand_urdf_path(world)
        if rigid:
            self.body = load_rigid(p, path, joints)
        else:
            flags = pybullet.URDF_USE_INERTIA_FROM_FILE
            if self_collision is not None:
                flags |= pybullet.URDF_USE_SELF_COLLISION | pybullet.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
            with silence_stdout():
                self.body = p.loadURDF(str(path), [0, 0, 0], [0, 0, 0, 1], useFixedBase=False, flags=flags)
        self.links: dict[str, int] = {p.getBodyInfo(self.body)[0].decode(): -1}
        self.joints: dict[str, int] = {}
        for j in range(p.getNumJoints(self.body)):
            info = p.getJointInfo(self.body, j)
            self.links[info[12].decode()] = j
            if info[2] in (pybullet.JOINT_REVOLUTE, pybullet.JOINT_PRISMATIC):
                self.joints[info[1].decode()] = j
        for a, b in self_collision or ():
            if a in self.links and b in self.links:
                p.setCollisionFilterPair(self.body, self.body, self.links[a], self.links[b], 0)
        fr = world.scene.friction.hand_object
        for link in self.links.values():
            if margin is not None:  # its own call: pybullet 3.2.7 drops lateralFriction beside collisionMargin
                p.changeDynamics(self.body, link, collisionMargin=float(margin))
            p.changeDynamics(self.body, link, lateralFriction=fr)
            info = p.getDynamicsInfo(self.body, link)
            if info[0] > 0 and mass_scale != 1.0:
                p.changeDynamics(self.body, link, mass=info[0] * mass_scale,
                                 localInertiaDiagonal=[v * mass_scale for v in info[2]])
        palm = world.hand.palm_link
        if palm not in self.links:
            raise HandError(f"palm link {palm!r} not in {path.name}", field="palm_link")
        self.palm = self.links[palm]
        self.hold(joints, reset=True)
        T_base = world.body_link_pose(self.body, -1)
        T_palm = world.body_link_pose(self.body, self.palm)
        self.T_palm_base = invert(T_palm) @ T_base
        self.place(T_world_palm)
        self.cid = world.create_fixed_constraint(self.body, -1, -1, -1, max_force=max_force)
        self.command(T_world_palm)

    def hold(self, joints: Mapping[str, float], *, reset: bool = False) -> None:
        """Position-control the hand joints at ``joints`` (names as in the robot); ``reset`` sets them too."""
        p = self.world._p
        names = [n for n in joints if n in self.joints]
        idx = [self.joints[n] for n in names]
        if reset:
            for n, j in zip(names, idx):
                p.resetJointState(self.body, j, float(joints[n]), 0.0)
        p.setJointMotorControlArray(self.body, idx, pybullet.POSITION_CONTROL,
                                    targetPositions=[float(joints[n]) for n in names],
                                    forces=[FINGER_FORCE] * len(idx))

    def drive(self, targets: Mapping[str, float], forces: Mapping[str, float]) -> None:
        """Position control of the hand joints in ``targets`` towards them, each with its force limit (N m)."""
        names = [n for n in targets if n in self.joints]
        self.world._p.setJointMotorControlArray(self.body, [self.joints[n] for n in names], pybullet.POSITION_CONTROL,
                                                targetPositions=[float(targets[n]) for n in names],
                                                forces=[float(forces[n]) for n in names])

    def link_pose(self, name: str) -> np.ndarray:
        """(4, 4) simulated world pose of the hand's link ``name``."""
        return self.world.body_link_pose(self.body, self.links[name])

    def place(self, T_world_palm) -> None:
        """Teleport the hand (set-up only, before any stepping)."""
        pos, orn = pq(as_matrix(T_world_palm) @ self.T_palm_base @ self.world._com_offset(self.body, -1))
        self.world._p.resetBasePositionAndOrientation(self.body, pos, orn)

    def command(self, T_world_palm, press=(0.0, 0.0, 0.0)) -> None:
        """Move the constraint's target to the palm pose (4, 4), shifted by ``press`` (3,) metres."""
        T = as_matrix(T_world_palm) @ self.T_palm_base
        T = T.copy()
        T[:3, 3] += np.asarray(press, dtype=float)
        self.world.change_constraint(self.cid, child_frame=T)

    def ignore(self, body: int) -> None:
        """No collision between any link of the hand and ``body`` (all its links; negative ids are skipped)."""
        if body < 0:
            return
        p = self.world._p
        for other in [-1, *range(p.getNumJoints(body))]:
            for link in self.links.values():
                p.setCollisionFilterPair(self.body, body, link, other, 0)

    def release(self) -> None:
        """Take the hand out of the world (constraint and body), leaving the object to settle."""
        self.world.remove_constraint(self.cid)
        self.world._p.removeBody(self.body)

    def palm_pose(self) -> np.ndarray:
        """(4, 4) simulated world pose of the palm link."""
        return self.world.body_link_pose(self.body, self.palm)

    def contact_links(self, body: int, max_distance: float | None = None) -> dict[str, float]:
        """Hand link name -> summed normal force (N) of its contact points with ``body`` (this step).

        Only points with a separation of at most ``max_distance`` (m) count (default: every point of
        the contact manifold, which keeps points up to pybullet's breaking threshold).
        """
        names = {v: k for k, v in self.links.items()}
        out: dict[str, float] = {}
        for r in self.world._p.getContactPoints(bodyA=self.body, bodyB=body):
            if max_distance is not None and r[8] > max_distance:
                continue
            name = names.get(r[3], "?")
            out[name] = out.get(name, 0.0) + float(r[9])
        return out


__all__ = ["FINGER_FORCE", "FreeHand", "ghost_robot", "hand_urdf_path", "load_rigid", "stiff_contacts"]
