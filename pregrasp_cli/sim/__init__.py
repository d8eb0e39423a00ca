"""The pybullet boundary: a :class:`World` owns one client; the only package that imports pybullet.

``world`` holds the World (scene, joints, kinematics, objects, queries, state, dynamics), ``ik``
the arm and finger inverse kinematics, ``shapes`` mass properties and cached convex decomposition.
"""

from pregrasp_cli.sim.shapes import silence_stdout

with silence_stdout(stderr=True):  # pybullet prints its build time on the C-level stderr when imported
    import pybullet  # noqa: F401

from pregrasp_cli.sim.ik import IKResult  # noqa: E402
from pregrasp_cli.sim.dynamics import as_matrix
from pregrasp_cli.sim.world import TIME_STEP, ObjectInfo, World, resolve_urdf

__all__ = ["IKResult", "ObjectInfo", "TIME_STEP", "World", "as_matrix", "resolve_urdf", "silence_stdout"]
