"""pregrasp: template-based pre-grasp sliding and grasp planning.

The library is importable without side effects: nothing connects to pybullet,
reads the template database or touches the file system at import time.
"""

__version__ = "0.1.0"
