"""Quaternions (copterlab.physics.rotation): scalar-first [w, x, y, z], Hamilton product.

References: closed forms — the rotation of a unit quaternion, R(a ⊗ b) = R(a)·R(b), the
exponential R(t) = R(0)·expm([ω_b]× t) for a constant body rate (scipy.linalg.expm as the
independent evaluation), and the elementary quaternions of half angles.
"""

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from copterlab.physics import rotation as rot

QUAT_RAW = arrays(np.float64, 4, elements=st.floats(-1.0, 1.0)).filter(
    lambda a: np.linalg.norm(a) > 0.1)


def _same_rotation(a, b, atol):
    """Quaternions a and b equal up to the sign (q and −q are the same rotation)."""
    return min(np.max(np.abs(a - b)), np.max(np.abs(a + b))) < atol


@given(QUAT_RAW)
@settings(max_examples=200, deadline=None)
def test_quat_matrix_quat_round_trip(raw):
    # Shepperd's method inverts quat_to_matrix to 1e-14 for any unit q, w ≥ 0.
    q = rot.quat_normalize(raw)
    R = rot.quat_to_matrix(q)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert abs(np.linalg.det(R) - 1.0) < 1e-14
    back = rot.matrix_to_quat(R)
    assert back[0] >= 0.0
    assert abs(np.linalg.norm(back) - 1.0) < 1e-15
    assert _same_rotation(back, q, 1e-14)


@pytest.mark.parametrize("angle", [math.pi, -math.pi + 1e-12, 3.0])
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_matrix_to_quat_near_half_turn(angle, axis):
    # Near 180° the trace is ≈ −1; Shepperd's branch keeps 1e-15 accuracy.
    e = np.zeros(3)
    e[axis] = angle
    R = rot.euler_zxy_to_matrix(e)
    np.testing.assert_allclose(rot.quat_to_matrix(rot.matrix_to_quat(R)), R, atol=1e-15)


@given(st.floats(-1.5, 1.5), st.floats(-3.14, 3.14), st.floats(-3.14, 3.14))
@settings(max_examples=200, deadline=None)
def test_euler_quat_consistent_with_matrix(phi, theta, psi):
    # q = qz(ψ)⊗qx(φ)⊗qy(θ) represents Rz·Rx·Ry (1e-14); back to angles to 1e-11 rad.
    e = np.array([phi, theta, psi])
    q = rot.euler_zxy_to_quat(e)
    assert q[0] >= 0.0
    np.testing.assert_allclose(rot.quat_to_matrix(q), rot.euler_zxy_to_matrix(e), atol=1e-14)
    assert _same_rotation(q, rot.matrix_to_quat(rot.euler_zxy_to_matrix(e)), 1e-14)
    np.testing.assert_allclose(rot.quat_to_euler_zxy(q), e, atol=1e-11)


def test_elementary_quaternions():
    # Rotation about z by ψ: [cos ψ/2, 0, 0, sin ψ/2] (closed form, 1e-16).
    np.testing.assert_allclose(rot.euler_zxy_to_quat([0, 0, 0.8]),
                               [math.cos(0.4), 0, 0, math.sin(0.4)], atol=1e-16)
    np.testing.assert_allclose(rot.euler_zxy_to_quat([0.8, 0, 0]),
                               [math.cos(0.4), math.sin(0.4), 0, 0], atol=1e-16)
    np.testing.assert_allclose(rot.euler_zxy_to_quat([0, 0.8, 0]),
                               [math.cos(0.4), 0, math.sin(0.4), 0], atol=1e-16)


def test_hamilton_product_composes_rotations():
    # R(a ⊗ b) = R(a)·R(b); q ⊗ q* = identity; R(q*) = R(q)ᵀ; i⊗j = k (Hamilton), 1e-15.
    rng = np.random.default_rng(3)
    a = rot.quat_normalize(rng.normal(size=(20, 4)))
    b = rot.quat_normalize(rng.normal(size=(20, 4)))
    np.testing.assert_allclose(rot.quat_to_matrix(rot.quat_multiply(a, b)),
                               rot.quat_to_matrix(a) @ rot.quat_to_matrix(b), atol=1e-14)
    ident = rot.quat_multiply(a, rot.quat_conjugate(a))
    np.testing.assert_allclose(ident, np.broadcast_to([1.0, 0, 0, 0], ident.shape), atol=1e-15)
    np.testing.assert_allclose(rot.quat_to_matrix(rot.quat_conjugate(a)),
                               np.swapaxes(rot.quat_to_matrix(a), -1, -2), atol=1e-15)
    np.testing.assert_array_equal(rot.quat_multiply([0, 1, 0, 0], [0, 0, 1, 0]), [0, 0, 0, 1])


def test_quat_rotate_equals_matrix_product():
    # v_e = R_eb·v_b (1e-14), shapes broadcast.
    rng = np.random.default_rng(4)
    q = rot.quat_normalize(rng.normal(size=(30, 4)))
    v = rng.normal(size=(30, 3))
    expected = np.einsum("nij,nj->ni", rot.quat_to_matrix(q), v)
    np.testing.assert_allclose(rot.quat_rotate(q, v), expected, atol=1e-14)
    for i in range(30):
        np.testing.assert_allclose(rot.nb_quat_rotate(q[i], v[i]), expected[i], atol=1e-14)


def _rk4(q, omega, dt, n):
    for _ in range(n):
        k1 = rot.quat_derivative(q, omega)
        k2 = rot.quat_derivative(q + 0.5 * dt * k1, omega)
        k3 = rot.quat_derivative(q + 0.5 * dt * k2, omega)
        k4 = rot.quat_derivative(q + dt * k3, omega)
        q = q + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q


def test_quat_derivative_integrates_constant_body_rate_to_exponential():
    # Constant ω_b for t = 1 s: closed form R(t) = R(0)·expm([ω_b]× t) and
    # q(t) = q(0) ⊗ [cos(|ω|t/2), sin(|ω|t/2)·ω/|ω|]. RK4 with dt = 1 ms has global error
    # ~ (|ω|·dt)⁴ ≈ 3e-11, asserted at 1e-9.
    q0 = rot.euler_zxy_to_quat([0.2, -0.3, 1.0])
    omega = np.array([0.3, -1.2, 2.0])
    t = 1.0
    q = _rk4(q0, omega, 1e-3, 1000)
    R_exact = rot.quat_to_matrix(q0) @ scipy.linalg.expm(rot.skew(omega) * t)
    np.testing.assert_allclose(rot.quat_to_matrix(q), R_exact, atol=1e-9)
    n = np.linalg.norm(omega)
    half = 0.5 * n * t
    q_exact = rot.quat_multiply(q0, np.concatenate([[math.cos(half)], math.sin(half) * omega / n]))
    np.testing.assert_allclose(q, q_exact, atol=1e-9)
    np.testing.assert_allclose(rot.quat_multiply(q0, rot.rotation_vector_to_quat(omega * t)),
                               q_exact, atol=1e-15)
    # the exact one-step integrator of the njit layer, 100 steps of 10 ms (1e-14)
    qn = q0.copy()
    for _ in range(100):
        qn = rot.nb_quat_integrate(qn, omega, 0.01)
    np.testing.assert_allclose(qn, q_exact, atol=1e-14)


def test_rotation_vector_small_angle_is_smooth():
    # Series branch below 1e-4 rad agrees with the closed form to 1e-16.
    v = np.array([3e-5, -2e-5, 1e-5])
    a = np.linalg.norm(v)
    exact = np.concatenate([[math.cos(a / 2)], math.sin(a / 2) / a * v])
    np.testing.assert_allclose(rot.rotation_vector_to_quat(v), exact, atol=1e-16)
    np.testing.assert_allclose(rot.rotation_vector_to_quat([0.0, 0.0, 0.0]), [1, 0, 0, 0])


def test_skew_is_cross_product():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(2, 10, 3))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", rot.skew(a), b), np.cross(a, b),
                               atol=1e-15)
    np.testing.assert_array_equal(rot.nb_skew(a[0]), rot.skew(a[0]))


def test_numpy_and_njit_quaternion_kernels_agree():
    rng = np.random.default_rng(6)
    for _ in range(50):
        q = rot.quat_normalize(rng.normal(size=4))
        p = rot.quat_normalize(rng.normal(size=4))
        w = rng.normal(size=3)
        e = rng.uniform(-1.5, 1.5, size=3)
        R = rot.quat_to_matrix(q)
        np.testing.assert_allclose(rot.nb_quat_to_matrix(q), R, atol=1e-15)
        np.testing.assert_allclose(rot.nb_matrix_to_quat(R), rot.matrix_to_quat(R), atol=1e-15)
        np.testing.assert_allclose(rot.nb_quat_multiply(q, p), rot.quat_multiply(q, p),
                                   atol=1e-15)
        np.testing.assert_allclose(rot.nb_quat_conjugate(q), rot.quat_conjugate(q), atol=0)
        np.testing.assert_allclose(rot.nb_quat_normalize(3.0 * q), q, atol=1e-15)
        np.testing.assert_allclose(rot.nb_quat_derivative(q, w), rot.quat_derivative(q, w),
                                   atol=1e-15)
        np.testing.assert_allclose(rot.nb_euler_zxy_to_quat(e[0], e[1], e[2]),
                                   rot.euler_zxy_to_quat(e), atol=1e-15)
        np.testing.assert_allclose(rot.nb_quat_to_euler_zxy(rot.euler_zxy_to_quat(e)), e,
                                   atol=1e-11)


def test_unnormalised_quaternion_still_gives_a_rotation():
    # quat_to_matrix uses 2/‖q‖², so a scaled q gives the same R (1e-15).
    q = rot.euler_zxy_to_quat([0.1, 0.2, 0.3])
    np.testing.assert_allclose(rot.quat_to_matrix(2.5 * q), rot.quat_to_matrix(q), atol=1e-15)


def test_bad_quaternions_are_rejected():
    with pytest.raises(ValueError, match="zero quaternion"):
        rot.quat_normalize([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="zero quaternion"):
        rot.quat_to_matrix(np.zeros((2, 4)))
    with pytest.raises(ValueError, match="last axis of length 4"):
        rot.quat_multiply([1, 0, 0], [1, 0, 0, 0])
    with pytest.raises(ValueError, match="NaN"):
        rot.quat_rotate([1, 0, 0, np.nan], [1, 0, 0])
    np.testing.assert_array_equal(rot.nb_quat_normalize(np.zeros(4)), [1, 0, 0, 0])
