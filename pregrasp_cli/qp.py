"""Qp, the rating of an adapted preshape (method.md A6, Part C item 4), and size(F) (Part C item 6).

``Qp = a1 * sum_i b_i + a2 * size(F) + a3 * sat(C_S)
       + a4 * sum_j [((min_j - q_j)^2 + (max_j - q_j)^2) / (max_j - min_j)^2]^-1``

* term 1, ``contacts``: ``b_i`` = 1 if finger i touches the object, n fingers;
* term 2, ``region``: relative size of the final region F (:func:`region_size`), in [0, 1];
* term 3, ``constraints``: sat(C_S) in [0, 1] (the phase decides what it means, see ``phases/adapt.py``);
* term 4, ``comfort``: every arm joint contributes 2 at mid-range and 1 at a limit (squared range
  in the denominator, so the term has no unit).

Defaults (Part C item 4): ``a1 = 1/n``, ``a2 = 1``, ``a3 = 1``, ``a4 = 1/m``, so terms 1-3 lie in
[0, 1] and term 4 in [1, 2]; the maximum is ``a1 n + a2 + a3 + 2 a4 m`` (5 with the defaults) and a
candidate passes when ``Qp >= threshold_fraction * maximum`` (0.6, i.e. 3.0). Everything here is a
pure function of plain numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pregrasp_cli.errors import InputError

TERM_NAMES = ("contacts", "region", "constraints", "comfort")


@dataclass(frozen=True)
class QpWeights:
    """Weights a1..a4 and the acceptance threshold of Qp.

    ``a1`` / ``a4`` None mean the defaults 1/n and 1/m (n fingers, m arm joints).
    ``threshold_fraction`` is the pass mark as a fraction of the maximum Qp.
    """

    a1: float | None = None
    a2: float = 1.0
    a3: float = 1.0
    a4: float | None = None
    threshold_fraction: float = 0.6

    def __post_init__(self) -> None:
        for name in ("a1", "a2", "a3", "a4"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v >= 0):
                raise InputError(f"must be a finite number >= 0, got {v!r}", field=f"qp.{name}")
        if not (0.0 <= self.threshold_fraction <= 1.0):
            raise InputError(f"must lie in [0, 1], got {self.threshold_fraction!r}", field="qp.threshold")

    def resolved(self, n_fingers: int, n_arm_joints: int) -> dict[str, float]:
        """The four weights as numbers for ``n_fingers`` fingers and ``n_arm_joints`` arm joints."""
        return {
            "a1": self.a1 if self.a1 is not None else 1.0 / max(1, n_fingers),
            "a2": float(self.a2),
            "a3": float(self.a3),
            "a4": self.a4 if self.a4 is not None else 1.0 / max(1, n_arm_joints),
        }

    def maximum(self, n_fingers: int, n_arm_joints: int) -> float:
        """Largest possible Qp: every finger in contact, size(F) = 1, sat = 1, every joint mid-range."""
        w = self.resolved(n_fingers, n_arm_joints)
        return w["a1"] * n_fingers + w["a2"] + w["a3"] + 2.0 * w["a4"] * n_arm_joints

    def threshold(self, n_fingers: int, n_arm_joints: int) -> float:
        return self.threshold_fraction * self.maximum(n_fingers, n_arm_joints)


def comfort_summands(q, limits) -> np.ndarray:
    """(m,) joint-limit comfort per joint: 2 at mid-range, 1 at a limit.

    Parameters
    ----------
    q : (m,) float
        Joint values.
    limits : (m, 2) float
        Lower and upper limits (lower < upper).
    """
    q = np.asarray(q, dtype=float).reshape(-1)
    lim = np.asarray(limits, dtype=float).reshape(-1, 2)
    if len(q) != len(lim):
        raise InputError(f"{len(q)} joint values but {len(lim)} limit pairs", field="limits")
    lo, hi = lim[:, 0], lim[:, 1]
    if np.any(hi <= lo):
        raise InputError("every upper limit must exceed its lower limit", field="limits")
    return (hi - lo) ** 2 / ((lo - q) ** 2 + (hi - q) ** 2)


def qp(contact_flags, region: float, sat: float, q_arm, limits_arm,
       weights: QpWeights | None = None) -> dict[str, Any]:
    """Rate one adapted preshape.

    Parameters
    ----------
    contact_flags : (n,) bool
        b_i per finger.
    region : float
        size(F) in [0, 1].
    sat : float
        sat(C_S) in [0, 1].
    q_arm : (m,) float
    limits_arm : (m, 2) float
    weights : QpWeights, optional

    Returns
    -------
    dict
        ``total``, ``terms`` {contacts, region, constraints, comfort}, ``weights`` {a1..a4},
        ``maximum``, ``threshold``, ``passed``.
    """
    weights = weights or QpWeights()
    flags = np.asarray(contact_flags, dtype=bool).reshape(-1)
    q_arm = np.asarray(q_arm, dtype=float).reshape(-1)
    n, m = len(flags), len(q_arm)
    w = weights.resolved(n, m)
    terms = {
        "contacts": w["a1"] * float(flags.sum()),
        "region": w["a2"] * float(region),
        "constraints": w["a3"] * float(sat),
        "comfort": w["a4"] * float(comfort_summands(q_arm, limits_arm).sum()),
    }
    total = float(sum(terms.values()))
    threshold = weights.threshold(n, m)
    return {
        "total": total,
        "terms": terms,
        "weights": w,
        "maximum": weights.maximum(n, m),
        "threshold": threshold,
        "passed": bool(total >= threshold - 1e-12),
    }


# ---------------------------------------------------------------------------------------------
# size(F): area of the final region on the table over the area of the placement region
# ---------------------------------------------------------------------------------------------


def polygon_area(polygon) -> float:
    """Unsigned area (m^2) of a simple (k, 2) polygon (shoelace formula); 0 for k < 3."""
    p = np.asarray(polygon, dtype=float).reshape(-1, 2)
    if len(p) < 3:
        return 0.0
    x, y = p[:, 0], p[:, 1]
    return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2.0)


def clip_to_rectangle(polygon, lo, hi) -> np.ndarray:
    """Sutherland-Hodgman clip of a (k, 2) polygon to the axis-aligned rectangle [lo, hi] -> (j, 2)."""
    out = [tuple(map(float, v)) for v in np.asarray(polygon, dtype=float).reshape(-1, 2)]
    for axis in (0, 1):
        for bound, keep_below in ((lo[axis], False), (hi[axis], True)):
            if not out:
                break
            src, out = out, []

            def inside(v, axis=axis, bound=bound, keep_below=keep_below):
                return v[axis] <= bound if keep_below else v[axis] >= bound

            for i, cur in enumerate(src):
                prev = src[i - 1]
                if inside(cur) != inside(prev):
                    t = (bound - prev[axis]) / (cur[axis] - prev[axis])
                    out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
                if inside(cur):
                    out.append(cur)
    return np.asarray(out, dtype=float).reshape(-1, 2)


def region_size(polygon_world, table_lo, table_hi, placement_area: float) -> float:
    """size(F) (Part C item 6): area of F clipped to the table top over the placement-region area.

    Parameters
    ----------
    polygon_world : (k, 2) float
        F in world x-y.
    table_lo, table_hi : (2,) float
        Corners of the table top (world x-y).
    placement_area : float
        m^2, > 0.

    Returns
    -------
    float in [0, 1] (capped at 1 when F is larger than the placement region).
    """
    if not placement_area > 0:
        raise InputError("must be > 0", field="placement.size")
    clipped = clip_to_rectangle(polygon_world, np.asarray(table_lo, float), np.asarray(table_hi, float))
    return float(min(1.0, polygon_area(clipped) / placement_area))
