"""Median run times of pregrasp_cli.quality (run by hand: ``python benchmarks/bench_quality.py``).

Random force-closure grasps on the unit sphere (perturbed normals, mu = 0.5, 8 edges, point contacts),
one warm-up call, then the median over calls (``--repeats`` for L1, 3 for L1+Linf) and the median
over ``--grasps`` grasps. "non-FC" = upper-hemisphere grasps (L1 only). Prints a table to stdout.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from pregrasp_cli.quality import evaluate_grasp


def random_fc_grasp(rng: np.random.Generator, n: int, mu: float) -> np.ndarray:
    """(n, 6) contacts (position, outward normal) that are force closure."""
    while True:
        p = rng.normal(size=(n, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        contacts = np.hstack([p, p + 0.2 * rng.normal(size=(n, 3))])
        if evaluate_grasp(contacts, mu=mu, center=np.zeros(3), radius=1.0, linf=False).force_closure:
            return contacts


def upper_hemisphere_grasp(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 6) radial contacts at elevation >= 50 deg: with mu = 0.5 (< tan 50 deg) every contact force
    points down, so the grasp is never force closure."""
    azimuth = rng.uniform(0.0, 2.0 * np.pi, n)
    elevation = rng.uniform(np.radians(50.0), np.radians(85.0), n)
    p = np.stack([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)], 1)
    return np.hstack([p, p])


def median_ms(fn, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--grasps", type=int, default=5, help="random grasps per contact count")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    mu = 0.5
    print(f"{'contacts':>8} {'model':>6} {'L1 ms':>8} {'L1+Linf ms':>11} {'non-FC ms':>10}")
    for n in (3, 4, 5, 6):
        for model in ("point", "soft"):
            grasps = [random_fc_grasp(rng, n, mu) for _ in range(args.grasps)]
            bad = [upper_hemisphere_grasp(rng, n) for _ in grasps]  # no force can push up: never FC
            l1, both, nonfc = [], [], []
            for g, b in zip(grasps, bad):
                kw = dict(mu=mu, center=np.zeros(3), radius=1.0, model=model)
                l1.append(median_ms(lambda: evaluate_grasp(g, linf=False, **kw), args.repeats))
                both.append(median_ms(lambda: evaluate_grasp(g, linf=True, **kw), 3))
                assert not evaluate_grasp(b, **kw).force_closure
                nonfc.append(median_ms(lambda: evaluate_grasp(b, **kw), args.repeats))
            print(
                f"{n:>8} {model:>6} {statistics.median(l1):8.2f} {statistics.median(both):11.2f}"
                f" {statistics.median(nonfc):10.2f}"
            )


if __name__ == "__main__":
    main()
