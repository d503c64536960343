"""Control allocation: the map from squared rotor speeds to thrust and torques.

The mixer ``M`` (4 × n) maps u_i = ω_i² [(rad/s)²] to the wrench w = (f, τx, τy, τz) in
the body frame (eq 2.21 generalised to any n and layout). Rotor i at azimuth α_i and arm d
contributes the column [c_T, c_T·d·sin α_i, −c_T·d·cos α_i, s_i·c_M] (thrust c_T·ω² along
+b3 at position d·(cos α_i, sin α_i, 0) gives the torque r × f; the reaction torque is
s_i·c_M·ω²). For the X quadrotor the moment arm about x and y is d·√2/2, as in eq 2.21.

Allocation goes the other way: ``allocate`` inverts M (pseudo-inverse for n > 4) and clips
to the speed limits; ``allocate_priority`` keeps roll/pitch authority first, then the
collective thrust, then yaw, when rotors saturate. The njit kernels are used by the
simulator; the :class:`Mixer` methods are their numpy front end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from copterlab.errors import CopterlabError


def mixer_matrix(azimuths_rad, arm_length_m, spin, thrust_coefficient, torque_coefficient):
    """The 4 × n allocation matrix M with w = M·ω² (eq 2.21 generalised).

    Parameters
    ----------
    azimuths_rad : array_like, shape (n,)
        α_i, rotor azimuth from body +x towards +y [rad].
    arm_length_m : float
        d [m].
    spin : array_like, shape (n,)
        s_i = ±1, sign of the reaction torque about b3.
    thrust_coefficient, torque_coefficient : float
        c_T [N/(rad/s)²] and c_M [N·m/(rad/s)²].

    Returns
    -------
    M : ndarray, shape (4, n)
        Rows f [N], τx, τy, τz [N·m] per unit ω_i².
    """
    a = np.asarray(azimuths_rad, dtype=np.float64)
    s = np.asarray(spin, dtype=np.float64)
    return np.stack([
        np.full_like(a, thrust_coefficient),
        thrust_coefficient * arm_length_m * np.sin(a),
        -thrust_coefficient * arm_length_m * np.cos(a),
        s * torque_coefficient,
    ])


@dataclass(frozen=True)
class AllocationResult:
    """Squared rotor speeds chosen for a wanted wrench.

    Attributes
    ----------
    speed_squared : ndarray, shape (n,)
        ω_i² [(rad/s)²], inside the limits.
    wrench : ndarray, shape (4,)
        The wrench (f [N], τx, τy, τz [N·m]) these speeds give, M·ω².
    saturated : bool
        True if the wanted wrench could not be met exactly.
    """

    speed_squared: np.ndarray
    wrench: np.ndarray
    saturated: bool

    @property
    def rotor_speed_rad_s(self) -> np.ndarray:
        """ω_i [rad/s], shape (n,)."""
        return np.sqrt(self.speed_squared)


@dataclass(frozen=True)
class Mixer:
    """Allocation matrix of one vehicle and its (pseudo-)inverse.

    Attributes
    ----------
    matrix : ndarray, shape (4, n)
        M, wrench = M·ω².
    inverse : ndarray, shape (n, 4)
        M⁻¹ (n = 4) or the Moore-Penrose pseudo-inverse M⁺ (n > 4), the minimum-norm
        ω² for a wrench.
    speed_squared_min, speed_squared_max : float
        ω_min², ω_max² [(rad/s)²].
    """

    matrix: np.ndarray
    inverse: np.ndarray
    speed_squared_min: float
    speed_squared_max: float

    @classmethod
    def from_vehicle(cls, vehicle) -> Mixer:
        """Mixer of a :class:`~copterlab.flight.vehicle.Vehicle`."""
        M = mixer_matrix(vehicle.rotor_azimuths_rad, vehicle.arm_length_m, vehicle.spin_signs,
                         vehicle.thrust_coefficient_n_s2, vehicle.torque_coefficient_nm_s2)
        return cls.from_matrix(M, vehicle.rotor_speed_min_rad_s**2,
                               vehicle.rotor_speed_max_rad_s**2)

    @classmethod
    def from_matrix(cls, matrix, speed_squared_min=0.0, speed_squared_max=math.inf) -> Mixer:
        """Mixer of a given 4 × n matrix (rank 4 required)."""
        M = np.asarray(matrix, dtype=np.float64)
        if M.ndim != 2 or M.shape[0] != 4 or M.shape[1] < 4:
            raise CopterlabError(f"mixer matrix must be 4 × n with n ≥ 4, got shape {M.shape}")
        if np.linalg.matrix_rank(M) < 4:
            raise CopterlabError("mixer matrix has rank < 4: the rotors cannot produce every "
                                 "thrust and torque (check azimuths and spin directions)")
        inv = np.linalg.inv(M) if M.shape[1] == 4 else np.linalg.pinv(M)
        return cls(M, inv, float(speed_squared_min), float(speed_squared_max))

    @property
    def n_rotors(self) -> int:
        return self.matrix.shape[1]

    def wrench(self, speed_squared) -> np.ndarray:
        """(f, τx, τy, τz) of squared speeds ω² [(rad/s)²], shape (..., n) → (..., 4)."""
        return np.asarray(speed_squared, dtype=np.float64) @ self.matrix.T

    def allocate(self, wrench) -> AllocationResult:
        """ω² = clip(M⁺·w, ω_min², ω_max²): plain inversion then per-rotor clipping."""
        w = np.asarray(wrench, dtype=np.float64)
        u = self.inverse @ w
        c = np.clip(u, self.speed_squared_min, self.speed_squared_max)
        return AllocationResult(c, self.matrix @ c, bool(np.any(c != u)))

    def allocate_priority(self, wrench) -> AllocationResult:
        """Saturation-aware allocation: roll/pitch first, collective thrust next, yaw last.

        See :func:`nb_allocate_priority` for the method.
        """
        w = np.asarray(wrench, dtype=np.float64)
        out = np.empty(self.n_rotors)
        sat = nb_allocate_priority(self.inverse, w[0], w[1], w[2], w[3],
                                   self.speed_squared_min, self.speed_squared_max, out)
        return AllocationResult(out, self.matrix @ out, bool(sat))


# The steps of the priority allocation on scalars, shared by :func:`nb_allocate_priority`
# (loops over the rotors) and the batched kernel (the same steps, rotors unrolled, across
# vehicles). error_model="numpy": no zero-division branch, so those loops vectorise.
_nb_step = numba.njit(cache=True, error_model="numpy", inline="always")


@_nb_step
def alloc_rp_scale(mn, mx, lo, hi):
    """Step 1: factor on the roll/pitch part (1 if its spread fits in [lo, hi]) and cut."""
    span = hi - lo
    if mx - mn > span:
        return span / (mx - mn), 1
    return 1.0, 0


@_nb_step
def alloc_k_bounds(klo, khi, c, v, lo, hi):
    """Step 2: narrow the interval of the collective k that keeps rotor (c = M⁺[i,0],
    v = its roll/pitch part) in [lo, hi]."""
    if c > 0.0:
        klo = max(klo, (lo - v) / c)
        khi = min(khi, (hi - v) / c)
    elif c < 0.0:
        klo = max(klo, (hi - v) / c)
        khi = min(khi, (lo - v) / c)
    return klo, khi


@_nb_step
def alloc_k(f, klo, khi):
    """Step 2: the collective k (wanted: f) inside [klo, khi], and cut."""
    if klo > khi:  # cannot happen after step 1 with c_i > 0; keep the middle
        return 0.5 * (klo + khi), 1
    if f < klo:
        return klo, 1
    if f > khi:
        return khi, 1
    return f, 0


@_nb_step
def alloc_yaw_bound(lam, d, v, lo, hi):
    """Step 3: the largest λ ≤ lam keeping v + λ·d (d = M⁺[i,3]·τz) in [lo, hi]."""
    if d > 0.0 and v + d > hi:
        lam = min(lam, max(hi - v, 0.0) / d)
    elif d < 0.0 and v + d < lo:
        lam = min(lam, max(v - lo, 0.0) / (-d))
    return lam


@_nb_step
def alloc_final(v, lam, e, tz, lo, hi):
    """Step 3: v + λ·M⁺[i,3]·τz, clipped against rounding."""
    v = v + lam * e * tz
    if v < lo:
        v = lo
    elif v > hi:
        v = hi
    return v


@numba.njit(cache=True, inline="always")
def nb_allocate_priority(inv, f, tx, ty, tz, lo, hi, out):
    """Priority allocation into ``out`` (n,) ω² [(rad/s)²]; returns 1 if anything was cut.

    With M⁺ split into its columns (collective c = M⁺[:,0], roll/pitch, yaw):

    1. u_rp = M⁺[:,1]·τx + M⁺[:,2]·τy. If its spread max − min exceeds hi − lo, scale the
       roll/pitch torque down (direction kept, sat_gd) until it fits.
    2. Collective: u = u_rp + k·c with the k of the wanted f, clipped to the interval of k
       for which every rotor stays in [lo, hi] (so the thrust gives way before roll/pitch).
    3. Yaw: add the largest fraction λ ∈ [0, 1] of M⁺[:,3]·τz that keeps every rotor in
       [lo, hi].
    A final clip guards against rounding. In closed form for a symmetric layout, c_i > 0.
    """
    n = inv.shape[0]
    # 1. roll/pitch
    mn = 1e300
    mx = -1e300
    for i in range(n):
        v = inv[i, 1] * tx + inv[i, 2] * ty
        out[i] = v
        mn = min(mn, v)
        mx = max(mx, v)
    sc, cut = alloc_rp_scale(mn, mx, lo, hi)
    if cut:
        for i in range(n):
            out[i] *= sc
    # 2. collective: wanted k = f (u = M⁺ w is linear in f), allowed interval
    klo = -1e300
    khi = 1e300
    for i in range(n):
        klo, khi = alloc_k_bounds(klo, khi, inv[i, 0], out[i], lo, hi)
    k, cut2 = alloc_k(f, klo, khi)
    cut = cut | cut2
    for i in range(n):
        out[i] += k * inv[i, 0]
    # 3. yaw: largest λ in [0, 1]
    lam = 1.0
    for i in range(n):
        lam = alloc_yaw_bound(lam, inv[i, 3] * tz, out[i], lo, hi)
    if lam < 1.0:
        cut = 1
    for i in range(n):
        out[i] = alloc_final(out[i], lam, inv[i, 3], tz, lo, hi)
    return cut
