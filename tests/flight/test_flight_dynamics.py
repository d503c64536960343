"""Equations of motion: equilibrium, free fall, conservation laws, signs, linear model."""

import math

import numpy as np
import pytest

from copterlab.flight.dynamics import (
    LINEAR,
    N_BODY,
    initial_state,
    initial_state_linear,
    integrate_open_loop,
    state_derivative,
)
from copterlab.flight.vehicle import thesis_vehicle
from copterlab.physics.rotation import quat_to_matrix


def _free_vehicle():
    # rotors allowed to stop, so a zero command means no thrust and no torque
    return thesis_vehicle().replace(rotor_speed_min_rad_s=0.0)


def test_hover_equilibrium():
    # Rotors at √(mg/(4 c_T)) carry the weight exactly: the state stays fixed (to 1e-9).
    v = thesis_vehicle()
    wh = v.hover_rotor_speed_rad_s
    s0 = initial_state(4, (1.0, 2.0, -10.0), rotor_speed_rad_s=wh)
    ds = state_derivative(v, s0, np.full(4, wh))
    np.testing.assert_allclose(ds, 0.0, atol=1e-12)
    out = integrate_open_loop(v, s0, np.full(4, wh), 10.0)
    np.testing.assert_allclose(out[-1], s0, atol=1e-9)


def test_free_fall_closed_form():
    # No thrust: z = z0 + v0 t − g t²/2 and x = x0 + vx t (RK4 is exact on quadratics).
    v = _free_vehicle()
    s0 = initial_state(4, (0.0, 0.0, 100.0), velocity_e=(1.5, 0.0, 2.0))
    out = integrate_open_loop(v, s0, np.zeros(4), 2.0)
    t = 2.0
    assert out[-1, 2] == pytest.approx(100.0 + 2.0 * t - 0.5 * 9.81 * t**2, abs=1e-9)
    assert out[-1, 0] == pytest.approx(1.5 * t, abs=1e-12)
    assert out[-1, 5] == pytest.approx(2.0 - 9.81 * t, abs=1e-9)


def test_torque_free_tumbling_conserves_energy_and_angular_momentum():
    # Euler's equations J ω̇ = −ω × Jω with distinct J: |L_e| = |R J ω| and ½ ωᵀJω are
    # invariants. RK4 at 1 kHz over 10 s keeps them to 1e-8 relative (its error is
    # O(h⁴) per unit time; we measured ~1e-11), and the gravity-only translation keeps the
    # mechanical energy ½mv² + mgz to 1e-9 relative.
    v = _free_vehicle()
    w0 = np.array([3.0, -2.0, 5.0])
    s0 = initial_state(4, (0.0, 0.0, 500.0), velocity_e=(2.0, -1.0, 3.0), omega_b=w0)
    out = integrate_open_loop(v, s0, np.zeros(4), 10.0)
    J = np.array(v.inertia_kg_m2)
    R = quat_to_matrix(out[:, 6:10])
    w = out[:, 10:13]
    L_e = np.einsum("tij,tj->ti", R, J * w)
    T = 0.5 * np.sum(J * w * w, axis=1)
    np.testing.assert_allclose(L_e, np.broadcast_to(L_e[0], L_e.shape), rtol=0, atol=1e-8 *
                               np.linalg.norm(L_e[0]))
    np.testing.assert_allclose(T, T[0], rtol=1e-8)
    m, g = v.mass_kg, v.gravity_m_s2
    E = 0.5 * m * np.sum(out[:, 3:6] ** 2, axis=1) + m * g * out[:, 2]
    np.testing.assert_allclose(E, E[0], rtol=1e-9)
    # the body really tumbles (ω changes direction), so the test is not trivial
    assert np.max(np.abs(w - w0)) > 1.0


def _response(v, rotor_delta, duration=0.2):
    wh = v.hover_rotor_speed_rad_s
    s0 = initial_state(4, (0.0, 0.0, 0.0), rotor_speed_rad_s=wh)
    return integrate_open_loop(v, s0, wh * (1.0 + np.asarray(rotor_delta)), duration)[-1]


def test_sign_of_each_axis():
    # Rotor numbering (docs/flight.md): 1 front-left, 2 rear-left, 3 rear-right,
    # 4 front-right; 1 and 3 turn clockwise (reaction torque +z).
    v = thesis_vehicle()
    d = 0.02
    s = _response(v, [d, d, -d, -d])          # left side up: roll torque > 0
    assert s[10] > 0 and s[4] < 0             # p > 0, then drifts to −y (b3 tilts to −y)
    s = _response(v, [d, -d, -d, d])          # front up: pitch torque τy < 0 (nose up)
    assert s[11] < 0 and s[3] < 0             # q < 0, drifts backwards (−x)
    s = _response(v, [d, -d, d, -d])          # clockwise rotors faster: yaw torque > 0
    assert s[12] > 0
    s = _response(v, [d, d, d, d])            # more collective: climbs
    assert s[5] > 0
    wh = v.hover_rotor_speed_rad_s
    ds = state_derivative(v, initial_state(4, rotor_speed_rad_s=wh), np.full(4, 1.1 * wh))
    # rotor lag: dω/dt = (ω_d − ω)/T_m
    np.testing.assert_allclose(ds[N_BODY:], 0.1 * wh / 0.09, rtol=1e-12)


def test_rotor_command_is_clipped_to_limits():
    v = thesis_vehicle()
    ds = state_derivative(v, initial_state(4, rotor_speed_rad_s=0.0), np.full(4, 1e5))
    np.testing.assert_allclose(ds[N_BODY:], v.rotor_speed_max_rad_s / 0.09, rtol=1e-12)


def test_linear_model_equations_4_30_4_31():
    # ẍ = g(φ sψ + θ cψ), ÿ = g(−φ cψ + θ sψ), z̈ = f/m − g, J_zz ψ̈ = τz − φ̇θ̇(J_yy − J_xx)
    v = thesis_vehicle()
    phi, theta, psi = 0.02, -0.03, 0.4
    dphi, dtheta = 0.5, -0.7
    wh = v.hover_rotor_speed_rad_s
    s = initial_state_linear(4, euler=(phi, theta, psi), euler_rates=(dphi, dtheta, 0.0),
                             rotor_speed_rad_s=wh)
    ds = state_derivative(v, s, np.full(4, wh), model=LINEAR)
    g = 9.81
    assert ds[3] == pytest.approx(g * (phi * math.sin(psi) + theta * math.cos(psi)), rel=1e-12)
    assert ds[4] == pytest.approx(g * (-phi * math.cos(psi) + theta * math.sin(psi)), rel=1e-12)
    assert ds[5] == pytest.approx(0.0, abs=1e-12)
    J = v.inertia_kg_m2
    assert ds[11] == pytest.approx(-dphi * dtheta * (J[1] - J[0]) / J[2], rel=1e-12)


def test_linear_and_full_models_agree_for_small_angles():
    # For a small tilt the full model's horizontal acceleration is g·(θ, −φ) as in 4.30.
    from copterlab.physics.rotation import euler_zxy_to_quat

    v = thesis_vehicle()
    wh = v.hover_rotor_speed_rad_s
    e = (1e-4, -2e-4, 0.3)
    sf = initial_state(4, quaternion=euler_zxy_to_quat(np.array(e)), rotor_speed_rad_s=wh)
    sl = initial_state_linear(4, euler=e, rotor_speed_rad_s=wh)
    df = state_derivative(v, sf, np.full(4, wh))
    dl = state_derivative(v, sl, np.full(4, wh), model=LINEAR)
    np.testing.assert_allclose(df[3:5], dl[3:5], rtol=1e-3)  # error O(angle) = 2e-4


def test_thrust_acts_along_b3_of_the_rotation_module():
    # The inline quaternion formulas of the hot loop agree with physics.rotation:
    # r̈ = (f/m)·R_eb[:, 2] − g·e3 for an arbitrary attitude (1e-12).
    from copterlab.physics.rotation import euler_zxy_to_matrix, euler_zxy_to_quat

    v = thesis_vehicle()
    e = np.array([0.3, -0.5, 2.0])
    w = 1.2 * v.hover_rotor_speed_rad_s
    s = initial_state(4, quaternion=euler_zxy_to_quat(e), rotor_speed_rad_s=w)
    ds = state_derivative(v, s, np.full(4, w))
    f = 4 * v.thrust_coefficient_n_s2 * w**2
    expected = f / v.mass_kg * euler_zxy_to_matrix(e)[:, 2] - np.array([0, 0, 9.81])
    np.testing.assert_allclose(ds[3:6], expected, rtol=1e-12, atol=1e-12)


def test_public_derivative_is_the_rk4_body_at_random_states():
    # derivative_full (used by sitl for the accelerometer truth) computes through the same
    # scalar body function as the RK4 step; here it is checked against the equations
    # written out independently with numpy (eq 2.13 with drag, eq 2.17, the lag), at random
    # states and commands: rtol 1e-12 (float64 rounding of a few dozen operations).
    from copterlab.flight.dynamics import derivative_full, derivative_linear, plant_parameters

    v = thesis_vehicle().replace(drag_coefficient_n_s_m=0.3)
    p = plant_parameters(v)
    M = np.ascontiguousarray(v.mixer.matrix)
    J = np.array(v.inertia_kg_m2)
    rng = np.random.default_rng(7)
    for _ in range(20):
        s = np.zeros(N_BODY + 4)
        s[0:6] = rng.normal(size=6)
        q = rng.normal(size=4)
        s[6:10] = q / np.linalg.norm(q)
        s[10:13] = rng.normal(scale=3.0, size=3)
        s[N_BODY:] = rng.uniform(200.0, 1000.0, size=4)
        w_cmd = rng.uniform(200.0, 1000.0, size=4)
        ds = np.empty_like(s)
        derivative_full(s, w_cmd, p, M, 4, ds)
        u = M @ s[N_BODY:] ** 2
        R = quat_to_matrix(s[6:10])
        acc = (u[0] * R[:, 2] - v.drag_coefficient_n_s_m * s[3:6]) / v.mass_kg
        acc[2] -= v.gravity_m_s2
        qw, qx, qy, qz = s[6:10]
        wx, wy, wz = s[10:13]
        dq = 0.5 * np.array([-qx * wx - qy * wy - qz * wz, qw * wx + qy * wz - qz * wy,
                             qw * wy - qx * wz + qz * wx, qw * wz + qx * wy - qy * wx])
        dw = (u[1:] - np.cross(s[10:13], J * s[10:13])) / J
        expected = np.concatenate([s[3:6], acc, dq, dw,
                                   (w_cmd - s[N_BODY:]) / v.motor_time_constant_s])
        np.testing.assert_allclose(ds, expected, rtol=1e-12, atol=1e-12)
        # the linearised model: eqs 4.30-4.31 written out, same states read as Euler
        derivative_linear(s, w_cmd, p, M, 4, ds)
        g = v.gravity_m_s2
        phi, theta, psi = s[6:9]
        lin = np.array([g * (phi * math.sin(psi) + theta * math.cos(psi)),
                        g * (-phi * math.cos(psi) + theta * math.sin(psi)),
                        u[0] / v.mass_kg - g])
        np.testing.assert_allclose(ds[3:6], lin, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ds[6:9], s[9:12], rtol=0, atol=0)
        assert ds[12] == 0.0
