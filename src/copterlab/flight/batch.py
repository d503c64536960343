"""Batched simulation of many vehicles and Monte-Carlo studies.

Every vehicle flies the same model and controller as :func:`copterlab.flight.simulate.simulate`,
without time series: only the exit status and the error statistics are kept, so memory stays
at a few hundred bytes per vehicle. Vehicles differ by their plant parameters (mass,
inertia, motor lag, …) and their controller parameters (gains); the trajectory, the rates
and the mixers are shared. Vehicles run in parallel over numba threads
(``numba.set_num_threads`` picks how many).

Two kernels: the full model with the default controller runs the tiled structure-of-arrays
kernel below (vehicles in tiles of ``LANES``, loops over the lanes vectorised, the same
scalar functions as the single kernel, results identical to the last bit); every other
configuration runs :func:`~copterlab.flight.simulate.run_kernel` per vehicle. A vehicle with a
measured rotor table (``Vehicle.rotor_table``) is supported through the per-vehicle kernel
(the table sits in each plant parameter row; the tiled kernel is for constant coefficients).
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass, field

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.flight import controllers as C
from copterlab.flight import mixer as MX
from copterlab.flight.dynamics import (
    FULL,
    N_BODY,
    P_DRAG,
    P_FROZEN_ROTORS,
    P_G,
    P_JX,
    P_JY,
    P_JZ,
    P_MASS,
    P_TABLE_COUNT,
    P_TM,
    P_WMAX,
    P_WMIN,
    _rk4_body,
    _rotor_lag,
    lag_factors,
)
from copterlab.flight.layout import STATUS, TILE, tile_fields
from copterlab.flight.loop import advance, exit_code, row_after, ticks, tilt_cos
from copterlab.flight.simulate import (
    _STATUS,
    N_REC_FIXED,
    N_SUMMARY,
    O_CLAMP_NEG_ONLY,
    O_MEAN2,
    O_RAMP,
    O_SETTLE_T,
    O_T0,
    S_COUNT,
    S_EXIT_DETAIL,
    S_MAX_H,
    S_MAX_H_SET,
    S_MAX_TILT,
    S_MAXE_SET_X,
    S_MAXE_SET_Y,
    S_MAXE_SET_Z,
    S_MAXE_X,
    S_MAXE_Y,
    S_MAXE_Z,
    S_SAT_EVENTS,
    S_SSQ_X,
    S_SSQ_Y,
    S_SSQ_Z,
    ExitStatus,
    SimulationSetup,
    _errors,
    build_setup,
    error_stats,
    exit_limits,
    kernel_inputs,
    run_kernel,
)
from copterlab.memory import check_memory
from copterlab.numbers import check_seed, random_generator
from copterlab.physics.rotation import _quat_to_matrix_core

# R_eb of a quaternion: the same function as the single kernel's (physics.rotation), compiled
# without the zero-division check so that the loops over vehicles vectorise.
_quat_to_matrix = numba.njit(cache=True, error_model="numpy", inline="always")(
    _quat_to_matrix_core)


BatchOut = namedtuple("BatchOut", "status steps summary")
"""Per-vehicle outcome arrays of a batch kernel: status code (N,), steps (N,), summary
(N, N_SUMMARY)."""


@numba.njit(cache=True, parallel=True)
def _batch_kernel(clock, tab, S0, PP, CP, out):
    """Every vehicle through :func:`~copterlab.flight.simulate.run_kernel` (numba threads)."""
    nv = S0.shape[0]
    n = tab.Mp.shape[1]
    status, steps, summary = out  # (a prange body's stores into a tuple's arrays are lost)
    for v in numba.prange(nv):
        s = S0[v].copy()
        rec = np.empty((0, N_REC_FIXED + n))
        summ = np.zeros(N_SUMMARY)
        st, k, _ = run_kernel(clock, tab, s, PP[v], CP[v], rec, summ)
        status[v] = st
        steps[v] = k
        for i in range(N_SUMMARY):
            summary[v, i] = summ[i]


# ------------------------------------------------------------------ tiled (SIMD) kernel
#
# The common case — full model, default controller, no thesis integration quirks — runs a
# structure-of-arrays kernel: vehicles are packed in tiles of ``LANES`` and every per-field
# value of a tile is contiguous (``X[tile, field, lane]`` flattened), so the loops over the
# lanes of a tile vectorise (AVX2: 4 vehicles per instruction). Fixed field offsets are
# compile-time constants, which lets LLVM prove that the fields do not overlap. The loops call
# the same scalar functions as the single-vehicle kernel (``dynamics._rk4_body``,
# ``dynamics._rotor_lag``, ``controllers.attitude_torque``, ``controllers.rotor_feedback``,
# ``mixer.priority_allocation``, ``controllers.position_core``, ``simulate.error_stats``) in
# the same order, so a batched vehicle reproduces its single run to the last bit. Two
# shortcuts keep that exactness (benchmarks/HISTORY.md, "Batch speed-up"): the wrench at the
# start of a step is the previous step's end wrench (the same sums of the same speeds), and
# the attitude update runs first without its rarely active limits (the allocation's fast
# pass), repeated in full for a tile where one would act.
#
# One code path for every rotor count: the mixers enter as flat tuples (``tile_mixers``), so
# n is a compile-time constant of each compiled kernel. numba compiles one specialisation per
# n (cached); in each, LLVM unrolls the loops over the rotors inside the loops over the lanes,
# which keeps the wrench sums and the allocation in vector registers. (A run-time n would
# leave a loop inside the lane loop and stop its vectorisation.)

LANES = 16
"""Vehicles per tile."""
TILES_PER_GROUP = 2
"""Tiles one thread flies through the whole time loop before the next (cache-sized)."""

@numba.njit(cache=True)
def _state_field(i):
    """Tile field of entry i of the single-vehicle state vector."""
    return i if i < N_BODY else TILE.ROT + (i - N_BODY)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _wrench_add2(w, m, uh, u1):
    """The wrench sums at τ = dt/2 and dt (8) plus one rotor's column m = M[:, i] times
    ω|ω| (the sums at τ = 0 are the step before's at τ = dt)."""
    return (w[0] + m[0] * uh, w[1] + m[1] * uh, w[2] + m[2] * uh, w[3] + m[3] * uh,
            w[4] + m[0] * u1, w[5] + m[1] * u1, w[6] + m[2] * u1, w[7] + m[3] * u1)


def initial_wrench(Mp, rotor_speeds):
    """(f, τx, τy, τz) = M·ω|ω| of the rotor speeds, summed over the rotors in order from
    0.0 (the additions of ``dynamics._rotor_wrenches``, so the value is bit-identical)."""
    w = [0.0, 0.0, 0.0, 0.0]
    for i in range(Mp.shape[1]):
        u = float(rotor_speeds[i]) * abs(float(rotor_speeds[i]))
        for r in range(4):
            w[r] = w[r] + float(Mp[r, i]) * u
    return np.array(w)


def tile_mixers(setup):
    """The mixers of a tiled flight as flat tuples of floats (the same numbers as the
    setup's arrays): the plant mixer's n columns (f, τx, τy, τz per unit ω|ω|, rotor i at
    4i … 4i + 3) and the controller's M⁺ by rows (``mixer.inverse_entry``).

    Their length is part of the kernel's type, so numba compiles (and caches) one tiled
    kernel per rotor count with every rotor loop unrolled inside the loops over vehicles:
    one source for every n, specialised by the compiler. (Flat, because a prange loop does
    not take nested tuples.)"""
    return (tuple(float(x) for x in setup.plant_mixer.T.ravel()),
            tuple(float(x) for x in setup.controller_inverse.ravel()))


@numba.njit(cache=True, error_model="numpy", inline="always")
def _lane_exit(total, pos, qxy, w, ref_pos, min_tilt_cos, alive, lim):
    """The exit checks of one lane after a plant step (``flight.loop.exit_code``, selects).

    ``total`` = sum of the state entries (non-finite iff an entry is); returns (status code,
    exit detail, new running minimum of cos tilt); code ``STATUS.RUNNING`` while flying or
    for a lane that is not alive."""
    finite = math.isfinite(total)
    tc = tilt_cos(qxy[0], qxy[1]) if finite else 1.0
    mt = tc if (alive and tc < min_tilt_cos) else min_tilt_cos
    ex = pos[0] - ref_pos[0]
    ey = pos[1] - ref_pos[1]
    ez = pos[2] - ref_pos[2]
    d2 = ex * ex + ey * ey + ez * ez
    rate2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    code, det = exit_code(finite, pos[2], tc, d2, rate2, STATUS.RUNNING, lim)
    return (code if alive else STATUS.RUNNING), det, mt


@numba.njit(cache=True, inline="always")
def _get3(T, b, f):
    """Fields f, f + 1, f + 2 of lane b."""
    L = LANES
    return T[b + f * L], T[b + (f + 1) * L], T[b + (f + 2) * L]


@numba.njit(cache=True, inline="always")
def _get4(T, b, f):
    return _get3(T, b, f) + (T[b + (f + 3) * LANES],)


@numba.njit(cache=True, inline="always")
def _get8(T, b, f):
    return _get4(T, b, f) + _get4(T, b, f + 4)


@numba.njit(cache=True, inline="always")
def _get9(T, b, f):
    return _get8(T, b, f) + (T[b + (f + 8) * LANES],)


@numba.njit(cache=True, inline="always")
def _put3(T, b, f, x, y, z):
    """Fields f, f + 1, f + 2 of lane b = x, y, z."""
    L = LANES
    T[b + f * L] = x
    T[b + (f + 1) * L] = y
    T[b + (f + 2) * L] = z


@numba.njit(cache=True, inline="always")
def _put9(T, b, f, v):
    """Fields f … f + 8 of lane b = the 9-tuple v."""
    _put3(T, b, f, v[0], v[1], v[2])
    _put3(T, b, f + 3, v[3], v[4], v[5])
    _put3(T, b, f + 6, v[6], v[7], v[8])


@numba.njit(cache=True, inline="always")
def _put12(T, b, f, v):
    """Fields f … f + 11 of lane b = the 12-tuple v."""
    _put9(T, b, f, (v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]))
    _put3(T, b, f + 9, v[9], v[10], v[11])


@numba.njit(cache=True, inline="always")
def _error_stats_lane(T, b):
    """The 12 error statistics of lane ``b`` (simulate.error_stats order)."""
    return _get4(T, b, TILE.SUM) + _get8(T, b, TILE.SUM + 4)


@numba.njit(cache=True)
def _store_error_stats(summ, T, b):
    """Copy lane ``b``'s error statistics from the tile into its summary row."""
    (summ[S_MAXE_X], summ[S_MAXE_Y], summ[S_MAXE_Z], summ[S_SSQ_X], summ[S_SSQ_Y],
     summ[S_SSQ_Z], summ[S_COUNT], summ[S_MAXE_SET_X], summ[S_MAXE_SET_Y], summ[S_MAXE_SET_Z],
     summ[S_MAX_H], summ[S_MAX_H_SET]) = _error_stats_lane(T, b)



@numba.njit(cache=True, error_model="numpy", inline="always")
def _lane_attitude(T, b, inv, fast):
    """The attitude update of lane ``b``: controllers.attitude_torque, the mixer's priority
    allocation (``mixer.priority_allocation`` with M⁺ = ``inv``, the flat tuple of its n
    rows; ω² into the tile's ω² block), controllers.rotor_feedback and the plant's speed
    limits into the command block. Returns (cut, slow).

    ``fast`` = True skips the torque sat_gd and takes the allocation's fast pass (no
    roll/pitch scale, k = f, no yaw bound) and reports instead in ``slow`` whether any of
    these limits would act (their factors are then exactly 1, so without a flag the result
    is the full update's to the last bit, with nothing cut); ``fast`` = False is the full
    update."""
    L = LANES
    n = MX.inverse_rows(inv)
    fr0 = TILE.ROT * L
    fc0 = fr0 + n * L
    fu0 = fc0 + n * L
    if fast:
        tx, ty, tz = _lane_attitude_torque_unsaturated(T, b, L)
        txy = T[b + TILE.TAUXY * L]
        slow = 1 if (abs(tx) > txy or abs(ty) > txy or abs(tz) > T[b + TILE.TAUZ * L]) else 0
    else:
        tx, ty, tz = _lane_attitude_torque(T, b, L)
        slow = 0
    cut, slow_alloc = MX.priority_allocation(inv, (T[b + TILE.FD * L], tx, ty, tz),
                                             T[b + TILE.USQLO * L], T[b + TILE.USQHI * L],
                                             T, fu0 + b, L, fast)
    K = T[b + TILE.KFB * L]
    wlo = T[b + TILE.WMINC * L]
    whi = T[b + TILE.WMAXC * L]
    pl = T[b + TILE.WMIN * L]
    ph = T[b + TILE.WMAX * L]
    for i in range(n):
        c = C.rotor_feedback(T[fu0 + i * L + b], T[fr0 + i * L + b], K, wlo, whi)
        T[fc0 + i * L + b] = min(max(c, pl), ph)
    return cut, slow | slow_alloc


@numba.njit(cache=True, inline="always")
def _lane_attitude_inputs(T, i0, L):
    """The attitude update's inputs for lane ``i0`` of a tile (fields ``L`` apart): R_eb,
    ω_b, R_d, ω_d, J, k_p, k_d, as :func:`controllers.attitude_torque` takes them."""
    return (_quat_to_matrix(T[i0 + TILE.QW * L], T[i0 + TILE.QX * L], T[i0 + TILE.QY * L],
                            T[i0 + TILE.QZ * L]),
            (T[i0 + TILE.WX * L], T[i0 + TILE.WY * L], T[i0 + TILE.WZ * L]),
            (T[i0 + (TILE.RD + 0) * L], T[i0 + (TILE.RD + 1) * L], T[i0 + (TILE.RD + 2) * L],
             T[i0 + (TILE.RD + 3) * L], T[i0 + (TILE.RD + 4) * L], T[i0 + (TILE.RD + 5) * L],
             T[i0 + (TILE.RD + 6) * L], T[i0 + (TILE.RD + 7) * L], T[i0 + (TILE.RD + 8) * L]),
            (T[i0 + TILE.WDX * L], T[i0 + TILE.WDY * L], T[i0 + TILE.WDZ * L]),
            (T[i0 + TILE.CJX * L], T[i0 + TILE.CJY * L], T[i0 + TILE.CJZ * L]),
            (T[i0 + TILE.KPAX * L], T[i0 + TILE.KPAY * L], T[i0 + TILE.KPAZ * L]),
            (T[i0 + TILE.KDAX * L], T[i0 + TILE.KDAY * L], T[i0 + TILE.KDAZ * L]))


@numba.njit(cache=True, inline="always")
def _lane_attitude_torque_unsaturated(T, i0, L):
    """controllers.attitude_torque_unsaturated for lane ``i0`` of a tile."""
    r, w, rd, wd, j, kp, kd = _lane_attitude_inputs(T, i0, L)
    return C.attitude_torque_unsaturated(r, w, rd, wd, j, kp, kd)


@numba.njit(cache=True, inline="always")
def _lane_attitude_torque(T, i0, L):
    """controllers.attitude_torque for lane ``i0`` of a tile (fields ``L`` apart)."""
    r, w, rd, wd, j, kp, kd = _lane_attitude_inputs(T, i0, L)
    return C.attitude_torque(r, w, rd, wd, j, kp, kd, T[i0 + TILE.TAUXY * L], T[i0 + TILE.TAUZ * L])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _tile_position(T, n, Mc, refrow, trig, dt_pos, settled):
    """The position loop of every lane of tile T (``controllers.position_core``) and the
    error statistics of the sample (``simulate.error_stats``), lane-wise (vectorised).
    ``trig`` = (cos ψ_d, sin ψ_d) of the shared reference row ``refrow``."""
    L = LANES
    fr0 = TILE.ROT * L
    for b in range(L):
        T[TILE.FMEAS * L + b] = 0.0
    for i in range(n):
        c0 = Mc[0, i]
        fr = fr0 + i * L
        for b in range(L):
            T[TILE.FMEAS * L + b] += c0 * T[fr + b] * T[fr + b]
    for b in range(L):
        qw, qx, qy, qz = _get4(T, b, TILE.QW)
        r = _quat_to_matrix(qw, qx, qy, qz)
        px, py, pz = _get3(T, b, TILE.PX)
        vel = _get3(T, b, TILE.VX)
        (m_hat, ix, iy, iz, f, rd, wxd, wyd, wzd, _, _, _, _, _, _) = C.position_core(
            (px, py, pz), vel, (r[2], r[5], r[8]), T[b + TILE.FMEAS * L], refrow,
            _get8(T, b, TILE.LIM), _get9(T, b, TILE.GAIN), _get8(T, b, TILE.MEM), dt_pos,
            T[b + TILE.TANT * L], trig[0], trig[1])
        T[b + TILE.MEM * L] = 1.0
        T[b + (TILE.MEM + 1) * L] = m_hat
        _put3(T, b, TILE.MEM + 2, vel[0], vel[1], vel[2])
        _put3(T, b, TILE.MEM + 5, ix, iy, iz)
        T[b + TILE.FD * L] = f
        _put9(T, b, TILE.RD, rd)
        _put3(T, b, TILE.WDX, wxd, wyd, wzd)
        st = error_stats(_error_stats_lane(T, b), refrow[0] - px, refrow[1] - py,
                         refrow[2] - pz, settled)
        _put12(T, b, TILE.SUM, st)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _tile_attitude(T, inv):
    """The attitude update of every lane of tile T (vectorised): first without the rarely
    active limits (torque sat_gd, roll/pitch scale, yaw bound, collective bounds: 16 of the
    20 divisions of a quadrotor); a lane that reaches one (or is near a collective bound)
    flags the tile, which then runs the full update (both give the same numbers where no
    limit is active: the limits' factors are exactly 1 then, and the fast pass cuts
    nothing, so only the full update counts cuts)."""
    L = LANES
    nslow = 0
    for b in range(L):
        _, slow = _lane_attitude(T, b, inv, True)
        nslow += slow
    if nslow != 0:
        for b in range(L):
            cut, _ = _lane_attitude(T, b, inv, False)
            alive = T[TILE.ALIVE * L + b] != 0.0
            T[TILE.SATN * L + b] += 1.0 if (alive and cut != 0) else 0.0


@numba.njit(cache=True, error_model="numpy", inline="always")
def _lane_body(T, b, w0, wh, w1, dt):
    """RK4 of lane b's rigid body (``dynamics._rk4_body``) with the wrenches at τ = 0, dt/2
    and dt; stores the new state and returns it (13 values)."""
    vx, vy, vz = _get3(T, b, TILE.VX)
    qw, qx, qy, qz = _get4(T, b, TILE.QW)
    wx, wy, wz = _get3(T, b, TILE.WX)
    (dpx, dpy, dpz, nvx, nvy, nvz, nqw, nqx, nqy, nqz, nwx, nwy, nwz) = _rk4_body(
        (vx, vy, vz), (qw, qx, qy, qz), (wx, wy, wz), w0, wh, w1, _get9(T, b, TILE.MINV), dt)
    px = T[b + TILE.PX * LANES] + dpx
    py = T[b + TILE.PY * LANES] + dpy
    pz = T[b + TILE.PZ * LANES] + dpz
    _put3(T, b, TILE.PX, px, py, pz)
    _put3(T, b, TILE.VX, nvx, nvy, nvz)
    _put3(T, b, TILE.QW, nqw, nqx, nqy)
    T[b + TILE.QZ * LANES] = nqz
    _put3(T, b, TILE.WX, nwx, nwy, nwz)
    return px, py, pz, nvx, nvy, nvz, nqw, nqx, nqy, nqz, nwx, nwy, nwz


@numba.njit(cache=True, error_model="numpy", inline="always")
def _state_sum(x):
    """Σ of the 13 rigid-body entries in the single kernel's order (left to right)."""
    total = 0.0
    for q in x:
        total += q
    return total


@numba.njit(cache=True, error_model="numpy", inline="always")
def _lane_checks(T, b, state, rotor_sum_from, ref_pos, lim):
    """Exit checks of lane b after its plant step (``_lane_exit``): stores the new running
    minimum of cos tilt, the status code and the detail; returns the code. ``state`` is the
    13-entry body state; its sum continues over ``rotor_sum_from`` (the rotor speeds' sum
    start: the body sum plus the rotor speeds, in the single kernel's order)."""
    L = LANES
    code, det, mt = _lane_exit(rotor_sum_from, (state[0], state[1], state[2]),
                               (state[7], state[8]), (state[10], state[11], state[12]),
                               ref_pos, T[b + TILE.MINTC * L], T[b + TILE.ALIVE * L] != 0.0,
                               lim)
    T[b + TILE.MINTC * L] = mt
    T[b + TILE.NEWST * L] = code
    T[b + TILE.DETAIL * L] = det
    return code


@numba.njit(cache=True, error_model="numpy", inline="always")
def _tile_plant(T, m, dt, ref_pos, lim):
    """Plant step and exit checks of a tile in one fused lane loop (vectorised): per rotor
    the closed-form lag (``dynamics._rotor_lag``) and its column of the plant mixer times
    ω|ω| added to the wrench sums at τ = dt/2 and dt, then RK4 of the body, the state sum
    and the exit checks. ``m`` is the plant mixer as the flat tuple of its n columns: n is a
    compile-time constant (from the tuple's length), so the rotor loops unroll inside the
    lane loop and the wrench sums stay in registers. The wrench at τ = 0 is the last step's
    wrench at τ = dt (the same sums of the same rotor speeds, ω|ω| of the speed the lag
    ended on). Returns Σ of the exit codes."""
    L = LANES
    n = len(m) // 4
    fr0 = TILE.ROT * L
    fc0 = fr0 + n * L
    anyexit = 0
    for b in range(L):
        ah = T[TILE.AH * L + b]
        af = T[TILE.AF * L + b]
        w0 = _get4(T, b, TILE.WRENCH)
        acc = (0.0,) * 8
        for i in range(n):
            _, uh, u1, r = _rotor_lag(T[fr0 + i * L + b], T[fc0 + i * L + b], ah, af)
            acc = _wrench_add2(acc, (m[4 * i], m[4 * i + 1], m[4 * i + 2], m[4 * i + 3]), uh, u1)
            T[fr0 + i * L + b] = r
        w1 = (acc[4], acc[5], acc[6], acc[7])
        _put3(T, b, TILE.WRENCH, w1[0], w1[1], w1[2])
        T[b + (TILE.WRENCH + 3) * L] = w1[3]
        x = _lane_body(T, b, w0, (acc[0], acc[1], acc[2], acc[3]), w1, dt)
        total = _state_sum(x)
        for i in range(n):  # the rotor speeds after the body, in the single kernel's order
            total += T[fr0 + i * L + b]
        anyexit += _lane_checks(T, b, x, total, ref_pos, lim)
    return anyexit


@numba.njit(cache=True, error_model="numpy", inline="always")
def _tile_retire(T, v0, k, S0, wrench0, out, alive_count, tt):
    """Lanes of tile ``tt`` that exited this step (plant step k): outcome into ``out`` (the
    statistics so far), then parked on the (finite) initial state, no longer flown."""
    L = LANES
    for b in range(L):
        code = T[TILE.NEWST * L + b]
        if code == STATUS.RUNNING:
            continue
        v = v0 + b
        out.status[v] = int(code)
        out.steps[v] = k + 1
        out.summary[v, S_MAX_TILT] = math.acos(min(max(T[TILE.MINTC * L + b], -1.0), 1.0))
        out.summary[v, S_SAT_EVENTS] += T[TILE.SATN * L + b]
        _store_error_stats(out.summary[v], T, b)
        if int(code) == STATUS.DIVERGED:
            out.summary[v, S_EXIT_DETAIL] = T[TILE.DETAIL * L + b]
        T[TILE.ALIVE * L + b] = 0.0
        alive_count[tt] -= 1
        for i in range(S0.shape[0]):
            T[_state_field(i) * L + b] = S0[i]
        for q in range(4):
            T[(TILE.WRENCH + q) * L + b] = wrench0[q]


@numba.njit(cache=True)
def _tile_finish(T, v0, n, clock, tab, out):
    """Lanes still flying at the end: the final error sample and the outcome."""
    L = LANES
    sbuf = np.empty(N_BODY + n)
    jlast = tab.ref.shape[0] - 1
    t_end = tab.opt[O_T0] + clock.n_steps * clock.dt
    for b in range(L):
        if T[TILE.ALIVE * L + b] == 0.0:
            continue
        v = v0 + b
        for i in range(N_BODY + n):
            sbuf[i] = T[_state_field(i) * L + b]
        _store_error_stats(out.summary[v], T, b)
        _errors(out.summary[v], t_end, sbuf, tab.ref[jlast], tab.opt[O_SETTLE_T], FULL)
        out.summary[v, S_MAX_TILT] = math.acos(min(max(T[TILE.MINTC * L + b], -1.0), 1.0))
        out.summary[v, S_SAT_EVENTS] += T[TILE.SATN * L + b]
        out.status[v] = STATUS.RUNNING
        out.steps[v] = clock.n_steps


@numba.njit(cache=True, error_model="numpy")
def _fly_group(X, ta, tb, alive_count, clock, tab, plant, inverse, CP, S0, W0, out):
    """Fly tiles ta … tb − 1 of X through the whole flight (the step of flight.loop).
    ``plant``, ``inverse``: the mixers as :func:`tile_mixers` gives them (their length
    specialises the compiled kernel to the rotor count)."""
    L = LANES
    n = len(plant) // 4
    nf = tile_fields(n)
    ref = tab.ref
    dt_pos = clock.dt * clock.pos_every
    t0 = tab.opt[O_T0]
    lim = exit_limits(tab.opt)
    jlast = ref.shape[0] - 1
    trig = (1.0, 0.0)
    refrow = (0.0,) * 13
    settled = False
    for tt in range(ta, tb):  # tan(tilt_max) as the single kernel computes it
        for b in range(L):
            X[(tt * nf + TILE.TANT) * L + b] = math.tan(CP[tt * L + b, C.C_TILT_MAX])
    cpos = 0
    catt = 0
    j = 0
    for k in range(clock.n_steps):
        pos_now, att_now = ticks(cpos, catt)
        jr = row_after(cpos, j, clock.pos_every, jlast)
        ref_pos = (ref[jr, 0], ref[jr, 1], ref[jr, 2])
        if pos_now:  # the shared trajectory: once per tick for all vehicles
            trig = (math.cos(ref[j, 12]), math.sin(ref[j, 12]))
            refrow = (ref[j, 0], ref[j, 1], ref[j, 2], ref[j, 3], ref[j, 4], ref[j, 5],
                      ref[j, 6], ref[j, 7], ref[j, 8], ref[j, 9], ref[j, 10], ref[j, 11],
                      ref[j, 13])
            settled = t0 + k * clock.dt >= tab.opt[O_SETTLE_T] - 1e-9
        for tt in range(ta, tb):
            if alive_count[tt] == 0:
                continue
            T = X[tt * nf * L:(tt + 1) * nf * L]  # one tile (a view: fields do not alias)
            if pos_now:
                _tile_position(T, n, tab.Mc, refrow, trig, dt_pos, settled)
            if att_now:
                _tile_attitude(T, inverse)
            if _tile_plant(T, plant, clock.dt, ref_pos, lim) != 0:
                _tile_retire(T, tt * L, k, S0, W0, out, alive_count, tt)
        cpos, catt, j = advance(cpos, catt, j, clock.pos_every, clock.att_every)
    for tt in range(ta, tb):  # vehicles still flying: final sample
        _tile_finish(X[tt * nf * L:(tt + 1) * nf * L], tt * L, n, clock, tab, out)


@numba.njit(cache=True, parallel=True)
def _tiled_kernel(X, alive_count, clock, tab, plant, inverse, CP, S0, W0, out):
    """Threads take groups of TILES_PER_GROUP tiles through the whole flight."""
    ntiles = alive_count.shape[0]
    ngroups = (ntiles + TILES_PER_GROUP - 1) // TILES_PER_GROUP
    for g in numba.prange(ngroups):
        ta = g * TILES_PER_GROUP
        tb = min(ntiles, ta + TILES_PER_GROUP)
        _fly_group(X, ta, tb, alive_count, clock, tab, plant, inverse, CP, S0, W0, out)


@numba.njit(cache=True)
def _lag_all(PP, dt, ah, af):
    for v in range(PP.shape[0]):
        ah[v], af[v] = lag_factors(PP[v], dt)


def _tiled_supported(setup, PP) -> bool:
    """The tiled kernel covers the full model with the default controller (no thesis
    integration quirks) and constant rotor coefficients; everything else — including a
    measured rotor table — runs the per-vehicle kernel."""
    opt = setup.options
    return (setup.model == FULL and setup.controller == C.DEFAULT and opt[O_MEAN2] == 0.0
            and opt[O_RAMP] == 0.0 and opt[O_CLAMP_NEG_ONLY] == 0.0
            and not np.any(PP[:, P_FROZEN_ROTORS] != 0.0)
            and not np.any(PP[:, P_TABLE_COUNT] > 1.0))


def _pack(setup, PP, CP):
    """Tile array X (flattened (tiles, fields, LANES)), padded to whole tiles; padding lanes
    are not alive."""
    nv = PP.shape[0]
    n = setup.plant_mixer.shape[1]
    nf = tile_fields(n)
    ntiles = -(-nv // LANES)
    nvp = ntiles * LANES
    pad = np.concatenate([np.arange(nv), np.zeros(nvp - nv, dtype=np.int64)])
    P = PP[pad]
    Cq = CP[pad]
    X = np.zeros((nf, nvp))
    s0 = setup.state0
    for i in range(N_BODY):
        X[i] = s0[i]
    ah = np.empty(nvp)
    af = np.empty(nvp)
    _lag_all(P, setup.dt_s, ah, af)
    X[TILE.MINV] = 1.0 / P[:, P_MASS]
    X[TILE.DRAG] = P[:, P_DRAG]
    X[TILE.G] = P[:, P_G]
    X[TILE.JX], X[TILE.JY], X[TILE.JZ] = P[:, P_JX], P[:, P_JY], P[:, P_JZ]
    X[TILE.IJX], X[TILE.IJY], X[TILE.IJZ] = 1.0 / P[:, P_JX], 1.0 / P[:, P_JY], 1.0 / P[:, P_JZ]
    X[TILE.AH], X[TILE.AF] = ah, af
    X[TILE.ALIVE] = (np.arange(nvp) < nv).astype(np.float64)
    X[TILE.MINTC] = 1.0
    X[TILE.WMIN], X[TILE.WMAX] = P[:, P_WMIN], P[:, P_WMAX]
    X[TILE.CJX], X[TILE.CJY], X[TILE.CJZ] = Cq[:, C.C_JX], Cq[:, C.C_JY], Cq[:, C.C_JZ]
    X[TILE.KPAX], X[TILE.KPAY], X[TILE.KPAZ] = Cq[:, C.C_KPA_X], Cq[:, C.C_KPA_Y], Cq[:, C.C_KPA_Z]
    X[TILE.KDAX], X[TILE.KDAY], X[TILE.KDAZ] = Cq[:, C.C_KDA_X], Cq[:, C.C_KDA_Y], Cq[:, C.C_KDA_Z]
    X[TILE.TAUXY], X[TILE.TAUZ] = Cq[:, C.C_TAU_XY], Cq[:, C.C_TAU_Z]
    X[TILE.KFB] = Cq[:, C.C_ROTOR_FB]
    X[TILE.WMINC] = np.sqrt(Cq[:, C.C_USQ_MIN])
    X[TILE.WMAXC] = np.sqrt(Cq[:, C.C_USQ_MAX])
    X[TILE.USQLO], X[TILE.USQHI] = Cq[:, C.C_USQ_MIN], Cq[:, C.C_USQ_MAX]
    for i, c in enumerate((C.C_G, C.C_MASS, C.C_MASS_TAU, C.C_MASS_RATIO_MIN,
                           C.C_MASS_RATIO_MAX, C.C_FMIN, C.C_FMAX, C.C_I_LIMIT)):
        X[TILE.LIM + i] = Cq[:, c]
    for i, c in enumerate((C.C_KPX, C.C_KPY, C.C_KPZ, C.C_KDX, C.C_KDY, C.C_KDZ, C.C_KIX,
                           C.C_KIY, C.C_KIZ)):
        X[TILE.GAIN + i] = Cq[:, c]
    X[TILE.WRENCH:TILE.WRENCH + 4] = initial_wrench(setup.plant_mixer, s0[N_BODY:])[:, None]
    for i in range(n):
        w0 = s0[N_BODY + i]
        X[TILE.ROT + i] = w0
        # the first command, clamped to the plant's limits as run_kernel does
        X[TILE.ROT + n + i] = np.minimum(np.maximum(w0, X[TILE.WMIN]), X[TILE.WMAX])
        X[TILE.ROT + 2 * n + i] = w0 * w0
    # (fields, vehicles) → (tiles, fields, lanes)
    X = np.ascontiguousarray(X.reshape(nf, ntiles, LANES).transpose(1, 0, 2)).ravel()
    return X, ntiles, np.ascontiguousarray(Cq)


def _run_tiled(setup, PP, CP, status, steps, summary):
    nv = PP.shape[0]
    X, ntiles, Cq = _pack(setup, PP, CP)
    nvp = ntiles * LANES
    alive = np.full(ntiles, LANES, dtype=np.int64)
    alive[-1] = nv - (ntiles - 1) * LANES
    st = np.zeros(nvp, dtype=np.int64)
    sp = np.zeros(nvp, dtype=np.int64)
    sm = np.zeros((nvp, N_SUMMARY))
    clock, tables = kernel_inputs(setup)
    _tiled_kernel(X, alive, clock, tables, *tile_mixers(setup), Cq, setup.state0,
                  initial_wrench(setup.plant_mixer, setup.state0[N_BODY:]), BatchOut(st, sp, sm))
    status[:] = st[:nv]
    steps[:] = sp[:nv]
    summary[:] = sm[:nv]


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Outcome of N simulated vehicles.

    Attributes
    ----------
    exit_status : ndarray of object (N,)
        :class:`~copterlab.flight.simulate.ExitStatus` per vehicle.
    exit_time_s : ndarray (N,)
    max_abs_error_m, rms_error_m, max_abs_error_after_settle_m : ndarray (N, 3)
        Tracking errors per axis [m] (position-loop instants).
    max_horizontal_error_m, max_horizontal_error_after_settle_m : ndarray (N,)
    max_tilt_rad : ndarray (N,)
    steps : ndarray (N,) of int
        Plant steps simulated per vehicle.
    """

    exit_status: np.ndarray
    exit_time_s: np.ndarray
    max_abs_error_m: np.ndarray
    rms_error_m: np.ndarray
    max_abs_error_after_settle_m: np.ndarray
    max_horizontal_error_m: np.ndarray
    max_horizontal_error_after_settle_m: np.ndarray
    max_tilt_rad: np.ndarray
    steps: np.ndarray

    @property
    def vehicles(self) -> int:
        return int(self.exit_status.shape[0])

    @property
    def failed(self) -> np.ndarray:
        """True where the flight did not complete (crash, divergence, tilt limit)."""
        return np.array([s is not ExitStatus.COMPLETED for s in self.exit_status])

    @property
    def failure_rate(self) -> float:
        return float(np.mean(self.failed)) if self.vehicles else 0.0


def run_batch(setup: SimulationSetup, plant_params: np.ndarray, controller_params: np.ndarray,
              chunk: int = 1000, progress=None) -> BatchResult:
    """Fly N vehicles that share ``setup`` except for their parameter rows.

    Parameters
    ----------
    setup : SimulationSetup
        From :func:`~copterlab.flight.simulate.build_setup` for the nominal vehicle.
    plant_params : ndarray (N, 11 + 3k)
        Plant parameter rows (``dynamics.P_*``; a rotor table of k points in every row).
    controller_params : ndarray (N, N_CTRL_PARAMS)
        Controller parameter rows (``controllers.C_*``).
    chunk : int
        Vehicles per kernel call (progress granularity; Ctrl-C stops between chunks).
    progress : callable(done, total), optional
        Called after each chunk.
    """
    PP = np.ascontiguousarray(plant_params, dtype=np.float64)
    CP = np.ascontiguousarray(controller_params, dtype=np.float64)
    if PP.ndim != 2 or CP.ndim != 2 or PP.shape[0] != CP.shape[0]:
        raise CopterlabError(f"plant_params {PP.shape} and controller_params {CP.shape} must "
                             "be 2-D with one row per vehicle")
    nv = PP.shape[0]
    S0 = np.ascontiguousarray(np.broadcast_to(setup.state0, (nv, setup.state0.size)))
    status = np.zeros(nv, dtype=np.int64)
    steps = np.zeros(nv, dtype=np.int64)
    summary = np.zeros((nv, N_SUMMARY))
    tiled = _tiled_supported(setup, PP)
    clock, tables = kernel_inputs(setup)
    for a in range(0, nv, max(1, chunk)):
        b = min(nv, a + max(1, chunk))
        if tiled:
            _run_tiled(setup, PP[a:b], CP[a:b], status[a:b], steps[a:b], summary[a:b])
            if progress is not None:
                progress(b, nv)
            continue
        _batch_kernel(clock, tables, S0[a:b], PP[a:b], CP[a:b],
                      BatchOut(status[a:b], steps[a:b], summary[a:b]))
        if progress is not None:
            progress(b, nv)
    count = np.maximum(summary[:, S_COUNT], 1.0)[:, None]
    t0 = setup.options[O_T0]
    return BatchResult(
        exit_status=np.array([_STATUS[int(s)] for s in status], dtype=object),
        exit_time_s=t0 + steps * setup.dt_s,
        max_abs_error_m=summary[:, S_MAXE_X:S_MAXE_Z + 1].copy(),
        rms_error_m=np.sqrt(summary[:, S_SSQ_X:S_SSQ_Z + 1] / count),
        max_abs_error_after_settle_m=summary[:, S_MAXE_SET_X:S_MAXE_SET_Z + 1].copy(),
        max_horizontal_error_m=summary[:, S_MAX_H].copy(),
        max_horizontal_error_after_settle_m=summary[:, S_MAX_H_SET].copy(),
        max_tilt_rad=summary[:, S_MAX_TILT].copy(), steps=steps)


# ------------------------------------------------------------------------ Monte Carlo


@dataclass(frozen=True)
class MonteCarloRanges:
    """Uniform ranges the Monte-Carlo draws each vehicle's parameters from.

    Attributes
    ----------
    payload_kg : (low, high)
        Unknown point-mass payload at the centre of mass [kg].
    mass_scale : (low, high)
        Factor on the vehicle's own mass before the payload (a mass the controller has
        wrong) [-].
    inertia_scale : (low, high)
        Factor on each diagonal inertia entry, drawn per axis [-].
    motor_time_constant_s : (low, high)
        T_m of the plant's rotor lag [s] (the controller is not told).
    gain_scale : (low, high)
        Factor on each controller gain, drawn per gain [-].
    """

    payload_kg: tuple[float, float] = (0.0, 1.0)
    mass_scale: tuple[float, float] = (1.0, 1.0)
    inertia_scale: tuple[float, float] = (0.8, 1.2)
    motor_time_constant_s: tuple[float, float] = (0.06, 0.12)
    gain_scale: tuple[float, float] = (0.9, 1.1)

    def __post_init__(self):
        for name in ("payload_kg", "mass_scale", "inertia_scale", "motor_time_constant_s",
                     "gain_scale"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
                raise CopterlabError(f"MonteCarloRanges.{name} must be 0 ≤ low ≤ high, got "
                                     f"{(lo, hi)!r}")
            top = _RANGE_MAX[name]
            if hi > top:
                raise CopterlabError(f"MonteCarloRanges.{name}: {hi:g} is beyond the "
                                     f"plausible range (at most {top:g})")
        if (self.motor_time_constant_s[0] <= 0 or self.inertia_scale[0] <= 0
                or self.mass_scale[0] <= 0):
            raise CopterlabError("MonteCarloRanges: motor_time_constant_s, mass_scale and "
                                 "inertia_scale must be > 0")


_RANGE_MAX = {"payload_kg": 1e3, "mass_scale": 100.0, "inertia_scale": 100.0,
              "motor_time_constant_s": 10.0, "gain_scale": 100.0}
"""Upper ends of the Monte-Carlo ranges (the vehicle's plausible ranges: 1 t, a 10 s motor
lag; factors up to 100)."""


def _max(a):
    return float(np.max(a)) if a.size else None


_GAIN_SLOTS = (list(range(C.C_KPX, C.C_KIZ + 1)) + list(range(C.C_KPA_X, C.C_KDA_Z + 1))
               + [C.C_ROTOR_FB])


def monte_carlo_document(vehicles: int, failure_rate: float, horizontal_percentiles: dict,
                         altitude_errors_m, after_settle: dict, exit_status_counts: dict,
                         seed) -> dict:
    """The JSON of ``copterlab montecarlo --json``, in process or on a cluster
    (:mod:`copterlab.flight.distributed`): percentiles [m] of the vehicles that did not
    fail; a percentile of no vehicle is None."""
    z = altitude_errors_m
    return {
        "vehicles": vehicles,
        "failure_rate": failure_rate,
        "max_horizontal_error_m": {k: (v if math.isfinite(v) else None)
                                   for k, v in horizontal_percentiles.items()},
        "max_altitude_error_m": {
            "p50": float(np.percentile(z, 50)) if z.size else None,
            "p95": float(np.percentile(z, 95)) if z.size else None},
        "after_settle": dict(after_settle),
        "exit_status_counts": dict(exit_status_counts),
        "seed": seed,
    }


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """A Monte-Carlo study: the drawn parameters and each vehicle's outcome.

    Attributes
    ----------
    batch : BatchResult
    payload_kg, motor_time_constant_s : ndarray (N,)
    inertia_kg_m2 : ndarray (N, 3)
    gain_scale : ndarray (N, k)
        Factors drawn for the controller gains (position PID, attitude PD, rotor feedback).
    seed : int
    ranges : MonteCarloRanges
    """

    batch: BatchResult
    payload_kg: np.ndarray
    mass_kg: np.ndarray
    motor_time_constant_s: np.ndarray
    inertia_kg_m2: np.ndarray
    gain_scale: np.ndarray
    seed: int
    ranges: MonteCarloRanges = field(default_factory=MonteCarloRanges)

    @property
    def vehicles(self) -> int:
        return self.batch.vehicles

    @property
    def failure_rate(self) -> float:
        """Fraction of vehicles whose flight did not complete."""
        return self.batch.failure_rate

    def horizontal_error_percentiles(self, q=(50, 95)) -> dict:
        """Percentiles of the per-vehicle max horizontal error over completed flights [m]."""
        ok = ~self.batch.failed
        e = self.batch.max_horizontal_error_m[ok]
        return {f"p{int(p)}": (float(np.percentile(e, p)) if e.size else float("nan"))
                for p in q}

    def to_dict(self) -> dict:
        """The JSON of ``copterlab montecarlo --json``."""
        b = self.batch
        ok = ~b.failed
        z = b.max_abs_error_m[ok, 2]
        after_settle = {  # worst vehicle from settle_time_s (3 s) on
            "max_horizontal_error_m": _max(b.max_horizontal_error_after_settle_m[ok]),
            "max_altitude_error_m": _max(b.max_abs_error_after_settle_m[ok, 2])}
        counts = {s.value: int(sum(1 for x in self.batch.exit_status if x is s))
                  for s in ExitStatus}
        return monte_carlo_document(self.vehicles, self.failure_rate,
                                    self.horizontal_error_percentiles(), z, after_settle,
                                    counts, self.seed)

    def to_dataframe(self):
        """One row per vehicle: drawn parameters and outcome."""
        import pandas as pd

        b = self.batch
        d = {"payload_kg": self.payload_kg, "mass_kg": self.mass_kg,
             "motor_time_constant_s": self.motor_time_constant_s,
             "jxx_kg_m2": self.inertia_kg_m2[:, 0], "jyy_kg_m2": self.inertia_kg_m2[:, 1],
             "jzz_kg_m2": self.inertia_kg_m2[:, 2],
             "exit_status": [s.value for s in b.exit_status], "exit_time_s": b.exit_time_s,
             "max_horizontal_error_m": b.max_horizontal_error_m,
             "max_abs_error_z_m": b.max_abs_error_m[:, 2],
             "max_horizontal_error_after_settle_m": b.max_horizontal_error_after_settle_m,
             "max_abs_error_z_after_settle_m": b.max_abs_error_after_settle_m[:, 2],
             "max_tilt_rad": b.max_tilt_rad}
        for i in range(self.gain_scale.shape[1]):
            d[f"gain_scale_{i}"] = self.gain_scale[:, i]
        return pd.DataFrame(d)

    def plot(self, path):
        """Histogram of the per-vehicle errors, written to ``path`` (PNG)."""
        from copterlab.report.flight_plots import plot_monte_carlo

        return plot_monte_carlo(self, path)


MC_BYTES_PER_VEHICLE = 1536
"""Peak memory of :func:`monte_carlo` per vehicle [B] (measured 0.84 kB, with margin)."""


def monte_carlo(vehicles: int, ranges: MonteCarloRanges | None = None, seed: int = 0, *,
                vehicle=None, trajectory=None, controller="default", mode="full", gains=None,
                chunk: int = 1000, progress=None, **simulate_options) -> MonteCarloResult:
    """Fly ``vehicles`` randomly perturbed copies of a vehicle and summarise.

    Each vehicle draws, uniformly from ``ranges``: an unknown payload, a factor on its own
    mass (default none), a factor on each
    inertia axis, the motor time constant, and a factor on each controller gain. The
    controller keeps the nominal vehicle's model (mass, inertia) — only its gains change.

    Parameters
    ----------
    vehicles : int
        N ≥ 1.
    ranges : MonteCarloRanges, optional
    seed : int
        Seed of ``numpy.random.default_rng``; the same seed gives the same study.
    vehicle, trajectory, controller, mode, gains
        As :func:`~copterlab.flight.simulate.simulate` (defaults: thesis vehicle, smooth
        square, default controller, full model).
    chunk, progress
        As :func:`run_batch`.
    **simulate_options
        Further keywords of :func:`~copterlab.flight.simulate.build_setup` (rates, limits).
    """
    from copterlab.flight.trajectory import smooth_square
    from copterlab.flight.vehicle import thesis_vehicle

    if not (isinstance(vehicles, int | np.integer) and vehicles >= 1):
        raise CopterlabError(f"vehicles must be an integer ≥ 1, got {vehicles!r}")
    check_seed(seed)
    # every vehicle's draws, parameters and outcome are held at once: measured peak
    # 0.84 kB per vehicle (tracemalloc, N = 2,000-4,000), 1.5 kB with the summary's copies
    check_memory(vehicles, MC_BYTES_PER_VEHICLE, f"a Monte-Carlo of {int(vehicles):,} vehicles",
                 "vehicle")
    ranges = MonteCarloRanges() if ranges is None else ranges
    vehicle = thesis_vehicle() if vehicle is None else vehicle
    trajectory = smooth_square() if trajectory is None else trajectory
    setup = build_setup(vehicle, trajectory, controller=controller, mode=mode, gains=gains,
                        **simulate_options)
    rng = random_generator(seed)
    n = int(vehicles)
    payload = rng.uniform(*ranges.payload_kg, size=n)
    mass = vehicle.mass_kg * rng.uniform(*ranges.mass_scale, size=n)
    inertia = np.asarray(vehicle.inertia_kg_m2) * rng.uniform(*ranges.inertia_scale, size=(n, 3))
    tm = rng.uniform(*ranges.motor_time_constant_s, size=n)
    slots = _GAIN_SLOTS if setup.controller == C.DEFAULT else _GAIN_SLOTS[:-1]
    gscale = rng.uniform(*ranges.gain_scale, size=(n, len(slots)))
    PP = np.repeat(setup.plant_params[None, :], n, axis=0)
    PP[:, P_MASS] = mass + payload
    too_heavy = (mass + payload) * vehicle.gravity_m_s2 >= vehicle.max_thrust_n
    if np.any(too_heavy):
        raise CopterlabError(f"MonteCarloRanges: {int(np.sum(too_heavy))} drawn vehicles are "
                             "heavier than the maximum thrust can lift; narrow payload_kg or "
                             "mass_scale")
    PP[:, P_JX], PP[:, P_JY], PP[:, P_JZ] = inertia[:, 0], inertia[:, 1], inertia[:, 2]
    PP[:, P_TM] = tm
    CP = np.repeat(setup.controller_params[None, :], n, axis=0)
    CP[:, slots] *= gscale
    batch = run_batch(setup, PP, CP, chunk=chunk, progress=progress)
    return MonteCarloResult(batch=batch, payload_kg=payload, mass_kg=mass,
                            motor_time_constant_s=tm,
                            inertia_kg_m2=inertia, gain_scale=gscale, seed=int(seed),
                            ranges=ranges)
