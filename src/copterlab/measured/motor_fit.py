"""Calibration of a motor, its propeller and the ESC's throttle map from one thrust-stand
sweep at a known supply voltage (``copterlab calibrate``, ``docs/measured-data.md``).

Model: the chain of :mod:`copterlab.measured.operating` (thesis eqs 3.5, 3.12-3.15) with
the ESC a lossless converter, U_b·I_e = U_e0·I_m, and all series resistance R = R_m + R_e
lumped. Measured per point: command c, torque M, thrust T, speed ω, supply current I_e
(and the supply voltage U if the file has it, else the given U_b).

What is identifiable, and how it is fitted:

1. Propeller: C_T = T/(ρ·n²·D⁴) and C_M = M/(ρ·n²·D⁵) per point; a constant C_T, C_M by
   least squares of the relative residuals, and the per-point values as a
   :class:`~copterlab.measured.measured_propeller.MeasuredPropeller` table (up and down
   points at the same command averaged, as their speeds agree within 1 %).
2. Power balance: U·I_e − M·ω = K·I_m0·ω + R·I_m² with I_m = (M + K·I_m0)/K. With
   α = K·I_m0 (no-load torque) and β = R/K² it reads U·I_e − M·ω = α·ω + β·(M + α)²:
   α and β are identifiable from the sweep, K, I_m0 and R separately are not (the
   scaling K → s·K, I_m0 → I_m0/s, R → s²·R, σ → s·σ leaves every measured quantity
   unchanged). α and β are fitted by least squares on the relative power residuals.
3. Scale: the ESC passes the full supply at full throttle (σ = 1 at the highest command of
   the sweep, or at every command ≥ ``full_throttle_command_us``), so there I_m = I_e and
   K = (M + α)/I_e (mean over those points). Then R = β·K², I_m0 = α/K,
   K_V under load = 1/K.
4. Throttle map: σ_i = I_e/I_m at each running point; averaged per command; knots at
   u = (c − c_min)/(c_max − c_min), σ forced non-decreasing and ≤ 1, with σ = 0 at u = 0
   and at the highest command where the rotor stood still.

Rows with zero speed (motor stopped) are excluded from every fit and listed. On data
generated from the model itself every constant is recovered to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from copterlab.measured import MeasuredDataError
from copterlab.measured.measured_propeller import (
    ConstantPropeller,
    MeasuredPropeller,
    power_coefficient,
)
from copterlab.measured.operating import (
    SEA_LEVEL_AIR_DENSITY,
    MotorConstants,
    ThrottleMap,
    command_to_throttle,
    operating_at_speed,
    operating_at_voltage_fraction,
)
from copterlab.measured.thrust_stand import ThrustStandSweep
from copterlab.physics import esc as esc_model
from copterlab.physics import motor as mot
from copterlab.physics import propeller as prop
from copterlab.units import INCH, RPM

MIN_RUNNING_POINTS = 4
"""Fewest points with the rotor turning that a calibration needs."""


@dataclass(frozen=True, eq=False)
class Calibration:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    source : str
        Sweep file.
    supply_voltage_v : float
        U_b [V] (given, or the mean measured voltage).
    air_density_kg_m3 : float
        ρ used for the coefficients [kg/m³].
    motor : MotorConstants
        K_E = K_T, I_m0 and R = R_m + R_e (motor and ESC lumped).
    propeller : ConstantPropeller
        Constant C_T, C_M for this pairing.
    propeller_table : MeasuredPropeller
        C_T(ω), C_M(ω) from the sweep.
    throttle_map : ThrottleMap
        σ against throttle u.
    command_min_us, command_max_us : float
        ESC command range mapped to u = 0..1 [µs].
    full_throttle_command_us : float
        Commands ≥ this are taken as σ = 1 [µs].
    no_load_torque_nm : float
        α = K·I_m0 [N·m].
    copper_loss_w_per_nm2 : float
        β = R/K² [W/(N·m)²].
    points : DataFrame
        Per sweep row: measured values, ``running``, per-point ``thrust_coeff``,
        ``torque_coeff``, ``voltage_fraction``, and the model's predictions and relative
        errors (model/measured − 1): at the measured speed ``thrust_at_speed``,
        ``current_at_speed`` (and ``*_table`` with the measured propeller table); through
        the throttle map at the commanded throttle ``speed_at_command``,
        ``thrust_at_command``, ``current_at_command``; ``power_balance_error``. Rows with
        the motor stopped have ``running`` False, ``excluded`` "motor stopped" and 0 in
        every fitted column (they take no part in any fit).
    excluded_lines : tuple of int
        File lines of the rows left out (motor stopped).
    """

    source: str
    supply_voltage_v: float
    air_density_kg_m3: float
    motor: MotorConstants
    propeller: ConstantPropeller
    propeller_table: MeasuredPropeller
    throttle_map: ThrottleMap
    command_min_us: float
    command_max_us: float
    full_throttle_command_us: float
    no_load_torque_nm: float
    copper_loss_w_per_nm2: float
    points: object
    excluded_lines: tuple[int, ...]

    def rms_errors(self) -> dict[str, float]:
        """RMS of the relative errors over the running points (fractions)."""
        run = self.points[self.points["running"]]
        out = {}
        for name in ("thrust_at_speed", "current_at_speed", "thrust_at_speed_table",
                     "current_at_speed_table", "speed_at_command", "thrust_at_command",
                     "current_at_command", "power_balance"):
            e = run[f"{name}_error"].to_numpy()
            out[name] = float(np.sqrt(np.mean(e * e)))
        return out

    def summary(self) -> dict:
        """JSON-ready summary of the fit."""
        m = self.motor
        return {
            "source": self.source,
            "supply_voltage_v": self.supply_voltage_v,
            "air_density_kg_m3": self.air_density_kg_m3,
            "diameter_m": self.propeller.diameter_m,
            "pitch_m": self.propeller.pitch_m,
            "blades": self.propeller.blades,
            "kv_under_load_rpm_per_v": m.kv_rpm_per_v,
            "back_emf_constant_v_s_rad": m.back_emf_constant_v_s_rad,
            "resistance_ohm": m.resistance_ohm,
            "no_load_current_a": m.no_load_current_a,
            "no_load_torque_nm": self.no_load_torque_nm,
            "thrust_coeff": self.propeller.thrust_coeff,
            "torque_coeff": self.propeller.torque_coeff,
            "power_coeff": power_coefficient(self.propeller.torque_coeff),
            "full_throttle_command_us": self.full_throttle_command_us,
            "command_range_us": [self.command_min_us, self.command_max_us],
            "throttle_map": self.throttle_map.to_dataframe().to_dict(orient="list"),
            "running_points": int(self.points["running"].sum()),
            "excluded_lines": list(self.excluded_lines),
            "rms_errors": self.rms_errors(),
        }


def _relative_lsq_scale(model_unit, measured) -> float:
    """c minimising Σ (c·f_i/y_i − 1)²."""
    r = model_unit / measured
    return float(np.sum(r) / np.sum(r * r))


def calibrate(sweep: ThrustStandSweep, diameter_m: float, pitch_m: float,
              supply_voltage_v: float | None = None, blades: int = 2,
              air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
              command_min_us: float = 1000.0, command_max_us: float = 2000.0,
              full_throttle_command_us: float | None = None,
              name: str = "") -> Calibration:
    """Fit motor constants, propeller coefficients and the ESC throttle map to a sweep.

    Parameters
    ----------
    sweep : ThrustStandSweep
    diameter_m, pitch_m : float
        Propeller D and H [m].
    supply_voltage_v : float or None
        U_b [V]. Required unless the sweep has a voltage column (then the measured voltage
        of each point is used in the power balance and U_b defaults to its mean).
    blades : int
        B [-] (only recorded in the result).
    air_density_kg_m3 : float
        ρ during the test [kg/m³] (default ISA sea level 1.225).
    command_min_us, command_max_us : float
        ESC command range [µs] mapped to throttle 0..1.
    full_throttle_command_us : float or None
        Commands ≥ this give σ = 1 (default: the highest command with the rotor turning).
    name : str
        Label of the pairing.

    Returns
    -------
    Calibration

    Raises
    ------
    MeasuredDataError
        Too few running points, a running point with non-positive torque, thrust or
        current, no voltage, shaft power not below the electrical input (voltage too low),
        or a non-positive motor constant.
    """
    from scipy.optimize import least_squares

    from copterlab.catalog.schema import SCHEMAS
    from copterlab.numbers import check_range

    file = sweep.source
    props = SCHEMAS["propellers"]
    for label, value, (low, high), unit in (
            ("diameter", diameter_m, props.column("diameter_m").plausible, "m"),
            ("pitch", pitch_m, props.column("pitch_m").plausible, "m"),
            ("air density", air_density_kg_m3, (0.01, 10.0), "kg/m³")):
        if not (np.isfinite(value) and value > 0):
            raise MeasuredDataError(f"calibration of {file}: {label} must be > 0, got {value}")
        check_range(value, f"calibration of {file}: {label}", low, high, unit)
    # ESC commands [µs]: servo pulses are about 1,000-2,000 µs; 0 to 100,000 is plausible
    check_range(command_min_us, "command_min_us", 0.0, 1e5, "µs")
    check_range(command_max_us, "command_max_us", 0.0, 1e5, "µs")
    if not command_min_us < command_max_us:
        raise MeasuredDataError(f"command_min_us {command_min_us:g} µs must be below "
                                f"command_max_us {command_max_us:g} µs")
    if full_throttle_command_us is not None:
        check_range(full_throttle_command_us, "full_throttle_command_us", 0.0, 1e5, "µs")
    if supply_voltage_v is None:
        if sweep.voltage_v is None:
            raise MeasuredDataError(f"{file}: the sweep has no voltage column; give the supply "
                                    f"voltage (--voltage)")
        supply_voltage_v = float(np.mean(sweep.voltage_v))
    if not (np.isfinite(supply_voltage_v) and supply_voltage_v > 0):
        raise MeasuredDataError(f"supply voltage must be > 0, got {supply_voltage_v}")
    check_range(supply_voltage_v, "supply voltage", *SCHEMAS["batteries"].column(
        "voltage_v").plausible, "V")
    run = sweep.running
    if run.sum() < MIN_RUNNING_POINTS:
        raise MeasuredDataError(f"{file}: {int(run.sum())} points with the rotor turning; a "
                                f"calibration needs at least {MIN_RUNNING_POINTS}")
    for label, values in (("torque_nm", sweep.torque_nm), ("thrust_n", sweep.thrust_n),
                          ("current_a", sweep.current_a)):
        bad = run & ~(values > 0)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeasuredDataError(f"{file}, line {sweep.lines[i]}, column {label}: "
                                    f"{values[i]:g} with the rotor turning; must be > 0")
    c = sweep.command_us[run]
    torque = sweep.torque_nm[run]
    thrust = sweep.thrust_n[run]
    w = sweep.speed_rad_s[run]
    current = sweep.current_a[run]
    volts = (np.full(w.shape, supply_voltage_v) if sweep.voltage_v is None
             else sweep.voltage_v[run])
    d = diameter_m
    rho = air_density_kg_m3

    # 1. propeller: T = C_T·ρ·n²·D⁴, M = C_M·ρ·n²·D⁵ (eq 3.5), so the unit-coefficient
    # thrust and torque are the regressors
    thrust_unit = prop.thrust(1.0, rho, w, d)
    torque_unit = prop.torque(1.0, rho, w, d)
    ct_i = thrust / thrust_unit
    cm_i = torque / torque_unit
    ct = _relative_lsq_scale(thrust_unit, thrust)
    cm = _relative_lsq_scale(torque_unit, torque)
    label = name or f"{d / INCH:g}x{pitch_m / INCH:g} ({file})"
    constant = ConstantPropeller(label, float(d), float(pitch_m), int(blades), ct, cm,
                                 "calibration")
    table = MeasuredPropeller.from_samples(label, d, pitch_m, blades, w, ct_i, cm_i, file)

    # 2. power balance: U·I − M·ω = α·ω + β·(M + α)²
    p_in = volts * current
    loss = p_in - torque * w
    if np.any(loss <= 0):
        i = int(np.argmax(loss <= 0))
        line = int(sweep.lines[run][i])
        raise MeasuredDataError(
            f"{file}, line {line}: shaft power {torque[i] * w[i]:.3g} W is not below the "
            f"electrical input U·I = {p_in[i]:.3g} W at U = {volts[i]:g} V; the supply voltage "
            f"is too low (or a column is in the wrong unit)")
    design = np.column_stack([w, torque**2])
    start, *_ = np.linalg.lstsq(design / p_in[:, None], loss / p_in, rcond=None)
    start = np.maximum(start, [1e-6, 1e-6])

    def residual(x):
        alpha, beta = x
        return (alpha * w + beta * (torque + alpha) ** 2 - loss) / p_in

    fit = least_squares(residual, start, bounds=([0.0, 0.0], [np.inf, np.inf]),
                        x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
    alpha, beta = (float(v) for v in fit.x)

    # 3. scale from σ = 1 at full throttle
    full_cmd = float(c.max()) if full_throttle_command_us is None else float(
        full_throttle_command_us)
    full = c >= full_cmd
    if not full.any():
        raise MeasuredDataError(f"{file}: no running point at or above the full-throttle "
                                f"command {full_cmd:g} µs")
    k = float(np.mean(volts[full] / (w[full] + beta * (torque[full] + alpha))))
    if not k > 0:
        raise MeasuredDataError(f"{file}: the fit gives a non-positive motor constant")
    resistance = beta * k * k
    motor = MotorConstants(k, alpha / k, resistance, name=name)

    # 4. throttle map
    if sweep.command_us.min() < command_min_us or sweep.command_us.max() > command_max_us:
        raise MeasuredDataError(
            f"{file}: commands {sweep.command_us.min():g}-{sweep.command_us.max():g} µs lie "
            f"outside the ESC command range {command_min_us:g}-{command_max_us:g} µs (set "
            f"--command-min/--command-max)")
    # I_m = M/K_T + I_m0 with I_m0 = α/K (eq 3.12); σ = (K_E·ω + R·I_m)/U (eqs 3.13-3.14)
    motor_current = mot.motor_current(torque, motor.torque_constant_nm_a,
                                      motor.no_load_current_a)
    sigma_i = esc_model.throttle(mot.motor_voltage(w, motor_current, k, resistance), volts)
    u_i = command_to_throttle(c, command_min_us, command_max_us)
    commands = np.unique(c)
    knots_u = [float(u) for u in command_to_throttle(commands, command_min_us, command_max_us)]
    knots_s = [float(np.mean(sigma_i[c == v])) for v in commands]
    stopped = ~run
    lower = sweep.command_us[stopped & (sweep.command_us < commands.min())]
    prefix_u, prefix_s = [0.0], [0.0]
    if lower.size:
        u_stop = float(command_to_throttle(lower.max(), command_min_us, command_max_us))
        if u_stop > 0:
            prefix_u.append(u_stop)
            prefix_s.append(0.0)
    all_u = np.array(prefix_u + knots_u)
    all_s = np.array(prefix_s + knots_s)
    keep = np.concatenate([[True], np.diff(all_u) > 0])
    all_u, all_s = all_u[keep], np.clip(np.maximum.accumulate(all_s[keep]), 0.0, 1.0)
    throttle_map = ThrottleMap(all_u, all_s, file)

    # residuals
    at_speed = operating_at_speed(w, constant, motor, supply_voltage_v, rho)
    at_speed_table = operating_at_speed(w, table, motor, supply_voltage_v, rho)
    sig_cmd = throttle_map.voltage_fraction_at(u_i)
    at_cmd = operating_at_voltage_fraction(sig_cmd, constant, motor, supply_voltage_v, rho)
    frame = sweep.to_dataframe()
    frame["excluded"] = np.where(run, "", "motor stopped")
    cols = {
        "thrust_coeff": ct_i, "torque_coeff": cm_i, "voltage_fraction": sigma_i,
        "thrust_at_speed_n": at_speed.thrust_n, "current_at_speed_a": at_speed.current_a,
        "thrust_at_speed_table_n": at_speed_table.thrust_n,
        "current_at_speed_table_a": at_speed_table.current_a,
        "speed_at_command_rpm": at_cmd.speed_rad_s / RPM,
        "thrust_at_command_n": at_cmd.thrust_n, "current_at_command_a": at_cmd.current_a,
        "thrust_at_speed_error": at_speed.thrust_n / thrust - 1.0,
        "current_at_speed_error": at_speed.current_a / current - 1.0,
        "thrust_at_speed_table_error": at_speed_table.thrust_n / thrust - 1.0,
        "current_at_speed_table_error": at_speed_table.current_a / current - 1.0,
        "speed_at_command_error": at_cmd.speed_rad_s / w - 1.0,
        "thrust_at_command_error": at_cmd.thrust_n / thrust - 1.0,
        "current_at_command_error": at_cmd.current_a / current - 1.0,
        "power_balance_error": residual(fit.x),
    }
    for key, values in cols.items():
        full_col = np.zeros(len(frame))
        full_col[run] = values
        frame[key] = full_col
    return Calibration(file, float(supply_voltage_v), float(rho), motor, constant, table,
                       throttle_map, float(command_min_us), float(command_max_us), full_cmd,
                       alpha, beta, frame, tuple(int(x) for x in sweep.lines[~run]))


def synthetic_sweep(motor: MotorConstants, propeller, supply_voltage_v: float,
                    commands_us, throttle_map: ThrottleMap,
                    air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
                    command_min_us: float = 1000.0, command_max_us: float = 2000.0,
                    source: str = "synthetic") -> ThrustStandSweep:
    """A sweep generated by the model itself (for tests and demonstrations).

    Each command c gives u, σ = map(u), and the operating point at σ·U_b; the sweep holds
    the command, torque, thrust, speed and supply current of each.
    """
    c = np.asarray(commands_us, dtype=float)
    sigma = throttle_map.voltage_fraction_at(command_to_throttle(c, command_min_us,
                                                                 command_max_us))
    p = operating_at_voltage_fraction(sigma, propeller, motor, supply_voltage_v,
                                      air_density_kg_m3)
    stopped = np.asarray(p.speed_rad_s) <= 0
    current = np.where(stopped, 0.0, p.current_a)
    return ThrustStandSweep(source, "synthetic", c, np.asarray(p.torque_nm, float),
                            np.asarray(p.thrust_n, float), np.asarray(p.speed_rad_s, float),
                            current, None, np.arange(1, c.size + 1))
