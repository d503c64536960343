"""Attitude maths: ZXY Euler angles, rotation matrices, unit quaternions, body rates.

Conventions (docs/frames.md)
----------------------------
* Earth frame E is inertial and **z-up**; body frame B sits at the centre of mass with b3
  along the thrust.
* ``R_eb`` maps body vectors to Earth: ``v_e = R_eb @ v_b``.
* Euler angles are arrays ``[roll φ, pitch θ, yaw ψ]`` [rad] in the **ZXY** sequence (yaw
  about z, then roll about the new x, then pitch about the new y):
  ``R_eb = Rz(ψ)·Rx(φ)·Ry(θ)`` (thesis eq 2.2; the printed Rz has sin φ where sin ψ belongs).
  Ranges returned: φ ∈ [−π/2, π/2], θ, ψ ∈ (−π, π].
* Quaternions are scalar-first ``[w, x, y, z]``, Hamilton product, unit norm; ``q``
  represents ``R_eb`` (``quat_rotate(q, v_b) = R_eb @ v_b``). Functions that build a
  quaternion from a matrix or from angles return the representative with ``w ≥ 0``.

Two layers, one formula
-----------------------
Each formula is written once, as a private "core" of plain scalar-or-array arithmetic
(``_*_core``). The numpy functions call the cores on whole arrays (broadcasting over the
leading axes ``(..., 3)``, ``(..., 3, 3)``, ``(..., 4)``); the ``nb_*`` kernels are
``numba.njit(cache=True)`` functions that call the njit-compiled cores on one 1-D float64
array and return a new array, for the simulator's own njit loops. Only Shepperd's
matrix-to-quaternion method branches; its numpy wrapper loops over the njit kernel.

The numpy functions raise :class:`EulerSingularityError` at gimbal lock. The ``nb_*``
kernels never raise: ``nb_matrix_to_euler_zxy`` returns the angles with the convention
ψ = 0 at gimbal lock (φ = ±π/2, θ takes the whole remaining rotation, so the angles still
reproduce R) and ``nb_body_rates_to_euler_rates`` divides by cos φ; callers check
:func:`nb_euler_singular` / :func:`nb_roll_singular` first.
"""

import math

import numba
import numpy as np

EULER_SINGULARITY_TOL = 1e-9
"""Gimbal lock is declared when |cos φ| is below this value [-]."""


class EulerSingularityError(ValueError):
    """The ZXY Euler angles (or their rates) are undefined: roll φ = ±π/2 (|cos φ| < 1e-9).

    At φ = ±π/2 the yaw ψ and the pitch θ rotate about the same axis, so only their
    combination is defined (thesis eq 2.4)."""


# --------------------------------------------------------------------------- cores
# Plain arithmetic on scalars or broadcastable arrays: numpy calls them on arrays, numba
# compiles them for scalars. Write each formula here and nowhere else.


def _euler_to_matrix_core(phi, theta, psi):
    """Entries r11..r33 of R_eb = Rz(ψ)·Rx(φ)·Ry(θ), eq 2.2 (corrected)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    r11 = cp * ct - sp * sf * st
    r12 = -sp * cf
    r13 = cp * st + sp * sf * ct
    r21 = sp * ct + cp * sf * st
    r22 = cp * cf
    r23 = sp * st - cp * sf * ct
    r31 = -cf * st
    r32 = sf
    r33 = cf * ct
    return r11, r12, r13, r21, r22, r23, r31, r32, r33


def _matrix_to_euler_core(r12, r22, r31, r32, r33):
    """Angles (φ, θ, ψ) and |cos φ| from the five entries they depend on, eq 2.4 (corrected).

    φ = asin(r32) is evaluated as atan2(r32, √(r31² + r33²)) (= asin(r32) for a rotation
    matrix, but accurate near ±π/2 and never NaN when rounding puts |r32| above 1).
    """
    cos_phi = np.sqrt(r31 * r31 + r33 * r33)
    phi = np.arctan2(r32, cos_phi)
    theta = np.arctan2(-r31, r33)
    psi = np.arctan2(-r12, r22)
    return phi, theta, psi, cos_phi


def _euler_rates_to_body_core(phi, theta, dphi, dtheta, dpsi):
    """Body rates (p, q, r) from ZXY Euler rates (spec, from ω_b^ = R_ebᵀ·Ṙ_eb)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    p = ct * dphi - cf * st * dpsi
    q = dtheta + sf * dpsi
    r = st * dphi + cf * ct * dpsi
    return p, q, r


def _body_to_euler_rates_core(phi, theta, p, q, r):
    """ZXY Euler rates (φ̇, θ̇, ψ̇) from body rates; the inverse of the map above.

    φ̇ = cθ·p + sθ·r, ψ̇ = (−sθ·p + cθ·r)/cφ, θ̇ = q − sφ·ψ̇ (singular at cφ = 0).
    """
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    dphi = ct * p + st * r
    dpsi = (-st * p + ct * r) / cf
    dtheta = q - sf * dpsi
    return dphi, dtheta, dpsi


def _quat_to_matrix_core(w, x, y, z):
    """Entries of R_eb for q = [w, x, y, z]; the 2/‖q‖² factor makes it exact for any q ≠ 0."""
    s = 2.0 / (w * w + x * x + y * y + z * z)
    r11 = 1.0 - s * (y * y + z * z)
    r12 = s * (x * y - w * z)
    r13 = s * (x * z + w * y)
    r21 = s * (x * y + w * z)
    r22 = 1.0 - s * (x * x + z * z)
    r23 = s * (y * z - w * x)
    r31 = s * (x * z - w * y)
    r32 = s * (y * z + w * x)
    r33 = 1.0 - s * (x * x + y * y)
    return r11, r12, r13, r21, r22, r23, r31, r32, r33


def _quat_multiply_core(aw, ax, ay, az, bw, bx, by, bz):
    """Hamilton product a ⊗ b."""
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    return w, x, y, z


def _euler_to_quat_core(phi, theta, psi):
    """q = qz(ψ) ⊗ qx(φ) ⊗ qy(θ) expanded (may have w < 0; callers canonicalise)."""
    cz, sz = np.cos(0.5 * psi), np.sin(0.5 * psi)
    cx, sx = np.cos(0.5 * phi), np.sin(0.5 * phi)
    cy, sy = np.cos(0.5 * theta), np.sin(0.5 * theta)
    w = cz * cx * cy - sz * sx * sy
    x = cz * sx * cy - sz * cx * sy
    y = cz * cx * sy + sz * sx * cy
    z = sz * cx * cy + cz * sx * sy
    return w, x, y, z


def _quat_rotate_core(w, x, y, z, vx, vy, vz):
    """v_e = q ⊗ [0, v_b] ⊗ q* for unit q, as v + w·t + u × t with t = 2·u × v."""
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    ex = vx + w * tx + (y * tz - z * ty)
    ey = vy + w * ty + (z * tx - x * tz)
    ez = vz + w * tz + (x * ty - y * tx)
    return ex, ey, ez


def _rotvec_to_quat_core(vx, vy, vz):
    """exp of a rotation vector θ·n [rad]: [cos(θ/2), sin(θ/2)·n]; sin(θ/2)/θ by a series
    below θ = 1e-4 so the map is smooth through 0."""
    angle = np.sqrt(vx * vx + vy * vy + vz * vz)
    half = 0.5 * angle
    small = angle < 1e-4
    safe = np.where(small, 1.0, angle)
    k = np.where(small, 0.5 - angle * angle / 48.0, np.sin(half) / safe)
    return np.cos(half), k * vx, k * vy, k * vz


_nb = numba.njit(cache=True)
_euler_to_matrix_nb = _nb(_euler_to_matrix_core)
_matrix_to_euler_nb = _nb(_matrix_to_euler_core)
_euler_rates_to_body_nb = _nb(_euler_rates_to_body_core)
_body_to_euler_rates_nb = _nb(_body_to_euler_rates_core)
_quat_to_matrix_nb = _nb(_quat_to_matrix_core)
_quat_multiply_nb = _nb(_quat_multiply_core)
_euler_to_quat_nb = _nb(_euler_to_quat_core)
_quat_rotate_nb = _nb(_quat_rotate_core)

# Public names of the scalar njit cores, for other packages' njit kernels. They take and
# return plain scalars (the matrices as a 9-tuple, row-major) and allocate nothing; the
# ``nb_*`` kernels below wrap them into new arrays instead.
nb_euler_to_matrix_tuple = _euler_to_matrix_nb
"""(φ, θ, ψ) [rad] → R_eb as a row-major 9-tuple (no allocation)."""
nb_matrix_to_euler_tuple = _matrix_to_euler_nb
"""(R12, R22, R31, R32, R33) of R_eb → (φ, θ, ψ, cos φ) tuple (no allocation; ψ = 0 at
gimbal lock)."""
nb_euler_rates_to_body_tuple = _euler_rates_to_body_nb
"""(φ, θ, φ̇, θ̇, ψ̇) → body rates (p, q, r) [rad/s] tuple (no allocation)."""
nb_body_to_euler_rates_tuple = _body_to_euler_rates_nb
"""(φ, θ, p, q, r) → Euler rates (φ̇, θ̇, ψ̇) [rad/s] tuple (no allocation; divides by cos φ)."""
nb_quat_to_matrix_tuple = _quat_to_matrix_nb
"""(w, x, y, z) → R_eb as a row-major 9-tuple (no allocation)."""


# --------------------------------------------------------------------------- njit kernels


@numba.njit(cache=True)
def nb_euler_zxy_to_matrix(phi, theta, psi):
    """R_eb = Rz(ψ)·Rx(φ)·Ry(θ) for scalar angles [rad] → new (3, 3) float64 array."""
    r = _euler_to_matrix_nb(phi, theta, psi)
    out = np.empty((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = r[0], r[1], r[2]
    out[1, 0], out[1, 1], out[1, 2] = r[3], r[4], r[5]
    out[2, 0], out[2, 1], out[2, 2] = r[6], r[7], r[8]
    return out


@numba.njit(cache=True)
def nb_euler_singular(R):
    """True when the ZXY angles of the (3, 3) matrix R_eb are undefined (|cos φ| < 1e-9)."""
    return math.sqrt(R[2, 0] * R[2, 0] + R[2, 2] * R[2, 2]) < EULER_SINGULARITY_TOL


@numba.njit(cache=True)
def nb_roll_singular(phi):
    """True when the Euler-rate map is singular at roll φ [rad] (|cos φ| < 1e-9)."""
    return abs(math.cos(phi)) < EULER_SINGULARITY_TOL


@numba.njit(cache=True)
def nb_matrix_to_euler_zxy(R):
    """ZXY angles [φ, θ, ψ] [rad] of a (3, 3) R_eb → new (3,) array. Never raises.

    At gimbal lock (|cos φ| < 1e-9, :func:`nb_euler_singular`) only θ ± ψ is defined; the
    kernel then returns φ = ±π/2, ψ = 0 and θ = atan2(r13, r11), which reproduces R.
    """
    phi, theta, psi, cos_phi = _matrix_to_euler_nb(R[0, 1], R[1, 1], R[2, 0], R[2, 1],
                                                   R[2, 2])
    if cos_phi < EULER_SINGULARITY_TOL:
        # gimbal lock: R = [[c, 0, s], [s·sφ, 0, −c·sφ], [0, sφ, 0]] with c, s of θ ± ψ
        theta = math.atan2(R[0, 2], R[0, 0])
        psi = 0.0
    out = np.empty(3)
    out[0], out[1], out[2] = phi, theta, psi
    return out


@numba.njit(cache=True)
def nb_euler_rates_to_body_rates(euler, euler_rates):
    """Body rates ω_b = [p, q, r] [rad/s] from (3,) angles [rad] and (3,) Euler rates [rad/s]."""
    p, q, r = _euler_rates_to_body_nb(euler[0], euler[1], euler_rates[0], euler_rates[1],
                                      euler_rates[2])
    out = np.empty(3)
    out[0], out[1], out[2] = p, q, r
    return out


@numba.njit(cache=True)
def nb_body_rates_to_euler_rates(euler, omega_b):
    """Euler rates [φ̇, θ̇, ψ̇] [rad/s] from (3,) angles and (3,) ω_b. Divides by cos φ:
    check :func:`nb_roll_singular` first."""
    a, b, c = _body_to_euler_rates_nb(euler[0], euler[1], omega_b[0], omega_b[1], omega_b[2])
    out = np.empty(3)
    out[0], out[1], out[2] = a, b, c
    return out


@numba.njit(cache=True)
def nb_quat_to_matrix(q):
    """R_eb (3, 3) of a (4,) quaternion [w, x, y, z] (any non-zero norm)."""
    r = _quat_to_matrix_nb(q[0], q[1], q[2], q[3])
    out = np.empty((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = r[0], r[1], r[2]
    out[1, 0], out[1, 1], out[1, 2] = r[3], r[4], r[5]
    out[2, 0], out[2, 1], out[2, 2] = r[6], r[7], r[8]
    return out


@numba.njit(cache=True)
def nb_matrix_to_quat(R):
    """Unit quaternion [w, x, y, z] with w ≥ 0 of a (3, 3) rotation matrix, Shepperd's method.

    The largest of (trace, r11, r22, r33) picks the component computed by a square root,
    so the division is always by a number ≥ ½ and the result is accurate everywhere.
    """
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    out = np.empty(4)
    if tr >= R[0, 0] and tr >= R[1, 1] and tr >= R[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + tr, 0.0))
        out[0] = 0.25 * s
        out[1] = (R[2, 1] - R[1, 2]) / s
        out[2] = (R[0, 2] - R[2, 0]) / s
        out[3] = (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + R[0, 0] - R[1, 1] - R[2, 2], 0.0))
        out[0] = (R[2, 1] - R[1, 2]) / s
        out[1] = 0.25 * s
        out[2] = (R[0, 1] + R[1, 0]) / s
        out[3] = (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] >= R[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 - R[0, 0] + R[1, 1] - R[2, 2], 0.0))
        out[0] = (R[0, 2] - R[2, 0]) / s
        out[1] = (R[0, 1] + R[1, 0]) / s
        out[2] = 0.25 * s
        out[3] = (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(max(1.0 - R[0, 0] - R[1, 1] + R[2, 2], 0.0))
        out[0] = (R[1, 0] - R[0, 1]) / s
        out[1] = (R[0, 2] + R[2, 0]) / s
        out[2] = (R[1, 2] + R[2, 1]) / s
        out[3] = 0.25 * s
    n = math.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2 + out[3] ** 2)
    if out[0] < 0.0:
        n = -n
    for i in range(4):
        out[i] /= n
    return out


@numba.njit(cache=True)
def nb_quat_multiply(a, b):
    """Hamilton product a ⊗ b of two (4,) quaternions → new (4,) array."""
    w, x, y, z = _quat_multiply_nb(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3])
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = w, x, y, z
    return out


@numba.njit(cache=True)
def nb_quat_conjugate(q):
    """Conjugate [w, −x, −y, −z] (the inverse of a unit quaternion) → new (4,) array."""
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = q[0], -q[1], -q[2], -q[3]
    return out


@numba.njit(cache=True)
def nb_quat_normalize(q):
    """q/‖q‖ → new (4,) array (sign kept). A zero quaternion gives [1, 0, 0, 0]."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    out = np.empty(4)
    if n == 0.0:
        out[0], out[1], out[2], out[3] = 1.0, 0.0, 0.0, 0.0
        return out
    for i in range(4):
        out[i] = q[i] / n
    return out


@numba.njit(cache=True)
def nb_euler_zxy_to_quat(phi, theta, psi):
    """Unit quaternion (w ≥ 0) of R_eb = Rz(ψ)·Rx(φ)·Ry(θ), scalar angles [rad] → (4,)."""
    w, x, y, z = _euler_to_quat_nb(phi, theta, psi)
    sign = -1.0 if w < 0.0 else 1.0
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = sign * w, sign * x, sign * y, sign * z
    return out


@numba.njit(cache=True)
def nb_quat_to_euler_zxy(q):
    """ZXY angles [φ, θ, ψ] [rad] of a (4,) quaternion → (3,). Never raises; same gimbal-lock
    convention as :func:`nb_matrix_to_euler_zxy`."""
    return nb_matrix_to_euler_zxy(nb_quat_to_matrix(q))


@numba.njit(cache=True)
def nb_quat_derivative(q, omega_b):
    """q̇ = ½·q ⊗ [0, ω_b] [1/s] of a (4,) q and (3,) body rates [rad/s] → new (4,) array."""
    # q̇ = ½·q ⊗ [0, ω_b]: the Hamilton-product core with a pure quaternion.
    w, x, y, z = _quat_multiply_nb(q[0], q[1], q[2], q[3], 0.0, omega_b[0], omega_b[1],
                                   omega_b[2])
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = 0.5 * w, 0.5 * x, 0.5 * y, 0.5 * z
    return out


@numba.njit(cache=True)
def nb_quat_rotate(q, v_b):
    """v_e = R_eb(q)·v_b for a unit (4,) q and a (3,) body vector → new (3,) array."""
    x, y, z = _quat_rotate_nb(q[0], q[1], q[2], q[3], v_b[0], v_b[1], v_b[2])
    out = np.empty(3)
    out[0], out[1], out[2] = x, y, z
    return out


@numba.njit(cache=True)
def nb_quat_integrate(q, omega_b, dt_s):
    """Exact attitude step for a body rate held constant over dt [s]:
    q(t + dt) = q ⊗ exp(½·ω_b·dt), renormalised → new (4,) array."""
    vx, vy, vz = omega_b[0] * dt_s, omega_b[1] * dt_s, omega_b[2] * dt_s
    angle = math.sqrt(vx * vx + vy * vy + vz * vz)
    half = 0.5 * angle
    k = 0.5 - angle * angle / 48.0 if angle < 1e-4 else math.sin(half) / angle
    w, x, y, z = _quat_multiply_nb(q[0], q[1], q[2], q[3], math.cos(half), k * vx, k * vy, k * vz)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = w / n, x / n, y / n, z / n
    return out


@numba.njit(cache=True)
def nb_skew(v):
    """Cross-product matrix [v]× (3, 3) of a (3,) vector: skew(a) @ b = a × b."""
    out = np.zeros((3, 3))
    out[0, 1], out[0, 2] = -v[2], v[1]
    out[1, 0], out[1, 2] = v[2], -v[0]
    out[2, 0], out[2, 1] = -v[1], v[0]
    return out


@numba.njit(cache=True)
def _nb_matrix_to_quat_many(R):
    n = R.shape[0]
    out = np.empty((n, 4))
    for i in range(n):
        out[i] = nb_matrix_to_quat(R[i])
    return out


# --------------------------------------------------------------------------- numpy API


def _vectors(x, n, name):
    """float64 array with last axis of length n and only finite entries, else ValueError."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != n:
        raise ValueError(f"{name} must have a last axis of length {n}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or inf")
    return a


def _matrices(x, name):
    a = np.asarray(x, dtype=np.float64)
    if a.ndim < 2 or a.shape[-2:] != (3, 3):
        raise ValueError(f"{name} must have shape (..., 3, 3), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or inf")
    return a


def _stack_matrix(r):
    r = np.broadcast_arrays(*r)
    return np.stack(r, axis=-1).reshape(r[0].shape + (3, 3))


def _stack(parts):
    return np.stack(np.broadcast_arrays(*parts), axis=-1)


def _check_roll(cos_phi, what):
    bad = np.abs(cos_phi) < EULER_SINGULARITY_TOL
    if np.any(bad):
        idx = np.argwhere(np.atleast_1d(bad))[0]
        where = "" if np.ndim(bad) == 0 else f" at index {tuple(int(i) for i in idx)}"
        raise EulerSingularityError(
            f"{what} undefined{where}: roll φ = ±π/2 (|cos φ| < {EULER_SINGULARITY_TOL:g}), "
            "where yaw ψ and pitch θ rotate about the same axis (ZXY gimbal lock)"
        )


def euler_zxy_to_matrix(euler):
    """Rotation matrix R_eb = Rz(ψ)·Rx(φ)·Ry(θ) from ZXY Euler angles, eq 2.2 (corrected).

    Parameters
    ----------
    euler : array_like, shape (..., 3)
        [roll φ, pitch θ, yaw ψ] [rad].

    Returns
    -------
    R_eb : ndarray, shape (..., 3, 3)
        Maps body vectors to Earth (z-up): v_e = R_eb @ v_b.
    """
    e = _vectors(euler, 3, "euler")
    return _stack_matrix(_euler_to_matrix_core(e[..., 0], e[..., 1], e[..., 2]))


def matrix_to_euler_zxy(R_eb):
    """ZXY Euler angles of a rotation matrix, eq 2.4 (corrected).

    φ = asin(r32), θ = atan2(−r31, r33), ψ = atan2(−r12, r22); φ is evaluated as
    atan2(r32, √(r31² + r33²)), equal for a rotation matrix and accurate near ±π/2.

    Parameters
    ----------
    R_eb : array_like, shape (..., 3, 3)
        Body → Earth rotation matrix.

    Returns
    -------
    euler : ndarray, shape (..., 3)
        [φ, θ, ψ] [rad], φ ∈ [−π/2, π/2], θ, ψ ∈ (−π, π].

    Raises
    ------
    EulerSingularityError
        If any matrix has |cos φ| < 1e-9 (φ = ±π/2).
    """
    R = _matrices(R_eb, "R_eb")
    phi, theta, psi, cos_phi = _matrix_to_euler_core(
        R[..., 0, 1], R[..., 1, 1], R[..., 2, 0], R[..., 2, 1], R[..., 2, 2])
    _check_roll(cos_phi, "ZXY Euler angles (pitch θ and yaw ψ)")
    return _stack((phi, theta, psi))


def euler_rates_to_body_rates(euler, euler_rates):
    """Body angular velocity from ZXY Euler rates.

    p = cθ·φ̇ − cφ·sθ·ψ̇, q = θ̇ + sφ·ψ̇, r = sθ·φ̇ + cφ·cθ·ψ̇ (from ω_b^ = R_ebᵀ·Ṙ_eb).

    Parameters
    ----------
    euler : array_like, shape (..., 3)
        [φ, θ, ψ] [rad].
    euler_rates : array_like, shape (..., 3)
        [φ̇, θ̇, ψ̇] [rad/s].

    Returns
    -------
    omega_b : ndarray, shape (..., 3)
        [p, q, r] [rad/s] in the body frame.
    """
    e = _vectors(euler, 3, "euler")
    d = _vectors(euler_rates, 3, "euler_rates")
    return _stack(_euler_rates_to_body_core(e[..., 0], e[..., 1], d[..., 0], d[..., 1],
                                            d[..., 2]))


def body_rates_to_euler_rates(euler, omega_b):
    """ZXY Euler rates from the body angular velocity (inverse of
    :func:`euler_rates_to_body_rates`).

    φ̇ = cθ·p + sθ·r, ψ̇ = (−sθ·p + cθ·r)/cφ, θ̇ = q − sφ·ψ̇.

    Parameters
    ----------
    euler : array_like, shape (..., 3)
        [φ, θ, ψ] [rad].
    omega_b : array_like, shape (..., 3)
        [p, q, r] [rad/s], body frame.

    Returns
    -------
    euler_rates : ndarray, shape (..., 3)
        [φ̇, θ̇, ψ̇] [rad/s].

    Raises
    ------
    EulerSingularityError
        If |cos φ| < 1e-9.
    """
    e = _vectors(euler, 3, "euler")
    w = _vectors(omega_b, 3, "omega_b")
    _check_roll(np.cos(e[..., 0]), "Euler rates (θ̇ and ψ̇)")
    return _stack(_body_to_euler_rates_core(e[..., 0], e[..., 1], w[..., 0], w[..., 1],
                                            w[..., 2]))


def _quats(q, name="q"):
    a = _vectors(q, 4, name)
    if np.any(np.sum(a * a, axis=-1) == 0.0):
        raise ValueError(f"{name} contains a zero quaternion, which represents no rotation")
    return a


def quat_to_matrix(q):
    """Rotation matrix R_eb of quaternions q = [w, x, y, z].

    Uses the 2/‖q‖² form, so q need not be exactly unit.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Scalar-first quaternion representing R_eb (non-zero).

    Returns
    -------
    R_eb : ndarray, shape (..., 3, 3)
    """
    a = _quats(q)
    return _stack_matrix(_quat_to_matrix_core(a[..., 0], a[..., 1], a[..., 2], a[..., 3]))


def matrix_to_quat(R_eb):
    """Unit quaternion [w, x, y, z] with w ≥ 0 of rotation matrices (Shepperd's method).

    Parameters
    ----------
    R_eb : array_like, shape (..., 3, 3)

    Returns
    -------
    q : ndarray, shape (..., 4)
    """
    R = _matrices(R_eb, "R_eb")
    flat = np.ascontiguousarray(R.reshape(-1, 3, 3))
    return _nb_matrix_to_quat_many(flat).reshape(R.shape[:-2] + (4,))


def quat_multiply(a, b):
    """Hamilton product a ⊗ b, shapes (..., 4) broadcasting. R(a ⊗ b) = R(a)·R(b)."""
    a = _vectors(a, 4, "a")
    b = _vectors(b, 4, "b")
    return _stack(_quat_multiply_core(a[..., 0], a[..., 1], a[..., 2], a[..., 3],
                                      b[..., 0], b[..., 1], b[..., 2], b[..., 3]))


def quat_conjugate(q):
    """Conjugate [w, −x, −y, −z], shape (..., 4); the inverse rotation for unit q."""
    a = _vectors(q, 4, "q")
    return a * np.array([1.0, -1.0, -1.0, -1.0])


def quat_normalize(q):
    """q/‖q‖, shape (..., 4) (sign kept). Raises ValueError on a zero quaternion."""
    a = _quats(q)
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def _canonical(q):
    return q * np.where(q[..., :1] < 0.0, -1.0, 1.0)


def euler_zxy_to_quat(euler):
    """Unit quaternion (w ≥ 0) of R_eb = Rz(ψ)·Rx(φ)·Ry(θ): q = qz(ψ) ⊗ qx(φ) ⊗ qy(θ).

    Parameters
    ----------
    euler : array_like, shape (..., 3)
        [φ, θ, ψ] [rad].

    Returns
    -------
    q : ndarray, shape (..., 4)
    """
    e = _vectors(euler, 3, "euler")
    return _canonical(_stack(_euler_to_quat_core(e[..., 0], e[..., 1], e[..., 2])))


def quat_to_euler_zxy(q):
    """ZXY Euler angles [φ, θ, ψ] [rad] of quaternions, shape (..., 4) → (..., 3).

    Raises
    ------
    EulerSingularityError
        At φ = ±π/2 (see :func:`matrix_to_euler_zxy`).
    """
    return matrix_to_euler_zxy(quat_to_matrix(q))


def quat_derivative(q, omega_b):
    """Quaternion kinematics q̇ = ½·q ⊗ [0, ω_b] (body rates).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Attitude quaternion (R_eb).
    omega_b : array_like, shape (..., 3)
        Body angular velocity [rad/s].

    Returns
    -------
    q_dot : ndarray, shape (..., 4) [1/s]
    """
    a = _vectors(q, 4, "q")
    w = _vectors(omega_b, 3, "omega_b")
    zero = np.zeros_like(w[..., 0])
    return 0.5 * _stack(_quat_multiply_core(a[..., 0], a[..., 1], a[..., 2], a[..., 3],
                                            zero, w[..., 0], w[..., 1], w[..., 2]))


def quat_rotate(q, v_b):
    """Rotate body vectors to Earth: v_e = R_eb(q)·v_b for unit q.

    Parameters
    ----------
    q : array_like, shape (..., 4)
    v_b : array_like, shape (..., 3)

    Returns
    -------
    v_e : ndarray, shape (..., 3)
    """
    a = _vectors(q, 4, "q")
    v = _vectors(v_b, 3, "v_b")
    return _stack(_quat_rotate_core(a[..., 0], a[..., 1], a[..., 2], a[..., 3],
                                    v[..., 0], v[..., 1], v[..., 2]))


def rotation_vector_to_quat(rotvec):
    """Quaternion exp(½·v) of rotation vectors v = angle·axis [rad], shape (..., 3) → (..., 4).

    A constant body rate ω_b held for t gives q(t) = q(0) ⊗ rotation_vector_to_quat(ω_b·t).
    """
    v = _vectors(rotvec, 3, "rotvec")
    return _stack(_rotvec_to_quat_core(v[..., 0], v[..., 1], v[..., 2]))


def skew(v):
    """Cross-product matrix [v]×, shape (..., 3) → (..., 3, 3): skew(a) @ b = a × b."""
    a = _vectors(v, 3, "v")
    x, y, z = a[..., 0], a[..., 1], a[..., 2]
    zero = np.zeros_like(x)
    return _stack_matrix((zero, -z, y, z, zero, -x, -y, x, zero))
