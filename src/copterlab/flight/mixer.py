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
from numba import types
from numba.extending import overload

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


# The priority allocation, written once: :func:`priority_allocation` sequences its steps
# (the small functions below) over the rotors. The simulator calls it through
# :func:`nb_allocate_priority` (M⁺ an array, ω² into an array); the batched kernel calls it
# inside its loop over the vehicles of a tile (M⁺ as a flat tuple of its rows, so that the
# rotor count is a compile-time constant and the rotor loops unroll; ω² into the tile,
# ``stride`` apart).
# error_model="numpy": no zero-division branch, so the loops over vehicles vectorise.
_nb_step = numba.njit(cache=True, error_model="numpy", inline="always")


def inverse_entry(inv, i, c):
    """M⁺[i, c] of an (n, 4) array, or of the flat tuple of its n rows (``inv[4i + c]``)."""
    return inv[4 * i + c] if isinstance(inv, tuple) else inv[i, c]


def inverse_rows(inv):
    """n, the rows of M⁺ as an (n, 4) array or a flat tuple of 4n entries."""
    return len(inv) // 4 if isinstance(inv, tuple) else inv.shape[0]


@overload(inverse_entry, inline="always")
def _inverse_entry_nb(inv, i, c):
    if isinstance(inv, types.Array):  # no row view: a view inside a loop is reference-counted
        return lambda inv, i, c: inv[i, c]
    return lambda inv, i, c: inv[4 * i + c]


@overload(inverse_rows, inline="always")
def _inverse_rows_nb(inv):
    if isinstance(inv, types.Array):
        return lambda inv: inv.shape[0]
    return lambda inv: len(inv) // 4  # a compile-time constant: the rotor loops unroll


@_nb_step
def alloc_rp_cuts(mn, mx, lo, hi):
    """Step 1's test: 1 if the roll/pitch part's spread max − min exceeds hi − lo, else 0."""
    return 1 if mx - mn > hi - lo else 0


@_nb_step
def alloc_rp_scale(mn, mx, lo, hi):
    """Step 1: factor on the roll/pitch part (1 if its spread fits in [lo, hi]) and cut."""
    if alloc_rp_cuts(mn, mx, lo, hi):
        return (hi - lo) / (mx - mn), 1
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
def alloc_k_bound_hit(f, c, v, lo, hi):
    """Step 2's test without division: 0 where :func:`alloc_k_bounds` certainly keeps f
    inside this rotor's interval of the collective k, i.e. (lo − v)/c ≤ f ≤ (hi − v)/c
    after rounding; else 1 (also for c ≤ 0 and NaN: the caller then runs the full steps).

    For c > 0, (lo − v)/c ≤ f exactly iff lo − v ≤ f·c, and then also after rounding (the
    quotient rounds monotonically to at most the representable f). f·c is compared in
    floating point with a margin (1e-12 relative plus 1e-300 absolute) far above its
    rounding error (2⁻⁵³ relative, 2⁻¹⁰⁷⁴ absolute), so a pass is exact; a rotor within the
    margin merely takes the full steps."""
    p = f * c
    m = 1e-12 * abs(p) + 1e-300
    return 0 if (c > 0.0 and lo - v <= p - m and hi - v >= p + m) else 1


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
def alloc_yaw_over(d, v, lo, hi):
    """Step 3's tests: (v + d above hi with d > 0, v + d below lo with d < 0)."""
    return d > 0.0 and v + d > hi, d < 0.0 and v + d < lo


@_nb_step
def alloc_yaw_cuts(d, v, lo, hi):
    """1 where :func:`alloc_yaw_bound` would lower λ below 1 (its tests), else 0."""
    up, down = alloc_yaw_over(d, v, lo, hi)
    return 1 if (up or down) else 0


@_nb_step
def alloc_yaw_bound(lam, d, v, lo, hi):
    """Step 3: the largest λ ≤ lam keeping v + λ·d (d = M⁺[i,3]·τz) in [lo, hi]."""
    up, down = alloc_yaw_over(d, v, lo, hi)
    if up:
        lam = min(lam, max(hi - v, 0.0) / d)
    elif down:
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


@_nb_step
def priority_allocation(inv, wrench, lo, hi, out, o, stride, fast):
    """Priority allocation of ``wrench`` = (f, τx, τy, τz) into ω² [(rad/s)²] at
    ``out[o + i·stride]``, i = 0 … n − 1; returns (cut, slow).

    With M⁺ (``inv``: an (n, 4) array, or the flat tuple of its rows) split into its columns
    (collective c = M⁺[:,0], roll/pitch, yaw):

    1. u_rp = M⁺[:,1]·τx + M⁺[:,2]·τy. If its spread max − min exceeds hi − lo, scale the
       roll/pitch torque down (direction kept, sat_gd) until it fits.
    2. Collective: u = u_rp + k·c with the k of the wanted f, clipped to the interval of k
       for which every rotor stays in [lo, hi] (so the thrust gives way before roll/pitch).
    3. Yaw: add the largest fraction λ ∈ [0, 1] of M⁺[:,3]·τz that keeps every rotor in
       [lo, hi].
    A final clip guards against rounding. In closed form for a symmetric layout, c_i > 0.
    ``cut`` is 1 if anything was cut.

    ``fast`` = True (the batch's first pass) takes every step's factor as 1 — scale 1,
    k = f, λ = 1 — without the divisions, and returns ``slow`` = 1 where a step's test
    (:func:`alloc_rp_cuts`, :func:`alloc_k_bound_hit`, :func:`alloc_yaw_cuts`) says it
    would act; where ``slow`` = 0 the result is the full allocation's to the last bit (its
    factors are exactly 1 then, and ``cut`` = 0). ``fast`` = False: the full allocation,
    ``slow`` = 0.
    """
    f, tx, ty, tz = wrench
    n = inverse_rows(inv)
    # 1. roll/pitch
    mn = 1e300
    mx = -1e300
    for i in range(n):
        v = inverse_entry(inv, i, 1) * tx + inverse_entry(inv, i, 2) * ty
        out[o + i * stride] = v
        mn = min(mn, v)
        mx = max(mx, v)
    if fast:
        sc, cut = 1.0, 0
        slow = alloc_rp_cuts(mn, mx, lo, hi)
    else:
        sc, cut = alloc_rp_scale(mn, mx, lo, hi)
        slow = 0
    # 2. collective: wanted k = f (u = M⁺ w is linear in f), allowed interval
    klo = -1e300
    khi = 1e300
    for i in range(n):
        v = out[o + i * stride] * sc  # × 1.0 (exact) when nothing is cut
        out[o + i * stride] = v
        if fast:
            slow |= alloc_k_bound_hit(f, inverse_entry(inv, i, 0), v, lo, hi)
        else:
            klo, khi = alloc_k_bounds(klo, khi, inverse_entry(inv, i, 0), v, lo, hi)
    if fast:
        k, cut2 = f, 0
    else:
        k, cut2 = alloc_k(f, klo, khi)
    # 3. yaw: largest λ in [0, 1]
    lam = 1.0
    for i in range(n):
        v = out[o + i * stride] + k * inverse_entry(inv, i, 0)
        out[o + i * stride] = v
        d = inverse_entry(inv, i, 3) * tz
        if fast:
            slow |= alloc_yaw_cuts(d, v, lo, hi)
        else:
            lam = alloc_yaw_bound(lam, d, v, lo, hi)
    cut = cut | cut2 | (1 if lam < 1.0 else 0)
    for i in range(n):
        out[o + i * stride] = alloc_final(out[o + i * stride], lam, inverse_entry(inv, i, 3),
                                          tz, lo, hi)
    return cut, slow


@numba.njit(cache=True, inline="always")
def nb_allocate_priority(inv, f, tx, ty, tz, lo, hi, out):
    """Priority allocation (:func:`priority_allocation`) of the wrench (f, τx, τy, τz) with
    M⁺ = ``inv`` (n, 4) into ``out`` (n,) ω² [(rad/s)²]; returns 1 if anything was cut."""
    cut, _ = priority_allocation(inv, (f, tx, ty, tz), lo, hi, out, 0, 1, False)
    return cut
