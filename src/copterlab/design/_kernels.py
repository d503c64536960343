"""numba kernels of the design search (:mod:`copterlab.design.search`).

The kernels call the shared physics functions of :mod:`copterlab.physics`, compiled with
``numba.njit(inline="always")`` (one model, one place: no formula is re-typed here). A
physics function that calls another physics function (``forward_speed`` calls
``drag_coefficient``) is compiled from its own code object with its global names bound to
the compiled versions of its callees. A physics function that uses ``np.where``
(``payload_mass``, ``max_pitch``) is compiled with its ``np`` bound to numpy's namespace
with a scalar ``where`` (:func:`_scalar_numpy`), so that a scalar call gives a float.

The hover and flight-distance chains use the design model's division-free forms
(``speed_for_thrust_factor``, ``torque_for_thrust_factor``, ``motor_current_inverse``,
``throttle_inverse``, ``hover_thrust``) with per-component constants computed once, with
numpy, by the search and by evaluate alike (``p_wk``, ``p_mk``, ``m_ikt``, ``b_iub``).

No ``fastmath`` flag: the checks compare with non-strict limits (≤), and a flag that moves
a value by an ulp could put a set exactly on a limit on the other side of it than
:mod:`copterlab.design.evaluate` puts it. ``error_model="numpy"`` (x/0 gives ±inf or NaN
as in numpy, no exception) changes no result.

Layout of a metric row (``METRIC_NAMES`` of :mod:`copterlab.design.evaluate`, same order):
0 hover_endurance_min, 1 hover_speed_rpm, 2 hover_torque_nm, 3 hover_current_a,
4 hover_throttle, 5 full_throttle_speed_rpm, 6 full_throttle_current_a, 7 efficiency,
8 max_thrust_per_rotor_n, 9 payload_kg, 10 max_pitch_rad, 11 max_speed_m_s,
12 max_distance_m, 13 max_distance_pitch_rad, 14 mass_kg, 15 cost_usd.
"""

from __future__ import annotations

import math
import types

import numba
import numpy as np

from copterlab import jit as _jit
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


def _scalar_numpy():
    """numpy's namespace with ``where`` on scalars, for the physics functions that use it.

    numba's ``np.where`` on three scalars returns a 0-d array (a heap allocation per call);
    the kernels call those functions on scalars only, so their ``np`` is bound to this
    module, where ``where`` is :func:`_select` and every other name is numpy's. The formula
    is still the physics module's own code, and its numpy results are unchanged.
    """
    module = types.ModuleType("copterlab_scalar_numpy")
    module.__dict__.update({k: v for k, v in vars(np).items() if not k.startswith("__")})
    module.where = _select
    return module


_NP_SCALAR = _scalar_numpy()

speed_for_thrust_factor = _inline(_propeller.speed_for_thrust_factor)
torque_for_thrust_factor = _inline(_propeller.torque_for_thrust_factor)
thrust = _inline(_propeller.thrust)
torque = _inline(_propeller.torque)
motor_current = _inline(_motor.motor_current)
motor_current_inverse = _inline(_motor.motor_current_inverse)
motor_voltage = _inline(_motor.motor_voltage)
esc_input_voltage = _inline(_esc.esc_input_voltage)
throttle_inverse = _inline(_esc.throttle_inverse)
esc_input_current = _inline(_esc.esc_input_current)
esc_input_current_with_switching = _inline(_esc.esc_input_current_with_switching)
battery_current = _inline(_battery.battery_current)
endurance = _inline(_battery.endurance)
total_mass = _inline(_airframe.total_mass)
hover_thrust = _inline(_airframe.hover_thrust)
hover_thrust_per_mass = _inline(_airframe.hover_thrust_per_mass)
drag_coefficient = _inline(_drag.drag_coefficient)
forward_speed = _inline(_drag.forward_speed, drag_coefficient=drag_coefficient)
full_throttle_speed = _inline(_powertrain.full_throttle_speed)
lift_ratio = _inline(_performance.lift_ratio)
payload_mass = _inline(_performance.payload_mass, np=_NP_SCALAR)
max_pitch = _inline(_performance.max_pitch, np=_NP_SCALAR)
# Tabulated propeller coefficients (copterlab.physics.coefficient_table, compiled once in
# copterlab.jit): interpolation and the steady speeds as exact roots.
table_coefficient = _jit.table_coefficient
speed_for_thrust_table = _jit.speed_for_thrust_table
full_throttle_speed_table = _jit.full_throttle_speed_table

N_METRICS = 16
N_CHECKS = 14
# Count slots (CHECK_NAMES order): 0 ESC/motor margin, 1-3 the compatibility checks (battery/
# ESC voltage, battery/motor cells, propeller/motor size), 4-9 hover and full throttle,
# 10 cannot hover, 11-13 distance, 14 feasible.
C_MARGIN, C_BATTERY_ESC, C_BATTERY_MOTOR, C_PROPELLER_MOTOR = range(4)
C_CANNOT_HOVER, C_DISTANCE_SPEED, C_DISTANCE_ESC, C_DISTANCE_BATTERY, C_FEASIBLE = range(10, 15)
N_OBJECTIVES = 13

# Option vector layout (float64 array `opt`).
OPT_RHO, OPT_G, OPT_BMCF, OPT_IOTHER, OPT_STEP, OPT_MASS_FACTOR, OPT_CD1, OPT_CD2 = range(8)
N_OPT = 8

# Constraint operators.
OP_GE, OP_LE, OP_GT, OP_LT = 0, 1, 2, 3

# Theta search methods.
THETA_FAST, THETA_SCAN = 0, 1


# The table roots are called, not inlined, into the kernels: inlined several times into
# search_blocks, numba's type inference fails on their loop (a variable assigned on one
# branch only); as calls they cost nothing next to the root finding itself.
@numba.njit(error_model="numpy")
def _table_rotor_at_thrust(thrust_n, diameter_m, rho, count, tab_speed, tab_ct, tab_cm):
    """Speed [rad/s] and torque [N·m] for a thrust with a tabulated C_T(ω), C_M(ω)."""
    w = speed_for_thrust_table(thrust_n, rho, diameter_m, tab_speed, tab_ct, count)
    return w, torque(table_coefficient(w, tab_speed, tab_cm, count), rho, w, diameter_m)


@numba.njit(error_model="numpy")
def _table_full_throttle(ub, rho, diameter_m, ke, kt, im0, rm, re, count, tab_speed, tab_cm):
    """Full-throttle speed [rad/s] and torque [N·m] with a tabulated C_M(ω)."""
    w = full_throttle_speed_table(ub, rho, diameter_m, ke, kt, im0, rm, re, tab_speed, tab_cm,
                                  count)
    return w, torque(table_coefficient(w, tab_speed, tab_cm, count), rho, w, diameter_m)


@numba.njit(inline="always")
def _rotor_at_thrust(thrust_n, speed_factor, torque_factor, diameter_m, rho, count, tab_speed,
                     tab_ct, tab_cm):
    """Speed [rad/s] and torque [N·m] of one rotor producing ``thrust_n`` (eq 3.5).

    A constant propeller (``count`` ≤ 1) uses the closed forms ω = speed_for_thrust_factor,
    M = torque_for_thrust_factor with its per-propeller constants ``speed_factor``
    (speed_per_root_thrust) and ``torque_factor`` (torque_per_thrust); a tabulated one
    (``count`` points of ``tab_speed``, ``tab_ct``, ``tab_cm``) the first root of
    T = C_T(ω)·ρ·n²·D⁴ and M = C_M(ω)·ρ·n²·D⁵ at it.
    """
    if count <= 1:
        return (speed_for_thrust_factor(thrust_n, speed_factor),
                torque_for_thrust_factor(thrust_n, torque_factor))
    return _table_rotor_at_thrust(thrust_n, diameter_m, rho, count, tab_speed, tab_ct, tab_cm)


@numba.njit(inline="always")
def _full_throttle_at(ub, torque_coeff, rho, diameter_m, ke, kt, im0, rm, re, count, tab_speed,
                      tab_cm):
    """Full-throttle speed [rad/s], torque [N·m] and motor current [A] of one rotor (step 2):
    the closed-form root for a constant propeller (``count`` ≤ 1), the table root with
    C_M(ω) otherwise."""
    if count <= 1:
        w = full_throttle_speed(ub, torque_coeff, rho, diameter_m, ke, kt, im0, rm, re)
        m = torque(torque_coeff, rho, w, diameter_m)
    else:
        w, m = _table_full_throttle(ub, rho, diameter_m, ke, kt, im0, rm, re, count, tab_speed,
                                    tab_cm)
    return w, m, motor_current(m, kt, im0)


@numba.njit
def _table_value(speed_rad_s, tab_speed, tab_value, count):
    """A tabulated coefficient at a speed [-] (called, as the table roots above)."""
    return table_coefficient(speed_rad_s, tab_speed, tab_value, count)


@numba.njit(inline="always")
def _hover_chain_current(thrust_n, speed_factor, torque_factor, diameter_m, rho, ke, ikt, im0,
                         rm, re, ksw, iub, rotors, other_current_a, count, tab_speed, tab_ct,
                         tab_cm):
    """Speed, ESC current and battery current of one rotor producing ``thrust_n`` (step 1);
    the propeller's table row (``count`` > 1) or its constants (``count`` ≤ 1). ``ikt`` is
    1/K_T, ``iub`` 1/U_b (the design model's forms of eqs 3.12, 3.14), ``ksw`` the ESC's
    switching loss k_sw (I_e = (σ + k_sw)·I_m; 0 in thesis mode)."""
    w, m = _rotor_at_thrust(thrust_n, speed_factor, torque_factor, diameter_m, rho, count,
                            tab_speed, tab_ct, tab_cm)
    im = motor_current_inverse(m, ikt, im0)
    um = motor_voltage(w, im, ke, rm)
    ue0 = esc_input_voltage(um, im, re)
    sig = throttle_inverse(ue0, iub)
    ie = esc_input_current_with_switching(sig, im, ksw)
    ib = battery_current(ie, rotors, other_current_a)
    return w, m, im, sig, ie, ib


@numba.njit(inline="always")
def _distance_at(k, step, mass, g, rotors, speed_factor, torque_factor, diameter_m, rho, area,
                 ke, ikt, im0, rm, re, ksw, iub, cb, bmcf, other_current_a, cd1, cd2, count,
                 tab_speed, tab_ct, tab_cm):
    """Flight distance Z(θ_k) = V(θ_k)·t(θ_k) [m] with the shared physics (step 4)."""
    theta = k * step
    t_rotor = mass * g / (rotors * math.cos(theta))
    w, m, im, sig, ie, ib = _hover_chain_current(t_rotor, speed_factor, torque_factor,
                                                 diameter_m, rho, ke, ikt, im0, rm, re, ksw,
                                                 iub, rotors, other_current_a, count,
                                                 tab_speed, tab_ct, tab_cm)
    v = forward_speed(theta, mass, rho, area, g, cd1, cd2)
    return v * endurance(cb, ib, bmcf)


@numba.njit(inline="always")
def _surrogate_current(k, sec, sqrt_sec, w_h, torque_h, ke, ikt, im0, rm, re, ksw, iub, rotors,
                       other_current_a):
    """Battery current at θ_k from the hover state by the exact scaling T ∝ sec θ.

    The hover chain of step 1 at thrust T_h·sec θ_k: ω = ω_h·sqrt(sec θ_k) and
    M = M_h·sec θ_k (eqs 3.5: T ∝ ω², M ∝ ω²), then the shared motor/ESC/battery functions
    (``ikt`` = 1/K_T, ``iub`` = 1/U_b as in :func:`_hover_chain_current`).
    """
    w = w_h * sqrt_sec[k]
    m = torque_h * sec[k]
    im = motor_current_inverse(m, ikt, im0)
    um = motor_voltage(w, im, ke, rm)
    ue0 = esc_input_voltage(um, im, re)
    sig = throttle_inverse(ue0, iub)
    ie = esc_input_current_with_switching(sig, im, ksw)
    return battery_current(ie, rotors, other_current_a)


@numba.njit(inline="always")
def _descends(k, speed_shape, sec, sqrt_sec, w_h, torque_h, ke, ikt, im0, rm, re, ksw, iub,
              rotors, other_current_a):
    """Z(θ_k) ≥ Z(θ_{k+1}) for one set, as u_k·I_b(k+1) ≥ u_{k+1}·I_b(k) (no division).

    Z(θ_k) = V(θ_k)·t(θ_k) ∝ u_k / I_b(θ_k): u_k = forward_speed(θ_k, 1, 1, 1, 1)
    (``speed_shape``; V(θ) = sqrt(m·g/(ρ·S))·u(θ), eq 3.33) and t ∝ 1/I_b (eq 3.18).
    """
    i0 = _surrogate_current(k, sec, sqrt_sec, w_h, torque_h, ke, ikt, im0, rm, re, ksw, iub,
                            rotors, other_current_a)
    i1 = _surrogate_current(k + 1, sec, sqrt_sec, w_h, torque_h, ke, ikt, im0, rm, re, ksw,
                            iub, rotors, other_current_a)
    return speed_shape[k] * i1 >= speed_shape[k + 1] * i0


@numba.njit(inline="always")
def _argmax_fast(kmax, speed_shape, sec, sqrt_sec, w_h, torque_h, ke, ikt, im0, rm, re, ksw,
                 iub, rotors, other_current_a):
    """First maximiser of Z over k = 0..kmax: the first k with Z(k) ≥ Z(k+1).

    Constant propeller coefficients only (the scaling ω ∝ sqrt(sec θ) of the surrogate).
    Z is strictly increasing up to its first maximiser and non-increasing after it
    (unimodal; tested against :func:`_argmax_scan` on every thesis set), so the predicate
    "Z(k) ≥ Z(k+1)" (true at kmax by definition) is false before the first maximiser and
    true from it on; bisection on it is exact. (Galloping from the previous set's answer
    was tried: no measurable gain.)
    """
    lo = 0
    hi = kmax
    while lo < hi:
        mid = (lo + hi) >> 1
        if _descends(mid, speed_shape, sec, sqrt_sec, w_h, torque_h, ke, ikt, im0, rm, re, ksw,
                     iub, rotors, other_current_a):
            hi = mid
        else:
            lo = mid + 1
    return lo


@numba.njit(inline="always")
def _argmax_scan(kmax, step, mass, g, rotors, speed_factor, torque_factor, diameter_m, rho,
                 area, ke, ikt, im0, rm, re, ksw, iub, cb, bmcf, other_current_a, cd1, cd2,
                 count, tab_speed, tab_ct, tab_cm):
    """Reference: first maximiser of Z over k = 0..kmax by a linear scan (shared physics).

    The only search for a tabulated propeller (``count`` > 1): the scaling ω ∝ sqrt(sec θ)
    behind :func:`_argmax_fast` holds for constant coefficients only.
    """
    best_k = 0
    best_z = -1.0
    for k in range(kmax + 1):
        z = _distance_at(k, step, mass, g, rotors, speed_factor, torque_factor, diameter_m, rho,
                         area, ke, ikt, im0, rm, re, ksw, iub, cb, bmcf, other_current_a, cd1,
                         cd2, count, tab_speed, tab_ct, tab_cm)
        if z > best_z:
            best_z = z
            best_k = k
    return best_k


@numba.njit(inline="always")
def grid_last_index(theta_max, step):
    """K = floor(θ_max/step) computed robustly (semantics step 4)."""
    if theta_max <= 0.0:
        return 0
    kk = int(math.floor(theta_max / step + 1e-12))
    while kk > 0 and kk * step > theta_max:
        kk -= 1
    return kk


@numba.njit(cache=True, error_model="numpy", nogil=True)
def search_blocks(
    rotors, thesis_mode, battery_in_factor, theta_method, opt,
    p_d, p_ct, p_cm, p_wk, p_mk, tables, p_mass, p_cost, p_af_mass, p_area,
    m_ke, m_kt, m_ikt, m_im0, m_rm, m_mass, m_cost, m_wmax,
    e_re, e_ksw, e_imax, e_mass, e_cost,
    b_cb, b_ub, b_iub, b_ibmax, b_mass, b_cost,
    pair_start, pair_motor,
    speed_shape, sec, sqrt_sec, cos_grid,
    ft_battery_group, ft_esc_group, ft_speed, ft_torque, ft_current,
    cons_metric, cons_op, cons_value,
    be_ok, bm_ok, mp_ok, mp_range, write_rows,
    block_start, block_stop,
    counts, best_value, best_index, best_rows,
    rows, row_index, row_start,
):
    """Evaluate every set of the (battery, ESC) blocks ``block_start ≤ b < block_stop``.

    Block b is battery ``b // n_esc``, ESC ``b % n_esc`` (0-based); inside a block the motors
    k with a surviving ESC/motor pair (``pair_motor[pair_start[j]:pair_start[j+1]]``) and
    every propeller are visited in ascending order, so sets are visited in ascending linear
    index ((i·n_esc + j)·n_motor + k)·n_prop + r.

    ``tables`` is None when every propeller has constant coefficients ``p_ct``, ``p_cm``
    (numba prunes the table branches at compile time: the formula's code path), else the
    packed tables ``(count, speed, thrust_coeff, torque_coeff)`` per propeller
    (:class:`copterlab.measured.measured_propeller.PackedCoefficients`): a propeller with
    ``count > 1`` gets its hover, full-throttle and distance-grid speeds from the table
    roots and its flight-distance angle from the linear scan.

    ``be_ok`` (n_battery × n_esc), ``bm_ok`` (n_battery × n_motor) and ``mp_ok`` (n_motor ×
    n_prop) are the compatibility checks of the pairs (:mod:`copterlab.design.compatibility`);
    an incompatible pair rejects its sets before any physics; ``mp_ok`` is None when no
    motor limits the propeller size (numba prunes the mask then, as for ``tables``).
    With ``write_rows`` False nothing is written: ``row_end − row_start`` is then only the
    number of such sets (no buffer limit). ``mp_range[k]`` is the
    propeller range [first, last + 1) of motor k's compatible propellers: the propellers
    outside it are counted, not visited.

    Updates in place: ``counts`` (int64[15]: sets rejected by each check 0-13 in order, then
    feasible sets), ``best_value``/``best_index``/``best_rows`` (13 objectives, larger is
    better, with the metric row of the best set; strictly better replaces, so the first set
    in loop order wins ties), and writes each feasible set
    that meets the constraints to ``rows``/``row_index`` from row ``row_start`` on.

    Returns
    -------
    (next_block, row_end) : the first block not processed (the call stops early when the row
    buffer could overflow in the next block) and the row after the last one written.
    """
    n_esc = e_re.shape[0]
    n_motor = m_ke.shape[0]
    n_prop = p_d.shape[0]
    cap = rows.shape[0]
    rho = opt[OPT_RHO]
    g = opt[OPT_G]
    bmcf = opt[OPT_BMCF]
    i_other = opt[OPT_IOTHER]
    step = opt[OPT_STEP]
    mass_factor = opt[OPT_MASS_FACTOR]
    cd1 = opt[OPT_CD1]
    cd2 = opt[OPT_CD2]
    n = float(rotors)
    hover_per_mass = hover_thrust_per_mass(g, n)  # g/n [N/kg]
    n_cons = cons_metric.shape[0]
    kmax_table = speed_shape.shape[0] - 2
    metric = np.empty(N_METRICS)
    v_code = np.empty(n_prop, dtype=np.int64)
    survivors = np.empty(n_prop, dtype=np.int64)
    hist = np.zeros(8, dtype=np.int64)
    v_mass = np.empty(n_prop)
    v_wh = np.empty(n_prop)
    v_mh = np.empty(n_prop)
    v_sigh = np.empty(n_prop)
    v_ibh = np.empty(n_prop)
    s_w = np.empty(n_prop)
    s_m = np.empty(n_prop)
    s_im = np.empty(n_prop)
    obj = np.empty(N_OBJECTIVES)
    a_tmax = np.empty(n_prop)
    a_theta = np.empty(n_prop)
    a_can = np.empty(n_prop, dtype=np.bool_)
    a_lo = np.empty(n_prop, dtype=np.int64)
    a_hi = np.empty(n_prop, dtype=np.int64)
    written = row_start
    b = block_start
    while b < block_stop:
        i = b // n_esc
        j = b % n_esc
        q0 = pair_start[j]
        q1 = pair_start[j + 1]
        if write_rows and written + (q1 - q0) * n_prop > cap:
            break
        counts[C_MARGIN] += (n_motor - (q1 - q0)) * n_prop
        if not be_ok[i, j]:
            counts[C_BATTERY_ESC] += (q1 - q0) * n_prop
            b += 1
            continue
        use_table = ft_battery_group[i] >= 0
        if use_table:
            tab_w = ft_speed[ft_battery_group[i], ft_esc_group[j]]
            tab_m = ft_torque[ft_battery_group[i], ft_esc_group[j]]
            tab_im = ft_current[ft_battery_group[i], ft_esc_group[j]]
        else:
            tab_w = ft_speed[0, 0]
            tab_m = ft_torque[0, 0]
            tab_im = ft_current[0, 0]
        cb = b_cb[i]
        ub = b_ub[i]
        iub = b_iub[i]
        ibmax = b_ibmax[i]
        mb = b_mass[i]
        re = e_re[j]
        ksw = e_ksw[j]
        iemax = e_imax[j]
        me = e_mass[j]
        base_cost = b_cost[i] + n * e_cost[j]
        for q in range(q0, q1):
            k = pair_motor[q]
            if not bm_ok[i, k]:
                counts[C_BATTERY_MOTOR] += n_prop
                continue
            if mp_ok is None:  # no propeller size limits (compiled without the mask)
                r_lo = 0
                r_hi = n_prop
            else:
                r_lo = mp_range[k, 0]
                r_hi = mp_range[k, 1]
                counts[C_PROPELLER_MOTOR] += n_prop - (r_hi - r_lo)
            ke = m_ke[k]
            kt = m_kt[k]
            ikt = m_ikt[k]
            im0 = m_im0[k]
            rm = m_rm[k]
            wmax = m_wmax[k]
            mm = m_mass[k]
            set_cost_km = base_cost + n * m_cost[k]
            index_base = ((i * n_esc + j) * n_motor + k) * n_prop
            # Full throttle of every propeller: the table row, or computed per set (one plain
            # array for the check loop either way: no masked loads, no branch inside it).
            if use_table:
                f_w = tab_w[k]
                f_m = tab_m[k]
                f_im = tab_im[k]
            else:
                for r in range(r_lo, r_hi):
                    if tables is None:
                        w_f = full_throttle_speed(ub, p_cm[r], rho, p_d[r], ke, kt, im0, rm, re)
                        m_f = torque(p_cm[r], rho, w_f, p_d[r])
                        im_f = motor_current(m_f, kt, im0)
                    else:
                        w_f, m_f, im_f = _full_throttle_at(ub, p_cm[r], rho, p_d[r], ke, kt,
                                                           im0, rm, re, tables[0][r],
                                                           tables[1][r], tables[3][r])
                    s_w[r] = w_f
                    s_m[r] = m_f
                    s_im[r] = im_f
                f_w = s_w
                f_m = s_m
                f_im = s_im
            # Checks 2-7 for every propeller, branch-free so that the loop vectorises.
            for r in range(r_lo, r_hi):
                d = p_d[r]
                mass = total_mass(p_af_mass[r], mb, p_mass[r], mm, me, n, battery_in_factor,
                                  mass_factor)
                t_h = hover_thrust(mass, hover_per_mass)
                if tables is None:
                    w_h = speed_for_thrust_factor(t_h, p_wk[r])
                    m_h = torque_for_thrust_factor(t_h, p_mk[r])
                else:
                    w_h, m_h = _rotor_at_thrust(t_h, p_wk[r], p_mk[r], d, rho, tables[0][r],
                                                tables[1][r], tables[2][r], tables[3][r])
                im_h = motor_current_inverse(m_h, ikt, im0)
                um_h = motor_voltage(w_h, im_h, ke, rm)
                sig_h = throttle_inverse(esc_input_voltage(um_h, im_h, re), iub)
                ie_h = esc_input_current_with_switching(sig_h, im_h, ksw)
                ib_h = battery_current(ie_h, n, i_other)
                w_f = f_w[r]
                im_f = f_im[r]
                # at σ = 1 the ESC draws (1 + k_sw)·I_m (I_m in thesis mode, k_sw = 0)
                ib_f = battery_current(esc_input_current_with_switching(1.0, im_f, ksw), n,
                                       i_other)
                code = 0
                if not ib_f <= ibmax:
                    code = 7
                if not im_f <= iemax:
                    code = 6
                if not w_f <= wmax:
                    code = 5
                if not ib_h <= ibmax:
                    code = 4
                if not ie_h <= iemax:
                    code = 3
                if not w_h <= wmax:
                    code = 2
                if mp_ok is not None:
                    if not mp_ok[k, r]:
                        code = 1
                v_code[r] = code
                v_mass[r] = mass
                v_wh[r] = w_h
                v_mh[r] = m_h
                v_sigh[r] = sig_h
                v_ibh[r] = ib_h
            # Count rejections by code and compact the survivors, without branches.
            n_surv = 0
            for r in range(r_lo, r_hi):
                code = v_code[r]
                hist[code] += 1
                survivors[n_surv] = r
                n_surv += 1 - min(code, 1)
            # Survivors, phase 1: T_max, θ_max and the grid of each (bisection bracket).
            for s in range(n_surv):
                r = survivors[s]
                d = p_d[r]
                w_f = f_w[r]
                mass = v_mass[r]
                if tables is None:
                    t_max = thrust(p_ct[r], rho, w_f, d)
                    r_count = 1
                elif tables[0][r] > 1:
                    r_count = tables[0][r]
                    t_max = thrust(_table_value(w_f, tables[1][r], tables[2][r], r_count), rho,
                                   w_f, d)
                else:
                    r_count = 1
                    t_max = thrust(p_ct[r], rho, w_f, d)
                can = lift_ratio(t_max, n, mass, g) > 1.0
                theta_max = max_pitch(t_max, n, mass, g) if can else 0.0  # eq 3.27
                kmax = grid_last_index(theta_max, step) if theta_max > 0.0 else 0
                fast = not (theta_method == THETA_SCAN or kmax > kmax_table or r_count > 1)
                a_tmax[s] = t_max
                a_can[s] = can
                a_theta[s] = theta_max
                a_lo[s] = 0
                a_hi[s] = kmax if fast else 0
            # Phase 2: the θ bisections of all survivors in lockstep (independent chains).
            if kmax_table >= 0:
                while True:
                    active = 0
                    for s in range(n_surv):
                        lo = a_lo[s]
                        hi = a_hi[s]
                        mid = (lo + hi) >> 1
                        r = survivors[s]
                        desc = _descends(mid, speed_shape, sec, sqrt_sec, v_wh[r], v_mh[r], ke,
                                         ikt, im0, rm, re, ksw, iub, n, i_other)
                        go = lo < hi
                        a_hi[s] = mid if go and desc else hi
                        a_lo[s] = mid + 1 if go and not desc else lo
                        active += go
                    if active == 0:
                        break
            for s in range(n_surv):
                r = survivors[s]
                d = p_d[r]
                mass = v_mass[r]
                w_h = v_wh[r]
                m_h = v_mh[r]
                sig_h = v_sigh[r]
                ib_h = v_ibh[r]
                w_f = f_w[r]
                m_f = f_m[r]
                ib_f = battery_current(esc_input_current_with_switching(1.0, f_im[r], ksw), n,
                                       i_other)  # as in the check loop
                if tables is None:
                    r_count = 1
                    r_speed = sec
                    r_ct = sec
                    r_cm = sec
                else:
                    r_count = tables[0][r]
                    r_speed = tables[1][r]
                    r_ct = tables[2][r]
                    r_cm = tables[3][r]
                t_max = a_tmax[s]
                area = p_area[r]
                if a_can[s]:
                    payload = payload_mass(t_max, n, mass, g)  # eq 3.26
                    theta_max = a_theta[s]
                    v_max = forward_speed(theta_max, mass, rho, area, g, cd1, cd2)
                else:
                    if not thesis_mode:
                        counts[C_CANNOT_HOVER] += 1
                        continue
                    payload = 0.0
                    theta_max = 0.0
                    v_max = 0.0
                # Flight distance over the pitch grid.
                if theta_max > 0.0:
                    kmax = grid_last_index(theta_max, step)
                    # the fast bisection needs constant coefficients (ω ∝ sqrt(sec θ))
                    scan = theta_method == THETA_SCAN or kmax > kmax_table or r_count > 1
                    if scan:
                        kz = _argmax_scan(kmax, step, mass, g, n, p_wk[r], p_mk[r], d, rho, area,
                                          ke, ikt, im0, rm, re, ksw, iub, cb, bmcf, i_other,
                                          cd1, cd2, r_count, r_speed, r_ct, r_cm)
                    else:
                        kz = a_lo[s]
                    theta_z = kz * step
                    # exact math at θ_z unless θ_z lies on the precomputed grid and the
                    # propeller is constant (formula path: decided on kz, as before tables)
                    exact = theta_method == THETA_SCAN or kz > kmax_table or r_count > 1
                    if exact:
                        cos_z = math.cos(theta_z)
                    else:
                        cos_z = cos_grid[kz]
                    t_z = mass * g / (n * cos_z)
                    w_z, m_z, im_z, sig_z, ie_z, ib_z = _hover_chain_current(
                        t_z, p_wk[r], p_mk[r], d, rho, ke, ikt, im0, rm, re, ksw, iub, n,
                        i_other, r_count, r_speed, r_ct, r_cm)
                    if not w_z <= wmax:
                        counts[C_DISTANCE_SPEED] += 1
                        continue
                    if not ie_z <= iemax:
                        counts[C_DISTANCE_ESC] += 1
                        continue
                    if not ib_z <= ibmax:
                        counts[C_DISTANCE_BATTERY] += 1
                        continue
                    if exact:
                        v_z = forward_speed(theta_z, mass, rho, area, g, cd1, cd2)
                    else:
                        # V(θ_k) = u_k·sqrt(m·g/(ρ·S)), u_k = forward_speed(θ_k, 1, 1, 1, 1)
                        v_z = speed_shape[kz] * math.sqrt(mass * g / (rho * area))
                    z_max = v_z * endurance(cb, ib_z, bmcf)
                else:
                    # Grid {0}: the distance checks are the hover checks, already passed.
                    theta_z = 0.0
                    z_max = 0.0
                counts[C_FEASIBLE] += 1
                t_hover_min = endurance(cb, ib_h, bmcf) / MINUTE
                cost = set_cost_km + n * p_cost[r]
                metric[0] = t_hover_min
                metric[1] = w_h / RPM
                metric[2] = m_h
                metric[3] = ib_h
                metric[4] = sig_h
                metric[5] = w_f / RPM
                metric[6] = ib_f
                metric[7] = n * m_f * w_f / (ub * ib_f)
                metric[8] = t_max
                metric[9] = payload
                metric[10] = theta_max
                metric[11] = v_max
                metric[12] = z_max
                metric[13] = theta_z
                metric[14] = mass
                metric[15] = cost
                ok = True
                for c in range(n_cons):
                    x = metric[cons_metric[c]]
                    op = cons_op[c]
                    lim = cons_value[c]
                    if op == OP_GE:
                        ok = x >= lim
                    elif op == OP_LE:
                        ok = x <= lim
                    elif op == OP_GT:
                        ok = x > lim
                    else:
                        ok = x < lim
                    if not ok:
                        break
                if not ok:
                    continue
                index = index_base + r
                obj[0] = t_hover_min
                obj[1] = -cost
                obj[2] = t_hover_min / cost
                obj[3] = metric[7]
                obj[4] = metric[7] / cost
                obj[5] = t_max
                obj[6] = payload
                obj[7] = payload / cost
                obj[8] = theta_max
                obj[9] = v_max
                obj[10] = z_max
                obj[11] = z_max / cost
                obj[12] = -mass
                for o in range(N_OBJECTIVES):
                    if obj[o] > best_value[o]:
                        best_value[o] = obj[o]
                        best_index[o] = index
                        for c in range(N_METRICS):
                            best_rows[o, c] = metric[c]
                if write_rows:
                    for c in range(N_METRICS):
                        rows[written, c] = metric[c]
                    row_index[written] = index
                written += 1
        b += 1
    for code in range(1, 8):
        counts[code + 2] += hist[code]  # code 1: propeller/motor size, 2-7: slots 4-9
    return b, written


@numba.njit(cache=True, error_model="numpy")
def full_throttle_table(group_voltage, group_resistance, p_d, p_cm, m_ke, m_kt, m_im0, m_rm,
                        rho, tables):
    """Full-throttle speed, torque and motor current (step 2) for every battery voltage
    group × ESC resistance group × motor × propeller: they do not depend on the masses, so
    sets that share U_b and R_e share them (arrays of shape (n_ub, n_re, n_motor, n_prop)).
    ``tables`` as in :func:`search_blocks` (None: constant coefficients ``p_cm``)."""
    nu = group_voltage.shape[0]
    ne = group_resistance.shape[0]
    nm = m_ke.shape[0]
    npr = p_d.shape[0]
    w = np.empty((nu, ne, nm, npr))
    t = np.empty((nu, ne, nm, npr))
    c = np.empty((nu, ne, nm, npr))
    for a in range(nu):
        ub = group_voltage[a]
        for e in range(ne):
            re = group_resistance[e]
            for k in range(nm):
                for r in range(npr):
                    if tables is None:
                        wf = full_throttle_speed(ub, p_cm[r], rho, p_d[r], m_ke[k], m_kt[k],
                                                 m_im0[k], m_rm[k], re)
                        mf = torque(p_cm[r], rho, wf, p_d[r])
                        cf = motor_current(mf, m_kt[k], m_im0[k])
                    else:
                        wf, mf, cf = _full_throttle_at(ub, p_cm[r], rho, p_d[r], m_ke[k],
                                                       m_kt[k], m_im0[k], m_rm[k], re,
                                                       tables[0][r], tables[1][r],
                                                       tables[3][r])
                    w[a, e, k, r] = wf
                    t[a, e, k, r] = mf
                    c[a, e, k, r] = cf
    return w, t, c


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
