"""Reference trajectories as piecewise polynomials in time (docs/trajectories.md).

A trajectory has four channels — Earth position x, y, z [m] (z up) and yaw ψ [rad] — each a
polynomial per segment in the local time τ = t − t_k. Derivatives are therefore exact
(velocity, acceleration, jerk, snap, yaw rate and yaw acceleration need no finite
differences) and a sample costs a handful of multiply-adds, so the simulator evaluates the
reference inside its own njit loop with :func:`nb_sample_trajectory`.

Coefficient layout: ``coefficients[k, c, j]`` multiplies ``τ**j`` in segment k, channel c
(0 x, 1 y, 2 z, 3 ψ) — **lowest power first** (``[c0, c1, c2, ...]``, the power series).

Outside the time span: for t < t_0 the trajectory holds its first value, for t > t_K its
final value, both with all derivatives zero. At a break t_k the segment starting at t_k is
used (right limit); at t = t_K the last segment (left limit).
"""

from dataclasses import dataclass

import numba
import numpy as np

from copterlab.errors import CopterlabError

CHANNELS = ("x", "y", "z", "yaw")
"""Channel order of :class:`PiecewisePolynomial` coefficients and of the kernel output."""

N_DERIVATIVES = 5
"""Rows of the kernel output: derivative orders 0 (value) to 4 (snap)."""

QUINTIC_PEAK_SPEED_RATIO = 1.875
"""Peak over mean speed of a rest-to-rest minimum-jerk quintic: s'(½) = 30/16 [-]."""


class TrajectoryError(CopterlabError, ValueError):
    """A trajectory definition is malformed (shapes, non-increasing breaks, NaN, zero legs)."""


# --------------------------------------------------------------------------- njit kernels


@numba.njit(cache=True)
def nb_sample_trajectory(breaks, coefficients, t, out):
    """Evaluate a piecewise-polynomial trajectory and its derivatives at one time, in place.

    Parameters
    ----------
    breaks : ndarray, shape (K+1,), float64
        Segment boundaries t_0 < t_1 < ... < t_K [s].
    coefficients : ndarray, shape (K, 4, n), float64
        ``coefficients[k, c, j]`` multiplies ``(t − t_k)**j`` in segment k for channel c
        (0 x_e [m], 1 y_e [m], 2 z_e [m], 3 yaw ψ [rad]); lowest power first.
    t : float
        Time [s].
    out : ndarray, shape (5, 4), float64
        Overwritten: ``out[d, c]`` is the d-th time derivative of channel c, d = 0 value,
        1 velocity [m/s] / yaw rate [rad/s], 2 acceleration [m/s²] / [rad/s²], 3 jerk
        [m/s³], 4 snap [m/s⁴]. Rows above the polynomial order are zero.

    Returns
    -------
    out : ndarray, shape (5, 4)
        The same array, for convenience.

    Notes
    -----
    t < t_0: value at t_0, derivatives zero. t > t_K: value at t_K, derivatives zero.
    t_k ≤ t < t_{k+1} uses segment k; t = t_K uses the last segment at its end.
    No allocation, no exception. Cost ~ 4·(order+1)·5 multiply-adds.
    """
    n_seg = breaks.shape[0] - 1
    n_coef = coefficients.shape[2]
    hold = False
    if t < breaks[0]:
        k = 0
        tau = 0.0
        hold = True
    elif t > breaks[n_seg]:
        k = n_seg - 1
        tau = breaks[n_seg] - breaks[n_seg - 1]
        hold = True
    else:
        k = np.searchsorted(breaks, t, side="right") - 1
        if k > n_seg - 1:
            k = n_seg - 1
        tau = t - breaks[k]
    for c in range(4):
        # Value and derivatives 1-4 in one Horner pass (synthetic division): p_d ends as
        # p⁽ᵈ⁾(τ)/d!. Terms above the order stay exactly zero.
        p0 = coefficients[k, c, n_coef - 1]
        p1 = 0.0
        p2 = 0.0
        p3 = 0.0
        p4 = 0.0
        for j in range(n_coef - 2, -1, -1):
            p4 = p4 * tau + p3
            p3 = p3 * tau + p2
            p2 = p2 * tau + p1
            p1 = p1 * tau + p0
            p0 = p0 * tau + coefficients[k, c, j]
        out[0, c] = p0
        if hold:
            out[1, c] = 0.0
            out[2, c] = 0.0
            out[3, c] = 0.0
            out[4, c] = 0.0
        else:
            out[1, c] = p1
            out[2, c] = 2.0 * p2
            out[3, c] = 6.0 * p3
            out[4, c] = 24.0 * p4
    return out


@numba.njit(cache=True)
def nb_sample_trajectory_new(breaks, coefficients, t):
    """As :func:`nb_sample_trajectory`, returning a new (5, 4) array."""
    out = np.empty((N_DERIVATIVES, 4))
    return nb_sample_trajectory(breaks, coefficients, t, out)


@numba.njit(cache=True)
def _nb_sample_many(breaks, coefficients, times):
    n = times.shape[0]
    out = np.empty((n, N_DERIVATIVES, 4))
    for i in range(n):
        nb_sample_trajectory(breaks, coefficients, times[i], out[i])
    return out


# --------------------------------------------------------------------------- results


@dataclass(frozen=True, eq=False)
class TrajectorySample:
    """Reference samples at the times ``time_s`` (any shape S; vectors have shape S + (3,)).

    Attributes
    ----------
    time_s : ndarray, shape S
        Time [s].
    position_e, velocity_e, acceleration_e, jerk_e, snap_e : ndarray, shape S + (3,)
        Position [m] and its derivatives [m/s], [m/s²], [m/s³], [m/s⁴], Earth frame (z up).
    yaw_rad, yaw_rate_rad_s, yaw_accel_rad_s2 : ndarray, shape S
        Yaw ψ [rad], ψ̇ [rad/s], ψ̈ [rad/s²].
    """

    time_s: np.ndarray
    position_e: np.ndarray
    velocity_e: np.ndarray
    acceleration_e: np.ndarray
    jerk_e: np.ndarray
    snap_e: np.ndarray
    yaw_rad: np.ndarray
    yaw_rate_rad_s: np.ndarray
    yaw_accel_rad_s2: np.ndarray

    def to_dataframe(self):
        """One row per sample: ``time_s``, ``x_m`` ... ``snap_z_m_s4``, yaw columns."""
        import pandas as pd

        t = np.ravel(self.time_s)
        cols = {"time_s": t}
        for name, unit, arr in (("", "m", self.position_e), ("vel_", "m_s", self.velocity_e),
                                ("acc_", "m_s2", self.acceleration_e),
                                ("jerk_", "m_s3", self.jerk_e), ("snap_", "m_s4", self.snap_e)):
            a = np.reshape(arr, (-1, 3))
            for i, axis in enumerate("xyz"):
                cols[f"{name}{axis}_{unit}"] = a[:, i]
        cols["yaw_rad"] = np.ravel(self.yaw_rad)
        cols["yaw_rate_rad_s"] = np.ravel(self.yaw_rate_rad_s)
        cols["yaw_accel_rad_s2"] = np.ravel(self.yaw_accel_rad_s2)
        return pd.DataFrame(cols)


def _readonly(a):
    a = np.ascontiguousarray(a, dtype=np.float64)
    a = a.copy()
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class PiecewisePolynomial:
    """Piecewise-polynomial reference trajectory (x, y, z, ψ).

    Attributes
    ----------
    breaks_s : ndarray, shape (K+1,)
        Strictly increasing segment boundaries [s].
    coefficients : ndarray, shape (K, 4, order+1)
        ``coefficients[k, c, j]`` multiplies ``(t − t_k)**j`` (lowest power first) in
        segment k for channel c = x_e [m], y_e [m], z_e [m], ψ [rad] (Earth frame, z up).

    Before ``breaks_s[0]`` the first value is held and after ``breaks_s[-1]`` the final
    value, with zero derivatives. Arrays are stored read-only float64 C-contiguous, ready
    for :func:`nb_sample_trajectory`.
    """

    breaks_s: np.ndarray
    coefficients: np.ndarray

    def __post_init__(self):
        b = np.asarray(self.breaks_s, dtype=np.float64)
        c = np.asarray(self.coefficients, dtype=np.float64)
        if b.ndim != 1 or b.size < 2:
            raise TrajectoryError(f"breaks_s must be 1-D with at least 2 entries, got shape "
                                  f"{b.shape}")
        if c.ndim != 3 or c.shape[0] != b.size - 1 or c.shape[1] != 4 or c.shape[2] < 1:
            raise TrajectoryError(f"coefficients must have shape (K={b.size - 1}, 4, order+1), "
                                  f"got {c.shape}")
        if not (np.all(np.isfinite(b)) and np.all(np.isfinite(c))):
            raise TrajectoryError("breaks_s and coefficients must be finite (NaN or inf found)")
        steps = np.diff(b)
        if np.any(steps <= 0.0):
            k = int(np.argmax(steps <= 0.0))
            raise TrajectoryError(f"breaks_s must be strictly increasing: breaks_s[{k + 1}] = "
                                  f"{float(b[k + 1])!r} s ≤ breaks_s[{k}] = {float(b[k])!r} s")
        object.__setattr__(self, "breaks_s", _readonly(b))
        object.__setattr__(self, "coefficients", _readonly(c))

    @property
    def start_time_s(self) -> float:
        """First break [s]."""
        return float(self.breaks_s[0])

    @property
    def end_time_s(self) -> float:
        """Last break [s]."""
        return float(self.breaks_s[-1])

    @property
    def duration_s(self) -> float:
        """End minus start time [s]."""
        return self.end_time_s - self.start_time_s

    @property
    def order(self) -> int:
        """Polynomial order (highest power) of the coefficient array."""
        return self.coefficients.shape[2] - 1

    def sample_array(self, t):
        """Raw samples, shape ``np.shape(t) + (5, 4)`` (derivative order × channel), as the
        kernel :func:`nb_sample_trajectory` lays them out."""
        tt = np.asarray(t, dtype=np.float64)
        if not np.all(np.isfinite(tt)):
            raise TrajectoryError("sample times must be finite (NaN or inf found)")
        flat = np.ascontiguousarray(tt.reshape(-1))
        return _nb_sample_many(self.breaks_s, self.coefficients, flat).reshape(
            tt.shape + (N_DERIVATIVES, 4))

    def sample(self, t) -> TrajectorySample:
        """Reference at the time(s) t [s] (scalar or any array shape).

        Returns
        -------
        TrajectorySample
            Position and derivatives (shape ``np.shape(t) + (3,)``, Earth frame) and yaw
            with its rate and acceleration (shape ``np.shape(t)``).
        """
        a = self.sample_array(t)
        return TrajectorySample(
            time_s=np.asarray(t, dtype=np.float64),
            position_e=a[..., 0, :3], velocity_e=a[..., 1, :3], acceleration_e=a[..., 2, :3],
            jerk_e=a[..., 3, :3], snap_e=a[..., 4, :3],
            yaw_rad=a[..., 0, 3], yaw_rate_rad_s=a[..., 1, 3], yaw_accel_rad_s2=a[..., 2, 3],
        )

    def to_dataframe(self, dt_s=0.01):
        """Samples on the grid start, start + dt, ..., end (end included) as a DataFrame
        (columns of :meth:`TrajectorySample.to_dataframe`)."""
        if not dt_s > 0:
            raise TrajectoryError(f"dt_s must be positive, got {dt_s!r}")
        n = int(np.floor(self.duration_s / dt_s + 1e-9))
        t = self.start_time_s + dt_s * np.arange(n + 1)
        if t[-1] < self.end_time_s - 1e-9 * max(1.0, self.duration_s):
            t = np.append(t, self.end_time_s)
        return self.sample(t).to_dataframe()


# --------------------------------------------------------------------------- constructors


def hover(position_e=(0.0, 0.0, 10.0), yaw_rad=0.0, duration_s=20.0) -> PiecewisePolynomial:
    """Hold a position and yaw for ``duration_s`` [s] (position [m], Earth, z up; yaw [rad])."""
    p = np.asarray(position_e, dtype=np.float64)
    if p.shape != (3,):
        raise TrajectoryError(f"position_e must have 3 entries, got shape {p.shape}")
    if not duration_s > 0:
        raise TrajectoryError(f"duration_s must be positive, got {duration_s!r}")
    coef = np.zeros((1, 4, 1))
    coef[0, :3, 0] = p
    coef[0, 3, 0] = yaw_rad
    return PiecewisePolynomial(np.array([0.0, float(duration_s)]), coef)


def thesis_square() -> PiecewisePolynomial:
    """The square of Table 27 exactly as printed: z_d = −10 m, ψ_d = 0, 20 s, 2 m/s legs.

    x_d = 2t on [0, 5); y_d = 2(t − 5) at x_d = 10 on [5, 10); x_d = 10 − 2(t − 10) at
    y_d = 10 on [10, 15); y_d = 10 − 2(t − 15) at x_d = 0 on [15, 20]. Linear segments:
    position is continuous, velocity is piecewise constant and jumps at the corners,
    acceleration is zero (the thesis differentiated samples numerically — the simulator's
    thesis mode does that, not this object).
    """
    coef = np.zeros((4, 4, 2))
    coef[:, 2, 0] = -10.0
    coef[0, 0] = (0.0, 2.0)    # x = 2t
    coef[1, 0, 0] = 10.0       # x = 10
    coef[1, 1] = (0.0, 2.0)    # y = 2(t − 5)
    coef[2, 0] = (10.0, -2.0)  # x = 10 − 2(t − 10)
    coef[2, 1, 0] = 10.0       # y = 10
    coef[3, 1] = (10.0, -2.0)  # y = 10 − 2(t − 15)
    return PiecewisePolynomial(np.array([0.0, 5.0, 10.0, 15.0, 20.0]), coef)


def _rest_to_rest(values, durations_s):
    """Coefficients (K, 4, 6) of minimum-jerk quintics between consecutive rows of
    ``values`` (K+1, 4), each leg starting and ending at rest (zero velocity and
    acceleration): v(τ) = v0 + Δ·(10s³ − 15s⁴ + 6s⁵), s = τ/T."""
    delta = np.diff(values, axis=0)                       # (K, 4)
    T = np.asarray(durations_s, dtype=np.float64)[:, None]
    coef = np.zeros((delta.shape[0], 4, 6))
    coef[:, :, 0] = values[:-1]
    coef[:, :, 3] = 10.0 * delta / T**3
    coef[:, :, 4] = -15.0 * delta / T**4
    coef[:, :, 5] = 6.0 * delta / T**5
    return coef


def smooth_square(side_m=10.0, leg_duration_s=5.0, altitude_m=-10.0, yaw_rad=0.0,
                  method="min_jerk") -> PiecewisePolynomial:
    """The Table 27 square flown with smooth legs and analytic derivatives.

    Corners (0, 0) → (side, 0) → (side, side) → (0, side) → (0, 0) at z = ``altitude_m``
    (−10 m as Table 27 prints it, z up), reached at t = 0, T, 2T, 3T, 4T.

    ``method="min_jerk"`` (default): each leg is the exact minimum-jerk solution between
    corners at rest, p(τ) = p_k + Δ·(10s³ − 15s⁴ + 6s⁵), s = τ/T. Position, velocity and
    acceleration are continuous everywhere (velocity and acceleration are zero at the
    corners); jerk jumps at the corners. Peak speed 1.875·side/T (3.75 m/s for the default
    10 m in 5 s).

    ``method="min_snap"``: :func:`minimum_snap` through the same corners at the same times,
    at rest only at the start and the end; it rounds the corners without stopping
    (derivatives up to the 6th continuous). The path leaves the straight sides.

    Parameters
    ----------
    side_m : float
        Side of the square [m].
    leg_duration_s : float
        Duration T of each leg [s].
    altitude_m : float
        z_e of the square [m].
    yaw_rad : float
        Constant yaw ψ [rad].
    method : {"min_jerk", "min_snap"}
    """
    if not side_m > 0 or not leg_duration_s > 0:
        raise TrajectoryError(f"side_m and leg_duration_s must be positive, got {side_m!r}, "
                              f"{leg_duration_s!r}")
    s = float(side_m)
    corners = np.array([[0, 0], [s, 0], [s, s], [0, s], [0, 0]], dtype=np.float64)
    points = np.column_stack([corners, np.full(5, float(altitude_m))])
    T = np.full(4, float(leg_duration_s))
    if method == "min_snap":
        return minimum_snap(points, T, yaw_rad=yaw_rad)
    if method != "min_jerk":
        raise TrajectoryError(f"method must be 'min_jerk' or 'min_snap', got {method!r}")
    values = np.column_stack([points, np.full(5, float(yaw_rad))])
    return PiecewisePolynomial(np.concatenate([[0.0], np.cumsum(T)]), _rest_to_rest(values, T))


def _minimum_snap_coefficients(values, durations_s):
    """Septic segments (K, C, 8) through ``values`` (K+1, C) minimising ∫ snap² dt.

    At rest at both ends (velocity, acceleration, jerk zero). Interior waypoints fix the
    position only; the optimum then has p⁽⁸⁾ = 0 on each segment and continuous
    derivatives 1-6 at the interior waypoints (Euler–Lagrange), which with the end
    conditions is a square 8K × 8K linear system, solved in the normalised time s = τ/T_k
    for conditioning.
    """
    K = values.shape[0] - 1
    T = np.asarray(durations_s, dtype=np.float64)
    n = 8 * K
    j = np.arange(8)

    def row(s, d):
        # d-th derivative wrt s of [s⁰ ... s⁷] at s
        f = np.ones(8)
        for i in range(d):
            f = f * (j - i)
        p = np.where(j >= d, j - d, 0)
        return np.where(j >= d, f * s ** p, 0.0)

    A = np.zeros((n, n))
    rhs_rows = []   # (equation index, waypoint index) for position equations
    eq = 0
    for k in range(K):
        A[eq, 8 * k:8 * k + 8] = row(0.0, 0)
        rhs_rows.append((eq, k))
        eq += 1
        A[eq, 8 * k:8 * k + 8] = row(1.0, 0)
        rhs_rows.append((eq, k + 1))
        eq += 1
    for d in (1, 2, 3):
        A[eq, 0:8] = row(0.0, d) / T[0] ** d
        eq += 1
        A[eq, 8 * (K - 1):8 * K] = row(1.0, d) / T[K - 1] ** d
        eq += 1
    for k in range(K - 1):
        for d in range(1, 7):
            A[eq, 8 * k:8 * k + 8] = row(1.0, d) / T[k] ** d
            A[eq, 8 * (k + 1):8 * (k + 1) + 8] = -row(0.0, d) / T[k + 1] ** d
            eq += 1
    rhs = np.zeros((n, values.shape[1]))
    for e, w in rhs_rows:
        rhs[e] = values[w]
    a = np.linalg.solve(A, rhs).reshape(K, 8, values.shape[1])   # normalised coefficients
    c = a / T[:, None, None] ** j[None, :, None]                   # back to powers of τ
    return np.transpose(c, (0, 2, 1))


def minimum_snap(points_e, durations_s, yaw_rad=0.0) -> PiecewisePolynomial:
    """Minimum-snap trajectory through waypoints that does not stop at them.

    Septic polynomial segments minimising ∫‖snap‖² dt (and ∫ψ⁽⁴⁾² dt for yaw), passing
    waypoint k at t_k = Σ_{i<k} T_i, at rest (velocity, acceleration, jerk zero) at the
    first and the last waypoint, with continuous derivatives up to the 6th elsewhere.

    Parameters
    ----------
    points_e : array_like, shape (N, 3), N ≥ 2
        Waypoints [m], Earth frame (z up).
    durations_s : array_like, shape (N−1,)
        Segment durations [s] (the speed between waypoints is not bounded: check
        ``sample(t).velocity_e`` if a limit matters).
    yaw_rad : float or array_like of shape (N,)
        Yaw at the waypoints [rad], taken literally (no wrapping).
    """
    p, yaw = _check_points(points_e, yaw_rad)
    T = _check_durations(durations_s, p.shape[0] - 1)
    values = np.column_stack([p, yaw])
    return PiecewisePolynomial(np.concatenate([[0.0], np.cumsum(T)]),
                               _minimum_snap_coefficients(values, T))


def _check_points(points_e, yaw_rad):
    p = np.asarray(points_e, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2:
        raise TrajectoryError(f"points_e must have shape (N ≥ 2, 3), got {p.shape}")
    if np.ndim(yaw_rad) == 0:
        yaw = np.full(p.shape[0], float(yaw_rad))
    else:
        yaw = np.asarray(yaw_rad, dtype=np.float64)
    if yaw.shape != (p.shape[0],):
        raise TrajectoryError(f"yaw_rad must be a scalar or have {p.shape[0]} entries (one per "
                              f"waypoint), got shape {yaw.shape}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(yaw))):
        raise TrajectoryError("points_e and yaw_rad must be finite (NaN or inf found)")
    return p, yaw


def _check_durations(durations_s, n_legs):
    T = np.asarray(durations_s, dtype=np.float64).reshape(-1)
    if T.shape != (n_legs,):
        raise TrajectoryError(f"durations_s must have {n_legs} entries (one per leg), "
                              f"got {T.size}")
    if not np.all(np.isfinite(T) & (T > 0)):
        k = int(np.argmax(~(np.isfinite(T) & (T > 0))))
        raise TrajectoryError(f"durations_s[{k}] = {float(T[k])!r} s must be positive and "
                              "finite")
    return T


def waypoints(points_e, speed_m_s=None, durations_s=None, yaw_rad=0.0,
              max_yaw_rate_rad_s=1.0) -> PiecewisePolynomial:
    """Rest-to-rest minimum-jerk legs through a list of waypoints.

    The vehicle stops at every waypoint; each leg is p(τ) = p_k + Δ·(10s³ − 15s⁴ + 6s⁵),
    s = τ/T_k, and yaw follows the same profile between the waypoint yaws.

    Leg durations: either given (``durations_s``), or from ``speed_m_s`` as the shortest
    leg whose **peak** speed does not exceed it: the quintic's peak speed is 1.875 × its
    mean speed L/T, so T = 1.875·L/speed. When the yaw changes on a leg, T is at least
    1.875·|Δψ|/max_yaw_rate_rad_s so the peak yaw rate respects ``max_yaw_rate_rad_s``.

    Parameters
    ----------
    points_e : array_like, shape (N, 3), N ≥ 2
        Waypoints [m], Earth frame (z up).
    speed_m_s : float, optional
        Peak speed along each leg [m/s]; exactly one of ``speed_m_s`` and ``durations_s``.
    durations_s : array_like, shape (N−1,), optional
        Leg durations [s].
    yaw_rad : float or array_like of shape (N,)
        Yaw at the waypoints [rad], taken literally (no wrapping: to turn from 170° to
        −170° the short way, give 190°).
    max_yaw_rate_rad_s : float
        Peak yaw rate used to size legs from ``speed_m_s`` [rad/s].

    Raises
    ------
    TrajectoryError
        Bad shapes, non-finite values, both or neither of speed/durations, non-positive
        speed or durations, or a leg of zero length and zero yaw change with ``speed_m_s``.
    """
    p, yaw = _check_points(points_e, yaw_rad)
    if (speed_m_s is None) == (durations_s is None):
        raise TrajectoryError("give exactly one of speed_m_s and durations_s")
    if durations_s is not None:
        T = _check_durations(durations_s, p.shape[0] - 1)
    else:
        if not (np.isfinite(speed_m_s) and speed_m_s > 0):
            raise TrajectoryError(f"speed_m_s must be positive, got {speed_m_s!r}")
        if not (np.isfinite(max_yaw_rate_rad_s) and max_yaw_rate_rad_s > 0):
            raise TrajectoryError(f"max_yaw_rate_rad_s must be positive, got "
                                  f"{max_yaw_rate_rad_s!r}")
        length = np.linalg.norm(np.diff(p, axis=0), axis=1)
        turn = np.abs(np.diff(yaw))
        T = QUINTIC_PEAK_SPEED_RATIO * np.maximum(length / speed_m_s,
                                                  turn / max_yaw_rate_rad_s)
        if np.any(T <= 0):
            k = int(np.argmax(T <= 0))
            raise TrajectoryError(f"leg {k} (waypoint {k} → {k + 1}) has zero length and no yaw "
                                  "change; remove the repeated waypoint or give durations_s")
    values = np.column_stack([p, yaw])
    breaks = np.concatenate([[0.0], np.cumsum(T)])
    return PiecewisePolynomial(breaks, _rest_to_rest(values, T))
