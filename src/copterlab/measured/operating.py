"""Steady operating point of one motor-propeller-ESC chain at an ESC output voltage or a
speed, with any propeller model (constant or measured coefficients), and the ESC's
throttle-to-voltage map.

The chain is the thesis's (eqs 3.5, 3.12, 3.13, 3.14, 3.15): the ESC feeds the motor
U_e0 = σ·U_b, the motor and ESC resistances drop (R_m + R_e)·I_m, the motor turns at the
speed where U_e0 = K_E·ω + (R_m + R_e)·I_m with I_m = M(ω)/K_T + I_m0 and
M(ω) = C_M(ω)·ρ·(ω/2π)²·D⁵; the ESC draws I_e = σ·I_m from the supply (a lossless
converter: U_b·I_e = U_e0·I_m). For a constant C_M this is the quadratic of
``copterlab.physics.powertrain.full_throttle_speed`` with U_b replaced by U_e0; with a
measured C_M(ω) it is the first root from rest of the same balance
(``copterlab.physics.coefficient_table.full_throttle_speed_table``).

These functions are new here (not in ``copterlab.physics``), built on the physics functions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from copterlab.measured import MeasuredDataError
from copterlab.physics import esc as esc_model
from copterlab.physics import motor as mot
from copterlab.physics import propeller as prop
from copterlab.physics.coefficient_table import full_throttle_speed_table
from copterlab.physics.constants import SEA_LEVEL_AIR_DENSITY
from copterlab.physics.powertrain import full_throttle_speed, full_throttle_speed_trend
from copterlab.units import RPM


@dataclass(frozen=True)
class MotorConstants:
    """Effective constants of a motor (and the ESC resistance folded in, if calibrated).

    Attributes
    ----------
    back_emf_constant_v_s_rad : float
        K_E [V·s/rad]; in SI equal to the torque constant K_T [N·m/A] (eq 3.12).
    no_load_current_a : float
        I_m0 [A].
    resistance_ohm : float
        Winding resistance R_m [Ω] (after a calibration: motor plus ESC, only their sum
        is identifiable).
    name : str
        Label.
    """

    back_emf_constant_v_s_rad: float
    no_load_current_a: float
    resistance_ohm: float
    name: str = ""

    @property
    def torque_constant_nm_a(self) -> float:
        """K_T = K_E [N·m/A]."""
        return mot.torque_constant(self.back_emf_constant_v_s_rad)

    @property
    def kv_rpm_per_v(self) -> float:
        """Speed constant under load 1/K_E [rpm/V]."""
        return 1.0 / (self.back_emf_constant_v_s_rad * RPM)

    @property
    def no_load_torque_nm(self) -> float:
        """Torque lost to friction and iron, K_T·I_m0 [N·m]."""
        return self.torque_constant_nm_a * self.no_load_current_a

    @classmethod
    def from_catalog_row(cls, row, name: str = "") -> MotorConstants:
        """From a catalog motor row (``kv_rpm_per_v, no_load_current_a, no_load_voltage_v,
        resistance_ohm``) with K_E of eq 3.12."""
        ke = mot.back_emf_constant(float(row["kv_rpm_per_v"]), float(row["no_load_current_a"]),
                                   float(row["no_load_voltage_v"]), float(row["resistance_ohm"]))
        return cls(float(ke), float(row["no_load_current_a"]), float(row["resistance_ohm"]),
                   name)


@dataclass(frozen=True, eq=False)
class ThrottleMap:
    """ESC output voltage as a fraction σ of the supply, against the throttle u.

    Attributes
    ----------
    throttle : ndarray, shape (k,)
        Knots u, strictly increasing, in [0, 1] [-]. u = 0 is the lowest command
        (1000 µs by default), u = 1 the highest (2000 µs).
    voltage_fraction : ndarray, shape (k,)
        σ at each knot, non-decreasing, in [0, 1] [-].
    source : str
        ``"linear"`` (the thesis: σ = u) or the calibration file.

    Between knots σ is linear in u; outside, the end values hold.
    """

    throttle: np.ndarray
    voltage_fraction: np.ndarray
    source: str = "linear"

    def __post_init__(self):
        u = np.array(self.throttle, dtype=float).reshape(-1)
        s = np.array(self.voltage_fraction, dtype=float).reshape(-1)
        if u.size < 2 or u.size != s.size:
            raise MeasuredDataError("a throttle map needs at least two knots of (u, σ)")
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(s))):
            raise MeasuredDataError("throttle map: non-finite knot")
        if np.any(np.diff(u) <= 0):
            raise MeasuredDataError("throttle map: throttle knots must strictly increase")
        if np.any(np.diff(s) < 0) or s.min() < 0 or s.max() > 1.0 + 1e-12:
            raise MeasuredDataError("throttle map: voltage fractions must be non-decreasing "
                                    "within [0, 1]")
        for name, a in (("throttle", u), ("voltage_fraction", np.minimum(s, 1.0))):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @classmethod
    def linear(cls) -> ThrottleMap:
        """The thesis's map σ = u (eq 3.14 read as a command)."""
        return cls(np.array([0.0, 1.0]), np.array([0.0, 1.0]), "linear")

    def voltage_fraction_at(self, throttle):
        """σ at throttle u [-] (clamped to the end knots)."""
        return np.interp(throttle, self.throttle, self.voltage_fraction)[()]

    def throttle_for(self, voltage_fraction):
        """Smallest throttle u with σ(u) ≥ the given σ (inverse of the map; clamped to the
        end knots) [-]."""
        s, u = self.voltage_fraction, self.throttle
        target = np.asarray(voltage_fraction, dtype=float)
        idx = np.clip(np.searchsorted(s, target, side="left"), 1, s.size - 1)
        lo_s, hi_s = s[idx - 1], s[idx]
        span = np.where(hi_s > lo_s, hi_s - lo_s, 1.0)
        frac = np.clip((target - lo_s) / span, 0.0, 1.0)
        out = u[idx - 1] + frac * (u[idx] - u[idx - 1])
        out = np.where(target <= s[0], u[0], out)
        return np.where(target >= s[-1], u[np.searchsorted(s, s[-1], side="left")], out)[()]

    def to_dataframe(self):
        """Knots as a DataFrame: ``throttle, voltage_fraction``."""
        import pandas as pd

        return pd.DataFrame({"throttle": self.throttle,
                             "voltage_fraction": self.voltage_fraction})


def command_to_throttle(command_us, command_min_us: float = 1000.0,
                        command_max_us: float = 2000.0):
    """Throttle u = (c − c_min)/(c_max − c_min) of an ESC pulse width c [µs], unclamped [-]."""
    if not command_max_us > command_min_us:
        raise MeasuredDataError("the ESC command range needs command_max_us > command_min_us")
    return (np.asarray(command_us, float) - command_min_us) / (command_max_us - command_min_us)


@dataclass(frozen=True, eq=False)
class OperatingPoints:
    """Steady operating points of one chain (arrays of one shape).

    Attributes
    ----------
    esc_voltage_v : ndarray
        ESC output voltage U_e0 = σ·U_b [V].
    voltage_fraction : ndarray
        σ = U_e0/U_b [-].
    speed_rad_s : ndarray
        ω [rad/s].
    thrust_n, torque_nm : ndarray
        T [N] and M [N·m].
    motor_current_a : ndarray
        I_m [A].
    current_a : ndarray
        Supply current I_e = (σ + k_sw)·I_m [A] (eq 3.15 when the ESC has no switching
        loss, k_sw = 0).
    power_w : ndarray
        Electrical input power U_b·I_e [W].
    """

    esc_voltage_v: np.ndarray
    voltage_fraction: np.ndarray
    speed_rad_s: np.ndarray
    thrust_n: np.ndarray
    torque_nm: np.ndarray
    motor_current_a: np.ndarray
    current_a: np.ndarray
    power_w: np.ndarray


def speed_at_esc_voltage(esc_voltage_v, propeller, motor: MotorConstants,
                         air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
                         esc_resistance_ohm: float = 0.0):
    """Rotor speed at an ESC output voltage [rad/s].

    ``physics.powertrain.full_throttle_speed`` with U_b → U_e0; for a measured C_M(ω)
    :func:`copterlab.physics.coefficient_table.full_throttle_speed_table` element-wise (the
    first root from rest, no iteration on C_M(ω)). Zero where U_e0 cannot overcome
    (R_m + R_e)·I_m0.

    Parameters
    ----------
    esc_voltage_v : float or array
        U_e0 ≥ 0 [V].
    propeller : ConstantPropeller or MeasuredPropeller
    motor : MotorConstants
    air_density_kg_m3 : float
        ρ [kg/m³].
    esc_resistance_ohm : float
        R_e [Ω].
    """
    u = np.asarray(esc_voltage_v, dtype=float)
    k = motor.back_emf_constant_v_s_rad

    def solve(cm):
        return full_throttle_speed(u, cm, air_density_kg_m3, propeller.diameter_m, k,
                                   motor.torque_constant_nm_a, motor.no_load_current_a,
                                   motor.resistance_ohm, esc_resistance_ohm)

    if getattr(propeller, "has_speed_trend", False):  # Newton steps with C_M(ω)
        return np.asarray(full_throttle_speed_trend(
            u, propeller.torque_coeff, air_density_kg_m3, propeller.diameter_m, k,
            motor.torque_constant_nm_a, motor.no_load_current_a, motor.resistance_ohm,
            esc_resistance_ohm, (*propeller.trend_speeds(), propeller.trend[1])))[()]
    if propeller.is_constant:
        return np.asarray(solve(propeller.torque_coeff))[()]
    table_speed, cm = propeller.speed_rad_s, propeller.torque_coeff

    def root(u_e0):
        return full_throttle_speed_table(
            u_e0, air_density_kg_m3, propeller.diameter_m, k, motor.torque_constant_nm_a,
            motor.no_load_current_a, motor.resistance_ohm, esc_resistance_ohm, table_speed, cm,
            table_speed.size)

    return np.vectorize(root, otypes=[float])(u)[()]


def operating_at_speed(speed_rad_s, propeller, motor: MotorConstants, supply_voltage_v,
                       air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
                       esc_resistance_ohm: float = 0.0,
                       esc_switching_coeff: float = 0.0) -> OperatingPoints:
    """Operating points at given rotor speeds (the voltage fraction they need follows).

    σ = (K_E·ω + (R_m + R_e)·I_m)/U_b may exceed 1: the speed is then out of reach on
    this supply (check ``voltage_fraction``). ``supply_voltage_v`` U_b [V] may be an array
    of the speeds' shape (a per-point measured voltage). The supply current is
    I_e = (σ + k_sw)·I_m with ``esc_switching_coeff`` k_sw (0: eq 3.15).
    """
    w = np.asarray(speed_rad_s, dtype=float)
    d = propeller.diameter_m
    thrust = prop.thrust(propeller.thrust_coeff_at(w), air_density_kg_m3, w, d)
    torque = prop.torque(propeller.torque_coeff_at(w), air_density_kg_m3, w, d)
    current = mot.motor_current(torque, motor.torque_constant_nm_a, motor.no_load_current_a)
    esc_voltage = mot.motor_voltage(w, current, motor.back_emf_constant_v_s_rad,
                                    motor.resistance_ohm + esc_resistance_ohm)
    sigma = esc_model.throttle(esc_voltage, supply_voltage_v)  # eq 3.14
    supply = esc_model.esc_input_current_with_switching(sigma, current, esc_switching_coeff)
    return OperatingPoints(*(np.asarray(a, float)[()] for a in (
        esc_voltage, sigma, w, thrust, torque, current, supply, supply * supply_voltage_v)))


def operating_at_voltage_fraction(voltage_fraction, propeller, motor: MotorConstants,
                                  supply_voltage_v,
                                  air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
                                  esc_resistance_ohm: float = 0.0,
                                  esc_switching_coeff: float = 0.0) -> OperatingPoints:
    """Operating points at ESC output voltage σ·U_b.

    Where the rotor cannot start (σ·U_b ≤ (R_m + R_e)·I_m0) the speed, thrust and torque
    are 0 and the motor current is σ·U_b/(R_m + R_e) (0 without resistance). U_b may be
    an array (per-point voltage); the supply current is I_e = (σ + k_sw)·I_m.
    """
    sigma = np.asarray(voltage_fraction, dtype=float)
    u = sigma * supply_voltage_v
    w = speed_at_esc_voltage(u, propeller, motor, air_density_kg_m3, esc_resistance_ohm)
    p = operating_at_speed(w, propeller, motor, supply_voltage_v, air_density_kg_m3,
                           esc_resistance_ohm, esc_switching_coeff)
    series = motor.resistance_ohm + esc_resistance_ohm
    stalled = np.asarray(w) <= 0
    stall_current = u / series if series > 0 else np.zeros_like(u)
    current = np.where(stalled, stall_current, p.motor_current_a)
    supply = esc_model.esc_input_current_with_switching(sigma, current, esc_switching_coeff)
    return OperatingPoints(*(np.asarray(a, float)[()] for a in (
        u, sigma, w, p.thrust_n, p.torque_nm, current, supply, supply * supply_voltage_v)))
