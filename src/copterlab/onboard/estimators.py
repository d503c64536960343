"""Attitude estimation from the gyroscope and the accelerometer.

Two estimators with the same interface, ``update(sample, dt_s) -> AttitudeEstimate``:

* :class:`ComplementaryFilter` - the explicit complementary filter on SO(3) (Mahony,
  Hamel & Pflimlin, IEEE TAC 53(5), 2008): integrate the bias-corrected gyro; add a
  correction rate k_P·(â × v̂) that turns the predicted up direction v̂ = R̂ᵀ·e3 towards
  the measured one â = f/|f|, and integrate k_I·(â × v̂) into a gyro-bias estimate.
  For small errors the tilt error decays with the time constant τ = 1/k_P.
* :class:`AttitudeEKF` - a multiplicative (error-state) extended Kalman filter: nominal
  quaternion and gyro bias, a 6-state error (body-frame attitude error δθ, bias error
  δb) with covariance P; the accelerometer (low-passed) is a measurement of g·R̂ᵀ·e3
  whose noise variance is inflated when |f| differs from g (the vehicle accelerates, so
  f is not only gravity). Without a heading aid its gain is restricted to the tilt (no
  heading correction, no z-bias learning) and its bias learning pauses in manoeuvres.

Frames and conventions are those of :mod:`copterlab.physics.rotation`: the quaternion
[w, x, y, z] represents R_eb (body → z-up Earth), Euler angles are ZXY [roll, pitch,
yaw]. The estimators use its njit kernels (``nb_quat_integrate``, ``nb_quat_to_matrix``,
``nb_quat_to_euler_zxy``, ``nb_euler_zxy_to_quat``), so that one update costs a few
microseconds (the onboard loop runs at 250-500 Hz and SITL must run much faster than real
time). Yaw is not observable from gravity: it is the integrated gyro and drifts, and
neither estimator lets the accelerometer change it.

A caution about multirotors: in flight without rotor drag the accelerometer measures
only thrust, f_b ≈ (0, 0, T/m), whatever the tilt. Any accelerometer-aided tilt
estimate is then pulled towards "level" while the vehicle accelerates; the long default
time constants (τ = 10 s for both by default) keep this error near 1° RMS for manoeuvres
of a few seconds at 20° of tilt (docs/onboard-sensors.md gives the figures).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.onboard.calibration import tilt_from_up
from copterlab.onboard.hal import ImuSample
from copterlab.physics.constants import GRAVITY
from copterlab.physics.rotation import (
    nb_euler_zxy_to_quat,
    nb_quat_integrate,
    nb_quat_to_euler_zxy,
    nb_quat_to_matrix,
)
from copterlab.units import DEG


class EstimatorError(CopterlabError):
    """An estimator was given an impossible input (negative or non-finite time step)."""


@dataclass(slots=True)
class AttitudeEstimate:
    """Output of one estimator update.

    Attributes
    ----------
    time_s : float
        Time of the sample [s].
    roll_rad, pitch_rad, yaw_rad : float
        ZXY Euler angles φ, θ, ψ of R_eb [rad] (yaw is integrated gyro only).
    quaternion : 4 floats
        [w, x, y, z] of R_eb (unit norm).
    omega_b : 3 floats
        Body rate, gyro minus estimated bias [rad/s] (for the rate/derivative terms of
        the attitude controller).
    gyro_bias_rad_s : 3 floats
        Estimated gyro bias [rad/s].
    accel_trust : float
        Weight given to the accelerometer in this update, 0-1 [-] (complementary filter:
        the gain factor; EKF: σ_nominal² / σ_used²).
    tilt_std_rad : float
        EKF: 1-σ of the tilt error, the attitude error about the two axes normal to the
        estimated up direction v̂, √(½·(tr P_θθ − v̂ᵀ·P_θθ·v̂)) [rad] (level: √((P_xx +
        P_yy)/2); the heading uncertainty, which grows without a heading aid, is left
        out); complementary filter: 0.0 (it carries no covariance).
    bias_learning : bool
        Whether this update corrected the gyro-bias estimate (EKF: accelerometer used
        and no manoeuvre inhibit; complementary filter: bias integral on and trust > 0).
    """

    time_s: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    quaternion: tuple[float, float, float, float]
    omega_b: tuple[float, float, float]
    gyro_bias_rad_s: tuple[float, float, float]
    accel_trust: float
    tilt_std_rad: float = 0.0
    bias_learning: bool = False


# ----------------------------------------------------------------------------- kernels


@numba.njit(cache=True)
def _accel_trust(ax, ay, az, g, band, saturated):
    """1 when |f| = g, falling linearly to 0 at |f| = g ± band; 0 if clipped or zero."""
    an = math.sqrt(ax * ax + ay * ay + az * az)
    if saturated or an == 0.0:
        return 0.0, an
    t = 1.0 - abs(an - g) / band
    return (t if t > 0.0 else 0.0), an


@numba.njit(cache=True)
def _lowpass_accel(af, accel, dt, lpf_hz):
    """First-order low-pass of the accelerometer, in place on af (3,); exact for a held
    input. A non-positive cutoff disables it."""
    if lpf_hz <= 0.0:
        for i in range(3):
            af[i] = accel[i]
        return
    a = 1.0 - math.exp(-2.0 * math.pi * lpf_hz * dt)
    for i in range(3):
        af[i] += a * (accel[i] - af[i])


class _CfConstants(NamedTuple):
    """The complementary filter's constants for :func:`_cf_step`."""

    kp: float
    """Proportional gain k_P = 1/τ [1/s]."""
    ki: float
    """Bias-integral gain k_I [1/s²] (0: no bias estimation)."""
    g: float
    """Gravity [m/s²]."""
    band: float
    """Accelerometer trust band [m/s²]."""
    bias_limit: float
    """Clamp of the bias estimate [rad/s]."""
    lpf_hz: float
    """Accelerometer low-pass cutoff [Hz] (≤ 0: off)."""


class _EkfConstants(NamedTuple):
    """The EKF's constants for :func:`_ekf_step`."""

    gyro_var_density: float
    """Gyro white-noise variance density [rad²/s]."""
    bias_var_density: float
    """Bias random-walk variance density [rad²/s³]."""
    accel_var_density: float
    """Accelerometer-as-gravity variance density [m²/s³]."""
    adapt_band: float
    """Variance inflation band of ||f| − g| [m/s²]."""
    g: float
    """Gravity [m/s²]."""
    bias_limit: float
    """Clamp of the bias estimate [rad/s]."""
    lpf_hz: float
    """Accelerometer low-pass cutoff [Hz] (≤ 0: off)."""
    tilt_only: bool
    """Restrict the gain to the tilt and the x/y bias."""
    bias_rate_limit: float
    """Bias learning pauses above this |ω| [rad/s]."""
    bias_accel_limit: float
    """Bias learning pauses above this low-passed ||f| − g| [m/s²]."""


@numba.njit(cache=True)
def _cf_step(q, bias, af, gyro, accel, dt, saturated, tuning, out):
    """Complementary-filter step, in place on q (4,), bias (3,) and the filtered
    accelerometer af (3,); ``tuning`` the fields of :class:`_CfConstants` (a tuple); writes
    out (7,) = roll, pitch,
    yaw, ωx, ωy, ωz (bias-corrected), accel trust."""
    kp, ki, g, band, bias_limit, lpf_hz = tuning
    wx = gyro[0] - bias[0]
    wy = gyro[1] - bias[1]
    wz = gyro[2] - bias[2]
    if not saturated:
        _lowpass_accel(af, accel, dt, lpf_hz)
    trust, an = _accel_trust(af[0], af[1], af[2], g, band, saturated)
    cx = 0.0
    cy = 0.0
    cz = 0.0
    if trust > 0.0:
        R = nb_quat_to_matrix(q)
        vx, vy, vz = R[2, 0], R[2, 1], R[2, 2]  # predicted up direction R̂ᵀ·e3
        mx, my, mz = af[0] / an, af[1] / an, af[2] / an
        ex = my * vz - mz * vy  # â × v̂
        ey = mz * vx - mx * vz
        ez = mx * vy - my * vx
        cx, cy, cz = kp * trust * ex, kp * trust * ey, kp * trust * ez
        k = ki * trust * dt
        for i, e in enumerate((ex, ey, ez)):
            b = bias[i] - k * e
            bias[i] = min(bias_limit, max(-bias_limit, b))
    w = np.empty(3)
    w[0], w[1], w[2] = wx + cx, wy + cy, wz + cz
    qn = nb_quat_integrate(q, w, dt)
    q[:] = qn
    e = nb_quat_to_euler_zxy(q)
    out[0], out[1], out[2] = e[0], e[1], e[2]
    out[3], out[4], out[5] = wx, wy, wz
    out[6] = trust


@numba.njit(cache=True)
def _mm(A, B, C):
    """C = A @ B with plain loops (no BLAS call, no allocation: small matrices)."""
    n, m = A.shape
    p = B.shape[1]
    for i in range(n):
        for j in range(p):
            s = 0.0
            for k in range(m):
                s += A[i, k] * B[k, j]
            C[i, j] = s


@numba.njit(cache=True)
def _inv3(S, out):
    """Inverse of a 3×3 matrix by cofactors."""
    a, b, c = S[0, 0], S[0, 1], S[0, 2]
    d, e, f = S[1, 0], S[1, 1], S[1, 2]
    g, h, k = S[2, 0], S[2, 1], S[2, 2]
    A = e * k - f * h
    B = -(d * k - f * g)
    C = d * h - e * g
    det = a * A + b * B + c * C
    inv = 1.0 / det
    out[0, 0], out[0, 1], out[0, 2] = A * inv, -(b * k - c * h) * inv, (b * f - c * e) * inv
    out[1, 0], out[1, 1], out[1, 2] = B * inv, (a * k - c * g) * inv, -(a * f - c * d) * inv
    out[2, 0], out[2, 1], out[2, 2] = C * inv, -(a * h - b * g) * inv, (a * e - b * d) * inv


@numba.njit(cache=True)
def _ekf_predict(q, P, w, dt, c, T):
    """EKF prediction over ``dt`` with the bias-corrected rate w (3,), in place on q (4,)
    and P (6, 6) (T (6, 6) work): nominal state, then P = F P Fᵀ + Q with
    F = [[exp(−[ω×]dt), −I·dt], [0, I]] (body-frame error, δθ̇ = −ω×δθ − δb − n_g)."""
    q[:] = nb_quat_integrate(q, w, dt)
    F = np.eye(6)
    # attitude block exp(−[ω×]·dt) by Rodrigues: exactly orthogonal, so the large yaw
    # variance does not leak into roll/pitch (I − [ω×]·dt would, by O(ω²dt²) a step)
    vx, vy, vz = -w[0] * dt, -w[1] * dt, -w[2] * dt
    ang2 = vx * vx + vy * vy + vz * vz
    if ang2 < 1e-12:
        c1 = 1.0 - ang2 / 6.0
        c2 = 0.5 - ang2 / 24.0
    else:
        ang = math.sqrt(ang2)
        c1 = math.sin(ang) / ang
        c2 = (1.0 - math.cos(ang)) / ang2
    F[0, 0] = 1.0 - c2 * (vy * vy + vz * vz)
    F[1, 1] = 1.0 - c2 * (vx * vx + vz * vz)
    F[2, 2] = 1.0 - c2 * (vx * vx + vy * vy)
    F[0, 1] = -c1 * vz + c2 * vx * vy
    F[1, 0] = c1 * vz + c2 * vx * vy
    F[0, 2] = c1 * vy + c2 * vx * vz
    F[2, 0] = -c1 * vy + c2 * vx * vz
    F[1, 2] = -c1 * vx + c2 * vy * vz
    F[2, 1] = c1 * vx + c2 * vy * vz
    for i in range(3):
        F[i, 3 + i] = -dt
    _mm(F, P, T)
    _mm(T, F.T, P)
    for i in range(3):
        P[i, i] += c.gyro_var_density * dt
    for i in range(2 if c.tilt_only else 3):  # tilt_only: the z bias is not a state
        P[3 + i, 3 + i] += c.bias_var_density * dt


@numba.njit(cache=True)
def _ekf_gain(q, P, an, w, dt, c, K, H):
    """Kalman gain K (6, 3) and Jacobian H (3, 6) of the accelerometer update, the
    measurement variance r and the bias-learning flag (1.0/0.0), for |f| = an > 0."""
    g = c.g
    R = nb_quat_to_matrix(q)
    vx, vy, vz = R[2, 0], R[2, 1], R[2, 2]
    dev = (an - g) / c.adapt_band
    trust = 1.0 / (1.0 + dev * dev)
    r = c.accel_var_density / dt / trust
    H[0, 1], H[0, 2] = -g * vz, g * vy
    H[1, 0], H[1, 2] = g * vz, -g * vx
    H[2, 0], H[2, 1] = -g * vy, g * vx
    PHt = np.empty((6, 3))
    _mm(P, H.T, PHt)
    S = np.empty((3, 3))
    _mm(H, PHt, S)
    for i in range(3):
        S[i, i] += r
    Si = np.empty((3, 3))
    _inv3(S, Si)
    _mm(PHt, Si, K)
    if c.tilt_only:  # no heading correction: remove the v̂ component of the δθ rows
        for k in range(3):
            d = vx * K[0, k] + vy * K[1, k] + vz * K[2, k]  # v̂·K[:3, k]
            K[0, k] -= d * vx
            K[1, k] -= d * vy
            K[2, k] -= d * vz
    wn = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    if wn > c.bias_rate_limit or abs(an - g) > c.bias_accel_limit:
        learning = 0.0
        for k in range(3):
            K[3, k] = 0.0
            K[4, k] = 0.0
            K[5, k] = 0.0
    else:
        learning = 1.0
    return trust, r, learning, vx, vy, vz


@numba.njit(cache=True)
def _ekf_correct(q, bias, P, K, H, y, r, bias_limit, T):
    """Apply the gain K to the innovation y (3,): Joseph-form covariance update, the
    attitude and bias corrections, and the reset of the error to the new nominal."""
    dx = np.zeros(6)
    for i in range(6):
        for k in range(3):
            dx[i] += K[i, k] * y[k]
    IKH = np.empty((6, 6))
    _mm(K, H, IKH)
    for i in range(6):
        for j in range(6):
            IKH[i, j] = (1.0 if i == j else 0.0) - IKH[i, j]
    _mm(IKH, P, T)
    _mm(T, IKH.T, P)
    for i in range(6):  # Joseph form: + K·r·Kᵀ
        for j in range(6):
            s = 0.0
            for k in range(3):
                s += K[i, k] * K[j, k]
            P[i, j] += r * s
    q[:] = nb_quat_integrate(q, dx[0:3], 1.0)  # q ⊗ exp(½·δθ)
    # reset of the error to the new nominal: P_θ· ← G·P_θ·, G = I − ½[δθ×]
    G = np.eye(6)
    G[0, 1], G[0, 2] = 0.5 * dx[2], -0.5 * dx[1]
    G[1, 0], G[1, 2] = -0.5 * dx[2], 0.5 * dx[0]
    G[2, 0], G[2, 1] = 0.5 * dx[1], -0.5 * dx[0]
    _mm(G, P, T)
    _mm(T, G.T, P)
    for i in range(3):
        b = bias[i] + dx[3 + i]
        bias[i] = min(bias_limit, max(-bias_limit, b))


@numba.njit(cache=True)
def _ekf_step(q, bias, P, af, gyro, accel, dt, saturated, constants, out):
    """Multiplicative EKF step, in place on q (4,), bias (3,), P (6, 6) and the filtered
    accelerometer af (3,); ``constants`` the fields of :class:`_EkfConstants` (a tuple);
    writes out (9,) =
    roll, pitch, yaw, ωx, ωy, ωz (bias-corrected), accel trust, tilt σ, 1.0 if the bias
    was learning else 0.0.

    ``tilt_only``: the accelerometer's gain is restricted to what gravity observes
    without a heading aid: the attitude correction loses its component along the
    predicted up direction v̂ (no heading change) and the body-z bias is not a state
    (no random walk added: its row and column of P stay zero, hence its gain).
    ``bias_rate_limit`` [rad/s], ``bias_accel_limit`` [m/s²]: the bias rows are zero
    while |ω| or the low-passed ||f| − g| exceeds them (manoeuvre). The Joseph form
    keeps P the covariance of the filter actually run for any such gain."""
    c = _EkfConstants(*constants)
    g = c.g
    w = np.empty(3)
    for i in range(3):
        w[i] = gyro[i] - bias[i]
    T = np.empty((6, 6))
    if dt > 0.0:
        _ekf_predict(q, P, w, dt, c, T)
    # --- update with the (low-passed) accelerometer: z = f_b, h = g·v̂, H = [g·[v̂×], 0]
    if not saturated:
        _lowpass_accel(af, accel, dt, c.lpf_hz)
    ax, ay, az = af[0], af[1], af[2]
    an = math.sqrt(ax * ax + ay * ay + az * az)
    trust = 0.0
    learning = 0.0
    if not saturated and an > 0.0 and dt > 0.0:
        K = np.empty((6, 3))
        H = np.zeros((3, 6))
        trust, r, learning, vx, vy, vz = _ekf_gain(q, P, an, w, dt, c, K, H)
        y = np.empty(3)
        y[0], y[1], y[2] = ax - g * vx, ay - g * vy, az - g * vz
        _ekf_correct(q, bias, P, K, H, y, r, c.bias_limit, T)
    for i in range(6):  # keep P symmetric
        for j in range(i + 1, 6):
            s = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = s
            P[j, i] = s
    e = nb_quat_to_euler_zxy(q)
    out[0], out[1], out[2] = e[0], e[1], e[2]
    out[3], out[4], out[5] = w[0], w[1], w[2]
    out[6] = trust
    # tilt σ: the attitude error in the plane normal to the up direction v̂ (the heading
    # part v̂ᵀ·P_θθ·v̂ is left out), ½·(tr P_θθ − v̂ᵀ·P_θθ·v̂)
    R = nb_quat_to_matrix(q)
    vx, vy, vz = R[2, 0], R[2, 1], R[2, 2]
    pv = 0.0
    for i, ui in enumerate((vx, vy, vz)):
        for j, uj in enumerate((vx, vy, vz)):
            pv += ui * P[i, j] * uj
    out[7] = math.sqrt(max(0.0, 0.5 * (P[0, 0] + P[1, 1] + P[2, 2] - pv)))
    out[8] = learning


# ----------------------------------------------------------------------------- classes


def _check_dt(dt_s: float) -> float:
    dt = float(dt_s)
    if not (dt >= 0.0 and math.isfinite(dt)):
        raise EstimatorError(f"estimator time step must be finite and >= 0 s, got {dt_s!r}")
    return dt


def _quat_from_tilt(roll_rad: float, pitch_rad: float, yaw_rad: float = 0.0) -> np.ndarray:
    return np.array(nb_euler_zxy_to_quat(float(roll_rad), float(pitch_rad), float(yaw_rad)))


class _Base:
    def __init__(self, gravity: float, bias_limit_rad_s: float, accel_lpf_hz: float,
                 initial_quaternion: Sequence[float] | None,
                 initial_gyro_bias_rad_s: Sequence[float]) -> None:
        if not accel_lpf_hz >= 0.0:
            raise EstimatorError(f"accel_lpf_hz must be >= 0, got {accel_lpf_hz!r}")
        self.gravity = float(gravity)
        self.bias_limit_rad_s = float(bias_limit_rad_s)
        self.accel_lpf_hz = float(accel_lpf_hz)
        self._af = np.array([0.0, 0.0, self.gravity])  # low-passed accelerometer
        self._af_primed = False
        self._q = np.array([1.0, 0.0, 0.0, 0.0])
        self._bias = np.array(initial_gyro_bias_rad_s, dtype=float)
        if self._bias.shape != (3,):
            raise EstimatorError("initial_gyro_bias_rad_s must have 3 entries")
        self._initialized = False
        if initial_quaternion is not None:
            self.reset(initial_quaternion)

    def reset(self, quaternion: Sequence[float], gyro_bias_rad_s: Sequence[float] | None = None
              ) -> None:
        """Set the attitude (quaternion [w, x, y, z] of R_eb) and optionally the bias."""
        q = np.array(quaternion, dtype=float)
        n = float(np.linalg.norm(q))
        if q.shape != (4,) or not (n > 0.0 and math.isfinite(n)):
            raise EstimatorError(f"quaternion must be 4 finite numbers, not all zero; "
                                 f"got {quaternion!r}")
        self._q = q / n
        if gyro_bias_rad_s is not None:
            self._bias = np.array(gyro_bias_rad_s, dtype=float).reshape(3)
        self._af_primed = False  # the accelerometer low-pass starts at the next sample
        self._initialized = True

    def initialize_from_accel(self, accel_m_s2: Sequence[float], yaw_rad: float = 0.0) -> None:
        """Set roll and pitch from a specific force at rest (f ∥ up), yaw as given [rad]."""
        a = [float(v) for v in accel_m_s2]
        if not math.sqrt(sum(v * v for v in a)) > 0.0:
            raise EstimatorError("cannot initialise the attitude from a zero specific force")
        roll, pitch = tilt_from_up(a)
        self.reset(_quat_from_tilt(roll, pitch, yaw_rad))
        self._af[:] = a
        self._af_primed = True

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """Present attitude [w, x, y, z] (R_eb)."""
        q = self._q
        return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))

    @property
    def gyro_bias_rad_s(self) -> tuple[float, float, float]:
        """Present gyro-bias estimate [rad/s]."""
        b = self._bias
        return (float(b[0]), float(b[1]), float(b[2]))

    def _estimate(self, t: float, out, tilt_std: float, bias_learning: bool
                  ) -> AttitudeEstimate:
        o = out.tolist()
        return AttitudeEstimate(t, o[0], o[1], o[2], tuple(self._q.tolist()),
                                (o[3], o[4], o[5]), tuple(self._bias.tolist()), o[6],
                                tilt_std, bias_learning)


class ComplementaryFilter(_Base):
    """Explicit complementary filter on SO(3) with gyro-bias integral (Mahony 2008).

    Parameters
    ----------
    tau_s : float
        Time constant of the tilt correction [s]: k_P = 1/τ. Long enough that the
        accelerometer's non-gravity content (manoeuvres, vibration) is filtered; short
        enough to bound the drift of an unestimated bias b at b·τ.
    bias_tau_s : float or None
        Time constant of the bias integral [s]; k_I = 1/(τ·τ_b). None: no bias
        estimation (pure proportional filter; steady tilt error b·τ under a bias b).
        Default 40 s = 4·τ, which keeps the linearised loop s² + k_P·s + k_I
        critically damped (k_I = k_P²/4).
    accel_trust_band_m_s2 : float
        The correction is weighted by max(0, 1 − ||f| − g| / band) [m/s²] and dropped
        when the sample is saturated.
    accel_lpf_hz : float
        Cutoff of a first-order low-pass on the accelerometer before it is used [Hz]
        (0: off). Rotor vibration that moves x and z together would otherwise rectify,
        through the normalisation and the trust weight, into a tilt offset (0.7° at
        3 m/s² of vibration at 78 Hz without it).
    gravity : float
        g [m/s²].
    bias_limit_rad_s : float
        Clamp of the bias estimate [rad/s] (the datasheet's ±20 °/s tolerance).
    initial_quaternion : 4 floats, optional
        Start attitude; default: roll/pitch from the first sample's accelerometer.
    initial_gyro_bias_rad_s : 3 floats
        Start bias [rad/s] (zero when the samples are already calibrated).
    """

    def __init__(self, tau_s: float = 10.0, bias_tau_s: float | None = 40.0, *,
                 accel_trust_band_m_s2: float = 1.0, accel_lpf_hz: float = 5.0,
                 gravity: float = GRAVITY, bias_limit_rad_s: float = 20.0 * DEG,
                 initial_quaternion: Sequence[float] | None = None,
                 initial_gyro_bias_rad_s: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        if not tau_s > 0.0:
            raise EstimatorError(f"tau_s must be > 0, got {tau_s!r}")
        if bias_tau_s is not None and not bias_tau_s > 0.0:
            raise EstimatorError(f"bias_tau_s must be > 0 or None, got {bias_tau_s!r}")
        if not accel_trust_band_m_s2 > 0.0:
            raise EstimatorError("accel_trust_band_m_s2 must be > 0")
        self.tau_s = float(tau_s)
        self.kp = 1.0 / self.tau_s
        self.ki = 0.0 if bias_tau_s is None else 1.0 / (self.tau_s * float(bias_tau_s))
        self.accel_trust_band_m_s2 = float(accel_trust_band_m_s2)
        self._out = np.zeros(7)
        super().__init__(gravity, bias_limit_rad_s, accel_lpf_hz, initial_quaternion,
                         initial_gyro_bias_rad_s)
        # a plain tuple: numba types it in C at each call (a named tuple costs ~1 µs more)
        self._tuning = tuple(_CfConstants(self.kp, self.ki, self.gravity,
                                          self.accel_trust_band_m_s2, self.bias_limit_rad_s,
                                          self.accel_lpf_hz))

    def update(self, sample: ImuSample, dt_s: float) -> AttitudeEstimate:
        """Advance the estimate by ``dt_s`` [s] with the (calibrated) sample.

        The gyro rate is held over the step; ``dt_s = 0`` only applies the correction
        of the bias-free part (no rotation). The first call without an initial attitude
        initialises roll and pitch from the sample's accelerometer.
        """
        dt = _check_dt(dt_s)
        if not self._initialized:
            self.initialize_from_accel(sample.accel_m_s2)
        elif not self._af_primed and not sample.saturated:
            self._af[:] = sample.accel_m_s2
            self._af_primed = True
        _cf_step(self._q, self._bias, self._af, sample.gyro_rad_s, sample.accel_m_s2, dt,
                 bool(sample.saturated), self._tuning, self._out)
        return self._estimate(sample.time_s, self._out, 0.0,
                              self.ki > 0.0 and self._out[6] > 0.0)


@dataclass(frozen=True)
class EkfNoise:
    """Noise model of :class:`AttitudeEKF`.

    Attributes
    ----------
    gyro_noise_density_rad_s_rthz : float
        Gyro white-noise density [rad/s/√Hz] (datasheet 0.005 °/s/√Hz).
    gyro_bias_walk_rad_s2_rthz : float
        Bias random-walk density [rad/s/√s] that lets the bias drift (temperature).
    accel_noise_density_m_s2_rthz : float
        Noise density of the accelerometer as a measurement of gravity [m/s²/√Hz]: the
        sensor's own noise (400 µg/√Hz = 0.0039 m/s²/√Hz) plus the accelerations of
        flight that the model ignores. The per-sample variance is N²/dt, so the filter
        behaves the same at any sample rate. For the tilt alone the steady-state time
        constant is τ = N/(g·σ_g) (σ_g the gyro density); the default 0.0086 gives
        τ ≈ 10 s, the same as the default :class:`ComplementaryFilter`.
    accel_adapt_band_m_s2 : float
        The variance is multiplied by 1 + ((|f| − g)/band)² [m/s²]: a specific force
        that is not g is not only gravity.
    """

    gyro_noise_density_rad_s_rthz: float = 0.005 * DEG
    gyro_bias_walk_rad_s2_rthz: float = 2e-4 * DEG
    accel_noise_density_m_s2_rthz: float = 0.0086
    accel_adapt_band_m_s2: float = 0.3


@dataclass(frozen=True)
class EkfPrior:
    """Initial uncertainty of :class:`AttitudeEKF`.

    Attributes
    ----------
    tilt_std_rad : float or None
        1-σ of the initial roll/pitch error [rad]; None: the filter's steady state at
        the EKF's ``nominal_dt_s`` (from the discrete Riccati equation of one tilt axis
        and its bias), so that the filter does not start with a large gain that lets the
        first manoeuvre pull the estimate towards level.
    yaw_std_rad : float
        1-σ of the initial yaw error [rad]. Small by default: without a magnetometer
        the yaw is defined relative to the starting heading, so it is known exactly at
        the start. A large value is harmful: when the vehicle tilts, any misalignment
        between the covariance's vertical and the estimate's (first-order propagation and
        reset) leaks it into roll/pitch, the filter then trusts the accelerometer too
        much and the tilt error of a 20° manoeuvre grows from 1° to 3°.
    bias_std_rad_s : float
        1-σ of the initial bias error about z (unused with ``tilt_only``: the z bias is
        then not a state), and about x/y if ``tilt_std_rad`` is given [rad/s].
    """

    tilt_std_rad: float | None = None
    yaw_std_rad: float = 0.01 * DEG
    bias_std_rad_s: float = 0.05 * DEG


class AttitudeEKF(_Base):
    """Multiplicative extended Kalman filter: attitude quaternion and gyro bias.

    The error state is x = [δθ (3, body frame), δb (3)] with q_true = q̂ ⊗ exp(½·δθ) and
    b_true = b̂ + δb; the gyro white noise and a bias random walk drive it, the
    accelerometer measures g·R̂ᵀ·e3 + [g·v̂×]·δθ.

    Without a magnetometer or GPS heading, gravity observes the tilt and the x/y bias
    (at rest, level); the heading and the body-z bias are seen only through cross
    terms that appear when the vehicle is tilted, where the manoeuvre residuals
    (thrust-only specific force, the low-pass lag) are as large as the signal. The
    full Kalman gain then learns a spurious z bias and turns the yaw (degrees on a
    SITL square, tens of degrees in the 20° chip manoeuvre, docs/onboard-sensors.md).
    By default (``tilt_only``) the gain is therefore restricted: the attitude
    correction is projected onto the plane normal to the predicted up direction v̂
    (the accelerometer never rotates the heading, as in the complementary filter) and
    the body-z bias is not a state (held at its initial, calibrated value; its row and
    column of P stay zero, so its gain is zero). The Joseph-form update keeps P the
    covariance of the filter actually run for such a gain. Keeping the z bias as a
    consider state with its 0.05 °/s prior instead made the heading variance grow to
    ~15° in 300 s, which leaked into the tilt (5° RMS in a long manoeuvre).
    Optionally the bias rows are also zero while |ω| > ``bias_learning_rate_limit_rad_s``
    or ||f| − g| > ``bias_learning_accel_limit_m_s2`` (f low-passed), as PX4 EKF2 gates
    its IMU (accelerometer) bias learning on the same two quantities (EKF2_ABL_GYRLIM,
    EKF2_ABL_ACCLIM). Off by default: it keeps the x/y bias clean in manoeuvres but, as
    P_bb grows while learning pauses, costs tilt accuracy in long ones.

    Parameters
    ----------
    noise : EkfNoise, optional
        Gyro, bias-walk and accelerometer noise densities and the accelerometer's
        adaptation band (default ``EkfNoise()``).
    prior : EkfPrior, optional
        Initial tilt, yaw and bias uncertainty (default ``EkfPrior()``).
    nominal_dt_s : float
        Sample period used to start the covariance at its steady state [s].
    tilt_only : bool
        Restrict the accelerometer's gain to the tilt and the x/y bias (default True;
        see above). False: the plain EKF gain (heading and z bias corrected through the
        cross terms), the behaviour before this option.
    bias_learning_rate_limit_rad_s : float
        Bias learning pauses while the bias-corrected |ω| exceeds this [rad/s] (default
        ``math.inf``: never; 0.1 rad/s = 5.7 °/s is above the hover wander and below the
        rates of a manoeuvre, 20-40 °/s in the chip manoeuvre).
    bias_learning_accel_limit_m_s2 : float
        Bias learning pauses while the low-passed ||f| − g| exceeds this [m/s²] (default
        ``math.inf``: never; 0.3 = ``accel_adapt_band_m_s2`` means the measurement
        variance has at least doubled).
    accel_lpf_hz : float
        Low-pass on the accelerometer [Hz], as for :class:`ComplementaryFilter`.
    gravity, bias_limit_rad_s, initial_quaternion, initial_gyro_bias_rad_s
        As for :class:`ComplementaryFilter`.
    """

    def __init__(self, *, noise: EkfNoise | None = None, prior: EkfPrior | None = None,
                 nominal_dt_s: float = 0.002, tilt_only: bool = True,
                 bias_learning_rate_limit_rad_s: float = math.inf,
                 bias_learning_accel_limit_m_s2: float = math.inf,
                 accel_lpf_hz: float = 5.0, gravity: float = GRAVITY,
                 bias_limit_rad_s: float = 20.0 * DEG,
                 initial_quaternion: Sequence[float] | None = None,
                 initial_gyro_bias_rad_s: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        noise = EkfNoise() if noise is None else noise
        prior = EkfPrior() if prior is None else prior
        for name, v in (("gyro_noise_density_rad_s_rthz", noise.gyro_noise_density_rad_s_rthz),
                        ("accel_noise_density_m_s2_rthz", noise.accel_noise_density_m_s2_rthz),
                        ("accel_adapt_band_m_s2", noise.accel_adapt_band_m_s2),
                        ("nominal_dt_s", nominal_dt_s),
                        ("EkfPrior.yaw_std_rad", prior.yaw_std_rad),
                        ("EkfPrior.bias_std_rad_s", prior.bias_std_rad_s)):
            if not (v > 0.0 and math.isfinite(v)):
                raise EstimatorError(f"{name} must be finite and > 0, got {v!r}")
        if not noise.gyro_bias_walk_rad_s2_rthz >= 0.0:
            raise EstimatorError("gyro_bias_walk_rad_s2_rthz must be >= 0")
        for name, v in (("bias_learning_rate_limit_rad_s", bias_learning_rate_limit_rad_s),
                        ("bias_learning_accel_limit_m_s2", bias_learning_accel_limit_m_s2)):
            if not v > 0.0:  # math.inf allowed (never pause), NaN rejected
                raise EstimatorError(f"{name} must be > 0 (math.inf: no limit), got {v!r}")
        self.noise = noise
        self.prior = prior
        self.gyro_var_density = float(noise.gyro_noise_density_rad_s_rthz) ** 2
        self.bias_var_density = float(noise.gyro_bias_walk_rad_s2_rthz) ** 2
        self.accel_var_density = float(noise.accel_noise_density_m_s2_rthz) ** 2
        self.accel_adapt_band_m_s2 = float(noise.accel_adapt_band_m_s2)
        P0 = np.diag([0.0, 0.0, prior.yaw_std_rad ** 2] + [prior.bias_std_rad_s ** 2] * 3)
        if prior.tilt_std_rad is None:
            Pa = self.steady_state_axis_covariance(nominal_dt_s, gravity)
            for axis in (0, 1):
                P0[axis, axis] = Pa[0, 0]
                P0[axis, 3 + axis] = P0[3 + axis, axis] = Pa[0, 1]
                P0[3 + axis, 3 + axis] = Pa[1, 1]
        else:
            P0[0, 0] = P0[1, 1] = float(prior.tilt_std_rad) ** 2
        self.tilt_only = bool(tilt_only)
        if self.tilt_only:
            P0[5, 5] = 0.0  # the body-z bias is held at its initial (calibrated) value
        self._P0 = P0
        self.P = self._P0.copy()
        self.bias_learning_rate_limit_rad_s = float(bias_learning_rate_limit_rad_s)
        self.bias_learning_accel_limit_m_s2 = float(bias_learning_accel_limit_m_s2)
        self._out = np.zeros(9)
        super().__init__(gravity, bias_limit_rad_s, accel_lpf_hz, initial_quaternion,
                         initial_gyro_bias_rad_s)
        # a plain tuple: numba types it in C at each call (a named tuple costs ~1 µs more)
        self._constants = tuple(_EkfConstants(
            self.gyro_var_density, self.bias_var_density, self.accel_var_density,
            self.accel_adapt_band_m_s2, self.gravity, self.bias_limit_rad_s,
            self.accel_lpf_hz, self.tilt_only, self.bias_learning_rate_limit_rad_s,
            self.bias_learning_accel_limit_m_s2))

    def steady_state_axis_covariance(self, dt_s: float, gravity: float = GRAVITY
                                     ) -> np.ndarray:
        """Steady-state prior covariance of one tilt axis and its bias, level and at rest
        (2×2, [rad², rad²/s, rad²/s²]): the discrete algebraic Riccati equation of
        x = [δθ, δb], F = [[1, −dt], [0, 1]], H = [g, 0], Q = diag(σ_g², σ_b²)·dt,
        R = N²/dt."""
        from scipy.linalg import solve_discrete_are

        F = np.array([[1.0, -dt_s], [0.0, 1.0]])
        H = np.array([[gravity, 0.0]])
        # a tiny floor keeps the bias mode stabilisable when the random walk is off
        Q = np.diag([self.gyro_var_density, max(self.bias_var_density, 1e-20)]) * dt_s
        R = np.array([[self.accel_var_density / dt_s]])
        return solve_discrete_are(F.T, H.T, Q, R)

    def reset(self, quaternion, gyro_bias_rad_s=None) -> None:
        """Set attitude (and bias) and restore the initial covariance."""
        super().reset(quaternion, gyro_bias_rad_s)
        self.P = self._P0.copy()

    def update(self, sample: ImuSample, dt_s: float) -> AttitudeEstimate:
        """Predict over ``dt_s`` [s] with the gyro, then update with the accelerometer
        (no update when ``dt_s`` is 0: the measurement variance N²/dt is infinite)."""
        dt = _check_dt(dt_s)
        if not self._initialized:
            self.initialize_from_accel(sample.accel_m_s2)
        elif not self._af_primed and not sample.saturated:
            self._af[:] = sample.accel_m_s2
            self._af_primed = True
        _ekf_step(self._q, self._bias, self.P, self._af, sample.gyro_rad_s,
                  sample.accel_m_s2, dt, bool(sample.saturated), self._constants, self._out)
        return self._estimate(sample.time_s, self._out, float(self._out[7]),
                              bool(self._out[8] > 0.0))
