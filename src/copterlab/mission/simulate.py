"""The delivery mission loop: flight, payload release, wind and the battery, in one njit kernel.

Each plant step (1 kHz) of :func:`mission_kernel`:

1. position loop (100 Hz) and attitude loop (500 Hz) of the flight half's default controller
   (:mod:`copterlab.flight.controllers`, via :mod:`copterlab.mission.flight_adapter`); before
   each attitude update the controller's rotor-speed and thrust limits are set to the speed
   available at the present terminal voltage (the thrust limit n·c_T·ω_av² with the
   controller's nominal c_T: it does not know a measured rotor table, the plant does);
2. the plant: body drag half-step, the flight half's RK4 step (rigid body and rotor lag),
   body drag half-step (Strang splitting; the flight plant has no wind input, so drag is
   applied here). Drag (eq 3.32 with the frontal area S of eqs 3.10, 3.11):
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
from collections import namedtuple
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


_STATUS = {F.STATUS.RUNNING: MissionStatus.COMPLETED,
           F.STATUS.BATTERY: MissionStatus.BATTERY_MIN_CHARGE,
           F.STATUS.VOLTAGE: MissionStatus.VOLTAGE_CUTOFF,
           F.STATUS.GROUND: MissionStatus.CRASHED_GROUND,
           F.STATUS.TILT: MissionStatus.TILT_LIMIT_EXCEEDED,
           F.STATUS.LOST_TRACK: MissionStatus.LOST_TRACK,
           F.STATUS.DIVERGED: MissionStatus.DIVERGED}
"""MissionStatus of a kernel status code (the one declaration ``flight.layout.STATUS``)."""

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


@numba.njit(cache=True, inline="always")
def _tilt_rad(s):
    """Tilt of b3 from vertical [rad] of a full-model state."""
    return math.acos(min(max(F.tilt_cos(s[7], s[8]), -1.0), 1.0))


@numba.njit(cache=True)
def _drag_half_step(s, h, m, aero):
    """Quadratic body drag over h [s], exact along the air velocity (module docstring)."""
    vax = s[3] - aero[A_WX]
    vay = s[4] - aero[A_WY]
    vaz = s[5] - aero[A_WZ]
    va = math.sqrt(vax * vax + vay * vay + vaz * vaz)
    if va == 0.0:
        return
    theta = _tilt_rad(s)
    cd = nb_drag_coefficient(theta, aero[A_CD1], aero[A_CD2])
    k = 0.5 * aero[A_RHO] * aero[A_AREA] * cd / m
    f = 1.0 / (1.0 + k * va * h)
    s[3] = aero[A_WX] + vax * f
    s[4] = aero[A_WY] + vay * f
    s[5] = aero[A_WZ] + vaz * f


@numba.njit(cache=True, inline="always")
def _record_row(rec, row, t, s, ref_row, pw, tilt, pp, mem, n):
    """Write one row of the mission time series (columns R_*); ``pw``: the energy state
    (``POWER``), ``tilt`` [rad]."""
    rec[row, R_T] = t
    for i in range(3):
        rec[row, R_X + i] = s[i]
        rec[row, R_XD + i] = ref_row[i]
        rec[row, R_VX + i] = s[3 + i]
    rec[row, R_IB] = pw[POWER.IB]
    rec[row, R_UT] = pw[POWER.UT]
    rec[row, R_Q] = pw[POWER.Q]
    rec[row, R_E] = pw[POWER.ENERGY]
    rec[row, R_TILT] = tilt
    rec[row, R_WAV] = pw[POWER.W_AV]
    rec[row, R_MASS] = pp[F.P_MASS]
    rec[row, R_FCMD] = mem[F.M_F_D]
    rec[row, R_MHAT] = mem[F.M_MASS_HAT]
    wm = 0.0
    for i in range(n):
        wm += s[F.N_BODY + i]
    rec[row, R_WMEAN] = wm / n


MissionWork = namedtuple("MissionWork", "stage w_cmd rotor R w pos vel mem chain speeds")
"""Scratch arrays of a mission (RK4 stages, rotor commands and speeds, R_eb, ω_b, position,
velocity, controller memory, the powertrain's per-rotor chain and speeds)."""

POWER = F.declare("MissionPower", "IB", "UT", "Q", "ENERGY", "U_OPEN", "W_AV")
"""The energy state a mission carries from step to step (a float array of POWER.SIZE):
battery current [A], terminal voltage [V], charge drawn [C], energy at the terminals [J],
open-circuit voltage [V], available rotor speed [rad/s]."""


@numba.njit(cache=True)
def _mission_workspace(n, nst):
    return MissionWork(np.empty((5, nst)), np.empty(n), np.empty(n), np.empty((3, 3)),
                       np.empty(3), np.empty(3), np.empty(3), np.zeros(F.N_CTRL_MEMORY),
                       np.empty((2, n)), np.empty(n))


@numba.njit(cache=True, inline="always")
def _mission_position(clock, tab, s, cp, wk, pw, pp, k, j, rec, row, summary):
    """Position loop at row j, the tracking-error figures and one time-series row."""
    n = tab.Mp.shape[1]
    ref, aero = tab.ref, tab.opt
    for i in range(3):
        wk.pos[i] = s[i]
        wk.vel[i] = s[3 + i]
    F.measure_state(s, wk.R, wk.w)
    for i in range(n):
        wk.rotor[i] = s[F.N_BODY + i]
    F.default_position_update(wk.pos, wk.vel, wk.R, wk.rotor, tab.Mc, ref[j], cp, wk.mem,
                              clock.dt * clock.pos_every, n)
    err = math.sqrt((ref[j, 0] - s[0]) ** 2 + (ref[j, 1] - s[1]) ** 2
                    + (ref[j, 2] - s[2]) ** 2)
    summary[S_MAX_ERR] = max(summary[S_MAX_ERR], err)
    release_step = int(aero[A_RELEASE_STEP])
    if k > release_step and k <= release_step + int(aero[A_RELEASE_WINDOW_S] / clock.dt):
        summary[S_REL_MAX_DZ] = max(summary[S_REL_MAX_DZ], abs(ref[j, 2] - s[2]))
    _record_row(rec, row, k * clock.dt, s, ref[j], pw, _tilt_rad(s), pp, wk.mem, n)


@numba.njit(cache=True, inline="always")
def _mission_attitude(s, cp, R, w, rotor, mem, w_cmd, Mc, inv, pw, e, summary):
    """Attitude loop with the controller's limits at the speed available now (arrays as
    arguments, not from a tuple: this runs at 500 Hz)."""
    n = rotor.shape[0]
    w_av = available_speed(pw[POWER.UT], e) if pw[POWER.UT] > 0.0 else 0.0
    pw[POWER.W_AV] = w_av
    F.measure_state(s, R, w)
    for i in range(n):
        rotor[i] = s[F.N_BODY + i]
    summary[S_MIN_WAV] = min(summary[S_MIN_WAV], w_av)
    cp[F.C_USQ_MAX] = w_av * w_av
    cp[F.C_FMAX] = n * Mc[0, 0] * w_av * w_av
    mem[F.M_SATURATED] = 0.0
    F.default_attitude_update(R, w, rotor, inv, cp, mem, n, w_cmd)
    if mem[F.M_SATURATED] != 0.0:
        summary[S_SAT] += 1.0
    for i in range(n):
        w_cmd[i] = min(max(w_cmd[i], 0.0), w_av)


@numba.njit(cache=True, inline="always")
def _mission_energy(s, speeds, chain, pw, e, dt, summary):
    """The energy chain after a plant step (module docstring, item 4) into ``pw``."""
    n = speeds.shape[0]
    for i in range(n):
        speeds[i] = s[F.N_BODY + i]
    ib, ut = pw[POWER.IB], pw[POWER.UT]
    ib_new, ut_new, _, smax = powertrain_state(speeds, n, e, pw[POWER.U_OPEN], ut, chain,
                                               STEP_ITERATIONS)
    pw[POWER.Q] += 0.5 * (ib + ib_new) * dt
    if e[E_CURVE] != 0.0:  # eq 3.17 at the charge after the step (and the next step's)
        pw[POWER.U_OPEN] = open_voltage(pw[POWER.Q], e)
        ut_new = nb_terminal_voltage(pw[POWER.U_OPEN], ib_new, e[E_RB])
    pw[POWER.ENERGY] += 0.5 * (ib * ut + ib_new * ut_new) * dt
    pw[POWER.IB] = ib_new
    pw[POWER.UT] = ut_new
    summary[S_MIN_UT] = min(summary[S_MIN_UT], ut_new)
    summary[S_MAX_IB] = max(summary[S_MAX_IB], ib_new)
    summary[S_MAX_SIGMA] = max(summary[S_MAX_SIGMA], smax)


@numba.njit(cache=True, inline="always")
def _mission_exit(s, ref_pos, pw, e, aero, summary):
    """The verdict after a step (``flight.loop.exit_code``; module docstring, item 5);
    ``ref_pos`` = the reference position after the step (a tuple)."""
    finite = True
    for i in range(s.shape[0]):
        if not math.isfinite(s[i]):
            finite = False
    c = F.tilt_cos(s[7], s[8]) if finite else 1.0
    if finite:
        summary[S_MAX_TILT] = max(summary[S_MAX_TILT], math.acos(min(max(c, -1.0), 1.0)))
    ut = pw[POWER.UT]
    energy_code = (F.STATUS.BATTERY if pw[POWER.Q] >= e[E_CAP_C] * (1.0 - e[E_BMCF]) else
                   (F.STATUS.VOLTAGE if (ut <= e[E_V_CUTOFF] or ut <= 1e-3 * e[E_UB]) else
                    F.STATUS.RUNNING))
    d2 = 0.0
    d2 += (s[0] - ref_pos[0]) ** 2
    d2 += (s[1] - ref_pos[1]) ** 2
    d2 += (s[2] - ref_pos[2]) ** 2
    lim = (aero[A_GROUND_Z], aero[A_TILT_EXIT_COS], aero[A_MAX_ERR] ** 2, math.inf,
           F.STATUS.LOST_TRACK)
    code, _ = F.exit_code(finite, s[2], c, d2, 0.0, energy_code, lim)
    return code


@numba.njit(cache=True)
def mission_kernel(clock, tab, s, pp, cp, e, rec, summary):
    """Fly a mission; ``s`` (13 + n,) is advanced in place (module docstring; the step of
    :mod:`copterlab.flight.loop`).

    Parameters
    ----------
    clock : KernelClock
        Plant step [s], plant steps, plant steps per position / attitude update (full
        model, default controller).
    tab : KernelTables
        Plant mixer, controller mixer and its inverse, reference rows at the position-loop
        instants (drag feed-forward included), and as ``opt`` the mission's option vector
        (N_AERO,): air density, area, drag fit, wind, payload, release step, exit limits.
    s : ndarray (13 + n,)
        Flight state (:mod:`copterlab.flight.dynamics` layout, full model).
    pp : ndarray
        Plant parameters (``dynamics.P_*``); its mass is changed at the release.
    cp : ndarray
        Default-controller parameters (its speed and thrust limits are updated here).
    e : ndarray
        Energy parameters (``energy.E_*``).
    rec : ndarray (J + 2, N_REC)
        Time series (filled up to the returned row count).
    summary : ndarray (N_SUMMARY,)
        Zeroed by the caller.

    Returns
    -------
    status, steps, rows : int
        ``layout.STATUS`` code, plant steps flown, time-series rows written.
    """
    # the loop works on locals: arrays taken from a tuple inside the loop cost reference
    # counting in every step
    _, _, dt, n_steps, pos_every, att_every = clock
    Mp, Mc, inv, ref, aero = tab
    n = Mp.shape[1]
    wk = _mission_workspace(n, s.shape[0])
    stage, w_cmd, rotor, R, w, _, _, mem, chain, speeds = wk
    pw = np.zeros(POWER.SIZE)
    for i in range(n):
        speeds[i] = s[F.N_BODY + i]
    pw[POWER.U_OPEN] = open_voltage(0.0, e)
    pw[POWER.IB], pw[POWER.UT], _, _ = powertrain_state(
        speeds, n, e, pw[POWER.U_OPEN], pw[POWER.U_OPEN], chain, START_ITERATIONS)
    pw[POWER.W_AV] = available_speed(pw[POWER.UT], e)
    summary[S_MIN_UT] = pw[POWER.UT]
    summary[S_MAX_IB] = pw[POWER.IB]
    summary[S_MIN_WAV] = pw[POWER.W_AV]
    for i in range(n):
        w_cmd[i] = min(max(s[F.N_BODY + i], 0.0), pw[POWER.W_AV])
    release_step = int(aero[A_RELEASE_STEP])
    status = F.STATUS.RUNNING
    row = 0
    j = 0
    cpos = 0
    catt = 0
    jlast = ref.shape[0] - 1
    k = 0
    for k in range(n_steps):
        if k == release_step:
            pp[F.P_MASS] -= aero[A_PAYLOAD]
        pos_now, att_now = F.ticks(cpos, catt)
        if pos_now:
            _mission_position(clock, tab, s, cp, wk, pw, pp, k, j, rec, row, summary)
            row += 1
        if att_now:
            _mission_attitude(s, cp, R, w, rotor, mem, w_cmd, Mc, inv, pw, e, summary)
        # plant: drag, rigid body + rotors, drag (Strang splitting)
        m = pp[F.P_MASS]
        _drag_half_step(s, 0.5 * dt, m, aero)
        F.plant_step(s, w_cmd, pp, Mp, n, dt, stage)
        _drag_half_step(s, 0.5 * dt, m, aero)
        _mission_energy(s, speeds, chain, pw, e, dt, summary)
        jr = F.row_after(cpos, j, pos_every, jlast)
        status = _mission_exit(s, (ref[jr, 0], ref[jr, 1], ref[jr, 2]), pw, e, aero, summary)
        cpos, catt, j = F.advance(cpos, catt, j, pos_every, att_every)
        if status != F.STATUS.RUNNING:
            summary[S_T_EXIT] = (k + 1) * dt
            break
    steps = k + 1 if status != F.STATUS.RUNNING else n_steps
    if status == F.STATUS.RUNNING:
        summary[S_T_EXIT] = n_steps * dt
    summary[S_Q] = pw[POWER.Q]
    summary[S_E] = pw[POWER.ENERGY]
    summary[S_EXIT_X] = s[0]
    summary[S_EXIT_Y] = s[1]
    summary[S_EXIT_Z] = s[2]
    # last row: the final state
    _record_row(rec, row, summary[S_T_EXIT], s, ref[min(steps // pos_every, jlast)], pw, 0.0,
                pp, mem, n)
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


@dataclass(frozen=True)
class MissionLimits:
    """When :func:`simulate_mission` ends a flight as failed or a landing as completed.

    Attributes
    ----------
    max_tracking_error_m : float
        Exit when the tracking error exceeds this [m].
    tilt_exit_deg : float
        Exit when the tilt exceeds this [deg].
    ground_z_m : float
        Altitude below which the vehicle has hit the ground (no contact model; the
        landing is flown to z = 0) [m].
    landing_tolerance_m : float
        A completed mission ends within this distance of home, z = 0 [m].
    """

    max_tracking_error_m: float = 50.0
    tilt_exit_deg: float = 80.0
    ground_z_m: float = -1.0
    landing_tolerance_m: float = 1.0


def simulate_mission(build, spec: MissionSpec | None = None, *, plan: MissionPlan | None = None,
                     gains=None, plant_rate_hz: float = 1000.0, attitude_rate_hz: float = 500.0,
                     position_rate_hz: float = 100.0, energy: EnergyParameters | None = None,
                     drag_feedforward_on: bool = True, limits: MissionLimits | None = None,
                     release_window_s: float | None = None,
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
    limits : MissionLimits, optional
        Exit limits (tracking error, tilt, ground) and the landing tolerance (default
        ``MissionLimits()``: 50 m, 80°, z = −1 m, 1 m).
    release_window_s : float, optional
        Window after the release for the altitude-error figure (default: rest of the hold).
    extra_time_s : float
        Hover this long after the plan (e.g. a hover-endurance run) [s].

    Returns
    -------
    MissionResult
    """
    limits = MissionLimits() if limits is None else limits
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
    aero[A_GROUND_Z] = limits.ground_z_m
    aero[A_TILT_EXIT_COS] = math.cos(math.radians(limits.tilt_exit_deg))
    aero[A_MAX_ERR] = limits.max_tracking_error_m
    aero[A_RELEASE_WINDOW_S] = (spec.hold_s - spec.release_delay_s if release_window_s is None
                                else release_window_s)
    rec = np.zeros((n_pos + 2, N_REC))
    summary = np.zeros(N_SUMMARY)
    e = energy.vector()
    t0 = time.perf_counter()
    clock = F.KernelClock(F.FULL, F.DEFAULT, dt, n_steps, pos_every, att_every)
    tables = F.KernelTables(Mp, np.ascontiguousarray(mixer.matrix),
                            np.ascontiguousarray(mixer.inverse), ref, aero)
    status, steps, rows = mission_kernel(clock, tables, s, pp, cp, e, rec, summary)
    wall = time.perf_counter() - t0
    return _wrap(build, plan, energy, rec[:rows], summary, int(status), int(steps), wall,
                 limits.landing_tolerance_m)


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
