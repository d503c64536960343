"""Virtual thrust stand: the table of a manufacturer's test report for one motor,
propeller, ESC and supply voltage (``copterlab bench``, ``docs/measured-data.md``).

For each throttle u the ESC feeds the motor U_e0 = σ(u)·U_b, with σ the ESC's throttle map
(the thesis's σ = u unless the ESC has a calibrated map). The rotor runs where
U_e0 = K_E·ω + (R_m + R_e)·I_m, I_m = M(ω)/K_T + I_m0 (eqs 3.12, 3.13); at u = 1 with the
linear map this is exactly ``physics.powertrain.full_throttle_speed``. The table gives the
speed, thrust, supply current I_e = (σ + k_sw)·I_m (eq 3.15 plus the ESC's switching loss
k_sw·U_b·I_m, 0 unless the ESC row has ``switching_loss_coeff``), electrical power U_b·I_e
and efficiency thrust [g] / power [W].

The propeller may use the thesis formula, the UIUC refit, the fitted static model or a
measured table (``copterlab.measured.measured_propeller``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from copterlab.catalog.schema import SCHEMAS
from copterlab.errors import CopterlabError
from copterlab.measured.operating import (
    SEA_LEVEL_AIR_DENSITY,
    MotorConstants,
    OperatingPoints,
    ThrottleMap,
    operating_at_speed,
    operating_at_voltage_fraction,
)
from copterlab.numbers import check_range
from copterlab.physics.constants import GRAVITY
from copterlab.units import GRAM, RPM

DEFAULT_THROTTLES = (0.5, 0.65, 0.75, 0.85, 1.0)
"""Throttle settings of a typical manufacturer's test report [-]."""


@dataclass(frozen=True, eq=False)
class BenchTable:
    """A virtual thrust-stand table (arrays of shape (k,), one entry per throttle).

    Attributes
    ----------
    motor, propeller, esc : str
        Labels of the components.
    propeller_model : str
        ``"formula"``, ``"refit"``, ``"measured"`` or ``"calibration"``.
    supply_voltage_v : float
        U_b [V].
    air_density_kg_m3 : float
        ρ [kg/m³].
    throttle : ndarray
        Throttle command u [-].
    points : OperatingPoints
        Voltage fraction σ, speed, thrust, torque, motor and supply current, power.
    """

    motor: str
    propeller: str
    esc: str
    propeller_model: str
    supply_voltage_v: float
    air_density_kg_m3: float
    throttle: np.ndarray
    points: OperatingPoints

    @property
    def speed_rpm(self) -> np.ndarray:
        """Speed [rpm]."""
        return np.atleast_1d(self.points.speed_rad_s) / RPM

    @property
    def thrust_g(self) -> np.ndarray:
        """Thrust in grams-force, T/g with the thesis's g = 9.81 m/s² [g]."""
        return np.atleast_1d(self.points.thrust_n) / GRAVITY / GRAM

    @property
    def efficiency_g_per_w(self) -> np.ndarray:
        """Thrust [g] per electrical power [W] (0 where no power flows)."""
        power = np.atleast_1d(self.points.power_w)
        safe = np.where(power > 0, power, 1.0)
        return np.where(power > 0, self.thrust_g / safe, 0.0)

    def to_dataframe(self):
        """One row per throttle: ``throttle, voltage_fraction, speed_rpm, thrust_n, thrust_g,
        torque_nm, motor_current_a, current_a, power_w, efficiency_g_per_w``."""
        import pandas as pd

        p = self.points
        return pd.DataFrame({
            "throttle": np.atleast_1d(self.throttle),
            "voltage_fraction": np.atleast_1d(p.voltage_fraction),
            "speed_rpm": self.speed_rpm,
            "thrust_n": np.atleast_1d(p.thrust_n),
            "thrust_g": self.thrust_g,
            "torque_nm": np.atleast_1d(p.torque_nm),
            "motor_current_a": np.atleast_1d(p.motor_current_a),
            "current_a": np.atleast_1d(p.current_a),
            "power_w": np.atleast_1d(p.power_w),
            "efficiency_g_per_w": self.efficiency_g_per_w,
        })

    def to_dict(self) -> dict:
        """JSON document ``{"points": [{"throttle", "speed_rpm", "thrust_n", "current_a",
        "power_w", "efficiency_g_per_w"}], ...}`` plus the conditions of the test."""
        frame = self.to_dataframe()
        keys = ["throttle", "speed_rpm", "thrust_n", "thrust_g", "current_a", "power_w",
                "efficiency_g_per_w", "voltage_fraction", "torque_nm", "motor_current_a"]
        return {
            "motor": self.motor, "propeller": self.propeller, "esc": self.esc,
            "propeller_model": self.propeller_model,
            "supply_voltage_v": self.supply_voltage_v,
            "air_density_kg_m3": self.air_density_kg_m3,
            "points": [{k: float(row[k]) for k in keys} for _, row in frame.iterrows()],
        }

    def write_json(self, path) -> Path:
        """Write :meth:`to_dict` as JSON atomically (temp file, then rename); a path that
        cannot be written raises :class:`~copterlab.errors.CopterlabError`."""
        from copterlab.io import write_json

        return write_json(path, self.to_dict())


MAX_SPEED_RAD_S = 1e6 * RPM
"""Fastest rotor speed a bench is asked for (the catalog's plausible N_max, 10⁶ rpm)."""


def _check(supply_voltage_v, air_density_kg_m3, esc_resistance_ohm):
    """The bench's inputs inside their plausible ranges (those of the catalog columns where
    there is one: battery voltage, ESC resistance; air density 0.01-10 kg/m³)."""
    voltage = SCHEMAS["batteries"].column("voltage_v").plausible
    resistance = SCHEMAS["escs"].column("resistance_ohm").plausible
    for label, v, ok, (low, high), unit in (
            ("supply voltage", supply_voltage_v, supply_voltage_v > 0, voltage, "V"),
            ("air density", air_density_kg_m3, air_density_kg_m3 > 0, (0.01, 10.0), "kg/m³"),
            ("ESC resistance", esc_resistance_ohm, esc_resistance_ohm >= 0, resistance,
             "ohm")):
        if not (np.isfinite(v) and ok):
            raise CopterlabError(f"bench: {label} {v!r} is out of range")
        check_range(v, f"bench: {label}", low, high, unit)


def bench(motor: MotorConstants, propeller, supply_voltage_v: float,
          throttle=DEFAULT_THROTTLES, esc_resistance_ohm: float = 0.0,
          throttle_map: ThrottleMap | None = None,
          air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY, esc: str = "ideal ESC",
          propeller_model: str | None = None,
          esc_switching_coeff: float = 0.0) -> BenchTable:
    """Predict a thrust-stand table at throttle settings.

    Parameters
    ----------
    motor : MotorConstants
    propeller : ConstantPropeller or MeasuredPropeller
    supply_voltage_v : float
        U_b [V].
    throttle : sequence of float
        Throttle commands u ∈ [0, 1] [-] (default 50, 65, 75, 85, 100 %).
    esc_resistance_ohm : float
        R_e [Ω] (0: an ideal ESC).
    throttle_map : ThrottleMap or None
        σ(u); None: the thesis's σ = u.
    air_density_kg_m3 : float
        ρ [kg/m³] (default ISA sea level 1.225).
    esc_switching_coeff : float
        k_sw [-]: supply current I_e = (σ + k_sw)·I_m (0: the thesis's eq 3.15).
    """
    _check(supply_voltage_v, air_density_kg_m3, esc_resistance_ohm)
    u = np.atleast_1d(np.asarray(throttle, dtype=float))
    if u.size == 0 or not np.all(np.isfinite(u)) or u.min() < 0 or u.max() > 1:
        raise CopterlabError(f"bench: throttle values must lie in [0, 1], got {u.tolist()}")
    tmap = throttle_map if throttle_map is not None else ThrottleMap.linear()
    sigma = np.asarray(tmap.voltage_fraction_at(u), float)
    points = operating_at_voltage_fraction(sigma, propeller, motor, supply_voltage_v,
                                           air_density_kg_m3, esc_resistance_ohm,
                                           esc_switching_coeff)
    return BenchTable(motor.name, propeller.name, esc, propeller_model or _model_of(propeller),
                      float(supply_voltage_v), float(air_density_kg_m3), u, points)


def bench_at_speeds(motor: MotorConstants, propeller, supply_voltage_v: float, speed_rad_s,
                    esc_resistance_ohm: float = 0.0, throttle_map: ThrottleMap | None = None,
                    air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY, esc: str = "ideal ESC",
                    propeller_model: str | None = None,
                    esc_switching_coeff: float = 0.0) -> BenchTable:
    """The same table at given rotor speeds (e.g. the speeds of a measured sweep).

    The throttle column is the command that gives the needed voltage fraction through the
    map (inverse, clamped to [0, 1]); a ``voltage_fraction`` above 1 means the speed is out
    of reach on this supply.
    """
    _check(supply_voltage_v, air_density_kg_m3, esc_resistance_ohm)
    w = np.atleast_1d(np.asarray(speed_rad_s, dtype=float))
    if w.size == 0 or not np.all(np.isfinite(w)) or w.min() < 0:
        raise CopterlabError("bench: speeds must be finite and >= 0")
    if w.max() > MAX_SPEED_RAD_S:
        raise CopterlabError(f"bench: speed {w.max() / RPM:g} rpm is outside the plausible "
                             f"range 0 to {MAX_SPEED_RAD_S / RPM:g} rpm")
    points = operating_at_speed(w, propeller, motor, supply_voltage_v, air_density_kg_m3,
                                esc_resistance_ohm, esc_switching_coeff)
    tmap = throttle_map if throttle_map is not None else ThrottleMap.linear()
    u = np.asarray(tmap.throttle_for(np.asarray(points.voltage_fraction)), float)
    return BenchTable(motor.name, propeller.name, esc, propeller_model or _model_of(propeller),
                      float(supply_voltage_v), float(air_density_kg_m3), u, points)


def _model_of(propeller) -> str:
    return "measured" if not propeller.is_constant else propeller.source


@dataclass(frozen=True)
class BenchSetup:
    """Components of a bench run taken from a catalog."""

    motor: MotorConstants
    propeller: object
    esc_resistance_ohm: float
    throttle_map: ThrottleMap | None
    esc: str
    propeller_model: str
    esc_switching_coeff: float = 0.0


def _label(row, kind: str, rid: int) -> str:
    name = row.get("name") if hasattr(row, "get") else None
    if isinstance(name, str) and name.strip():
        return f"{kind} {rid} ({name.strip()})"
    return f"{kind} {rid}"


def setup_from_catalog(catalog, motor_id: int, propeller_id: int, esc_id: int | None = None,
                       propeller_model: str = "auto", fallback: str = "fitted",
                       directory=None) -> BenchSetup:
    """Motor, propeller and ESC of a catalog for :func:`bench`.

    Parameters
    ----------
    catalog : Catalog
        From ``copterlab.catalog.load_catalog``.
    motor_id, propeller_id : int
        Catalog ids.
    esc_id : int or None
        ESC id (its resistance, and its throttle map if the folder has one); None: an ideal
        ESC (R_e = 0, σ = u).
    propeller_model : {"auto", "formula", "refit", "fitted", "measured"}
        ``auto``: the measured table of the propeller if the catalog folder has one
        (``measured_propellers.csv``), else ``fallback``.
    fallback : {"fitted", "formula", "refit"}
        Model of ``auto`` for a propeller without a table (default: the fitted static
        model, as the design commands' default mode).
    directory : path or None
        Catalog folder for the side files (default: ``catalog.source``).
    """
    from copterlab.measured.catalog_rows import read_throttle_maps
    from copterlab.measured.measured_propeller import propeller_model as make_model
    from copterlab.measured.measured_propeller import read_catalog_measured, table_series

    folder = directory if directory is not None else catalog.source
    for kind, table, rid in (("motor", catalog.motors, motor_id),
                             ("propeller", catalog.propellers, propeller_id)):
        if rid not in table.index:
            raise CopterlabError(f"catalog {catalog.source} has no {kind} with id {rid} "
                                 f"(ids {int(table.index.min())}-{int(table.index.max())})")
    mrow = catalog.motors.loc[motor_id]
    motor = MotorConstants.from_catalog_row(mrow, _label(mrow, "motor", motor_id))
    prow = catalog.propellers.loc[propeller_id]
    measured = read_catalog_measured(folder, catalog.propellers)
    model = make_model(float(prow["diameter_m"]), float(prow["pitch_m"]), int(prow["blades"]),
                       propeller_model, measured.get(int(propeller_id)), fallback,
                       name=_label(prow, "propeller", propeller_id),
                       series=table_series(catalog.propellers.loc[[propeller_id]])[0])
    if not model.is_constant:
        model = type(model)(_label(prow, "propeller", propeller_id), model.diameter_m,
                            model.pitch_m, model.blades, model.speed_rad_s, model.thrust_coeff,
                            model.torque_coeff, model.source)
    if esc_id is None:
        return BenchSetup(motor, model, 0.0, None, "ideal ESC", _model_of(model))
    if esc_id not in catalog.escs.index:
        raise CopterlabError(f"catalog {catalog.source} has no ESC with id {esc_id}")
    erow = catalog.escs.loc[esc_id]
    tmap = read_throttle_maps(folder, catalog.escs.index).get(int(esc_id))
    return BenchSetup(motor, model, float(erow["resistance_ohm"]), tmap,
                      _label(erow, "ESC", esc_id), _model_of(model), esc_switching(erow))


def esc_switching(row) -> float:
    """k_sw of a catalog ESC row (``switching_loss_coeff``; absent or empty: the documented
    default :data:`copterlab.catalog.schema.ESC_SWITCHING_DEFAULT`) [-]."""
    from copterlab.catalog.schema import ESC_SWITCHING_DEFAULT

    value = row.get("switching_loss_coeff") if hasattr(row, "get") else None
    try:
        value = float(value)
    except (TypeError, ValueError):
        return ESC_SWITCHING_DEFAULT
    return ESC_SWITCHING_DEFAULT if not np.isfinite(value) else value


def bench_catalog(catalog, motor_id: int, propeller_id: int, supply_voltage_v: float,
                  esc_id: int | None = None, throttle=DEFAULT_THROTTLES,
                  propeller_model: str = "auto", fallback: str = "fitted",
                  air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
                  speeds_rad_s=None, directory=None) -> BenchTable:
    """:func:`bench` (or :func:`bench_at_speeds` if ``speeds_rad_s`` is given) for catalog
    components; see :func:`setup_from_catalog` (``directory``: the catalog folder holding
    the side files, default ``catalog.source``)."""
    s = setup_from_catalog(catalog, motor_id, propeller_id, esc_id, propeller_model, fallback,
                           directory)
    if speeds_rad_s is not None:
        return bench_at_speeds(s.motor, s.propeller, supply_voltage_v, speeds_rad_s,
                               s.esc_resistance_ohm, s.throttle_map, air_density_kg_m3, s.esc,
                               s.propeller_model, s.esc_switching_coeff)
    return bench(s.motor, s.propeller, supply_voltage_v, throttle, s.esc_resistance_ohm,
                 s.throttle_map, air_density_kg_m3, s.esc, s.propeller_model,
                 s.esc_switching_coeff)


# --- the model against a measured sweep (``copterlab validate bench``) --------------------

VALIDATION_METRICS = ("thrust_at_command", "current_at_thrust", "speed_at_thrust")
"""Compared per point: thrust at the sweep's ESC command (through the ESC's throttle map),
supply current and rotor speed at the measured thrust."""


@dataclass(frozen=True, eq=False)
class BenchValidation:
    """A sweep against the model's prediction at the sweep's own supply voltages.

    Attributes
    ----------
    source : str
        Sweep file.
    motor, propeller, esc, propeller_model : str
        Labels.
    points : DataFrame
        One row per sweep row: ``line, command_us, supply_voltage_v, thrust_n, speed_rpm,
        current_a, excluded`` ("" when compared), the model's ``thrust_at_command_n``,
        ``speed_at_thrust_rpm``, ``current_at_thrust_a`` and the relative errors
        ``<metric>_error`` = model/measured − 1 (0 on excluded rows).
    """

    source: str
    motor: str
    propeller: str
    esc: str
    propeller_model: str
    points: object

    @property
    def used(self) -> np.ndarray:
        """Rows compared."""
        return self.points["excluded"].to_numpy() == ""

    def errors(self) -> dict[str, dict[str, float]]:
        """Per metric the median and 90th percentile of |model/measured − 1| and the median
        signed error (``bias``), over the compared points (fractions)."""
        run = self.points[self.used]
        out = {}
        for m in VALIDATION_METRICS:
            e = run[f"{m}_error"].to_numpy()
            out[m] = {"median": float(np.median(np.abs(e))),
                      "p90": float(np.percentile(np.abs(e), 90)),
                      "bias": float(np.median(e))}
        return out

    def to_dict(self) -> dict:
        """JSON document: labels, ``errors`` and the per-point table."""
        return {"source": self.source, "motor": self.motor, "propeller": self.propeller,
                "esc": self.esc, "propeller_model": self.propeller_model,
                "compared_points": int(self.used.sum()), "errors": self.errors(),
                "points": self.points.to_dict(orient="records")}


def speed_at_thrust(thrust_n, propeller, air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY):
    """Rotor speed at which the propeller model gives a thrust [rad/s].

    Constant C_T: ω = 2π·sqrt(T/(C_T·ρ·D⁴)) (eq 3.5 inverted); the fitted model's speed
    trend: its closed form (``physics.propeller.speed_for_thrust_trend``). A C_T(ω) table:
    the root of C_T(ω)·ρ·(ω/2π)²·D⁴ = T by bisection (to rounding) from that start.
    """
    from copterlab.physics import propeller as prop
    from copterlab.physics.propeller import TWO_PI

    t = np.asarray(thrust_n, dtype=float)
    d = propeller.diameter_m
    if getattr(propeller, "has_speed_trend", False):  # the fitted model's trend: closed form
        return np.asarray(prop.speed_for_thrust_trend(
            np.maximum(t, 0.0), propeller.thrust_coeff, air_density_kg_m3, d,
            *propeller.trend_speeds(), propeller.trend[0]), float)
    if propeller.is_constant:
        return TWO_PI * np.sqrt(np.maximum(t, 0.0) / (propeller.thrust_coeff * air_density_kg_m3
                                                        * d**4))
    ct_min = float(np.min(propeller.thrust_coeff))
    lo = np.zeros_like(t)
    hi = TWO_PI * np.sqrt(np.maximum(t, 0.0) / (ct_min * air_density_kg_m3 * d**4)) * 1.01
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        above = prop.thrust(propeller.thrust_coeff_at(mid), air_density_kg_m3, mid, d) >= t
        hi = np.where(above, mid, hi)
        lo = np.where(above, lo, mid)
        if np.all(hi - lo <= 1e-12 * np.maximum(hi, 1.0)):
            break
    return 0.5 * (lo + hi)


def validate_sweep(sweep, motor: MotorConstants, propeller, supply_voltage_v=None,
                   esc_resistance_ohm: float = 0.0, esc_switching_coeff: float = 0.0,
                   throttle_map: ThrottleMap | None = None,
                   air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
                   command_min_us: float = 1000.0, command_max_us: float = 2000.0,
                   esc: str = "ideal ESC", propeller_model: str | None = None
                   ) -> BenchValidation:
    """Compare a measured sweep with the model at the sweep's supply voltages.

    Per point (rotor turning, thrust and current > 0; other rows excluded with their
    reason): the thrust at the command (u = (c − c_min)/(c_max − c_min), σ = map(u), the
    operating point at σ·U), and the speed and supply current where the model's thrust
    equals the measured thrust, at that point's voltage U (the sweep's per-point voltage,
    else ``supply_voltage_v``).

    Raises
    ------
    CopterlabError
        No voltage, or fewer than one comparable point.
    """
    from copterlab.measured.operating import command_to_throttle

    _check(1.0, air_density_kg_m3, esc_resistance_ohm)
    if supply_voltage_v is not None and not (np.isfinite(supply_voltage_v)
                                             and supply_voltage_v > 0):
        raise CopterlabError(f"bench: supply voltage {supply_voltage_v!r} is out of range")
    if not (np.isfinite(esc_switching_coeff) and esc_switching_coeff >= 0):
        raise CopterlabError(f"bench: ESC switching coefficient {esc_switching_coeff!r} is "
                             f"out of range")
    if sweep.voltage_v is not None:
        volts = np.asarray(sweep.voltage_v, float)
    elif supply_voltage_v is None:
        raise CopterlabError(f"{sweep.source}: the sweep has no voltage column; give the "
                             f"supply voltage (--voltage)")
    else:
        volts = np.full(len(sweep), float(supply_voltage_v))
    reason = np.full(len(sweep), "", dtype=object)
    reason[sweep.current_a <= 0] = "current <= 0"
    reason[sweep.thrust_n <= 0] = "thrust <= 0"
    reason[~sweep.running] = "motor stopped"
    use = reason == ""
    if not use.any():
        raise CopterlabError(f"{sweep.source}: no point with the rotor turning and thrust and "
                             f"current > 0")
    tmap = throttle_map if throttle_map is not None else ThrottleMap.linear()
    c, t, w, i_e, u_b = (a[use] for a in (sweep.command_us, sweep.thrust_n, sweep.speed_rad_s,
                                           sweep.current_a, volts))
    sigma = tmap.voltage_fraction_at(np.clip(command_to_throttle(c, command_min_us,
                                                                 command_max_us), 0.0, 1.0))
    at_cmd = operating_at_voltage_fraction(sigma, propeller, motor, u_b, air_density_kg_m3,
                                           esc_resistance_ohm, esc_switching_coeff)
    w_t = speed_at_thrust(t, propeller, air_density_kg_m3)
    at_t = operating_at_speed(w_t, propeller, motor, u_b, air_density_kg_m3,
                              esc_resistance_ohm, esc_switching_coeff)
    import pandas as pd

    frame = pd.DataFrame({"line": sweep.lines, "command_us": sweep.command_us,
                          "supply_voltage_v": volts, "thrust_n": sweep.thrust_n,
                          "speed_rpm": sweep.speed_rpm, "current_a": sweep.current_a,
                          "excluded": reason})
    cols = {"thrust_at_command_n": at_cmd.thrust_n, "speed_at_thrust_rpm": w_t / RPM,
            "current_at_thrust_a": at_t.current_a,
            "voltage_fraction_at_thrust": at_t.voltage_fraction,
            "thrust_at_command_error": np.asarray(at_cmd.thrust_n) / t - 1.0,
            "current_at_thrust_error": np.asarray(at_t.current_a) / i_e - 1.0,
            "speed_at_thrust_error": w_t / w - 1.0}
    for key, values in cols.items():
        full = np.zeros(len(sweep))
        full[use] = values
        frame[key] = full
    return BenchValidation(sweep.source, motor.name, propeller.name, esc,
                           propeller_model or _model_of(propeller), frame)


def validate_sweep_catalog(sweep, catalog, motor_id: int, propeller_id: int,
                           esc_id: int | None = None, supply_voltage_v=None,
                           propeller_model: str = "auto", fallback: str = "fitted",
                           air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY,
                           command_min_us: float = 1000.0, command_max_us: float = 2000.0,
                           directory=None) -> BenchValidation:
    """:func:`validate_sweep` for catalog components (see :func:`setup_from_catalog`)."""
    s = setup_from_catalog(catalog, motor_id, propeller_id, esc_id, propeller_model, fallback,
                           directory)
    return validate_sweep(sweep, s.motor, s.propeller, supply_voltage_v, s.esc_resistance_ohm,
                          s.esc_switching_coeff, s.throttle_map, air_density_kg_m3,
                          command_min_us, command_max_us, s.esc, s.propeller_model)
