"""The motor/ESC/battery chain evaluated in the flight loop (thesis eqs 3.5, 3.12, 3.13,
3.14, 3.15, 3.16, 3.17, 3.18).

Every formula is a :mod:`copterlab.physics` function compiled with ``numba.njit`` (wrapped,
not re-typed). At each plant step, from the rotor speeds ω_i of the flight state:

1. shaft torque M_i = C_M·ρ·(ω_i/2π)²·D⁵ (eq 3.5, quasi-steady: no rotor inertia term;
   evaluated as ``torque(C_M·ρ·D⁵, 1, ω, 1)`` with the coefficient computed once);
2. motor current I_m,i = M_i/K_T + I_m0 and voltage U_m,i = K_E·ω_i + R_m·I_m,i (eq 3.12);
3. ESC: U_e0,i = U_m,i + I_m,i·R_e (eq 3.13), σ_i = U_e0,i/U_t (eq 3.14) with U_t the
   battery's terminal voltage, I_e,i = (σ_i + k_sw)·I_m,i (eq 3.15 plus the ESC's
   switching loss k_sw·U_t·I_m,i, ``physics.esc``; k_sw = 0 in thesis mode);
4. battery: I_b = Σ I_e,i + I_other (eq 3.16), U_t = U_b − I_b·R_b (eq 3.17), with U_b
   the open-circuit voltage at the present charge (below). Steps 3-4
   are implicit in U_t; the fixed point U_t ← U_b − R_b·I_b(U_t) contracts at the rate
   R_b·I_b/U_t (≈ 1 % here), so one pass per step from the previous step's U_t suffices
   (:data:`STEP_ITERATIONS`);
5. the available rotor speed is the full-throttle speed (σ = 1) at the present terminal
   voltage, :func:`copterlab.physics.powertrain.full_throttle_speed`, capped at N_max.

With a measured propeller (``EnergyParameters.coefficient_table``: C_T(ω), C_M(ω)) step 1
uses C_M(ω_i) at each rotor's speed (:func:`copterlab.jit.table_coefficient`) and step 5
:func:`copterlab.jit.full_throttle_speed_table` (the full-throttle root with C_M(ω)); with
no table (or a one-point table) the code path is the constant one above.

The design model (docs/design-model.md) uses σ = U_e0/U_b with the open-circuit U_b; in the
loop the ESC sees the sagging U_t, so the battery current is larger by U_b/U_t (0.9 % for
the thesis's best quadrotor in hover).

Open-circuit voltage: by default (``EnergyParameters.voltage_curve``) U_b falls with the
charge, U_b = U_oc(SoC) of :func:`copterlab.physics.battery.open_circuit_voltage`
(a typical LiPo rest curve, 4.2 V per cell full, scaled so that its mean over the usable
charge is the catalog's nominal U_b) with SoC = 1 − Q/C_b and Q the charge drawn so far.
``voltage_curve=False`` (and thesis design mode) keeps U_b constant, as in the thesis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.jit import full_throttle_speed_table, open_circuit_voltage, table_coefficient
from copterlab.jit import inline as _inline
from copterlab.physics import battery as _battery
from copterlab.physics import coefficient_table as _table
from copterlab.physics import drag as _drag
from copterlab.physics import esc as _esc
from copterlab.physics import motor as _motor
from copterlab.physics import powertrain as _powertrain
from copterlab.physics import propeller as _propeller
from copterlab.units import MAH


def _jit(fn):
    """Compile a shared physics function for inlining into the mission kernel."""
    return numba.njit(inline="always")(fn)


nb_torque = _jit(_propeller.torque)
nb_thrust = _jit(_propeller.thrust)
nb_motor_current = _jit(_motor.motor_current)
nb_motor_voltage = _jit(_motor.motor_voltage)
nb_esc_input_voltage = _jit(_esc.esc_input_voltage)
nb_throttle = _jit(_esc.throttle)
nb_esc_input_current = _jit(_esc.esc_input_current)
nb_esc_input_current_with_switching = _jit(_esc.esc_input_current_with_switching)
nb_battery_current = _jit(_battery.battery_current)
nb_terminal_voltage = _jit(_battery.terminal_voltage)
nb_full_throttle_speed = _jit(_powertrain.full_throttle_speed)
nb_drag_coefficient_sin_cos = _jit(_drag.drag_coefficient_sin_cos)
nb_drag_coefficient = _inline(_drag.drag_coefficient,
                              drag_coefficient_sin_cos=nb_drag_coefficient_sin_cos)

# Energy parameter vector layout; a propeller table of k points follows from E_TABLE_START:
# k speeds [rad/s], k values of C_T, k values of C_M.
(E_RHO, E_D, E_CT, E_CM, E_KE, E_KT, E_IM0, E_RM, E_RE, E_UB, E_RB, E_CAP_C, E_BMCF,
 E_IOTHER, E_WMAX_MOTOR, E_V_CUTOFF, E_ESC_AT_TERMINAL, E_TORQUE_REV, E_TABLE_COUNT,
 E_TORQUE_REV_UNIT, E_KSW, E_CURVE, E_CELLS, E_STRETCH) = range(24)
N_ENERGY_PARAMS = 24
"""Length of the energy vector without a propeller table."""
E_TABLE_START = N_ENERGY_PARAMS

STEP_ITERATIONS = 1
"""Passes of the terminal-voltage fixed point per plant step, started from the previous
step's U_t: the error left is R_b·I_b/U_t (≈ 1 %) of the one-step change of U_t (< 1e-4 V),
i.e. below 1e-6 V."""
START_ITERATIONS = 20
"""Passes from the open-circuit voltage (start of a flight, numpy front end)."""


@dataclass(frozen=True)
class EnergyParameters:
    """Powertrain of one build for the mission loop (SI).

    Attributes
    ----------
    air_density_kg_m3 : float
        ρ [kg/m³].
    diameter_m : float
        D [m].
    thrust_coeff, torque_coeff : float
        C_T, C_M of eqs 3.3, 3.4, 3.5 (rev/s convention) [-].
    back_emf_constant_v_s_rad, torque_constant_nm_a : float
        K_E [V·s/rad], K_T [N·m/A].
    no_load_current_a, motor_resistance_ohm : float
        I_m0 [A], R_m [Ω].
    esc_resistance_ohm : float
        R_e [Ω].
    battery_voltage_v, battery_resistance_ohm : float
        Nominal open-circuit U_b [V] (the charge-mean of the curve, or the constant) and
        internal R_b [Ω].
    capacity_mah : float
        C_b [mAh].
    min_charge_fraction : float
        BMCF: the mission must end before the charge used reaches (1 − BMCF)·C_b [-].
    other_current_a : float
        I_other [A].
    motor_max_speed_rad_s : float
        N_max [rad/s].
    voltage_cutoff_v : float
        Terminal voltage below which the flight ends (0: no cut-off) [V].
    esc_at_terminal_voltage : bool
        True (default): the ESC throttle is σ = U_e0/U_t with the sagging terminal voltage
        (power balance). False: σ = U_e0/U_b as the design model computes it.
    coefficient_table : tuple of three tuples, or None
        Measured propeller (speeds [rad/s], C_T(ω), C_M(ω) [-]), speeds strictly
        increasing; then ``thrust_coeff``/``torque_coeff`` are only the nominal (hover)
        values and the loop uses the table. None: constant coefficients.
    esc_switching_coeff : float
        ESC switching loss k_sw [-]: I_e = (σ + k_sw)·I_m (0: the thesis's lossless ESC).
    voltage_curve : bool
        True (default): the open-circuit voltage falls with the charge, U_oc(SoC) of
        :func:`copterlab.physics.battery.open_circuit_voltage` with the pack's
        :attr:`curve_constants`. False: constant U_b (the thesis's battery).
    """

    air_density_kg_m3: float
    diameter_m: float
    thrust_coeff: float
    torque_coeff: float
    back_emf_constant_v_s_rad: float
    torque_constant_nm_a: float
    no_load_current_a: float
    motor_resistance_ohm: float
    esc_resistance_ohm: float
    battery_voltage_v: float
    battery_resistance_ohm: float
    capacity_mah: float
    min_charge_fraction: float
    other_current_a: float
    motor_max_speed_rad_s: float
    voltage_cutoff_v: float = 0.0
    esc_at_terminal_voltage: bool = True
    coefficient_table: tuple | None = None
    esc_switching_coeff: float = 0.0
    voltage_curve: bool = True

    @classmethod
    def from_build(cls, build, voltage_cutoff_v: float = 0.0,
                   esc_at_terminal_voltage: bool = True,
                   voltage_curve: bool | None = None) -> EnergyParameters:
        """From a :class:`~copterlab.mission.vehicle_from_build.BuildVehicle`.

        ``voltage_curve`` None: the charge curve, except in thesis design mode (constant
        U_b, as the thesis) and for a pack whose nominal voltage no falling LiPo curve has
        (:func:`has_lipo_curve`, e.g. a 1S pack listed at 4.35 V: constant U_b, which the
        result's ``voltage_curve`` and the plot say)."""
        o = build.options
        if voltage_curve is None:
            voltage_curve = (getattr(o, "mode", "default") != "thesis"
                             and has_lipo_curve(build.battery_voltage_v, o.min_charge_fraction))
        return cls(
            air_density_kg_m3=build.air_density_kg_m3, diameter_m=build.diameter_m,
            thrust_coeff=build.thrust_coeff, torque_coeff=build.torque_coeff,
            back_emf_constant_v_s_rad=build.back_emf_constant_v_s_rad,
            torque_constant_nm_a=build.torque_constant_nm_a,
            no_load_current_a=build.no_load_current_a,
            motor_resistance_ohm=build.motor_resistance_ohm,
            esc_resistance_ohm=build.esc_resistance_ohm,
            battery_voltage_v=build.battery_voltage_v,
            battery_resistance_ohm=build.battery_resistance_ohm,
            capacity_mah=build.capacity_mah, min_charge_fraction=o.min_charge_fraction,
            other_current_a=o.other_current_a,
            motor_max_speed_rad_s=build.motor_max_speed_rad_s,
            voltage_cutoff_v=float(voltage_cutoff_v),
            esc_at_terminal_voltage=bool(esc_at_terminal_voltage),
            coefficient_table=build.coefficient_table,
            esc_switching_coeff=float(getattr(build, "esc_switching_coeff", 0.0)),
            voltage_curve=bool(voltage_curve))

    @property
    def curve_constants(self) -> tuple[int, float]:
        """Series cells round(U_b/3.7) and stretch k of the charge curve
        (:func:`copterlab.physics.battery.lipo_curve_stretch`) [-]; an error when the
        nominal voltage has no falling LiPo curve (U_b/cells ≥ 4.2 V, or U_oc ≤ 0 in the
        usable window)."""
        cells, k, low = _curve_constants(self.battery_voltage_v, self.min_charge_fraction)
        if not (k > 0.0 and low > 0.0):
            raise CopterlabError(
                f"battery voltage {self.battery_voltage_v:g} V: no LiPo charge curve of "
                f"{cells} cells (4.2 V full) has this mean over the usable charge; use the "
                f"constant-voltage battery (voltage_curve=False)")
        return cells, float(k)

    def open_circuit_voltage_at(self, charge_used_c):
        """Open-circuit voltage after drawing ``charge_used_c`` [C]: U_oc(1 − Q/C_b) with
        the curve, else the constant U_b [V] (float or array like the input)."""
        q = np.asarray(charge_used_c, dtype=np.float64)
        if not self.voltage_curve:
            u = np.full(q.shape, float(self.battery_voltage_v))
        else:
            cells, k = self.curve_constants
            u = _battery.open_circuit_voltage(1.0 - q / self.capacity_c, cells, k)
        return float(u) if np.ndim(u) == 0 else u

    @property
    def table_count(self) -> int:
        """Points of the propeller table (0: constant coefficients)."""
        return 0 if self.coefficient_table is None else len(self.coefficient_table[0])

    def _table_arrays(self):
        return tuple(np.asarray(c, dtype=np.float64) for c in self.coefficient_table)

    def thrust_coeff_at(self, speed_rad_s: float) -> float:
        """C_T at a rotor speed: the table's (linear in ω, clamped), else the constant [-]."""
        if self.table_count <= 1:
            return self.thrust_coeff if self.table_count == 0 else self.coefficient_table[1][0]
        s, ct, _ = self._table_arrays()
        return float(_table.table_coefficient(abs(speed_rad_s), s, ct, self.table_count))

    def torque_coeff_at(self, speed_rad_s: float) -> float:
        """C_M at a rotor speed: the table's (linear in ω, clamped), else the constant [-]."""
        if self.table_count <= 1:
            return self.torque_coeff if self.table_count == 0 else self.coefficient_table[2][0]
        s, _, cm = self._table_arrays()
        return float(_table.table_coefficient(abs(speed_rad_s), s, cm, self.table_count))

    @property
    def capacity_c(self) -> float:
        """C_b [C] (A·s)."""
        return self.capacity_mah * MAH

    @property
    def usable_charge_c(self) -> float:
        """(1 − BMCF)·C_b [C]."""
        return self.capacity_c * (1.0 - self.min_charge_fraction)

    def vector(self) -> np.ndarray:
        """The ``E_*`` parameter vector of the kernels, shape (N_ENERGY_PARAMS + 3k,) with a
        propeller table of k ≥ 2 points, else (N_ENERGY_PARAMS,)."""
        k = self.table_count if self.table_count > 1 else 0
        e = np.zeros(N_ENERGY_PARAMS + 3 * k)
        e[E_RHO] = self.air_density_kg_m3
        e[E_D] = self.diameter_m
        e[E_CT] = self.thrust_coeff
        e[E_CM] = self.torque_coeff
        e[E_KE] = self.back_emf_constant_v_s_rad
        e[E_KT] = self.torque_constant_nm_a
        e[E_IM0] = self.no_load_current_a
        e[E_RM] = self.motor_resistance_ohm
        e[E_RE] = self.esc_resistance_ohm
        e[E_KSW] = self.esc_switching_coeff
        e[E_UB] = self.battery_voltage_v
        e[E_RB] = self.battery_resistance_ohm
        e[E_CAP_C] = self.capacity_c
        e[E_BMCF] = self.min_charge_fraction
        e[E_IOTHER] = self.other_current_a
        e[E_WMAX_MOTOR] = self.motor_max_speed_rad_s
        e[E_V_CUTOFF] = self.voltage_cutoff_v
        e[E_ESC_AT_TERMINAL] = 1.0 if self.esc_at_terminal_voltage else 0.0
        if self.voltage_curve:
            e[E_CURVE] = 1.0
            e[E_CELLS], e[E_STRETCH] = self.curve_constants
        # torque at 1 rev/s, C_M·ρ·D⁵ (eq 3.5): the loop calls the same torque function with
        # ρ = D = 1 and this coefficient, which keeps the D⁵ power out of the hot loop
        e[E_TORQUE_REV] = float(_propeller.torque(self.torque_coeff, self.air_density_kg_m3,
                                                  _propeller.TWO_PI, self.diameter_m))
        # ρ·D⁵ (the same torque with C_M = 1), multiplied by C_M(ω) with a table
        e[E_TORQUE_REV_UNIT] = float(_propeller.torque(1.0, self.air_density_kg_m3,
                                                       _propeller.TWO_PI, self.diameter_m))
        if k:
            a = E_TABLE_START
            speeds, ct, cm = self._table_arrays()
            e[E_TABLE_COUNT] = k
            e[a:a + k], e[a + k:a + 2 * k], e[a + 2 * k:a + 3 * k] = speeds, ct, cm
        return e


def _curve_constants(battery_voltage_v, min_charge_fraction):
    """Cells, stretch k and U_oc at BMCF of the charge curve (physics.battery)."""
    cells = _battery.lipo_series_cells(battery_voltage_v)
    k = float(_battery.lipo_curve_stretch(battery_voltage_v, min_charge_fraction))
    return cells, k, float(_battery.open_circuit_voltage(min_charge_fraction, cells, k))


def has_lipo_curve(battery_voltage_v: float, min_charge_fraction: float) -> bool:
    """Whether a falling LiPo curve (4.2 V per cell full) has the charge-mean U_b over the
    usable window: k > 0 (U_b/cells < 4.2 V) and U_oc > 0 at BMCF."""
    _, k, low = _curve_constants(battery_voltage_v, min_charge_fraction)
    return k > 0.0 and low > 0.0


@numba.njit(cache=True)
def open_voltage(charge_c, e):
    """Open-circuit voltage after drawing ``charge_c`` [C]: U_oc(1 − Q/C_b) with the
    charge curve (``E_CURVE``), else the constant U_b [V]."""
    if e[E_CURVE] != 0.0:
        return open_circuit_voltage(1.0 - charge_c / e[E_CAP_C], e[E_CELLS], e[E_STRETCH])
    return e[E_UB]


@numba.njit(cache=True)
def powertrain_state(speeds, n, e, u_open, u_guess, chain, iterations):
    """Battery current and terminal voltage for the rotor speeds (module docstring).

    Parameters
    ----------
    speeds : ndarray (≥ n,)
        Rotor speeds ω_i [rad/s] (negative values count as 0).
    n : int
        Number of rotors.
    e : ndarray (N_ENERGY_PARAMS,)
        Energy parameters.
    u_open : float
        Open-circuit voltage U_b at the present charge (:func:`open_voltage`) [V].
    u_guess : float
        Starting terminal voltage of the fixed point (the previous step's) [V].
    chain : ndarray (2, ≥ n)
        Scratch: motor currents I_m,i [A] and ESC input voltages U_e0,i [V] (overwritten).
    iterations : int
        Fixed-point passes (:data:`STEP_ITERATIONS` in the loop).

    Returns
    -------
    battery_current_a, terminal_voltage_v, shaft_power_w, max_throttle : float
        I_b [A], U_t [V], Σ M_i·ω_i [W], max σ_i [-].
    """
    k_rev = e[E_TORQUE_REV]
    k_table = int(e[E_TABLE_COUNT])
    shaft = 0.0
    ue_max = 0.0
    # the rotor side does not depend on U_t: motor current and ESC input voltage once
    for i in range(n):
        w = speeds[i] if speeds[i] > 0.0 else 0.0
        if k_table > 1:  # measured C_M(ω) at this rotor's speed
            a = E_TABLE_START
            k_rev = e[E_TORQUE_REV_UNIT] * table_coefficient(
                w, e[a:a + k_table], e[a + 2 * k_table:a + 3 * k_table], k_table)
        m = nb_torque(k_rev, 1.0, w, 1.0)  # = C_M·ρ·(ω/2π)²·D⁵
        shaft += m * w
        im = nb_motor_current(m, e[E_KT], e[E_IM0])
        ue = nb_esc_input_voltage(nb_motor_voltage(w, im, e[E_KE], e[E_RM]), im, e[E_RE])
        chain[0, i] = im
        chain[1, i] = ue
        if ue > ue_max:
            ue_max = ue
    u = u_guess if u_guess > 0.0 else u_open
    ib = 0.0
    at_terminal = e[E_ESC_AT_TERMINAL] != 0.0
    for _ in range(iterations):
        u_esc = u if at_terminal else u_open
        ie_sum = 0.0
        for i in range(n):  # I_e,i = (σ_i + k_sw)·I_m,i, σ_i = U_e0,i/U (eqs 3.14, 3.15)
            ie_sum += nb_esc_input_current_with_switching(nb_throttle(chain[1, i], u_esc),
                                                          chain[0, i], e[E_KSW])
        ib = nb_battery_current(ie_sum, 1.0, e[E_IOTHER])
        u_new = nb_terminal_voltage(u_open, ib, e[E_RB])
        if u_new <= 1e-3 * u_open:  # voltage collapse: the battery cannot feed this power
            return ib, u_new, shaft, ue_max / max(u_esc, 1e-9)
        u = u_new
    u_esc = u if at_terminal else u_open
    return ib, u, shaft, ue_max / u_esc


@numba.njit(cache=True)
def available_speed(terminal_voltage_v, e):
    """Largest rotor speed at a terminal voltage: full throttle (σ = 1), capped at N_max
    [rad/s] (:func:`copterlab.physics.powertrain.full_throttle_speed`; with a propeller
    table :func:`copterlab.jit.full_throttle_speed_table` on C_M(ω))."""
    k = int(e[E_TABLE_COUNT])
    if k > 1:
        a = E_TABLE_START
        w = full_throttle_speed_table(terminal_voltage_v, e[E_RHO], e[E_D], e[E_KE], e[E_KT],
                                      e[E_IM0], e[E_RM], e[E_RE], e[a:a + k],
                                      e[a + 2 * k:a + 3 * k], k)
    else:
        w = nb_full_throttle_speed(terminal_voltage_v, e[E_CM], e[E_RHO], e[E_D], e[E_KE],
                                   e[E_KT], e[E_IM0], e[E_RM], e[E_RE])
    return min(w, e[E_WMAX_MOTOR])


def battery_state(params: EnergyParameters, speeds_rad_s, charge_used_c: float = 0.0) -> dict:
    """numpy front end of :func:`powertrain_state` for one set of rotor speeds, after
    drawing ``charge_used_c`` [C] (default 0: a full battery).

    Returns ``{"battery_current_a", "terminal_voltage_v", "open_circuit_voltage_v",
    "shaft_power_w", "max_throttle", "available_speed_rad_s"}``.
    """
    w = np.ascontiguousarray(speeds_rad_s, dtype=np.float64)
    e = params.vector()
    u_open = float(open_voltage(float(charge_used_c), e))
    chain = np.empty((2, w.shape[0]))
    ib, u, shaft, smax = powertrain_state(w, w.shape[0], e, u_open, u_open, chain,
                                          START_ITERATIONS)
    return {"battery_current_a": float(ib), "terminal_voltage_v": float(u),
            "open_circuit_voltage_v": u_open, "shaft_power_w": float(shaft),
            "max_throttle": float(smax),
            "available_speed_rad_s": float(available_speed(u, e))}


@dataclass(frozen=True)
class SaggedFullThrottle:
    """Full throttle (σ = 1) with the battery's internal resistance in the loop.

    Attributes
    ----------
    speed_rad_s : float
        ω_f at the sagged terminal voltage [rad/s] (capped at N_max).
    battery_current_a : float
        I_b = n·I_m(ω_f) + I_other [A] (eqs 3.12, 3.16 with I_e = I_m at σ = 1).
    terminal_voltage_v : float
        U_t = U_b − I_b·R_b [V] (eq 3.17).
    thrust_per_rotor_n : float
        T(ω_f) [N] (eq 3.5).
    """

    speed_rad_s: float
    battery_current_a: float
    terminal_voltage_v: float
    thrust_per_rotor_n: float

    def payload_kg(self, rotors: int, mass_kg: float, gravity_m_s2: float) -> float:
        """n·T/g − m, the largest payload that can hover with the sagged battery [kg]."""
        return max(0.0, rotors * self.thrust_per_rotor_n / gravity_m_s2 - mass_kg)


def sagged_full_throttle(params: EnergyParameters, rotors: int) -> SaggedFullThrottle:
    """Full throttle of all ``rotors`` with the terminal voltage sagging under the current.

    Fixed point U_t ← U_b − R_b·(n·I_m(ω_f(U_t)) + I_other), with ω_f the full-throttle
    speed of :func:`copterlab.physics.powertrain.full_throttle_speed` at U_t (with C_M(ω),
    C_T(ω) of a propeller table where there is one); it contracts
    because dI_b/dU_t·R_b < 1 for any practical battery (60 passes, converged to 1e-12 V
    or an error). U_b is the nominal voltage (the charge curve's mean), a design-level
    figure like the design payload it is compared with.
    """
    e = params.vector()
    u = params.battery_voltage_v
    ib = w = 0.0
    for _ in range(60):
        w = float(available_speed(u, e))
        m = float(_propeller.torque(params.torque_coeff_at(w), params.air_density_kg_m3, w,
                                    params.diameter_m))
        im = float(_motor.motor_current(m, params.torque_constant_nm_a,
                                        params.no_load_current_a))
        ib = float(_battery.battery_current(im, rotors, params.other_current_a))
        u_new = float(_battery.terminal_voltage(params.battery_voltage_v, ib,
                                                params.battery_resistance_ohm))
        if u_new <= 0.0:
            raise CopterlabError("full throttle collapses the battery voltage (R_b too large)")
        if abs(u_new - u) < 1e-12:
            u = u_new
            break
        u = u_new
    thrust = float(_propeller.thrust(params.thrust_coeff_at(w), params.air_density_kg_m3, w,
                                     params.diameter_m))
    return SaggedFullThrottle(speed_rad_s=w, battery_current_a=ib, terminal_voltage_v=u,
                              thrust_per_rotor_n=thrust)
