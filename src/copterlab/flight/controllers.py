"""Flight controllers: the thesis nested loop and the default controller.

The thesis loop computes eqs 4.10, 4.15, 4.17, 4.19, 4.20 and 4.21.

Both are cascades of the same shape (thesis figure 26): a position PID gives a commanded
acceleration, which gives a desired attitude and a collective thrust; an attitude PD gives
the torques; allocation gives the rotor speeds. They are written as ``numba.njit`` step
functions over flat parameter and memory arrays so that one vehicle and ten thousand share
the same code (:mod:`copterlab.flight.simulate`, :mod:`copterlab.flight.batch`).

* :class:`ThesisGains` — Table 26, or built from the non-dimensional tuning of
  eqs 4.32, 4.33, 4.34, 4.35 with :meth:`ThesisGains.from_tuning`.
* :class:`DefaultGains` — the controller that flies the real plant (docs/flight.md):
  thrust-vector position loop with tilt compensation, a vector tilt limit, integral with dt
  and anti-windup, hover-thrust (mass) adaptation from the rotor speeds and the measured
  specific force, a geometric attitude PD on SO(3) with gyroscopic feed-forward, priority
  allocation and rotor-speed feedback that shortens the 90 ms motor lag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.flight.mixer import nb_allocate_priority
from copterlab.physics.rotation import nb_matrix_to_euler_tuple as _euler_of

THESIS = 0
"""Controller code: the thesis nested loop."""
DEFAULT = 1
"""Controller code: the default controller."""

# Controller parameter vector (shared layout; each controller reads what it needs).
(C_MASS, C_G, C_JX, C_JY, C_JZ, C_FMIN, C_FMAX, C_USQ_MIN, C_USQ_MAX,
 C_KPX, C_KPY, C_KPZ, C_KDX, C_KDY, C_KDZ, C_KIX, C_KIY, C_KIZ,
 C_KPA_X, C_KPA_Y, C_KPA_Z, C_KDA_X, C_KDA_Y, C_KDA_Z,
 C_TAU_XY, C_TAU_Z, C_TILT_MAX, C_I_LIMIT, C_ROTOR_FB, C_MASS_TAU,
 C_MASS_RATIO_MIN, C_MASS_RATIO_MAX, C_INTEGRAL_NO_DT, C_PER_SCALAR_SAT,
 C_FD_ATT_RATES, C_YAW_FIXED, C_YAW0) = range(37)
N_CTRL_PARAMS = 37

# Controller memory vector.
(M_IX, M_IY, M_IZ, M_PHI_D_PREV, M_THETA_D_PREV, M_PSI_D_PREV, M_MASS_HAT,
 M_VX_PREV, M_VY_PREV, M_VZ_PREV, M_STARTED, M_F_D,
 M_PHI_D, M_THETA_D, M_PSI_D, M_DPHI_D, M_DTHETA_D, M_DPSI_D,
 M_WX_D, M_WY_D, M_WZ_D, M_TX, M_TY, M_TZ, M_SATURATED) = range(25)
M_RD = 25  # 9 entries of R_d, row-major
N_CTRL_MEMORY = 34


@dataclass(frozen=True)
class ThesisGains:
    """Gains of the thesis controller (Table 26; eqs 4.32, 4.33, 4.34, 4.35).

    Attributes
    ----------
    kp_pos : tuple of 3 floats
        k_p,x, k_p,y, k_p,z [1/s²].
    kd_pos : tuple of 3 floats
        k_d,x, k_d,y, k_d,z [1/s].
    ki_pos : tuple of 3 floats
        k_i,x, k_i,y, k_i,z [1/s³] (per second of integrated error; the program summed
        errors without dt, see ``ThesisQuirks.integral_without_dt``).
    kp_att : tuple of 3 floats
        k_p,φ, k_p,θ, k_p,ψ [N·m/rad].
    kd_att : tuple of 3 floats
        k_d,φ, k_d,θ, k_d,ψ [N·m·s/rad].
    """

    kp_pos: tuple[float, float, float] = (16.0, 16.0, 64.0)
    kd_pos: tuple[float, float, float] = (8.0, 8.0, 160.0)
    ki_pos: tuple[float, float, float] = (0.01, 0.01, 0.4)
    kp_att: tuple[float, float, float] = (0.273, 0.435, 0.405)
    kd_att: tuple[float, float, float] = (0.0607, 0.0967, 0.0900)

    @classmethod
    def from_tuning(cls, inertia_kg_m2, attitude_natural_frequency_rad_s=9.0,
                    position_natural_frequency_rad_s=4.0, damping_ratio=1.0,
                    kd_z=20.0 * 8.0, kp_z=4.0 * 16.0, ki_pos=(0.01, 0.01, 0.4)) -> ThesisGains:
        """Non-dimensional tuning of eqs 4.32, 4.33, 4.34, 4.35.

        Attitude k_p = J·ωn², k_d = 2·J·ξ·ωn (ωn = 9 rad/s, ξ = 1); position x, y
        k_p = ωn², k_d = 2·ξ·ωn (ωn = 4 rad/s); the thesis then sets k_d,z = 20·8 and
        k_p,z = 4·16 and k_i = 0.01, 0.01, 0.4.
        """
        J = np.asarray(inertia_kg_m2, dtype=float)
        wa = attitude_natural_frequency_rad_s
        wp = position_natural_frequency_rad_s
        xi = damping_ratio
        return cls(
            kp_pos=(wp**2, wp**2, kp_z),
            kd_pos=(2 * xi * wp, 2 * xi * wp, kd_z),
            ki_pos=tuple(float(k) for k in ki_pos),
            kp_att=tuple(float(j * wa**2) for j in J),
            kd_att=tuple(float(2 * j * xi * wa) for j in J),
        )


@dataclass(frozen=True)
class DefaultGains:
    """Gains and limits of the default controller (docs/flight.md, "Default controller").

    Attributes
    ----------
    kp_pos, kd_pos, ki_pos : tuple of 3 floats
        Position PID on x, y, z [1/s²], [1/s], [1/s³] (commanded acceleration per error).
    integral_limit_m_s2 : float
        Anti-windup clamp on each axis's integral contribution k_i·∫e dt [m/s²].
    tilt_max_rad : float
        Vector tilt limit of the commanded thrust direction from vertical [rad].
    kp_att, kd_att : tuple of 3 floats
        Attitude PD per body axis as angular acceleration per error [1/s²], [1/s]
        (torque = J·(…) + ω × Jω), from ωn and ξ: k_p = ωn², k_d = 2ξωn.
    rotor_feedback_gain : float
        K of the rotor-speed loop ω_cmd = ω_des + K·(ω_des − ω_meas) [-]: the lag
        time constant seen by the attitude loop becomes T_m/(1 + K) within the speed limits.
    mass_estimator_time_constant_s : float
        Low-pass time constant of the hover-thrust (mass) estimate [s]; 0 disables it.
    mass_ratio_limits : tuple of 2 floats
        The mass estimate stays within these multiples of the nominal mass [-].
    """

    kp_pos: tuple[float, float, float] = (4.0, 4.0, 16.0)
    kd_pos: tuple[float, float, float] = (4.0, 4.0, 8.0)
    ki_pos: tuple[float, float, float] = (0.5, 0.5, 2.0)
    integral_limit_m_s2: float = 3.0
    tilt_max_rad: float = math.radians(35.0)
    kp_att: tuple[float, float, float] = (400.0, 400.0, 64.0)
    kd_att: tuple[float, float, float] = (32.0, 32.0, 16.0)
    rotor_feedback_gain: float = 4.0
    mass_estimator_time_constant_s: float = 0.3
    mass_ratio_limits: tuple[float, float] = (0.5, 3.0)

    def __post_init__(self):
        for f in fields(self):
            v = np.asarray(getattr(self, f.name), dtype=float)
            if not np.all(np.isfinite(v)) or np.any(v < 0):
                raise CopterlabError(f"DefaultGains.{f.name} must be finite and ≥ 0, got "
                                     f"{getattr(self, f.name)!r}")
        if not 0 < self.tilt_max_rad < math.pi / 2:
            raise CopterlabError(f"DefaultGains.tilt_max_rad must be in (0, π/2), got "
                                 f"{self.tilt_max_rad!r}")

    def scaled(self, position=1.0, attitude=1.0, integral=1.0) -> DefaultGains:
        """A copy with the position P/D, attitude P/D and integral gains multiplied."""
        return DefaultGains(
            kp_pos=tuple(k * position for k in self.kp_pos),
            kd_pos=tuple(k * position for k in self.kd_pos),
            ki_pos=tuple(k * integral for k in self.ki_pos),
            integral_limit_m_s2=self.integral_limit_m_s2, tilt_max_rad=self.tilt_max_rad,
            kp_att=tuple(k * attitude for k in self.kp_att),
            kd_att=tuple(k * attitude for k in self.kd_att),
            rotor_feedback_gain=self.rotor_feedback_gain,
            mass_estimator_time_constant_s=self.mass_estimator_time_constant_s,
            mass_ratio_limits=self.mass_ratio_limits)


# More than 12 parameters by design: the public keyword-only API (issue 16 keeps it stable);
# every option is named at the call, none is positional beyond the first few.
@dataclass(frozen=True)
class ControllerLimits:
    """Overrides of the nominal vehicle's limits in :func:`controller_parameters` (None:
    the vehicle's own value).

    Attributes
    ----------
    f_min_n, f_max_n : float, optional
        Collective thrust limits [N].
    speed_squared_limits : (float, float), optional
        Limits of ω² in the allocation [rad²/s²] (default the squared rotor speed limits).
    max_torque_xy_nm, max_torque_z_nm : float, optional
        Torque limits [N·m].
    theta_max_rad : float, optional
        Tilt limit of the thesis controller [rad] (default ``THESIS_MAX_TILT_RAD``; the
        default controller takes its gains' ``tilt_max_rad``).
    """

    f_min_n: float | None = None
    f_max_n: float | None = None
    speed_squared_limits: tuple[float, float] | None = None
    max_torque_xy_nm: float | None = None
    max_torque_z_nm: float | None = None
    theta_max_rad: float | None = None


def controller_parameters(kind: int, gains, vehicle, *, limits: ControllerLimits | None = None,
                          quirks=None, yaw0_rad=0.0) -> np.ndarray:
    """Flat parameter vector (``C_*`` layout) of a controller for a nominal vehicle.

    The controller knows only the nominal vehicle (mass, inertia, mixer); payloads and
    parameter spreads live in the plant. ``limits`` overrides the vehicle's limits;
    ``quirks`` (a :class:`~copterlab.flight.simulate.ThesisQuirks`, None: all off) gives
    the controller's thesis switches ``integral_without_dt``, ``per_scalar_saturation``,
    ``finite_difference_attitude_rates`` and ``yaw_fixed_at_start``; ``yaw0_rad`` is the
    start yaw [rad] that the last one holds.
    """
    from copterlab.flight.vehicle import THESIS_MAX_TILT_RAD

    lim = ControllerLimits() if limits is None else limits
    c = np.zeros(N_CTRL_PARAMS)
    c[C_MASS] = vehicle.mass_kg
    c[C_G] = vehicle.gravity_m_s2
    c[C_JX], c[C_JY], c[C_JZ] = vehicle.inertia_kg_m2
    c[C_FMIN] = vehicle.min_thrust_n if lim.f_min_n is None else lim.f_min_n
    c[C_FMAX] = vehicle.max_thrust_n if lim.f_max_n is None else lim.f_max_n
    usq = lim.speed_squared_limits
    if usq is None:
        usq = (vehicle.rotor_speed_min_rad_s**2, vehicle.rotor_speed_max_rad_s**2)
    c[C_USQ_MIN], c[C_USQ_MAX] = usq
    c[C_KPX:C_KPZ + 1] = gains.kp_pos
    c[C_KDX:C_KDZ + 1] = gains.kd_pos
    c[C_KIX:C_KIZ + 1] = gains.ki_pos
    c[C_KPA_X:C_KPA_Z + 1] = gains.kp_att
    c[C_KDA_X:C_KDA_Z + 1] = gains.kd_att
    c[C_TAU_XY] = vehicle.max_torque_xy_nm if lim.max_torque_xy_nm is None else lim.max_torque_xy_nm
    c[C_TAU_Z] = vehicle.max_torque_z_nm if lim.max_torque_z_nm is None else lim.max_torque_z_nm
    c[C_TILT_MAX] = THESIS_MAX_TILT_RAD if lim.theta_max_rad is None else lim.theta_max_rad
    if kind == DEFAULT:
        c[C_TILT_MAX] = gains.tilt_max_rad
        c[C_I_LIMIT] = gains.integral_limit_m_s2
        c[C_ROTOR_FB] = gains.rotor_feedback_gain
        c[C_MASS_TAU] = gains.mass_estimator_time_constant_s
        c[C_MASS_RATIO_MIN], c[C_MASS_RATIO_MAX] = gains.mass_ratio_limits
    if quirks is not None:
        c[C_INTEGRAL_NO_DT] = float(quirks.integral_without_dt)
        c[C_PER_SCALAR_SAT] = float(quirks.per_scalar_saturation)
        c[C_FD_ATT_RATES] = float(quirks.finite_difference_attitude_rates)
        c[C_YAW_FIXED] = float(quirks.yaw_fixed_at_start)
    c[C_YAW0] = yaw0_rad
    return c


# ---------------------------------------------------------------------------- helpers


@numba.njit(cache=True)
def sat_gd(x, a):
    """Direction-guaranteed saturation of a scalar: x if |x| ≤ a else a·sign(x)."""
    if x > a:
        return a
    if x < -a:
        return -a
    return x


@numba.njit(cache=True, error_model="numpy")  # no zero-division check: vectorisable
def sat_gd3(x, y, z, ax, ay, az):
    """Vector sat_gd (eq 4.20 generalised to per-axis limits): κ·(x, y, z) with the largest
    κ ≤ 1 keeping |x| ≤ ax, |y| ≤ ay, |z| ≤ az (direction kept). Returns (x, y, z, cut)."""
    k = 1.0
    if abs(x) > ax:
        k = min(k, ax / abs(x))
    if abs(y) > ay:
        k = min(k, ay / abs(y))
    if abs(z) > az:
        k = min(k, az / abs(z))
    return k * x, k * y, k * z, k < 1.0


# ---------------------------------------------------------------------------- thesis


@numba.njit(cache=True)
def thesis_position_update(pos, vel, ref, cp, mem, dt):
    """Position PID, desired attitude and thrust of the thesis into ``mem`` (eqs 4.10,
    4.15, 4.17, 4.19).

    Parameters
    ----------
    pos, vel : ndarray (3,)
        Position [m] and velocity [m/s], Earth frame (z up).
    ref : ndarray (14,)
        Reference row (position, velocity, acceleration, jerk, yaw, yaw rate).
    cp : ndarray (N_CTRL_PARAMS,)
    mem : ndarray (N_CTRL_MEMORY,)
        Controller memory (updated).
    dt : float
        Controller period [s].
    """
    g = cp[C_G]
    m = cp[C_MASS]
    ac0 = 0.0
    ac1 = 0.0
    ac2 = 0.0
    for i in range(3):
        e = ref[i] - pos[i]
        mem[M_IX + i] += e if cp[C_INTEGRAL_NO_DT] != 0.0 else e * dt
        # eq 4.10: r̈_c = r̈_d + K_d·(ṙ_d − ṙ) + K_p·(r_d − r) + K_i·∫(r_d − r)
        a = (ref[6 + i] + cp[C_KDX + i] * (ref[3 + i] - vel[i]) + cp[C_KPX + i] * e
             + cp[C_KIX + i] * mem[M_IX + i])
        if i == 0:
            ac0 = a
        elif i == 1:
            ac1 = a
        else:
            ac2 = a
    psi_d = cp[C_YAW0] if cp[C_YAW_FIXED] != 0.0 else ref[12]
    sp = math.sin(psi_d)
    cps = math.cos(psi_d)
    phi_d = (ac0 * sp - ac1 * cps) / g  # eq 4.15 (desired attitude)
    theta_d = (ac0 * cps + ac1 * sp) / g
    tmax = cp[C_TILT_MAX]  # eq 4.17: saturated at θ_max (Table 25)
    clipped = False
    if cp[C_PER_SCALAR_SAT] != 0.0:
        if abs(phi_d) > tmax or abs(theta_d) > tmax:
            clipped = True
        phi_d = sat_gd(phi_d, tmax)
        theta_d = sat_gd(theta_d, tmax)
    else:
        phi_d, theta_d, _, clipped = sat_gd3(phi_d, theta_d, 0.0, tmax, tmax, 1.0)
    # thrust, eq 4.19: sat_gd around the middle of [f_min, f_max]
    mid = 0.5 * (cp[C_FMIN] + cp[C_FMAX])
    half = 0.5 * (cp[C_FMAX] - cp[C_FMIN])
    mem[M_F_D] = sat_gd(m * (g + ac2) - mid, half) + mid
    # commanded attitude rates
    if cp[C_FD_ATT_RATES] != 0.0:
        if mem[M_STARTED] != 0.0:
            mem[M_DPHI_D] = (phi_d - mem[M_PHI_D_PREV]) / dt
            mem[M_DTHETA_D] = (theta_d - mem[M_THETA_D_PREV]) / dt
            mem[M_DPSI_D] = (psi_d - mem[M_PSI_D_PREV]) / dt
        else:
            mem[M_DPHI_D] = 0.0
            mem[M_DTHETA_D] = 0.0
            mem[M_DPSI_D] = 0.0
    else:  # analytic: differentiate the attitude formula with the reference jerk
        if clipped:
            mem[M_DPHI_D] = 0.0
            mem[M_DTHETA_D] = 0.0
        else:
            jx, jy = ref[9], ref[10]
            mem[M_DPHI_D] = (jx * sp - jy * cps) / g
            mem[M_DTHETA_D] = (jx * cps + jy * sp) / g
        mem[M_DPSI_D] = 0.0 if cp[C_YAW_FIXED] != 0.0 else ref[13]
    mem[M_PHI_D] = phi_d
    mem[M_THETA_D] = theta_d
    mem[M_PSI_D] = psi_d
    mem[M_PHI_D_PREV] = phi_d
    mem[M_THETA_D_PREV] = theta_d
    mem[M_PSI_D_PREV] = psi_d
    mem[M_STARTED] = 1.0


@numba.njit(cache=True)
def thesis_attitude_update(euler, euler_rates, cp, mem):
    """Attitude PD with sat_gd (eqs 4.20, 4.21): torques into ``mem[M_TX:M_TZ+1]``.

    ``euler`` [rad] and ``euler_rates`` [rad/s] are the ZXY angles and their rates.
    """
    # eq 4.21: τ_d = sat_gd(k_p·(Θ_d − Θ) + k_d·(Θ̇_d − Θ̇), τ_max)
    tx = cp[C_KPA_X] * (mem[M_PHI_D] - euler[0]) + cp[C_KDA_X] * (mem[M_DPHI_D] - euler_rates[0])
    ty = (cp[C_KPA_Y] * (mem[M_THETA_D] - euler[1])
          + cp[C_KDA_Y] * (mem[M_DTHETA_D] - euler_rates[1]))
    e_psi = mem[M_PSI_D] - euler[2]
    e_psi = math.atan2(math.sin(e_psi), math.cos(e_psi))
    tz = cp[C_KPA_Z] * e_psi + cp[C_KDA_Z] * (mem[M_DPSI_D] - euler_rates[2])
    if cp[C_PER_SCALAR_SAT] != 0.0:
        tx = sat_gd(tx, cp[C_TAU_XY])
        ty = sat_gd(ty, cp[C_TAU_XY])
        tz = sat_gd(tz, cp[C_TAU_Z])
    else:
        tx, ty, tz, _ = sat_gd3(tx, ty, tz, cp[C_TAU_XY], cp[C_TAU_XY], cp[C_TAU_Z])
    mem[M_TX] = tx
    mem[M_TY] = ty
    mem[M_TZ] = tz


@numba.njit(cache=True, inline="always")
def thesis_allocation(inv, cp, mem, n, signed, w_cmd):
    """The thesis controller's allocation: ω_i·|ω_i| = (M⁻¹·u_c)_i (inverse of eq 4.25) of the
    commanded thrust and torques in ``mem``, clamped to the speed-squared limits, into the
    signed rotor speeds ``w_cmd`` (n,).

    ``signed`` (thesis quirk ``no_rotor_speed_limits``): no clamp; a negative ω² is kept
    (the program applied M·(M⁻¹·u_c): the signed ω² acts) and counted.

    Returns
    -------
    cut : bool
        A rotor was clamped to a limit.
    negative : float
        Rotors with a negative ω² (``signed`` only) [-].
    """
    f = mem[M_F_D]
    tx = mem[M_TX]
    ty = mem[M_TY]
    tz = mem[M_TZ]
    cut = False
    negative = 0.0
    for i in range(n):
        u = inv[i, 0] * f + inv[i, 1] * tx + inv[i, 2] * ty + inv[i, 3] * tz
        if signed:
            if u < 0.0:
                negative += 1.0
        elif u < cp[C_USQ_MIN]:
            u = cp[C_USQ_MIN]
            cut = True
        elif u > cp[C_USQ_MAX]:
            u = cp[C_USQ_MAX]
            cut = True
        w_cmd[i] = math.sqrt(u) if u >= 0.0 else -math.sqrt(-u)
    return cut, negative


# ---------------------------------------------------------------------------- default



@numba.njit(cache=True, inline="always")
def default_position_update(pos, vel, R, rotor, Mc, ref, cp, mem, dt, n):
    """Position loop of the default controller: R_d, ω_d and f_d into ``mem``.

    1. Hover-thrust adaptation: m̂ ← low-pass of f_meas/(specific force along b3), with
       f_meas = Σ c_T·ω_i² from the measured rotor speeds and the specific force from the
       velocity difference over the loop period (what an accelerometer measures).
    2. a_c = a_d + K_p·e + K_d·ė + K_i·∫e dt; F = m̂·(a_c + g·e3).
    3. Vector tilt limit: the horizontal part of F is scaled so that F stays within
       ``tilt_max`` of vertical (altitude first); |F| ≤ f_max keeps the vertical part first.
    4. Integral with dt and anti-windup: clamped to ±limit/k_i, and frozen on an axis whose
       command is saturated unless the error unwinds it.
    5. Collective f = F·b3 (tilt compensation: the thrust that gives the wanted vertical
       force at the present tilt), sat_gd to [f_min, f_max].
    6. R_d: b3_d = F/|F|, b1_d from ψ_d; ω_d from the reference jerk (ḃ3_d = q·b1 − p·b2).

    Parameters
    ----------
    pos, vel : ndarray (3,)
        Earth frame [m], [m/s].
    R : ndarray (3, 3)
        R_eb.
    rotor : ndarray (n,)
        Measured rotor speeds [rad/s].
    Mc : ndarray (4, n)
        The controller's mixer (nominal vehicle).
    ref : ndarray (14,)
        Reference row.
    cp, mem : controller parameters and memory.
    dt : float
        Position loop period [s].
    n : int
        Number of rotors.
    """
    psi_d = ref[12]
    tan_tilt = math.tan(cp[C_TILT_MAX])
    cos_psi = math.cos(psi_d)
    sin_psi = math.sin(psi_d)
    f_meas = 0.0
    for i in range(n):
        f_meas += Mc[0, i] * rotor[i] * rotor[i]
    (m_hat, ix, iy, iz, f, rd, wxd, wyd, wzd, sat, b2x, b2y, b1z, b2z,
     b3z) = position_core(
        (pos[0], pos[1], pos[2]), (vel[0], vel[1], vel[2]), (R[0, 2], R[1, 2], R[2, 2]),
        f_meas, (ref[0], ref[1], ref[2], ref[3], ref[4], ref[5], ref[6], ref[7], ref[8],
                 ref[9], ref[10], ref[11], ref[13]),
        (cp[C_G], cp[C_MASS], cp[C_MASS_TAU], cp[C_MASS_RATIO_MIN], cp[C_MASS_RATIO_MAX],
         cp[C_FMIN], cp[C_FMAX], cp[C_I_LIMIT]),
        (cp[C_KPX], cp[C_KPY], cp[C_KPZ], cp[C_KDX], cp[C_KDY], cp[C_KDZ], cp[C_KIX],
         cp[C_KIY], cp[C_KIZ]),
        (mem[M_STARTED], mem[M_MASS_HAT], mem[M_VX_PREV], mem[M_VY_PREV], mem[M_VZ_PREV],
         mem[M_IX], mem[M_IY], mem[M_IZ]), dt, tan_tilt, cos_psi, sin_psi)
    mem[M_MASS_HAT] = m_hat
    mem[M_VX_PREV] = vel[0]
    mem[M_VY_PREV] = vel[1]
    mem[M_VZ_PREV] = vel[2]
    mem[M_IX] = ix
    mem[M_IY] = iy
    mem[M_IZ] = iz
    mem[M_F_D] = f
    for i in range(9):
        mem[M_RD + i] = rd[i]
    mem[M_WX_D] = wxd
    mem[M_WY_D] = wyd
    mem[M_WZ_D] = wzd
    # commanded ZXY angles, for the record
    phi, theta, psi, _ = _euler_of(b2x, b2y, b1z, b2z, b3z)
    mem[M_PHI_D] = phi
    mem[M_THETA_D] = theta
    mem[M_PSI_D] = psi
    mem[M_SATURATED] = sat
    mem[M_STARTED] = 1.0


@numba.njit(cache=True, error_model="numpy", inline="always")
def position_core(pos, vel, r_b3, f_meas, ref, lim, gains, mem, dt, tan_tilt, cos_psi,
                  sin_psi):
    """The position loop of the default controller on scalars (steps 1-6 of
    :func:`default_position_update`), shared by the single kernel and the batched kernel,
    which runs it across vehicles (no zero-division check: vectorisable; IEEE results).

    Tuples: ``pos``, ``vel`` (Earth, [m], [m/s]); ``r_b3`` = third column of R_eb;
    ``f_meas`` = Σ c_T·ω_i² of the measured rotor speeds [N]; ``ref`` = reference row
    entries 0-11 and 13 (position, velocity, acceleration, jerk, yaw rate); ``lim`` = (g,
    m_nom, mass τ, mass ratio min, max, f_min, f_max, integral limit); ``gains`` = (k_p,
    k_d, k_i per axis); ``mem`` = (started, m̂, previous velocity (3), integral (3)).

    Returns (m̂, integral (3), f_d, R_d (9, row-major), ω_d (3), saturated (1.0/0.0),
    b2x, b2y, b1z, b2z, b3z of R_d for the commanded Euler angles).
    """
    g, m_nom, mass_tau, ratio_min, ratio_max, fmin, fmax, ilim = lim
    kpx, kpy, kpz, kdx, kdy, kdz, kix, kiy, kiz = gains
    started, m_hat, vxp, vyp, vzp, Ix, Iy, Iz = mem
    # 1. hover-thrust adaptation
    if started == 0.0:
        m_hat = m_nom
    elif mass_tau > 0.0:
        sf = ((vel[0] - vxp) / dt * r_b3[0] + (vel[1] - vyp) / dt * r_b3[1]
              + ((vel[2] - vzp) / dt + g) * r_b3[2])
        if sf > 0.3 * g:
            m_inst = min(max(f_meas / sf, ratio_min * m_nom), ratio_max * m_nom)
            k = dt / (mass_tau + dt)
            m_hat += k * (m_inst - m_hat)
    # 2. PID → thrust vector
    ex = ref[0] - pos[0]
    ey = ref[1] - pos[1]
    ez = ref[2] - pos[2]
    ax = ref[6] + kpx * ex + kdx * (ref[3] - vel[0]) + kix * Ix
    ay = ref[7] + kpy * ey + kdy * (ref[4] - vel[1]) + kiy * Iy
    az = ref[8] + kpz * ez + kdz * (ref[5] - vel[2]) + kiz * Iz
    Fx = m_hat * ax
    Fy = m_hat * ay
    Fz = m_hat * (az + g)
    # 3. limits: vertical force within [0.1·m̂g, f_max], then the tilt cone, then |F| ≤ f_max
    sat_z = False
    sat_xy = False
    fz_lo = 0.1 * m_hat * g
    if Fz < fz_lo:
        Fz = fz_lo
        sat_z = True
    elif Fz > fmax:
        Fz = fmax
        sat_z = True
    h = math.sqrt(Fx * Fx + Fy * Fy)
    hmax = Fz * tan_tilt
    hcap = math.sqrt(max(fmax * fmax - Fz * Fz, 0.0))
    if hcap < hmax:
        hmax = hcap
    if h > hmax:
        s = hmax / h
        Fx *= s
        Fy *= s
        sat_xy = True
    # 4. integral with dt and anti-windup
    Ix = _integral_step(Ix, ex, sat_xy, kix, ilim, dt)
    Iy = _integral_step(Iy, ey, sat_xy, kiy, ilim, dt)
    Iz = _integral_step(Iz, ez, sat_z, kiz, ilim, dt)
    # 5. collective thrust with tilt compensation
    f = Fx * r_b3[0] + Fy * r_b3[1] + Fz * r_b3[2]
    f = min(max(f, fmin), fmax)
    # 6. desired attitude
    Fn = math.sqrt(Fx * Fx + Fy * Fy + Fz * Fz)
    b3x = Fx / Fn
    b3y = Fy / Fn
    b3z = Fz / Fn
    c1x = cos_psi
    c1y = sin_psi
    # b2 = b3 × c1 / |…|, c1 = (cos ψ, sin ψ, 0)
    b2x = -b3z * c1y
    b2y = b3z * c1x
    b2z = b3x * c1y - b3y * c1x
    b2n = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
    b2x /= b2n
    b2y /= b2n
    b2z /= b2n
    b1x = b2y * b3z - b2z * b3y
    b1y = b2z * b3x - b2x * b3z
    b1z = b2x * b3y - b2y * b3x
    # ω_d from jerk feed-forward (dropped while the tilt limit is active)
    dFx = m_hat * ref[9]
    dFy = m_hat * ref[10]
    dFz = m_hat * ref[11]
    d = dFx * b3x + dFy * b3y + dFz * b3z
    hx = (dFx - d * b3x) / Fn
    hy = (dFy - d * b3y) / Fn
    hz = (dFz - d * b3z) / Fn
    limited = sat_xy or sat_z
    wxd = 0.0 if limited else -(hx * b2x + hy * b2y + hz * b2z)
    wyd = 0.0 if limited else hx * b1x + hy * b1y + hz * b1z
    wzd = ref[12] * b3z
    return (m_hat, Ix, Iy, Iz, f, (b1x, b2x, b3x, b1y, b2y, b3y, b1z, b2z, b3z), wxd, wyd,
            wzd, 1.0 if limited else 0.0, b2x, b2y, b1z, b2z, b3z)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _integral_step(I, e, sat, ki, lim, dt):
    """One axis of the position integral with dt and anti-windup: frozen while the axis's
    command is saturated unless the error unwinds it, clamped to ±lim/k_i."""
    if not sat or e * I < 0.0:
        I += e * dt
    if ki > 0.0:
        Imax = lim / ki
        I = min(max(I, -Imax), Imax)
    return I


# Scalar cores of the attitude loop, shared by :func:`default_attitude_update` and the batched
# kernel (which runs them in loops over vehicles; error_model="numpy" keeps those loops
# vectorisable and changes no result).


@numba.njit(cache=True, error_model="numpy", inline="always")
def attitude_torque(r, w, d, wd, J, kp, kd, tau_xy, tau_z):
    """Geometric attitude PD on SO(3) of the default controller, on scalars.

    e_R = ½·vee(R_dᵀR − RᵀR_d), e_ω = ω − RᵀR_d·ω_d, τ = J·(−K_p·e_R − K_d·e_ω) + ω × Jω,
    vector sat_gd at (τ_xy, τ_xy, τ_z). Tuples: ``r`` = R_eb (9, row-major), ``w`` = ω_b
    [rad/s], ``d`` = R_d (9, row-major), ``wd`` = ω_d [rad/s], ``J`` [kg·m²], ``kp``,
    ``kd`` per axis. Returns (τx, τy, τz) [N·m].
    """
    tx, ty, tz = attitude_torque_unsaturated(r, w, d, wd, J, kp, kd)
    tx, ty, tz, _ = sat_gd3(tx, ty, tz, tau_xy, tau_xy, tau_z)
    return tx, ty, tz


@numba.njit(cache=True, error_model="numpy", inline="always")
def attitude_torque_unsaturated(r, w, d, wd, J, kp, kd):
    """:func:`attitude_torque` before the vector sat_gd (which leaves τ unchanged, × 1.0,
    while |τx|, |τy| ≤ τ_xy and |τz| ≤ τ_z)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    d00, d01, d02, d10, d11, d12, d20, d21, d22 = d
    wx, wy, wz = w
    wdx, wdy, wdz = wd
    jx, jy, jz = J
    kpx, kpy, kpz = kp
    kdx, kdy, kdz = kd
    # A = R_dᵀ R
    a00 = d00 * r00 + d10 * r10 + d20 * r20
    a01 = d00 * r01 + d10 * r11 + d20 * r21
    a02 = d00 * r02 + d10 * r12 + d20 * r22
    a10 = d01 * r00 + d11 * r10 + d21 * r20
    a11 = d01 * r01 + d11 * r11 + d21 * r21
    a12 = d01 * r02 + d11 * r12 + d21 * r22
    a20 = d02 * r00 + d12 * r10 + d22 * r20
    a21 = d02 * r01 + d12 * r11 + d22 * r21
    a22 = d02 * r02 + d12 * r12 + d22 * r22
    erx = 0.5 * (a21 - a12)
    ery = 0.5 * (a02 - a20)
    erz = 0.5 * (a10 - a01)
    # ω_d expressed in the body frame: Aᵀ·ω_d
    ewx = wx - (a00 * wdx + a10 * wdy + a20 * wdz)
    ewy = wy - (a01 * wdx + a11 * wdy + a21 * wdz)
    ewz = wz - (a02 * wdx + a12 * wdy + a22 * wdz)
    tx = jx * (-kpx * erx - kdx * ewx) + (jz - jy) * wy * wz
    ty = jy * (-kpy * ery - kdy * ewy) + (jx - jz) * wz * wx
    tz = jz * (-kpz * erz - kdz * ewz) + (jy - jx) * wx * wy
    return tx, ty, tz


@numba.njit(cache=True, error_model="numpy")
def rotor_feedback(u, rotor, K, wmin, wmax):
    """Rotor-speed feedback of the default controller: ω_des = √u (u = allocated ω²),
    ω_cmd = ω_des + K·(ω_des − ω_meas), clipped to [wmin, wmax] [rad/s]."""
    wd = math.sqrt(u)
    c = wd + K * (wd - rotor)
    return min(max(c, wmin), wmax)


@numba.njit(cache=True)
def default_attitude_update(R, w, rotor, inv, cp, mem, n, w_cmd):
    """Attitude loop of the default controller: rotor speed commands into ``w_cmd`` (n,).

    Geometric PD on SO(3): e_R = ½·vee(R_dᵀR − RᵀR_d), e_ω = ω − RᵀR_d·ω_d,
    τ = J·(−K_p·e_R − K_d·e_ω) + ω × Jω, vector sat_gd at τ_max; priority allocation
    (roll/pitch, then thrust, then yaw); rotor-speed feedback
    ω_cmd = ω_des + K·(ω_des − ω_meas), clipped to the speed limits.

    Parameters
    ----------
    R : ndarray (3, 3)
        R_eb.
    w : ndarray (3,)
        ω_b [rad/s].
    rotor : ndarray (n,)
        Measured rotor speeds [rad/s].
    inv : ndarray (n, 4)
        The controller's M⁺.
    cp, mem : controller parameters and memory.
    n : int
    w_cmd : ndarray (n,)
        Output [rad/s].
    """
    r = M_RD
    tx, ty, tz = attitude_torque(
        (R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2], R[2, 0], R[2, 1], R[2, 2]),
        (w[0], w[1], w[2]),
        (mem[r + 0], mem[r + 1], mem[r + 2], mem[r + 3], mem[r + 4], mem[r + 5], mem[r + 6],
         mem[r + 7], mem[r + 8]), (mem[M_WX_D], mem[M_WY_D], mem[M_WZ_D]),
        (cp[C_JX], cp[C_JY], cp[C_JZ]), (cp[C_KPA_X], cp[C_KPA_Y], cp[C_KPA_Z]),
        (cp[C_KDA_X], cp[C_KDA_Y], cp[C_KDA_Z]), cp[C_TAU_XY], cp[C_TAU_Z])
    mem[M_TX] = tx
    mem[M_TY] = ty
    mem[M_TZ] = tz
    cut = nb_allocate_priority(inv, mem[M_F_D], tx, ty, tz, cp[C_USQ_MIN], cp[C_USQ_MAX], w_cmd)
    if cut:
        mem[M_SATURATED] = 1.0
    K = cp[C_ROTOR_FB]
    wmin = math.sqrt(cp[C_USQ_MIN])
    wmax = math.sqrt(cp[C_USQ_MAX])
    for i in range(n):
        w_cmd[i] = rotor_feedback(w_cmd[i], rotor[i], K, wmin, wmax)
