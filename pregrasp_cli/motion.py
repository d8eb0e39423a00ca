"""Sampling-based joint-space motion planning over a validity callable (no simulator here).

The planner knows nothing about pybullet: it gets ``is_valid(q) -> bool`` for one configuration
``q : (d,) float`` (a collision query, see ``World.collision_fn``), the joint limits and a seeded
``numpy.random.Generator``. Pieces:

- :func:`rrt_connect`: bidirectional RRT (Kuffner & LaValle 2000) with a direct start-goal try first.
- :func:`shortcut`: random partial shortcutting (Geraerts & Overmars 2007); it only ever replaces a
  piece of the path by a straight, checked segment between two points of it, so the length
  (Euclidean in joint space) never grows and validity is kept.
- :func:`interpolate_path`: dense waypoints, consecutive ones differing by at most ``resolution``
  rad in every joint (max-norm).

Edges are checked at the same points :func:`interpolate_path` produces (``ceil(max|b - a| /
resolution)`` equal steps), so a dense raw path consists of exactly the configurations that were
checked; :func:`plan_path` re-checks the dense smoothed path before returning it.

Determinism: every random choice comes from the Generator and every loop is bounded by an
iteration count, so the same problem and seed give the same path. ``max_time`` is a safety cap on
top; a run stopped by it says so in ``reason`` and is then not reproducible.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

ValidityFn = Callable[[np.ndarray], bool]

RESOLUTION = 0.05  # rad: largest joint change between checked / emitted configurations
EXTEND_STEP = 0.5  # rad (Euclidean): RRT extension length
MAX_ITERATIONS = 2000
SHORTCUT_ITERATIONS = 60


class Counter:
    """Wrap a validity function, counting calls and stopping at a deadline.

    ``counter(q)`` returns ``is_valid(q)``; ``checks`` counts the calls; ``expired()`` is True once
    ``clock() >= deadline``.
    """

    def __init__(self, is_valid: ValidityFn, deadline: float = math.inf,
                 clock: Callable[[], float] = time.perf_counter):
        self.is_valid, self.deadline, self.clock = is_valid, deadline, clock
        self.checks = 0

    def __call__(self, q: np.ndarray) -> bool:
        self.checks += 1
        return bool(self.is_valid(q))

    def expired(self) -> bool:
        return self.clock() >= self.deadline


# -- geometry of paths --------------------------------------------------------------------------


def steps_between(a: np.ndarray, b: np.ndarray, resolution: float = RESOLUTION) -> int:
    """Number of equal steps from ``a`` to ``b`` (d,) so that no joint moves more than ``resolution``."""
    return max(1, int(math.ceil(float(np.max(np.abs(b - a))) / resolution - 1e-9)))


def interpolate_segment(a: np.ndarray, b: np.ndarray, resolution: float = RESOLUTION) -> np.ndarray:
    """(n + 1, d) configurations from ``a`` to ``b`` inclusive, max-norm step <= ``resolution``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = steps_between(a, b, resolution)
    t = np.arange(n + 1, dtype=float)[:, None] / n
    out = a + (b - a) * t
    out[-1] = b
    return out


def interpolate_path(path: Sequence[np.ndarray] | np.ndarray, resolution: float = RESOLUTION) -> np.ndarray:
    """(m, d) waypoints -> (n, d) dense waypoints with max-norm step <= ``resolution`` (ends kept)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return path.copy()
    pieces = [interpolate_segment(path[k], path[k + 1], resolution)[:-1] for k in range(len(path) - 1)]
    return np.vstack([*pieces, path[-1:]])


def path_length(path: Sequence[np.ndarray] | np.ndarray) -> float:
    """Sum of Euclidean joint-space distances between consecutive waypoints (rad)."""
    path = np.asarray(path, dtype=float)
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0


def max_step(path: Sequence[np.ndarray] | np.ndarray) -> float:
    """Largest single-joint change between consecutive waypoints (rad, max-norm)."""
    path = np.asarray(path, dtype=float)
    return float(np.max(np.abs(np.diff(path, axis=0)))) if len(path) > 1 else 0.0


def within_limits(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, eps: float = 1e-9) -> bool:
    """True if every joint of ``q`` (d,) lies in ``[lower - eps, upper + eps]``."""
    q = np.asarray(q, dtype=float)
    return bool(np.all(q >= lower - eps) and np.all(q <= upper + eps))


def _bisection_order(n: int) -> list[int]:
    """Indices 1..n, the end first and then coarse-to-fine midpoints (collisions show up early)."""
    order, seen = [n], {n}
    width = n
    while width > 1:
        half = width // 2 if width % 2 == 0 else (width + 1) // 2
        for k in range(half, n, width):
            if k not in seen:
                seen.add(k)
                order.append(k)
        width = half
    order.extend(k for k in range(1, n) if k not in seen)
    return order


def segment_valid(a: np.ndarray, b: np.ndarray, is_valid: ValidityFn, resolution: float = RESOLUTION,
                  *, check_start: bool = False) -> bool:
    """True if every configuration of :func:`interpolate_segment` (a, b) is valid.

    ``a`` itself is checked only with ``check_start``; the others in bisection order.
    """
    points = interpolate_segment(a, b, resolution)
    if check_start and not is_valid(points[0]):
        return False
    return all(is_valid(points[k]) for k in _bisection_order(len(points) - 1))


# -- RRT-Connect ----------------------------------------------------------------------------------


class _Tree:
    """Nodes (n, d) in a growing array and the index of each node's parent (-1 for the root)."""

    def __init__(self, root: np.ndarray):
        self.nodes = np.empty((64, root.size))
        self.parent = np.empty(64, dtype=np.int64)
        self.nodes[0], self.parent[0], self.n = root, -1, 1

    def add(self, q: np.ndarray, parent: int) -> int:
        if self.n == len(self.nodes):
            self.nodes = np.vstack([self.nodes, np.empty_like(self.nodes)])
            self.parent = np.concatenate([self.parent, np.empty_like(self.parent)])
        self.nodes[self.n], self.parent[self.n] = q, parent
        self.n += 1
        return self.n - 1

    def nearest(self, q: np.ndarray) -> int:
        d = self.nodes[: self.n] - q
        return int(np.argmin(np.einsum("ij,ij->i", d, d)))

    def branch(self, k: int) -> list[np.ndarray]:
        """Configurations from node ``k`` back to the root."""
        out = []
        while k >= 0:
            out.append(self.nodes[k].copy())
            k = int(self.parent[k])
        return out


def _extend(tree: _Tree, target: np.ndarray, is_valid: ValidityFn, step: float,
            resolution: float) -> tuple[str, int]:
    """One RRT step from the node nearest ``target``: ('reached' | 'advanced' | 'trapped', node)."""
    k = tree.nearest(target)
    q_near = tree.nodes[k]
    delta = target - q_near
    dist = float(np.linalg.norm(delta))
    reached = dist <= step
    q_new = target.copy() if reached else q_near + delta * (step / dist)
    if dist < 1e-12 or not segment_valid(q_near, q_new, is_valid, resolution):
        return ("reached", k) if dist < 1e-12 else ("trapped", k)
    return ("reached" if reached else "advanced"), tree.add(q_new, k)


def _connect(tree: _Tree, target: np.ndarray, is_valid: Counter, step: float, resolution: float
             ) -> tuple[str, int]:
    """Extend ``tree`` towards ``target`` until it is reached or blocked."""
    while True:
        status, k = _extend(tree, target, is_valid, step, resolution)
        if status != "advanced" or is_valid.expired():
            return status, k


@dataclass(frozen=True)
class RRTResult:
    """Outcome of :func:`rrt_connect`: ``path`` (m, d) from start to goal, or None."""

    path: np.ndarray | None
    iterations: int
    reason: str


def rrt_connect(start: np.ndarray, goal: np.ndarray, is_valid: Counter, lower: np.ndarray, upper: np.ndarray,
                *, rng: np.random.Generator, step: float = EXTEND_STEP, resolution: float = RESOLUTION,
                max_iterations: int = MAX_ITERATIONS) -> RRTResult:
    """RRT-Connect from ``start`` to ``goal`` (d,) inside ``[lower, upper]`` (d,).

    ``start`` and ``goal`` must already be valid (the caller checks). The straight segment is tried
    first; then trees grow from both ends in turn, each towards a uniform sample, the other greedily
    towards the new node. Returns the sparse tree path (iteration 0 = the direct segment).
    """
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    if segment_valid(start, goal, is_valid, resolution):
        return RRTResult(np.stack([start, goal]), 0, "")
    trees = [_Tree(start), _Tree(goal)]
    for it in range(1, max_iterations + 1):
        if is_valid.expired():
            return RRTResult(None, it - 1, "time limit reached")
        a, b = trees[(it - 1) % 2], trees[it % 2]
        q_rand = rng.uniform(lower, upper)
        status, k = _extend(a, q_rand, is_valid, step, resolution)
        if status == "trapped":
            continue
        status_b, kb = _connect(b, a.nodes[k], is_valid, step, resolution)
        if status_b == "reached":
            from_a, from_b = a.branch(k), b.branch(kb)
            path = [*reversed(from_a), *from_b[1:]]
            if a is trees[1]:
                path.reverse()
            return RRTResult(np.stack(path), it, "")
    return RRTResult(None, max_iterations, f"no path within {max_iterations} iterations")


# -- smoothing ------------------------------------------------------------------------------------


def _point_at(path: np.ndarray, cum: np.ndarray, s: float) -> tuple[int, np.ndarray]:
    """Segment index k and the point at arc length ``s`` on segment path[k] -> path[k + 1]."""
    k = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(path) - 2))
    seg = cum[k + 1] - cum[k]
    t = 0.0 if seg <= 0 else (s - cum[k]) / seg
    return k, path[k] + (path[k + 1] - path[k]) * t


def shortcut(path: np.ndarray, is_valid: Counter, rng: np.random.Generator, *, resolution: float = RESOLUTION,
             iterations: int = SHORTCUT_ITERATIONS) -> np.ndarray:
    """Shorten a valid path (m, d) by random partial shortcuts, then drop redundant waypoints.

    Each try picks two arc-length positions, and if the straight segment between the two points
    (both ends included) is valid it replaces the path between them. A replacement is kept only if
    it shortens the path, so the result is never longer than the input.
    """
    path = np.asarray(path, dtype=float).copy()
    for _ in range(iterations):
        if len(path) < 3 or is_valid.expired():
            break
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        s1, s2 = np.sort(rng.uniform(0.0, cum[-1], 2))
        k1, p1 = _point_at(path, cum, s1)
        k2, p2 = _point_at(path, cum, s2)
        if k1 == k2:
            continue
        old = (np.linalg.norm(path[k1 + 1] - p1) + cum[k2] - cum[k1 + 1] + np.linalg.norm(p2 - path[k2]))
        if np.linalg.norm(p2 - p1) >= old - 1e-9:
            continue
        if not (is_valid(p1) and segment_valid(p1, p2, is_valid, resolution, check_start=False)):
            continue
        path = np.vstack([path[: k1 + 1], p1, p2, path[k2 + 1:]])
    return prune(path, is_valid, resolution)


def prune(path: np.ndarray, is_valid: Counter, resolution: float = RESOLUTION) -> np.ndarray:
    """Greedily drop waypoints: from each kept one jump to the farthest later one reachable straight."""
    path = np.asarray(path, dtype=float)
    if len(path) < 3:
        return path
    out, i = [path[0]], 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not segment_valid(path[i], path[j], is_valid, resolution):
            j -= 1
        out.append(path[j])
        i = j
    return np.stack(out)


# -- the whole query ------------------------------------------------------------------------------


@dataclass(frozen=True)
class PlanResult:
    """Outcome of :func:`plan_path`.

    Attributes
    ----------
    success : bool
    path : (n, d) float
        Dense waypoints (max-norm step <= resolution), start to goal; empty (0, d) on failure.
    reason : str
        Empty on success.
    iterations : int
        RRT-Connect iterations (0 when the straight segment was free).
    checks : int
        Validity calls, smoothing and the final re-check included.
    time : float
        s of wall time.
    raw_length, smoothed_length : float
        Joint-space length (rad) of the tree path and of the smoothed path.
    """

    success: bool
    path: np.ndarray
    reason: str
    iterations: int
    checks: int
    time: float
    raw_length: float
    smoothed_length: float


def plan_path(start, goal, is_valid: ValidityFn, lower, upper, *, rng: np.random.Generator | int,
              resolution: float = RESOLUTION, step: float = EXTEND_STEP, max_iterations: int = MAX_ITERATIONS,
              shortcut_iterations: int = SHORTCUT_ITERATIONS, max_time: float = 1.0,
              clock: Callable[[], float] = time.perf_counter) -> PlanResult:
    """Plan a valid joint-space path from ``start`` to ``goal`` (d,) within ``[lower, upper]`` (d,).

    Checks the limits and the validity of both ends, runs :func:`rrt_connect`, :func:`shortcut`,
    :func:`interpolate_path` and re-checks every dense waypoint (falling back to the raw path if a
    smoothed one fails). Never raises for an infeasible query: ``success`` is False with a reason.
    """
    t0 = clock()
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    start, goal = np.asarray(start, dtype=float).ravel(), np.asarray(goal, dtype=float).ravel()
    lower, upper = np.asarray(lower, dtype=float).ravel(), np.asarray(upper, dtype=float).ravel()
    d = start.size
    counter = Counter(is_valid, t0 + max_time, clock)

    def fail(reason: str, iterations: int = 0, raw: float = 0.0) -> PlanResult:
        return PlanResult(False, np.empty((0, d)), reason, iterations, counter.checks, clock() - t0, raw, 0.0)

    if goal.size != d or lower.size != d or upper.size != d:
        return fail(f"dimension mismatch: start {d}, goal {goal.size}, limits {lower.size}/{upper.size}")
    for label, q in (("start", start), ("goal", goal)):
        if not within_limits(q, lower, upper):
            bad = int(np.argmax(np.maximum(lower - q, q - upper)))
            return fail(f"{label} outside the joint limits (joint {bad}: {q[bad]:.4f} not in "
                        f"[{lower[bad]:.4f}, {upper[bad]:.4f}])")
        if not counter(q):
            return fail(f"{label} configuration is in collision")
    rrt = rrt_connect(start, goal, counter, lower, upper, rng=rng, step=step, resolution=resolution,
                      max_iterations=max_iterations)
    if rrt.path is None:
        return fail(rrt.reason, rrt.iterations)
    raw = rrt.path
    smooth = shortcut(raw, counter, rng, resolution=resolution, iterations=shortcut_iterations)
    dense = interpolate_path(smooth, resolution)
    if len(smooth) > 2 and not all(counter(q) for q in dense[1:-1]):
        smooth, dense = raw, interpolate_path(raw, resolution)  # raw edges were checked at these points
    dense[0], dense[-1] = start, goal
    return PlanResult(True, dense, "", rrt.iterations, counter.checks, clock() - t0, path_length(raw),
                      path_length(smooth))


__all__ = [
    "Counter", "PlanResult", "RESOLUTION", "RRTResult", "ValidityFn", "interpolate_path", "interpolate_segment",
    "max_step", "path_length", "plan_path", "prune", "rrt_connect", "segment_valid", "shortcut", "steps_between",
    "within_limits",
]
