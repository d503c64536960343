"""ZXY Euler angles and rotation matrices (copterlab.physics.rotation).

References: the closed-form elementary rotations Rz, Rx, Ry; the corrected thesis eqs 2.2
and 2.4 as written in shared/spec/flight.md; the kinematic identity ω_b^ = R_ebᵀ·Ṙ_eb; the
linearised translational model of eqs 4.30 (signs of the tilt).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from copterlab.physics import rotation as rot

# φ kept 0.07 rad away from ±π/2 (|cos φ| ≥ 0.07); θ, ψ inside (−π, π) so atan2 returns them.
ROLL = st.floats(-1.5, 1.5)
ANGLE = st.floats(-3.14, 3.14)


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@pytest.mark.parametrize("angle", [-2.5, -0.4, 0.0, 0.7, 3.0])
def test_elementary_rotations_match_closed_forms(angle):
    # Closed forms Rz/Rx/Ry, exact to rounding (1e-15).
    np.testing.assert_allclose(rot.euler_zxy_to_matrix([0.0, 0.0, angle]), rz(angle), atol=1e-15)
    np.testing.assert_allclose(rot.euler_zxy_to_matrix([angle, 0.0, 0.0]), rx(angle), atol=1e-15)
    np.testing.assert_allclose(rot.euler_zxy_to_matrix([0.0, angle, 0.0]), ry(angle), atol=1e-15)


@given(ROLL, ANGLE, ANGLE)
@settings(max_examples=200, deadline=None)
def test_matrix_is_zxy_product_orthonormal_and_proper(phi, theta, psi):
    # eq 2.2 corrected: R = Rz(ψ)·Rx(φ)·Ry(θ); RᵀR = I and det R = 1 to 1e-13.
    R = rot.euler_zxy_to_matrix([phi, theta, psi])
    np.testing.assert_allclose(R, rz(psi) @ rx(phi) @ ry(theta), atol=1e-14)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-13)
    assert abs(np.linalg.det(R) - 1.0) < 1e-13


@given(ROLL, ANGLE, ANGLE)
@settings(max_examples=200, deadline=None)
def test_euler_matrix_euler_round_trip(phi, theta, psi):
    # eq 2.4 corrected inverts eq 2.2 away from φ = ±π/2: recovered to 1e-11 rad.
    e = np.array([phi, theta, psi])
    np.testing.assert_allclose(rot.matrix_to_euler_zxy(rot.euler_zxy_to_matrix(e)), e,
                               atol=1e-11)


def test_inverse_formula_entries():
    # φ = asin(r32), θ = atan2(−r31, r33), ψ = atan2(−r12, r22) (spec eq 2.4), to 1e-15.
    R = rot.euler_zxy_to_matrix([0.4, -1.1, 2.2])
    e = rot.matrix_to_euler_zxy(R)
    assert e[0] == pytest.approx(math.asin(R[2, 1]), abs=1e-15)
    assert e[1] == pytest.approx(math.atan2(-R[2, 0], R[2, 2]), abs=1e-15)
    assert e[2] == pytest.approx(math.atan2(-R[0, 1], R[1, 1]), abs=1e-15)


def test_zxy_order_matters():
    # A different sequence (XYZ: Rx·Ry·Rz) gives a different matrix for the same angles.
    phi, theta, psi = 0.5, 0.4, 0.3
    R = rot.euler_zxy_to_matrix([phi, theta, psi])
    assert np.max(np.abs(R - rx(phi) @ ry(theta) @ rz(psi))) > 0.05
    # ...and also differs from the printed eq 2.2 typo (sin φ in Rz).
    typo = np.array([[math.cos(psi), -math.sin(phi), 0], [math.sin(phi), math.cos(psi), 0],
                     [0, 0, 1]])
    assert np.max(np.abs(R - typo @ rx(phi) @ ry(theta))) > 0.05


def test_tilt_signs_match_linearised_model():
    # Eqs 4.30 (z-up, ψ = 0): ẍ = g·θ, ÿ = −g·φ, so thrust b3 tilts to +x for θ > 0 and
    # to −y for φ > 0; positive yaw turns b1 toward +y (right-hand rule about z-up).
    a = 0.1
    b3_pitch = rot.euler_zxy_to_matrix([0.0, a, 0.0]) @ [0, 0, 1]
    b3_roll = rot.euler_zxy_to_matrix([a, 0.0, 0.0]) @ [0, 0, 1]
    b1_yaw = rot.euler_zxy_to_matrix([0.0, 0.0, a]) @ [1, 0, 0]
    np.testing.assert_allclose(b3_pitch, [math.sin(a), 0, math.cos(a)], atol=1e-15)
    np.testing.assert_allclose(b3_roll, [0, -math.sin(a), math.cos(a)], atol=1e-15)
    np.testing.assert_allclose(b1_yaw, [math.cos(a), math.sin(a), 0], atol=1e-15)


@pytest.mark.parametrize("phi", [math.pi / 2, -math.pi / 2])
def test_gimbal_lock_raises_naming_the_angle(phi):
    R = rot.euler_zxy_to_matrix([phi, 0.3, -0.2])
    with pytest.raises(rot.EulerSingularityError, match="φ = ±π/2"):
        rot.matrix_to_euler_zxy(R)
    with pytest.raises(ValueError):  # EulerSingularityError is a ValueError
        rot.quat_to_euler_zxy(rot.matrix_to_quat(R))
    with pytest.raises(rot.EulerSingularityError, match="index"):
        rot.matrix_to_euler_zxy(np.stack([np.eye(3), R]))
    with pytest.raises(rot.EulerSingularityError, match="Euler rates"):
        rot.body_rates_to_euler_rates([phi, 0.3, -0.2], [0.1, 0.2, 0.3])
    assert rot.nb_euler_singular(R)
    assert rot.nb_roll_singular(phi)


@pytest.mark.parametrize("phi", [math.pi / 2, -math.pi / 2])
def test_njit_kernel_gimbal_lock_convention_reproduces_R(phi):
    # At φ = ±π/2 only θ ± ψ is defined: the kernel returns ψ = 0, θ = θ0 ± ψ0, and the
    # angles rebuild the same matrix (1e-12).
    theta0, psi0 = 0.3, 0.2
    R = rot.euler_zxy_to_matrix([phi, theta0, psi0])
    e = rot.nb_matrix_to_euler_zxy(R)
    expected_theta = theta0 + psi0 if phi > 0 else theta0 - psi0
    np.testing.assert_allclose(e, [phi, expected_theta, 0.0], atol=1e-12)
    np.testing.assert_allclose(rot.euler_zxy_to_matrix(e), R, atol=1e-12)
    np.testing.assert_allclose(rot.nb_quat_to_euler_zxy(rot.matrix_to_quat(R)), e, atol=1e-12)


def test_near_gimbal_lock_is_still_accurate():
    # |cos φ| = 1e-6 ≫ 1e-9: defined, recovered to 1e-9 rad (error ~ eps/cos φ).
    e = np.array([math.pi / 2 - 1e-6, 0.7, -1.3])
    np.testing.assert_allclose(rot.matrix_to_euler_zxy(rot.euler_zxy_to_matrix(e)), e,
                               atol=1e-9)
    assert not rot.nb_euler_singular(rot.euler_zxy_to_matrix(e))


def _euler_path(t):
    """A smooth attitude history and its exact time derivative."""
    e = np.array([0.3 + 0.5 * math.sin(1.3 * t), -0.2 + 0.8 * t, 1.0 - 0.6 * t * t])
    de = np.array([0.65 * math.cos(1.3 * t), 0.8, -1.2 * t])
    return e, de


@pytest.mark.parametrize("t", [0.0, 0.4, 1.1, 2.0])
def test_euler_rate_map_matches_finite_difference_of_R(t):
    # ω_b^ = R_ebᵀ·Ṙ_eb with Ṙ by a central difference, h = 1e-5 s: truncation h²·|R'''|
    # ≈ 1e-10 and rounding eps/h ≈ 1e-11, so 1e-8 rad/s absolute.
    h = 1e-5
    e, de = _euler_path(t)
    R = rot.euler_zxy_to_matrix(e)
    dR = (rot.euler_zxy_to_matrix(_euler_path(t + h)[0])
          - rot.euler_zxy_to_matrix(_euler_path(t - h)[0])) / (2 * h)
    W = R.T @ dR
    np.testing.assert_allclose(W + W.T, 0.0, atol=1e-8)  # skew-symmetric
    omega_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
    omega = rot.euler_rates_to_body_rates(e, de)
    np.testing.assert_allclose(omega, omega_fd, atol=1e-8)
    # the inverse map recovers the Euler rates (1e-12 rad/s)
    np.testing.assert_allclose(rot.body_rates_to_euler_rates(e, omega), de, atol=1e-12)
    # spec's closed form for p, q, r (1e-15)
    cf, sf, ct, stt = math.cos(e[0]), math.sin(e[0]), math.cos(e[1]), math.sin(e[1])
    expected = [ct * de[0] - cf * stt * de[2], de[1] + sf * de[2], stt * de[0] + cf * ct * de[2]]
    np.testing.assert_allclose(omega, expected, atol=1e-15)


def test_broadcasting_and_scalar_calls_agree():
    rng = np.random.default_rng(1)
    e = rng.uniform(-1.4, 1.4, size=(5, 7, 3))
    R = rot.euler_zxy_to_matrix(e)
    assert R.shape == (5, 7, 3, 3)
    for i in range(5):
        for j in range(7):
            np.testing.assert_array_equal(R[i, j], rot.euler_zxy_to_matrix(e[i, j]))
    rates = rng.normal(size=(7, 3))
    w = rot.euler_rates_to_body_rates(e, rates)  # (5,7,3) with (7,3) broadcasts
    assert w.shape == (5, 7, 3)
    np.testing.assert_array_equal(w[2, 3], rot.euler_rates_to_body_rates(e[2, 3], rates[3]))
    assert rot.matrix_to_euler_zxy(R).shape == (5, 7, 3)


def test_numpy_and_njit_kernels_agree():
    # Same formula core: agreement to 1e-15 (ulp-level).
    rng = np.random.default_rng(2)
    for e in rng.uniform(-1.5, 1.5, size=(50, 3)):
        R = rot.euler_zxy_to_matrix(e)
        np.testing.assert_allclose(rot.nb_euler_zxy_to_matrix(e[0], e[1], e[2]), R, atol=1e-15)
        np.testing.assert_allclose(rot.nb_matrix_to_euler_zxy(R), rot.matrix_to_euler_zxy(R),
                                   atol=1e-15)
        d = rng.normal(size=3)
        w = rot.euler_rates_to_body_rates(e, d)
        np.testing.assert_allclose(rot.nb_euler_rates_to_body_rates(e, d), w, atol=1e-15)
        np.testing.assert_allclose(rot.nb_body_rates_to_euler_rates(e, w),
                                   rot.body_rates_to_euler_rates(e, w), atol=1e-15)
        assert not rot.nb_euler_singular(R)


def test_bad_input_is_rejected():
    with pytest.raises(ValueError, match="euler must have a last axis of length 3"):
        rot.euler_zxy_to_matrix([0.1, 0.2])
    with pytest.raises(ValueError, match="euler contains NaN"):
        rot.euler_zxy_to_matrix([0.1, np.nan, 0.0])
    with pytest.raises(ValueError, match=r"R_eb must have shape \(\.\.\., 3, 3\)"):
        rot.matrix_to_euler_zxy(np.eye(4))
    with pytest.raises(ValueError, match="omega_b"):
        rot.body_rates_to_euler_rates([0, 0, 0], [1.0, np.inf, 0.0])
