"""Calibration of a motor, its propeller, the ESC's throttle map and the ESC's switching
loss from one or more thrust-stand sweeps (``copterlab calibrate``,
``docs/measured-data.md``).

Model: the chain of :mod:`copterlab.measured.operating` (thesis eqs 3.5, 3.12, 3.13, 3.14,
3.15) with the ESC's switching loss (``physics.esc``: I_e = (σ + k_sw)·I_m) and all series
resistance R = R_m + R_e lumped. Measured per point: command c, thrust T, speed ω, supply
current I_e, the torque M when the stand has a torque cell, and the supply voltage U if the
file has it (else the given U_b).

What is identifiable, and how it is fitted:

1. Propeller: C_T = T/(ρ·n²·D⁴) per point, a constant C_T by least squares of the relative
   residuals; with torque C_M = M/(ρ·n²·D⁵) likewise, and the per-point values as a
   :class:`~copterlab.measured.measured_propeller.MeasuredPropeller` table.
2. Power balance: U·I_e = M·ω + α·ω + β·(M + α)² + γ·U·(M + α) with α = K·I_m0 (no-load
   torque), β = R/K², γ = k_sw/K and I_m = (M + α)/K. Without torque M = C_M·ρ·n²·D⁵
   and C_M is fitted with them (the terms grow as ω³, ω, ω⁴, U·ω²). γ is fitted only when
   the supply voltage varies (:data:`MIN_VOLTAGE_SPREAD`), else k_sw is 0 or given. K,
   I_m0 and R separately are not identifiable from this balance (K → s·K, I_m0 → I_m0/s,
   R → s²·R, σ → s·σ leaves it unchanged).
3. Scale: K = 1/K_V from ``kv_rpm_per_v``, else the ESC passes the full supply at full
   throttle (σ = 1 at each sweep's highest command, with a warning note unless its speed
   saturates there, or at every command ≥ ``full_throttle_command_us``): U = K·ω + R·I_m,
   K = U/(ω + β·(M + α)) (mean over those points). Then R = β·K², I_m0 = α/K,
   k_sw = γ·K, K_V under load = 1/K.
4. Throttle map: σ_i = (K·ω + R·I_m)/U at each used point; averaged per command; knots at
   u = (c − c_min)/(c_max − c_min), σ forced non-decreasing and ≤ 1, with σ = 0 at u = 0
   and at the highest command where the rotor stood still.

Unusable rows (rotor stopped; thrust, current or torque ≤ 0) are excluded from every fit
and listed with a note. On data generated from the model itself every constant is
recovered to rounding.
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


MIN_VOLTAGE_SPREAD = 0.03
"""Relative spread (max − min)/mean of the supply voltage over the usable points from which
the ESC switching coefficient k_sw is fitted (below it k_sw is not identifiable from the
data and is 0 unless given)."""

SATURATION_SPEED_RISE = 0.01
"""A sweep shows full throttle when the mean speed at its highest command is less than this
fraction above the speed at the next lower command (the ESC passes the whole supply)."""


@dataclass(frozen=True, eq=False)
class Calibration:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    source : str
        Sweep file (files joined by ``"; "``).
    supply_voltage_v : float
        U_b [V] (given, or the mean measured voltage over the usable points).
    air_density_kg_m3 : float
        ρ used for the coefficients [kg/m³].
    motor : MotorConstants
        K_E = K_T, I_m0 and R = R_m + R_e (motor and ESC lumped).
    propeller : ConstantPropeller
        Constant C_T, C_M for this pairing.
    propeller_table : MeasuredPropeller
        C_T(ω), C_M(ω) from the sweep (C_M constant when the sweep has no torque).
    throttle_map : ThrottleMap
        σ against throttle u.
    command_min_us, command_max_us : float
        ESC command range mapped to u = 0..1 [µs].
    full_throttle_command_us : float
        Commands ≥ this are taken as σ = 1 [µs] (the highest of the sweeps' when several;
        NaN when K_V was given).
    no_load_torque_nm : float
        α = K·I_m0 [N·m].
    copper_loss_w_per_nm2 : float
        β = R/K² [W/(N·m)²].
    points : DataFrame
        Per sweep row: measured values, ``running``, ``excluded`` (reason, "" if used),
        per-point ``thrust_coeff``, ``torque_coeff``, ``voltage_fraction``,
        ``motor_current_a``, ``supply_voltage_v`` (the U used), the model's torque
        ``torque_model_nm``, and the model's predictions and relative errors
        (model/measured − 1) at each point's own supply voltage: at the measured speed
        ``thrust_at_speed``, ``current_at_speed`` (and ``*_table`` with the measured
        propeller table); through the throttle map at the commanded throttle
        ``speed_at_command``, ``thrust_at_command``, ``current_at_command``;
        ``power_balance_error``. Excluded rows have 0 in every fitted column.
    excluded_lines : tuple of int
        File lines of the rows left out.
    esc_switching_coeff : float
        k_sw [-]: ESC switching loss k_sw·U_b·I_m (fitted, given, or 0).
    kv_source : str
        Where K_V under load came from: ``"data (full throttle)"`` or ``"--kv"``.
    torque_measured : bool
        False: the sweep had no torque; C_M was fitted from the electrical power.
    notes : tuple of str
        Decisions and warnings of the fit (excluded rows, unit conversions, full-throttle
        assumption, identifiability of k_sw).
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
    esc_switching_coeff: float = 0.0
    kv_source: str = "data (full throttle)"
    torque_measured: bool = True
    notes: tuple[str, ...] = ()

    @property
    def used(self):
        """Boolean mask of the points rows used in the fit."""
        return self.points["excluded"].to_numpy() == ""

    def rms_errors(self) -> dict[str, float]:
        """RMS of the relative errors over the used points (fractions)."""
        run = self.points[self.used]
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
        volts = self.points.loc[self.used, "supply_voltage_v"].to_numpy()
        return {
            "source": self.source,
            "supply_voltage_v": self.supply_voltage_v,
            "supply_voltage_range_v": [float(volts.min()), float(volts.max())],
            "air_density_kg_m3": self.air_density_kg_m3,
            "diameter_m": self.propeller.diameter_m,
            "pitch_m": self.propeller.pitch_m,
            "blades": self.propeller.blades,
            "torque_measured": self.torque_measured,
            "kv_source": self.kv_source,
            "kv_under_load_rpm_per_v": m.kv_rpm_per_v,
            "back_emf_constant_v_s_rad": m.back_emf_constant_v_s_rad,
            "resistance_ohm": m.resistance_ohm,
            "no_load_current_a": m.no_load_current_a,
            "no_load_torque_nm": self.no_load_torque_nm,
            "esc_switching_coeff": self.esc_switching_coeff,
            "thrust_coeff": self.propeller.thrust_coeff,
            "torque_coeff": self.propeller.torque_coeff,
            "power_coeff": power_coefficient(self.propeller.torque_coeff),
            "full_throttle_command_us": (None if not np.isfinite(self.full_throttle_command_us)
                                         else self.full_throttle_command_us),
            "command_range_us": [self.command_min_us, self.command_max_us],
            "throttle_map": self.throttle_map.to_dataframe().to_dict(orient="list"),
            "running_points": int(self.points["running"].sum()),
            "used_points": int(self.used.sum()),
            "excluded_lines": list(self.excluded_lines),
            "notes": list(self.notes),
            "rms_errors": self.rms_errors(),
        }


def _relative_lsq_scale(model_unit, measured) -> float:
    """c minimising Σ (c·f_i/y_i − 1)²."""
    r = model_unit / measured
    return float(np.sum(r) / np.sum(r * r))


def _as_list(value, n: int, label: str):
    if value is None or np.isscalar(value):
        return [value] * n
    values = list(value)
    if len(values) != n:
        raise MeasuredDataError(f"{len(values)} {label} for {n} sweeps; give one per sweep")
    return values


def shows_full_throttle(command_us, speed_rad_s,
                        rise: float = SATURATION_SPEED_RISE) -> tuple[bool, float]:
    """Whether a sweep's speed saturates at its highest command.

    Returns (saturated, relative speed rise from the next lower command to the highest);
    the rise is NaN when the sweep has a single command.
    """
    c = np.asarray(command_us, float)
    w = np.asarray(speed_rad_s, float)
    commands = np.unique(c)
    if commands.size < 2:
        return False, float("nan")
    top = float(np.mean(w[c == commands[-1]]))
    below = float(np.mean(w[c == commands[-2]]))
    gain = top / below - 1.0 if below > 0 else float("inf")
    return bool(gain < rise), float(gain)


def calibrate(sweep, diameter_m: float, pitch_m: float,
              supply_voltage_v=None, blades: int = 2,
              air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
              command_min_us: float = 1000.0, command_max_us: float = 2000.0,
              full_throttle_command_us: float | None = None,
              name: str = "", kv_rpm_per_v: float | None = None,
              esc_switching_coeff: float | None = None) -> Calibration:
    """Fit motor constants, propeller coefficients, the ESC throttle map and its switching
    loss to one sweep or several sweeps of one motor, propeller and ESC.

    Model (module doc): battery power U·I_e = M·ω + α·ω + β·(M + α)² + γ·U·(M + α) with
    α = K·I_m0, β = R/K², γ = k_sw/K, and I_m = (M + α)/K. Without measured torque
    M = C_M·ρ·n²·D⁵ and C_M is fitted with α, β (and γ) from the electrical power and the
    speed. The scale K comes from ``kv_rpm_per_v`` if given (K = 1/K_V), else from the
    full-throttle points (σ = 1: U = K·ω + β·K·(M + α)).

    Parameters
    ----------
    sweep : ThrustStandSweep or sequence of them
        Several sweeps (e.g. at two supply voltages) are fitted together.
    diameter_m, pitch_m : float
        Propeller D and H [m].
    supply_voltage_v : float, sequence of float (one per sweep), or None
        U_b [V] for sweeps without a voltage column; a sweep with one uses its per-point
        voltage in the fit and the residuals.
    blades : int
        B [-] (only recorded in the result).
    air_density_kg_m3 : float
        ρ during the test [kg/m³] (default ISA sea level 1.225).
    command_min_us, command_max_us : float
        ESC command range [µs] mapped to throttle 0..1.
    full_throttle_command_us : float or None
        Commands ≥ this give σ = 1 (default: each sweep's highest command with the rotor
        turning; a note warns when the speed does not saturate there).
    name : str
        Label of the pairing.
    kv_rpm_per_v : float or None
        K_V under load [rpm/V]: fixes K = 1/K_V instead of the full-throttle assumption.
    esc_switching_coeff : float or None
        k_sw [-] to use; None: fitted when the supply voltage varies by at least
        :data:`MIN_VOLTAGE_SPREAD` over the usable points, else 0.

    Returns
    -------
    Calibration

    Raises
    ------
    MeasuredDataError
        Too few usable points, no voltage, shaft power not below the electrical input
        (voltage too low), or a non-positive fitted constant. Unusable rows (rotor stopped,
        thrust, current or torque ≤ 0) are excluded with a note, not an error.
    """
    sweeps = [sweep] if isinstance(sweep, ThrustStandSweep) else list(sweep)
    if not sweeps:
        raise MeasuredDataError("calibration needs at least one sweep")
    file = "; ".join(s.source for s in sweeps)
    _check_inputs(file, diameter_m, pitch_m, air_density_kg_m3, command_min_us,
                  command_max_us, full_throttle_command_us, kv_rpm_per_v, esc_switching_coeff)
    pts = _usable_points(sweeps, _as_list(supply_voltage_v, len(sweeps), "supply voltages"),
                         file)
    notes = pts.notes
    d = diameter_m
    rho = air_density_kg_m3
    w = pts.w

    # 1. thrust: T = C_T·ρ·n²·D⁴ (eq 3.5), the unit-coefficient thrust is the regressor
    thrust_unit = prop.thrust(1.0, rho, w, d)
    torque_unit = prop.torque(1.0, rho, w, d)
    ct_i = pts.thrust / thrust_unit
    ct = _relative_lsq_scale(thrust_unit, pts.thrust)

    # 2. power balance: U·I = M·ω + α·ω + β·(M + α)² + γ·U·(M + α)
    balance = _PowerBalance(pts, torque_unit, esc_switching_coeff, kv_rpm_per_v, file)
    # 3. scale: K from --kv, or from σ = 1 at full throttle
    balance.find_full_throttle(sweeps, full_throttle_command_us)
    fit, motor, k_sw = balance.fit(name)
    torque = balance.torque
    cm = (float(balance.cm_fit) if not pts.has_torque
          else _relative_lsq_scale(torque_unit, torque))
    cm_i = torque / torque_unit if pts.has_torque else np.full(w.shape, cm)
    label = name or f"{d / INCH:g}x{pitch_m / INCH:g} ({file})"
    constant = ConstantPropeller(label, float(d), float(pitch_m), int(blades), ct, cm,
                                 "calibration")
    table = MeasuredPropeller.from_samples(label, d, pitch_m, blades, w, ct_i, cm_i, file)

    # 4. throttle map: I_m = M/K_T + I_m0 with I_m0 = α/K (eq 3.12); σ = (K_E·ω + R·I_m)/U
    # (eqs 3.13, 3.14)
    motor_current = mot.motor_current(torque, motor.torque_constant_nm_a,
                                      motor.no_load_current_a)
    sigma_i = esc_model.throttle(mot.motor_voltage(w, motor_current, balance.k,
                                                   balance.resistance), pts.volts)
    throttle_map = _throttle_map(sweeps, pts.c, sigma_i, command_min_us, command_max_us, file)

    # residuals, each point at its own supply voltage
    frame = pts.frame
    cols = {"supply_voltage_v": pts.volts, "thrust_coeff": ct_i, "torque_coeff": cm_i,
            "torque_model_nm": torque, "voltage_fraction": sigma_i,
            "motor_current_a": motor_current,
            **_model_errors(pts, constant, table, motor, throttle_map, rho, k_sw,
                            command_to_throttle(pts.c, command_min_us, command_max_us)),
            "power_balance_error": balance.residual(fit.x)}
    keep = pts.keep
    for key, values in cols.items():
        full_col = np.zeros(len(frame))
        full_col[keep] = values
        frame[key] = full_col
    frame.loc[~keep, "supply_voltage_v"] = pts.volts_row[~keep]
    excluded = tuple(int(x) for x in np.concatenate([s.lines for s in sweeps])[~keep])
    return Calibration(file, float(np.mean(pts.volts)), float(rho), motor, constant, table,
                       throttle_map, float(command_min_us), float(command_max_us),
                       balance.full_cmd, balance.alpha, balance.beta, frame, excluded,
                       float(k_sw),
                       "--kv" if kv_rpm_per_v is not None else "data (full throttle)",
                       pts.has_torque, tuple(notes))


def _check_inputs(file: str, diameter_m, pitch_m, air_density_kg_m3, command_min_us,
                  command_max_us, full_throttle_command_us, kv_rpm_per_v,
                  esc_switching_coeff) -> None:
    """The scalar arguments of :func:`calibrate`, each within its plausible range."""
    from copterlab.catalog.schema import SCHEMAS
    from copterlab.numbers import check_range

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
    if kv_rpm_per_v is not None and not (np.isfinite(kv_rpm_per_v) and kv_rpm_per_v > 0):
        raise MeasuredDataError(f"--kv must be > 0, got {kv_rpm_per_v}")
    if esc_switching_coeff is not None and not (np.isfinite(esc_switching_coeff)
                                                and esc_switching_coeff >= 0):
        raise MeasuredDataError(f"ESC switching coefficient must be >= 0, got "
                                f"{esc_switching_coeff}")


@dataclass
class _Points:
    """The sweeps' rows: ``frame`` (every row, with ``excluded``), ``keep`` (used rows),
    ``volts_row`` (U of every row), and the used rows' command c, thrust, speed w, current,
    measured torque (None without), sweep index, file line and U; ``notes`` so far."""

    frame: object
    keep: np.ndarray
    volts_row: np.ndarray
    has_torque: bool
    c: np.ndarray
    thrust: np.ndarray
    w: np.ndarray
    current: np.ndarray
    torque_measured: np.ndarray | None
    sweep_of: np.ndarray
    lines: np.ndarray
    volts: np.ndarray
    notes: list
    sources: list


def _sweep_volts(s: ThrustStandSweep, u_given) -> np.ndarray:
    """U per row: the sweep's voltage column, else the given supply voltage [V]."""
    from copterlab.catalog.schema import SCHEMAS
    from copterlab.numbers import check_range

    if s.voltage_v is not None:
        return np.asarray(s.voltage_v, float)
    if u_given is None:
        raise MeasuredDataError(f"{s.source}: the sweep has no voltage column; give the "
                                f"supply voltage (--voltage)")
    if not (np.isfinite(u_given) and u_given > 0):
        raise MeasuredDataError(f"supply voltage must be > 0, got {u_given}")
    check_range(u_given, "supply voltage", *SCHEMAS["batteries"].column("voltage_v").plausible,
                "V")
    return np.full(len(s), float(u_given))


def _exclusions(s: ThrustStandSweep, has_torque: bool) -> np.ndarray:
    """Per row the reason it is left out of the fit ("" if used)."""
    reason = np.full(len(s), "", dtype=object)
    checks = [("thrust <= 0", s.thrust_n <= 0), ("current <= 0", s.current_a <= 0)]
    if has_torque:
        checks.append(("torque <= 0", s.torque_nm <= 0))
    for why, bad in reversed(checks):
        reason[bad] = why
    reason[~s.running] = "motor stopped"
    return reason


def _usable_points(sweeps: list, given_volts: list, file: str) -> _Points:
    """The rows of every sweep, the unusable ones marked and noted."""
    import pandas as pd

    has_torque = all(s.has_torque for s in sweeps)
    notes: list[str] = [f"{s.source}: {n}" for s in sweeps for n in s.notes]
    if not has_torque and any(s.has_torque for s in sweeps):
        notes.append("not every sweep has torque: torque ignored, C_M fitted from power")
    frames, volts_all, keep_all = [], [], []
    for k, (s, u_given) in enumerate(zip(sweeps, given_volts, strict=True)):
        volts = _sweep_volts(s, u_given)
        reason = _exclusions(s, has_torque)
        frame = s.to_dataframe()
        if not has_torque and "torque_nm" in frame:
            frame = frame.drop(columns="torque_nm")
        if len(sweeps) > 1:
            frame.insert(0, "sweep", k)
            frame.insert(1, "source", s.source)
        frame["excluded"] = reason
        for line, why in zip(s.lines[reason != ""], reason[reason != ""], strict=True):
            if why != "motor stopped":
                notes.append(f"{s.source}, line {int(line)}: excluded ({why})")
        frames.append(frame)
        volts_all.append(volts)
        keep_all.append(reason == "")
    frame = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    keep = np.concatenate(keep_all)
    volts_row = np.concatenate(volts_all)
    if keep.sum() < MIN_RUNNING_POINTS:
        raise MeasuredDataError(f"{file}: {int(keep.sum())} usable points (rotor turning, "
                                f"thrust and current > 0); a calibration needs at least "
                                f"{MIN_RUNNING_POINTS}")
    cat = np.concatenate
    return _Points(
        frame=frame, keep=keep, volts_row=volts_row, has_torque=has_torque,
        c=cat([s.command_us for s in sweeps])[keep],
        thrust=cat([s.thrust_n for s in sweeps])[keep],
        w=cat([s.speed_rad_s for s in sweeps])[keep],
        current=cat([s.current_a for s in sweeps])[keep],
        torque_measured=cat([s.torque_nm for s in sweeps])[keep] if has_torque else None,
        sweep_of=cat([np.full(len(s), k) for k, s in enumerate(sweeps)])[keep],
        lines=cat([s.lines for s in sweeps])[keep], volts=volts_row[keep], notes=notes,
        sources=[s.source for s in sweeps])


class _PowerBalance:
    """Steps 2 and 3 of the module doc: α, β (γ, C_M) by least squares of the relative
    power-balance residuals, and the scale K (from --kv or the full-throttle points)."""

    def __init__(self, pts: _Points, torque_unit, esc_switching_coeff, kv_rpm_per_v,
                 file: str):
        self.pts, self.torque_unit, self.kv, self.file = pts, torque_unit, kv_rpm_per_v, file
        self.esc_switching_coeff = esc_switching_coeff
        volts, w = pts.volts, pts.w
        self.p_in = volts * pts.current
        spread = float((volts.max() - volts.min()) / volts.mean())
        self.spread = spread
        self.fit_gamma = esc_switching_coeff is None and spread >= MIN_VOLTAGE_SPREAD
        if esc_switching_coeff is None and not self.fit_gamma:
            pts.notes.append(
                f"supply voltage varies by {100 * spread:.1f} % (< "
                f"{100 * MIN_VOLTAGE_SPREAD:g} %): ESC switching loss not identifiable, "
                f"k_sw = 0 (give sweeps at two voltages or --esc-switching)")
        self.start = (self._start_measured(w) if pts.has_torque
                      else self._start_from_power(w))
        self.full = np.zeros(pts.c.shape, bool)
        self.full_cmd = float("nan")

    def _start_measured(self, w) -> np.ndarray:
        """The linear least-squares start with measured torque."""
        pts, p_in, volts = self.pts, self.p_in, self.pts.volts
        torque_measured = pts.torque_measured
        loss = p_in - torque_measured * w
        if np.any(loss <= 0):
            i = int(np.argmax(loss <= 0))
            raise MeasuredDataError(
                f"{pts.sources[int(pts.sweep_of[i])]}, line {int(pts.lines[i])}: shaft power "
                f"{torque_measured[i] * w[i]:.3g} W is not below the electrical input U·I = "
                f"{p_in[i]:.3g} W at U = {volts[i]:g} V; the supply voltage is too low (or a "
                f"column is in the wrong unit)")
        basis = [w, torque_measured**2] + ([volts * torque_measured] if self.fit_gamma
                                           else [])
        start, *_ = np.linalg.lstsq(np.column_stack(basis) / p_in[:, None], loss / p_in,
                                    rcond=None)
        return np.maximum(start, 1e-6)

    def _start_from_power(self, w) -> np.ndarray:
        """The linear least-squares start without torque (C_M fitted with α, β, γ)."""
        p_in, volts, torque_unit = self.p_in, self.pts.volts, self.torque_unit
        basis = [torque_unit * w, w, torque_unit**2] + ([volts * torque_unit]
                                                         if self.fit_gamma else [])
        lin, *_ = np.linalg.lstsq(np.column_stack(basis) / p_in[:, None], np.ones_like(p_in),
                                  rcond=None)
        if not lin[0] > 0:
            raise MeasuredDataError(f"{self.file}: the electrical power does not grow with "
                                    f"speed as a propeller load does; cannot fit C_M without "
                                    f"torque")
        start = [lin[0], lin[1], lin[2] / lin[0] ** 2] + ([lin[3] / lin[0]] if self.fit_gamma
                                                           else [])
        return np.maximum(start, 1e-6 * np.array([lin[0]] + [1.0] * (len(start) - 1)))

    def unpack(self, x, gamma_fixed):
        """(C_M or None, α, β, γ, torque per point) of the fit's parameters ``x``."""
        x = list(x)
        has_torque = self.pts.has_torque
        cm = x.pop(0) if not has_torque else None
        alpha, beta = x[0], x[1]
        gamma = x[2] if self.fit_gamma else gamma_fixed
        torque = self.pts.torque_measured if has_torque else cm * self.torque_unit
        return cm, alpha, beta, gamma, torque

    def solve(self, gamma_fixed):
        """The least-squares fit at a fixed γ (unless γ is fitted)."""
        from scipy.optimize import least_squares

        w, volts, p_in = self.pts.w, self.pts.volts, self.p_in

        def residual(x):
            _, alpha, beta, gamma, torque = self.unpack(x, gamma_fixed)
            model = (torque * w + alpha * w + beta * (torque + alpha) ** 2
                     + gamma * volts * (torque + alpha))
            return model / p_in - 1.0

        fit = least_squares(residual, self.start, bounds=(0.0, np.inf), x_scale="jac",
                            xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=10000)
        return fit, residual

    def find_full_throttle(self, sweeps: list, full_throttle_command_us) -> None:
        """The points taken as σ = 1 (without --kv), each sweep's noted."""
        if self.kv is not None:
            return
        c, w, pts = self.pts.c, self.pts.w, self.pts
        full = self.full
        for k, s in enumerate(sweeps):
            mine = pts.sweep_of == k
            if full_throttle_command_us is not None:
                full_cmd_k = float(full_throttle_command_us)
            else:
                full_cmd_k = float(c[mine].max())
                saturated, gain = shows_full_throttle(c[mine], w[mine])
                if not saturated:
                    pts.notes.append(
                        f"warning: {s.source}: the highest command {full_cmd_k:g} µs is "
                        f"taken as full throttle (σ = 1), but the speed still rises "
                        f"{100 * gain:.1f} % over the last command step, so the data do not "
                        f"show it; K_V, R and I_m0 scale with this assumption (give --kv or "
                        f"--full-throttle-command)")
                else:
                    pts.notes.append(f"{s.source}: full throttle at {full_cmd_k:g} µs "
                                     f"(speed saturates: {100 * gain:+.1f} % over the last "
                                     f"step)")
            full |= mine & (c >= full_cmd_k)
        if not full.any():
            raise MeasuredDataError(f"{self.file}: no usable point at or above the "
                                    f"full-throttle command {full_throttle_command_us:g} µs")
        self.full_cmd = float(c[full].min())

    def scale(self, alpha, beta, torque):
        """K [V·s/rad]: 1/K_V, or U = K·ω + β·K·(M + α) at full throttle (mean)."""
        if self.kv is not None:
            return 1.0 / (self.kv * RPM)
        full, volts, w = self.full, self.pts.volts, self.pts.w
        return float(np.mean(volts[full] / (w[full] + beta * (torque[full] + alpha))))

    def fit(self, name: str):
        """Fit, then (fit, MotorConstants, k_sw); sets alpha, beta, k, resistance,
        cm_fit, torque and residual."""
        pts = self.pts
        k_sw_fixed = (0.0 if self.esc_switching_coeff is None
                      else float(self.esc_switching_coeff))
        k = self.scale(0.0, 0.0, pts.torque_measured if pts.has_torque
                       else self.start[0] * self.torque_unit)
        for _ in range(50):  # γ = k_sw/K depends on K when k_sw is given: fixed point
            fit, residual = self.solve(k_sw_fixed / k)
            cm_fit, alpha, beta, gamma, torque = self.unpack(fit.x, k_sw_fixed / k)
            k_new = self.scale(alpha, beta, torque)
            converged = abs(k_new / k - 1.0) < 1e-13
            k = k_new
            if self.fit_gamma or k_sw_fixed == 0.0 or converged:
                break
        if not k > 0:
            raise MeasuredDataError(f"{self.file}: the fit gives a non-positive motor "
                                    f"constant")
        alpha, beta, gamma = float(alpha), float(beta), float(gamma)
        k_sw = gamma * k if self.fit_gamma else k_sw_fixed
        if self.fit_gamma:
            self._note_switching(fit, k, k_sw)
        resistance = beta * k * k
        self.alpha, self.beta, self.k, self.resistance = alpha, beta, k, resistance
        self.cm_fit, self.torque, self.residual = cm_fit, torque, residual
        return fit, MotorConstants(k, alpha / k, resistance, name=name), k_sw

    def _note_switching(self, fit, k, k_sw) -> None:
        jac = fit.jac
        try:
            cov = np.linalg.inv(jac.T @ jac) * float(np.mean(fit.fun**2))
            std = float(np.sqrt(max(cov[-1, -1], 0.0))) * k
            self.pts.notes.append(
                f"ESC switching coefficient k_sw = {k_sw:.4g} ± {std:.2g} (standard error) "
                f"fitted from a {100 * self.spread:.1f} % supply-voltage spread")
        except np.linalg.LinAlgError:
            self.pts.notes.append("ESC switching coefficient: singular fit (not identifiable)")


def _throttle_map(sweeps: list, c, sigma_i, command_min_us: float, command_max_us: float,
                  file: str) -> ThrottleMap:
    """Step 4 of the module doc: σ averaged per command, knots non-decreasing, ≤ 1, with
    σ = 0 at u = 0 and at the highest command where the rotor stood still."""
    cat = np.concatenate
    commands_all = cat([s.command_us for s in sweeps])
    if commands_all.min() < command_min_us or commands_all.max() > command_max_us:
        raise MeasuredDataError(
            f"{file}: commands {commands_all.min():g}-{commands_all.max():g} µs lie "
            f"outside the ESC command range {command_min_us:g}-{command_max_us:g} µs (set "
            f"--command-min/--command-max)")
    commands = np.unique(c)
    knots_u = [float(u) for u in command_to_throttle(commands, command_min_us, command_max_us)]
    knots_s = [float(np.mean(sigma_i[c == v])) for v in commands]
    stopped = ~cat([s.running for s in sweeps])
    lower = commands_all[stopped & (commands_all < commands.min())]
    prefix_u, prefix_s = [0.0], [0.0]
    if lower.size:
        u_stop = float(command_to_throttle(lower.max(), command_min_us, command_max_us))
        if u_stop > 0:
            prefix_u.append(u_stop)
            prefix_s.append(0.0)
    all_u = np.array(prefix_u + knots_u)
    all_s = np.array(prefix_s + knots_s)
    keep_knot = np.concatenate([[True], np.diff(all_u) > 0])
    all_u = all_u[keep_knot]
    all_s = np.clip(np.maximum.accumulate(all_s[keep_knot]), 0.0, 1.0)
    return ThrottleMap(all_u, all_s, file)


def _model_errors(pts: _Points, constant, table, motor, throttle_map, rho, k_sw,
                  u_i) -> dict:
    """The model's predictions at each used point and their relative errors: at the
    measured speed (constant coefficients and the table) and through the throttle map at
    the commanded throttle ``u_i``."""
    w, volts, thrust, current = pts.w, pts.volts, pts.thrust, pts.current
    at_speed = operating_at_speed(w, constant, motor, volts, rho, 0.0, k_sw)
    at_speed_table = operating_at_speed(w, table, motor, volts, rho, 0.0, k_sw)
    sig_cmd = throttle_map.voltage_fraction_at(u_i)
    at_cmd = operating_at_voltage_fraction(sig_cmd, constant, motor, volts, rho, 0.0, k_sw)
    return {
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
    }


def synthetic_sweep(motor: MotorConstants, propeller, supply_voltage_v: float,
                    commands_us, throttle_map: ThrottleMap,
                    air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
                    command_range_us: tuple[float, float] = (1000.0, 2000.0),
                    source: str = "synthetic", esc_switching_coeff: float = 0.0,
                    battery_resistance_ohm: float = 0.0, with_torque: bool = True,
                    with_voltage: bool = False) -> ThrustStandSweep:
    """A sweep generated by the model itself (for tests and demonstrations).

    Each command c gives u, σ = map(u), and the operating point at σ·U; the sweep holds
    the command, torque, thrust, speed and supply current of each. With
    ``battery_resistance_ohm`` R_b > 0 the supply sags, U = U_b − R_b·I_e (solved to
    rounding by fixed-point iteration), and the sweep records the per-point voltage (as
    it does with ``with_voltage``). ``command_range_us`` is the ESC command range (min,
    max) mapped to throttle 0..1 [µs], as ``command_min_us``, ``command_max_us`` of
    :func:`calibrate`.
    """
    command_min_us, command_max_us = command_range_us
    c = np.asarray(commands_us, dtype=float)
    sigma = throttle_map.voltage_fraction_at(command_to_throttle(c, command_min_us,
                                                                 command_max_us))
    volts = np.full(c.shape, float(supply_voltage_v))
    for _ in range(200):
        p = operating_at_voltage_fraction(sigma, propeller, motor, volts, air_density_kg_m3,
                                          0.0, esc_switching_coeff)
        new = supply_voltage_v - battery_resistance_ohm * np.asarray(p.current_a, float)
        if np.array_equal(new, volts):
            break
        volts = new
    stopped = np.asarray(p.speed_rad_s) <= 0
    current = np.where(stopped, 0.0, p.current_a)
    record_voltage = with_voltage or battery_resistance_ohm > 0
    return ThrustStandSweep(source, "synthetic", c,
                            np.asarray(p.torque_nm, float) if with_torque else None,
                            np.asarray(p.thrust_n, float), np.asarray(p.speed_rad_s, float),
                            current, volts.copy() if record_voltage else None,
                            np.arange(1, c.size + 1))
