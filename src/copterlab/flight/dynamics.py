"""Equations of motion: the full nonlinear rigid body, the thesis's linearised model, rotors.

Frames: Earth E inertial and z-up, body B at the centre of mass with b3 along the thrust,
R_eb maps body to Earth, quaternions scalar-first ``[w, x, y, z]`` (docs/frames.md).

State vectors (float64, 1-D)
----------------------------
Full model (``FULL``), length 13 + n::

    [0:3]  position_e [m]      [3:6]  velocity_e [m/s]
    [6:10] quaternion q of R_eb [-]   [10:13] omega_b (p, q, r) [rad/s]
    [13:13+n] rotor speeds ω_i [rad/s] (or the mixer's own units, see below)

Linearised model (``LINEAR``, eqs 4.30-4.31), same length so both share the simulator::

    [0:3] position_e, [3:6] velocity_e, [6:9] Euler angles (φ, θ, ψ) ZXY [rad],
    [9:12] Euler rates [rad/s], [12] unused, [13:13+n] rotor speeds

Rotors: f_i = c_T·ω_i², τ_i = s_i·c_M·ω_i², collected by the mixer M (4 × n, eq 2.21):
(f, τx, τy, τz) = M·ω². The rotor speed follows the command with a first-order lag
dω_i/dt = (ω_cmd,i − ω_i)/T_m (the caller clips ω_cmd to the speed limits).

Plant parameter vector ``p`` (see the ``P_*`` indices): mass, J_xx, J_yy, J_zz, T_m,
ω_min, ω_max, linear drag, g, and a flag that freezes the rotor states (the thesis's
start-up ramp sets them directly).

All kernels are ``numba.njit`` and allocation-free: outputs go to arrays the caller owns.
"""

from __future__ import annotations

import math

import numba
import numpy as np

FULL = 0
"""Plant model code: full nonlinear rigid body (eqs 2.13, 2.17 with ω × Jω)."""
LINEAR = 1
"""Plant model code: the thesis's linearised model (eqs 4.30-4.31)."""

N_BODY = 13
"""Number of state entries before the rotor speeds."""

P_MASS, P_JX, P_JY, P_JZ, P_TM, P_WMIN, P_WMAX, P_DRAG, P_G, P_FROZEN_ROTORS = range(10)
N_PLANT_PARAMS = 10


def plant_parameters(vehicle, frozen_rotors: bool = False) -> np.ndarray:
    """Plant parameter vector of a :class:`~copterlab.flight.vehicle.Vehicle`, shape (10,)."""
    p = np.zeros(N_PLANT_PARAMS)
    p[P_MASS] = vehicle.mass_kg
    p[P_JX], p[P_JY], p[P_JZ] = vehicle.inertia_kg_m2
    p[P_TM] = vehicle.motor_time_constant_s
    p[P_WMIN] = vehicle.rotor_speed_min_rad_s
    p[P_WMAX] = vehicle.rotor_speed_max_rad_s
    p[P_DRAG] = vehicle.drag_coefficient_n_s_m
    p[P_G] = vehicle.gravity_m_s2
    p[P_FROZEN_ROTORS] = 1.0 if frozen_rotors else 0.0
    return p


@numba.njit(cache=True)
def _wrench(s, M, n):
    """(f, τx, τy, τz) = M·ω² from the rotor states."""
    f = 0.0
    tx = 0.0
    ty = 0.0
    tz = 0.0
    for i in range(n):
        w = s[N_BODY + i]
        u = w * abs(w)
        f += M[0, i] * u
        tx += M[1, i] * u
        ty += M[2, i] * u
        tz += M[3, i] * u
    return f, tx, ty, tz


@numba.njit(cache=True)
def _rotor_derivative(s, w_cmd, p, n, ds):
    if p[P_FROZEN_ROTORS] != 0.0:
        for i in range(n):
            ds[N_BODY + i] = 0.0
    else:
        inv_tm = 1.0 / p[P_TM]
        for i in range(n):
            ds[N_BODY + i] = (w_cmd[i] - s[N_BODY + i]) * inv_tm


@numba.njit(cache=True)
def derivative_full(s, w_cmd, p, M, n, ds):
    """State derivative of the full nonlinear model into ``ds``.

    m·r̈ = −m·g·e3 + R_eb·(f·b3) − c_drag·ṙ;  q̇ = ½·q ⊗ [0, ω_b];
    J·ω̇ = τ − ω × (J·ω) (eq 2.13, J diagonal);  ω̇_i = (ω_cmd,i − ω_i)/T_m.

    Parameters
    ----------
    s : ndarray (13 + n,)
        State (module docstring).
    w_cmd : ndarray (n,)
        Rotor speed commands [rad/s], already inside the limits.
    p : ndarray (10,)
        Plant parameters.
    M : ndarray (4, n)
        Mixer of the plant.
    n : int
        Number of rotors.
    ds : ndarray (13 + n,)
        Output.
    """
    f, tx, ty, tz = _wrench(s, M, n)
    m = p[P_MASS]
    qw, qx, qy, qz = s[6], s[7], s[8], s[9]
    k = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    b3x = k * (qx * qz + qw * qy)
    b3y = k * (qy * qz - qw * qx)
    b3z = 1.0 - k * (qx * qx + qy * qy)
    c = p[P_DRAG]
    vx, vy, vz = s[3], s[4], s[5]
    ds[0] = vx
    ds[1] = vy
    ds[2] = vz
    ds[3] = (f * b3x - c * vx) / m
    ds[4] = (f * b3y - c * vy) / m
    ds[5] = (f * b3z - c * vz) / m - p[P_G]
    wx, wy, wz = s[10], s[11], s[12]
    ds[6] = 0.5 * (-qx * wx - qy * wy - qz * wz)
    ds[7] = 0.5 * (qw * wx + qy * wz - qz * wy)
    ds[8] = 0.5 * (qw * wy - qx * wz + qz * wx)
    ds[9] = 0.5 * (qw * wz + qx * wy - qy * wx)
    jx, jy, jz = p[P_JX], p[P_JY], p[P_JZ]
    ds[10] = (tx - (jz - jy) * wy * wz) / jx
    ds[11] = (ty - (jx - jz) * wz * wx) / jy
    ds[12] = (tz - (jy - jx) * wx * wy) / jz
    _rotor_derivative(s, w_cmd, p, n, ds)


@numba.njit(cache=True)
def derivative_linear(s, w_cmd, p, M, n, ds):
    """State derivative of the linearised model of eqs 4.30-4.31 into ``ds``.

    ẍ = g(φ·sψ + θ·cψ), ÿ = g(−φ·cψ + θ·sψ), z̈ = f/m − g,
    J_xx·φ̈ = τx, J_yy·θ̈ = τy, J_zz·ψ̈ = τz − φ̇·θ̇·(J_yy − J_xx); rotors as in the full model.
    Same arguments as :func:`derivative_full`.
    """
    f, tx, ty, tz = _wrench(s, M, n)
    g = p[P_G]
    phi, theta, psi = s[6], s[7], s[8]
    sp = math.sin(psi)
    cp = math.cos(psi)
    ds[0] = s[3]
    ds[1] = s[4]
    ds[2] = s[5]
    ds[3] = g * (phi * sp + theta * cp)
    ds[4] = g * (-phi * cp + theta * sp)
    ds[5] = f / p[P_MASS] - g
    ds[6] = s[9]
    ds[7] = s[10]
    ds[8] = s[11]
    ds[9] = tx / p[P_JX]
    ds[10] = ty / p[P_JY]
    ds[11] = (tz - s[9] * s[10] * (p[P_JY] - p[P_JX])) / p[P_JZ]
    ds[12] = 0.0
    _rotor_derivative(s, w_cmd, p, n, ds)


@numba.njit(cache=True)
def _derivative(model, s, w_cmd, p, M, n, ds):
    if model == FULL:
        derivative_full(s, w_cmd, p, M, n, ds)
    else:
        derivative_linear(s, w_cmd, p, M, n, ds)


@numba.njit(cache=True)
def rk4_step(model, s, w_cmd, p, M, n, dt, work):
    """One classical Runge-Kutta step of length ``dt`` [s] in place, inputs held.

    ``work`` is a (5, len(s)) scratch array. The quaternion (full model) is renormalised
    after the step.
    """
    m = s.shape[0]
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    tmp = work[4]
    _derivative(model, s, w_cmd, p, M, n, k1)
    h = 0.5 * dt
    for i in range(m):
        tmp[i] = s[i] + h * k1[i]
    _derivative(model, tmp, w_cmd, p, M, n, k2)
    for i in range(m):
        tmp[i] = s[i] + h * k2[i]
    _derivative(model, tmp, w_cmd, p, M, n, k3)
    for i in range(m):
        tmp[i] = s[i] + dt * k3[i]
    _derivative(model, tmp, w_cmd, p, M, n, k4)
    d6 = dt / 6.0
    for i in range(m):
        s[i] += d6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    if model == FULL:
        qn = math.sqrt(s[6] * s[6] + s[7] * s[7] + s[8] * s[8] + s[9] * s[9])
        for i in range(6, 10):
            s[i] /= qn


# ---------------------------------------------------------------------------- numpy API


def initial_state(n_rotors: int, position_e=(0.0, 0.0, 0.0), velocity_e=(0.0, 0.0, 0.0),
                  quaternion=(1.0, 0.0, 0.0, 0.0), omega_b=(0.0, 0.0, 0.0),
                  rotor_speed_rad_s=0.0) -> np.ndarray:
    """A state vector of the full model (module docstring), shape (13 + n,); the quaternion
    is normalised."""
    s = np.zeros(N_BODY + n_rotors)
    s[0:3] = position_e
    s[3:6] = velocity_e
    q = np.asarray(quaternion, dtype=np.float64)
    s[6:10] = q / np.linalg.norm(q)
    s[10:13] = omega_b
    s[N_BODY:] = rotor_speed_rad_s
    return s


def initial_state_linear(n_rotors: int, position_e=(0.0, 0.0, 0.0), velocity_e=(0.0, 0.0, 0.0),
                         euler=(0.0, 0.0, 0.0), euler_rates=(0.0, 0.0, 0.0),
                         rotor_speed_rad_s=0.0) -> np.ndarray:
    """A state vector of the linearised model, shape (13 + n,)."""
    s = np.zeros(N_BODY + n_rotors)
    s[0:3] = position_e
    s[3:6] = velocity_e
    s[6:9] = euler
    s[9:12] = euler_rates
    s[N_BODY:] = rotor_speed_rad_s
    return s


def state_derivative(vehicle, state, rotor_command_rad_s, model: int = FULL) -> np.ndarray:
    """ṡ of the plant for one state and held rotor commands (numpy front end, for tests).

    Parameters
    ----------
    vehicle : Vehicle
    state : array_like (13 + n,)
    rotor_command_rad_s : array_like (n,)
        Clipped to the vehicle's speed limits.
    model : int
        :data:`FULL` or :data:`LINEAR`.
    """
    n = vehicle.n_rotors
    s = np.ascontiguousarray(state, dtype=np.float64)
    w = np.clip(np.asarray(rotor_command_rad_s, dtype=np.float64),
                vehicle.rotor_speed_min_rad_s, vehicle.rotor_speed_max_rad_s)
    ds = np.empty_like(s)
    _derivative(model, s, np.ascontiguousarray(w), plant_parameters(vehicle),
                np.ascontiguousarray(vehicle.mixer.matrix), n, ds)
    return ds


@numba.njit(cache=True)
def _integrate(model, s, w_cmd, p, M, n, dt, steps, out):
    work = np.empty((5, s.shape[0]))
    out[0] = s
    for k in range(steps):
        rk4_step(model, s, w_cmd, p, M, n, dt, work)
        out[k + 1] = s


def integrate_open_loop(vehicle, state, rotor_command_rad_s, duration_s: float,
                        dt_s: float = 1e-3, model: int = FULL) -> np.ndarray:
    """Integrate the plant with fixed rotor commands by RK4; returns states (steps + 1, 13 + n)."""
    n = vehicle.n_rotors
    s = np.array(state, dtype=np.float64)
    w = np.clip(np.asarray(rotor_command_rad_s, dtype=np.float64),
                vehicle.rotor_speed_min_rad_s, vehicle.rotor_speed_max_rad_s)
    steps = int(round(duration_s / dt_s))
    out = np.empty((steps + 1, s.shape[0]))
    _integrate(model, s, np.ascontiguousarray(w), plant_parameters(vehicle),
               np.ascontiguousarray(vehicle.mixer.matrix), n, dt_s, steps, out)
    return out
