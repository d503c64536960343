"""Minimum-jerk references: smooth_square and waypoints.

References (closed forms of the rest-to-rest quintic p = p0 + Δ·(10s³ − 15s⁴ + 6s⁵),
s = τ/T): p(T) = p0 + Δ, ṗ = ṗ̈ = 0 at both ends, peak speed 1.875·Δ/T at s = ½, peak
acceleration (10/√3)·Δ/T² at s = (3 − √3)/6; and central finite differences of the
position for the analytic derivatives.
"""

import math

import numpy as np
import pytest
from numpy.polynomial import polynomial as P

from copterlab.flight import trajectory as tr

CORNERS = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]], dtype=float)


def test_smooth_square_passes_the_corners_at_the_breaks():
    sq = tr.smooth_square()
    np.testing.assert_array_equal(sq.breaks_s, [0, 5, 10, 15, 20])
    s = sq.sample(sq.breaks_s)
    np.testing.assert_allclose(s.position_e[:, :2], CORNERS, atol=1e-12)
    np.testing.assert_allclose(s.position_e[:, 2], -10.0, atol=0)
    np.testing.assert_allclose(s.velocity_e, 0.0, atol=1e-12)       # rest at corners
    np.testing.assert_allclose(s.acceleration_e, 0.0, atol=1e-12)


def test_smooth_square_continuity_left_and_right_limits():
    # Left limit: segment k−1 at its end (numpy.polynomial on the stored series); right
    # limit: the sample at t_k. Position, velocity, acceleration equal to 1e-12.
    sq = tr.smooth_square()
    for k in range(1, 4):
        T = sq.breaks_s[k] - sq.breaks_s[k - 1]
        right = sq.sample_array(sq.breaks_s[k])
        for d in range(3):
            left = [P.polyval(T, P.polyder(sq.coefficients[k - 1, c], d)) for c in range(4)]
            np.testing.assert_allclose(left, right[d], atol=1e-12)


def test_smooth_square_peak_speed_and_acceleration_closed_forms():
    side, T = 10.0, 5.0
    sq = tr.smooth_square(side_m=side, leg_duration_s=T)
    # Peak speed at mid-leg = 1.875 · mean leg speed (= 3.75 m/s), 1e-12.
    mids = T * (np.arange(4) + 0.5)
    speed = np.linalg.norm(sq.sample(mids).velocity_e, axis=-1)
    np.testing.assert_allclose(speed, tr.QUINTIC_PEAK_SPEED_RATIO * side / T, rtol=1e-12)
    assert tr.QUINTIC_PEAK_SPEED_RATIO == 30.0 / 16.0
    # ...and it is the maximum over a fine grid (1e-9 relative).
    t = np.linspace(0.0, 20.0, 20001)
    s = sq.sample(t)
    assert np.max(np.linalg.norm(s.velocity_e, axis=-1)) == pytest.approx(3.75, rel=1e-9)
    # Peak acceleration (10/√3)·Δ/T² at s = (3 − √3)/6.
    a_peak = 10.0 / math.sqrt(3.0) * side / T**2
    s_star = (3.0 - math.sqrt(3.0)) / 6.0
    assert sq.sample(s_star * T).acceleration_e[0] == pytest.approx(a_peak, rel=1e-12)
    assert np.max(np.abs(s.acceleration_e)) == pytest.approx(a_peak, rel=1e-6)


def _check_fd(traj, times, h=1e-5, rel=1e-5):
    """Each derivative row d+1 against the central difference of row d, h = 1e-5 s:
    truncation h²/6·|next derivative| and rounding eps·|value|/h are both < 1e-9 here;
    asserted at 1e-5 relative to the row's largest magnitude."""
    a = traj.sample_array(times)
    fd = (traj.sample_array(times + h) - traj.sample_array(times - h)) / (2 * h)
    for d in range(4):
        scale = max(np.max(np.abs(a[:, d + 1])), 1e-12)
        np.testing.assert_allclose(fd[:, d], a[:, d + 1], atol=rel * scale)


def test_smooth_square_derivatives_match_finite_differences():
    sq = tr.smooth_square()
    rng = np.random.default_rng(11)
    leg = rng.integers(0, 4, 200)
    times = 5.0 * leg + rng.uniform(0.01, 4.99, 200)  # away from the breaks
    _check_fd(sq, times)


def test_waypoint_legs_respect_speed_and_pass_the_points():
    pts = np.array([[0.0, 0.0, 1.0], [3.0, 4.0, 1.0], [3.0, 4.0, 3.0], [-1.0, 1.0, 2.0]])
    v_max = 2.0
    w = tr.waypoints(pts, speed_m_s=v_max)
    L = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    # T = 1.875·L/v so the quintic's peak speed is exactly v (1e-12).
    np.testing.assert_allclose(np.diff(w.breaks_s), 1.875 * L / v_max, rtol=1e-15)
    np.testing.assert_allclose(w.sample(w.breaks_s).position_e, pts, atol=1e-12)
    mids = 0.5 * (w.breaks_s[:-1] + w.breaks_s[1:])
    np.testing.assert_allclose(np.linalg.norm(w.sample(mids).velocity_e, axis=-1), v_max,
                               rtol=1e-12)
    t = np.linspace(0.0, w.end_time_s, 40001)
    assert np.max(np.linalg.norm(w.sample(t).velocity_e, axis=-1)) <= v_max * (1 + 1e-12)
    # straight legs: the path stays on the segment between waypoints (1e-12 m)
    s = w.sample(np.linspace(w.breaks_s[0], w.breaks_s[1], 50)).position_e
    np.testing.assert_allclose(np.cross(s - pts[0], pts[1] - pts[0]), 0.0, atol=1e-12)


def test_waypoint_yaw_follows_the_same_profile():
    pts = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    yaw = np.array([0.0, 0.5, 2.0])
    w = tr.waypoints(pts, speed_m_s=1.0, yaw_rad=yaw, max_yaw_rate_rad_s=0.75)
    # leg 0: position-limited 1.875·1/1; leg 1: yaw-only, 1.875·1.5/0.75 = 3.75 s.
    np.testing.assert_allclose(np.diff(w.breaks_s), [1.875, 3.75], rtol=1e-15)
    s = w.sample(w.breaks_s)
    np.testing.assert_allclose(s.yaw_rad, yaw, atol=1e-12)
    np.testing.assert_allclose(s.yaw_rate_rad_s, 0.0, atol=1e-12)
    assert w.sample(w.breaks_s[1] + 1.875).yaw_rate_rad_s == pytest.approx(0.75, rel=1e-12)
    rng = np.random.default_rng(12)
    _check_fd(w, np.concatenate([rng.uniform(0.01, 1.86, 50), rng.uniform(1.9, 5.6, 50)]))


def test_waypoints_with_given_durations():
    pts = [[0, 0, 0], [2, 0, 0], [2, 2, 0]]
    w = tr.waypoints(pts, durations_s=[1.0, 4.0], yaw_rad=0.3)
    np.testing.assert_array_equal(w.breaks_s, [0.0, 1.0, 5.0])
    assert w.sample(0.5).velocity_e[0] == pytest.approx(1.875 * 2.0, rel=1e-12)
    np.testing.assert_allclose(w.sample(np.linspace(0, 5, 11)).yaw_rad, 0.3, atol=0)


def test_waypoints_bad_input():
    with pytest.raises(tr.TrajectoryError, match="exactly one of speed_m_s and durations_s"):
        tr.waypoints([[0, 0, 0], [1, 0, 0]])
    with pytest.raises(tr.TrajectoryError, match="exactly one"):
        tr.waypoints([[0, 0, 0], [1, 0, 0]], speed_m_s=1.0, durations_s=[1.0])
    with pytest.raises(tr.TrajectoryError, match=r"leg 1 \(waypoint 1 → 2\) has zero length"):
        tr.waypoints([[0, 0, 0], [1, 0, 0], [1, 0, 0]], speed_m_s=1.0)
    with pytest.raises(tr.TrajectoryError, match=r"points_e must have shape \(N ≥ 2, 3\)"):
        tr.waypoints([[0, 0, 0]], speed_m_s=1.0)
    with pytest.raises(tr.TrajectoryError, match=r"durations_s\[1\] = -1.0 s must be positive"):
        tr.waypoints([[0, 0, 0], [1, 0, 0], [2, 0, 0]], durations_s=[1.0, -1.0])
    with pytest.raises(tr.TrajectoryError, match="yaw_rad must be a scalar or have 2 entries"):
        tr.waypoints([[0, 0, 0], [1, 0, 0]], speed_m_s=1.0, yaw_rad=[0.0, 1.0, 2.0])
    with pytest.raises(tr.TrajectoryError, match="speed_m_s must be positive"):
        tr.waypoints([[0, 0, 0], [1, 0, 0]], speed_m_s=-1.0)
    with pytest.raises(tr.TrajectoryError, match="finite"):
        tr.waypoints([[0, 0, np.nan], [1, 0, 0]], speed_m_s=1.0)
    with pytest.raises(tr.TrajectoryError, match="must be positive"):
        tr.smooth_square(side_m=0.0)
