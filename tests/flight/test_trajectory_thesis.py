"""Thesis square (Table 27), hover, holding and the piecewise-polynomial container.

References: Table 27 of the thesis as quoted in shared/spec/flight.md (closed forms in t),
and an independent evaluation of the stored power series with numpy.polynomial.
"""

import numpy as np
import pytest
from numpy.polynomial import polynomial as P

from copterlab.errors import CopterlabError
from copterlab.flight import trajectory as tr


def table27(t):
    """Table 27: z_d = −10 m, ψ_d = 0; legs of 2 m/s along the 10 m square."""
    if t < 5:
        return np.array([2 * t, 0.0, -10.0]), np.array([2.0, 0, 0])
    if t < 10:
        return np.array([10.0, 2 * (t - 5), -10.0]), np.array([0, 2.0, 0])
    if t < 15:
        return np.array([10 - 2 * (t - 10), 10.0, -10.0]), np.array([-2.0, 0, 0])
    return np.array([0.0, 10 - 2 * (t - 15), -10.0]), np.array([0, -2.0, 0])


@pytest.mark.parametrize("t", [0.0, 2.5, 5.0, 7.5, 12.5, 17.5, 20.0])
def test_thesis_square_matches_table_27(t):
    # Table 27 closed forms, 1e-12 m and m/s.
    s = tr.thesis_square().sample(t)
    pos, vel = table27(t)
    np.testing.assert_allclose(s.position_e, pos, atol=1e-12)
    np.testing.assert_allclose(s.velocity_e, vel, atol=1e-12)
    np.testing.assert_array_equal(s.acceleration_e, 0.0)
    assert s.yaw_rad == 0.0 and s.yaw_rate_rad_s == 0.0


def test_thesis_square_shape_and_corner_jumps():
    sq = tr.thesis_square()
    assert sq.duration_s == 20.0 and sq.order == 1
    np.testing.assert_array_equal(sq.breaks_s, [0, 5, 10, 15, 20])
    # Position continuous at the corners (Table 27 legs meet): left limit = right value.
    for k, t in enumerate([5.0, 10.0, 15.0], start=1):
        left = P.polyval(5.0, sq.coefficients[k - 1, :3].T)
        np.testing.assert_allclose(left, sq.sample(t).position_e, atol=1e-12)
    # Velocity is piecewise constant and jumps by 2√2 m/s at each corner (linear legs).
    v = sq.sample(np.array([4.999, 5.0, 9.999, 10.0])).velocity_e
    np.testing.assert_allclose(v, [[2, 0, 0], [0, 2, 0], [0, 2, 0], [-2, 0, 0]], atol=1e-12)


def test_hover_is_constant():
    h = tr.hover()
    t = np.linspace(-5.0, 30.0, 71)
    s = h.sample(t)
    np.testing.assert_array_equal(s.position_e, np.broadcast_to([0.0, 0.0, 10.0], (71, 3)))
    for arr in (s.velocity_e, s.acceleration_e, s.jerk_e, s.snap_e, s.yaw_rate_rad_s,
                s.yaw_accel_rad_s2):
        np.testing.assert_array_equal(arr, 0.0)
    assert h.duration_s == 20.0
    h2 = tr.hover(position_e=(1.0, -2.0, 3.0), yaw_rad=0.5, duration_s=4.0)
    np.testing.assert_array_equal(h2.sample(2.0).position_e, [1.0, -2.0, 3.0])
    assert h2.sample(2.0).yaw_rad == 0.5


def test_holds_before_start_and_after_end():
    # Before t_0: first value, zero derivatives; after t_K: final value, zero derivatives.
    sq = tr.thesis_square()
    before, after = sq.sample(-1.0), sq.sample(25.0)
    np.testing.assert_array_equal(before.position_e, [0.0, 0.0, -10.0])
    np.testing.assert_array_equal(after.position_e, [0.0, 0.0, -10.0])
    np.testing.assert_array_equal(before.velocity_e, 0.0)
    np.testing.assert_array_equal(after.velocity_e, 0.0)
    sm = tr.smooth_square(side_m=4.0, leg_duration_s=2.0)
    raw = sm.sample_array(np.array([-0.5, 8.5]))
    np.testing.assert_array_equal(raw[:, 1:], 0.0)
    np.testing.assert_allclose(raw[1, 0], [0.0, 0.0, -10.0, 0.0], atol=1e-12)


def _independent(traj, t):
    """(5, 4) derivatives by numpy.polynomial on the stored power series."""
    k = min(max(np.searchsorted(traj.breaks_s, t, side="right") - 1, 0),
            len(traj.breaks_s) - 2)
    tau = t - traj.breaks_s[k]
    out = np.zeros((5, 4))
    for c in range(4):
        coef = traj.coefficients[k, c]
        for d in range(5):
            out[d, c] = P.polyval(tau, P.polyder(coef, d)) if d < len(coef) else 0.0
    return out


@pytest.mark.parametrize("make", [tr.thesis_square, tr.smooth_square, tr.hover])
def test_kernel_numpy_and_independent_evaluation_agree(make):
    traj = make()
    rng = np.random.default_rng(7)
    times = np.concatenate([rng.uniform(traj.start_time_s, traj.end_time_s, 40),
                            traj.breaks_s])
    batch = traj.sample_array(times)
    out = np.empty((5, 4))
    for i, t in enumerate(times):
        ref = _independent(traj, t)
        got = tr.nb_sample_trajectory(traj.breaks_s, traj.coefficients, t, out)
        assert got is out
        np.testing.assert_allclose(out, ref, atol=1e-12, rtol=1e-12)
        np.testing.assert_array_equal(tr.nb_sample_trajectory_new(traj.breaks_s,
                                                                  traj.coefficients, t), out)
        np.testing.assert_array_equal(batch[i], out)
    s = traj.sample(times)
    np.testing.assert_array_equal(s.position_e, batch[:, 0, :3])
    np.testing.assert_array_equal(s.snap_e, batch[:, 4, :3])
    np.testing.assert_array_equal(s.yaw_accel_rad_s2, batch[:, 2, 3])


def test_sample_shapes_follow_time_shape():
    sq = tr.thesis_square()
    s = sq.sample(3.0)
    assert s.position_e.shape == (3,) and np.ndim(s.yaw_rad) == 0
    s2 = sq.sample(np.zeros((2, 5)))
    assert s2.position_e.shape == (2, 5, 3) and s2.yaw_rate_rad_s.shape == (2, 5)


def test_to_dataframe_grid_and_columns():
    df = tr.thesis_square().to_dataframe(dt_s=0.01)
    assert len(df) == 2001  # 0, 0.01, ..., 20 s
    assert df["time_s"].iloc[-1] == pytest.approx(20.0, abs=1e-12)
    for col in ("x_m", "vel_y_m_s", "acc_z_m_s2", "jerk_x_m_s3", "snap_y_m_s4", "yaw_rad",
                "yaw_rate_rad_s", "yaw_accel_rad_s2"):
        assert col in df.columns
    row = df.iloc[750]  # t = 7.5 s: Table 27, (10, 5, −10)
    assert (row["x_m"], row["y_m"], row["z_m"]) == pytest.approx((10, 5, -10), abs=1e-12)


def test_bad_definitions_are_rejected():
    with pytest.raises(tr.TrajectoryError, match="strictly increasing"):
        tr.PiecewisePolynomial(np.array([0.0, 1.0, 1.0]), np.zeros((2, 4, 2)))
    with pytest.raises(tr.TrajectoryError, match=r"coefficients must have shape \(K=2, 4"):
        tr.PiecewisePolynomial(np.array([0.0, 1.0, 2.0]), np.zeros((2, 3, 2)))
    with pytest.raises(tr.TrajectoryError, match="finite"):
        tr.PiecewisePolynomial(np.array([0.0, np.nan]), np.zeros((1, 4, 2)))
    with pytest.raises(CopterlabError):  # the CLI turns it into a one-line message
        tr.hover(duration_s=0.0)
    with pytest.raises(tr.TrajectoryError, match="position_e must have 3 entries"):
        tr.hover(position_e=(0.0, 1.0))
    with pytest.raises(tr.TrajectoryError, match="sample times must be finite"):
        tr.thesis_square().sample(np.nan)


def test_stored_arrays_are_read_only():
    sq = tr.thesis_square()
    with pytest.raises(ValueError):
        sq.coefficients[0, 0, 0] = 1.0
