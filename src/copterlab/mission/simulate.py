"""The delivery mission loop: flight, payload release, wind and the battery, in one njit kernel.

Each plant step (1 kHz) of :func:`mission_kernel`:

1. position loop (100 Hz) and attitude loop (500 Hz) of the flight half's default controller
   (:mod:`copterlab.flight.controllers`, via :mod:`copterlab.mission.flight_adapter`); before
   each attitude update the controller's rotor-speed and thrust limits are set to the speed
   available at the present terminal voltage (the thrust limit n·c_T·ω_av² with the
   controller's nominal c_T: it does not know a measured rotor table, the plant does);
2. the plant: body drag half-step, the flight half's RK4 step (rigid body and rotor lag),
   body drag half-step (Strang splitting; the flight plant has no wind input, so drag is
   applied here). Drag (eq 3.32 with the frontal area S of eqs 3.10-3.11):
   F = −½·ρ·S·C_D(θ)·|v − w|·(v − w), θ the tilt of b3 from vertical, w the steady wind; the
   half step solves v̇ = −k·|v_a|·v_a exactly along v_a: v_a ← v_a/(1 + k·|v_a|·h);
3. the payload release (plant mass step at the planned time; the controller is not told and
   its hover-thrust estimator absorbs it);
4. the energy chain (:mod:`copterlab.mission.energy`): battery current, terminal voltage,
   charge (trapezoidal), energy at the terminals, the available rotor speed. The
   open-circuit voltage of the step is U_oc at the charge drawn before it (for the ESC
   throttle and the current); once the charge is updated, U_t = U_oc(SoC) − R_b·I_b (eq
   3.17) is taken at the new charge, so every recorded (I_b, U_t, Q) satisfies eq 3.17
   with the charge curve exactly (constant U_b: the two are the same);
5. the verdict checks: minimum charge, voltage cut-off or collapse, ground, tilt, tracking
   loss, non-finite state.

The reference acceleration carries a drag feed-forward: the design drag model at the
reference air velocity, so the controller asks for the tilt that steady flight needs.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass, field

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.mission import flight_adapter as F
from copterlab.mission.energy import (
    E_BMCF,
    E_CAP_C,
    E_CURVE,
    E_RB,
    E_UB,
    E_V_CUTOFF,
    START_ITERATIONS,
    STEP_ITERATIONS,
    EnergyParameters,
    available_speed,
    nb_drag_coefficient,
    nb_terminal_voltage,
    open_voltage,
    powertrain_state,
)
from copterlab.mission.plan import MissionPlan, MissionSpec, plan_mission
from copterlab.units import MAH, RPM, WATT_HOUR

MISSION_GAINS = F.DefaultGains(tilt_max_rad=math.radians(60.0), mass_ratio_limits=(0.1, 3.0))
"""Default-controller gains for missions: the flight default with a 60° vector tilt limit
(range-optimal cruise needs 40-45° of tilt with the thesis drag model) and a hover-thrust
estimate allowed down to 0.1 × the take-off mass (a released payload can be most of it)."""


THRUST_FRACTION = 0.8
"""Steady cruise may use at most this fraction of the full-throttle thrust [-]."""


class MissionStatus(enum.Enum):
    """How a mission ended."""

    COMPLETED = "completed"
    BATTERY_MIN_CHARGE = "battery_min_charge"
    VOLTAGE_CUTOFF = "voltage_cutoff"
    CRASHED_GROUND = "crashed_ground"
    TILT_LIMIT_EXCEEDED = "tilt_limit_exceeded"
    LOST_TRACK = "lost_track"
    DIVERGED = "diverged"
    NOT_AT_HOME = "not_at_home"


(ST_RUNNING, ST_BATTERY, ST_VOLTAGE, ST_GROUND, ST_TILT, ST_TRACK, ST_DIVERGED) = range(7)
_STATUS = {ST_RUNNING: MissionStatus.COMPLETED, ST_BATTERY: MissionStatus.BATTERY_MIN_CHARGE,
           ST_VOLTAGE: MissionStatus.VOLTAGE_CUTOFF, ST_GROUND: MissionStatus.CRASHED_GROUND,
           ST_TILT: MissionStatus.TILT_LIMIT_EXCEEDED, ST_TRACK: MissionStatus.LOST_TRACK,
           ST_DIVERGED: MissionStatus.DIVERGED}

# aero / mission option vector
(A_RHO, A_AREA, A_CD1, A_CD2, A_WX, A_WY, A_WZ, A_PAYLOAD, A_RELEASE_STEP, A_GROUND_Z,
 A_TILT_EXIT_COS, A_MAX_ERR, A_RELEASE_WINDOW_S) = range(13)
N_AERO = 13

# record layout (one row per position-loop update, plus the last state)
(R_T, R_X, R_Y, R_Z, R_XD, R_YD, R_ZD, R_VX, R_VY, R_VZ, R_IB, R_UT, R_Q, R_E, R_TILT,
 R_WAV, R_MASS, R_FCMD, R_MHAT, R_WMEAN) = range(20)
N_REC = 20

# summary layout
(S_MAX_ERR, S_MIN_UT, S_MAX_IB, S_MAX_SIGMA, S_SAT, S_REL_MAX_DZ, S_MAX_TILT, S_Q, S_E,
 S_MIN_WAV, S_T_EXIT, S_EXIT_X, S_EXIT_Y, S_EXIT_Z, S_MAX_ERR_CRUISE) = range(15)
N_SUMMARY = 15


@numba.njit(cache=True)
def _drag_half_step(s, h, m, aero):
    """Quadratic body drag over h [s], exact along the air velocity (module docstring)."""
    vax = s[3] - aero[A_WX]
    vay = s[4] - aero[A_WY]
    vaz = s[5] - aero[A_WZ]
    va = math.sqrt(vax * vax + vay * vay + vaz * vaz)
    if va == 0.0:
        return
    c = 1.0 - 2.0 * (s[7] * s[7] + s[8] * s[8])  # b3·e3 = cos(tilt)
    theta = math.acos(min(max(c, -1.0), 1.0))
    cd = nb_drag_coefficient(theta, aero[A_CD1], aero[A_CD2])
    k = 0.5 * aero[A_RHO] * aero[A_AREA] * cd / m
    f = 1.0 / (1.0 + k * va * h)
    s[3] = aero[A_WX] + vax * f
    s[4] = aero[A_WY] + vay * f
    s[5] = aero[A_WZ] + vaz * f


@numba.njit(cache=True, inline="always")
def _record_row(rec, row, t, s, ref_row, ib, ut, q, energy, tilt, w_av, pp, mem, n):
    """Write one row of the mission time series (columns R_*)."""
    rec[row, R_T] = t
    for i in range(3):
        rec[row, R_X + i] = s[i]
        rec[row, R_XD + i] = ref_row[i]
        rec[row, R_VX + i] = s[3 + i]
    rec[row, R_IB] = ib
    rec[row, R_UT] = ut
    rec[row, R_Q] = q
    rec[row, R_E] = energy
    rec[row, R_TILT] = tilt
    rec[row, R_WAV] = w_av
    rec[row, R_MASS] = pp[F.P_MASS]
    rec[row, R_FCMD] = mem[F.M_F_D]
    rec[row, R_MHAT] = mem[F.M_MASS_HAT]
    wm = 0.0
    for i in range(n):
        wm += s[F.N_BODY + i]
    rec[row, R_WMEAN] = wm / n


@numba.njit(cache=True)
def mission_kernel(s, pp, Mp, cp, Mc, inv, ref, dt, n_steps, pos_every, att_every, e, aero,
                   rec, summary):
    """Fly a mission; ``s`` (13 + n,) is advanced in place (module docstring).

    Parameters
    ----------
    s : ndarray (13 + n,)
        Flight state (:mod:`copterlab.flight.dynamics` layout, full model).
    pp : ndarray
        Plant parameters (``dynamics.P_*``); its mass is changed at the release.
    Mp, Mc, inv : ndarray
        Plant mixer, controller mixer and its inverse.
    cp : ndarray
        Default-controller parameters (its speed and thrust limits are updated here).
    ref : ndarray (J + 1, 14)
        Reference rows at the position-loop instants (drag feed-forward included).
    dt : float
        Plant step [s].
    n_steps, pos_every, att_every : int
    e : ndarray
        Energy parameters (``energy.E_*``).
    aero : ndarray (N_AERO,)
        Air density, area, drag fit, wind, payload, release step, exit limits.
    rec : ndarray (J + 2, N_REC)
        Time series (filled up to the returned row count).
    summary : ndarray (N_SUMMARY,)
        Zeroed by the caller.

    Returns
    -------
    status, steps, rows : int
    """
    n = Mp.shape[1]
    nst = s.shape[0]
    work = np.empty((5, nst))
    w_cmd = np.empty(n)
    rotor = np.empty(n)
    R = np.empty((3, 3))
    w = np.empty(3)
    pos = np.empty(3)
    vel = np.empty(3)
    mem = np.zeros(F.N_CTRL_MEMORY)
    c_t = Mc[0, 0]
    dt_pos = dt * pos_every
    usable = e[E_CAP_C] * (1.0 - e[E_BMCF])
    release_step = int(aero[A_RELEASE_STEP])
    release_end_step = release_step + int(aero[A_RELEASE_WINDOW_S] / dt)
    chain = np.empty((2, n))
    speeds = np.empty(n)
    for i in range(n):
        speeds[i] = s[F.N_BODY + i]
    u_open = open_voltage(0.0, e)
    ib, ut, shaft, smax = powertrain_state(speeds, n, e, u_open, u_open, chain,
                                           START_ITERATIONS)
    w_av = available_speed(ut, e)
    q = 0.0
    energy = 0.0
    summary[S_MIN_UT] = ut
    summary[S_MAX_IB] = ib
    summary[S_MIN_WAV] = w_av
    for i in range(n):
        w_cmd[i] = min(max(s[F.N_BODY + i], 0.0), w_av)
    status = ST_RUNNING
    row = 0
    j = 0
    for k in range(n_steps):
        t = k * dt
        if k == release_step:
            pp[F.P_MASS] -= aero[A_PAYLOAD]
        if k % pos_every == 0:
            j = k // pos_every
            for i in range(3):
                pos[i] = s[i]
                vel[i] = s[3 + i]
            F.measure_state(s, R, w)
            for i in range(n):
                rotor[i] = s[F.N_BODY + i]
            F.default_position_update(pos, vel, R, rotor, Mc, ref[j], cp, mem, dt_pos, n)
            err = math.sqrt((ref[j, 0] - s[0]) ** 2 + (ref[j, 1] - s[1]) ** 2
                            + (ref[j, 2] - s[2]) ** 2)
            summary[S_MAX_ERR] = max(summary[S_MAX_ERR], err)
            if k > release_step and k <= release_end_step:
                summary[S_REL_MAX_DZ] = max(summary[S_REL_MAX_DZ], abs(ref[j, 2] - s[2]))
            c = 1.0 - 2.0 * (s[7] * s[7] + s[8] * s[8])
            _record_row(rec, row, t, s, ref[j], ib, ut, q, energy,
                        math.acos(min(max(c, -1.0), 1.0)), w_av, pp, mem, n)
            row += 1
        if k % att_every == 0:
            w_av = available_speed(ut, e) if ut > 0.0 else 0.0
            F.measure_state(s, R, w)
            for i in range(n):
                rotor[i] = s[F.N_BODY + i]
            summary[S_MIN_WAV] = min(summary[S_MIN_WAV], w_av)
            cp[F.C_USQ_MAX] = w_av * w_av
            cp[F.C_FMAX] = n * c_t * w_av * w_av
            mem[F.M_SATURATED] = 0.0
            F.default_attitude_update(R, w, rotor, inv, cp, mem, n, w_cmd)
            if mem[F.M_SATURATED] != 0.0:
                summary[S_SAT] += 1.0
            for i in range(n):
                w_cmd[i] = min(max(w_cmd[i], 0.0), w_av)
        # plant: drag, rigid body + rotors, drag (Strang splitting)
        m = pp[F.P_MASS]
        _drag_half_step(s, 0.5 * dt, m, aero)
        F.plant_step(s, w_cmd, pp, Mp, n, dt, work)
        _drag_half_step(s, 0.5 * dt, m, aero)
        # energy
        for i in range(n):
            speeds[i] = s[F.N_BODY + i]
        ib_new, ut_new, shaft, smax = powertrain_state(speeds, n, e, u_open, ut, chain,
                                                        STEP_ITERATIONS)
        q += 0.5 * (ib + ib_new) * dt
        if e[E_CURVE] != 0.0:  # eq 3.17 at the charge after the step (and the next step's)
            u_open = open_voltage(q, e)
            ut_new = nb_terminal_voltage(u_open, ib_new, e[E_RB])
        energy += 0.5 * (ib * ut + ib_new * ut_new) * dt
        ib = ib_new
        ut = ut_new
        summary[S_MIN_UT] = min(summary[S_MIN_UT], ut)
        summary[S_MAX_IB] = max(summary[S_MAX_IB], ib)
        summary[S_MAX_SIGMA] = max(summary[S_MAX_SIGMA], smax)
        # checks
        finite = True
        for i in range(nst):
            if not math.isfinite(s[i]):
                finite = False
        c = 1.0 - 2.0 * (s[7] * s[7] + s[8] * s[8]) if finite else 1.0
        if finite:
            summary[S_MAX_TILT] = max(summary[S_MAX_TILT], math.acos(min(max(c, -1.0), 1.0)))
        jr = min((k + 1) // pos_every, ref.shape[0] - 1)
        if not finite:
            status = ST_DIVERGED
        elif q >= usable:
            status = ST_BATTERY
        elif ut <= e[E_V_CUTOFF] or ut <= 1e-3 * e[E_UB]:
            status = ST_VOLTAGE
        elif s[2] < aero[A_GROUND_Z]:
            status = ST_GROUND
        elif c < aero[A_TILT_EXIT_COS]:
            status = ST_TILT
        else:
            d2 = 0.0
            for i in range(3):
                d2 += (s[i] - ref[jr, i]) ** 2
            if d2 > aero[A_MAX_ERR] ** 2:
                status = ST_TRACK
        if status != ST_RUNNING:
            summary[S_T_EXIT] = (k + 1) * dt
            break
    steps = k + 1 if status != ST_RUNNING else n_steps
    if status == ST_RUNNING:
        summary[S_T_EXIT] = n_steps * dt
    summary[S_Q] = q
    summary[S_E] = energy
    summary[S_EXIT_X] = s[0]
    summary[S_EXIT_Y] = s[1]
    summary[S_EXIT_Z] = s[2]
    # last row: the final state
    _record_row(rec, row, summary[S_T_EXIT], s, ref[min(steps // pos_every, ref.shape[0] - 1)],
                ib, ut, q, energy, 0.0, w_av, pp, mem, n)
    row += 1
    return status, steps, row


# --------------------------------------------------------------------------- set-up


def drag_feedforward(ref, times_s, mass_before_kg, mass_after_kg, release_time_s, build,
                     wind_e, iterations: int = 4) -> np.ndarray:
    """Reference rows with the drag acceleration the vehicle must add (copy).

    a_ff = a_ref + ½·ρ·S·C_D(θ)·|v_a|·v_a/m with v_a = v_ref − w and θ the tilt of the
    resulting thrust direction a_ff + g·e3 (fixed point, ``iterations`` passes).
    """
    from copterlab.physics.drag import drag_coefficient

    o = build.options
    dc = o.drag_constants
    out = np.array(ref, dtype=np.float64, copy=True)
    m = np.where(times_s < release_time_s, mass_before_kg, mass_after_kg)[:, None]
    va = ref[:, 3:6] - np.asarray(wind_e, dtype=float)[None, :]
    speed = np.linalg.norm(va, axis=1, keepdims=True)
    acc = ref[:, 6:9].copy()
    g = o.gravity_m_s2
    a = acc.copy()
    for _ in range(iterations):
        horizontal = np.linalg.norm(a[:, 0:2], axis=1)
        theta = np.arctan2(horizontal, np.maximum(a[:, 2] + g, 1e-6))
        k = 0.5 * build.air_density_kg_m3 * build.frontal_area_m2 * drag_coefficient(
            theta, dc.level, dc.tilted)[:, None] / m
        a = acc + k * speed * va
    out[:, 6:9] = a
    return np.ascontiguousarray(out)


def cruise_tilt_limit(build, mass_kg: float, max_tilt_rad: float,
                      thrust_fraction: float = THRUST_FRACTION) -> float:
    """Largest steady cruise tilt [rad]: ``max_tilt`` and the tilt at which the collective
    thrust m·g/cos θ reaches ``thrust_fraction`` of the full-throttle thrust n·T_max (the rest
    is kept for control); 0 when even hover needs more than that fraction."""
    v = build.vehicle
    ratio = mass_kg * v.gravity_m_s2 / (thrust_fraction * v.max_thrust_n)
    if ratio >= 1.0:
        return 0.0
    return min(max_tilt_rad, math.acos(ratio))


def cruise_speed_for_leg(build, mass_kg: float, direction_e, wind_e, wanted_m_s: float,
                         max_tilt_rad: float) -> float:
    """The largest ground speed ≤ ``wanted`` along a horizontal direction whose steady tilt in
    the wind stays within :func:`cruise_tilt_limit` (bisection on the speed; 0.5 m/s at
    least) [m/s]."""
    from copterlab.mission.radius import steady_tilt

    u = np.asarray(direction_e, dtype=float)
    u = u / np.linalg.norm(u)
    w = np.asarray(wind_e, dtype=float)
    limit = cruise_tilt_limit(build, mass_kg, max_tilt_rad)

    def tilt(v):
        va = v * np.array([u[0], u[1], 0.0]) - w
        return steady_tilt(build, mass_kg, float(np.linalg.norm(va)))

    if tilt(wanted_m_s) <= limit:
        return float(wanted_m_s)
    lo, hi = 0.0, float(wanted_m_s)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if tilt(mid) <= limit:
            lo = mid
        else:
            hi = mid
    return max(lo, 0.5)


def mission_plan_for_build(build, spec: MissionSpec) -> MissionPlan:
    """Plan ``spec`` for a build: cruise speeds from the design model when not given.

    A payload above what the build can lift is refused first
    (:func:`copterlab.mission.radius.check_payload`)."""
    from copterlab.mission.radius import check_payload, static_leg

    check_payload(build, spec.payload_kg)

    path = spec.horizontal_path_e
    first = path[1] - path[0]
    last_back = path[-2] - path[-1]
    tilt = math.radians(spec.max_cruise_tilt_deg)
    if spec.cruise_speed_m_s is None:
        v_out = static_leg(build, build.mass_kg + spec.payload_kg).speed_m_s
        v_back = static_leg(build, build.mass_kg).speed_m_s
    else:
        v_out = v_back = float(spec.cruise_speed_m_s)
    if np.linalg.norm(first) > 0:
        v_out = cruise_speed_for_leg(build, build.mass_kg + spec.payload_kg, first,
                                     spec.wind_e, v_out, tilt)
    if np.linalg.norm(last_back) > 0:
        v_back = cruise_speed_for_leg(build, build.mass_kg, last_back, spec.wind_e, v_back,
                                      tilt)
    return plan_mission(spec, v_out, v_back)


# --------------------------------------------------------------------------- result


@dataclass(frozen=True, eq=False)
class MissionResult:
    """A simulated delivery mission.

    Time series at the position-loop instants (100 Hz) plus the last state.

    Attributes
    ----------
    time_s : ndarray (T,)
    position_e, reference_position_e, velocity_e : ndarray (T, 3)
        Earth frame ENU, z up [m], [m], [m/s].
    battery_current_a, terminal_voltage_v : ndarray (T,)
        I_b [A], U_t [V].
    charge_used_mah, energy_wh : ndarray (T,)
        Cumulative charge [mAh] and energy at the battery terminals [Wh].
    state_of_charge : ndarray (T,)
        1 − charge used/C_b [-].
    tilt_rad, available_speed_rad_s, mass_kg, thrust_command_n, mass_estimate_kg,
    mean_rotor_speed_rad_s : ndarray (T,)
    status : MissionStatus
    completed : bool
    reason : str
        One sentence, e.g. "battery reached minimum charge at 412.0 s, 380 m from home
        (cruise_back)".
    flight_time_s : float
        Time flown until the verdict [s].
    energy_total_wh, charge_total_mah : float
    reserve_fraction : float
        Usable charge left: 1 − used/((1 − BMCF)·C_b) [-] (0 when the limit was hit).
    min_voltage_v, max_current_a, max_throttle : float
    max_tracking_error_m : float
        Largest |r_d − r| at the position-loop instants [m].
    release_max_altitude_error_m : float
        Largest |z_d − z| from the release to the end of the hold [m].
    max_tilt_rad : float
    min_available_speed_rad_s : float
    time_to_min_charge_s : float or None
        When the minimum charge was reached, else None.
    reserve_hover_time_s : float
        Remaining usable charge over the empty vehicle's design hover current [s].
    exit_position_e : ndarray (3,)
    distance_from_home_m : float
        Horizontal distance from home at the verdict [m].
    phase : str
        Mission phase at the verdict.
    saturation_events : int
    plan : MissionPlan
    build_label : str
    sim_time_s : float
        Wall-clock time of the kernel [s].
    steps : int
    min_charge_fraction : float
        BMCF of the battery [-].
    open_circuit_voltage_v : float or None
        Nominal U_b of the battery [V] (the charge curve's mean over the usable charge).
    open_circuit_series_v : ndarray (T,) or None
        Open-circuit voltage U_oc(SoC) at each sample [V] (U_b throughout with the
        constant model); U_t = U_oc − R_b·I_b.
    voltage_curve : bool
        Whether U_oc fell with the charge (False: the thesis's constant U_b).
    """

    time_s: np.ndarray
    position_e: np.ndarray
    reference_position_e: np.ndarray
    velocity_e: np.ndarray
    battery_current_a: np.ndarray
    terminal_voltage_v: np.ndarray
    charge_used_mah: np.ndarray
    energy_wh: np.ndarray
    state_of_charge: np.ndarray
    tilt_rad: np.ndarray
    available_speed_rad_s: np.ndarray
    mass_kg: np.ndarray
    thrust_command_n: np.ndarray
    mass_estimate_kg: np.ndarray
    mean_rotor_speed_rad_s: np.ndarray
    status: MissionStatus
    reason: str
    flight_time_s: float
    energy_total_wh: float
    charge_total_mah: float
    reserve_fraction: float
    min_voltage_v: float
    max_current_a: float
    max_throttle: float
    max_tracking_error_m: float
    release_max_altitude_error_m: float
    max_tilt_rad: float
    min_available_speed_rad_s: float
    time_to_min_charge_s: float | None
    reserve_hover_time_s: float
    exit_position_e: np.ndarray
    distance_from_home_m: float
    phase: str
    saturation_events: int
    plan: MissionPlan = field(repr=False)
    build_label: str = ""
    sim_time_s: float = 0.0
    steps: int = 0
    min_charge_fraction: float = 0.2
    open_circuit_voltage_v: float | None = None
    open_circuit_series_v: np.ndarray | None = None
    voltage_curve: bool = False

    @property
    def completed(self) -> bool:
        return self.status is MissionStatus.COMPLETED

    @property
    def predicted_time_to_min_charge_s(self) -> float:
        """When the minimum charge is (or would be) reached: the time it was reached, else
        the flight time plus the hover time left on the usable charge [s]."""
        if self.time_to_min_charge_s is not None:
            return float(self.time_to_min_charge_s)
        return float(self.flight_time_s + self.reserve_hover_time_s)

    def to_dict(self) -> dict:
        """The ``copterlab mission --json`` document (the eight issue keys first)."""
        return {
            "completed": bool(self.completed),
            "reason": self.reason,
            "flight_time_s": float(self.flight_time_s),
            "energy_wh": float(self.energy_total_wh),
            "charge_used_mah": float(self.charge_total_mah),
            "reserve_fraction": float(self.reserve_fraction),
            "min_voltage_v": float(self.min_voltage_v),
            "max_tracking_error_m": float(self.max_tracking_error_m),
            "status": self.status.value,
            "phase": self.phase,
            "distance_from_home_m": float(self.distance_from_home_m),
            "time_to_min_charge_s": (None if self.time_to_min_charge_s is None
                                     else float(self.time_to_min_charge_s)),
            "reserve_hover_time_s": float(self.reserve_hover_time_s),
            "predicted_time_to_min_charge_s": float(self.predicted_time_to_min_charge_s),
            "max_current_a": float(self.max_current_a),
            "max_throttle": float(self.max_throttle),
            "release_max_altitude_error_m": float(self.release_max_altitude_error_m),
            "max_tilt_deg": float(math.degrees(self.max_tilt_rad)),
            "min_available_speed_rpm": float(self.min_available_speed_rad_s / RPM),
            "planned_duration_s": float(self.plan.duration_s),
            "cruise_speed_out_m_s": float(self.plan.cruise_speed_out_m_s),
            "cruise_speed_back_m_s": float(self.plan.cruise_speed_back_m_s),
            "payload_kg": float(self.plan.spec.payload_kg),
            "distance_m": float(self.plan.spec.path_length_m),
            "wind_e_m_s": list(self.plan.spec.wind_e),
            "build": self.build_label,
            "phases": self.phase_summary(),
            "steps": int(self.steps),
            "sim_time_s": float(self.sim_time_s),
        }

    def to_dataframe(self):
        """One row per sample, units in the column names."""
        import pandas as pd

        cols = {"time_s": self.time_s}
        for i, a in enumerate("xyz"):
            cols[f"{a}_m"] = self.position_e[:, i]
            cols[f"{a}_ref_m"] = self.reference_position_e[:, i]
            cols[f"v{a}_m_s"] = self.velocity_e[:, i]
        cols.update(battery_current_a=self.battery_current_a,
                    terminal_voltage_v=self.terminal_voltage_v,
                    open_circuit_voltage_v=self.open_circuit_series_v,
                    charge_used_mah=self.charge_used_mah, energy_wh=self.energy_wh,
                    state_of_charge=self.state_of_charge, tilt_rad=self.tilt_rad,
                    available_speed_rad_s=self.available_speed_rad_s, mass_kg=self.mass_kg,
                    thrust_command_n=self.thrust_command_n,
                    mass_estimate_kg=self.mass_estimate_kg,
                    mean_rotor_speed_rad_s=self.mean_rotor_speed_rad_s)
        return pd.DataFrame(cols)

    def phase_summary(self) -> list[dict]:
        """Per phase flown (up to the verdict): ``name``, ``start_s``, ``end_s``,
        ``energy_wh``, ``charge_mah`` and ``mean_current_a`` (from the 100 Hz series, linear
        interpolation at the phase limits)."""
        out = []
        for p in self.plan.phases:
            if p.start_s >= self.flight_time_s:
                break
            end = min(p.end_s, self.flight_time_s)
            e = np.interp([p.start_s, end], self.time_s, self.energy_wh)
            q = np.interp([p.start_s, end], self.time_s, self.charge_used_mah)
            dur = end - p.start_s
            out.append({"name": p.name, "start_s": float(p.start_s), "end_s": float(end),
                        "energy_wh": float(e[1] - e[0]), "charge_mah": float(q[1] - q[0]),
                        "mean_current_a": float((q[1] - q[0]) * MAH / dur) if dur > 0 else 0.0})
        return out

    def plot(self, directory, prefix: str = "mission"):
        """Write the mission figures as PNGs into ``directory``; returns the paths."""
        from copterlab.report.mission_plots import plot_mission

        return plot_mission(self, directory, prefix=prefix)


def simulate_mission(build, spec: MissionSpec | None = None, *, plan: MissionPlan | None = None,
                     gains=None, plant_rate_hz: float = 1000.0, attitude_rate_hz: float = 500.0,
                     position_rate_hz: float = 100.0, energy: EnergyParameters | None = None,
                     drag_feedforward_on: bool = True, max_tracking_error_m: float = 50.0,
                     tilt_exit_deg: float = 80.0, ground_z_m: float = -1.0,
                     landing_tolerance_m: float = 1.0, release_window_s: float | None = None,
                     extra_time_s: float = 0.0) -> MissionResult:
    """Fly a delivery mission with a build (module docstring).

    Parameters
    ----------
    build : BuildVehicle
        From :func:`copterlab.mission.vehicle_from_build.vehicle_from_build`.
    spec : MissionSpec, optional
        Default ``MissionSpec()`` (1 kg to 1 km due north).
    plan : MissionPlan, optional
        A ready plan (overrides ``spec``); else :func:`mission_plan_for_build`.
    gains : DefaultGains, optional
        Default :data:`MISSION_GAINS`.
    plant_rate_hz, attitude_rate_hz, position_rate_hz : float
        1000, 500, 100 Hz.
    energy : EnergyParameters, optional
        Default from the build.
    drag_feedforward_on : bool
        Add the drag model's acceleration to the reference (module docstring).
    max_tracking_error_m, tilt_exit_deg, ground_z_m : float
        Exit limits: tracking error [m], tilt [deg], altitude below which the vehicle has
        hit the ground (no contact model; the landing is flown to z = 0) [m].
    landing_tolerance_m : float
        A completed mission ends within this distance of home, z = 0 [m].
    release_window_s : float, optional
        Window after the release for the altitude-error figure (default: rest of the hold).
    extra_time_s : float
        Hover this long after the plan (e.g. a hover-endurance run) [s].

    Returns
    -------
    MissionResult
    """
    if plan is None:
        spec = MissionSpec() if spec is None else spec
        plan = mission_plan_for_build(build, spec)
    spec = plan.spec
    gains = MISSION_GAINS if gains is None else gains
    energy = EnergyParameters.from_build(build) if energy is None else energy
    vehicle = build.vehicle
    loaded = vehicle.with_payload(spec.payload_kg)
    n = vehicle.n_rotors
    pos_every = int(round(plant_rate_hz / position_rate_hz))
    att_every = int(round(plant_rate_hz / attitude_rate_hz))
    if (abs(pos_every * position_rate_hz - plant_rate_hz) > 1e-6 or
            abs(att_every * attitude_rate_hz - plant_rate_hz) > 1e-6 or pos_every % att_every):
        raise CopterlabError("controller rates must divide the plant rate, and the attitude "
                             "rate must be a multiple of the position rate")
    dt = 1.0 / plant_rate_hz
    duration = plan.duration_s + float(extra_time_s)
    # memory bound for very long plans: no flight can average less than half the empty
    # vehicle's hover current, so the battery ends it before usable/(½·I_hover)
    duration = min(duration, energy.usable_charge_c / (0.5 * build.hover_current_a) + 10.0)
    n_pos = int(math.ceil(duration * position_rate_hz - 1e-9))
    n_steps = n_pos * pos_every
    ref = F.reference_table(plan.trajectory, 0.0, pos_every * dt, n_pos + 1)
    times = pos_every * dt * np.arange(n_pos + 1)
    if drag_feedforward_on:
        after = vehicle.mass_kg if math.isfinite(plan.release_time_s) else loaded.mass_kg
        ref = drag_feedforward(ref, times, loaded.mass_kg, after, plan.release_time_s,
                               build, spec.wind_e)
    # the plant carries the rotor table (if any) as ratios to the nominal mixer; the
    # controller knows only the nominal constants (the table at the design hover speed)
    pp = F.plant_parameters(loaded)
    Mp = np.ascontiguousarray(vehicle.mixer.matrix)
    mixer = loaded.mixer
    cp = F.controller_parameters(F.DEFAULT, gains, loaded.nominal())
    s = np.zeros(F.N_BODY + n)
    s[0:3] = ref[0, 0:3]
    s[6] = 1.0
    s[F.N_BODY:] = loaded.hover_rotor_speed_rad_s
    o = build.options
    aero = np.zeros(N_AERO)
    aero[A_RHO] = build.air_density_kg_m3
    aero[A_AREA] = build.frontal_area_m2
    aero[A_CD1] = o.drag_constants.level
    aero[A_CD2] = o.drag_constants.tilted
    aero[A_WX:A_WZ + 1] = spec.wind_e
    aero[A_PAYLOAD] = spec.payload_kg
    aero[A_RELEASE_STEP] = (round(plan.release_time_s / dt)
                            if spec.payload_kg > 0 and math.isfinite(plan.release_time_s)
                            else n_steps + 10)
    aero[A_GROUND_Z] = ground_z_m
    aero[A_TILT_EXIT_COS] = math.cos(math.radians(tilt_exit_deg))
    aero[A_MAX_ERR] = max_tracking_error_m
    aero[A_RELEASE_WINDOW_S] = (spec.hold_s - spec.release_delay_s if release_window_s is None
                                else release_window_s)
    rec = np.zeros((n_pos + 2, N_REC))
    summary = np.zeros(N_SUMMARY)
    e = energy.vector()
    t0 = time.perf_counter()
    status, steps, rows = mission_kernel(
        s, pp, Mp, cp, np.ascontiguousarray(mixer.matrix), np.ascontiguousarray(mixer.inverse),
        ref, dt, n_steps, pos_every, att_every, e, aero, rec, summary)
    wall = time.perf_counter() - t0
    return _wrap(build, plan, energy, rec[:rows], summary, int(status), int(steps), wall,
                 landing_tolerance_m)


def _wrap(build, plan, energy, rec, summary, status, steps, wall, tol) -> MissionResult:
    q = float(summary[S_Q])
    usable = energy.usable_charge_c
    exit_pos = summary[S_EXIT_X:S_EXIT_Z + 1].copy()
    t_exit = float(summary[S_T_EXIT])
    home_dist = float(math.hypot(exit_pos[0], exit_pos[1]))
    phase = plan.phase_at(t_exit)
    st = _STATUS[status]
    if st is MissionStatus.COMPLETED:
        end = np.asarray(plan.trajectory.sample(plan.trajectory.end_time_s).position_e)
        miss = float(np.linalg.norm(exit_pos - end))
        at_home = bool(np.linalg.norm(end) < 1e-9)
        if miss > tol:
            st = MissionStatus.NOT_AT_HOME
            reason = (f"the plan ended at {t_exit:.1f} s with the vehicle {miss:.1f} m from its "
                      f"end point (tolerance {tol:g} m)")
        elif at_home:
            reason = f"landed at home at {t_exit:.1f} s"
        else:
            reason = f"reached the end of the plan at {t_exit:.1f} s"
    else:
        where = f"at {t_exit:.1f} s, {home_dist:.0f} m from home ({phase})"
        reason = {
            MissionStatus.BATTERY_MIN_CHARGE: f"battery reached minimum charge {where}",
            MissionStatus.VOLTAGE_CUTOFF: (f"battery voltage fell to {summary[S_MIN_UT]:.2f} V "
                                           f"{where}"),
            MissionStatus.CRASHED_GROUND: f"hit the ground {where}",
            MissionStatus.TILT_LIMIT_EXCEEDED: f"lost control (tilt limit) {where}",
            MissionStatus.LOST_TRACK: f"lost track of the reference {where}",
            MissionStatus.DIVERGED: f"the simulation diverged {where}",
        }[st]
    if st in (MissionStatus.CRASHED_GROUND, MissionStatus.LOST_TRACK,
              MissionStatus.TILT_LIMIT_EXCEEDED):
        from copterlab.mission.energy import sagged_full_throttle

        try:
            sag = sagged_full_throttle(energy, build.rotors)
        except CopterlabError:
            sag = None
        g = build.vehicle.gravity_m_s2
        if sag is not None and (build.mass_kg + plan.spec.payload_kg) * g >= (
                build.rotors * sag.thrust_per_rotor_n):
            reason += (f"; the loaded vehicle is heavier than the "
                       f"{sag.payload_kg(build.rotors, build.mass_kg, g):.2f} kg payload that "
                       f"full throttle lifts with the battery's voltage sag")
    reserve = max(0.0, 1.0 - q / usable)
    cap = energy.capacity_c
    hover_i = build.hover_current_a
    return MissionResult(
        time_s=rec[:, R_T].copy(), position_e=rec[:, R_X:R_Z + 1].copy(),
        reference_position_e=rec[:, R_XD:R_ZD + 1].copy(),
        velocity_e=rec[:, R_VX:R_VZ + 1].copy(), battery_current_a=rec[:, R_IB].copy(),
        terminal_voltage_v=rec[:, R_UT].copy(), charge_used_mah=rec[:, R_Q] / MAH,
        energy_wh=rec[:, R_E] / WATT_HOUR, state_of_charge=1.0 - rec[:, R_Q] / cap,
        tilt_rad=rec[:, R_TILT].copy(), available_speed_rad_s=rec[:, R_WAV].copy(),
        mass_kg=rec[:, R_MASS].copy(), thrust_command_n=rec[:, R_FCMD].copy(),
        mass_estimate_kg=rec[:, R_MHAT].copy(), mean_rotor_speed_rad_s=rec[:, R_WMEAN].copy(),
        status=st, reason=reason, flight_time_s=t_exit,
        energy_total_wh=float(summary[S_E]) / WATT_HOUR, charge_total_mah=q / MAH,
        reserve_fraction=reserve, min_voltage_v=float(summary[S_MIN_UT]),
        max_current_a=float(summary[S_MAX_IB]), max_throttle=float(summary[S_MAX_SIGMA]),
        max_tracking_error_m=float(summary[S_MAX_ERR]),
        release_max_altitude_error_m=float(summary[S_REL_MAX_DZ]),
        max_tilt_rad=float(summary[S_MAX_TILT]),
        min_available_speed_rad_s=float(summary[S_MIN_WAV]),
        time_to_min_charge_s=t_exit if st is MissionStatus.BATTERY_MIN_CHARGE else None,
        reserve_hover_time_s=max(0.0, usable - q) / hover_i,
        exit_position_e=exit_pos, distance_from_home_m=home_dist, phase=phase,
        saturation_events=int(summary[S_SAT]), plan=plan, build_label=build.label,
        sim_time_s=wall, steps=steps, min_charge_fraction=energy.min_charge_fraction,
        open_circuit_voltage_v=float(energy.battery_voltage_v),
        open_circuit_series_v=np.asarray(energy.open_circuit_voltage_at(rec[:, R_Q]),
                                         dtype=np.float64).reshape(-1),
        voltage_curve=bool(energy.voltage_curve))
