"""Attitude estimators: accuracy against synthetic truth through the whole sensor chain,
and closed-form behaviour (bias-induced offset, convergence, pure gyro integration).

Accuracy targets are those of issue 5: roll/pitch RMS error ≤ 1° in hover and ≤ 2° in a
manoeuvre (tilts up to 20°, accelerations of a few m/s²).
"""

import math

import numpy as np
import pytest

from copterlab.onboard.estimators import AttitudeEKF, ComplementaryFilter, EkfNoise, EstimatorError
from copterlab.onboard.hal import ImuSample
from copterlab.onboard.sim.synthetic import hover_truth, manoeuvre_truth, run_sensor_chain
from copterlab.physics.constants import GRAVITY
from copterlab.physics.rotation import (
    euler_zxy_to_quat,
    quat_multiply,
    rotation_vector_to_quat,
)
from copterlab.units import DEG

ESTIMATORS = {"complementary": ComplementaryFilter, "ekf": AttitudeEKF}
LEVEL = (0.0, 0.0, GRAVITY)


@pytest.fixture(scope="module")
def hover():
    return hover_truth(duration_s=20.0, rest_s=5.0, vibration_m_s2=3.0, seed=0)


@pytest.fixture(scope="module")
def manoeuvre():
    return manoeuvre_truth(duration_s=20.0, rest_s=5.0, tilt_deg=20.0, seed=0)


def test_synthetic_truths_have_the_intended_motion(hover, manoeuvre):
    flying = manoeuvre.time_s >= manoeuvre.rest_s
    assert np.max(np.abs(manoeuvre.euler[flying, :2])) / DEG == pytest.approx(20.0, abs=0.1)
    # altitude held with thrust only: horizontal acceleration g·tan(tilt), 3.6 m/s² per
    # axis at 20°, up to ~5 m/s² combined: "a few m/s²"
    assert 3.0 < manoeuvre.horizontal_accel_max_m_s2() < 6.0
    # hover: a wander of 1.5° and vibration of 3 m/s² on z (78 Hz) plus 0.6× at 156 Hz
    fz = hover.specific_force_b[hover.time_s >= hover.rest_s + 1.0, 2]
    assert np.max(np.abs(hover.euler[:, :2])) / DEG < 1.6
    assert np.max(fz) - GRAVITY > 3.0


@pytest.mark.parametrize("name", list(ESTIMATORS))
@pytest.mark.parametrize("seed", [1])
def test_hover_with_vibration_roll_pitch_rms_within_1_degree(hover, name, seed):
    # chip drawn within the full datasheet tolerance bands, calibrated on the 5 s rest
    res = run_sensor_chain(hover, ESTIMATORS[name](), seed=seed)
    assert res.roll_rms_deg <= 1.0 and res.pitch_rms_deg <= 1.0
    assert res.n_saturated == 0
    assert res.calibration.still


@pytest.mark.parametrize("name", list(ESTIMATORS))
@pytest.mark.parametrize("seed", [2])
def test_manoeuvre_roll_pitch_rms_within_2_degrees(manoeuvre, name, seed):
    res = run_sensor_chain(manoeuvre, ESTIMATORS[name](), seed=seed)
    assert res.roll_rms_deg <= 2.0 and res.pitch_rms_deg <= 2.0
    df = res.to_dataframe()
    assert len(df) == len(res.time_s) and "roll_error_deg" in df


def run_samples(est, gyro, accel=LEVEL, n=1000, dt=0.01, saturated=False):
    e = None
    for k in range(n):
        e = est.update(ImuSample(k * dt, accel, gyro, 25.0, saturated), dt)
    return e


def test_uncompensated_bias_gives_the_closed_form_offset_with_a_proportional_filter():
    # ė = b − k_P·sin e ⇒ steady e = asin(b·τ): 0.1 °/s × 10 s → 1.000° (1 % tolerance)
    b = 0.1 * DEG
    est = ComplementaryFilter(tau_s=10.0, bias_tau_s=None)
    e = run_samples(est, (b, 0.0, 0.0), n=20000, dt=0.01)  # 200 s = 20 τ
    assert e.roll_rad == pytest.approx(math.asin(b * 10.0), rel=0.01)
    # pure gyro integration (no accelerometer): drifts b·t without bound
    free = ComplementaryFilter(tau_s=1e12, bias_tau_s=None)
    e = run_samples(free, (b, 0.0, 0.0), n=20000, dt=0.01)
    assert e.roll_rad == pytest.approx(b * 200.0, rel=1e-6)


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_bias_is_estimated_and_the_tilt_error_removed(name):
    b = (0.2 * DEG, -0.1 * DEG, 0.0)
    est = ESTIMATORS[name]()
    e = run_samples(est, b, n=40000, dt=0.01)  # 400 s
    assert abs(e.roll_rad) < 0.02 * DEG and abs(e.pitch_rad) < 0.02 * DEG
    assert e.gyro_bias_rad_s[:2] == pytest.approx(b[:2], abs=0.005 * DEG)
    assert e.omega_b[:2] == pytest.approx((0.0, 0.0), abs=0.005 * DEG)


def test_convergence_from_an_initial_error_follows_the_closed_form():
    # level vehicle, estimate starts at 10° roll: ė = −k_P·sin e has the exact solution
    # tan(e/2) = tan(e0/2)·exp(−t/τ) (accelerometer pre-filter off: the closed form has none)
    tau = 2.0
    est = ComplementaryFilter(tau_s=tau, bias_tau_s=None, accel_lpf_hz=0.0,
                              initial_quaternion=euler_zxy_to_quat([10 * DEG, 0.0, 0.0]))
    e = run_samples(est, (0.0, 0.0, 0.0), n=1000, dt=0.002)  # t = 2 s = τ
    expected = 2 * math.atan(math.tan(5 * DEG) * math.exp(-1.0))
    assert e.roll_rad == pytest.approx(expected, rel=2e-3)


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_gyro_integration_matches_the_rotation_module(name):
    # a constant body rate, accelerometer flagged clipped (so ignored): q(t) = q0 ⊗ exp(ω·t)
    w = np.array([0.3, -0.2, 0.5])
    q0 = euler_zxy_to_quat([0.1, -0.2, 0.3])
    est = ESTIMATORS[name](initial_quaternion=q0)
    e = run_samples(est, tuple(w), n=500, dt=0.002, saturated=True)
    expected = quat_multiply(q0, rotation_vector_to_quat(w * 1.0))
    sign = 1.0 if np.dot(expected, e.quaternion) > 0 else -1.0
    assert np.array(e.quaternion) == pytest.approx(sign * expected, abs=1e-9)
    assert e.accel_trust == 0.0


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_first_sample_initialises_roll_and_pitch_from_gravity(name):
    phi, theta = 12 * DEG, -7 * DEG
    up = GRAVITY * np.array([-math.cos(phi) * math.sin(theta), math.sin(phi),
                             math.cos(phi) * math.cos(theta)])
    e = ESTIMATORS[name]().update(ImuSample(0.0, tuple(up), (0.0, 0.0, 0.0), 25.0), 0.002)
    assert (e.roll_rad, e.pitch_rad, e.yaw_rad) == pytest.approx((phi, theta, 0.0), abs=1e-6)


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_bad_time_steps_are_rejected_and_zero_is_harmless(name):
    est = ESTIMATORS[name]()
    s = ImuSample(0.0, LEVEL, (0.1, 0.0, 0.0), 25.0)
    est.update(s, 0.002)
    q = est.quaternion
    for bad in (-0.001, float("nan"), float("inf")):
        with pytest.raises(EstimatorError, match="time step"):
            est.update(s, bad)
    est.update(s, 0.0)  # the loop-time-zero defect of appendix H: no division, no change
    assert est.quaternion == pytest.approx(q, abs=1e-15)


def test_ekf_starts_at_its_steady_state_covariance():
    # the filter's initial tilt/bias blocks are the fixed point of the discrete Riccati
    # recursion of one level axis at rest (x = [δθ, δb], F = [[1, −dt], [0, 1]],
    # H = [g, 0], Q = diag(σ_g², σ_b²)·dt, R = N²/dt, the defaults' densities):
    # P = F P Fᵀ + Q − F P Hᵀ (H P Hᵀ + R)⁻¹ H P Fᵀ, exact up to rounding (residual
    # ≤ 1e-9 of √(P_ii P_jj), solver rounding is ~1e-15); P symmetric positive definite
    dt = 0.002
    ekf = AttitudeEKF(nominal_dt_s=dt)
    sigma_g, sigma_b, N = 0.005 * DEG, 2e-4 * DEG, 0.0086  # the constructor's defaults
    F = np.array([[1.0, -dt], [0.0, 1.0]])
    H = np.array([[GRAVITY, 0.0]])
    Q = np.diag([sigma_g ** 2, sigma_b ** 2]) * dt
    R = N ** 2 / dt
    for axis in (0, 1):
        idx = [axis, 3 + axis]
        P = ekf.P[np.ix_(idx, idx)]
        assert P[0, 1] == P[1, 0] and np.all(np.linalg.eigvalsh(P) > 0.0)
        PHt = P @ H.T
        residual = F @ P @ F.T + Q - (F @ PHt) @ (F @ PHt).T / ((H @ PHt).item() + R) - P
        scale = np.sqrt(np.outer(np.diag(P), np.diag(P)))
        assert np.all(np.abs(residual) <= 1e-9 * scale), residual / scale
    assert ekf.P[2, 2] == pytest.approx((0.01 * DEG) ** 2)  # initial_yaw_std_rad 0.01°
    with pytest.raises(EstimatorError):
        AttitudeEKF(noise=EkfNoise(accel_noise_density_m_s2_rthz=0.0))
    with pytest.raises(EstimatorError):
        ComplementaryFilter(tau_s=-1.0)


@pytest.fixture(scope="module")
def square_flight_truth():
    from copterlab.flight.simulate import simulate
    from copterlab.flight.trajectory import smooth_square
    from copterlab.flight.vehicle import thesis_vehicle
    from copterlab.onboard.sim.synthetic import truth_from_flight

    flight = simulate(thesis_vehicle(), smooth_square())
    return truth_from_flight(flight, rest_s=5.0, vibration_m_s2=3.0)


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_square_flown_by_the_simulator_within_2_degrees(square_flight_truth, name):
    # open loop (the controller flies on true attitude): the sensor chain on the motion of
    # the simulated thesis vehicle along the smooth 10 m square (tilts up to 13°)
    assert np.max(np.abs(square_flight_truth.euler[:, :2])) > 10 * DEG
    res = run_sensor_chain(square_flight_truth, ESTIMATORS[name](), seed=1)
    assert res.roll_rms_deg <= 2.0 and res.pitch_rms_deg <= 2.0
