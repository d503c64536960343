"""Performance and feasibility of one component set, or of many at once (thesis ch. 3).

A *set* (or build) is a battery, an ESC, a motor and a propeller from a catalog plus the
number of rotors n. The model chain follows ``docs/design-model.md`` exactly (it is the
contract shared with the search of :mod:`copterlab.design.search`):

1. hover at T = m·g/n through propeller, motor, ESC and battery (eq 3.3, eq 3.4, eq 3.5,
   eq 3.12, eq 3.13, eq 3.14, eq 3.15, eq 3.16, eq 3.18),
2. full throttle σ = 1 (quadratic in the rotor speed), efficiency and maximum thrust,
3. payload, maximum pitch and maximum forward speed (eq 3.26, eq 3.27,
   eq 3.33),
4. maximum flight distance over the pitch grid 0, 0.01, …, θ_max rad,
5. fourteen feasibility checks in a canonical order (the thesis's eleven and three
   compatibility checks of real parts, :mod:`copterlab.design.compatibility`).

Every step is a small function of numpy arrays built from :mod:`copterlab.physics`, so the
same code evaluates one set (:func:`evaluate_build`) or a broadcast batch
(:func:`evaluate_sets`, :func:`evaluate_arrays`).

The propeller coefficients come from
:func:`copterlab.measured.measured_propeller.design_coefficients` (the option
``DesignOptions.propeller_coefficients``): constants (the thesis formula) take the closed
forms of eqs 3.5 and the full-throttle quadratic; a measured C_T(ω), C_M(ω) table takes the
exact roots of :mod:`copterlab.physics.coefficient_table`, evaluated element-wise by small
compiled loops (:mod:`copterlab.design._kernels`).
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from copterlab.design import _layout, _twins
from copterlab.design import compatibility as _compat
from copterlab.design._layout import Metric as _Metric
from copterlab.design.options import DesignOptions
from copterlab.errors import CatalogError, CopterlabError
from copterlab.measured.measured_propeller import PackedCoefficients, design_coefficients
from copterlab.numbers import MAX_ID
from copterlab.physics import airframe as _airframe
from copterlab.physics import battery as _battery
from copterlab.physics import drag as _drag
from copterlab.physics import esc as _esc
from copterlab.physics import motor as _motor
from copterlab.physics import performance as _performance
from copterlab.physics import propeller as _propeller
from copterlab.physics.powertrain import full_throttle_speed
from copterlab.units import DEG, INCH, MINUTE, RPM

# Columns of the catalog tables the model reads (SI units in the names).
PROPELLER_COLUMNS = ("diameter_m", "pitch_m", "blades", "mass_kg", "cost_usd")
MOTOR_COLUMNS = ("kv_rpm_per_v", "max_current_a", "no_load_current_a", "no_load_voltage_v",
                 "resistance_ohm", "mass_kg", "cost_usd", "max_speed_rpm")
ESC_COLUMNS = ("max_current_a", "resistance_ohm", "mass_kg", "cost_usd")
BATTERY_COLUMNS = ("capacity_mah", "resistance_ohm", "voltage_v", "max_discharge_c", "mass_kg",
                   "cost_usd")
LIMIT_COLUMNS = {
    "propeller": (),
    "motor": ("min_cells", "max_cells", "min_propeller_diameter_m", "max_propeller_diameter_m"),
    "esc": ("max_voltage_v",),
    "battery": ("cells",),
}
"""Optional limit columns of the compatibility checks (NaN or absent: no constraint)."""
OPTIONAL_COLUMNS = {**LIMIT_COLUMNS, "esc": LIMIT_COLUMNS["esc"] + ("switching_loss_coeff",)}
"""Every optional catalog column the chain reads when present: the limits, and the ESC
switching loss k_sw (:func:`esc_switching_column`; NaN or absent: its default)."""

CHECK_NAMES = _layout.CHECK_NAMES
"""Feasibility checks in their canonical order (the search counts a rejected set under the
first failing one; declared in :mod:`copterlab.design._layout`)."""

METRIC_NAMES = _layout.METRIC_NAMES
"""Metrics of a set, names as in the JSON output and the search results."""


# --------------------------------------------------------------------------------------
# Parameters of a batch of sets


@dataclass(frozen=True)
class PowertrainParameters:
    """Everything the model needs about a batch of sets, as SI arrays of one shape.

    Built by :meth:`from_tables`; every field is a float array of the batch shape (the
    rotor count too). Derived per-component quantities (C_T, C_M, K_E, airframe) are
    computed once here.

    Attributes
    ----------
    rotors : ndarray
        n [-].
    diameter_m, pitch_m, blades : ndarray
        Propeller D [m], H [m], B [-].
    thrust_coeff, torque_coeff : ndarray
        C_T, C_M of eq 3.3 and eq 3.5 [-] (thrust C_T·ρ·(ω/2π)²·D⁴). For a propeller with a
        measured table these are the table means, a speed-independent summary for
        reports only: the chain uses the table (:attr:`coefficient_row`), so
        ``replace_parameters(params, thrust_coeff=...)`` has no effect on those sets
        (replace :attr:`coefficients` instead).
    back_emf_constant_v_s_rad, torque_constant_nm_a : ndarray
        K_E [V·s/rad] and K_T [N·m/A] (eq 3.12; equal in SI).
    no_load_current_a, motor_resistance_ohm : ndarray
        I_m0 [A], R_m [Ω].
    motor_max_current_a, motor_max_speed_rad_s : ndarray
        I_mMAX [A], N_max [rad/s].
    esc_resistance_ohm, esc_max_current_a : ndarray
        R_e [Ω], I_eMAX [A].
    battery_voltage_v, battery_resistance_ohm, capacity_mah, max_discharge_c : ndarray
        U_b [V], R_b [Ω], C_b [mAh], K_b [1/h].
    battery_max_current_a : ndarray
        I_bmax = C_b·K_b/1000 [A].
    airframe_mass_kg, frontal_area_m2 : ndarray
        m_af [kg] (eq 3.6, eq 3.7, eq 3.8, eq 3.9), S [m²] (eq 3.10, eq 3.11).
    mass_kg : ndarray
        Take-off mass m without payload [kg] (program model or eq 3.19).
    cost_usd : ndarray
        n·(c_p + c_m + c_e) + c_b [USD].
    air_density_kg_m3 : float
        ρ (eq 3.2) [kg/m³].
    coefficients : PackedCoefficients or None
        The propeller coefficient tables the sets use (None: every set has the constants
        ``thrust_coeff``, ``torque_coeff`` of the formula).
    coefficient_row : ndarray of int64 or None
        Row of ``coefficients`` of each set (batch shape); a row with ``count`` 1 is a
        constant coefficient, more points are a table C_T(ω), C_M(ω) interpolated linearly
        in ω and clamped at its ends.
    battery_cells : ndarray or None
        Cells in series of the battery [-] (NaN or None: not given).
    motor_min_cells, motor_max_cells : ndarray or None
        Cell range the motor is rated for [-] (NaN or None: no limit).
    motor_min_propeller_diameter_m, motor_max_propeller_diameter_m : ndarray or None
        The motor's recommended propeller diameters [m] (NaN or None: no limit).
    esc_max_voltage_v : ndarray or None
        Highest battery voltage the ESC is rated for [V] (NaN or None: no limit).
    esc_switching_coeff : ndarray or float
        ESC switching loss k_sw [-]: I_e = (σ + k_sw)·I_m (``physics.esc``); the ESC
        column ``switching_loss_coeff`` in default mode (absent: 0), 0 in thesis mode.
    """

    rotors: np.ndarray
    diameter_m: np.ndarray
    pitch_m: np.ndarray
    blades: np.ndarray
    thrust_coeff: np.ndarray
    torque_coeff: np.ndarray
    back_emf_constant_v_s_rad: np.ndarray
    torque_constant_nm_a: np.ndarray
    no_load_current_a: np.ndarray
    motor_resistance_ohm: np.ndarray
    motor_max_current_a: np.ndarray
    motor_max_speed_rad_s: np.ndarray
    esc_resistance_ohm: np.ndarray
    esc_max_current_a: np.ndarray
    battery_voltage_v: np.ndarray
    battery_resistance_ohm: np.ndarray
    capacity_mah: np.ndarray
    max_discharge_c: np.ndarray
    battery_max_current_a: np.ndarray
    airframe_mass_kg: np.ndarray
    frontal_area_m2: np.ndarray
    mass_kg: np.ndarray
    cost_usd: np.ndarray
    air_density_kg_m3: float
    coefficients: PackedCoefficients | None = None
    coefficient_row: np.ndarray | None = None
    battery_cells: np.ndarray | None = None
    motor_min_cells: np.ndarray | None = None
    motor_max_cells: np.ndarray | None = None
    motor_min_propeller_diameter_m: np.ndarray | None = None
    motor_max_propeller_diameter_m: np.ndarray | None = None
    esc_max_voltage_v: np.ndarray | None = None
    esc_switching_coeff: np.ndarray | float = 0.0

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the batch."""
        return self.mass_kg.shape

    @property
    def table_sets(self) -> np.ndarray | None:
        """Boolean array (batch shape): the sets whose propeller has a measured table;
        None when no set has one (every step takes its closed form)."""
        if self.coefficients is None or self.coefficient_row is None:
            return None
        mask = self.coefficients.count[self.coefficient_row] > 1
        return mask if mask.any() else None

    @property
    def trend_sets(self) -> np.ndarray | None:
        """Boolean array (batch shape): the sets whose propeller has the fitted model's speed
        trend (``PackedCoefficients.trend``); None when no set has one."""
        c = self.coefficients
        if c is None or self.coefficient_row is None or c.trend is None:
            return None
        t = c.trend[self.coefficient_row]
        mask = ((t[..., 0] != 0.0) | (t[..., 1] != 0.0)) & (c.count[self.coefficient_row] <= 1)
        return mask if mask.any() else None

    @property
    def coefficient_source(self) -> np.ndarray:
        """Where each set's C_T, C_M come from (``"formula"``, ``"refit"``,
        ``"measured"``), batch shape."""
        if self.coefficients is None or self.coefficient_row is None:
            return np.full(self.shape, "formula")
        return self.coefficients.source[self.coefficient_row]

    @classmethod
    def from_tables(cls, propeller: Mapping, motor: Mapping, esc: Mapping, battery: Mapping,
                    rotors, options: DesignOptions,
                    coefficients: PackedCoefficients | None = None) -> PowertrainParameters:
        """Parameters from component columns that broadcast against each other.

        Parameters
        ----------
        propeller, motor, esc, battery : mapping of column name → scalar or array
            Catalog rows (a ``pandas.DataFrame`` or ``Series`` indexed by the column names
            of :data:`PROPELLER_COLUMNS`, :data:`MOTOR_COLUMNS`, :data:`ESC_COLUMNS`,
            :data:`BATTERY_COLUMNS`, or a dict of arrays).
        rotors : int or array
            n ≥ 3.
        options : DesignOptions
            Atmosphere, mass model and constants.
        coefficients : PackedCoefficients, optional
            The propellers' coefficients (:func:`propeller_coefficients` of the catalog);
            the propeller rows then need an ``id`` column, looked up in
            ``coefficients.ids``. Without it C_T and C_M are the formula's with
            ``options.propeller_constants`` (only allowed for
            ``options.propeller_coefficients == "formula"``).
        """
        p = _columns(propeller, PROPELLER_COLUMNS, "propellers")
        m = _columns(motor, MOTOR_COLUMNS, "motors")
        e = _columns(esc, ESC_COLUMNS, "escs")
        b = _columns(battery, BATTERY_COLUMNS, "batteries")
        m.update(_optional_columns(motor, LIMIT_COLUMNS["motor"]))
        e.update(_optional_columns(esc, LIMIT_COLUMNS["esc"]))
        b.update(_optional_columns(battery, LIMIT_COLUMNS["battery"]))
        ksw = esc_switching_column(esc, e["resistance_ohm"].shape, options)
        n = np.asarray(rotors, dtype=float)
        arrays = np.broadcast_arrays(n, *p.values(), *m.values(), *e.values(), *b.values(),
                                     ksw)
        n = arrays[0]
        ksw = np.array(arrays[-1], dtype=float)
        split = iter(arrays[1:-1])
        p = {k: next(split) for k in p}
        m = {k: next(split) for k in m}
        e = {k: next(split) for k in e}
        b = {k: next(split) for k in b}

        ac = options.airframe_constants
        row = None
        if coefficients is None:
            if options.propeller_coefficients != "formula":
                raise CopterlabError(
                    f"propeller coefficients {options.propeller_coefficients!r} need the "
                    f"catalog's tables: pass coefficients=propeller_coefficients(catalog, "
                    f"options)")
            pc = options.propeller_constants
            thrust_coeff = _propeller.thrust_coefficient(p["diameter_m"], p["pitch_m"],
                                                         p["blades"], pc)
            torque_coeff = _propeller.torque_coefficient(p["diameter_m"], p["pitch_m"],
                                                         p["blades"], pc)
            for symbol, coeff in (("C_T", thrust_coeff), ("C_M", torque_coeff)):
                _check_coefficient(symbol, np.asarray(coeff, dtype=float), p, propeller)
        else:
            row = _coefficient_rows(coefficients, propeller, n.shape)
            thrust_coeff, torque_coeff = (a[row] for a in _table_means(coefficients))
        ke = _motor.back_emf_constant(m["kv_rpm_per_v"], m["no_load_current_a"],
                                      m["no_load_voltage_v"], m["resistance_ohm"])
        kt = _motor.torque_constant(ke, options.torque_constant_factor)
        if options.frame == "generated":  # the parametric frame (docs/airframe.md)
            from copterlab.airframe import generated_airframe_mass

            frame = generated_airframe_mass(p["diameter_m"], n)
        else:
            frame = _airframe.airframe_mass(p["diameter_m"], n, ac)
        area = _airframe.frontal_area(p["diameter_m"], n)
        mass = _airframe.total_mass(frame, b["mass_kg"], p["mass_kg"], m["mass_kg"], e["mass_kg"],
                                    n, battery_in_factor=options.battery_in_factor,
                                    mass_factor=ac.mass_factor)
        cost = n * (p["cost_usd"] + m["cost_usd"] + e["cost_usd"]) + b["cost_usd"]
        return cls(
            rotors=n,
            diameter_m=p["diameter_m"],
            pitch_m=p["pitch_m"],
            blades=p["blades"],
            thrust_coeff=np.asarray(thrust_coeff, dtype=float),
            torque_coeff=np.asarray(torque_coeff, dtype=float),
            back_emf_constant_v_s_rad=np.asarray(ke, dtype=float),
            torque_constant_nm_a=np.asarray(kt, dtype=float),
            no_load_current_a=m["no_load_current_a"],
            motor_resistance_ohm=m["resistance_ohm"],
            motor_max_current_a=m["max_current_a"],
            motor_max_speed_rad_s=m["max_speed_rpm"] * RPM,
            esc_resistance_ohm=e["resistance_ohm"],
            esc_max_current_a=e["max_current_a"],
            battery_voltage_v=b["voltage_v"],
            battery_resistance_ohm=b["resistance_ohm"],
            capacity_mah=b["capacity_mah"],
            max_discharge_c=b["max_discharge_c"],
            battery_max_current_a=np.asarray(
                _battery.max_battery_current(b["capacity_mah"], b["max_discharge_c"]), dtype=float),
            airframe_mass_kg=np.asarray(frame, dtype=float),
            frontal_area_m2=np.asarray(area, dtype=float),
            mass_kg=np.asarray(mass, dtype=float),
            cost_usd=np.asarray(cost, dtype=float),
            air_density_kg_m3=options.air_density_kg_m3,
            coefficients=coefficients,
            coefficient_row=row,
            battery_cells=b["cells"],
            motor_min_cells=m["min_cells"],
            motor_max_cells=m["max_cells"],
            motor_min_propeller_diameter_m=m["min_propeller_diameter_m"],
            motor_max_propeller_diameter_m=m["max_propeller_diameter_m"],
            esc_max_voltage_v=e["max_voltage_v"],
            esc_switching_coeff=ksw,
        )


def _coefficient_rows(coefficients: PackedCoefficients, propeller: Mapping, shape) -> np.ndarray:
    """Row of ``coefficients`` for each set (batch ``shape``), from the propeller ids."""
    try:
        ids = np.asarray(propeller["id"])
    except (KeyError, IndexError):
        raise CopterlabError("propeller rows need an 'id' column to look up their "
                             "coefficients") from None
    ids = np.broadcast_to(ids, shape)
    known = np.asarray(coefficients.ids)
    order = np.argsort(known, kind="stable")
    pos = np.searchsorted(known[order], ids.ravel())
    pos = np.minimum(pos, known.size - 1)
    found = known[order][pos] == ids.ravel()
    if not found.all():
        missing = int(ids.ravel()[np.argmin(found)])
        raise CopterlabError(f"propeller id {missing} has no coefficients in the tables given")
    return order[pos].reshape(shape)


def _table_points(coefficients: PackedCoefficients) -> np.ndarray:
    """Mask (n, k_max) of the valid points of each packed row (the first ``count[j]``)."""
    c = coefficients
    return np.arange(c.thrust_coeff.shape[1])[None, :] < c.count[:, None]


def _table_means(coefficients: PackedCoefficients) -> tuple[np.ndarray, np.ndarray]:
    """Per row: the constant C_T, C_M (count 1) or the mean over the table points [-]."""
    c = coefficients
    valid = _table_points(c)
    out = []
    for table in (c.thrust_coeff, c.torque_coeff):
        mean = np.where(valid, table, 0.0).sum(axis=1) / np.maximum(c.count, 1)
        out.append(np.where(c.count <= 1, table[:, 0], mean))
    return out[0], out[1]


def propeller_coefficients(catalog, options: DesignOptions, propeller_ids=None
                           ) -> PackedCoefficients:
    """The propeller coefficients of a catalog under ``options``, checked.

    :func:`copterlab.measured.measured_propeller.design_coefficients` (the one place that
    turns ``options.propeller_coefficients`` into constants or measured tables), plus the
    rule that every C_T and C_M is finite and > 0 (else every metric is NaN).

    Parameters
    ----------
    catalog : Catalog
    options : DesignOptions
    propeller_ids : sequence of int, optional
        Propellers to pack, in this order (default: the whole table).

    Raises
    ------
    CopterlabError
        A propeller without a measured table under ``"measured"`` (naming its id), or a
        coefficient ≤ 0 (naming the propeller id, D, H, B, and the measured table's
        source and speed where the value comes from one).
    """
    c = design_coefficients(catalog, options, propeller_ids)
    valid = _table_points(c)
    for symbol, table in (("C_T", c.thrust_coeff), ("C_M", c.torque_coeff)):
        k = _first_non_positive(table, valid)
        if k is None:
            continue
        j, q = k
        pid = int(c.ids[j])
        row = catalog.propellers.loc[pid]
        if isinstance(row, type(catalog.propellers)):  # repeated ids: the first row
            row = row.iloc[0]
        measured = None
        if c.count[j] > 1:
            table_source = getattr(catalog.measured_propellers.get(pid), "source", "")
            measured = (float(c.speed_rad_s[j, q]), table_source)
        raise _non_positive_error(f"propeller id {pid}", row["diameter_m"], row["pitch_m"],
                                  row["blades"], symbol, table[j, q], measured)
    return c


def _first_non_positive(values: np.ndarray, mask: np.ndarray | None = None):
    """Index of the first value (where ``mask``) that is not finite and > 0, else None."""
    bad = ~(np.isfinite(values) & (values > 0))
    if mask is not None:
        bad &= mask
    if not bad.any():
        return None
    return np.unravel_index(int(np.argmax(bad)), bad.shape) if bad.ndim else ()


def _non_positive_error(which: str, diameter_m, pitch_m, blades, symbol: str, value,
                        measured: tuple[float, str] | None = None) -> CopterlabError:
    """The error for a propeller coefficient ≤ 0 or not finite (eq 3.3, eq 3.4, eq 3.5: every metric
    would be NaN). ``measured``: (table speed [rad/s], table source) when the value is a
    point of a measured table, None for the propeller constants."""
    if measured is None:
        where = f"the propeller constants give {symbol} = {float(value):.4g}"
        check = "check zero_lift_angle_rad and the other propeller constants"
    else:
        speed, source = measured
        where = (f"its measured table{f' ({source})' if source else ''} gives {symbol} = "
                 f"{float(value):.4g} at {speed / RPM:,.0f} rpm")
        check = "check the measured table"
    return CopterlabError(
        f"{which} (D = {float(diameter_m):g} m, H = {float(pitch_m):g} m, "
        f"B = {float(blades):g}): {where}; it must be > 0 (eq 3.3, eq 3.5; {check})")


def _check_coefficient(symbol: str, coeff: np.ndarray, p: dict, propeller: Mapping) -> None:
    """C_T and C_M of the propeller constants must be finite and > 0 (eq 3.3, eq 3.5)."""
    k = _first_non_positive(coeff)
    if k is None:
        return
    try:
        ids = np.broadcast_to(np.asarray(propeller["id"]), coeff.shape)
        which = f"propeller id {int(ids[k])}"
    except (KeyError, IndexError, TypeError, ValueError):
        which = "a propeller"
    raise _non_positive_error(which, p["diameter_m"][k], p["pitch_m"][k], p["blades"][k],
                              symbol, coeff[k])


def _optional_columns(table: Mapping, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Optional limit columns as float arrays; NaN (no constraint) where absent."""
    out = {}
    for name in names:
        try:
            column = table[name]
        except (KeyError, IndexError):
            column = np.nan
        out[name] = np.asarray(column, dtype=float)
    return out
def esc_switching_column(esc: Mapping, shape, options: DesignOptions) -> np.ndarray:
    """k_sw [-] of ESC rows: the optional column ``switching_loss_coeff`` (absent or empty:
    :data:`copterlab.catalog.schema.ESC_SWITCHING_DEFAULT`); 0 in thesis mode (the thesis's
    lossless switching, bit for bit)."""
    from copterlab.catalog.schema import ESC_SWITCHING_DEFAULT

    if options.thesis_mode:
        return np.zeros(shape)
    try:
        column = np.asarray(esc["switching_loss_coeff"], dtype=float)
    except (KeyError, IndexError, TypeError, ValueError):
        return np.full(shape, ESC_SWITCHING_DEFAULT)
    return np.where(np.isnan(column), ESC_SWITCHING_DEFAULT, column)


def _columns(table: Mapping, names: tuple[str, ...], table_name: str) -> dict[str, np.ndarray]:
    out = {}
    for name in names:
        try:
            column = table[name]
        except (KeyError, IndexError):
            raise CatalogError(f"{table_name} table: missing column {name!r}") from None
        out[name] = np.asarray(column, dtype=float)
    return out


# --------------------------------------------------------------------------------------
# The chain, as small array functions


@dataclass(frozen=True)
class OperatingPoint:
    """The powertrain of every rotor at one steady thrust (arrays of the batch shape).

    Attributes
    ----------
    thrust_n : ndarray
        Thrust per rotor T [N].
    speed_rad_s : ndarray
        Rotor speed ω [rad/s] (eq 3.5 inverted).
    torque_nm : ndarray
        Shaft torque M [N·m].
    motor_current_a, motor_voltage_v : ndarray
        I_m [A], U_m [V] (eq 3.12).
    throttle : ndarray
        σ = U_e0/U_b [-] (eq 3.13, eq 3.14).
    esc_current_a : ndarray
        I_e = σ·I_m [A] (eq 3.15).
    battery_current_a : ndarray
        I_b = n·I_e + I_other [A] (eq 3.16).
    endurance_s : ndarray
        Time to the minimum charge at that current [s] (eq 3.18).
    thrust_coeff, torque_coeff : ndarray
        C_T and C_M at that speed [-] (the constants, or the measured table's values).
    """

    thrust_n: np.ndarray
    speed_rad_s: np.ndarray
    torque_nm: np.ndarray
    motor_current_a: np.ndarray
    motor_voltage_v: np.ndarray
    throttle: np.ndarray
    esc_current_a: np.ndarray
    battery_current_a: np.ndarray
    endurance_s: np.ndarray
    thrust_coeff: np.ndarray
    torque_coeff: np.ndarray


def _table_elements(params: PowertrainParameters, shape, mask, *arrays):
    """The table sets of a broadcast ``shape``: flat index, table rows and ``arrays``
    (broadcast to ``shape``) at those sets, as contiguous 1-D arrays."""
    full = np.broadcast_to(mask, shape)
    where = np.flatnonzero(full)
    rows = np.broadcast_to(params.coefficient_row, shape).ravel()[where]
    return where, rows, [np.ascontiguousarray(np.broadcast_to(a, shape).ravel()[where],
                                              dtype=float) for a in arrays]


def _trend_elements(params: PowertrainParameters, shape, mask, *arrays):
    """The speed-trend sets of a broadcast ``shape``: flat index, their
    :class:`~copterlab.design._kernels.PropTrend` (element arrays, computed as the search
    computes it per propeller) and ``arrays`` at those sets, as contiguous 1-D arrays."""
    from copterlab.design._kernels import propeller_trend

    where, rows, (d, ct, cm, *rest) = _table_elements(
        params, shape, mask, params.diameter_m, params.thrust_coeff, params.torque_coeff,
        *arrays)
    return (where, propeller_trend(params.coefficients.trend[rows], d, ct, cm,
                                   params.air_density_kg_m3), d, rest)


def _put(base, shape, where, values) -> np.ndarray:
    """``base`` broadcast to ``shape`` with the flat positions ``where`` set to ``values``."""
    out = np.array(np.broadcast_to(base, shape), dtype=float)
    out.reshape(-1)[where] = values
    return out


def coefficients_at(params: PowertrainParameters, speed_rad_s) -> tuple[np.ndarray, np.ndarray]:
    """C_T and C_M [-] of every set at rotor speeds broadcasting against the batch: the
    constants, C0 times the speed trend's factor (the fitted model), or the measured table
    interpolated linearly in ω (clamped at its ends)."""
    mask = params.table_sets
    trend = params.trend_sets
    if trend is not None:
        from copterlab.design._kernels import trend_coefficient_arrays

        shape = np.broadcast_shapes(np.shape(speed_rad_s), params.shape)
        where, elements, _, (speed,) = _trend_elements(params, shape, trend, speed_rad_s)
        ct, cm = trend_coefficient_arrays(speed, elements)
        if mask is None:
            base = (params.thrust_coeff, params.torque_coeff)
        else:
            base = _table_coefficients_at(params, speed_rad_s, mask)
        return _put(base[0], shape, where, ct), _put(base[1], shape, where, cm)
    if mask is None:
        shape = np.broadcast_shapes(np.shape(speed_rad_s), params.shape)
        return (np.broadcast_to(params.thrust_coeff, shape),
                np.broadcast_to(params.torque_coeff, shape))
    return _table_coefficients_at(params, speed_rad_s, mask)


def _table_coefficients_at(params: PowertrainParameters, speed_rad_s, mask):
    """:func:`coefficients_at` with measured tables at the sets ``mask``."""
    from copterlab.design._kernels import table_values

    c = params.coefficients
    shape = np.broadcast_shapes(np.shape(speed_rad_s), params.shape)
    where, rows, (speed,) = _table_elements(params, shape, mask, speed_rad_s)
    return tuple(_put(base, shape, where, table_values(speed, rows, c.count, c.speed_rad_s,
                                                       table))
                 for base, table in ((params.thrust_coeff, c.thrust_coeff),
                                     (params.torque_coeff, c.torque_coeff)))


def operating_point(params: PowertrainParameters, thrust_n, options: DesignOptions
                    ) -> OperatingPoint:
    """The hover chain of step 1 at a thrust per rotor (eq 3.5, eq 3.12, eq 3.13,
    eq 3.14, eq 3.15, eq 3.16, eq 3.18).

    Parameters
    ----------
    params : PowertrainParameters
        The batch.
    thrust_n : float or array
        Thrust per rotor [N], broadcasting against the batch.
    options : DesignOptions
        I_other and BMCF.
    """
    p = params
    rho = p.air_density_kg_m3
    # the design model's forms with per-component constants (as the search computes them)
    speed = _twins.speed_for_thrust_factor(
        thrust_n, _twins.speed_per_root_thrust(p.thrust_coeff, rho, p.diameter_m))
    torque = _twins.torque_for_thrust_factor(
        thrust_n, _twins.torque_per_thrust(p.thrust_coeff, p.torque_coeff, p.diameter_m))
    mask = p.table_sets
    if mask is not None:
        # tabulated C_T(ω): the first root of T = C_T(ω)·ρ·n²·D⁴, then M = C_M(ω)·ρ·n²·D⁵
        from copterlab.design._kernels import table_speeds_for_thrust

        c = p.coefficients
        where, rows, (thrust, d) = _table_elements(p, speed.shape, mask, thrust_n, p.diameter_m)
        w = table_speeds_for_thrust(thrust, rho, d, rows, c.count, c.speed_rad_s,
                                    c.thrust_coeff)
        speed = _put(speed, speed.shape, where, w)
        thrust_coeff, torque_coeff = coefficients_at(p, speed)
        torque = _put(torque, speed.shape, where,
                      _propeller.torque(torque_coeff.reshape(-1)[where], rho, w, d))
    trend = p.trend_sets
    if trend is not None:
        # the fitted model's speed trend: the closed-form root of T = C_T0·(ω/ω0)^a·ρ·n²·D⁴
        from copterlab.design._kernels import trend_rotor_arrays

        speed = np.array(speed, dtype=float)
        torque = np.array(np.broadcast_to(torque, speed.shape), dtype=float)
        where, elements, d, (thrust,) = _trend_elements(p, speed.shape, trend, thrust_n)
        w, m = trend_rotor_arrays(thrust, rho, elements, d)
        speed = _put(speed, speed.shape, where, w)
        torque = _put(torque, speed.shape, where, m)
    if mask is None or trend is not None:
        thrust_coeff, torque_coeff = coefficients_at(p, speed)
    # the electric chain of the search kernel (eq 3.12, eq 3.13, eq 3.14, eq 3.15, eq 3.16;
    # I_e = (σ + k_sw)·I_m with the ESC's switching loss, k_sw = 0 in thesis mode),
    # element-wise over the batch
    from copterlab.design._kernels import electric_chain_arrays

    shape = speed.shape
    flat = [np.ascontiguousarray(np.broadcast_to(a, shape), dtype=float).ravel() for a in (
        speed, torque, p.back_emf_constant_v_s_rad,
        _twins.inverse_torque_constant(p.torque_constant_nm_a), p.no_load_current_a,
        p.motor_resistance_ohm, p.esc_resistance_ohm, p.esc_switching_coeff,
        _twins.inverse_battery_voltage(p.battery_voltage_v))]
    rotors = np.ascontiguousarray(np.broadcast_to(p.rotors, shape), dtype=float).ravel()
    current, voltage, sigma, esc_current, battery_current = electric_chain_arrays(
        flat[0], flat[1], tuple(flat[2:6]), tuple(flat[6:8]), flat[8], rotors,
        float(options.other_current_a)).reshape((5, *shape))
    endurance = _battery.endurance(p.capacity_mah, battery_current, options.min_charge_fraction)
    return OperatingPoint(
        thrust_n=np.broadcast_to(np.asarray(thrust_n, dtype=float), speed.shape),
        speed_rad_s=speed, torque_nm=torque, motor_current_a=current, motor_voltage_v=voltage,
        throttle=sigma, esc_current_a=esc_current, battery_current_a=battery_current,
        endurance_s=endurance, thrust_coeff=thrust_coeff, torque_coeff=torque_coeff)


@dataclass(frozen=True)
class FullThrottle:
    """The powertrain at σ = 1 (step 2; arrays of the batch shape).

    Attributes
    ----------
    speed_rad_s : ndarray
        ω_f, positive root of U_b = U_m + I_m·R_e [rad/s].
    torque_nm : ndarray
        M(ω_f) [N·m].
    motor_current_a : ndarray
        I_mf [A] (the ESC draws I_ef = (1 + k_sw)·I_mf; I_mf in thesis mode).
    battery_current_a : ndarray
        I_bf = n·I_ef + I_other [A].
    efficiency : ndarray
        η = n·M·ω/(U_b·I_bf) [-] (a fraction).
    thrust_n : ndarray
        T_max per rotor [N].
    thrust_coeff, torque_coeff : ndarray
        C_T and C_M at ω_f [-].
    """

    speed_rad_s: np.ndarray
    torque_nm: np.ndarray
    motor_current_a: np.ndarray
    battery_current_a: np.ndarray
    efficiency: np.ndarray
    thrust_n: np.ndarray
    thrust_coeff: np.ndarray
    torque_coeff: np.ndarray


def full_throttle(params: PowertrainParameters, options: DesignOptions) -> FullThrottle:
    """The full-throttle chain of step 2 (the closed-form root for constant coefficients,
    the exact table root with C_M(ω) for a measured propeller)."""
    p = params
    rho = p.air_density_kg_m3
    speed = full_throttle_speed(p.battery_voltage_v, p.torque_coeff, rho, p.diameter_m,
                                p.back_emf_constant_v_s_rad, p.torque_constant_nm_a,
                                p.no_load_current_a, p.motor_resistance_ohm,
                                p.esc_resistance_ohm)
    mask = p.table_sets
    if mask is not None:
        from copterlab.design._kernels import table_full_throttle_speeds

        c = p.coefficients
        where, rows, args = _table_elements(
            p, speed.shape, mask, p.battery_voltage_v, p.diameter_m,
            p.back_emf_constant_v_s_rad, p.torque_constant_nm_a, p.no_load_current_a,
            p.motor_resistance_ohm, p.esc_resistance_ohm)
        ub, d, ke, kt, im0, rm, re = args
        w = table_full_throttle_speeds(ub, rho, d, ke, kt, im0, rm, re, rows, c.count,
                                       c.speed_rad_s, c.torque_coeff)
        speed = _put(speed, speed.shape, where, w)
    trend = p.trend_sets
    if trend is not None:
        # the fitted model's speed trend: Newton steps from the constant-coefficient root
        from copterlab.design._kernels import trend_full_throttle_arrays

        speed = np.array(speed, dtype=float)
        where, elements, d, args = _trend_elements(
            p, speed.shape, trend, p.battery_voltage_v, p.esc_resistance_ohm,
            p.back_emf_constant_v_s_rad, p.torque_constant_nm_a, p.no_load_current_a,
            p.motor_resistance_ohm)
        ub, re, ke, kt, im0, rm = args
        w = trend_full_throttle_arrays(ub, re, rho, elements, d, ke, kt, im0, rm)[0]
        speed = _put(speed, speed.shape, where, w)
    thrust_coeff, torque_coeff = coefficients_at(p, speed)
    torque = _propeller.torque(torque_coeff, rho, speed, p.diameter_m)
    current = _motor.motor_current(torque, p.torque_constant_nm_a, p.no_load_current_a)
    # at σ = 1 the ESC draws I_e = (1 + k_sw)·I_m (I_m exactly in thesis mode, k_sw = 0)
    esc_current = _esc.esc_input_current_with_switching(1.0, current, p.esc_switching_coeff)
    battery_current = _battery.battery_current(esc_current, p.rotors, options.other_current_a)
    power_in = p.battery_voltage_v * battery_current
    shaft = p.rotors * torque * speed
    efficiency = np.divide(shaft, power_in, out=np.zeros_like(shaft), where=power_in > 0)
    thrust = _propeller.thrust(thrust_coeff, rho, speed, p.diameter_m)
    return FullThrottle(speed_rad_s=speed, torque_nm=torque, motor_current_a=current,
                        battery_current_a=battery_current, efficiency=efficiency,
                        thrust_n=thrust, thrust_coeff=thrust_coeff, torque_coeff=torque_coeff)


@dataclass(frozen=True)
class Manoeuvre:
    """Payload, maximum pitch and maximum speed of step 3 (arrays of the batch shape).

    Attributes
    ----------
    lift_ratio : ndarray
        n·T_max/(m·g) [-].
    payload_kg : ndarray
        n·T_max/g − m where the lift ratio exceeds 1, else 0 [kg] (eq 3.26).
    max_pitch_rad : ndarray
        θ_max = acos(1/lift_ratio), else 0 [rad].
    max_speed_m_s : ndarray
        V(θ_max) of eq 3.33, else 0 [m/s].
    """

    lift_ratio: np.ndarray
    payload_kg: np.ndarray
    max_pitch_rad: np.ndarray
    max_speed_m_s: np.ndarray


def manoeuvre(params: PowertrainParameters, max_thrust_n, options: DesignOptions) -> Manoeuvre:
    """Payload, θ_max and V_max from the maximum thrust per rotor (eq 3.26, eq 3.27,
    eq 3.33)."""
    p = params
    g = options.gravity_m_s2
    ratio = _performance.lift_ratio(max_thrust_n, p.rotors, p.mass_kg, g)
    payload = _performance.payload_mass(max_thrust_n, p.rotors, p.mass_kg, g)
    from copterlab.design._kernels import max_pitch_arrays  # numba: imported on first use

    ratio_values = np.asarray(ratio, dtype=float)
    pitch = max_pitch_arrays(ratio_values.reshape(-1)).reshape(ratio_values.shape)
    dc = options.drag_constants
    speed = _drag.forward_speed_at_max_pitch(ratio, p.mass_kg, p.air_density_kg_m3,
                                             p.frontal_area_m2, g, dc.level, dc.tilted)
    return Manoeuvre(lift_ratio=ratio, payload_kg=payload, max_pitch_rad=pitch,
                     max_speed_m_s=speed)


def _speed(params: PowertrainParameters, pitch_rad, options: DesignOptions):
    dc = options.drag_constants
    return _drag.forward_speed(pitch_rad, params.mass_kg, params.air_density_kg_m3,
                               params.frontal_area_m2, options.gravity_m_s2, dc.level, dc.tilted)


def pitch_grid_count(max_pitch_rad, step_rad):
    """Index K of the last grid angle K·step ≤ θ_max (step 4), robust to rounding [-].

    K = floor(θ_max/step + 1e-12), decreased while K·step > θ_max.
    """
    theta = np.asarray(max_pitch_rad, dtype=float)
    count = np.floor(theta / step_rad + 1e-12).astype(np.int64)
    while True:
        over = count * step_rad > theta
        if not np.any(over):
            return count
        count = np.where(over, count - 1, count)


@dataclass(frozen=True)
class Distance:
    """The flight-distance search of step 4 (arrays of the batch shape).

    Attributes
    ----------
    max_distance_m : ndarray
        Z_max = max over the grid of V(θ)·t(θ) [m].
    pitch_rad : ndarray
        θ_Z, the first grid angle attaining Z_max [rad].
    speed_rad_s, esc_current_a, battery_current_a : ndarray
        Rotor speed [rad/s], ESC input current [A] and battery current [A] at θ_Z.
    """

    max_distance_m: np.ndarray
    pitch_rad: np.ndarray
    speed_rad_s: np.ndarray
    esc_current_a: np.ndarray
    battery_current_a: np.ndarray


def distance_at_pitch(params: PowertrainParameters, pitch_rad, options: DesignOptions):
    """Flight distance Z(θ) = V(θ)·t(θ) of step 4 at a pitch, with its operating point.

    Returns
    -------
    (ndarray, OperatingPoint)
        Z [m] and the powertrain at thrust m·g/(n·cosθ) per rotor.
    """
    p = params
    thrust = p.mass_kg * options.gravity_m_s2 / (p.rotors * np.cos(pitch_rad))
    point = operating_point(params, thrust, options)
    return _speed(params, pitch_rad, options) * point.endurance_s, point


def distance_search(params: PowertrainParameters, max_pitch_rad, options: DesignOptions
                    ) -> Distance:
    """Best flight distance over θ_k = k·step, k = 0 … K (step 4); the first maximum wins."""
    step = options.pitch_step_rad
    count = pitch_grid_count(max_pitch_rad, step)
    best, point = distance_at_pitch(params, np.zeros(params.shape), options)
    best = np.array(best, dtype=float)
    best_k = np.zeros(params.shape, dtype=np.int64)
    speed = np.array(point.speed_rad_s, dtype=float)
    esc_current = np.array(point.esc_current_a, dtype=float)
    battery_current = np.array(point.battery_current_a, dtype=float)
    for k in range(1, int(count.max(initial=0)) + 1):
        active = count >= k
        theta = np.where(active, k * step, 0.0)
        z, point = distance_at_pitch(params, theta, options)
        better = active & (z > best)
        best = np.where(better, z, best)
        best_k = np.where(better, k, best_k)
        speed = np.where(better, point.speed_rad_s, speed)
        esc_current = np.where(better, point.esc_current_a, esc_current)
        battery_current = np.where(better, point.battery_current_a, battery_current)
    return Distance(max_distance_m=best, pitch_rad=best_k * step, speed_rad_s=speed,
                    esc_current_a=esc_current, battery_current_a=battery_current)


# --------------------------------------------------------------------------------------
# The batch result


@dataclass(frozen=True)
class BuildArrays:
    """Metrics and checks of a batch of sets (every field an array of the batch shape).

    ``checks`` maps each name of :data:`CHECK_NAMES` to ``(value, limit, passed)`` arrays in
    SI units. ``feasible`` honours the mode of ``options``. Metrics are the computed values
    for every set, feasible or not (the search's ranking convention of zero metrics and
    infinite mass and cost for infeasible sets is applied by :meth:`ranking_metrics`).
    """

    params: PowertrainParameters
    options: DesignOptions
    hover: OperatingPoint
    full: FullThrottle
    manoeuvre: Manoeuvre
    distance: Distance
    checks: dict = field(repr=False)
    feasible: np.ndarray

    def metrics(self) -> dict[str, np.ndarray]:
        """The metrics of :data:`METRIC_NAMES` as arrays (computed values), by the search
        kernel's own metric function (``_kernels._set_metrics``, run here on arrays)."""
        from copterlab.design._kernels import _set_metrics, _SetState

        h, f, m, d, p = self.hover, self.full, self.manoeuvre, self.distance, self.params
        state = _SetState(
            n=p.rotors, ub=p.battery_voltage_v, w_h=h.speed_rad_s, m_h=h.torque_nm,
            sig_h=h.throttle, ib_h=h.battery_current_a, w_f=f.speed_rad_s, m_f=f.torque_nm,
            ib_f=f.battery_current_a, t_max=f.thrust_n, payload=m.payload_kg,
            theta_max=m.max_pitch_rad, v_max=m.max_speed_m_s, z_max=d.max_distance_m,
            theta_z=d.pitch_rad, t_hover_min=h.endurance_s / MINUTE, mass=p.mass_kg,
            cost=p.cost_usd)
        metric: dict = {}
        _set_metrics.py_func(metric, state)
        return {name: metric[_Metric[name.upper()]] for name in METRIC_NAMES}

    def ranking_metrics(self) -> dict[str, np.ndarray]:
        """Metrics with the thesis's convention for infeasible sets (Table 5): every metric
        0, mass and cost +inf."""
        out = {}
        for name, value in self.metrics().items():
            bad = np.inf if name in ("mass_kg", "cost_usd") else 0.0
            out[name] = np.where(self.feasible, value, bad)
        return out

    def first_failed_check(self) -> np.ndarray:
        """Index into :data:`CHECK_NAMES` of the first failing check, −1 if feasible."""
        first = np.full(self.feasible.shape, -1, dtype=np.int64)
        for index in reversed(range(len(CHECK_NAMES))):
            name = CHECK_NAMES[index]
            if name == "cannot_hover" and self.options.thesis_mode:
                continue
            first = np.where(~self.checks[name][2], index, first)
        return first

    def to_dataframe(self):
        """One row per set (flattened), the metrics and ``feasible``."""
        import pandas as pd

        data = {name: np.ravel(value) for name, value in self.metrics().items()}
        data["feasible"] = np.ravel(self.feasible)
        return pd.DataFrame(data)


def _check_table(params: PowertrainParameters, hover: OperatingPoint, full: FullThrottle,
                 man: Manoeuvre, dist: Distance, options: DesignOptions) -> dict:
    p = params
    n_max, e_max, b_max = p.motor_max_speed_rad_s, p.esc_max_current_a, p.battery_max_current_a
    margin_limit = options.esc_current_margin * p.motor_max_current_a
    cells, lo_cells, hi_cells = (p.battery_cells, p.motor_min_cells, p.motor_max_cells)
    lo_d, hi_d = p.motor_min_propeller_diameter_m, p.motor_max_propeller_diameter_m
    nan = np.nan
    table = {
        "esc_motor_current_margin": (p.esc_max_current_a, margin_limit,
                                     p.esc_max_current_a >= margin_limit),
        "battery_esc_voltage": (p.battery_voltage_v,
                                nan if p.esc_max_voltage_v is None else p.esc_max_voltage_v,
                                _compat.battery_esc_voltage_ok(p.battery_voltage_v,
                                                               p.esc_max_voltage_v)),
        "battery_motor_cells": (nan if cells is None else cells,
                                _compat.cells_limit(cells, lo_cells, hi_cells),
                                _compat.battery_motor_cells_ok(cells, lo_cells, hi_cells)),
        "propeller_motor_size": (p.diameter_m, _compat.size_limit(p.diameter_m, lo_d, hi_d),
                                 _compat.propeller_motor_size_ok(p.diameter_m, lo_d, hi_d)),
        # the "set" checks (eqs 3.43, 3.44, 3.45 in hover and at full throttle): the search
        # kernel's own declared function, run here on arrays
        **_set_check_table(params, hover, full, n_max, e_max, b_max),
        "cannot_hover": (man.lift_ratio, np.ones_like(man.lift_ratio), man.lift_ratio > 1.0),
        # eq 3.43
        "distance_speed": (dist.speed_rad_s, n_max, dist.speed_rad_s <= n_max),
        # eq 3.44
        "distance_esc_current": (dist.esc_current_a, e_max, dist.esc_current_a <= e_max),
        # eq 3.45
        "distance_battery_current": (dist.battery_current_a, b_max,
                                     dist.battery_current_a <= b_max),
    }
    return {name: tuple(np.broadcast_to(np.asarray(x), p.shape) for x in table[name])
            for name in CHECK_NAMES}


def _set_check_table(p, hover, full, n_max, e_max, b_max) -> dict:
    """name: (value, limit, passed) of the "set" checks, by ``_kernels._set_check_values``."""
    from copterlab.design._kernels import _CheckState, _set_check_values

    st = _CheckState(w_h=hover.speed_rad_s, ie_h=hover.esc_current_a,
                     ib_h=hover.battery_current_a, sig_h=hover.throttle, w_f=full.speed_rad_s,
                     im_f=full.motor_current_a, ib_f=full.battery_current_a, d=p.diameter_m,
                     wmax=n_max, iemax=e_max, ibmax=b_max)
    return {name: (value, limit, value <= limit) for name, (value, limit) in
            zip(_layout.SET_CHECK_NAMES, _set_check_values.py_func(st), strict=True)}


def evaluate_arrays(params: PowertrainParameters, options: DesignOptions) -> BuildArrays:
    """The whole model of ``docs/design-model.md`` on a batch of sets.

    Parameters
    ----------
    params : PowertrainParameters
        The batch (see :meth:`PowertrainParameters.from_tables`).
    options : DesignOptions
        Mode, mass model, atmosphere and constants (the mass model and atmosphere must be
        those ``params`` was built with).

    Returns
    -------
    BuildArrays
    """
    g = options.gravity_m_s2
    hover = operating_point(
        params, _twins.hover_thrust(params.mass_kg,
                                       _twins.hover_thrust_per_mass(g, params.rotors)),
        options)
    full = full_throttle(params, options)
    man = manoeuvre(params, full.thrust_n, options)
    dist = distance_search(params, man.max_pitch_rad, options)
    checks = _check_table(params, hover, full, man, dist, options)
    feasible = np.ones(params.shape, dtype=bool)
    for name in CHECK_NAMES:
        if name == "cannot_hover" and options.thesis_mode:
            continue
        feasible = feasible & checks[name][2]
    result = BuildArrays(params=params, options=options, hover=hover, full=full,
                         manoeuvre=man, distance=dist, checks=checks, feasible=feasible)
    _check_finite(result)
    return result


def _check_finite(arrays: BuildArrays) -> None:
    """No NaN or infinity may reach a result (ARCHITECTURE.md): a last guard behind the
    input rules (catalog validation, option sign rules, C_T, C_M > 0)."""
    for name, values in arrays.metrics().items():
        bad = ~np.isfinite(np.asarray(values, dtype=float))
        if name == "cost_usd":
            bad &= ~np.isnan(values)  # NaN: a part's price is unknown (catalog.toml)
        if bad.any():
            raise CopterlabError(
                f"metric {name} is not finite for {int(bad.sum())} of {bad.size} set(s) "
                f"(first at batch index {np.unravel_index(int(np.argmax(bad)), bad.shape)}); "
                f"the inputs are outside the model's range")


# --------------------------------------------------------------------------------------
# Catalog look-ups


_TABLES = {"battery": "batteries", "esc": "escs", "motor": "motors", "propeller": "propellers"}


def _check_options(options) -> DesignOptions:
    if not isinstance(options, DesignOptions):
        raise CopterlabError(f"options must be DesignOptions, got {type(options).__name__}")
    return options


def integer_array(value, message: str) -> np.ndarray:
    """``value`` (int or array of ints; whole floats accepted) as an int64 array.

    Parameters
    ----------
    value : int, float or array_like
        Integers, or floats that are whole numbers of magnitude at most 2^53.
    message : str
        The start of the error message (``"battery id must be an integer"``).

    Raises
    ------
    CopterlabError
        ``"<message>, got <value>"`` for booleans, text, NaN, fractions, numbers beyond
        int64 or 2^53.
    """
    try:
        values = np.asarray(value)
    except (OverflowError, ValueError):
        raise CopterlabError(f"{message}, got {value!r}") from None
    if values.dtype != bool and np.issubdtype(values.dtype, np.integer):
        if values.dtype.kind == "u" and values.size and values.max() > np.iinfo(np.int64).max:
            raise CopterlabError(f"{message}, got {value!r} (out of range)")
        return values.astype(np.int64)
    if (values.dtype != bool and np.issubdtype(values.dtype, np.floating)
            and np.all(np.isfinite(values)) and np.all(values == np.round(values))
            and np.all(np.abs(values) <= 2.0**53)):
        return values.astype(np.int64)
    raise CopterlabError(f"{message}, got {value!r}")


MAX_ROTORS = 32
"""Most rotors of a build (docs/design-model.md): well above the largest multicopters built
(octo-quad, 16-18 rotors) and far below where the counts overflow."""


def check_rotors(rotors) -> np.ndarray:
    """Numbers of rotors as an int64 array; CopterlabError unless whole and >= 3."""
    message = f"number of rotors must be an integer from 3 to {MAX_ROTORS}"
    values = integer_array(rotors, message)
    if np.any(values < 3) or np.any(values > MAX_ROTORS):
        raise CopterlabError(f"{message}, got {rotors!r}")
    return values


def component_rows(catalog, kind: str, ids) -> dict[str, np.ndarray]:
    """The model's columns of catalog rows, shaped like ``ids``.

    Parameters
    ----------
    catalog : Catalog
    kind : {"battery", "esc", "motor", "propeller"}
    ids : int or array of int
        Catalog ids.

    Returns
    -------
    dict of str to ndarray
        Every column of :data:`PROPELLER_COLUMNS` (etc.) as float64, plus ``"id"`` (int64).

    Raises
    ------
    CopterlabError
        An id that is not an integer or not in the table (named with the table).
    """
    table_name = _TABLES[kind]
    table = catalog.core(table_name)
    if isinstance(ids, numbers.Integral) and not isinstance(ids, bool) and ids > MAX_ID:
        raise CopterlabError(f"{kind} id {ids} is out of range (ids are 1 to 2^53 = "
                             f"{MAX_ID})")  # before int64 could wrap it
    values = integer_array(ids, f"{kind} id must be an integer")
    flat = values.ravel()
    bad = flat[flat > MAX_ID]
    if bad.size:
        raise CopterlabError(f"{kind} id {bad[0]} is out of range (ids are 1 to 2^53 = "
                             f"{MAX_ID})")
    missing = sorted(set(flat.tolist()) - set(table.ids.tolist()))
    if missing:
        shown = ", ".join(str(i) for i in missing[:5])
        raise CopterlabError(
            f"{kind} id {shown} is not in the {table_name} table of the catalog "
            f"{getattr(catalog, 'source', '')!s} (ids {table.ids.min()}-{table.ids.max()})")
    columns = {
        "propeller": PROPELLER_COLUMNS, "motor": MOTOR_COLUMNS, "esc": ESC_COLUMNS,
        "battery": BATTERY_COLUMNS}[kind]
    out = {}
    for name in columns:
        if name not in table.columns:
            raise CatalogError(f"{table_name} table of {catalog.source}: missing column {name!r}")
        out[name] = table.floats(name)[table.positions(flat)].reshape(values.shape)
    for name in OPTIONAL_COLUMNS[kind]:  # absent: the default of the consumer
        if name in table.columns:
            out[name] = table.floats(name)[table.positions(flat)].reshape(values.shape)
    out["id"] = values
    return out


_check_rotors = check_rotors  # former private names, kept for existing callers
_rows = component_rows


def evaluate_sets(catalog, battery, esc, motor, propeller, rotors,
                  options: DesignOptions | None = None) -> BuildArrays:
    """Evaluate sets given by catalog ids that broadcast against each other.

    Parameters
    ----------
    catalog : Catalog
        Component tables indexed by 1-based id.
    battery, esc, motor, propeller : int or array of int
        Catalog ids.
    rotors : int or array of int
        n ≥ 3.
    options : DesignOptions, optional
        Defaults to ``DesignOptions()``.

    Raises
    ------
    CopterlabError
        An id not in its table (the message names the table and the id), n < 3.
    """
    options = _check_options(options if options is not None else DesignOptions())
    n = _check_rotors(rotors)
    prop_rows = _rows(catalog, "propeller", propeller)
    params = PowertrainParameters.from_tables(
        prop_rows, _rows(catalog, "motor", motor),
        _rows(catalog, "esc", esc), _rows(catalog, "battery", battery), n, options,
        coefficients=_set_coefficients(catalog, options, prop_rows["id"]))
    return evaluate_arrays(params, options)


def _set_coefficients(catalog, options: DesignOptions, propeller_ids) -> PackedCoefficients:
    """:func:`propeller_coefficients` of the distinct propellers of a batch."""
    distinct = np.unique(np.asarray(propeller_ids, dtype=np.int64))
    return propeller_coefficients(catalog, options, distinct.tolist())


# --------------------------------------------------------------------------------------
# One build


@dataclass(frozen=True)
class FailedCheck:
    """A feasibility check that a set fails.

    Attributes
    ----------
    name : str
        One of :data:`CHECK_NAMES`.
    message : str
        Readable sentence with the numbers and units, e.g.
        ``"hover motor speed 41,200 rpm > motor limit 40,800 rpm"``.
    value, limit : float
        The compared numbers in ``unit``.
    unit : str
        Unit of ``value`` and ``limit`` in the message ("rpm", "A" or "-").
    """

    name: str
    message: str
    value: float
    limit: float
    unit: str


@dataclass(frozen=True)
class BuildPerformance:
    """Performance and feasibility of one set (see ``docs/design-model.md``).

    Metrics are the computed values whether or not the set is feasible.

    Attributes
    ----------
    rotors, battery, esc, motor, propeller : int
        The set (1-based catalog ids).
    feasible : bool
        All checks pass (``cannot_hover`` only in default mode).
    failed_checks : tuple of FailedCheck
        Every failing check, canonical order.
    hover_endurance_min : float
        Hover endurance t_hover [min].
    hover_speed_rpm : float
        Rotor speed at hover [rpm].
    hover_torque_nm : float
        Shaft torque at hover [N·m].
    hover_current_a : float
        Battery current at hover I_b [A].
    hover_throttle : float
        σ at hover [-].
    hover_motor_current_a, hover_esc_current_a : float
        I_m and I_e at hover [A].
    full_throttle_speed_rpm : float
        Rotor speed at full throttle [rpm].
    full_throttle_current_a : float
        Battery current at full throttle [A].
    full_throttle_motor_current_a : float
        Motor (= ESC) current at full throttle [A].
    efficiency : float
        Powertrain efficiency at full throttle [-] (fraction).
    max_thrust_per_rotor_n : float
        T_max [N].
    lift_ratio : float
        n·T_max/(m·g) [-].
    payload_kg : float
        Maximum payload [kg].
    max_pitch_rad : float
        θ_max [rad].
    max_speed_m_s : float
        V_max [m/s].
    max_distance_m : float
        Z_max [m].
    max_distance_pitch_rad : float
        θ_Z [rad].
    mass_kg : float
        Take-off mass without payload [kg].
    airframe_mass_kg : float
        m_af [kg].
    frontal_area_m2 : float
        S [m²].
    cost_usd : float
        n·(c_p + c_m + c_e) + c_b [USD].
    air_density_kg_m3 : float
        ρ [kg/m³].
    propeller_coefficients : str
        Where the propeller's C_T, C_M came from: ``"formula"`` (eq 3.3, eq 3.4, eq 3.5 with the
        options' constants), ``"refit"`` (the same with the UIUC refit constants) or
        ``"measured"`` (its measured table C_T(ω), C_M(ω)).
    hover_thrust_coeff, hover_torque_coeff : float
        C_T and C_M at the hover speed [-].
    options : DesignOptions
        The options used.
    """

    rotors: int
    battery: int
    esc: int
    motor: int
    propeller: int
    feasible: bool
    failed_checks: tuple[FailedCheck, ...]
    hover_endurance_min: float
    hover_speed_rpm: float
    hover_torque_nm: float
    hover_current_a: float
    hover_throttle: float
    hover_motor_current_a: float
    hover_esc_current_a: float
    full_throttle_speed_rpm: float
    full_throttle_current_a: float
    full_throttle_motor_current_a: float
    efficiency: float
    max_thrust_per_rotor_n: float
    lift_ratio: float
    payload_kg: float
    max_pitch_rad: float
    max_speed_m_s: float
    max_distance_m: float
    max_distance_pitch_rad: float
    mass_kg: float
    airframe_mass_kg: float
    frontal_area_m2: float
    cost_usd: float
    air_density_kg_m3: float
    propeller_coefficients: str
    hover_thrust_coeff: float
    hover_torque_coeff: float
    options: DesignOptions = field(repr=False)
    more_metrics: dict = field(default_factory=dict)
    """Metrics of :data:`METRIC_NAMES` without a field of their own (a metric added to the
    declared layout, docs/contributing.md); :meth:`metrics_dict` lists them in order."""

    @property
    def set(self) -> dict[str, int]:
        """The set as a dict of rotors and ids."""
        return {"rotors": self.rotors, "battery": self.battery, "esc": self.esc,
                "motor": self.motor, "propeller": self.propeller}

    @property
    def max_pitch_deg(self) -> float:
        """θ_max [deg]."""
        return self.max_pitch_rad / DEG

    def metrics_dict(self) -> dict[str, float]:
        """The metrics of :data:`METRIC_NAMES` (units in the names; efficiency a fraction)."""
        return {name: float(self.more_metrics[name] if name in self.more_metrics
                            else getattr(self, name)) for name in METRIC_NAMES}

    def details_dict(self) -> dict[str, float | str]:
        """Intermediate values beyond the metrics, and the propeller coefficient source."""
        out: dict[str, float | str] = {name: float(getattr(self, name)) for name in (
            "hover_motor_current_a", "hover_esc_current_a", "full_throttle_motor_current_a",
            "lift_ratio", "airframe_mass_kg", "frontal_area_m2", "air_density_kg_m3",
            "hover_thrust_coeff", "hover_torque_coeff")}
        out["propeller_coefficients"] = self.propeller_coefficients
        return out

    def to_dict(self) -> dict:
        """JSON-ready: ``{"set", "feasible", "failed_checks", "metrics", "details",
        "options"}`` (failed checks as their messages)."""
        o = self.options
        return {
            "set": self.set,
            "feasible": bool(self.feasible),
            "failed_checks": [c.message for c in self.failed_checks],
            "failed_check_names": [c.name for c in self.failed_checks],
            "metrics": {k: (None if k == "cost_usd" and v != v else v)  # null: unknown
                        for k, v in self.metrics_dict().items()},
            "details": self.details_dict(),
            "options": {
                "mode": o.mode, "mass_model": o.mass_model, "altitude_m": o.altitude_m,
                "temperature_c": o.temperature_c, "min_charge_fraction": o.min_charge_fraction,
                "other_current_a": o.other_current_a, "gravity_m_s2": o.gravity_m_s2,
                "pitch_step_rad": o.pitch_step_rad,
                "esc_current_margin": o.esc_current_margin,
                "propeller_coefficients": o.propeller_coefficients,
                "propeller_fallback": o.propeller_fallback,
            },
        }

    def to_dataframe(self):
        """One-row ``pandas.DataFrame``: the set, ``feasible``, the failed check names and
        every metric."""
        import pandas as pd

        row = dict(self.set)
        row["feasible"] = bool(self.feasible)
        row["failed_checks"] = ";".join(c.name for c in self.failed_checks)
        row.update(self.metrics_dict())
        row.update(self.details_dict())
        return pd.DataFrame([row])


def _pair(value: float, limit: float, decimals: int, thousands: bool = False) -> tuple[str, str]:
    """Format a value and a limit so that they read differently when they differ."""
    sep = "," if thousands else ""
    for d in range(decimals, decimals + 7):
        a, b = f"{value:{sep}.{d}f}", f"{limit:{sep}.{d}f}"
        if a != b or value == limit:
            return a, b
    return a, b


_WORDED_CHECKS = frozenset(
    f"{phase}_{what}" for phase in ("hover", "full_throttle", "distance")
    for what in ("speed", "esc_current", "battery_current"))
"""The checks of eqs 3.43, 3.44, 3.45 that :func:`_failed_check` words by their phase (the
pair and lift checks have their own wording)."""


def _failed_check(name: str, value: float, limit: float, arrays: BuildArrays) -> FailedCheck:
    p, o = arrays.params, arrays.options
    where = {"hover": "hover", "full_throttle": "full-throttle",
             "distance": f"at the distance-optimal pitch {_one(arrays.distance.pitch_rad):.2f} "
                         "rad,"}
    if name == "esc_motor_current_margin":
        v, lim = _pair(value, limit, 1)
        message = (f"ESC max current {v} A < {o.esc_current_margin:g} × motor max current "
                   f"{_one(p.motor_max_current_a):g} A = {lim} A")
        return FailedCheck(name, message, value, limit, "A")
    if name == "battery_esc_voltage":
        message = (f"battery voltage {value:g} V > ESC maximum {limit:g} V")
        return FailedCheck(name, message, value, limit, "V")
    if name == "battery_motor_cells":
        low = _one(p.motor_min_cells)
        high = _one(p.motor_max_cells)
        rated = (f"{low:g}-{high:g}S" if np.isfinite(low) and np.isfinite(high) else
                 f"at least {low:g}S" if np.isfinite(low) else f"at most {high:g}S")
        message = f"battery {value:g}S outside the motor's rated {rated}"
        return FailedCheck(name, message, value, limit, "cells")
    if name == "propeller_motor_size":
        low = _one(p.motor_min_propeller_diameter_m) / INCH
        high = _one(p.motor_max_propeller_diameter_m) / INCH
        rated = (f"{low:.1f}-{high:.1f} in" if np.isfinite(low) and np.isfinite(high) else
                 f"at least {low:.1f} in" if np.isfinite(low) else f"up to {high:.1f} in")
        message = (f"propeller diameter {value / INCH:.1f} in outside the motor's "
                   f"recommended {rated}")
        return FailedCheck(name, message, value, limit, "m")
    if name == "cannot_hover":
        lift = _one(p.rotors) * _one(arrays.full.thrust_n)
        weight = _one(p.mass_kg) * o.gravity_m_s2
        a, b = _pair(lift, weight, 2)
        message = (f"cannot hover: full-throttle lift {a} N <= weight {b} N "
                   f"(lift ratio {value:.3f})")
        return FailedCheck(name, message, value, limit, "-")
    if name not in _WORDED_CHECKS:  # a check added to _layout.CHECKS: value and limit in SI
        message = f"{name.replace('_', ' ')}: {value:.6g} > limit {limit:.6g}"
        return FailedCheck(name, message, value, limit, "SI")
    if name.endswith("_speed"):
        phase = name[: -len("_speed")]
        value_rpm, limit_rpm = value / RPM, limit / RPM
        v, lim = _pair(value_rpm, limit_rpm, 0, thousands=True)
        message = f"{where[phase]} motor speed {v} rpm > motor limit {lim} rpm"
        return FailedCheck(name, message, value_rpm, limit_rpm, "rpm")
    v, lim = _pair(value, limit, 1)
    if name.endswith("_esc_current"):
        phase = name[: -len("_esc_current")]
        what = "motor current" if phase == "full_throttle" else "ESC input current"
        message = f"{where[phase]} {what} {v} A > ESC limit {lim} A"
    else:
        phase = name[: -len("_battery_current")]
        message = (f"{where[phase]} battery current {v} A > battery limit {lim} A "
                   f"({_one(p.capacity_mah):g} mAh × {_one(p.max_discharge_c):g} C)")
    return FailedCheck(name, message, value, limit, "A")


def _one(value) -> float:
    return float(np.asarray(value).reshape(-1)[0])


def _build_from_arrays(arrays: BuildArrays, ids: dict[str, int]) -> BuildPerformance:
    o, p = arrays.options, arrays.params
    failed = []
    for name in CHECK_NAMES:
        if name == "cannot_hover" and o.thesis_mode:
            continue
        value, limit, passed = (_one(x) for x in arrays.checks[name])
        if not passed:
            failed.append(_failed_check(name, value, limit, arrays))
    metrics = {name: _one(v) for name, v in arrays.metrics().items()}
    fields = {f.name for f in dataclasses.fields(BuildPerformance)}
    more = {name: metrics.pop(name) for name in list(metrics) if name not in fields}
    return BuildPerformance(
        **ids,
        feasible=bool(_one(arrays.feasible)),
        failed_checks=tuple(failed),
        hover_motor_current_a=_one(arrays.hover.motor_current_a),
        hover_esc_current_a=_one(arrays.hover.esc_current_a),
        full_throttle_motor_current_a=_one(arrays.full.motor_current_a),
        lift_ratio=_one(arrays.manoeuvre.lift_ratio),
        airframe_mass_kg=_one(p.airframe_mass_kg),
        frontal_area_m2=_one(p.frontal_area_m2),
        air_density_kg_m3=float(p.air_density_kg_m3),
        propeller_coefficients=str(np.asarray(p.coefficient_source).reshape(-1)[0]),
        hover_thrust_coeff=_one(arrays.hover.thrust_coeff),
        hover_torque_coeff=_one(arrays.hover.torque_coeff),
        options=o,
        more_metrics=more,
        **metrics,
    )


def _scalar_id(kind: str, value) -> int:
    message = f"{kind} must be an integer"
    if not isinstance(value, numbers.Real):
        raise CopterlabError(f"{message}, got {value!r}")
    if kind.endswith(" id") and isinstance(value, numbers.Integral) and value > MAX_ID:
        raise CopterlabError(f"{kind} {value} is out of range (ids are 1 to 2^53 = "
                             f"{MAX_ID})")  # before int64 could wrap it
    values = integer_array(value, message)
    if values.ndim != 0:
        raise CopterlabError(f"{message}, got {value!r}")
    return int(values)


def evaluate_build(catalog, battery: int, esc: int, motor: int, propeller: int, rotors: int,
                   options: DesignOptions | None = None) -> BuildPerformance:
    """Performance and feasibility of one set (battery i, ESC j, motor k, propeller r, n).

    Parameters
    ----------
    catalog : Catalog
        Component tables indexed by 1-based id (:func:`copterlab.catalog.load_catalog`).
    battery, esc, motor, propeller : int
        Catalog ids.
    rotors : int
        Number of rotors n ≥ 3.
    options : DesignOptions, optional
        Defaults to ``DesignOptions()`` (default mode, program mass model, Table 1 air).

    Returns
    -------
    BuildPerformance

    Raises
    ------
    CopterlabError
        Unknown id (names the table and the id), n < 3, bad options.
    """
    ids = {"rotors": _scalar_id("number of rotors", rotors),
           "battery": _scalar_id("battery id", battery), "esc": _scalar_id("esc id", esc),
           "motor": _scalar_id("motor id", motor),
           "propeller": _scalar_id("propeller id", propeller)}
    arrays = evaluate_sets(catalog, ids["battery"], ids["esc"], ids["motor"], ids["propeller"],
                           ids["rotors"], options)
    return _build_from_arrays(arrays, ids)


def build_parameters(catalog, battery: int, esc: int, motor: int, propeller: int, rotors: int,
                     options: DesignOptions) -> PowertrainParameters:
    """:class:`PowertrainParameters` of one set (0-d arrays), e.g. to vary it in curves."""
    n = _check_rotors(_scalar_id("number of rotors", rotors))
    prop_rows = _rows(catalog, "propeller", _scalar_id("propeller id", propeller))
    return PowertrainParameters.from_tables(
        prop_rows,
        _rows(catalog, "motor", _scalar_id("motor id", motor)),
        _rows(catalog, "esc", _scalar_id("esc id", esc)),
        _rows(catalog, "battery", _scalar_id("battery id", battery)), n, options,
        coefficients=_set_coefficients(catalog, options, prop_rows["id"]))


def replace_parameters(params: PowertrainParameters, **changes) -> PowertrainParameters:
    """A copy of ``params`` with some fields replaced, as given.

    Nothing is broadcast or recomputed: give each new value the batch shape (``mass_kg``
    defines :attr:`PowertrainParameters.shape`), and replace derived fields (e.g.
    ``mass_kg`` after a change of component masses) yourself. Sets with a measured
    propeller table ignore ``thrust_coeff``/``torque_coeff`` (summaries; the chain uses the
    table, see :class:`PowertrainParameters`)."""
    return dataclasses.replace(params, **changes)
