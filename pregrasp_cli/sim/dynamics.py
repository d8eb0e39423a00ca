"""Dynamics, forces, constraints and pictures of a :class:`~pregrasp_cli.sim.world.World`.

A mixin so that ``world.py`` stays readable; it uses the World's client ``_p``, ``robot``,
``couple``, ``body_link_pose`` and ``_com_offset``. Constraint frames are given in link frames
(URDF / mesh frames) and converted here to pybullet's centre-of-mass frames.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pybullet

from pregrasp_cli.errors import InputError
from pregrasp_cli.geometry import invert, make_transform, matrix_to_quat, pose_to_matrix
from pregrasp_cli.model import JointState, Pose


def as_matrix(pose) -> np.ndarray:
    """Pose, ``(position, quat_xyzw)`` or a (4, 4) array -> (4, 4) transform."""
    if isinstance(pose, Pose):
        return pose_to_matrix(pose)
    if isinstance(pose, tuple | list) and len(pose) == 2:
        return make_transform(pose[0], pose[1])
    arr = np.asarray(pose, dtype=float)
    if arr.shape != (4, 4):
        raise InputError(f"expected a Pose, (position, quat_xyzw) or a 4x4 matrix, got {pose!r:.60}", field="pose")
    return arr


def pq(T: np.ndarray) -> tuple[list[float], list[float]]:
    """(4, 4) -> ([x, y, z], [qx, qy, qz, qw]) lists for pybullet."""
    return list(map(float, T[:3, 3])), list(map(float, matrix_to_quat(T[:3, :3])))


class DynamicsMixin:
    """Stepping, motors, constraints, forces and rendering."""

    # -- dynamics ---------------------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` steps of :data:`TIME_STEP` (counted in ``stats["steps"]``)."""
        self.stats["steps"] += int(n)
        for _ in range(int(n)):
            self._p.stepSimulation()

    def drive_joints(self, targets: JointState | Mapping[str, float], forces: float | Mapping[str, float],
                     *, position_gain: float | None = None) -> None:
        """Position control towards ``targets`` (couplings applied) with per-joint force limits (N or N m)."""
        values = self.couple(targets.as_map() if isinstance(targets, JointState) else dict(targets))
        names = list(values)
        f = [float(forces[n] if isinstance(forces, Mapping) else forces) for n in names]
        kw = {} if position_gain is None else {"positionGains": [position_gain] * len(names)}
        self._p.setJointMotorControlArray(self.robot, [self._index(n) for n in names], pybullet.POSITION_CONTROL,
                                          targetPositions=[values[n] for n in names], forces=f, **kw)

    def create_fixed_constraint(self, parent_body: int, parent_link: int = -1, child_body: int = -1,
                                child_link: int = -1, *, parent_frame=None, child_frame=None,
                                max_force: float | None = None) -> int:
        """Fix a frame of the parent link to a frame of the child link (``child_body = -1``: the world).

        ``parent_frame`` / ``child_frame`` are (4, 4)/Pose-like poses in the link frames (URDF or mesh
        frame; world frame for the world). The default parent frame is the link frame; the default
        child frame keeps the current relative pose. To move a free body with a force limit, fix it
        to the world and call :meth:`change_constraint` with a new ``child_frame`` each tick.
        """
        T_pf = np.eye(4) if parent_frame is None else as_matrix(parent_frame)
        T_world_parent = self.body_link_pose(parent_body, parent_link)
        if child_body < 0:
            T_child_link, T_cc = np.eye(4), np.eye(4)
        else:
            T_child_link = self.body_link_pose(child_body, child_link)
            T_cc = self._com_offset(child_body, child_link)
        T_cf = invert(T_child_link) @ T_world_parent @ T_pf if child_frame is None else as_matrix(child_frame)
        pp, po = pq(invert(self._com_offset(parent_body, parent_link)) @ T_pf)
        cp, co = pq(invert(T_cc) @ T_cf)
        cid = self._p.createConstraint(parent_body, parent_link, child_body, child_link, pybullet.JOINT_FIXED,
                                       [0, 0, 0], pp, cp, po, co)
        self._constraints[cid] = T_cc
        if max_force is not None:
            self._p.changeConstraint(cid, maxForce=float(max_force))
        return cid

    def change_constraint(self, cid: int, *, child_frame=None, max_force: float | None = None) -> None:
        """Move a constraint's child frame (in the child link frame, or world) and/or its force limit."""
        kw = {}
        if child_frame is not None:
            cp, co = pq(invert(self._constraints.get(cid, np.eye(4))) @ as_matrix(child_frame))
            kw.update(jointChildPivot=cp, jointChildFrameOrientation=co)
        if max_force is not None:
            kw["maxForce"] = float(max_force)
        self._p.changeConstraint(cid, **kw)

    def remove_constraint(self, cid: int) -> None:
        self._p.removeConstraint(cid)
        self._constraints.pop(cid, None)

    def set_dynamics(self, body: int, link: int = -1, *, lateral_friction: float | None = None,
                     spinning_friction: float | None = None, rolling_friction: float | None = None,
                     restitution: float | None = None, linear_damping: float | None = None,
                     angular_damping: float | None = None) -> None:
        """``changeDynamics`` for the given non-None properties."""
        names = {"lateralFriction": lateral_friction, "spinningFriction": spinning_friction,
                 "rollingFriction": rolling_friction, "restitution": restitution,
                 "linearDamping": linear_damping, "angularDamping": angular_damping}
        kw = {k: float(v) for k, v in names.items() if v is not None}
        if kw:
            self._p.changeDynamics(body, link, **kw)

    def dynamics(self, body: int, link: int = -1) -> dict[str, float]:
        """Mass, lateral friction and local inertia diagonal of a link."""
        info = self._p.getDynamicsInfo(body, link)
        return {"mass": info[0], "lateral_friction": info[1], "inertia": tuple(info[2])}

    def set_body_velocity(self, body: int, linear=(0.0, 0.0, 0.0), angular=(0.0, 0.0, 0.0)) -> None:
        """Set a body's (3,) linear and (3,) angular velocity (world frame)."""
        self._p.resetBaseVelocity(body, list(map(float, linear)), list(map(float, angular)))

    def set_gravity(self, gravity=None) -> None:
        """Set the client's (3,) gravity (m/s^2); None: the scene's (as every reset sets it)."""
        self._p.setGravity(*map(float, self.scene.gravity if gravity is None else gravity))

    def apply_force(self, body: int, force, position=None, link: int = -1) -> None:
        """Apply a (3,) world force (N) for the next step at a (3,) world point (default: the COM)."""
        if position is None:
            position = self._p.getBasePositionAndOrientation(body)[0] if link == -1 else \
                self._p.getLinkState(body, link)[0]
        self._p.applyExternalForce(body, link, list(map(float, force)), list(map(float, position)),
                                   pybullet.WORLD_FRAME)

    def aabb(self, body: int, link: int | None = None) -> np.ndarray:
        """(2, 3) world axis-aligned bounds (min, max) of a body (or one link)."""
        lo, hi = self._p.getAABB(body) if link is None else self._p.getAABB(body, link)
        return np.array([lo, hi], dtype=float)

    def body_velocity(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        """(3,) linear and (3,) angular velocity of a body's centre of mass."""
        lin, ang = self._p.getBaseVelocity(body)
        return np.asarray(lin), np.asarray(ang)

    # -- pictures ---------------------------------------------------------------------------

    def render(self, width: int, height: int, view, proj) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, w, 3) uint8 RGB, (h, w) depth buffer and (h, w) segmentation (ER_TINY_RENDERER).

        ``view`` and ``proj`` are 16-float matrices from :meth:`view_matrix` / :meth:`projection_matrix`.
        """
        _, _, rgba, depth, seg = self._p.getCameraImage(int(width), int(height), list(view), list(proj),
                                                        renderer=pybullet.ER_TINY_RENDERER)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        return rgb, np.asarray(depth, dtype=float).reshape(height, width), np.asarray(seg).reshape(height, width)

    def view_matrix(self, eye, target, up=(0.0, 0.0, 1.0)) -> list[float]:
        return list(self._p.computeViewMatrix(list(eye), list(target), list(up)))

    def projection_matrix(self, fov_deg: float, aspect: float, near: float = 0.01, far: float = 10.0) -> list[float]:
        return list(self._p.computeProjectionMatrixFOV(fov_deg, aspect, near, far))
