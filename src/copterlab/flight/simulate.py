"""Closed-loop flight simulation: plant at 1 kHz (fixed-step RK4), controller at its rates.

``simulate`` flies one vehicle along a trajectory and returns a :class:`FlightResult`.
Two modes:

* ``mode="full"`` — the full nonlinear rigid body with a first-order rotor lag and speed
  limits (:mod:`copterlab.flight.dynamics`);
* ``mode="thesis"`` — what the program of appendix G did, every defect behind its own
  switch of :class:`ThesisQuirks` (docs/flight.md lists them and their effect).

The whole loop — plant, both controller loops, allocation, exit checks, error statistics
and the time series — is one ``numba.njit`` kernel (:func:`run_kernel`) without allocation
per step; :mod:`copterlab.flight.batch` calls the same kernel for many vehicles.

Exit checks after every plant step: non-finite state or a position error above
``divergence_distance_m`` or a body rate above ``divergence_rate_rad_s`` → ``diverged``;
tilt of b3 from vertical above ``tilt_exit_rad`` → ``tilt_limit_exceeded``; altitude below
``ground_z_m`` → ``crashed_ground``. The thesis gives no ground: by default it is 10 m
below the start point (the thesis's 10 m of altitude, read as height above ground).
"""

from __future__ import annotations

import enum
import math
import time
from collections import namedtuple
from dataclasses import dataclass, field, fields

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.flight import controllers as C
from copterlab.flight.dynamics import (
    FULL,
    LINEAR,
    N_BODY,
    P_FROZEN_ROTORS,
    P_TABLE_COUNT,
    P_TM,
    P_WMAX,
    P_WMIN,
    _rk4_full,
    lag_factors,
    plant_parameters,
    rk4_step,
)
from copterlab.flight.layout import EXIT_DETAIL, STATUS
from copterlab.flight.loop import advance, exit_code, row_after, ticks, tilt_cos
from copterlab.flight.mixer import Mixer, mixer_matrix
from copterlab.physics.rotation import nb_body_to_euler_rates_tuple as _body_to_euler_rates
from copterlab.physics.rotation import nb_euler_rates_to_body_tuple as _euler_rates_to_body
from copterlab.physics.rotation import nb_euler_to_matrix_tuple as _euler_to_matrix
from copterlab.physics.rotation import nb_matrix_to_euler_tuple as _matrix_to_euler
from copterlab.physics.rotation import nb_quat_to_matrix_tuple as _quat_to_matrix

DEFAULT_TILT_EXIT_RAD = math.radians(80.0)
"""Full model: a tilt of b3 beyond 80° from vertical ends the flight as lost control."""
DEFAULT_DIVERGENCE_RATE_RAD_S = 100.0
"""Full model: a body rate above 100 rad/s (16 rev/s) ends the flight as diverged."""


class ExitStatus(enum.Enum):
    """How a simulated flight ended."""

    COMPLETED = "completed"
    CRASHED_GROUND = "crashed_ground"
    DIVERGED = "diverged"
    TILT_LIMIT_EXCEEDED = "tilt_limit_exceeded"


_STATUS = {STATUS.RUNNING: ExitStatus.COMPLETED, STATUS.GROUND: ExitStatus.CRASHED_GROUND,
           STATUS.DIVERGED: ExitStatus.DIVERGED, STATUS.TILT: ExitStatus.TILT_LIMIT_EXCEEDED}
"""ExitStatus of a kernel status code (``layout.STATUS``; a flight that ran to its last
step ends RUNNING, i.e. completed)."""


@dataclass(frozen=True)
class ThesisQuirks:
    """What the program of appendix G did differently from a correct simulator.

    Every switch is on in ``mode="thesis"`` (:meth:`all`) and off in ``mode="full"``
    (:meth:`none`); each can be switched on its own.

    Attributes
    ----------
    linearised_plant : bool
        Plant = eqs 4.30, 4.31 instead of the full nonlinear body.
    mean_of_two_step_integration : bool
        Each controller step the program integrated from t − dt to t + dt with frozen
        inputs and kept the mean of the integrator's output samples. Reproduced with RK4
        sub-steps at the plant rate, the mean taken over the 2·dt/h + 1 samples.
    integral_without_dt : bool
        Integral term as the plain sum of errors (100× the nominal k_i at 100 Hz).
    finite_difference_reference : bool
        Reference velocity and acceleration by backward differences of the position
        samples (one-sample spikes at the corners) instead of the analytic derivatives.
    finite_difference_attitude_rates : bool
        Commanded attitude rates by backward differences of the saturated commands.
    yaw_fixed_at_start : bool
        Yaw command ψ_d = ψ0 whatever the trajectory says (thesis controller only).
    per_scalar_saturation : bool
        sat_gd applied to each scalar separately (plain clipping, direction not kept;
        thesis controller only).
    start_up_ramp_motor : bool
        ω = ω_d·(1 − e^(−t/T_m)) with the absolute time t (eq 4.24), not a lag.
    program_allocation : bool
        c_T = c_M = 1 and u = M·(M⁻¹·u_c), so the mixer's arm typo cancels; rotor "speeds"
        are then in √N.
    no_rotor_speed_limits : bool
        No rotor speed limits. A negative ω_d² = (M⁻¹·u_c)_i is not clamped: the rotor
        state holds the signed speed ω·|ω| = ω_d² and the plant applies it, as the
        program's imaginary √ squared back did (docs/flight.md). Each such rotor update is
        counted (``FlightResult.negative_speed_squared_clamps``) and the time series
        reports that rotor as ω = 0.
    program_f_min : bool
        f_min = 0.1·m·g (1.3165 N) as in the program, not Table 25's 1.4554 N.
    """

    linearised_plant: bool = False
    mean_of_two_step_integration: bool = False
    integral_without_dt: bool = False
    finite_difference_reference: bool = False
    finite_difference_attitude_rates: bool = False
    yaw_fixed_at_start: bool = False
    per_scalar_saturation: bool = False
    start_up_ramp_motor: bool = False
    program_allocation: bool = False
    no_rotor_speed_limits: bool = False
    program_f_min: bool = False

    @classmethod
    def all(cls) -> ThesisQuirks:
        """Every quirk on (the program of appendix G)."""
        return cls(**{f.name: True for f in fields(cls)})

    @classmethod
    def none(cls) -> ThesisQuirks:
        """Every quirk off (a correct simulator)."""
        return cls()

    def without(self, *names: str) -> ThesisQuirks:
        """A copy with the named quirks switched off."""
        bad = [n for n in names if n not in {f.name for f in fields(self)}]
        if bad:
            raise CopterlabError(f"unknown thesis quirk(s) {bad}; known: "
                                 f"{[f.name for f in fields(self)]}")
        return ThesisQuirks(**{f.name: (getattr(self, f.name) and f.name not in names)
                               for f in fields(self)})


THESIS_CONTROLLER_ONLY_QUIRKS = ("start_up_ramp_motor", "integral_without_dt",
                                 "finite_difference_attitude_rates", "yaw_fixed_at_start",
                                 "per_scalar_saturation")
"""Quirks of the thesis controller's code (the default controller never reads them);
thesis mode with the default controller keeps every other quirk (plant, integration,
references, mixer units, limits)."""

# ------------------------------------------------------------------------ record layout
(R_T, R_X, R_Y, R_Z, R_VX, R_VY, R_VZ, R_PHI, R_THETA, R_PSI, R_P, R_Q, R_R,
 R_XD, R_YD, R_ZD, R_PSID, R_PHIC, R_THETAC, R_PSIC, R_F, R_TX, R_TY, R_TZ, R_MHAT) = range(25)
N_REC_FIXED = 25

# summary layout
(S_MAXE_X, S_MAXE_Y, S_MAXE_Z, S_SSQ_X, S_SSQ_Y, S_SSQ_Z, S_COUNT,
 S_MAXE_SET_X, S_MAXE_SET_Y, S_MAXE_SET_Z, S_MAX_TILT, S_MAX_H, S_MAX_H_SET,
 S_NEG_CLAMPS, S_SAT_EVENTS, S_EXIT_DETAIL) = range(16)
N_SUMMARY = 16

# kernel option layout (float array)
(O_GROUND_Z, O_TILT_EXIT_COS, O_MAX_DIST, O_MAX_RATE, O_SETTLE_T, O_RAMP, O_MEAN2,
 O_CLAMP_NEG_ONLY, O_T0) = range(9)
N_OPTIONS = 9


@numba.njit(cache=True)
def _measure(model, s, R, w):
    """R_eb and ω_b from the state (both plant models)."""
    if model == FULL:
        r = _quat_to_matrix(s[6], s[7], s[8], s[9])
        w[0], w[1], w[2] = s[10], s[11], s[12]
    else:
        r = _euler_to_matrix(s[6], s[7], s[8])
        p, q, rr = _euler_rates_to_body(s[6], s[7], s[9], s[10], s[11])
        w[0], w[1], w[2] = p, q, rr
    R[0, 0], R[0, 1], R[0, 2] = r[0], r[1], r[2]
    R[1, 0], R[1, 1], R[1, 2] = r[3], r[4], r[5]
    R[2, 0], R[2, 1], R[2, 2] = r[6], r[7], r[8]


@numba.njit(cache=True)
def _measure_euler(model, s, R, w, euler, deuler):
    """ZXY angles and their rates (after :func:`_measure`). At gimbal lock (|cos φ| <
    1e-9, beyond any tilt exit) the rates are reported as 0 instead of dividing by 0."""
    if model == FULL:
        phi, theta, psi, cphi = _matrix_to_euler(R[0, 1], R[1, 1], R[2, 0], R[2, 1], R[2, 2])
        euler[0], euler[1], euler[2] = phi, theta, psi
        if cphi > 1e-9:
            a, b, c = _body_to_euler_rates(phi, theta, w[0], w[1], w[2])
        else:
            a, b, c = 0.0, 0.0, 0.0
        deuler[0], deuler[1], deuler[2] = a, b, c
    else:
        euler[0], euler[1], euler[2] = s[6], s[7], s[8]
        deuler[0], deuler[1], deuler[2] = s[9], s[10], s[11]


@numba.njit(cache=True)
def _record(rec, row, t, s, R, w, euler, ref, mem, n):
    rec[row, R_T] = t
    for i in range(3):
        rec[row, R_X + i] = s[i]
        rec[row, R_VX + i] = s[3 + i]
        rec[row, R_PHI + i] = euler[i]
        rec[row, R_P + i] = w[i]
        rec[row, R_XD + i] = ref[i]
    rec[row, R_PSID] = ref[12]
    rec[row, R_PHIC] = mem[C.M_PHI_D]
    rec[row, R_THETAC] = mem[C.M_THETA_D]
    rec[row, R_PSIC] = mem[C.M_PSI_D]
    rec[row, R_F] = mem[C.M_F_D]
    rec[row, R_TX] = mem[C.M_TX]
    rec[row, R_TY] = mem[C.M_TY]
    rec[row, R_TZ] = mem[C.M_TZ]
    rec[row, R_MHAT] = mem[C.M_MASS_HAT]
    for i in range(n):  # a negative ω² of the thesis program is reported as ω = 0
        rec[row, N_REC_FIXED + i] = max(s[N_BODY + i], 0.0)


@numba.njit(cache=True, inline="always")
def _errors(summary, t, s, ref, settle_t, model):
    (summary[S_MAXE_X], summary[S_MAXE_Y], summary[S_MAXE_Z], summary[S_SSQ_X],
     summary[S_SSQ_Y], summary[S_SSQ_Z], summary[S_COUNT], summary[S_MAXE_SET_X],
     summary[S_MAXE_SET_Y], summary[S_MAXE_SET_Z], summary[S_MAX_H],
     summary[S_MAX_H_SET]) = error_stats(
        (summary[S_MAXE_X], summary[S_MAXE_Y], summary[S_MAXE_Z], summary[S_SSQ_X],
         summary[S_SSQ_Y], summary[S_SSQ_Z], summary[S_COUNT], summary[S_MAXE_SET_X],
         summary[S_MAXE_SET_Y], summary[S_MAXE_SET_Z], summary[S_MAX_H],
         summary[S_MAX_H_SET]), ref[0] - s[0], ref[1] - s[1], ref[2] - s[2],
        t >= settle_t - 1e-9)


@numba.njit(cache=True, error_model="numpy", inline="always")
def error_stats(stats, dx, dy, dz, settled):
    """Error statistics updated with one sample of the position error (dx, dy, dz) [m]
    (reference − position), on scalars (the batched kernel runs it across vehicles).

    ``stats`` = (max |e| per axis, Σe² per axis, count, max |e| per axis after settling,
    max horizontal |e|, the same after settling); ``settled``: the sample is at or after
    ``settle_time_s``. Returns the updated tuple."""
    mx, my, mz, sx, sy, sz, cnt, msx, msy, msz, mh, mhs = stats
    ex = abs(dx)
    ey = abs(dy)
    ez = abs(dz)
    eh = math.sqrt(ex * ex + ey * ey)
    return (max(mx, ex), max(my, ey), max(mz, ez), sx + ex * ex, sy + ey * ey, sz + ez * ez,
            cnt + 1.0, max(msx, ex) if settled else msx, max(msy, ey) if settled else msy,
            max(msz, ez) if settled else msz, max(mh, eh), max(mhs, eh) if settled else mhs)


KernelClock = namedtuple("KernelClock", "model ctrl dt n_steps pos_every att_every")
"""The scalars of a flight: plant model and controller codes, plant step [s], plant steps to
fly, plant steps per position and per attitude update."""
KernelTables = namedtuple("KernelTables", "Mp Mc inv ref opt")
"""The arrays every vehicle of a setup shares: plant mixer (4, n), the controller's mixer
(4, n) and its (pseudo-)inverse (n, 4), the reference rows (J + 1, 14) at the position-loop
instants and the options (N_OPTIONS,)."""
KernelWork = namedtuple("KernelWork", "stage acc tmp w_cmd rotor R w euler deuler pos vel mem")
"""Scratch arrays of one flight (RK4 stages, the two-step mean, rotor commands and speeds,
R_eb, ω_b, ZXY angles and rates, position, velocity, controller memory)."""


def kernel_inputs(setup):
    """(:data:`KernelClock`, :data:`KernelTables`) of a :class:`SimulationSetup`."""
    clock = KernelClock(int(setup.model), int(setup.controller), float(setup.dt_s),
                        int(setup.n_steps), int(setup.pos_every), int(setup.att_every))
    tables = KernelTables(setup.plant_mixer, setup.controller_mixer, setup.controller_inverse,
                          setup.reference, setup.options)
    return clock, tables


@numba.njit(cache=True)
def _workspace(n, nst):
    return KernelWork(np.empty((5, nst)), np.empty(nst), np.empty(nst), np.empty(n),
                      np.empty(n), np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3),
                      np.empty(3), np.empty(3), np.zeros(C.N_CTRL_MEMORY))


@numba.njit(cache=True, inline="always")
def exit_limits(opt):
    """The flight's limits as :func:`copterlab.flight.loop.exit_code` takes them."""
    return (opt[O_GROUND_Z], opt[O_TILT_EXIT_COS], opt[O_MAX_DIST] ** 2, opt[O_MAX_RATE] ** 2,
            STATUS.DIVERGED)


@numba.njit(cache=True)
def _thesis_attitude_phase(model, s, pp, cp, wk, tab, t, summary):
    """The thesis controller's attitude loop and allocation into ``wk.w_cmd`` (with the
    thesis's start-up ramp of the rotor speeds, eq 4.24, when switched on)."""
    n = tab.Mp.shape[1]
    _measure_euler(model, s, wk.R, wk.w, wk.euler, wk.deuler)
    C.thesis_attitude_update(wk.euler, wk.deuler, cp, wk.mem)
    cut, negative = C.thesis_allocation(tab.inv, cp, wk.mem, n,
                                        tab.opt[O_CLAMP_NEG_ONLY] != 0.0, wk.w_cmd)
    summary[S_NEG_CLAMPS] += negative
    if cut:
        summary[S_SAT_EVENTS] += 1.0
    if tab.opt[O_RAMP] != 0.0:  # eq 4.24 with absolute time: the speed is set, not lagged
        fac = 1.0 - math.exp(-t / pp[P_TM])
        for i in range(n):
            s[N_BODY + i] = wk.w_cmd[i] * fac


@numba.njit(cache=True)
def _mean_of_two_steps(clock, s, pp, Mp, wk, lag):
    """The thesis program's integration (quirk ``mean_of_two_step_integration``): from the
    state, 2·pos_every plant steps with frozen inputs; the state becomes the mean of the
    2·pos_every + 1 samples."""
    nst = s.shape[0]
    for i in range(nst):
        wk.tmp[i] = s[i]
        wk.acc[i] = s[i]
    m2 = 2 * clock.pos_every
    for _q in range(m2):
        rk4_step(clock.model, wk.tmp, wk.w_cmd, pp, Mp, Mp.shape[1], clock.dt, lag[0], lag[1],
                 wk.stage)
        for i in range(nst):
            wk.acc[i] += wk.tmp[i]
    for i in range(nst):
        s[i] = wk.acc[i] / (m2 + 1)


@numba.njit(cache=True, inline="always")
def _exit_check(model, s, ref_pos, lim):
    """(status code, exit detail, cos tilt, finite) after a plant step (flight.loop);
    ``ref_pos`` = the reference position after the step (a tuple: no array view per step)."""
    total = 0.0
    for i in range(s.shape[0]):
        total += s[i]
    finite = math.isfinite(total)
    # cos(tilt) = b3·e3, written out (a call passing arrays costs reference counting)
    if not finite:
        tc = 1.0
    elif model == FULL:
        tc = tilt_cos(s[7], s[8])
    else:
        tc = math.cos(s[6]) * math.cos(s[7])
    ex = s[0] - ref_pos[0]
    ey = s[1] - ref_pos[1]
    ez = s[2] - ref_pos[2]
    d2 = ex * ex + ey * ey + ez * ez
    if model == FULL:
        rate2 = s[10] * s[10] + s[11] * s[11] + s[12] * s[12]
    else:
        rate2 = s[9] * s[9] + s[10] * s[10] + s[11] * s[11]
    code, det = exit_code(finite, s[2], tc, d2, rate2, STATUS.RUNNING, lim)
    return code, det, tc, finite


@numba.njit(cache=True, inline="always")
def _record_state(model, s, R, w, angles, mem, rec, row, t, ref_row):
    """One time-series row of the present state; ``angles`` = (ZXY angles, their rates)
    (arrays as arguments: a tuple of the workspace would be reference-counted per row)."""
    n = rec.shape[1] - N_REC_FIXED
    euler, deuler = angles
    _measure(model, s, R, w)
    _measure_euler(model, s, R, w, euler, deuler)
    _record(rec, row, t, s, R, w, euler, ref_row, mem, n)


@numba.njit(cache=True)
def run_kernel(clock, tab, s, pp, cp, rec, summary):
    """Fly one vehicle; the state ``s`` is advanced in place (the step of flight.loop).

    Parameters
    ----------
    clock : KernelClock
        Plant model (``FULL`` or ``LINEAR``), controller (``controllers.THESIS`` or
        ``DEFAULT``), plant step [s], plant steps to fly (J·pos_every), plant steps per
        position / attitude update.
    tab : KernelTables
        Plant mixer, controller mixer and inverse, reference rows at the position-loop
        instants t0 + j·pos_every·dt, options (ground, exit limits, settle time, thesis
        plant switches, start time).
    s : ndarray (13 + n,)
        Initial state (dynamics module layout), overwritten with the final state.
    pp : ndarray (11 + 3k,)
        Plant parameters (``dynamics.P_*``, with the rotor table of k points if any).
    cp : ndarray (N_CTRL_PARAMS,)
        Controller parameters.
    rec : ndarray (J + 2, N_REC_FIXED + n) or (0, …)
        Time series, one row per position update and a last row at the end; no recording
        when it has no rows.
    summary : ndarray (N_SUMMARY,)
        Zeroed by the caller; error statistics (position-loop instants), counters.

    Returns
    -------
    status, exit_step, rows : int
        Exit status code (``layout.STATUS``), plant steps done, time-series rows written.
    """
    # the loop works on locals: arrays taken from a tuple inside the loop cost reference
    # counting in every step (measured 35 % of the single run)
    model, ctrl, dt, n_steps, pos_every, att_every = clock
    Mp, Mc, inv, ref, opt = tab
    n = Mp.shape[1]
    wk = _workspace(n, s.shape[0])
    w_cmd, rotor, R, w, mem = wk.w_cmd, wk.rotor, wk.R, wk.w, wk.mem
    euler, deuler = wk.euler, wk.deuler
    record = rec.shape[0] > 0
    dt_pos = dt * pos_every
    t0 = opt[O_T0]
    settle_t = opt[O_SETTLE_T]
    mean2 = opt[O_MEAN2] != 0.0
    tabulated = pp[P_TABLE_COUNT] > 1.0  # a rotor table: rk4_step dispatches to it
    lim = exit_limits(opt)
    ah, af = lag_factors(pp, dt)
    min_tilt_cos = 1.0
    for i in range(n):
        w_cmd[i] = min(max(s[N_BODY + i], pp[P_WMIN]), pp[P_WMAX])
    row = 0
    j = 0
    cpos = 0
    catt = 0
    jlast = ref.shape[0] - 1
    for k in range(n_steps):
        t = t0 + k * dt
        pos_now, att_now = ticks(cpos, catt)
        if pos_now or att_now:
            _measure(model, s, R, w)
            for i in range(n):
                rotor[i] = s[N_BODY + i]
        if pos_now:
            if ctrl == C.THESIS:
                C.thesis_position_update(s[0:3], s[3:6], ref[j], cp, mem, dt_pos)
            else:
                C.default_position_update(s[0:3], s[3:6], R, rotor, Mc, ref[j], cp, mem,
                                          dt_pos, n)
            _errors(summary, t, s, ref[j], settle_t, model)
        if att_now:
            if ctrl == C.THESIS:
                _thesis_attitude_phase(model, s, pp, cp, wk, tab, t, summary)
            else:
                mem[C.M_SATURATED] = 0.0
                C.default_attitude_update(R, w, rotor, inv, cp, mem, n, w_cmd)
                if mem[C.M_SATURATED] != 0.0:
                    summary[S_SAT_EVENTS] += 1.0
            for i in range(n):
                w_cmd[i] = min(max(w_cmd[i], pp[P_WMIN]), pp[P_WMAX])
        if record and pos_now:
            _record_state(model, s, R, w, (euler, deuler), mem, rec, row, t, ref[j])
            row += 1
        # plant
        if mean2:
            if pos_now:
                _mean_of_two_steps(clock, s, pp, Mp, wk, (ah, af))
        elif model == FULL and not tabulated:
            _rk4_full(s, w_cmd, pp, Mp, n, dt, ah, af)  # direct: one call level less
        else:
            rk4_step(model, s, w_cmd, pp, Mp, n, dt, ah, af, wk.stage)
        jr = row_after(cpos, j, pos_every, jlast)
        status, detail, tc, finite = _exit_check(model, s, (ref[jr, 0], ref[jr, 1],
                                                            ref[jr, 2]), lim)
        if tc < min_tilt_cos:
            min_tilt_cos = tc
        cpos, catt, j = advance(cpos, catt, j, pos_every, att_every)
        if status != STATUS.RUNNING:
            if status == STATUS.DIVERGED:
                summary[S_EXIT_DETAIL] = detail
            summary[S_MAX_TILT] = math.acos(min(max(min_tilt_cos, -1.0), 1.0))
            if record and finite:
                _record_state(model, s, R, w, (euler, deuler), mem, rec, row,
                              t0 + (k + 1) * dt, ref[jr])
                row += 1
            return status, k + 1, row
    # final sample
    t_end = t0 + n_steps * dt
    _errors(summary, t_end, s, ref[jlast], settle_t, model)
    summary[S_MAX_TILT] = math.acos(min(max(min_tilt_cos, -1.0), 1.0))
    if record:
        _record_state(model, s, R, w, (euler, deuler), mem, rec, row, t_end, ref[jlast])
        row += 1
    return STATUS.RUNNING, n_steps, row


# ------------------------------------------------------------------------ set-up


def reference_table(trajectory, t0_s: float, dt_s: float, count: int,
                    finite_difference: bool = False) -> np.ndarray:
    """Reference rows at t0 + j·dt, j = 0..count−1, shape (count, 14).

    Columns: position (3) [m], velocity (3) [m/s], acceleration (3) [m/s²], jerk (3)
    [m/s³] (Earth, z up), yaw [rad], yaw rate [rad/s]. With ``finite_difference`` the
    velocity, acceleration and yaw rate are backward differences of the samples (as the
    thesis program did; the sample before the first repeats it, so the first velocity is
    zero) and the jerk is zero.
    """
    times = t0_s + dt_s * np.arange(count)
    a = trajectory.sample_array(times)  # (count, 5, 4)
    out = np.zeros((count, 14))
    out[:, 0:3] = a[:, 0, :3]
    out[:, 12] = a[:, 0, 3]
    if finite_difference:
        p = np.concatenate([a[:1, 0, :], a[:, 0, :]], axis=0)
        v = np.diff(p, axis=0) / dt_s
        vv = np.concatenate([np.zeros((1, 4)), v], axis=0)
        acc = np.diff(vv, axis=0) / dt_s
        out[:, 3:6] = v[:, :3]
        out[:, 6:9] = acc[:, :3]
        out[:, 13] = v[:, 3]
    else:
        out[:, 3:6] = a[:, 1, :3]
        out[:, 6:9] = a[:, 2, :3]
        out[:, 9:12] = a[:, 3, :3]
        out[:, 13] = a[:, 1, 3]
    return np.ascontiguousarray(out)


@dataclass(frozen=True)
class SimulationSetup:
    """Everything the kernel needs for one vehicle (built by :func:`build_setup`)."""

    model: int
    state0: np.ndarray
    plant_params: np.ndarray
    plant_mixer: np.ndarray
    controller: int
    controller_params: np.ndarray
    controller_mixer: np.ndarray
    controller_inverse: np.ndarray
    reference: np.ndarray
    dt_s: float
    n_steps: int
    pos_every: int
    att_every: int
    options: np.ndarray
    rotor_unit: str
    mode: str
    controller_name: str


def _check_number(name, value, *, minimum=0.0, strict=True, allow_inf=False):
    """CopterlabError naming the argument unless ``value`` is a real number above
    (``strict``) or at least ``minimum``; +inf only with ``allow_inf``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise CopterlabError(f"{name} must be a number, got {value!r}") from None
    if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
        raise CopterlabError(f"{name} must be finite, got {value!r}")
    if (v <= minimum) if strict else (v < minimum):
        raise CopterlabError(f"{name} must be {'>' if strict else '≥'} {minimum:g}, "
                             f"got {value!r}")
    return v


def _rate_ratio(plant_rate_hz, rate_hz, what):
    r = plant_rate_hz / rate_hz
    k = int(round(r))
    if k < 1 or abs(r - k) > 1e-9 * r:
        raise CopterlabError(f"{what} rate {rate_hz} Hz must divide the plant rate "
                             f"{plant_rate_hz} Hz")
    return k


@dataclass(frozen=True)
class SimulationOptions:
    """How a flight is integrated and started (the arguments of :func:`simulate` that
    flights rarely change).

    Attributes
    ----------
    plant_rate_hz : float
        RK4 rate [Hz] (1 kHz).
    attitude_rate_hz, position_rate_hz : float, optional
        Controller rates [Hz]; default 100/100 Hz for the thesis controller or thesis mode,
        500/100 Hz for the default controller.
    initial_rotor_speed_rad_s : float, optional
        Rotor speed at the start [rad/s]. Default: hover speed of the nominal vehicle (the
        program's choice; eq 4.36 says 4000 rpm).
    """

    plant_rate_hz: float = 1000.0
    attitude_rate_hz: float | None = None
    position_rate_hz: float | None = None
    initial_rotor_speed_rad_s: float | None = None


@dataclass(frozen=True)
class FlightChecks:
    """What the kernel checks at every step: the exits (module docstring) and the time
    from which the errors are also reported.

    Attributes
    ----------
    ground_z_m : float, optional
        Ground altitude [m] (default 10 m below the start).
    tilt_exit_rad, divergence_distance_m, divergence_rate_rad_s : float
        Exit limits [rad], [m], [rad/s]. Defaults: 80°, 50 m, 100 rad/s for the full
        model; the linearised model (thesis mode) has no tilt or rate exit, since its
        equations take any angle literally (as the program did). +inf switches a
        divergence check off.
    settle_time_s : float
        Errors are also reported from this time on [s].
    """

    ground_z_m: float | None = None
    tilt_exit_rad: float | None = None
    divergence_distance_m: float = 50.0
    divergence_rate_rad_s: float | None = None
    settle_time_s: float = 3.0


def _controller_kind(controller, mode, quirks, gains):
    """(kind, quirks, gains) after the checks of :func:`build_setup`."""
    if mode not in ("full", "thesis"):
        raise CopterlabError(f"mode must be 'full' or 'thesis', got {mode!r}")
    if controller not in ("default", "thesis"):
        raise CopterlabError(f"controller must be 'default' or 'thesis', got {controller!r}")
    if quirks is None:
        quirks = ThesisQuirks.all() if mode == "thesis" else ThesisQuirks.none()
        if mode == "thesis" and controller == "default":
            quirks = quirks.without(*THESIS_CONTROLLER_ONLY_QUIRKS)
    kind = C.THESIS if controller == "thesis" else C.DEFAULT
    if gains is None:
        gains = C.ThesisGains() if kind == C.THESIS else C.DefaultGains()
    if kind == C.THESIS and not isinstance(gains, C.ThesisGains):
        raise CopterlabError("the thesis controller needs ThesisGains")
    if kind == C.DEFAULT and not isinstance(gains, C.DefaultGains):
        raise CopterlabError("the default controller needs DefaultGains")
    if kind == C.DEFAULT and any(getattr(quirks, q) for q in THESIS_CONTROLLER_ONLY_QUIRKS):
        raise CopterlabError(f"the quirks {', '.join(THESIS_CONTROLLER_ONLY_QUIRKS)} apply to "
                             "the thesis controller only")
    return kind, quirks, gains


def _checked_rates(options: SimulationOptions, mode, kind, quirks):
    """(plant, attitude, position) rates [Hz], checked, with their defaults."""
    attitude_rate_hz, position_rate_hz = options.attitude_rate_hz, options.position_rate_hz
    if attitude_rate_hz is None:
        attitude_rate_hz = 100.0 if mode == "thesis" or kind == C.THESIS else 500.0
    if position_rate_hz is None:
        position_rate_hz = 100.0
    plant_rate_hz = _check_number("plant_rate_hz", options.plant_rate_hz)
    attitude_rate_hz = _check_number("attitude_rate_hz", attitude_rate_hz)
    position_rate_hz = _check_number("position_rate_hz", position_rate_hz)
    if quirks.mean_of_two_step_integration and attitude_rate_hz != position_rate_hz:
        raise CopterlabError(
            "the thesis quirk mean_of_two_step_integration integrates a whole position-loop "
            "step with frozen inputs, so the attitude rate must equal the position rate "
            f"(got {attitude_rate_hz} Hz and {position_rate_hz} Hz)")
    return plant_rate_hz, attitude_rate_hz, position_rate_hz


def _checked_limits(checks: FlightChecks, options: SimulationOptions):
    """The numbers of ``checks`` and the initial rotor speed, checked (None kept)."""
    # +inf switches a divergence check off explicitly; NaN would do so silently
    distance = _check_number("divergence_distance_m", checks.divergence_distance_m,
                             allow_inf=True)
    rate = checks.divergence_rate_rad_s
    if rate is not None:
        rate = _check_number("divergence_rate_rad_s", rate, allow_inf=True)
    settle = _check_number("settle_time_s", checks.settle_time_s, strict=False)
    w0 = options.initial_rotor_speed_rad_s
    if w0 is not None:
        w0 = _check_number("initial_rotor_speed_rad_s", w0, strict=False)
    ground = checks.ground_z_m
    if ground is not None and not math.isfinite(ground):
        raise CopterlabError(f"ground_z_m must be finite, got {ground!r}")
    tilt = checks.tilt_exit_rad
    if tilt is not None:
        tilt = _check_number("tilt_exit_rad", tilt)
    return FlightChecks(ground, tilt, distance, rate, settle), w0


def _allocation(vehicle, plant, quirks):
    """(controller mixer, plant mixer matrix, c_T of the rotor unit, rotor unit name)."""
    if quirks.program_allocation and (vehicle.has_rotor_table or plant.has_rotor_table):
        raise CopterlabError("the thesis quirk program_allocation (c_T = c_M = 1, rotor "
                             "'speeds' in √N) cannot fly a vehicle with a rotor table "
                             "(its speeds are in rad/s); switch the quirk off")
    if quirks.program_allocation:
        # c_T = c_M = 1, moment arm l/2 (eq 4.25); rotor "speeds" in √N
        Mprog = mixer_matrix(vehicle.rotor_azimuths_rad, vehicle.arm_length_m / math.sqrt(2.0),
                             vehicle.spin_signs, 1.0, 1.0)
        return Mixer.from_matrix(Mprog), Mprog, 1.0, "sqrt_n"
    # the controller models the rotors with the nominal constants (docs/flight.md)
    return (vehicle.nominal().mixer, plant.mixer.matrix, vehicle.thrust_coefficient_n_s2,
            "rad_s")


def _initial_state(vehicle, model, ref, w0, quirks, unit_ct, ct_ratio):
    """State at the reference start, at rest, level at the reference yaw."""
    n = vehicle.n_rotors
    yaw0 = float(ref[0, 12])
    if w0 is None and not quirks.program_allocation:
        w0 = vehicle.hover_rotor_speed_rad_s  # with a rotor table: its hover root
    elif w0 is None:
        w0 = math.sqrt(vehicle.weight_n / (n * unit_ct))
    else:
        w0 = w0 * ct_ratio
    s0 = np.zeros(N_BODY + n)
    s0[0:3] = ref[0, 0:3]
    if model == FULL:
        s0[6] = math.cos(0.5 * yaw0)
        s0[9] = math.sin(0.5 * yaw0)
    else:
        s0[8] = yaw0
    s0[N_BODY:] = w0
    return s0


def _options_vector(checks: FlightChecks, model, s0, t0, quirks):
    """The kernel's ``O_*`` vector (exit limits with the model's defaults, quirk flags)."""
    tilt_exit_rad = checks.tilt_exit_rad
    if tilt_exit_rad is None:  # the linearised model holds no meaning of tilt: no check
        tilt_exit_rad = math.pi if model == LINEAR else DEFAULT_TILT_EXIT_RAD
    divergence_rate_rad_s = checks.divergence_rate_rad_s
    if divergence_rate_rad_s is None:
        divergence_rate_rad_s = math.inf if model == LINEAR else DEFAULT_DIVERGENCE_RATE_RAD_S
    opt = np.zeros(N_OPTIONS)
    opt[O_GROUND_Z] = s0[2] - 10.0 if checks.ground_z_m is None else checks.ground_z_m
    opt[O_TILT_EXIT_COS] = math.cos(tilt_exit_rad)
    opt[O_MAX_DIST] = checks.divergence_distance_m
    opt[O_MAX_RATE] = min(divergence_rate_rad_s, 1e150)
    opt[O_SETTLE_T] = t0 + checks.settle_time_s
    opt[O_RAMP] = float(quirks.start_up_ramp_motor)
    opt[O_MEAN2] = float(quirks.mean_of_two_step_integration)
    opt[O_CLAMP_NEG_ONLY] = float(quirks.no_rotor_speed_limits)
    opt[O_T0] = t0
    return opt


def build_setup(vehicle, trajectory, *, controller="default", mode="full", quirks=None,
                gains=None, options: SimulationOptions | None = None, payload_kg=0.0,
                plant_vehicle=None, duration_s=None,
                checks: FlightChecks | None = None) -> SimulationSetup:
    """Arrays for :func:`run_kernel` (arguments as :func:`simulate`)."""
    options = SimulationOptions() if options is None else options
    checks = FlightChecks() if checks is None else checks
    kind, quirks, gains = _controller_kind(controller, mode, quirks, gains)
    if not math.isfinite(payload_kg) or payload_kg < 0:
        raise CopterlabError(f"payload_kg must be ≥ 0, got {payload_kg!r}")
    plant_rate_hz, attitude_rate_hz, position_rate_hz = _checked_rates(options, mode, kind,
                                                                       quirks)
    checks, w0 = _checked_limits(checks, options)
    pos_every = _rate_ratio(plant_rate_hz, position_rate_hz, "position loop")
    att_every = _rate_ratio(plant_rate_hz, attitude_rate_hz, "attitude loop")
    if pos_every % att_every:
        raise CopterlabError("the attitude rate must be a multiple of the position rate")
    dt = 1.0 / plant_rate_hz
    if duration_s is None:
        duration_s = trajectory.duration_s
    duration_s = _check_number("duration_s", duration_s)
    n_pos = int(round(duration_s * position_rate_hz))
    if n_pos < 1:
        raise CopterlabError(f"duration_s = {duration_s!r} s is shorter than one "
                             f"position-loop period (1/{position_rate_hz:g} Hz)")
    n_steps = n_pos * pos_every
    t0 = trajectory.start_time_s
    ref = reference_table(trajectory, t0, pos_every * dt, n_pos + 1,
                          quirks.finite_difference_reference)
    plant = plant_vehicle if plant_vehicle is not None else vehicle.with_payload(payload_kg)
    model = LINEAR if quirks.linearised_plant else FULL
    mixer, Mp, unit_ct, rotor_unit = _allocation(vehicle, plant, quirks)
    nominal = vehicle.nominal()
    pp = plant_parameters(plant, frozen_rotors=quirks.start_up_ramp_motor)
    ct_ratio = math.sqrt(vehicle.thrust_coefficient_n_s2 / unit_ct)
    if quirks.no_rotor_speed_limits:
        pp[P_WMIN], pp[P_WMAX] = -1e150, 1e150
        usq = (0.0, 1e300)
    else:
        pp[P_WMIN] = plant.rotor_speed_min_rad_s * ct_ratio
        pp[P_WMAX] = plant.rotor_speed_max_rad_s * ct_ratio
        usq = (pp[P_WMIN] ** 2, pp[P_WMAX] ** 2)
    f_min = 0.1 * vehicle.weight_n if quirks.program_f_min else nominal.min_thrust_n
    cp = C.controller_parameters(
        kind, gains, nominal, limits=C.ControllerLimits(f_min_n=f_min, speed_squared_limits=usq),
        quirks=quirks, yaw0_rad=float(ref[0, 12]))
    s0 = _initial_state(vehicle, model, ref, w0, quirks, unit_ct, ct_ratio)
    opt = _options_vector(checks, model, s0, t0, quirks)
    if quirks.start_up_ramp_motor:
        pp[P_FROZEN_ROTORS] = 1.0
    return SimulationSetup(
        model=model, state0=s0, plant_params=pp, plant_mixer=np.ascontiguousarray(Mp),
        controller=kind, controller_params=cp,
        controller_mixer=np.ascontiguousarray(mixer.matrix),
        controller_inverse=np.ascontiguousarray(mixer.inverse), reference=ref, dt_s=dt,
        n_steps=n_steps, pos_every=pos_every, att_every=att_every, options=opt,
        rotor_unit=rotor_unit, mode=mode, controller_name=controller)


# ------------------------------------------------------------------------ result


@dataclass(frozen=True, eq=False)
class FlightResult:
    """A simulated flight.

    Time series are sampled at the position-loop instants (100 Hz by default) plus the
    last state; arrays have T rows.

    Attributes
    ----------
    time_s : ndarray (T,)
    position_e, velocity_e : ndarray (T, 3)
        [m], [m/s], Earth frame, z up.
    euler_rad : ndarray (T, 3)
        ZXY angles (roll φ, pitch θ, yaw ψ) [rad].
    omega_b : ndarray (T, 3)
        Body rates [rad/s].
    reference_position_e : ndarray (T, 3)
        [m].
    reference_yaw_rad : ndarray (T,)
    command_euler_rad : ndarray (T, 3)
        Commanded ZXY angles [rad].
    thrust_command_n : ndarray (T,)
    torque_command_nm : ndarray (T, 3)
    mass_estimate_kg : ndarray (T,)
        The default controller's hover-thrust mass estimate (0 for the thesis controller).
    rotor_speed : ndarray (T, n)
        Rotor speeds, in ``rotor_unit`` (rad/s; √N with the thesis's c_T = 1).
    rotor_unit : str
    exit_status : ExitStatus
    exit_time_s : float
        Time the flight ended [s] (the trajectory end when completed).
    exit_reason : str
    max_abs_error_m, rms_error_m : ndarray (3,)
        Tracking error |r_d − r| per axis at the position-loop instants [m].
    max_abs_error_after_settle_m : ndarray (3,)
        The same from ``settle_time_s`` on [m].
    max_horizontal_error_m, max_horizontal_error_after_settle_m : float
        max √(e_x² + e_y²) [m].
    max_tilt_rad : float
        Largest angle between b3 and vertical [rad].
    negative_speed_squared_clamps : int
        Rotor updates with a negative ω_d² (thesis quirk ``no_rotor_speed_limits``). The
        name is historical: the signed ω_d² is applied, not clamped; ``rotor_speed``
        shows those rotors as 0.
    saturation_events : int
        Attitude-loop updates in which allocation or a controller limit cut the command.
    steps : int
        Plant steps simulated.
    sim_time_s : float
        Wall-clock time of the kernel [s] (not simulated time).
    mode, controller : str
    settle_time_s : float
    """

    time_s: np.ndarray
    position_e: np.ndarray
    velocity_e: np.ndarray
    euler_rad: np.ndarray
    omega_b: np.ndarray
    reference_position_e: np.ndarray
    reference_yaw_rad: np.ndarray
    command_euler_rad: np.ndarray
    thrust_command_n: np.ndarray
    torque_command_nm: np.ndarray
    mass_estimate_kg: np.ndarray
    rotor_speed: np.ndarray
    rotor_unit: str
    exit_status: ExitStatus
    exit_time_s: float
    exit_reason: str
    max_abs_error_m: np.ndarray
    rms_error_m: np.ndarray
    max_abs_error_after_settle_m: np.ndarray
    max_horizontal_error_m: float
    max_horizontal_error_after_settle_m: float
    max_tilt_rad: float
    negative_speed_squared_clamps: int
    saturation_events: int
    steps: int
    sim_time_s: float
    mode: str
    controller: str
    settle_time_s: float = field(default=3.0)

    @property
    def completed(self) -> bool:
        return self.exit_status is ExitStatus.COMPLETED

    @property
    def error_e(self) -> np.ndarray:
        """Tracking error r_d − r at each sample [m], (T, 3)."""
        return self.reference_position_e - self.position_e

    def to_dict(self) -> dict:
        """The JSON summary of ``copterlab fly --json``."""
        e, r = self.max_abs_error_m, self.rms_error_m
        return {
            "exit_status": self.exit_status.value,
            "exit_time_s": float(self.exit_time_s),
            "exit_reason": self.exit_reason,
            "max_abs_error_m": {"x": float(e[0]), "y": float(e[1]), "z": float(e[2])},
            "rms_error_m": {"x": float(r[0]), "y": float(r[1]), "z": float(r[2])},
            "max_horizontal_error_m": float(self.max_horizontal_error_m),
            "max_abs_error_after_settle_m": {
                "x": float(self.max_abs_error_after_settle_m[0]),
                "y": float(self.max_abs_error_after_settle_m[1]),
                "z": float(self.max_abs_error_after_settle_m[2])},
            "max_tilt_rad": float(self.max_tilt_rad),
            "negative_speed_squared_clamps": int(self.negative_speed_squared_clamps),
            "sim_time_s": float(self.sim_time_s),
            "steps": int(self.steps),
            "mode": self.mode,
            "controller": self.controller,
        }

    def to_dataframe(self):
        """One row per sample; columns with units in their names."""
        import pandas as pd

        cols = {"time_s": self.time_s}
        for i, a in enumerate("xyz"):
            cols[f"{a}_m"] = self.position_e[:, i]
            cols[f"{a}_ref_m"] = self.reference_position_e[:, i]
            cols[f"{a}_error_m"] = self.error_e[:, i]
            cols[f"v{a}_m_s"] = self.velocity_e[:, i]
        for i, a in enumerate(("roll", "pitch", "yaw")):
            cols[f"{a}_rad"] = self.euler_rad[:, i]
            cols[f"{a}_cmd_rad"] = self.command_euler_rad[:, i]
        for i, a in enumerate("pqr"):
            cols[f"{a}_rad_s"] = self.omega_b[:, i]
        cols["yaw_ref_rad"] = self.reference_yaw_rad
        cols["thrust_cmd_n"] = self.thrust_command_n
        for i, a in enumerate("xyz"):
            cols[f"torque_{a}_cmd_nm"] = self.torque_command_nm[:, i]
        cols["mass_estimate_kg"] = self.mass_estimate_kg
        for i in range(self.rotor_speed.shape[1]):
            cols[f"rotor{i + 1}_{self.rotor_unit}"] = self.rotor_speed[:, i]
        return pd.DataFrame(cols)

    def plot(self, directory, prefix: str = "flight", scenario: str | None = None):
        """Write the figures 27-31 analogues as PNGs into ``directory``; returns the paths.
        ``scenario`` names the flight in the titles."""
        from copterlab.report.flight_plots import plot_flight

        return plot_flight(self, directory, prefix=prefix, scenario=scenario)


_DETAIL = {EXIT_DETAIL.NONFINITE: "the state became non-finite",
           EXIT_DETAIL.DISTANCE: "the position error exceeded {dist:g} m",
           EXIT_DETAIL.RATE: "a body rate exceeded {rate:g} rad/s"}


def _exit_reason(status, detail, setup: SimulationSetup, t, s):
    opt = setup.options
    if status == STATUS.RUNNING:
        return "reached the end of the trajectory"
    if status == STATUS.GROUND:
        return f"altitude z = {s[2]:.2f} m fell below the ground at z = {opt[O_GROUND_Z]:.2f} m"
    if status == STATUS.TILT:
        return (f"tilt exceeded {math.degrees(math.acos(opt[O_TILT_EXIT_COS])):.0f}° "
                f"(loss of control)")
    return _DETAIL.get(int(detail), "diverged").format(dist=opt[O_MAX_DIST], rate=opt[O_MAX_RATE])


def run_setup(setup: SimulationSetup, record: bool = True) -> FlightResult:
    """Run the kernel on a :class:`SimulationSetup` and wrap the result."""
    n = setup.plant_mixer.shape[1]
    rows = setup.n_steps // setup.pos_every + 2 if record else 0
    rec = np.zeros((rows, N_REC_FIXED + n))
    summary = np.zeros(N_SUMMARY)
    s = setup.state0.copy()
    t_wall = time.perf_counter()
    clock, tables = kernel_inputs(setup)
    status, steps, nrow = run_kernel(clock, tables, s, setup.plant_params,
                                     setup.controller_params, rec, summary)
    t_wall = time.perf_counter() - t_wall
    return _wrap(setup, rec[:nrow], summary, int(status), int(steps), s, t_wall)


def _wrap(setup, rec, summary, status, steps, s, t_wall) -> FlightResult:
    t0 = setup.options[O_T0]
    count = max(summary[S_COUNT], 1.0)
    t_exit = t0 + steps * setup.dt_s
    return FlightResult(
        time_s=rec[:, R_T].copy(), position_e=rec[:, R_X:R_Z + 1].copy(),
        velocity_e=rec[:, R_VX:R_VZ + 1].copy(), euler_rad=rec[:, R_PHI:R_PSI + 1].copy(),
        omega_b=rec[:, R_P:R_R + 1].copy(), reference_position_e=rec[:, R_XD:R_ZD + 1].copy(),
        reference_yaw_rad=rec[:, R_PSID].copy(),
        command_euler_rad=rec[:, R_PHIC:R_PSIC + 1].copy(),
        thrust_command_n=rec[:, R_F].copy(), torque_command_nm=rec[:, R_TX:R_TZ + 1].copy(),
        mass_estimate_kg=rec[:, R_MHAT].copy(), rotor_speed=rec[:, N_REC_FIXED:].copy(),
        rotor_unit=setup.rotor_unit, exit_status=_STATUS[status], exit_time_s=t_exit,
        exit_reason=_exit_reason(status, summary[S_EXIT_DETAIL], setup, t_exit, s),
        max_abs_error_m=summary[S_MAXE_X:S_MAXE_Z + 1].copy(),
        rms_error_m=np.sqrt(summary[S_SSQ_X:S_SSQ_Z + 1] / count),
        max_abs_error_after_settle_m=summary[S_MAXE_SET_X:S_MAXE_SET_Z + 1].copy(),
        max_horizontal_error_m=float(summary[S_MAX_H]),
        max_horizontal_error_after_settle_m=float(summary[S_MAX_H_SET]),
        max_tilt_rad=float(summary[S_MAX_TILT]),
        negative_speed_squared_clamps=int(summary[S_NEG_CLAMPS]),
        saturation_events=int(summary[S_SAT_EVENTS]), steps=steps, sim_time_s=t_wall,
        mode=setup.mode, controller=setup.controller_name,
        settle_time_s=float(setup.options[O_SETTLE_T] - t0))


def simulate(vehicle=None, trajectory=None, *, controller="default", mode="full",
             quirks=None, gains=None, options: SimulationOptions | None = None,
             payload_kg=0.0, plant_vehicle=None, duration_s=None,
             checks: FlightChecks | None = None, record=True) -> FlightResult:
    """Fly a vehicle along a trajectory.

    Parameters
    ----------
    vehicle : Vehicle, optional
        The nominal vehicle the controller is tuned for (default the thesis vehicle). Its
        ``rotor_table``, if any, acts in the plant only; the controller uses the constant
        c_T, c_M (:meth:`~copterlab.flight.vehicle.Vehicle.nominal`).
    trajectory : PiecewisePolynomial, optional
        Reference (default the thesis square of Table 27).
    controller : {"default", "thesis"}
    mode : {"full", "thesis"}
        Picks the default ``quirks`` (all off / all on).
    quirks : ThesisQuirks, optional
        Override the mode's quirks one by one.
    gains : ThesisGains or DefaultGains, optional
    options : SimulationOptions, optional
        Plant and controller rates, initial rotor speed (default ``SimulationOptions()``:
        1 kHz plant; 100/100 Hz controller for the thesis controller or thesis mode,
        500/100 Hz for the default controller; hover speed).
    payload_kg : float
        Point mass at the centre of mass that the controller is not told about [kg].
    plant_vehicle : Vehicle, optional
        The vehicle actually flown, if it differs from the nominal one (e.g. another
        motor lag, or a rotor table); ``payload_kg`` is then ignored: give
        ``plant.with_payload(kg)``.
    duration_s : float, optional
        Flight time (default: the trajectory's).
    checks : FlightChecks, optional
        Ground, tilt and divergence exits and the settle time of the errors (default
        ``FlightChecks()``: 10 m below the start; 80°, 50 m, 100 rad/s for the full model,
        no tilt or rate exit for the linearised one; 3 s).
    record : bool
        Keep the time series.

    Returns
    -------
    FlightResult

    Raises
    ------
    CopterlabError
        Naming the argument: a rate, ``duration_s`` or ``tilt_exit_rad`` not finite and
        > 0; a divergence limit NaN or ≤ 0 (+inf turns the check off); ``settle_time_s``
        or ``initial_rotor_speed_rad_s`` not finite and ≥ 0; ``mean_of_two_step_integration``
        with an attitude rate other than the position rate; a thesis-controller quirk with
        the default controller; ``program_allocation`` with a rotor table.
    """
    from copterlab.flight.trajectory import thesis_square
    from copterlab.flight.vehicle import thesis_vehicle

    vehicle = thesis_vehicle() if vehicle is None else vehicle
    trajectory = thesis_square() if trajectory is None else trajectory
    setup = build_setup(vehicle, trajectory, controller=controller, mode=mode, quirks=quirks,
                        gains=gains, options=options, payload_kg=payload_kg,
                        plant_vehicle=plant_vehicle, duration_s=duration_s, checks=checks)
    return run_setup(setup, record=record)
