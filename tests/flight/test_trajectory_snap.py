"""Minimum-snap references (minimum_snap, smooth_square(method="min_snap")).

References: the closed-form single-segment rest-to-rest minimum-snap septic
p = p0 + Δ·(35s⁴ − 84s⁵ + 70s⁶ − 20s⁷); the Euler–Lagrange conditions of ∫snap² (C6 at
interior waypoints); optimality against a feasible competitor (the septic that stops at
every waypoint), costs integrated exactly with numpy.polynomial.
"""

import numpy as np
import pytest
from numpy.polynomial import polynomial as P

from copterlab.flight import trajectory as tr


def test_single_segment_is_the_closed_form_septic():
    # 1e-12 on the power-series coefficients (T = 2 s, Δ = (1, −2, 3) m, Δψ = 0.5 rad).
    T = 2.0
    m = tr.minimum_snap([[0, 0, 0], [1, -2, 3]], [T], yaw_rad=[0.0, 0.5])
    shape = np.array([0, 0, 0, 0, 35, -84, 70, -20.0]) / T ** np.arange(8)
    for c, delta in enumerate([1.0, -2.0, 3.0, 0.5]):
        np.testing.assert_allclose(m.coefficients[0, c], delta * shape, atol=1e-12)


def _limits(traj, k, d):
    """Left and right limits of the d-th derivative at break k, per channel."""
    T = traj.breaks_s[k] - traj.breaks_s[k - 1]
    left = [P.polyval(T, P.polyder(traj.coefficients[k - 1, c], d)) for c in range(4)]
    right = [P.polyval(0.0, P.polyder(traj.coefficients[k, c], d)) for c in range(4)]
    return np.array(left), np.array(right)


def test_min_snap_square_passes_corners_and_is_c6():
    sq = tr.smooth_square(method="min_snap")
    corners = [[0, 0, -10], [10, 0, -10], [10, 10, -10], [0, 10, -10], [0, 0, -10]]
    np.testing.assert_allclose(sq.sample(sq.breaks_s).position_e, corners, atol=1e-12)
    # at rest at the start and the end: velocity, acceleration, jerk zero (1e-12)
    for t in (0.0, 20.0):
        np.testing.assert_allclose(sq.sample_array(t)[1:4], 0.0, atol=1e-12)
    # Euler–Lagrange: derivatives 1..6 continuous at the corners; relative 1e-12 of the
    # derivative's scale (|p⁽ᵈ⁾| ≤ ~10·(4/5)ᵈ here); the 7th jumps.
    for k in (1, 2, 3):
        for d in range(0, 7):
            left, right = _limits(sq, k, d)
            np.testing.assert_allclose(left, right, atol=1e-12 * max(1.0, np.abs(left).max()))
        left, right = _limits(sq, k, 7)
        assert np.abs(left - right).max() > 1e-3
    # it does not stop at the corners
    assert np.linalg.norm(sq.sample(5.0).velocity_e) > 1.0


def _snap_cost(traj):
    """Exact ∫‖snap‖² dt over x, y, z."""
    total = 0.0
    for k in range(len(traj.breaks_s) - 1):
        T = traj.breaks_s[k + 1] - traj.breaks_s[k]
        for c in range(3):
            s4 = P.polyder(traj.coefficients[k, c], 4)
            total += P.polyval(T, P.polyint(P.polymul(s4, s4)))
    return total


def test_min_snap_costs_less_than_stopping_at_each_waypoint():
    pts = np.array([[0.0, 0, 0], [2, 1, 0], [3, 3, 1], [1, 4, 1]])
    T = np.array([2.0, 1.5, 2.5])
    best = tr.minimum_snap(pts, T)
    # feasible competitor: the rest-to-rest septic on every leg (same points, same times)
    shape = np.array([0, 0, 0, 0, 35, -84, 70, -20.0])
    coef = np.zeros((3, 4, 8))
    for k in range(3):
        for c in range(3):
            coef[k, c] = shape * (pts[k + 1, c] - pts[k, c]) / T[k] ** np.arange(8)
            coef[k, c, 0] = pts[k, c]
    stop = tr.PiecewisePolynomial(np.concatenate([[0], np.cumsum(T)]), coef)
    np.testing.assert_allclose(stop.sample(stop.breaks_s).position_e, pts, atol=1e-12)
    assert _snap_cost(best) < 0.9 * _snap_cost(stop)


def test_min_snap_derivatives_match_finite_differences():
    # Central difference h = 1e-5 s, 1e-5 relative to each row's largest magnitude.
    sq = tr.smooth_square(method="min_snap")
    rng = np.random.default_rng(13)
    t = 5.0 * rng.integers(0, 4, 100) + rng.uniform(0.01, 4.99, 100)
    h = 1e-5
    a = sq.sample_array(t)
    fd = (sq.sample_array(t + h) - sq.sample_array(t - h)) / (2 * h)
    for d in range(4):
        scale = np.abs(a[:, d + 1]).max()
        np.testing.assert_allclose(fd[:, d], a[:, d + 1], atol=1e-5 * scale)


def test_min_snap_bad_input():
    with pytest.raises(tr.TrajectoryError, match="durations_s must have 1 entries"):
        tr.minimum_snap([[0, 0, 0], [1, 0, 0]], [1.0, 2.0])
    with pytest.raises(tr.TrajectoryError, match="method must be 'min_jerk' or 'min_snap'"):
        tr.smooth_square(method="spline")
