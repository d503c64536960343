"""numba kernels of the design search (:mod:`copterlab.design.search`).

The kernels call the shared physics functions of :mod:`copterlab.physics`, compiled with
``numba.njit(inline="always")`` (one model, one place: no formula is re-typed here). A
physics function that calls another physics function (``forward_speed`` calls
``drag_coefficient``) is compiled from its own code object with its global names bound to
the compiled versions of its callees. A physics function that uses ``np.where``
(``payload_mass``, ``max_pitch_from_lift_ratio``) is compiled with its ``np`` bound to
numpy's namespace with a scalar ``where`` (:func:`_scalar_numpy`), so that a scalar call
gives a float.

The chains are each written once and composed from small inlined functions: the hover
chain (:func:`_hover_chain` = :func:`_rotor_at_thrust` + :func:`_electric_chain`, step 1),
the full-throttle chain (:func:`_full_throttle_at`, step 2) and the flight-distance chain
(:func:`_distance_at`, :func:`_descends`, step 4). They use the design model's
division-free forms (the twins of :mod:`copterlab.design._twins`) with per-component
constants computed once, with numpy, by the search and by evaluate alike. A propeller of
the fitted model carries its speed trend C = C0·(clip(ω)/ω0)^a (:class:`PropTrend`,
``Propellers.trend``): the chains take its closed-form hover speed and Newton full-throttle
root (``physics.propeller.speed_for_thrust_trend``, ``physics.powertrain.
full_throttle_speed_trend``) where ω0 > 0, the constant-coefficient arithmetic otherwise.
The chains read a propeller's trend as scalars (:class:`TrendRow`, :func:`_trend_row`), never
as arrays: numba reference-counts an array at every use that it cannot pair up across
branches, and with the trend's 13 arrays in the chains that was half the market search's
time. With no trend at all (``trend`` None) the row is a constant of zeros and LLVM folds
the trend branches away: the constant-coefficient code path, bit for bit.

The search kernel :func:`search_blocks` takes its tables as a few named structures
(:class:`Settings`, :class:`Parts`, :class:`Results`; namedtuples, which numba passes as
structs) and unpacks them once per call. Its loops (blocks, motors, the branch-free "set"
checks over the propellers, the compaction of the survivors, their θ brackets, the lockstep
θ bisection, the survivor checks and records) stay in its body, by exception to the
150-line rule (see the comment above it); every formula and check it applies is a small
inlined function on scalars: :func:`_set_check`, :func:`_max_pitch`, :func:`_distance_angle`,
:func:`_distance_checks`, :func:`_set_metrics`, :func:`_set_objectives`. Check slots,
metric columns, objectives and the option vector are the declared layouts of
:mod:`copterlab.design._layout` (``IntEnum`` members are integer constants in numba).

Vectorisation (docs/search.md, "Market catalog"): the loops over the propellers of one
(battery, ESC, motor) block and the survivors' θ_max loop are written so that LLVM
vectorises them: no libm call (the speed trend's hover inversion and θ_max take the
branch-free exp, log and arccos of :mod:`copterlab.vector_math`; one-build evaluation calls
the same compiled functions, :func:`trend_rotor_arrays` and :func:`max_pitch_arrays`), no
branch (selects), unsigned indices (numba's wrap-around of a signed index turns every load
into a gather), and few stores each (beyond LLVM's limit on run-time alias checks a loop
stays scalar). The other survivor loops read arrays in survivor order, copied by the
compaction.

No ``fastmath`` flag: the checks compare with non-strict limits (≤), and a flag that moves
a value by an ulp could put a set exactly on a limit on the other side of it than
:mod:`copterlab.design.evaluate` puts it. ``error_model="numpy"`` (x/0 gives ±inf or NaN
as in numpy, no exception) changes no result.
"""

from __future__ import annotations

import math
import types
from collections import namedtuple

import numba
import numpy as np

from copterlab import jit as _jit
from copterlab import vector_math as _vector_math
from copterlab.design import _twins
from copterlab.design._layout import (
    CRITERION_COLUMNS,
    FEASIBLE,
    N_CHECKS,
    N_CRITERION,
    N_METRICS,
    N_OBJECTIVES,
    OBJECTIVE_DEFINITIONS,
    PASSED,
    SET_CHECK_SLOTS,
    Check,
    Metric,
    Objective,
    Op,
    Opt,
    RowOutput,
    Theta,
)
from copterlab.errors import CopterlabError
from copterlab.physics import airframe as _airframe
from copterlab.physics import battery as _battery
from copterlab.physics import drag as _drag
from copterlab.physics import esc as _esc
from copterlab.physics import motor as _motor
from copterlab.physics import performance as _performance
from copterlab.physics import powertrain as _powertrain
from copterlab.physics import propeller as _propeller
from copterlab.units import MINUTE, RPM

_inline = _jit.inline
"""``fn`` compiled for inlining, its global names bound to compiled callees
(:func:`copterlab.jit.inline`)."""


@numba.njit(inline="always")
def _select(condition, x, y):
    """``np.where`` on scalars: ``x`` if ``condition`` else ``y`` (a float, not a 0-d array)."""
    return x if condition else y


def _scalar_numpy(**names):
    """numpy's namespace with ``where`` on scalars, for the physics functions that use it
    (and ``names`` in place of numpy's own).

    numba's ``np.where`` on three scalars returns a 0-d array (a heap allocation per call);
    the kernels call those functions on scalars only, so their ``np`` is bound to this
    module, where ``where`` is :func:`_select` and every other name is numpy's. The formula
    is still the physics module's own code, and its numpy results are unchanged.
    """
    module = types.ModuleType("copterlab_scalar_numpy")
    module.__dict__.update({k: v for k, v in vars(np).items() if not k.startswith("__")})
    module.where = _select
    module.__dict__.update(names)
    return module


_NP_SCALAR = _scalar_numpy()
_NP_SCALAR_VECTORISABLE = _scalar_numpy(arccos=_vector_math.acos)
"""As ``_NP_SCALAR`` with the branch-free arccos of :mod:`copterlab.vector_math`, for a
function whose loop must vectorise (θ_max of every survivor)."""

speed_for_thrust_factor = _inline(_twins.speed_for_thrust_factor)
torque_for_thrust_factor = _inline(_twins.torque_for_thrust_factor)
thrust = _inline(_propeller.thrust)
torque = _inline(_propeller.torque)
motor_current = _inline(_motor.motor_current)
motor_current_inverse = _inline(_twins.motor_current_inverse)
motor_voltage = _inline(_motor.motor_voltage)
esc_input_voltage = _inline(_esc.esc_input_voltage)
throttle_inverse = _inline(_twins.throttle_inverse)
esc_input_current = _inline(_esc.esc_input_current)
esc_input_current_with_switching = _inline(_esc.esc_input_current_with_switching)
battery_current = _inline(_battery.battery_current)
endurance = _inline(_battery.endurance)
total_mass = _inline(_airframe.total_mass)
hover_thrust = _inline(_twins.hover_thrust)
hover_thrust_per_mass = _inline(_twins.hover_thrust_per_mass)
drag_coefficient_sin_cos = _inline(_drag.drag_coefficient_sin_cos)
drag_coefficient = _inline(_drag.drag_coefficient,
                           drag_coefficient_sin_cos=drag_coefficient_sin_cos)
forward_speed = _inline(_drag.forward_speed, drag_coefficient=drag_coefficient)
forward_speed_at_max_pitch = _inline(_drag.forward_speed_at_max_pitch, np=_NP_SCALAR,
                                     drag_coefficient_sin_cos=drag_coefficient_sin_cos)
full_throttle_speed = _inline(_powertrain.full_throttle_speed)
# The fitted model's speed trend (physics.propeller, physics.powertrain; np.where on scalars)
speed_trend_factor = _inline(_propeller.speed_trend_factor)
full_throttle_speed_trend = _inline(_powertrain.full_throttle_speed_trend, np=_NP_SCALAR)
rotor_for_thrust_trend = _inline(_twins.rotor_for_thrust_trend)
lift_ratio = _inline(_performance.lift_ratio)
payload_mass = _inline(_performance.payload_mass, np=_NP_SCALAR)
max_pitch_from_lift_ratio = _inline(_performance.max_pitch_from_lift_ratio,
                                    np=_NP_SCALAR_VECTORISABLE)
# Tabulated propeller coefficients (copterlab.physics.coefficient_table, compiled once in
# copterlab.jit): interpolation and the steady speeds as exact roots.
table_coefficient = _jit.table_coefficient
speed_for_thrust_table = _jit.speed_for_thrust_table
full_throttle_speed_table = _jit.full_throttle_speed_table

# --------------------------------------------------------------------------------------
# Named structures of the kernels (namedtuples: numba unboxes each into a struct; the
# read-only tables are built once per rotor count by copterlab.design.search).

Propellers = namedtuple("Propellers", "d ct cm wk mk mass cost airframe_mass area trend",
                        defaults=(None,))
"""Per propeller (loop order): diameter [m], constant C_T, C_M [-], ω per √T [rad/s/√N]
(``speed_per_root_thrust``), M per T [m] (``torque_per_thrust``), mass [kg], cost [USD],
airframe mass [kg] and frontal area [m²] of the n-rotor frame it sizes; ``trend``: the
speed trend (:class:`PropTrend`, :func:`propeller_trend`), None when no propeller has one
(numba then prunes its branches: the constant-coefficient code path)."""
PropTrend = namedtuple("PropTrend", "w0 wlo whi at am ct cm it0 itlo ithi m0 mlo mhi "
                                    "speed_exp torque_exp")
"""Per propeller (loop order) the fitted model's speed trend C(ω) = C0·(clip(ω, ω_lo,
ω_hi)/ω0)^a: ω0, ω_lo, ω_hi [rad/s] (0 for a propeller without a trend: it takes the
constant-coefficient arithmetic), a_T, a_M [-], C_T0, C_M0 [-], the hover twin's constants
1/T0, 1/T_lo, 1/T_hi [1/N], M0, M_lo, M_hi [N·m] (``_twins.trend_hover_constants``); and,
one for all propellers (one fitted model), 1/(2 + a_T) and (2 + a_M)/(2 + a_T) [-]."""
TrendRow = namedtuple("TrendRow", PropTrend._fields)
"""One propeller's :class:`PropTrend` as scalars (:func:`_trend_row`): what the chains
read. The chains take scalars only, because an array handed down through the inlined
chain functions and their branches is reference-counted at every use: with the trend's 13
arrays that was an atomic increment and decrement per field per set, 54 % of the market
search's time."""
Motors = namedtuple("Motors", "ke kt ikt im0 rm wmax mass cost")
"""Per motor: K_E [V·s/rad], K_T [N·m/A], 1/K_T, I_m0 [A], R_m [Ω], ω_max [rad/s], mass,
cost."""
Escs = namedtuple("Escs", "re ksw imax mass cost")
"""Per ESC: R_e [Ω], switching loss k_sw [-], I_eMAX [A], mass, cost."""
Batteries = namedtuple("Batteries", "cb ub iub ibmax mass cost")
"""Per battery: C_b [mAh], U_b [V], 1/U_b [1/V], I_bMAX [A], mass, cost."""
Pairs = namedtuple("Pairs", "start motor battery_esc_ok battery_motor_ok propeller_range")
"""The pair checks: ESC j's motors passing the ESC/motor margin are
``motor[start[j]:start[j + 1]]``; the compatibility tables battery × ESC, battery × motor;
per motor the range [first, last + 1) of its compatible propellers."""
ThetaGrid = namedtuple("ThetaGrid", "speed_shape sec sqrt_sec cos")
"""The pitch grid θ_k = k·step below π/2: u_k = forward_speed(θ_k, 1, 1, 1, 1), sec θ_k,
sqrt(sec θ_k), cos θ_k."""
FullThrottleTable = namedtuple("FullThrottleTable",
                               "battery_group esc_group speed torque current thrust")
"""Full throttle per (U_b group, R_e group, motor, propeller) (:func:`full_throttle_table`):
speed, torque, motor current and T_max; ``battery_group`` −1: not tabulated, computed per
set."""
Parts = namedtuple("Parts", "prop motor esc battery pairs grid full")
"""Everything read-only the search kernel reads."""
Settings = namedtuple("Settings", "rotors thesis_mode battery_in_factor theta_method "
                                  "row_output opt cons_metric cons_op cons_value")
"""Rotor count, mode flags, :class:`Theta` method, what is written per admissible set
(:class:`RowOutput`), the option vector (:class:`Opt` layout) and the requirements (metric
column, :class:`Op`, value)."""
Results = namedtuple("Results", "counts best_value best_index best_rows rows terms row_index")
"""Updated in place: counts (N_CHECKS + 1), the best value, index and metric row per
objective, and the row buffer: ``rows`` (capacity × N_METRICS, RowOutput.METRICS) or
``terms`` (N_CRITERION × capacity, the P-term columns, RowOutput.CRITERION; a view of the
same memory), with the sets' linear indices."""

# built inside the kernel
_Env = namedtuple("_Env", "n rho g bmcf i_other step mass_factor cd1 cd2 hover_per_mass "
                          "kmax_table battery_in_factor theta_method thesis_mode")
_Rotor = namedtuple("_Rotor", "r d wk mk area")  # one propeller's scalars
_Supply = namedtuple("_Supply", "cb ub iub ibmax mb re ksw iemax me")
_Drive = namedtuple("_Drive", "ke kt ikt im0 rm wmax mm")
_CheckState = namedtuple("_CheckState", "w_h ie_h ib_h sig_h w_f im_f ib_f d wmax iemax ibmax")
"""What the "set" checks read (:func:`_set_check_values`): hover speed [rad/s], ESC input
and battery current [A], throttle [-]; full-throttle speed, motor current and battery
current; propeller diameter [m]; the limits ω_max [rad/s], I_eMAX and I_bMAX [A]."""
_SetState = namedtuple("_SetState", "n ub w_h m_h sig_h ib_h w_f m_f ib_f t_max payload "
                                    "theta_max v_max z_max theta_z t_hover_min mass cost")



# --------------------------------------------------------------------------------------
# The chains, each written once



# The table roots are called, not inlined, into the kernels: inlined several times into
# search_blocks, numba's type inference fails on their loop (a variable assigned on one
# branch only); as calls they cost nothing next to the root finding itself.
@numba.njit(error_model="numpy")
def _table_rotor_at_thrust(thrust_n, diameter_m, rho, count, tab_speed, tab_ct, tab_cm):
    """Speed [rad/s] and torque [N·m] for a thrust with a tabulated C_T(ω), C_M(ω)."""
    w = speed_for_thrust_table(thrust_n, rho, diameter_m, tab_speed, tab_ct, count)
    return w, torque(table_coefficient(w, tab_speed, tab_cm, count), rho, w, diameter_m)


@numba.njit(error_model="numpy")
def _table_full_throttle(ub, re, diameter_m, drive, rho, count, tab_speed, tab_cm):
    """Full-throttle speed [rad/s] and torque [N·m] with a tabulated C_M(ω)."""
    w = full_throttle_speed_table(ub, rho, diameter_m, drive.ke, drive.kt, drive.im0, drive.rm,
                                  re, tab_speed, tab_cm, count)
    return w, torque(table_coefficient(w, tab_speed, tab_cm, count), rho, w, diameter_m)


@numba.njit
def _table_value(speed_rad_s, tab_speed, tab_value, count):
    """A tabulated coefficient at a speed [-] (called, as the table roots above)."""
    return table_coefficient(speed_rad_s, tab_speed, tab_value, count)


@numba.njit(inline="always")
def _trend_row(trend, r):
    """Propeller ``r``'s :class:`TrendRow`; with no trend at all (``trend`` None, pruned at
    compile time) a row of zeros, whose ω0 = 0 folds every trend branch away (the
    constant-coefficient code path, as before the trend)."""
    if trend is None:
        return TrendRow(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                        0.0)
    return TrendRow(trend.w0[r], trend.wlo[r], trend.whi[r], trend.at[r], trend.am[r],
                    trend.ct[r], trend.cm[r], trend.it0[r], trend.itlo[r], trend.ithi[r],
                    trend.m0[r], trend.mlo[r], trend.mhi[r], trend.speed_exp,
                    trend.torque_exp)


@numba.njit(inline="always")
def _trend_coefficient(w, tr, thrust_side):
    """C_T(ω) (``thrust_side``) or C_M(ω) of a propeller with a speed trend [-] (``tr`` its
    :class:`TrendRow`)."""
    if thrust_side:
        return tr.ct * speed_trend_factor(w, tr.w0, tr.wlo, tr.whi, tr.at)
    return tr.cm * speed_trend_factor(w, tr.w0, tr.wlo, tr.whi, tr.am)


@numba.njit(inline="always")
def _trend_rotor_at_thrust(thrust_n, tr):
    """Speed [rad/s] and torque [N·m] for a thrust with the speed trend: the closed-form
    inverse of T = C_T0·(ω/ω0)^a_T·ρ·n²·D⁴ (eq 3.5) and M = C_M(ω)·ρ·n²·D⁵ (eq 3.5) at it, in
    the twin's form (``_twins.rotor_for_thrust_trend``; D and ρ are in its per-propeller
    constants)."""
    return rotor_for_thrust_trend(thrust_n, tr.w0, tr.wlo, tr.whi, tr.it0, tr.itlo, tr.ithi,
                                  tr.m0, tr.mlo, tr.mhi, tr.speed_exp, tr.torque_exp)


@numba.njit(inline="always")
def _rotor_at_thrust(thrust_n, rot, rho, tables, tr):
    """Speed [rad/s] and torque [N·m] of propeller ``rot`` producing ``thrust_n``.

    A constant propeller (``tables`` None, or its table ``count`` ≤ 1, and no speed trend):
    eq 3.5 inverted with its per-propeller constants, ω = sqrt(T)·wk, M = T·mk (the twins'
    forms, :mod:`copterlab.design._twins`); one with a speed trend (``tr``, its
    :class:`TrendRow`, ω0 > 0): :func:`_trend_rotor_at_thrust`; a tabulated one: the first
    root of T = C_T(ω)·ρ·n²·D⁴ (eq 3.5) and M = C_M(ω)·ρ·n²·D⁵ (eq 3.5) at it.
    """
    if tr.w0 > 0.0:  # folded away when no propeller has a trend (:func:`_trend_row`)
        return _trend_rotor_at_thrust(thrust_n, tr)
    if tables is None:
        return (speed_for_thrust_factor(thrust_n, rot.wk),  # eq 3.5
                torque_for_thrust_factor(thrust_n, rot.mk))  # eq 3.5
    r = rot.r
    if tables[0][r] <= 1:
        return (speed_for_thrust_factor(thrust_n, rot.wk),  # eq 3.5
                torque_for_thrust_factor(thrust_n, rot.mk))  # eq 3.5
    return _table_rotor_at_thrust(thrust_n, rot.d, rho, tables[0][r], tables[1][r],
                                  tables[2][r], tables[3][r])


@numba.njit(inline="always")
def _electric_chain(w, m, drive, supply, env):
    """Motor current, motor voltage, throttle, ESC current and battery current of one rotor
    turning at ``w`` [rad/s] against ``m`` [N·m]: the hover chain after the propeller
    (step 1; search and evaluate alike, :func:`electric_chain_arrays`)."""
    im = motor_current_inverse(m, drive.ikt, drive.im0)  # eq 3.12
    um = motor_voltage(w, im, drive.ke, drive.rm)  # eq 3.12
    ue0 = esc_input_voltage(um, im, supply.re)  # eq 3.13
    sig = throttle_inverse(ue0, supply.iub)  # eq 3.14
    ie = esc_input_current_with_switching(sig, im, supply.ksw)  # eq 3.15 (+ k_sw·I_m)
    return im, um, sig, ie, battery_current(ie, env.n, env.i_other)  # eq 3.16


@numba.njit(cache=True, error_model="numpy")
def electric_chain_arrays(speed, torque, motor, esc, iub, rotors, other_current_a):
    """:func:`_electric_chain` element-wise for one-build evaluation
    (:func:`copterlab.design.evaluate.operating_point`): 1-D arrays of one length, ``motor``
    (ke, ikt, im0, rm) and ``esc`` (re, ksw) tuples of such arrays, ``iub`` = 1/U_b.

    Returns I_m [A], U_m [V], σ [-], I_e [A] and I_b [A] as arrays.
    """
    n = speed.shape[0]
    out = np.empty((5, n))
    ke, ikt, im0, rm = motor
    re, ksw = esc
    for q in range(n):
        drive = _Drive(ke[q], 0.0, ikt[q], im0[q], rm[q], 0.0, 0.0)
        supply = _Supply(0.0, 0.0, iub[q], 0.0, 0.0, re[q], ksw[q], 0.0, 0.0)
        env = _Env(rotors[q], 0.0, 0.0, 0.0, other_current_a, 0.0, 0.0, 0.0, 0.0, 0.0, 0, False,
                   0, False)
        im, um, sig, ie, ib = _electric_chain(speed[q], torque[q], drive, supply, env)
        out[0, q] = im
        out[1, q] = um
        out[2, q] = sig
        out[3, q] = ie
        out[4, q] = ib
    return out


@numba.njit(inline="always")
def _hover_chain(thrust_n, rot, drive, supply, env, tables, tr):
    """The hover chain of step 1 at a thrust per rotor: ω, M, I_m, σ, I_e, I_b."""
    w, m = _rotor_at_thrust(thrust_n, rot, env.rho, tables, tr)
    im, um, sig, ie, ib = _electric_chain(w, m, drive, supply, env)
    return w, m, im, sig, ie, ib


@numba.njit(inline="always")
def _full_throttle_at(ub, re, r, d, cm, drive, rho, tables, tr):
    """The full-throttle chain of step 2 for propeller ``r`` (diameter ``d``, constant C_M
    ``cm``): speed [rad/s], torque [N·m] and motor current [A] at σ = 1; the closed-form root
    of U_b = U_m + I_m·R_e for a constant propeller, Newton steps from it with the speed
    trend's C_M(ω) (``physics.powertrain.full_throttle_speed_trend``), the table root with
    C_M(ω) otherwise."""
    if tr.w0 > 0.0:
        w = full_throttle_speed_trend(ub, tr.cm, rho, d, drive.ke, drive.kt, drive.im0,
                                      drive.rm, re, (tr.w0, tr.wlo, tr.whi, tr.am))
        m = torque(_trend_coefficient(w, tr, False), rho, w, d)  # eq 3.5
        return w, m, motor_current(m, drive.kt, drive.im0)  # eq 3.12
    if tables is None:
        count = 1
    else:
        count = tables[0][r]
    if count <= 1:
        w = full_throttle_speed(ub, cm, rho, d, drive.ke, drive.kt, drive.im0, drive.rm, re)
        m = torque(cm, rho, w, d)  # eq 3.5
    else:
        w, m = _table_full_throttle(ub, re, d, drive, rho, count, tables[1][r], tables[3][r])
    return w, m, motor_current(m, drive.kt, drive.im0)  # eq 3.12


@numba.njit(inline="always")
def _max_thrust(w_f, r, d, ct, rho, tables, tr):
    """T_max = C_T(ω_f)·ρ·n_f²·D⁴ [N] (eq 3.5), with the speed trend's or the table's C_T
    where the propeller has one."""
    if tr.w0 > 0.0:
        return thrust(_trend_coefficient(w_f, tr, True), rho, w_f, d)
    if tables is None:
        return thrust(ct, rho, w_f, d)
    count = tables[0][r]
    if count > 1:
        return thrust(_table_value(w_f, tables[1][r], tables[2][r], count), rho, w_f, d)
    return thrust(ct, rho, w_f, d)


@numba.njit(inline="always")
def _full_throttle_and_thrust(ub, re, r, d, ct, cm, drive, rho, tables, tr):
    """:func:`_full_throttle_at` (speed, torque, motor current) and T_max at its speed
    (:func:`_max_thrust`): step 2, which does not depend on the masses."""
    w, m, im = _full_throttle_at(ub, re, r, d, cm, drive, rho, tables, tr)
    return w, m, im, _max_thrust(w, r, d, ct, rho, tables, tr)


@numba.njit(inline="always")
def _table_count(r, tables):
    """Propeller ``r``'s coefficient-table size (1: constant coefficients, with or without a
    speed trend; > 1: the exact table roots and the linear θ scan)."""
    if tables is None:
        return 1
    return max(tables[0][r], 1)


@numba.njit(inline="always")
def _distance_at(k, rot, mass, drive, supply, env, tables, tr):
    """Flight distance Z(θ_k) = V(θ_k)·t(θ_k) [m] (step 4): the hover chain at the thrust
    m·g/(n·cos θ_k), V of eq 3.33 and t of eq 3.18."""
    theta = k * env.step
    t_rotor = mass * env.g / (env.n * math.cos(theta))
    ib = _hover_chain(t_rotor, rot, drive, supply, env, tables, tr)[5]
    v = forward_speed(theta, mass, env.rho, rot.area, env.g, env.cd1, env.cd2)  # eq 3.33
    return v * endurance(supply.cb, ib, env.bmcf)  # eq 3.18


@numba.njit(inline="always")
def _descends(u0, u1, speed_scale0, speed_scale1, torque_scale0, torque_scale1, w_h, m_h,
              drive, supply, env):
    """Z(θ_k) ≥ Z(θ_{k+1}) for one set, as u_k·I_b(k+1) ≥ u_{k+1}·I_b(k) (no division).

    The battery current at θ_k from the hover state by an exact scaling of T ∝ sec θ:
    ω = ω_h·``speed_scale``, M = M_h·``torque_scale`` (:func:`_scaled_descends`),
    then the electric chain. Z(θ_k) ∝ u_k / I_b(θ_k): u_k = forward_speed(θ_k, 1, 1, 1, 1)
    (V(θ) = sqrt(m·g/(ρ·S))·u(θ), eq 3.33) and t ∝ 1/I_b (eq 3.18).
    """
    i0 = _electric_chain(w_h * speed_scale0, m_h * torque_scale0, drive, supply, env)[4]
    i1 = _electric_chain(w_h * speed_scale1, m_h * torque_scale1, drive, supply, env)[4]
    return u0 * i1 >= u1 * i0


@numba.njit(inline="always")
def _scaled_descends(k, piece, scales, w_h, m_h, drive, supply, env):
    """:func:`_descends` with the grid's scalings of one piece (:data:`SCALE_CONSTANT` or
    :data:`SCALE_POWER_LAW`: a row of the tables, indexed, no branch). ``scales`` is the
    grid's (u, sqrt(sec θ), sec θ, :func:`_scaling_tables`) arrays."""
    u, _, _, (speed, torque) = scales
    q = _scaling_index(piece, k, u.shape[0])
    return _descends(u[k], u[k + 1], speed[q], speed[q + 1], torque[q], torque[q + 1], w_h,
                     m_h, drive, supply, env)


@numba.njit(inline="always")
def _descends_trend(k, scales, w_h, m_h, t_h, drive, supply, env, tr):
    """:func:`_descends` for a propeller with a speed trend whose bisection bracket straddles
    ω_lo or ω_hi, step by step: a pair of thrusts T_h·sec θ in one piece of the clamped law
    takes that piece's exact scaling (:func:`_scaled_descends`), a pair that straddles an
    end the hover chain at T_h·sec θ (``scales`` as :func:`_scaled_descends`'s)."""
    u, _, sec, _ = scales
    t1 = t_h * sec[k + 1]
    piece = _scaling_piece(t_h, t1, tr)
    if piece != SCALE_EXACT:
        return _scaled_descends(k, piece, scales, w_h, m_h, drive, supply, env)
    w0, m0 = _trend_rotor_at_thrust(t_h * sec[k], tr)
    w1, m1 = _trend_rotor_at_thrust(t1, tr)
    i0 = _electric_chain(w0, m0, drive, supply, env)[4]
    i1 = _electric_chain(w1, m1, drive, supply, env)[4]
    return u[k] * i1 >= u[k + 1] * i0


SCALE_CONSTANT = 0
"""Constant coefficients: from the hover state ω ∝ sqrt(sec θ), M ∝ sec θ (eq 3.5)."""
SCALE_POWER_LAW = 1
"""The speed trend's power law: ω ∝ sec θ^(1/(2+a_T)), M ∝ sec θ^((2+a_M)/(2+a_T))."""
SCALE_EXACT = 2
"""No one scaling: the thrusts straddle ω_lo or ω_hi (:func:`_descends_trend`)."""


@numba.njit(inline="always")
def _scaling_tables(sec, sqrt_sec, trend):
    """The exact scalings of ω and M from the hover state when T = T_h·sec θ_k, over the θ
    grid of K angles: (speed, torque) arrays of 2·K, piece p's scaling at θ_k at p·K + k
    (:func:`_scaling_index`; one flat array, because the lockstep bisection's loop
    vectorises with one-dimensional indices and does not with two): piece
    :data:`SCALE_CONSTANT` (sqrt(sec θ_k), sec θ_k) and :data:`SCALE_POWER_LAW`
    (sec θ_k^(1/(2+a_T)), sec θ_k^((2+a_M)/(2+a_T)); a copy of the first when no propeller
    has a trend)."""
    n = sec.shape[0]
    speed = np.empty(2 * n)
    torque = np.empty(2 * n)
    for k in range(n):
        speed[k] = speed[n + k] = sqrt_sec[k]
        torque[k] = torque[n + k] = sec[k]
    if trend is not None:
        for k in range(n):
            speed[_scaling_index(SCALE_POWER_LAW, k, n)] = sec[k] ** trend.speed_exp
            torque[_scaling_index(SCALE_POWER_LAW, k, n)] = sec[k] ** trend.torque_exp
    return speed, torque


@numba.njit(inline="always")
def _scaling_index(piece, k, grid_size):
    """Where piece ``piece``'s scaling at θ_k is in the :func:`_scaling_tables` arrays."""
    return piece * grid_size + k


@numba.njit(inline="always")
def _scaling_piece(t_low, t_high, tr):
    """Which exact scaling holds for every thrust in [``t_low``, ``t_high``] [N] (the
    products with 1/T_lo, 1/T_hi are monotonic in floating point, so a test at the ends
    holds inside): :data:`SCALE_CONSTANT` without a trend or beyond one end of the clamp,
    :data:`SCALE_POWER_LAW` between the ends, else :data:`SCALE_EXACT`."""
    if tr.w0 > 0.0:
        if t_low * tr.ithi > 1.0 or t_high * tr.itlo < 1.0:  # all beyond one end
            return SCALE_CONSTANT
        if t_low * tr.itlo >= 1.0 and t_high * tr.ithi <= 1.0:  # all in the power law
            return SCALE_POWER_LAW
        return SCALE_EXACT
    return SCALE_CONSTANT


@numba.njit(inline="always")
def _bisect_scaled(n_surv, brackets, scales, hover, drive, supply, env, trend):
    """The θ bisections of all survivors whose bracket takes one exact scaling, in lockstep
    (independent chains, so that the processor overlaps them). Z is unimodal on the grid
    (tested against the linear scan on every thesis set), so "Z(k) ≥ Z(k+1)" is false
    before its first maximiser and true from it on. ``brackets`` (lo, hi, piece) per
    survivor, updated in place; ``scales`` as :func:`_scaled_descends`'s; ``hover``
    (ω_h, M_h) per survivor (copied from the propellers' arrays once, so that the rounds do
    not read them through the survivors' indices).
    With no trend at all (``trend`` None, pruned) every bracket is :data:`SCALE_CONSTANT`
    and reads the grid's sqrt(sec θ) and sec θ directly. The loop does not vectorise (its
    loads are indexed by each survivor's bracket: LLVM does not gather on this target), so
    a finished survivor is skipped rather than computed and discarded."""
    lo_s, hi_s, piece_s = brackets
    w_h, m_h = hover
    while True:
        active = 0
        for s in range(n_surv):
            lo = lo_s[s]
            hi = hi_s[s]
            if lo >= hi or (trend is not None and piece_s[s] == SCALE_EXACT):
                continue  # done, or not for this loop (the loop does not vectorise anyway)
            mid = (lo + hi) >> 1
            if trend is None:
                u, root, sec, _ = scales
                desc = _descends(u[mid], u[mid + 1], root[mid], root[mid + 1], sec[mid],
                                 sec[mid + 1], w_h[s], m_h[s], drive, supply, env)
            else:
                desc = _scaled_descends(mid, piece_s[s], scales, w_h[s], m_h[s], drive,
                                        supply, env)
            hi_s[s] = mid if desc else hi
            lo_s[s] = lo if desc else mid + 1
            active += 1
        if active == 0:
            return


@numba.njit(inline="always")
def _bisect_exact(n_surv, survivors, brackets, scales, hover, drive, supply, env, trend):
    """The θ bisections of the survivors whose bracket straddles ω_lo or ω_hi
    (:data:`SCALE_EXACT`, rare), in lockstep, with :func:`_descends_trend`; ``hover`` is
    (ω_h, M_h, mass) per survivor (``survivors`` gives each one's propeller), the rest as
    :func:`_bisect_scaled`'s."""
    lo_s, hi_s, piece_s = brackets
    w_h, m_h, mass = hover
    while True:
        active = 0
        for s in range(n_surv):
            if piece_s[s] != SCALE_EXACT:
                continue
            lo = lo_s[s]
            hi = hi_s[s]
            mid = (lo + hi) >> 1
            r = survivors[s]
            desc = _descends_trend(mid, scales, w_h[s], m_h[s],
                                   hover_thrust(mass[s], env.hover_per_mass), drive, supply,
                                   env, _trend_row(trend, r))
            go = lo < hi
            hi_s[s] = mid if go and desc else hi
            lo_s[s] = mid + 1 if go and not desc else lo
            active += go
        if active == 0:
            return


@numba.njit(inline="always")
def _argmax_scan(kmax, rot, mass, drive, supply, env, tables, tr):
    """Reference: first maximiser of Z over k = 0..kmax by a linear scan.

    The only search for a tabulated propeller: the scaling ω ∝ sqrt(sec θ) behind the
    lockstep bisection of :func:`search_blocks` holds for constant coefficients only.
    """
    best_k = 0
    best_z = -1.0
    for k in range(kmax + 1):
        z = _distance_at(k, rot, mass, drive, supply, env, tables, tr)
        if z > best_z:
            best_z = z
            best_k = k
    return best_k


@numba.njit(inline="always")
def grid_last_index(theta_max, step):
    """K = floor(θ_max/step), the index of the last grid angle K·step ≤ θ_max, robust to
    rounding (semantics step 4): floor(θ_max/step + 1e-12), less one if that angle is beyond
    θ_max. One step back is always enough (the slack and the quotient's rounding are far
    below one step for θ_max ≤ π/2 and step ≥ 1e-4 rad), so there is no loop and no branch:
    a loop over the survivors that computes it vectorises."""
    kk = int(math.floor(max(theta_max, 0.0) / step + 1e-12))
    kk = kk - 1 if (kk > 0) & (kk * step > theta_max) else kk
    return kk if theta_max > 0.0 else 0


# --------------------------------------------------------------------------------------
# The search kernel: blocks → motors → propellers (checks, survivors, records)


@numba.njit(inline="always")
def _environment(settings, grid):
    o = settings.opt
    n = float(settings.rotors)
    return _Env(n, o[Opt.RHO], o[Opt.G], o[Opt.BMCF], o[Opt.I_OTHER], o[Opt.STEP],
                o[Opt.MASS_FACTOR], o[Opt.CD_LEVEL], o[Opt.CD_TILTED],
                hover_thrust_per_mass(o[Opt.G], n),  # g/n [N/kg]
                grid.speed_shape.shape[0] - 2, settings.battery_in_factor,
                settings.theta_method, settings.thesis_mode)


@numba.njit(inline="always")
def _set_check_values(st):
    """``(value, limit)`` of every "set" check of ``_layout.CHECKS``, in their order (one
    line per check): the check passes when value ≤ limit. ``st`` is a :class:`_CheckState`
    (scalars in the search kernel; arrays in one-build evaluation, which runs this same
    function, so both decide and report the same checks)."""
    return ((st.w_h, st.wmax),  # hover_speed, eq 3.43
            (st.ie_h, st.iemax),  # hover_esc_current, eq 3.44
            (st.ib_h, st.ibmax),  # hover_battery_current, eq 3.45
            (st.w_f, st.wmax),  # full_throttle_speed, eq 3.43
            (st.im_f, st.iemax),  # full_throttle_esc_current, eq 3.44
            (st.ib_f, st.ibmax),  # full_throttle_battery_current, eq 3.45
            )


@numba.njit(inline="always")
def _set_check(st):
    """The first failing "set" check of one set (:func:`_set_check_values`), as its
    :class:`Check` slot, or PASSED. Branch-free (selects over a loop LLVM unrolls), so that
    the check loop vectorises; visited in reverse order so that the first failing wins."""
    values = _set_check_values(st)
    code = PASSED
    for q in range(len(values) - 1, -1, -1):
        if not values[q][0] <= values[q][1]:
            code = SET_CHECK_SLOTS[q]
    return code


@numba.njit(inline="always")
def _max_pitch(t_max, mass, env):
    """θ_max of one set [rad] (eq 3.27; 0 where it cannot hover), branch-free, so that the
    loop over the survivors that computes it vectorises."""
    return max_pitch_from_lift_ratio(lift_ratio(t_max, env.n, mass, env.g))


@numba.njit(inline="always")
def _bracket_top(kmax, count, env):
    """The top of a survivor's θ bisection bracket: K, or 0 when the linear scan decides
    (the θ method "scan", beyond the grid, or a tabulated propeller)."""
    fast = not (env.theta_method == Theta.SCAN or kmax > env.kmax_table or count > 1)
    return kmax if fast else 0


@numba.njit(inline="always")
def _distance_angle(kmax, lo, count, rot, mass, drive, supply, env, tables, tr):
    """θ_Z of step 4 as a grid index, and whether V and cos θ_Z are computed exactly (else
    read from the grid): the bisection's answer ``lo``, or the linear scan (the θ method
    "scan", beyond the grid, or a tabulated propeller, whose ω is not ∝ sqrt(sec θ)) over
    the grid angles 0 … ``kmax`` (the last ≤ θ_max, :func:`grid_last_index`)."""
    if env.theta_method == Theta.SCAN or kmax > env.kmax_table or count > 1:
        kz = _argmax_scan(kmax, rot, mass, drive, supply, env, tables, tr)
    else:
        kz = lo
    return kz, env.theta_method == Theta.SCAN or kz > env.kmax_table or count > 1


@numba.njit(inline="always")
def _distance_checks(cos_z, speed_z, rot, mass, drive, supply, env, tables, tr):
    """The survivor checks at θ_Z (thrust m·g/(n·cos θ_Z)) and Z_max: (failed check or
    PASSED, Z_max); ``speed_z`` is V(θ_Z) [m/s] (eq 3.33)."""
    t_z = mass * env.g / (env.n * cos_z)
    w_z, m_z = _rotor_at_thrust(t_z, rot, env.rho, tables, tr)
    return _distance_verdict(w_z, m_z, speed_z, drive, supply, env)


@numba.njit(inline="always")
def _distance_verdict(w_z, m_z, speed_z, drive, supply, env):
    """:func:`_distance_checks` from the rotor's speed [rad/s] and torque [N·m] at θ_Z."""
    im_z, um_z, sig_z, ie_z, ib_z = _electric_chain(w_z, m_z, drive, supply, env)
    if not w_z <= drive.wmax:  # eq 3.43
        return Check.DISTANCE_SPEED, 0.0
    if not ie_z <= supply.iemax:  # eq 3.44
        return Check.DISTANCE_ESC_CURRENT, 0.0
    if not ib_z <= supply.ibmax:  # eq 3.45
        return Check.DISTANCE_BATTERY_CURRENT, 0.0
    return PASSED, speed_z * endurance(supply.cb, ib_z, env.bmcf)  # eq 3.18


@numba.njit(inline="always")
def _set_metrics(metric, st):
    """The metric row of a feasible set (one line per :class:`Metric`)."""
    metric[Metric.HOVER_ENDURANCE_MIN] = st.t_hover_min
    metric[Metric.HOVER_SPEED_RPM] = st.w_h / RPM
    metric[Metric.HOVER_TORQUE_NM] = st.m_h
    metric[Metric.HOVER_CURRENT_A] = st.ib_h
    metric[Metric.HOVER_THROTTLE] = st.sig_h
    metric[Metric.FULL_THROTTLE_SPEED_RPM] = st.w_f / RPM
    metric[Metric.FULL_THROTTLE_CURRENT_A] = st.ib_f
    metric[Metric.EFFICIENCY] = st.n * st.m_f * st.w_f / (st.ub * st.ib_f)
    metric[Metric.MAX_THRUST_PER_ROTOR_N] = st.t_max
    metric[Metric.PAYLOAD_KG] = st.payload
    metric[Metric.MAX_PITCH_RAD] = st.theta_max
    metric[Metric.MAX_SPEED_M_S] = st.v_max
    metric[Metric.MAX_DISTANCE_M] = st.z_max
    metric[Metric.MAX_DISTANCE_PITCH_RAD] = st.theta_z
    metric[Metric.MASS_KG] = st.mass
    metric[Metric.COST_USD] = st.cost


_COST_OBJECTIVES = tuple(int(Objective[o.upper()]) for o, metric, per_cost, _ in
                         OBJECTIVE_DEFINITIONS if per_cost or metric == "cost_usd")
"""The objectives that read the cost (NaN for a set of unknown cost)."""


@numba.njit(inline="always")
def _set_objectives(obj, metric):
    """The objective values of a metric row (one line per :class:`Objective`; larger is
    better): sign·metric[/cost] as ``OBJECTIVE_DEFINITIONS`` declares them (a test checks
    this function against the declaration). Straight-line: a loop over the declaration
    costs 20 % of the search (a branch and a table load per objective and set)."""
    cost = metric[Metric.COST_USD]
    obj[Objective.MAX_HOVER_ENDURANCE] = metric[Metric.HOVER_ENDURANCE_MIN]
    obj[Objective.MAX_EFFICIENCY] = metric[Metric.EFFICIENCY]
    obj[Objective.MAX_THRUST] = metric[Metric.MAX_THRUST_PER_ROTOR_N]
    obj[Objective.MAX_PAYLOAD] = metric[Metric.PAYLOAD_KG]
    obj[Objective.MAX_PITCH] = metric[Metric.MAX_PITCH_RAD]
    obj[Objective.MAX_SPEED] = metric[Metric.MAX_SPEED_M_S]
    obj[Objective.MAX_DISTANCE] = metric[Metric.MAX_DISTANCE_M]
    obj[Objective.MIN_MASS] = -metric[Metric.MASS_KG]
    if cost == cost:
        obj[Objective.MIN_COST] = -cost
        obj[Objective.MAX_ENDURANCE_PER_COST] = metric[Metric.HOVER_ENDURANCE_MIN] / cost
        obj[Objective.MAX_EFFICIENCY_PER_COST] = metric[Metric.EFFICIENCY] / cost
        obj[Objective.MAX_PAYLOAD_PER_COST] = metric[Metric.PAYLOAD_KG] / cost
        obj[Objective.MAX_DISTANCE_PER_COST] = metric[Metric.MAX_DISTANCE_M] / cost
    else:  # unknown cost: NaN as the formulas give (never a pick), without the 4 divisions
        for o in _COST_OBJECTIVES:
            obj[o] = np.nan


@numba.njit(inline="always")
def _requirement_met(x, op, limit):
    """One requirement (``payload_kg>=1``): ``x op limit`` for an :class:`Op` code."""
    if op == Op.GE:
        return x >= limit
    if op == Op.LE:
        return x <= limit
    if op == Op.GT:
        return x > limit
    return x < limit


# The search kernel is one function by exception to the 150-line rule (issue 16): numba
# binds every array of a structure passed to a function, inlined or not, to a new reference
# (an atomic increment at entry and a decrement at every exit) and cannot prune them across
# loops and branches; split per motor or per survivor (tried: 5 steps of ≤ 50 lines each)
# that costs 70 reference counts per motor and the search ran 2-3× slower (0.18-0.36 s CPU
# against 0.065 s on the thesis catalog). So the loops stay in this body, which unpacks the
# named structures once per call; every formula is in the small inlined chain functions
# above, which take scalars (and the table rows) only.
@numba.njit(cache=True, error_model="numpy", nogil=True)
def search_blocks(settings, parts, results, tables, mp_ok, block_start, block_stop,
                  row_start):
    """:func:`_search_blocks` with the propellers' speed trend (``parts.prop.trend``) as an
    argument of its own, so that numba prunes the trend's branches when it is None."""
    return _search_blocks(settings, parts, results, tables, mp_ok, parts.prop.trend,
                          block_start, block_stop, row_start)


@numba.njit(cache=True, error_model="numpy", nogil=True)
def _search_blocks(settings, parts, results, tables, mp_ok, trend, block_start, block_stop,
                   row_start):
    """Evaluate every set of the (battery, ESC) blocks ``block_start ≤ b < block_stop``.

    Block b is battery ``b // n_esc``, ESC ``b % n_esc`` (0-based); inside a block the motors
    k with a surviving ESC/motor pair (``pairs.motor[pairs.start[j]:pairs.start[j+1]]``) and
    every propeller are visited in ascending order, so sets are visited in ascending linear
    index ((i·n_esc + j)·n_motor + k)·n_prop + r.

    ``settings`` (:class:`Settings`), ``parts`` (:class:`Parts`) and ``results``
    (:class:`Results`, updated in place) are the named structures above. ``tables`` is None
    when every propeller has constant coefficients (numba prunes the table branches at
    compile time: the formula's code path), else the packed tables ``(count, speed,
    thrust_coeff, torque_coeff)`` per propeller
    (:class:`copterlab.measured.measured_propeller.PackedCoefficients`): a propeller with
    ``count > 1`` gets its hover, full-throttle and distance-grid speeds from the table
    roots and its flight-distance angle from the linear scan. ``mp_ok`` (n_motor × n_prop)
    is the propeller/motor size check, None when no motor limits the propeller size (the
    mask is then pruned, as ``tables``); the propellers outside a motor's range are
    counted, not visited.

    ``results.counts`` gets the sets rejected by each check (:class:`Check` slots), then
    the feasible sets (slot FEASIBLE); each feasible set that meets the requirements
    updates the picks (strictly better replaces: the first set in loop order wins ties)
    and is written from ``row_start`` on: its metric row to ``results.rows``
    (``settings.row_output`` METRICS) or its P terms to the columns of ``results.terms``
    (CRITERION); with NONE nothing is written (``row_end − row_start`` is then only the
    number of such sets, no buffer limit).

    Returns
    -------
    (next_block, row_end) : the first block not processed (the call stops early when the row
    buffer could overflow in the next block) and the row after the last one written.
    """
    env = _environment(settings, parts.grid)
    n = env.n
    p_d, p_ct, p_cm, p_wk, p_mk, p_mass, p_cost, p_af_mass, p_area = parts.prop[:9]
    m_ke, m_kt, m_ikt, m_im0, m_rm, m_wmax, m_mass, m_cost = parts.motor
    e_re, e_ksw, e_imax, e_mass, e_cost = parts.esc
    b_cb, b_ub, b_iub, b_ibmax, b_mass, b_cost = parts.battery
    pair_start, pair_motor, be_ok, bm_ok, mp_range = parts.pairs
    speed_shape, sec, sqrt_sec, cos_grid = parts.grid
    scale_speed, scale_torque = _scaling_tables(sec, sqrt_sec, trend)
    scales = (speed_shape, sqrt_sec, sec, (scale_speed, scale_torque))
    ft_battery_group, ft_esc_group, ft_speed, ft_torque, ft_current, ft_thrust = parts.full
    counts, best_value, best_index, best_rows, rows, terms, row_index = results
    cons_metric, cons_op, cons_value = settings.cons_metric, settings.cons_op, \
        settings.cons_value
    row_output = settings.row_output
    capacity = terms.shape[1] if row_output == RowOutput.CRITERION else rows.shape[0]
    n_esc = e_re.shape[0]
    n_motor = m_ke.shape[0]
    n_prop = p_d.shape[0]
    metric = np.empty(N_METRICS)
    v_code = np.empty(n_prop, dtype=np.int64)
    survivors = np.empty(n_prop, dtype=np.int64)
    hist = np.zeros(N_CHECKS + 1, dtype=np.int64)
    v_wh, v_mh, s_w, s_m, s_im, s_t, a_tmax, a_theta, a_ratio, a_mass = (
        np.empty(n_prop), np.empty(n_prop), np.empty(n_prop), np.empty(n_prop),
        np.empty(n_prop), np.empty(n_prop), np.empty(n_prop), np.empty(n_prop),
        np.empty(n_prop), np.empty(n_prop))
    obj = np.empty(N_OBJECTIVES)
    a_lo = np.empty(n_prop, dtype=np.int64)
    a_hi = np.empty(n_prop, dtype=np.int64)
    a_kmax = np.empty(n_prop, dtype=np.int64)
    a_piece = np.empty(n_prop, dtype=np.int64)
    a_wh = np.empty(n_prop)
    a_mh = np.empty(n_prop)
    written = row_start
    b = block_start
    while b < block_stop:
        i = b // n_esc
        j = b % n_esc
        q0 = pair_start[j]
        q1 = pair_start[j + 1]
        if row_output != RowOutput.NONE and written + (q1 - q0) * n_prop > capacity:
            break
        b += 1
        counts[Check.ESC_MOTOR_CURRENT_MARGIN] += (n_motor - (q1 - q0)) * n_prop
        if not be_ok[i, j]:
            counts[Check.BATTERY_ESC_VOLTAGE] += (q1 - q0) * n_prop
            continue
        use_table = ft_battery_group[i] >= 0
        tab_i = ft_battery_group[i] if use_table else 0
        tab_j = ft_esc_group[j] if use_table else 0
        supply = _Supply(b_cb[i], b_ub[i], b_iub[i], b_ibmax[i], b_mass[i], e_re[j], e_ksw[j],
                         e_imax[j], e_mass[j])
        base_cost = b_cost[i] + n * e_cost[j]
        for q in range(q0, q1):
            k = pair_motor[q]
            if not bm_ok[i, k]:
                counts[Check.BATTERY_MOTOR_CELLS] += n_prop
                continue
            if mp_ok is None:  # no propeller size limits (compiled without the mask)
                r_lo = 0
                r_hi = n_prop
            else:
                r_lo = mp_range[k, 0]
                r_hi = mp_range[k, 1]
                counts[Check.PROPELLER_MOTOR_SIZE] += n_prop - (r_hi - r_lo)
            # The loops over the propellers index with unsigned integers: a signed index
            # carries numba's negative-index wrap-around, and a vectorised loop then gathers
            # its lanes one by one instead of loading them together.
            u_lo = np.uint64(r_lo)
            u_hi = np.uint64(r_hi)
            drive = _Drive(m_ke[k], m_kt[k], m_ikt[k], m_im0[k], m_rm[k], m_wmax[k], m_mass[k])
            set_cost_km = base_cost + n * m_cost[k]
            index_base = ((i * n_esc + j) * n_motor + k) * n_prop
            # Full throttle of every propeller: the table row, or computed per set (one plain
            # array for the check loop either way: no masked loads, no branch inside it).
            if use_table:
                f_w = ft_speed[tab_i, tab_j, k]
                f_m = ft_torque[tab_i, tab_j, k]
                f_im = ft_current[tab_i, tab_j, k]
                f_t = ft_thrust[tab_i, tab_j, k]
            else:
                for r in range(u_lo, u_hi):
                    s_w[r], s_m[r], s_im[r], s_t[r] = _full_throttle_and_thrust(
                        supply.ub, supply.re, r, p_d[r], p_ct[r], p_cm[r], drive, env.rho,
                        tables, _trend_row(trend, r))
                f_w = s_w
                f_m = s_m
                f_im = s_im
                f_t = s_t
            # The hover speed and torque of every propeller, then the "set" checks: two
            # loops that vectorise, each with few stores (with more, the run-time alias
            # checks LLVM would need exceed its limit and the loop stays scalar). The
            # survivors' mass and hover currents are computed again below, from the same
            # inputs by the same functions.
            for r in range(u_lo, u_hi):
                mass = total_mass(p_af_mass[r], supply.mb, p_mass[r], drive.mm, supply.me, n,
                                  env.battery_in_factor, env.mass_factor)  # eq 3.19
                v_wh[r], v_mh[r] = _rotor_at_thrust(
                    hover_thrust(mass, env.hover_per_mass),
                    _Rotor(r, p_d[r], p_wk[r], p_mk[r], p_area[r]), env.rho, tables,
                    _trend_row(trend, r))
            for r in range(u_lo, u_hi):
                mass = total_mass(p_af_mass[r], supply.mb, p_mass[r], drive.mm, supply.me, n,
                                  env.battery_in_factor, env.mass_factor)  # eq 3.19
                w_h = v_wh[r]
                im_h, um_h, sig_h, ie_h, ib_h = _electric_chain(w_h, v_mh[r], drive, supply, env)
                # at σ = 1 the ESC draws (1 + k_sw)·I_m (I_m in thesis mode, k_sw = 0), eq 3.16
                ib_f = battery_current(esc_input_current_with_switching(1.0, f_im[r],
                                                                        supply.ksw),
                                       n, env.i_other)
                code = _set_check(_CheckState(w_h, ie_h, ib_h, sig_h, f_w[r], f_im[r], ib_f,
                                              p_d[r], drive.wmax, supply.iemax, supply.ibmax))
                # A set that passes them but whose full-throttle lift does not carry it is
                # counted here, not among the survivors (their phases would skip it), except
                # in thesis mode, where it is feasible with no payload (phase 3).
                cannot_hover = not lift_ratio(f_t[r], n, mass, env.g) > 1.0
                if code == PASSED and cannot_hover and not env.thesis_mode:
                    code = Check.CANNOT_HOVER
                if mp_ok is not None:
                    if not mp_ok[k, r]:
                        code = Check.PROPELLER_MOTOR_SIZE
                v_code[r] = code  # the only store: with more, LLVM does not vectorise it
            # Count rejections by check and compact the survivors, without branches, with
            # what the survivors' loops read (T_max, the hover state, the mass), so that
            # they read it in order.
            n_surv = 0
            for r in range(r_lo, r_hi):
                code = v_code[r]
                hist[code] += 1
                survivors[n_surv] = r
                a_tmax[n_surv] = f_t[r]
                a_wh[n_surv] = v_wh[r]
                a_mh[n_surv] = v_mh[r]
                a_mass[n_surv] = total_mass(p_af_mass[r], supply.mb, p_mass[r], drive.mm,
                                            supply.me, n, env.battery_in_factor,
                                            env.mass_factor)  # eq 3.19
                n_surv += code == PASSED
            # Survivors, phase 1: θ_max (a loop that vectorises: it stores nothing else,
            # so the lift ratio and K are computed again in the next loop), then the
            # bisection bracket of each and the scaling of the hover state over it.
            for s in range(n_surv):
                a_theta[s] = _max_pitch(a_tmax[s], a_mass[s], env)
            n_exact = 0
            for s in range(n_surv):
                r = survivors[s]
                a_ratio[s] = lift_ratio(a_tmax[s], n, a_mass[s], env.g)
                a_kmax[s] = grid_last_index(a_theta[s], env.step)
                a_hi[s] = _bracket_top(a_kmax[s], _table_count(r, tables), env)
                a_lo[s] = 0
                t_h = hover_thrust(a_mass[s], env.hover_per_mass)
                a_piece[s] = _scaling_piece(t_h, t_h * sec[a_hi[s]], _trend_row(trend, r))
                n_exact += a_piece[s] == SCALE_EXACT
            # Phase 2: the θ bisections (:func:`_bisect_scaled`, :func:`_bisect_exact`).
            if env.kmax_table >= 0:
                brackets = (a_lo, a_hi, a_piece)
                _bisect_scaled(n_surv, brackets, scales, (a_wh, a_mh), drive, supply, env,
                               trend)
                if n_exact > 0:
                    _bisect_exact(n_surv, survivors, brackets, scales, (a_wh, a_mh, a_mass),
                                  drive, supply, env, trend)
            # Phase 3: payload, V_max, the distance and its checks; the feasible sets' rows.
            for s in range(n_surv):
                r = survivors[s]
                mass = a_mass[s]
                t_max = a_tmax[s]
                w_h = a_wh[s]
                m_h = a_mh[s]
                sig_h, ib_h = _electric_chain(w_h, m_h, drive, supply, env)[2::2]
                rot = _Rotor(r, p_d[r], p_wk[r], p_mk[r], p_area[r])
                tr = _trend_row(trend, r)
                ib_f = battery_current(esc_input_current_with_switching(1.0, f_im[r],
                                                                        supply.ksw),
                                       n, env.i_other)  # as in the check loop
                if a_ratio[s] > 1.0:  # it can hover
                    payload = payload_mass(t_max, n, mass, env.g)  # eq 3.26
                    theta_max = a_theta[s]
                    v_max = forward_speed_at_max_pitch(a_ratio[s], mass, env.rho, rot.area,
                                                       env.g, env.cd1, env.cd2)  # eq 3.33
                else:  # thesis mode only (the check loop counted the others)
                    payload = theta_max = v_max = 0.0
                theta_z = z_max = 0.0  # grid {0}: the distance checks are the hover checks
                if theta_max > 0.0:
                    count = _table_count(r, tables)
                    kz, exact = _distance_angle(a_kmax[s], a_lo[s], count, rot, mass, drive,
                                                supply, env, tables, tr)
                    theta_z = kz * env.step
                    if exact:
                        cos_z = math.cos(theta_z)
                        v_z = forward_speed(theta_z, mass, env.rho, rot.area, env.g, env.cd1,
                                            env.cd2)  # eq 3.33
                    else:  # V(θ_k) = u_k·sqrt(m·g/(ρ·S)), u_k = forward_speed(θ_k, 1, 1, 1, 1)
                        cos_z = cos_grid[kz]
                        v_z = speed_shape[kz] * math.sqrt(mass * env.g / (env.rho * rot.area))
                    piece = a_piece[s]
                    if tr.w0 > 0.0 and not exact and piece != SCALE_EXACT:
                        # a propeller with a speed trend: the bisection's exact scaling from
                        # the hover state over the bracket (θ_Z is in it), instead of the
                        # chain's log and exp (without a trend the chain is a sqrt)
                        code, z_max = _distance_verdict(
                            w_h * scale_speed[_scaling_index(piece, kz, sec.shape[0])],
                            m_h * scale_torque[_scaling_index(piece, kz, sec.shape[0])],
                            v_z, drive, supply, env)
                    else:
                        code, z_max = _distance_checks(cos_z, v_z, rot, mass, drive, supply,
                                                       env, tables, tr)
                    if code != PASSED:
                        counts[code] += 1
                        continue
                counts[FEASIBLE] += 1
                _set_metrics(metric, _SetState(
                    n, supply.ub, w_h, m_h, sig_h, ib_h, f_w[r], f_m[r], ib_f,
                    t_max, payload, theta_max, v_max, z_max, theta_z,
                    endurance(supply.cb, ib_h, env.bmcf) / MINUTE,  # eq 3.18
                    mass, set_cost_km + n * p_cost[r]))
                ok = True
                for c in range(cons_metric.shape[0]):
                    ok = _requirement_met(metric[cons_metric[c]], cons_op[c], cons_value[c])
                    if not ok:
                        break
                if not ok:
                    continue
                _set_objectives(obj, metric)
                for o in range(N_OBJECTIVES):
                    if obj[o] > best_value[o]:
                        best_value[o] = obj[o]
                        best_index[o] = index_base + r
                        for c in range(N_METRICS):
                            best_rows[o, c] = metric[c]
                if row_output == RowOutput.METRICS:
                    for c in range(N_METRICS):
                        rows[written, c] = metric[c]
                    row_index[written] = index_base + r
                elif row_output == RowOutput.CRITERION:  # P's terms only, column-major
                    for c in range(N_CRITERION):
                        terms[c, written] = metric[CRITERION_COLUMNS[c]]
                    row_index[written] = index_base + r
                written += 1
    for c in range(N_CHECKS):
        counts[c] += hist[c]  # the "set" checks, counted per propeller
    return b, written


@numba.njit(cache=True, error_model="numpy")
def full_throttle_table(group_voltage, group_resistance, prop, motor, rho, tables):
    """:func:`_full_throttle_table` with ``prop.trend`` as an argument (pruned when None)."""
    return _full_throttle_table(group_voltage, group_resistance, prop, motor, rho, tables,
                                prop.trend)


@numba.njit(cache=True, error_model="numpy")
def _full_throttle_table(group_voltage, group_resistance, prop, motor, rho, tables, trend):
    """Full-throttle speed, torque, motor current and thrust T_max (step 2) for every battery
    voltage group × ESC resistance group × motor × propeller: they do not depend on the
    masses, so sets that share U_b and R_e share them (arrays of shape (n_ub, n_re, n_motor,
    n_prop)). ``prop`` needs ``d``, ``ct`` and ``cm`` only; ``tables`` as in
    :func:`search_blocks`."""
    nu = group_voltage.shape[0]
    ne = group_resistance.shape[0]
    nm = motor.ke.shape[0]
    npr = prop.d.shape[0]
    w = np.empty((nu, ne, nm, npr))
    t = np.empty((nu, ne, nm, npr))
    c = np.empty((nu, ne, nm, npr))
    f = np.empty((nu, ne, nm, npr))
    for a in range(nu):
        for e in range(ne):
            for k in range(nm):
                drive = _Drive(motor.ke[k], motor.kt[k], motor.ikt[k], motor.im0[k],
                               motor.rm[k], motor.wmax[k], motor.mass[k])
                for r in range(npr):
                    w[a, e, k, r], t[a, e, k, r], c[a, e, k, r], f[a, e, k, r] = \
                        _full_throttle_and_thrust(group_voltage[a], group_resistance[e], r,
                                                  prop.d[r], prop.ct[r], prop.cm[r], drive,
                                                  rho, tables, _trend_row(trend, r))
    return w, t, c, f


@numba.njit(cache=True, error_model="numpy")
def criterion_values(rows, weights, maxima, columns, cost_term):
    """Decision criterion P (eq 3.46) of metric rows: Σ w·p/p_max / Σ w.

    ``columns`` are the metric columns of the six terms, ``maxima`` their p_max over the
    admissible sets; term ``cost_term`` is min_cost/cost (p_max is min cost there); a term
    whose p_max is 0 (or whose weight is 0) adds nothing; a row of unknown cost (NaN) gets
    −inf unless the cost weight is 0. The coefficients w/(p_max·Σw)
    are formed once, so P is a few ulp from the literal formula.
    """
    n = rows.shape[0]
    m = weights.shape[0]
    total_weight = 0.0
    for q in range(m):
        total_weight += weights[q]
    coeff = np.zeros(m)
    cost_coeff = 0.0
    for q in range(m):
        if weights[q] == 0.0:
            continue
        if q == cost_term:
            cost_coeff = weights[q] * maxima[q] / total_weight
        elif maxima[q] > 0.0:
            coeff[q] = weights[q] / (maxima[q] * total_weight)
    cost_col = columns[cost_term]
    cost_weight = weights[cost_term] / total_weight
    out = np.empty(n)
    for i in range(n):
        cost = rows[i, cost_col]
        # min_cost/cost; a set that costs nothing is the cheapest (term 1), never 0/0; a
        # set of unknown cost (NaN) gets -inf when the cost term counts (never picked)
        if cost_weight == 0.0:
            acc = 0.0
        elif cost > 0.0:
            acc = cost_coeff / cost
        elif cost != cost:
            out[i] = -np.inf
            continue
        else:
            acc = cost_weight
        for q in range(m):
            if q != cost_term:  # its coefficient is 0 (+0.0 changes nothing; NaN·0 would)
                acc += coeff[q] * rows[i, columns[q]]
        out[i] = acc
    return out


@numba.njit(cache=True)
def pareto_insert(rows, row_index, start, columns, signs, front_values, front_index,
                  front_rows, n_front):
    """Merge ``rows[start:]`` into a Pareto front kept in ``front_*[:n_front]``.

    Objective c of a row is ``signs[c]·rows[i, columns[c]]`` (every objective maximised). A
    row enters when no front member dominates it (≥ in every objective, > in one); members
    it dominates leave. Equal rows do not dominate each other (all copies stay). The
    result does not depend on the order of the rows.

    Returns
    -------
    (n_front, next_row) : the front size, and the first row not merged (``len(rows)`` when
    done; less when the front arrays are full: enlarge them and call again from there).
    """
    d = columns.shape[0]
    cap = front_values.shape[0]
    v = np.empty(d)
    for i in range(start, rows.shape[0]):
        for c in range(d):
            v[c] = signs[c] * rows[i, columns[c]]
        dominated = False
        for f in range(n_front):
            ge = True
            gt = False
            for c in range(d):
                a = front_values[f, c]
                if a < v[c]:
                    ge = False
                    break
                if a > v[c]:
                    gt = True
            if ge and gt:
                dominated = True
                break
        if dominated:
            continue
        kept = 0
        for f in range(n_front):
            ge = True
            gt = False
            for c in range(d):
                a = v[c]
                b = front_values[f, c]
                if a < b:
                    ge = False
                    break
                if a > b:
                    gt = True
            if ge and gt:
                continue
            if kept != f:
                for c in range(d):
                    front_values[kept, c] = front_values[f, c]
                for c in range(front_rows.shape[1]):
                    front_rows[kept, c] = front_rows[f, c]
                front_index[kept] = front_index[f]
            kept += 1
        n_front = kept
        if n_front == cap:
            return n_front, i
        for c in range(d):
            front_values[n_front, c] = v[c]
        for c in range(front_rows.shape[1]):
            front_rows[n_front, c] = rows[i, c]
        front_index[n_front] = row_index[i]
        n_front += 1
    return n_front, rows.shape[0]


# --------------------------------------------------------------------------------------
# Element-wise table functions for one-build evaluation (copterlab.design.evaluate): each
# element i uses table row ``row[i]`` of the packed tables (``count``, ``speed`` and the
# coefficient arrays of PackedCoefficients).


@numba.njit(cache=True, error_model="numpy")
def table_speeds_for_thrust(thrust_n, rho, diameter_m, row, count, speed, thrust_coeff):
    """Rotor speeds [rad/s] for thrusts with tabulated C_T(ω) (1-D arrays of one length)."""
    out = np.empty(thrust_n.shape[0])
    for i in range(thrust_n.shape[0]):
        q = row[i]
        out[i] = speed_for_thrust_table(thrust_n[i], rho, diameter_m[i], speed[q],
                                        thrust_coeff[q], count[q])
    return out


@numba.njit(cache=True, error_model="numpy")
def table_full_throttle_speeds(ub, rho, diameter_m, ke, kt, im0, rm, re, row, count, speed,
                               torque_coeff):
    """Full-throttle speeds [rad/s] with tabulated C_M(ω) (1-D arrays of one length)."""
    out = np.empty(ub.shape[0])
    for i in range(ub.shape[0]):
        q = row[i]
        out[i] = full_throttle_speed_table(ub[i], rho, diameter_m[i], ke[i], kt[i], im0[i],
                                           rm[i], re[i], speed[q], torque_coeff[q], count[q])
    return out


@numba.njit(cache=True)
def table_values(speed_rad_s, row, count, speed, values):
    """Tabulated coefficients at speeds [-] (1-D arrays of one length)."""
    out = np.empty(speed_rad_s.shape[0])
    for i in range(speed_rad_s.shape[0]):
        q = row[i]
        out[i] = table_coefficient(speed_rad_s[i], speed[q], values[q], count[q])
    return out


# --------------------------------------------------------------------------------------
# The fitted model's speed trend: the per-propeller structure, and element-wise chain
# functions for one-build evaluation (the same inlined functions as the search kernel, so
# that both agree to the last bit).


def propeller_trend(trend_rows, diameter_m, thrust_coeff, torque_coeff, air_density_kg_m3):
    """:class:`PropTrend` of propellers (numpy, once per search or evaluation), or None when
    none has a trend.

    Parameters
    ----------
    trend_rows : ndarray, shape (n, 5), or None
        Per propeller (a_T, a_M, X0, X_lo, X_hi) (``PackedCoefficients.trend``; a row of
        zeros: no trend).
    diameter_m, thrust_coeff, torque_coeff : ndarray, shape (n,)
        D [m], C_T0 and C_M0 [-].
    air_density_kg_m3 : float
        ρ [kg/m³] (in the hover twin's constants).
    """
    if trend_rows is None:
        return None
    t = np.asarray(trend_rows, float)
    has = (t[:, 0] != 0.0) | (t[:, 1] != 0.0)
    if not has.any():
        return None
    d = np.asarray(diameter_m, float)
    w0, wlo, whi = _propeller.trend_speeds(d, np.where(has, t[:, 2], 1.0), t[:, 3], t[:, 4])
    zero = np.zeros_like(d)

    def c(a):
        return np.ascontiguousarray(a, dtype=float)

    pairs = t[has, :2]
    a_t, a_m = (float(x) for x in pairs[0])
    if not ((pairs[:, 0] == a_t) & (pairs[:, 1] == a_m)).all():  # O(n); unique sorts
        raise CopterlabError(f"the propellers' speed trends have "
                             f"{len(np.unique(pairs, axis=0))} different exponent pairs; the "
                             f"design search takes one (a_T, a_M)")
    ct = c(thrust_coeff)
    cm = c(torque_coeff)
    w0, wlo, whi = (c(np.where(has, x, zero)) for x in (w0, wlo, whi))
    safe = [np.where(has, x, 1.0) for x in (w0, wlo, whi)]
    hover = _twins.trend_hover_constants(np.where(has, ct, 1.0), np.where(has, cm, 1.0),
                                         air_density_kg_m3, d, *safe, t[:, 0], t[:, 1])
    return PropTrend(w0, wlo, whi, c(t[:, 0]), c(t[:, 1]), ct, cm,
                     *(c(np.where(has, x, 0.0)) for x in hover),
                     1.0 / (2.0 + a_t), (2.0 + a_m) / (2.0 + a_t))


@numba.njit(cache=True, error_model="numpy")
def trend_rotor_arrays(thrust_n, rho, trend, diameter_m):
    """:func:`_trend_rotor_at_thrust` element-wise (``trend`` a :class:`PropTrend` of
    element arrays, every element with a trend): speed [rad/s] and torque [N·m]."""
    n = thrust_n.shape[0]
    w = np.empty(n)
    m = np.empty(n)
    for q in range(n):
        w[q], m[q] = _trend_rotor_at_thrust(thrust_n[q], _trend_row(trend, q))
    return w, m


@numba.njit(cache=True, error_model="numpy")
def trend_full_throttle_arrays(ub, re, rho, trend, diameter_m, ke, kt, im0, rm):
    """:func:`_full_throttle_at` element-wise for elements with a speed trend: speed
    [rad/s], torque [N·m] and motor current [A]."""
    n = ub.shape[0]
    out = np.empty((3, n))
    for q in range(n):
        drive = _Drive(ke[q], kt[q], 0.0, im0[q], rm[q], 0.0, 0.0)
        out[0, q], out[1, q], out[2, q] = _full_throttle_at(ub[q], re[q], q, diameter_m[q],
                                                            trend.cm[q], drive, rho, None,
                                                            _trend_row(trend, q))
    return out


@numba.njit(cache=True, error_model="numpy")
def trend_coefficient_arrays(speed_rad_s, trend):
    """C_T(ω) and C_M(ω) [-] of elements with a speed trend (:func:`_trend_coefficient`)."""
    n = speed_rad_s.shape[0]
    out = np.empty((2, n))
    for q in range(n):
        tr = _trend_row(trend, q)
        out[0, q] = _trend_coefficient(speed_rad_s[q], tr, True)
        out[1, q] = _trend_coefficient(speed_rad_s[q], tr, False)
    return out


@numba.njit(cache=True, error_model="numpy")
def max_pitch_arrays(lift_ratio_values):
    """θ_max (eq 3.27) of each lift ratio, by the search's own compiled function (the
    branch-free arccos of :mod:`copterlab.vector_math`), for one-build evaluation, so that
    the two agree bit for bit."""
    out = np.empty_like(lift_ratio_values)
    for q in range(lift_ratio_values.shape[0]):
        out[q] = max_pitch_from_lift_ratio(lift_ratio_values[q])
    return out
