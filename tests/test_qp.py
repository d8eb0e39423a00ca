"""Qp (method.md A6, Part C 4) on hand-made inputs, and size(F)."""

from __future__ import annotations

import numpy as np
import pytest

from pregrasp_cli.errors import InputError
from pregrasp_cli.qp import QpWeights, clip_to_rectangle, comfort_summands, polygon_area, qp, region_size

LIMITS = np.array([[-2.0, 2.0], [-1.0, 3.0], [0.0, 1.0]])


def test_comfort_is_two_at_mid_range_and_one_at_limits():
    mid = LIMITS.mean(axis=1)
    assert np.allclose(comfort_summands(mid, LIMITS), 2.0)
    assert np.allclose(comfort_summands(LIMITS[:, 0], LIMITS), 1.0)
    assert np.allclose(comfort_summands(LIMITS[:, 1], LIMITS), 1.0)
    quarter = LIMITS[:, 0] + 0.25 * (LIMITS[:, 1] - LIMITS[:, 0])
    assert np.allclose(comfort_summands(quarter, LIMITS), 1.0 / (0.25**2 + 0.75**2))


def test_terms_exact_with_default_weights():
    m = len(LIMITS)
    r = qp([True, False, True, True, False], 0.25, 1.0, LIMITS.mean(axis=1), LIMITS)
    assert r["weights"] == {"a1": 0.2, "a2": 1.0, "a3": 1.0, "a4": pytest.approx(1 / 3)}
    assert r["terms"]["contacts"] == pytest.approx(0.6)
    assert r["terms"]["region"] == pytest.approx(0.25)
    assert r["terms"]["constraints"] == pytest.approx(1.0)
    assert r["terms"]["comfort"] == pytest.approx(2 * (1 / m) * m)
    assert r["total"] == pytest.approx(0.6 + 0.25 + 1.0 + 2.0)
    assert r["maximum"] == pytest.approx(5.0)
    assert r["threshold"] == pytest.approx(3.0)
    assert r["passed"] is True
    at_limits = qp([False] * 5, 0.0, 0.0, LIMITS[:, 0], LIMITS)
    assert at_limits["terms"]["comfort"] == pytest.approx(1.0)  # a4 * m
    assert at_limits["total"] == pytest.approx(1.0)
    assert at_limits["passed"] is False


def test_weights_and_threshold_are_configurable():
    w = QpWeights(a1=1.0, a2=2.0, a3=0.5, a4=0.0, threshold_fraction=0.5)
    r = qp([True, True], 0.5, 1.0, [0.0, 0.0, 0.5], LIMITS, w)
    assert r["terms"] == pytest.approx({"contacts": 2.0, "region": 1.0, "constraints": 0.5, "comfort": 0.0})
    assert r["maximum"] == pytest.approx(2.0 + 2.0 + 0.5)
    assert r["threshold"] == pytest.approx(0.5 * 4.5)
    with pytest.raises(InputError, match="threshold"):
        QpWeights(threshold_fraction=1.5)
    with pytest.raises(InputError, match="a2"):
        QpWeights(a2=-1.0)


def test_bad_limits_are_refused():
    with pytest.raises(InputError):
        comfort_summands([0.0], [[1.0, 1.0]])
    with pytest.raises(InputError):
        comfort_summands([0.0, 1.0], [[0.0, 1.0]])


def test_region_size_clips_to_the_table():
    square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    assert polygon_area(square) == pytest.approx(1.0)
    clipped = clip_to_rectangle(square, np.array([0.5, -1.0]), np.array([2.0, 0.25]))
    assert polygon_area(clipped) == pytest.approx(0.5 * 0.25)
    assert region_size(square, [0.5, -1.0], [2.0, 0.25], 0.5) == pytest.approx(0.25)
    assert region_size(square, [5, 5], [6, 6], 1.0) == 0.0
    assert region_size(square, [-9, -9], [9, 9], 0.1) == 1.0  # capped
    with pytest.raises(InputError):
        region_size(square, [0, 0], [1, 1], 0.0)
