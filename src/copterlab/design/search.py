"""The component search of the thesis (spec "The search"), streaming over any catalog.

Every (battery, ESC, motor, propeller) set of a catalog is evaluated for each requested
rotor count with the model of ``docs/design-model.md`` (the numba kernel of
:mod:`copterlab.design._kernels` calls the same :mod:`copterlab.physics` functions as
:mod:`copterlab.design.evaluate`). The work is cut into chunks of (battery, ESC) blocks, so
memory stays bounded whatever the catalog size; a progress callback runs after every chunk
and a ``KeyboardInterrupt`` (Ctrl-C, or raised by the callback) stops the search cleanly
with the results of the chunks done (``complete=False``).

Per rotor count the result holds the set counts (total, feasible, rejected by the first
failing check), the best set for each of the 13 objectives, the best set by the decision
criterion P (eq 3.46), the Pareto front over chosen objectives, and optionally the top k
sets by an objective; every feasible set can be streamed to a Parquet file.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from copterlab.design import _layout, _twins
from copterlab.design.evaluate import CHECK_NAMES, MAX_ROTORS, METRIC_NAMES, esc_switching_column
from copterlab.design.options import (
    SEARCH_CHUNK_SETS,
    SEARCH_CRITERION_BUFFER_ROWS,
    DesignOptions,
    SearchExecution,
)
from copterlab.errors import CatalogError, CopterlabError
from copterlab.numbers import NumberError, as_real, is_real, parse_real
from copterlab.units import RPM

METRIC_UNITS = _layout.METRIC_UNITS
"""Unit of each metric (copterlab.design._layout)."""

_M = {name: c for c, name in enumerate(METRIC_NAMES)}

OBJECTIVES = _layout.OBJECTIVES
"""The 13 objectives of the spec, in the kernel's order (copterlab.design._layout)."""

CRITERION = "best_criterion"
"""Name of the decision-criterion pick (eq 3.46)."""

_OBJECTIVE_DEF = {o: (metric, per_cost, sign)
                  for o, metric, per_cost, sign in _layout.OBJECTIVE_DEFINITIONS}
"""objective: (metric, divide by cost, sign); value = sign·metric[/cost], larger is better."""

CRITERION_TERMS = _layout.CRITERION_TERMS
"""The six terms of P (eq 3.46); the cost term is min_cost/cost (copterlab.design._layout)."""

_RowOutput = _layout.RowOutput
_TERM_COLUMNS = {name: q for q, name in enumerate(CRITERION_TERMS)}
"""Column of each P term in the rows the kernel writes with RowOutput.CRITERION."""

THESIS_WEIGHTS = (4.0, 1.0, 1.0, 4.0, 1.0, 2.0)
"""Weights of P used by the thesis (hover endurance, cost, efficiency, payload, speed,
distance)."""

DEFAULT_PARETO = ("payload_kg:max", "cost_usd:min")
"""Pareto objectives when none are given: the spec's design question, payload against cost."""

DEFAULT_CHUNK_SETS = SEARCH_CHUNK_SETS
CRITERION_BUFFER_ROWS = SEARCH_CRITERION_BUFFER_ROWS
"""Feasible rows kept for P in one pass; beyond it P takes a second pass (bounded memory).

2²² rows of 16 metrics and an index, 544 MB at most, touched only as far as used: the
market catalog's admissible sets of one rotor count (up to 2.8 M) fit, so its P needs no
second pass (docs/search.md, "The decision criterion P")."""

_OPS = {op: int(code) for op, code in zip(_layout.OPERATORS, _layout.Op, strict=True)}


# --------------------------------------------------------------------------------------
# User inputs: requirements, Pareto objectives, weights


@dataclass(frozen=True)
class Requirement:
    """A constraint on a metric of a feasible set, e.g. ``payload_kg >= 1``.

    Attributes
    ----------
    metric : str
        One of :data:`METRIC_NAMES`.
    op : str
        ``">="``, ``"<="``, ``">"`` or ``"<"``.
    value : float
        Limit, in the metric's unit.
    """

    metric: str
    op: str
    value: float

    def __post_init__(self) -> None:
        if self.metric not in _M:
            raise CopterlabError(f"unknown metric {self.metric!r} in requirement; known: "
                                 f"{', '.join(METRIC_NAMES)}")
        if self.op not in _OPS:
            raise CopterlabError(f"requirement operator must be one of >=, <=, >, <; "
                                 f"got {self.op!r}")
        if not (is_real(self.value) and math.isfinite(self.value)):
            raise CopterlabError(f"requirement limit must be a finite number, got {self.value!r}")

    @classmethod
    def parse(cls, text: str) -> Requirement:
        """Parse ``"payload_kg>=1"`` (spaces allowed)."""
        m = re.fullmatch(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*(>=|<=|>|<)\s*(\S+)\s*", text)
        if m is None:
            raise CopterlabError(f"cannot parse requirement {text!r}; expected e.g. "
                                 f"'payload_kg>=1' or 'cost_usd<=250'")
        try:
            value = parse_real(m.group(3), "limit")
        except NumberError as e:
            raise CopterlabError(f"requirement {text!r}: {e}") from None
        return cls(m.group(1), m.group(2), value)

    def __str__(self) -> str:
        return f"{self.metric}{self.op}{self.value:g}"


@dataclass(frozen=True)
class ParetoObjective:
    """One axis of the Pareto front: a metric and whether to maximise or minimise it."""

    metric: str
    sense: str = "max"

    def __post_init__(self) -> None:
        if self.metric not in _M:
            raise CopterlabError(f"unknown metric {self.metric!r} in Pareto objectives; "
                                 f"known: {', '.join(METRIC_NAMES)}")
        if self.sense not in ("max", "min"):
            raise CopterlabError(f"Pareto objective {self.metric}: sense must be max or min, "
                                 f"got {self.sense!r}")

    @classmethod
    def parse(cls, text: str) -> ParetoObjective:
        """Parse ``"payload_kg:max"`` (``:max`` may be left out)."""
        metric, _, sense = text.strip().partition(":")
        return cls(metric.strip(), sense.strip() or "max")

    def __str__(self) -> str:
        return f"{self.metric}:{self.sense}"


def parse_pareto(text: str | Sequence[str]) -> tuple[ParetoObjective, ...]:
    """Parse ``"payload_kg:max,cost_usd:min"`` or a list of such items."""
    items = text.split(",") if isinstance(text, str) else list(text)
    objectives = tuple(ParetoObjective.parse(t) for t in items if t.strip())
    if not objectives:
        raise CopterlabError("Pareto front needs at least one objective")
    return objectives


def parse_weights(text: str | Sequence[float]) -> tuple[float, ...]:
    """Parse and check the six weights of P (``"4,1,1,4,1,2"``)."""
    try:
        values = ([parse_real(t, "weight") for t in text.split(",")] if isinstance(text, str)
                  else [as_real(t, "weight") for t in text])
    except NumberError:
        raise CopterlabError(f"weights must be six numbers, e.g. 4,1,1,4,1,2; got {text!r}") \
            from None
    if len(values) != 6:
        raise CopterlabError(f"weights need 6 values (hover endurance, cost, efficiency, "
                             f"payload, speed, distance), got {len(values)}")
    if not all(math.isfinite(v) and v >= 0 for v in values) or sum(values) <= 0:
        raise CopterlabError(f"weights must be finite, >= 0 and not all 0, got {values}")
    return tuple(values)


# --------------------------------------------------------------------------------------
# Results


def json_metrics(metrics: dict) -> dict:
    """Metrics for JSON: an unknown cost (NaN, a part without a price) becomes null."""
    out = dict(metrics)
    cost = out.get("cost_usd")
    if cost is not None and cost != cost:
        out["cost_usd"] = None
    return out


@dataclass(frozen=True)
class SetResult:
    """One component set with its metrics.

    Attributes
    ----------
    rotors : int
        n [-].
    battery, esc, motor, propeller : int
        Catalog ids (1-based in the thesis catalog).
    metrics : dict
        ``METRIC_NAMES`` → value (units in the names).
    criterion : float or None
        P of eq 3.46 where computed [-].
    """

    rotors: int
    battery: int
    esc: int
    motor: int
    propeller: int
    metrics: dict
    criterion: float | None = None

    @property
    def ids(self) -> tuple[int, int, int, int]:
        """(battery, ESC, motor, propeller) ids."""
        return (self.battery, self.esc, self.motor, self.propeller)

    def to_dict(self, criterion: bool = True) -> dict:
        """``{"set": {...}, "metrics": {...}[, "criterion": P]}`` as in the JSON output."""
        out = {"set": {"rotors": self.rotors, "battery": self.battery, "esc": self.esc,
                       "motor": self.motor, "propeller": self.propeller},
               "metrics": json_metrics(self.metrics)}
        if criterion and self.criterion is not None:
            out["criterion"] = self.criterion
        return out


@dataclass
class RotorSearchResult:
    """Results of the search for one rotor count.

    Attributes
    ----------
    rotors : int
        n.
    total_sets : int
        Sets of the catalog for this n.
    evaluated_sets : int
        Sets evaluated (equals ``total_sets`` when the search completed).
    feasible_sets : int
        Sets that pass every check.
    admissible_sets : int
        Feasible sets that also meet the requirements.
    rejected_by_check : dict
        Check name → sets whose first failing check it is (sums to evaluated − feasible).
    best : dict
        Objective name (13 + ``best_criterion``) → :class:`SetResult` or None (no admissible
        set).
    criterion_maxima : dict
        The p_max of P per term (the cost term's p_max is min cost).
    pareto : list of SetResult
        Non-dominated admissible sets, in loop order.
    top : list of SetResult
        The top k admissible sets by ``top_by``, best first (ties in loop order).
    sample : pandas.DataFrame or None
        A uniform sample of the admissible sets (ids and metrics) when asked for.
    unknown_cost_sets : int
        Admissible sets whose cost is unknown (a part without a price): the per-cost
        objectives (``min_cost`` and the ``*_per_cost`` ones), P when its cost weight is
        not 0, a Pareto front or top k over cost skip them; they are otherwise
        evaluated and ranked normally.
    """

    rotors: int
    total_sets: int
    evaluated_sets: int = 0
    feasible_sets: int = 0
    admissible_sets: int = 0
    rejected_by_check: dict = field(default_factory=dict)
    best: dict = field(default_factory=dict)
    criterion_maxima: dict = field(default_factory=dict)
    pareto: list = field(default_factory=list)
    top: list = field(default_factory=list)
    sample: object = None
    unknown_cost_sets: int = 0

    def best_table(self):
        """The best sets as a DataFrame: one row per objective, ids and metrics."""
        import pandas as pd

        rows = []
        for name, s in self.best.items():
            row = {"objective": name}
            if s is not None:
                row.update(battery=s.battery, esc=s.esc, motor=s.motor, propeller=s.propeller)
                row.update(s.metrics)
                row["criterion"] = s.criterion
            rows.append(row)
        return pd.DataFrame(rows).set_index("objective")

    def to_dict(self) -> dict:
        out = {
            "total_sets": self.total_sets,
            "evaluated_sets": self.evaluated_sets,
            "feasible_sets": self.feasible_sets,
            "admissible_sets": self.admissible_sets,
            "rejected_by_check": dict(self.rejected_by_check),
            "unknown_cost_sets": self.unknown_cost_sets,
            "best": {k: (None if v is None else v.to_dict()) for k, v in self.best.items()},
            "pareto": [s.to_dict(criterion=False) for s in self.pareto],
        }
        if self.top:
            out["top"] = [s.to_dict() for s in self.top]
        return out


@dataclass
class SearchResult:
    """Results of :func:`search`.

    Attributes
    ----------
    mode : str
        ``"thesis"`` or ``"default"`` (the options' mode).
    options : DesignOptions
    rotors : dict
        n → :class:`RotorSearchResult`.
    complete : bool
        False when the search was interrupted; the counts and picks cover the sets done.
    weights : tuple
        Weights of P.
    requirements : tuple of Requirement
    pareto_objectives : tuple of ParetoObjective
    top_by : str or None
    parquet_path : Path or None
        Where every admissible set was written, if asked.
    seconds : float
        Wall time of the search [s].
    coefficient_sources : dict
        Propellers of the catalog per source of their C_T, C_M (``"formula"``,
        ``"refit"``, ``"measured"``), from ``options.propeller_coefficients``.
    """

    mode: str
    options: DesignOptions
    rotors: dict
    complete: bool
    weights: tuple
    requirements: tuple
    pareto_objectives: tuple
    top_by: str | None = None
    parquet_path: Path | None = None
    seconds: float = 0.0
    coefficient_sources: dict = field(default_factory=dict)
    requested_weights: tuple | None = None

    @property
    def cost_term_dropped(self) -> bool:
        """True when P was ranked without its cost term because no set of the catalog has a
        known price (a table without any price): ``weights`` then has a 0 for cost and
        ``requested_weights`` holds the weights asked for."""
        return self.requested_weights is not None and self.requested_weights != self.weights

    def to_json_dict(self) -> dict:
        """The ``copterlab design --json`` document."""
        return {
            "mode": self.mode,
            "propeller_coefficients": self.options.propeller_coefficients,
            "propeller_fallback": self.options.propeller_fallback,
            "coefficient_sources": dict(self.coefficient_sources),
            "complete": self.complete,
            "weights": list(self.weights),
            "requested_weights": list(self.requested_weights or self.weights),
            "cost_term_dropped": self.cost_term_dropped,
            "requirements": [str(r) for r in self.requirements],
            "pareto_objectives": [str(p) for p in self.pareto_objectives],
            "rotors": {str(n): r.to_dict() for n, r in self.rotors.items()},
        }


# --------------------------------------------------------------------------------------
# The search


def _column(df, name, table):
    if name not in df.columns:
        raise CatalogError(f"catalog table {table}: column {name!r} is missing")
    values = df.floats(name)
    bad = ~np.isfinite(values)
    if name == "cost_usd":
        bad &= ~np.isnan(values)  # NaN: unknown price (catalog.toml allow_unknown_cost)
    if bad.any():
        row = df.ids[np.flatnonzero(bad)[0]]
        raise CatalogError(f"catalog table {table}, id {row}: column {name!r} is not a "
                           f"finite number")
    return np.ascontiguousarray(values)


@dataclass(frozen=True)
class _Prepared:
    """Per-component arrays for the kernel (SI) and the id maps."""

    prop: dict
    motor: dict
    esc: dict
    battery: dict
    ids: tuple  # (battery ids, esc ids, motor ids, propeller ids) as int arrays
    opt: np.ndarray
    speed_shape: np.ndarray
    sec: np.ndarray
    sqrt_sec: np.ndarray
    cos_grid: np.ndarray
    full_throttle: tuple  # (battery group, ESC group, speed, torque, current) tables
    coefficients: object  # PackedCoefficients of the propellers, in loop order
    tables: tuple | None  # (count, speed, C_T, C_M) for the kernel; None: all constant
    compatible: tuple  # battery × ESC, battery × motor, motor × propeller (bool), the
    #                    motors' compatible propeller ranges (int64 n_motor × 2)


def _packed_in_loop_order(catalog, options: DesignOptions):
    """The propellers' coefficients (:func:`copterlab.design.evaluate.
    propeller_coefficients`, i.e. ``design_coefficients``) in ascending id order (stable,
    as the tables are sorted), and the kernel's ``tables`` argument: None when every
    propeller has constant coefficients, else contiguous (count, speed, C_T, C_M)."""
    import dataclasses

    from copterlab.design.evaluate import propeller_coefficients

    packed = propeller_coefficients(catalog, options)
    if not catalog.core("propellers").is_sorted:
        order = np.argsort(catalog.core("propellers").ids, kind="stable")
        packed = dataclasses.replace(packed, **{
            name: getattr(packed, name)[order] for name in
            ("ids", "count", "speed_rad_s", "thrust_coeff", "torque_coeff", "source", "trend")
            if getattr(packed, name) is not None})
    if packed.count.max(initial=1) <= 1:
        return packed, None
    tables = (np.ascontiguousarray(packed.count, np.int64),
              *(np.ascontiguousarray(a, float) for a in
                (packed.speed_rad_s, packed.thrust_coeff, packed.torque_coeff)))
    return packed, tables


def _prepare(catalog, options: DesignOptions) -> _Prepared:
    from copterlab.physics import battery, drag, motor

    p, m, e, b = (catalog.core(name) for name in ("propellers", "motors", "escs", "batteries"))
    for df, table in ((p, "propellers"), (m, "motors"), (e, "escs"), (b, "batteries")):
        if len(df) == 0:
            raise CatalogError(f"catalog table {table} is empty")
    # Loop order (and so every tie) is by ascending id, whatever the tables' row order: a
    # Catalog built through the library API need not be sorted (load_catalog sorts). Stable,
    # so rows with equal ids keep their table order.
    p, m, e, b = (df.sorted() for df in (p, m, e, b))
    d = _column(p, "diameter_m", "propellers")
    for name in ("pitch_m", "blades"):
        _column(p, name, "propellers")
    packed, tables = _packed_in_loop_order(catalog, options)
    # constant coefficients (count 1); for a table propeller its first point (unused: the
    # kernel takes its table)
    prop = {
        "d": d,
        "ct": np.ascontiguousarray(packed.thrust_coeff[:, 0], float),
        "cm": np.ascontiguousarray(packed.torque_coeff[:, 0], float),
        "mass": _column(p, "mass_kg", "propellers"),
        "cost": _column(p, "cost_usd", "propellers"),
    }
    # per-propeller constants of the design model's hover chain (as evaluate computes them)
    prop["wk"] = np.ascontiguousarray(
        _twins.speed_per_root_thrust(prop["ct"], options.air_density_kg_m3, d), float)
    prop["mk"] = np.ascontiguousarray(_twins.torque_per_thrust(prop["ct"], prop["cm"], d),
                                      float)
    # the fitted model's speed trend per propeller (None: none has one), as evaluate has it
    from copterlab.design._kernels import propeller_trend

    prop["trend"] = propeller_trend(packed.trend, d, prop["ct"], prop["cm"],
                                    options.air_density_kg_m3)
    kv = _column(m, "kv_rpm_per_v", "motors")
    im0 = _column(m, "no_load_current_a", "motors")
    um0 = _column(m, "no_load_voltage_v", "motors")
    rm = _column(m, "resistance_ohm", "motors")
    ke = np.ascontiguousarray(motor.back_emf_constant(kv, im0, um0, rm), float)
    mot = {
        "ke": ke,
        "kt": np.ascontiguousarray(motor.torque_constant(ke, options.torque_constant_factor),
                                   float),
        "im0": im0, "rm": rm,
        "mass": _column(m, "mass_kg", "motors"), "cost": _column(m, "cost_usd", "motors"),
        "wmax": _column(m, "max_speed_rpm", "motors") * RPM,
        "imax": _column(m, "max_current_a", "motors"),
    }
    mot["ikt"] = np.ascontiguousarray(_twins.inverse_torque_constant(mot["kt"]), float)
    esc = {
        "re": _column(e, "resistance_ohm", "escs"), "imax": _column(e, "max_current_a", "escs"),
        "mass": _column(e, "mass_kg", "escs"), "cost": _column(e, "cost_usd", "escs"),
    }
    # ESC switching loss k_sw (the model evaluate uses; 0 in thesis mode and when absent)
    esc["ksw"] = np.ascontiguousarray(
        esc_switching_column(e, esc["re"].shape, options), float)
    cb = _column(b, "capacity_mah", "batteries")
    bat = {
        "cb": cb, "ub": _column(b, "voltage_v", "batteries"),
        "ibmax": np.ascontiguousarray(
            battery.max_battery_current(cb, _column(b, "max_discharge_c", "batteries")), float),
        "mass": _column(b, "mass_kg", "batteries"), "cost": _column(b, "cost_usd", "batteries"),
    }
    bat["iub"] = np.ascontiguousarray(_twins.inverse_battery_voltage(bat["ub"]), float)
    ids = tuple(np.asarray(df.ids, dtype=np.int64) for df in (b, e, m, p))
    dc = options.drag_constants
    opt = np.empty(_layout.N_OPT)
    opt[_layout.Opt.RHO] = options.air_density_kg_m3
    opt[_layout.Opt.G] = options.gravity_m_s2
    opt[_layout.Opt.BMCF] = options.min_charge_fraction
    opt[_layout.Opt.I_OTHER] = options.other_current_a
    opt[_layout.Opt.STEP] = options.pitch_step_rad
    opt[_layout.Opt.MASS_FACTOR] = options.airframe_constants.mass_factor
    opt[_layout.Opt.CD_LEVEL] = dc.level
    opt[_layout.Opt.CD_TILTED] = dc.tilted
    # Tables of the θ grid for the fast distance search (every θ_k < π/2).
    step = options.pitch_step_rad
    k_last = int(math.floor((0.5 * math.pi) / step))
    while k_last > 0 and k_last * step >= 0.5 * math.pi:
        k_last -= 1
    theta = np.arange(k_last + 1) * step
    speed_shape = np.ascontiguousarray(
        drag.forward_speed(theta, 1.0, 1.0, 1.0, 1.0, dc.level, dc.tilted), float)
    cos_grid = np.cos(theta)
    sec = 1.0 / cos_grid
    full = _full_throttle_tables(prop, mot, esc, bat, options.air_density_kg_m3, tables)
    return _Prepared(prop, mot, esc, bat, ids, opt, speed_shape, sec, np.sqrt(sec), cos_grid,
                     full, packed, tables, _compatibility_tables(p, m, e, b))


def _optional(df, name) -> np.ndarray:
    """An optional limit column as float (NaN: no limit), all NaN when absent."""
    if name not in df.columns:
        return np.full(len(df), np.nan)
    return df.floats(name)


def _compatibility_tables(p, m, e, b) -> tuple:
    """The pair tables of the compatibility checks (:mod:`copterlab.design.compatibility`,
    the functions evaluate applies per set), in loop order: battery × ESC (voltage),
    battery × motor (cells), motor × propeller (size)."""
    from copterlab.design import compatibility as compat

    be = compat.battery_esc_voltage_ok(b.floats("voltage_v")[:, None],
                                       _optional(e, "max_voltage_v")[None, :])
    cells = _optional(b, "cells")[:, None]
    bm = compat.battery_motor_cells_ok(cells, _optional(m, "min_cells")[None, :],
                                       _optional(m, "max_cells")[None, :])
    mp = compat.propeller_motor_size_ok(p.floats("diameter_m")[None, :],
                                        _optional(m, "min_propeller_diameter_m")[:, None],
                                        _optional(m, "max_propeller_diameter_m")[:, None])
    tables = tuple(np.ascontiguousarray(t, dtype=np.bool_) for t in (be, bm, mp))
    # per motor the range [first, last + 1) of compatible propellers (0, 0: none)
    any_ok = tables[2].any(axis=1)
    first = np.where(any_ok, np.argmax(tables[2], axis=1), 0)
    last = np.where(any_ok, mp.shape[1] - np.argmax(tables[2][:, ::-1], axis=1), 0)
    ranges = np.ascontiguousarray(np.stack([first, last], axis=1), dtype=np.int64)
    if tables[2].all():  # no propeller size limit: the kernel compiled without the mask
        return tables[0], tables[1], None, ranges
    return (*tables, ranges)


FULL_THROTTLE_TABLE_ENTRIES = 1 << 22
"""Largest full-throttle table (per array) kept; above it the kernel computes per set."""


def _full_throttle_tables(prop, mot, esc, bat, rho, tables=None):
    """Full throttle (speed, torque, motor current, T_max) does not depend on the masses:
    tabulate it per (U_b, R_e) group."""
    from copterlab.design._kernels import full_throttle_table

    voltages, battery_group = np.unique(bat["ub"], return_inverse=True)
    resistances, esc_group = np.unique(esc["re"], return_inverse=True)
    entries = len(voltages) * len(resistances) * len(mot["ke"]) * len(prop["d"])
    if entries > FULL_THROTTLE_TABLE_ENTRIES:
        empty = np.zeros((1, 1, 1, 1))
        return (np.full(len(bat["ub"]), -1, dtype=np.int64),
                np.full(len(esc["re"]), -1, dtype=np.int64), empty, empty, empty, empty)
    speed, torque, current, thrust = full_throttle_table(voltages, resistances,
                                                         _propellers(prop), _motors(mot), rho,
                                                         tables)
    return (battery_group.astype(np.int64).ravel(), esc_group.astype(np.int64).ravel(),
            speed, torque, current, thrust)


def _propellers(prop, airframe_mass=None, area=None):
    """The kernels' :class:`~copterlab.design._kernels.Propellers` from ``_Prepared.prop``
    (the per-n airframe mass and frontal area: arrays per propeller; the propeller's own
    diameter when not given, for the kernels that read neither)."""
    from copterlab.design._kernels import Propellers

    d = prop["d"]
    return Propellers(d, prop["ct"], prop["cm"], prop["wk"], prop["mk"], prop["mass"],
                      prop["cost"], d if airframe_mass is None else airframe_mass,
                      d if area is None else area, prop.get("trend"))


def _motors(mot):
    from copterlab.design._kernels import Motors

    return Motors(*(mot[name] for name in Motors._fields))


_BUFFER_POOL: list = []


def _take_buffer(rows: int, columns: int):
    """A row buffer from the pool (pages already touched by an earlier search) or a new one."""
    for q, (r, i) in enumerate(_BUFFER_POOL):
        if r.shape == (rows, columns):
            del _BUFFER_POOL[q]
            return r, i
    return np.empty((rows, columns)), np.empty(rows, dtype=np.int64)


def _terms(rows: np.ndarray) -> np.ndarray:
    """The P-term columns (N_CRITERION × capacity) in the memory of a row buffer
    (capacity × N_METRICS): what the kernel writes with RowOutput.CRITERION."""
    cap = rows.shape[0]
    return rows.reshape(-1)[: _layout.N_CRITERION * cap].reshape(_layout.N_CRITERION, cap)


def _return_buffer(rows, row_index, keep: int = 2) -> None:
    """Keep the buffer for the next search (bounded: the pool holds at most ``keep``)."""
    _BUFFER_POOL.insert(0, (rows, row_index))
    del _BUFFER_POOL[max(keep, 1):]


def _parse_list(items, cls):
    out = []
    for it in items or ():
        out.append(it if isinstance(it, cls) else cls.parse(it))
    return tuple(out)


MAX_TOP = 1_000_000
"""Most sets ``top`` may keep per rotor count (each row is held in memory and printed)."""


@dataclass(frozen=True)
class SearchQuery:
    """What a search is asked for besides the picks: the keywords of :func:`search` of the
    same names, checked and parsed on construction (weights to six floats, requirements
    and Pareto objectives to their objects). :class:`SearchPlan` takes one; :func:`search`
    builds one from its keywords."""

    weights: Sequence[float] | str = THESIS_WEIGHTS
    requirements: Iterable[Requirement | str] = ()
    pareto: Iterable[ParetoObjective | str] | str | None = DEFAULT_PARETO
    top: int = 0
    top_by: str = CRITERION
    sample_rows: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        _check_choices(self.top, self.top_by)
        object.__setattr__(self, "weights", parse_weights(self.weights))
        object.__setattr__(self, "requirements", _parse_list(self.requirements, Requirement))
        object.__setattr__(self, "pareto", _pareto_objectives(self.pareto))


def search(
    catalog,
    rotors: Iterable[int] = (3, 4, 6),
    options: DesignOptions | None = None,
    *,
    weights: Sequence[float] | str = THESIS_WEIGHTS,
    requirements: Iterable[Requirement | str] = (),
    pareto: Iterable[ParetoObjective | str] | str | None = DEFAULT_PARETO,
    top: int = 0,
    top_by: str = CRITERION,
    parquet_path: str | os.PathLike | None = None,
    sample_rows: int = 0,
    seed: int = 0,
    execution: SearchExecution | None = None,
) -> SearchResult:
    """Evaluate every set of ``catalog`` for each rotor count and aggregate the results.

    Parameters
    ----------
    catalog : copterlab.catalog.Catalog
        Component tables (ids in the index). Sets are visited, and ties broken, in
        ascending id order whatever the tables' row order.
    rotors : iterable of int
        Rotor counts n ≥ 3.
    options : DesignOptions
        Model options (mode, mass model, environment); ``DesignOptions()`` by default.
    weights : six floats or "4,1,1,4,1,2"
        Weights of P (hover endurance, cost, efficiency, payload, speed, distance).
    requirements : iterable of Requirement or str
        Constraints such as ``"payload_kg>=1"``; picks, P, Pareto front and top k are taken
        over the feasible sets that meet all of them (the *admissible* sets).
    pareto : objectives or None
        Axes of the Pareto front (``"payload_kg:max"``); None or empty: no front.
    top : int
        Keep the best ``top`` sets by ``top_by`` (an objective name or ``best_criterion``).
    parquet_path : path or None
        Write every admissible set (ids, rotors, metrics) to this Parquet file (atomically).
    sample_rows : int
        Keep a uniform random sample of at most this many admissible sets per rotor count
        (all of them when there are fewer), e.g. for scatter plots; 0: none.
    seed : int
        Seed of that sample.
    execution : SearchExecution or None
        How the search runs, not what it finds (:class:`copterlab.design.options.
        SearchExecution`: progress callback, chunk size, θ search, P's row buffer, threads);
        ``SearchExecution()`` by default.

    Returns
    -------
    SearchResult
    """
    import time

    started = time.perf_counter()
    options = options if options is not None else DesignOptions()
    ex = execution if execution is not None else SearchExecution()
    progress, chunk_sets, threads = ex.progress, ex.chunk_sets, ex.threads
    theta_search, criterion_buffer_rows = ex.theta_search, ex.criterion_buffer_rows
    rotor_list = _rotor_list(rotors)
    q = SearchQuery(weights, requirements, pareto, top, top_by, sample_rows, seed)
    w, reqs, pobj = q.weights, q.requirements, q.pareto
    prep = _prepare(catalog, options)
    plan = _plan(prep, w, pobj, top, top_by, sample_rows, seed, parquet_path, threads)
    nb, ne, nm, npr = (len(x) for x in prep.ids)
    # two threads: half-size chunks, so that both threads have work (measured best)
    blocks_per_call = max(1, (chunk_sets // threads) // max(1, nm * npr))
    # One row buffer: the admissible rows of a rotor count stay in it for P (no copies)
    # until it is full; then P takes a second pass. np.empty touches no page until written.
    cap = max(int(criterion_buffer_rows), nm * npr, 1)
    rows, row_index = _take_buffer(cap, _layout.N_METRICS)
    cons = (np.array([_M[r.metric] for r in reqs], dtype=np.int64),
            np.array([_OPS[r.op] for r in reqs], dtype=np.int64),
            np.array([float(r.value) for r in reqs], dtype=float))
    setup = _RunSetup(int(_layout.Theta[theta_search.upper()]), cons, rows, row_index,
                      blocks_per_call, progress,
                      {"done": 0, "total": plan.per_n_sets * len(rotor_list)})
    results: dict = {}
    complete = True
    try:
        for n in rotor_list:
            res = RotorSearchResult(rotors=n, total_sets=plan.per_n_sets)
            results[n] = res
            res.best = {name: None for name in OBJECTIVES + (CRITERION,)}
            _search_rotor(res, prep, options, setup, plan)
    except KeyboardInterrupt:
        complete = False
    finally:
        _return_buffer(rows, row_index)
        if plan.writer is not None:
            plan.writer.close(complete)
    return SearchResult(
        mode=options.mode, options=options, rotors=results, complete=complete,
        weights=plan.weights, requested_weights=w,
        requirements=reqs, pareto_objectives=pobj, top_by=top_by if top else None,
        parquet_path=Path(parquet_path) if parquet_path is not None else None,
        seconds=time.perf_counter() - started,
        coefficient_sources={str(k): int(v) for k, v in zip(
            *np.unique(prep.coefficients.source, return_counts=True), strict=True)})


def _rotor_list(rotors) -> list[int]:
    """The distinct rotor counts, validated, in the order given."""
    rotor_list: list[int] = []
    for n in rotors:
        if not (is_real(n) and int(n) == n and 3 <= int(n) <= MAX_ROTORS):
            raise CopterlabError(f"rotor count must be an integer from 3 to {MAX_ROTORS}, "
                                 f"got {n!r}")
        if int(n) not in rotor_list:
            rotor_list.append(int(n))
    if not rotor_list:
        raise CopterlabError("no rotor count given")
    return rotor_list


def _pareto_objectives(pareto) -> tuple:
    if pareto is None:
        return ()
    if isinstance(pareto, str):
        return parse_pareto(pareto) if pareto.strip() else ()
    return _parse_list(pareto, ParetoObjective)


def _check_choices(top, top_by) -> None:
    if not 0 <= top <= MAX_TOP:
        raise CopterlabError(f"top must be from 0 to {MAX_TOP:,}, got {top}")
    if top and top_by not in OBJECTIVES and top_by != CRITERION:
        raise CopterlabError(f"unknown objective {top_by!r} for top; known: "
                             f"{', '.join(OBJECTIVES + (CRITERION,))}")


@dataclass
class _Plan:
    """What the passes of every rotor count share besides the kernel setup."""

    weights: tuple  # the weights of P used (the cost term dropped when no set has a price)
    pareto: tuple
    top: int
    top_by: str
    sample_rows: int
    seed: int
    threads: int
    writer: object  # _ParquetSink or None
    unknown_cost: bool  # some part has no price
    criterion_uses_cost: bool
    need_rows: bool
    per_n_sets: int

    @property
    def row_output(self) -> int:
        """What the first pass's kernel writes per admissible set (:class:`_layout.
        RowOutput`): nothing when nothing needs the rows, P's six terms when only P needs
        them (no front, top k, sample or Parquet file: 48 instead of 128 bytes per row,
        the pick's metric row recomputed from its block), else every metric."""
        if not self.need_rows:
            return _RowOutput.NONE
        if self.pareto or self.top or self.sample_rows > 0 or self.writer is not None:
            return _RowOutput.METRICS
        return _RowOutput.CRITERION


def _plan(prep, w, pobj, top, top_by, sample_rows, seed, parquet_path, threads) -> _Plan:
    tables = (prep.prop, prep.motor, prep.esc, prep.battery)
    unknown_cost = any(np.isnan(t["cost"]).any() for t in tables)
    all_unknown = any(np.isnan(t["cost"]).all() for t in tables)
    cost_weight = CRITERION_TERMS.index("cost_usd")
    if all_unknown and w[cost_weight] > 0 and sum(w) > w[cost_weight]:
        # No set has a price (a whole table has none): P with a cost term would rank
        # nothing, so it ranks the sets by its other terms and the result says so.
        w = tuple(0.0 if k == cost_weight else v for k, v in enumerate(w))
    criterion_uses_cost = w[cost_weight] > 0
    # The admissible rows are needed by P, the front, top k, the sample and Parquet; when
    # every set's cost is unknown (a table without any price), P with a cost term and a
    # front over cost have nothing to take: the kernel then only counts the sets.
    need_rows = (bool(top) or sample_rows > 0 or parquet_path is not None
                 or not (all_unknown and criterion_uses_cost)
                 or (bool(pobj) and not (all_unknown and any(o.metric == "cost_usd"
                                                             for o in pobj))))
    writer = _ParquetSink(parquet_path) if parquet_path is not None else None
    return _Plan(w, pobj, top, top_by, sample_rows, seed, threads, writer, unknown_cost,
                 criterion_uses_cost, need_rows, math.prod(len(x) for x in prep.ids))


def _search_rotor(res: RotorSearchResult, prep, options, setup: _RunSetup, plan: _Plan):
    """Every set of one rotor count into ``res``: the kernel pass with the picks, front,
    top k, sample and Parquet rows, then P on the kept rows (or a second pass)."""
    n = res.rotors
    w = plan.weights
    kernel_run = _KernelRun(prep, n, options, setup)
    kernel_run.drop_unknown_cost = plan.criterion_uses_cost and plan.unknown_cost
    kernel_run.row_output = plan.row_output
    pass1 = _FirstPassRows(n, prep, plan, _Sample(plan.sample_rows, plan.seed + n), plan.writer,
                           kernel_run.columns)
    front, topk, sample = pass1.front, pass1.topk, pass1.sample
    try:
        kernel_run.run(pass1, keep_rows=True, threads=plan.threads)
    finally:
        # Also after an interrupt: everything over the sets done.
        kernel_run.finish(res)
        res.admissible_sets, res.unknown_cost_sets = pass1.admissible, pass1.unknown_cost_sets
        if not plan.need_rows:  # every set's cost is unknown: counted, not kept
            res.admissible_sets = res.unknown_cost_sets = kernel_run.admitted
        # Decision criterion P: the maxima over all admissible sets of this n are
        # known now; P is computed on the kept rows, or in a second pass when they
        # overflowed.
        maxima = _criterion_maxima(kernel_run.best_value, kernel_run.best_index)
        if plan.unknown_cost and plan.criterion_uses_cost:
            maxima = pass1.known.maxima()  # P over the sets of known cost only
        res.criterion_maxima = dict(zip(CRITERION_TERMS, maxima.tolist(), strict=True))
        res.pareto = front.results(prep, n, w, maxima)
        res.sample = sample.table(prep, n)
        if not kernel_run.overflowed:
            best_p = _BestCriterion()
            r_all = kernel_run.view(setup.rows, 0, kernel_run.pos)
            idx_all = setup.row_index[:kernel_run.pos]
            if len(idx_all):
                p = _criterion(r_all, w, maxima, kernel_run.columns)
                best_p.add(r_all, idx_all, p)
                if plan.top_by == CRITERION:
                    topk.add(r_all, idx_all, p)
            res.best[CRITERION] = best_p.result(prep, n, kernel_run)
        if not (kernel_run.overflowed and plan.top_by == CRITERION):
            res.top = topk.results(prep, n, w, maxima)
    if kernel_run.overflowed:
        _criterion_pass(res, prep, options, setup, plan, maxima)


def _criterion_pass(res, prep, options, setup: _RunSetup, plan: _Plan, maxima) -> None:
    """P in a second kernel pass (the admissible rows overflowed the buffer)."""
    n = res.rotors
    w = plan.weights
    best_p = _BestCriterion()
    topk_p = _TopK(plan.top, plan.top_by) if plan.top_by == CRITERION else None

    setup.progress_state["total"] += plan.per_n_sets
    second = _KernelRun(prep, n, options, setup)
    # only P needs the rows of this pass unless the top k is by P
    second.row_output = _RowOutput.CRITERION if topk_p is None else _RowOutput.METRICS

    def on_rows_pass2(r, idx):
        p = _criterion(r, w, maxima, second.columns)
        best_p.add(r, idx, p)
        if topk_p is not None:
            topk_p.add(r, idx, p)

    try:
        second.run(on_rows_pass2, keep_rows=False, threads=plan.threads)
    finally:
        res.best[CRITERION] = best_p.result(prep, n, second)
        if topk_p is not None:
            res.top = topk_p.results(prep, n, w, maxima)


# --------------------------------------------------------------------------------------
# Aggregation helpers


def _set_result(prep: _Prepared, n: int, index: int, row, criterion=None) -> SetResult:
    nb, ne, nm, npr = (len(x) for x in prep.ids)
    index = int(index)
    r = index % npr
    k = (index // npr) % nm
    j = (index // (npr * nm)) % ne
    i = index // (npr * nm * ne)
    metrics = {name: float(row[c]) for c, name in enumerate(METRIC_NAMES)}
    return SetResult(rotors=n, battery=int(prep.ids[0][i]), esc=int(prep.ids[1][j]),
                     motor=int(prep.ids[2][k]), propeller=int(prep.ids[3][r]),
                     metrics=metrics,
                     criterion=None if criterion is None or not math.isfinite(criterion)
                     else float(criterion))  # -inf: unknown cost, P not defined


@dataclass
class _RunSetup:
    """What every kernel pass of one search shares: the θ method (:class:`_layout.Theta`),
    the requirements (metric columns, :class:`_layout.Op` codes, values), the row buffer,
    the chunking and the progress reporting."""

    method: int
    cons: tuple
    rows: np.ndarray
    row_index: np.ndarray
    blocks_per_call: int
    progress: Callable[[int, int], None] | None
    progress_state: dict


class _KernelRun:
    """One pass of the kernel over every (battery, ESC) block for one rotor count."""

    def __init__(self, prep, n, options, setup: _RunSetup):
        from copterlab.design import _kernels as K
        from copterlab.physics import airframe

        self.K, self.prep, self.n, self.options, self.method = K, prep, n, options, setup.method
        self.cons = setup.cons
        self.rows, self.row_index = setup.rows, setup.row_index
        self.blocks_per_call = setup.blocks_per_call
        self.progress, self.progress_state = setup.progress, setup.progress_state
        d = prep.prop["d"]
        if options.frame == "generated":  # the parametric frame per diameter (airframe.md)
            from copterlab.airframe import generated_airframe_mass

            self.airframe_mass = np.ascontiguousarray(generated_airframe_mass(d, n), float)
        else:
            self.airframe_mass = np.ascontiguousarray(
                airframe.airframe_mass(d, n, options.airframe_constants), float)
        self.area = np.ascontiguousarray(airframe.frontal_area(d, n), float)
        # Check 1 per (ESC, motor) pair, I_eMAX ≥ margin·I_mMAX: surviving motors per ESC.
        ok = prep.esc["imax"][:, None] >= options.esc_current_margin * prep.motor["imax"][None, :]
        self.pair_start = np.zeros(ok.shape[0] + 1, dtype=np.int64)
        np.cumsum(ok.sum(axis=1), out=self.pair_start[1:])
        self.pair_motor = np.ascontiguousarray(np.nonzero(ok)[1], dtype=np.int64)
        self.counts = np.zeros(_layout.N_CHECKS + 1, dtype=np.int64)
        self.best_value = np.full(_layout.N_OBJECTIVES, -np.inf)
        self.best_index = np.full(_layout.N_OBJECTIVES, -1, dtype=np.int64)
        self.best_rows = np.zeros((_layout.N_OBJECTIVES, _layout.N_METRICS))
        self.pos = 0
        self.overflowed = False
        self.drop_unknown_cost = False  # P uses cost: rows of unknown cost are not kept
        # METRICS: every metric per row; CRITERION: P's terms only (nothing else needs the
        # rows); NONE: nothing needs them, only count them
        self.row_output = _RowOutput.METRICS
        self.admitted = 0  # admissible sets counted without rows
        self.block_rows = len(prep.ids[2]) * len(prep.ids[3])  # most rows of one block
        self._parts = None

    def parts(self):
        """The kernel's read-only :class:`~copterlab.design._kernels.Parts` (built once)."""
        if self._parts is None:
            K, p = self.K, self.prep
            be_ok, bm_ok, _, mp_range = p.compatible
            self._parts = K.Parts(
                prop=_propellers(p.prop, self.airframe_mass, self.area),
                motor=_motors(p.motor),
                esc=K.Escs(*(p.esc[name] for name in K.Escs._fields)),
                battery=K.Batteries(*(p.battery[name] for name in K.Batteries._fields)),
                pairs=K.Pairs(self.pair_start, self.pair_motor, be_ok, bm_ok, mp_range),
                grid=K.ThetaGrid(p.speed_shape, p.sec, p.sqrt_sec, p.cos_grid),
                full=K.FullThrottleTable(*p.full_throttle))
        return self._parts

    @property
    def columns(self) -> dict:
        """Metric name → column of the rows :meth:`view` gives (every metric, or P's terms
        only with RowOutput.CRITERION)."""
        return _TERM_COLUMNS if self.row_output == _RowOutput.CRITERION else _M

    def view(self, rows, start, end):
        """The rows ``[start, end)`` of a row buffer as written by the kernel: a
        (k × N_METRICS) slice, or with RowOutput.CRITERION a (k × N_CRITERION) view of the
        P-term columns."""
        if self.row_output == _RowOutput.CRITERION:
            return _terms(rows)[:, start:end].T
        return rows[start:end]

    def _kept(self, rows, row_index, start, end) -> int:
        """Drop the rows P cannot use (unknown cost, when P has a cost term) from the
        buffer's ``[start, end)``; the new end."""
        if not self.drop_unknown_cost or end == start:
            return end
        cost = self.view(rows, start, end)[:, self.columns["cost_usd"]]
        known = ~np.isnan(cost)
        if known.all():
            return end
        k = int(known.sum())
        if self.row_output == _RowOutput.CRITERION:
            terms = _terms(rows)
            terms[:, start:start + k] = terms[:, start:end][:, known]
        else:
            rows[start:start + k] = rows[start:end][known]
        row_index[start:start + k] = row_index[start:end][known]
        return start + k

    def _call(self, b, stop, counts, best_value, best_index, best_rows, rows, row_index, start,
              row_output=None):
        K, p, o = self.K, self.prep, self.options
        settings = K.Settings(self.n, o.thesis_mode, o.battery_in_factor, self.method,
                              int(self.row_output if row_output is None else row_output),
                              p.opt, *self.cons)
        results = K.Results(counts, best_value, best_index, best_rows, rows, _terms(rows),
                            row_index)
        return K.search_blocks(settings, self.parts(), results, p.tables, p.compatible[2], b,
                               stop, start)

    def full_row(self, index: int) -> np.ndarray:
        """The metric row of the admissible set ``index`` (linear), when the pass wrote P's
        terms only: the kernel once more over its (battery, ESC) block, every metric
        written (the same code on the same inputs: the same row, bit for bit)."""
        per_block = self.block_rows
        rows = np.empty((per_block, _layout.N_METRICS))
        row_index = np.empty(per_block, dtype=np.int64)
        b = int(index) // per_block
        _, end = self._call(b, b + 1, np.zeros_like(self.counts),
                            np.full(_layout.N_OBJECTIVES, -np.inf),
                            np.full(_layout.N_OBJECTIVES, -1, dtype=np.int64),
                            np.zeros((_layout.N_OBJECTIVES, _layout.N_METRICS)), rows,
                            row_index, 0, _RowOutput.METRICS)
        at = np.flatnonzero(row_index[:end] == index)
        if len(at) != 1:  # cannot happen: the set was admitted in this block before
            raise CopterlabError(f"internal error: set {index} not found in its block")
        return rows[at[0]].copy()

    def _run_range(self, b, stop, on_rows, keep_rows) -> None:
        """Blocks [b, stop) in order on this thread, into the row buffer."""
        while b < stop:
            start = self.pos if (keep_rows and not self.overflowed) else 0
            b, end = self._call(b, stop, self.counts, self.best_value, self.best_index,
                                self.best_rows, self.rows, self.row_index, start)
            if self.row_output == _RowOutput.NONE:
                self.admitted += end - start
                continue
            if end > start:
                on_rows(self.view(self.rows, start, end), self.row_index[start:end])
            if keep_rows and not self.overflowed:
                end = self._kept(self.rows, self.row_index, start, end)
                self.pos = end
                if b < stop and end + self.block_rows > self.rows.shape[0]:
                    # the buffer is full: P needs a second pass
                    self.overflowed = True
                    self.pos = 0

    def _report(self, before: int) -> None:
        self.progress_state["done"] += int(self.counts.sum()) - before
        if self.progress is not None:
            self.progress(self.progress_state["done"], self.progress_state["total"])

    def run(self, on_rows, keep_rows: bool, threads: int = 1) -> None:
        """Every block through the kernel; ``on_rows(rows, index)`` after each call.

        With ``keep_rows`` the admissible rows accumulate in the buffer (``self.pos`` rows)
        until it is full (``self.overflowed``); otherwise each call writes from row 0.
        With ``threads=2`` the next chunk runs on a second thread (the kernel releases the
        GIL) into its own arrays and is merged after the current one, so every result is
        the same as with one thread.
        """
        p = self.prep
        blocks_total = len(p.ids[0]) * len(p.ids[1])
        b = 0
        if threads <= 1:
            while b < blocks_total:
                before = int(self.counts.sum())
                stop = min(blocks_total, b + self.blocks_per_call)
                self._run_range(b, stop, on_rows, keep_rows)
                b = stop
                self._report(before)
            return
        import threading

        scratch_rows, scratch_index = _take_buffer(self.rows.shape[0], _layout.N_METRICS)
        worker = None
        try:
            while b < blocks_total:
                before = int(self.counts.sum())
                stop_a = min(blocks_total, b + self.blocks_per_call)
                stop_b = min(blocks_total, stop_a + self.blocks_per_call)
                other = {"counts": np.zeros_like(self.counts),
                         "value": np.full(_layout.N_OBJECTIVES, -np.inf),
                         "index": np.full(_layout.N_OBJECTIVES, -1, dtype=np.int64),
                         "rows": np.zeros((_layout.N_OBJECTIVES, _layout.N_METRICS))}

                def work(_o=other, _b=stop_a, _s=stop_b):
                    _o["next"], _o["end"] = self._call(
                        _b, _s, _o["counts"], _o["value"], _o["index"], _o["rows"],
                        scratch_rows, scratch_index, 0)

                worker = threading.Thread(target=work, daemon=True) if stop_a < stop_b else None
                if worker is not None:
                    worker.start()
                try:
                    self._run_range(b, stop_a, on_rows, keep_rows)
                finally:
                    if worker is not None:
                        worker.join()
                b = stop_a
                if worker is not None:
                    self._merge(other, scratch_rows, scratch_index, on_rows, keep_rows)
                    b = other["next"]
                self._report(before)
        finally:
            if worker is None or not worker.is_alive():  # never pool a buffer still in use
                _return_buffer(scratch_rows, scratch_index)

    def _merge(self, other, rows, row_index, on_rows, keep_rows) -> None:
        """Fold the results of a later chunk into this run (strictly better replaces)."""
        self.counts += other["counts"]
        better = other["value"] > self.best_value
        self.best_value[better] = other["value"][better]
        self.best_index[better] = other["index"][better]
        self.best_rows[better] = other["rows"][better]
        end = other["end"]
        if self.row_output == _RowOutput.NONE:
            self.admitted += end
            return
        if end == 0:
            return
        on_rows(self.view(rows, 0, end), row_index[:end])
        end = self._kept(rows, row_index, 0, end)
        if keep_rows and not self.overflowed:
            if self.pos + end <= self.rows.shape[0]:
                if self.row_output == _RowOutput.CRITERION:
                    _terms(self.rows)[:, self.pos:self.pos + end] = _terms(rows)[:, :end]
                else:
                    self.rows[self.pos:self.pos + end] = rows[:end]
                self.row_index[self.pos:self.pos + end] = row_index[:end]
                self.pos += end
            else:
                self.overflowed = True
                self.pos = 0

    def finish(self, res: RotorSearchResult) -> None:
        c = self.counts
        res.rejected_by_check = {name: int(c[q]) for q, name in enumerate(CHECK_NAMES)}
        res.feasible_sets = int(c[len(CHECK_NAMES)])
        res.evaluated_sets = int(c.sum())
        for o, name in enumerate(OBJECTIVES):
            if self.best_index[o] >= 0:
                res.best[name] = _set_result(self.prep, self.n, self.best_index[o],
                                             self.best_rows[o])


def _criterion_maxima(best_value, best_index) -> np.ndarray:
    """p_max of the six P terms from the per-objective bests (cost term: min cost)."""
    if best_index[0] < 0:
        return np.zeros(6)
    o = {name: q for q, name in enumerate(OBJECTIVES)}
    return np.array([best_value[o["max_hover_endurance"]], -best_value[o["min_cost"]],
                     best_value[o["max_efficiency"]], best_value[o["max_payload"]],
                     best_value[o["max_speed"]], best_value[o["max_distance"]]])


def _criterion(rows: np.ndarray, weights, maxima: np.ndarray, columns=_M) -> np.ndarray:
    """P of eq 3.46 for admissible rows: Σ w·p/p_max / Σ w; a term with p_max = 0 adds 0.
    ``columns``: metric name → column of ``rows`` (every metric, or P's terms only)."""
    from copterlab.design._kernels import criterion_values

    columns = np.array([columns[name] for name in CRITERION_TERMS], dtype=np.int64)
    return criterion_values(rows, np.asarray(weights, dtype=float),
                            np.asarray(maxima, dtype=float), columns,
                            CRITERION_TERMS.index("cost_usd"))


class _KnownCostMaxima:
    """The p_max of the six P terms over the admissible sets of known cost (P skips the
    others, so its scale is theirs: as if the unknown-cost sets were not in the catalog)."""

    def __init__(self):
        self.values = None

    def add(self, rows, columns=_M) -> None:
        if len(rows) == 0:
            return
        cols = [columns[name] for name in CRITERION_TERMS]
        best = rows[:, cols].max(axis=0)
        best[CRITERION_TERMS.index("cost_usd")] = rows[:, columns["cost_usd"]].min()
        if self.values is None:
            self.values = best
        else:
            c = CRITERION_TERMS.index("cost_usd")
            cost = min(self.values[c], best[c])
            self.values = np.maximum(self.values, best)
            self.values[c] = cost

    def maxima(self) -> np.ndarray:
        return np.zeros(6) if self.values is None else self.values.copy()


class _BestCriterion:
    """The admissible row with the largest P; ties go to the smaller loop index."""

    def __init__(self):
        self.value = -np.inf
        self.index = -1
        self.row = None

    def add(self, rows, idx, p) -> None:
        if len(p) == 0:
            return
        # first maximiser: rows arrive in loop order (-inf, unknown cost: never picked)
        a = int(np.argmax(p))
        if p[a] > self.value:
            self.value = float(p[a])
            self.index = int(idx[a])
            self.row = rows[a].copy()

    def result(self, prep, n, run=None):
        """The pick; ``run``: the :class:`_KernelRun` whose rows held P's terms only, which
        recomputes the pick's metric row."""
        if self.index < 0:
            return None
        row = self.row
        if run is not None and run.row_output == _RowOutput.CRITERION:
            row = run.full_row(self.index)
        return _set_result(prep, n, self.index, row, self.value)


def _objective_values(name: str, rows: np.ndarray) -> np.ndarray:
    metric, per_cost, sign = _OBJECTIVE_DEF[name]
    x = rows[:, _M[metric]]
    if per_cost:
        x = x / rows[:, _M["cost_usd"]]
    return sign * x


class _TopK:
    """The k best rows by an objective; ties go to the smaller loop index."""

    def __init__(self, k: int, by: str):
        self.k = k
        self.by = by
        self.values = np.zeros(0)
        self.index = np.zeros(0, dtype=np.int64)
        self.rows = np.zeros((0, len(METRIC_NAMES)))

    def add(self, rows, idx, criterion) -> None:
        if self.k == 0:
            return
        if self.by == CRITERION:
            if criterion is None:
                return
            v = criterion
        else:
            v = _objective_values(self.by, rows)
        known = ~np.isnan(v)  # a per-cost objective of a set of unknown cost: skipped
        if not known.all():
            v, idx, rows = v[known], idx[known], rows[known]
        if len(v) > self.k:
            # candidates: every row at least as good as the k-th best of the batch (ties
            # included), then the exact order (value desc, index asc) among those only
            kth = np.partition(v, len(v) - self.k)[len(v) - self.k]
            part = np.flatnonzero(v >= kth)
            part = part[np.lexsort((idx[part], -v[part]))][: self.k]
            v, idx, rows = v[part], idx[part], rows[part]
        values = np.concatenate([self.values, v])
        index = np.concatenate([self.index, idx])
        allrows = np.concatenate([self.rows, rows])
        order = np.lexsort((index, -values))[: self.k]
        self.values, self.index, self.rows = values[order], index[order], allrows[order]

    def results(self, prep, n, weights, maxima) -> list:
        if self.k == 0 or len(self.index) == 0:
            return []
        p = _criterion(self.rows, weights, maxima)
        return [_set_result(prep, n, i, r, c)
                for i, r, c in zip(self.index, self.rows, p, strict=True)]


class _ParetoFront:
    """Non-dominated admissible rows over the chosen objectives, merged chunk by chunk."""

    def __init__(self, objectives):
        self.objectives = tuple(objectives)
        self.cols = np.array([_M[o.metric] for o in self.objectives], dtype=np.int64)
        self.signs = np.array([1.0 if o.sense == "max" else -1.0 for o in self.objectives])
        self.n = 0
        self._alloc(256)

    def _alloc(self, cap: int) -> None:
        d = max(1, len(self.objectives))
        values = np.empty((cap, d))
        index = np.empty(cap, dtype=np.int64)
        rows = np.empty((cap, len(METRIC_NAMES)))
        if self.n:
            values[: self.n] = self.values[: self.n]
            index[: self.n] = self.index[: self.n]
            rows[: self.n] = self.rows[: self.n]
        self.values, self.index, self.rows = values, index, rows

    def add(self, rows, idx) -> None:
        if not self.objectives:
            return
        from copterlab.design._kernels import pareto_insert

        known = ~np.isnan(rows[:, self.cols]).any(axis=1)  # unknown cost on a cost axis
        if not known.all():
            rows, idx = np.ascontiguousarray(rows[known]), np.ascontiguousarray(idx[known])

        start = 0
        while True:
            self.n, start = pareto_insert(rows, idx, start, self.cols, self.signs, self.values,
                                          self.index, self.rows, self.n)
            if start >= len(idx):
                return
            self._alloc(2 * len(self.index))

    def results(self, prep, n, weights, maxima) -> list:
        """The front in loop order, each set with its P."""
        order = np.argsort(self.index[: self.n], kind="stable")
        rows = self.rows[order]
        p = _criterion(rows, weights, maxima) if len(order) else np.zeros(0)
        return [_set_result(prep, n, self.index[q], rows[a], p[a])
                for a, q in enumerate(order)]


class _FirstPassRows:
    """What the first kernel pass does with the admissible rows of one rotor count, in
    process (:func:`search`) and per block range on a cluster (:func:`search_block_range`):
    counts (all, of unknown cost), P's known-cost maxima, the sample, the Pareto front,
    the top k (not by P) and the Parquet rows. ``plan``: a :class:`_Plan` or
    :class:`SearchPlan` (``pareto``, ``top``, ``top_by``, ``unknown_cost``,
    ``criterion_uses_cost``)."""

    def __init__(self, n: int, prep, plan, sample, writer, columns=_M) -> None:
        self.n, self.prep, self.plan, self.sample, self.writer = n, prep, plan, sample, writer
        self.columns = columns  # metric name → column of the rows (all, or P's terms only)
        self.front = _ParetoFront(plan.pareto)
        self.topk = _TopK(plan.top, plan.top_by)
        self.known = _KnownCostMaxima()
        self.admissible = 0
        self.unknown_cost_sets = 0
        self.dims = tuple(len(x) for x in prep.ids[1:])

    def __call__(self, r, idx) -> None:
        self.admissible += len(idx)
        if self.plan.unknown_cost:
            unknown = np.isnan(r[:, self.columns["cost_usd"]])
            self.unknown_cost_sets += int(unknown.sum())
            if self.plan.criterion_uses_cost:
                self.known.add(r[~unknown], self.columns)
        self.sample.add(r, idx)
        self.front.add(r, idx)
        self.topk.add(r, idx, None)
        if self.writer is not None:
            self.writer.write(self.n, r, idx, self.prep.ids, self.dims)


class _Sample:
    """Uniform random sample of at most ``k`` rows (bottom-k of random keys), in loop order."""

    def __init__(self, k: int, seed: int):
        self.k = k
        self.rng = np.random.default_rng(seed)
        self.keys = np.zeros(0)
        self.index = np.zeros(0, dtype=np.int64)
        self.rows = np.zeros((0, len(METRIC_NAMES)))

    def add(self, rows, idx) -> None:
        if self.k == 0:
            return
        keys = np.concatenate([self.keys, self.rng.random(len(idx))])
        index = np.concatenate([self.index, idx])
        allrows = np.concatenate([self.rows, rows])
        if len(keys) > self.k:
            keep = np.argpartition(keys, self.k - 1)[: self.k]
            keys, index, allrows = keys[keep], index[keep], allrows[keep]
        self.keys, self.index, self.rows = keys, index, allrows

    def table(self, prep, n):
        if self.k == 0:
            return None
        import pandas as pd

        order = np.argsort(self.index, kind="stable")
        index, rows = self.index[order], self.rows[order]
        ne, nm, npr = (len(x) for x in prep.ids[1:])
        r = index % npr
        k = (index // npr) % nm
        j = (index // (npr * nm)) % ne
        i = index // (npr * nm * ne)
        data = {"rotors": np.full(len(index), n), "battery": prep.ids[0][i],
                "esc": prep.ids[1][j], "motor": prep.ids[2][k], "propeller": prep.ids[3][r]}
        data.update({name: rows[:, c] for c, name in enumerate(METRIC_NAMES)})
        return pd.DataFrame(data)


class _ParquetSink:
    """Streams admissible rows to a Parquet file written atomically (temp file + rename).

    An unwritable path raises a CopterlabError ``"cannot write PATH: reason"`` here, before
    the search starts; a write that fails later (disk full) raises one too and leaves the
    target unchanged.
    """

    def __init__(self, path):
        import pyarrow as pa

        from copterlab.io import _clean_stale, _tmp_prefix, check_writable

        self.path = check_writable(path)
        self.failed = False
        _clean_stale(self.path)
        try:
            fd, tmp = tempfile.mkstemp(prefix=_tmp_prefix(self.path), suffix=".tmp",
                                       dir=self.path.parent)
        except OSError as e:
            raise CopterlabError(f"cannot write {self.path}: {e.strerror or e}") from None
        os.close(fd)
        self.tmp = Path(tmp)
        fields = [pa.field(name, pa.int64()) for name in
                  ("rotors", "battery", "esc", "motor", "propeller")]
        fields += [pa.field(name, pa.float64()) for name in METRIC_NAMES]
        self.schema = pa.schema(fields)
        self.writer = None

    def write(self, n, rows, idx, ids, dims) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        ne, nm, npr = dims
        r = idx % npr
        k = (idx // npr) % nm
        j = (idx // (npr * nm)) % ne
        i = idx // (npr * nm * ne)
        cols = [np.full(len(idx), n, dtype=np.int64), ids[0][i], ids[1][j], ids[2][k],
                ids[3][r]]
        cols += [rows[:, c].copy() for c in range(rows.shape[1])]
        table = pa.Table.from_arrays(cols, schema=self.schema)
        try:
            if self.writer is None:
                self.writer = pq.ParquetWriter(self.tmp, self.schema)
            self.writer.write_table(table)
        except OSError as e:
            self._fail(e)

    def close(self, complete: bool = True) -> None:
        """Finish the file: renamed to the target, or, when the search was interrupted
        (``complete=False``), to ``NAME.partial.parquet`` beside it (the last complete file
        is kept)."""
        import pyarrow.parquet as pq

        from copterlab.io import _new_file_mode

        if not complete:
            self.path = self.path.with_name(f"{self.path.stem}.partial{self.path.suffix}")

        if self.failed:  # the error was raised by write(); nothing left to finish
            return
        try:
            if self.writer is None:
                self.writer = pq.ParquetWriter(self.tmp, self.schema)
            self.writer.close()
            os.chmod(self.tmp, _new_file_mode())  # mkstemp makes 0600; the usual mode
            os.replace(self.tmp, self.path)
        except OSError as e:
            self._fail(e)

    def _fail(self, error: OSError) -> None:
        self.failed = True
        try:
            if self.writer is not None:
                self.writer.close()
        except OSError:
            pass
        self.tmp.unlink(missing_ok=True)
        raise CopterlabError(f"cannot write {self.path}: {error.strerror or error}") from None


# --------------------------------------------------------------------------------------
# Block-range entry for the distributed search (copterlab.design.distributed, issue 14).
#
# The set space of one rotor count is the (battery, ESC) blocks 0 … n_battery·n_esc − 1 in
# loop order. ``search_block_range`` evaluates the blocks [start, stop) with the kernel and
# the reducers of :func:`search` and returns them as a :class:`BlockResult`;
# :class:`BlockReducer` merges block results in any order (ties by the linear index, as in
# loop order), so the merged result equals :func:`search`'s. The decision criterion P needs
# the maxima over every block, so it is a second phase: ``search_block_range(..., maxima=)``
# (kernel) or ``criterion_from_rows`` (a block's written Parquet part, no kernel).

BLOCK_BUFFER_ROWS = 1 << 18
"""Rows of a block task's row buffer (at least one block's): 36 MB, bounded per worker."""

_BLOCK_FIELDS = ("counts", "best_value", "best_index", "best_rows", "admissible",
                 "unknown_cost", "known_maxima", "front_index", "front_rows", "top_index",
                 "top_rows", "sample_keys", "sample_index", "sample_rows", "p_value",
                 "p_index", "p_row", "ptop_values", "ptop_index", "ptop_rows", "visited")


class SearchPlan:
    """The arguments of one search, checked as :func:`search` checks them, and the kernel
    arrays of the catalog (prepared lazily, once per process; not pickled, so a plan is
    cheap to send to workers).

    Parameters
    ----------
    catalog, rotors, options
        As for :func:`search`.
    query : SearchQuery or None
        The keywords of :func:`search` that say what is asked for (``SearchQuery()``: its
        defaults).
    theta_search : "fast" or "scan"
        As ``SearchExecution.theta_search``.
    parquet : bool
        Whether every admissible row is written, which makes the kernel produce rows even
        when nothing else needs them.
    """

    def __init__(self, catalog, rotors=(3, 4, 6), options=None, query=None, *,
                 theta_search="fast", parquet=False):

        options = options if options is not None else DesignOptions()
        q = query if query is not None else SearchQuery()
        rotor_list = _rotor_list(rotors)  # the argument checks of search()
        SearchExecution(theta_search=theta_search)  # its check
        pobj, top = q.pareto, q.top
        self.catalog, self.rotors, self.options = catalog, tuple(rotor_list), options
        self.requested_weights = q.weights
        self.requirements = q.requirements
        self.pareto, self.top, self.top_by = pobj, int(top), q.top_by
        self.method = int(_layout.Theta[theta_search.upper()])
        self.sample_rows, self.seed, self.parquet = int(q.sample_rows), int(q.seed), bool(parquet)
        self._prep = None
        prep = self.prep
        costs = [t["cost"] for t in (prep.prop, prep.motor, prep.esc, prep.battery)]
        self.unknown_cost = any(np.isnan(c).any() for c in costs)
        all_unknown = any(np.isnan(c).all() for c in costs)
        w = self.requested_weights
        cost_weight = CRITERION_TERMS.index("cost_usd")
        if all_unknown and w[cost_weight] > 0 and sum(w) > w[cost_weight]:
            w = tuple(0.0 if k == cost_weight else v for k, v in enumerate(w))
        self.weights = w
        self.criterion_uses_cost = w[cost_weight] > 0
        self.need_rows = (bool(top) or self.sample_rows > 0 or self.parquet
                          or not (all_unknown and self.criterion_uses_cost)
                          or (bool(pobj) and not (all_unknown and any(
                              o.metric == "cost_usd" for o in pobj))))
        self.dims = tuple(len(x) for x in prep.ids)

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_prep"] = None
        return state

    @property
    def prep(self) -> _Prepared:
        if self._prep is None:
            self._prep = _prepare(self.catalog, self.options)
        return self._prep

    @property
    def blocks(self) -> int:
        """(battery, ESC) blocks per rotor count."""
        return self.dims[0] * self.dims[1]

    @property
    def block_sets(self) -> int:
        """Sets per block (motors × propellers)."""
        return self.dims[2] * self.dims[3]

    def constraints(self):
        return (np.array([_M[r.metric] for r in self.requirements], dtype=np.int64),
                np.array([_OPS[r.op] for r in self.requirements], dtype=np.int64),
                np.array([float(r.value) for r in self.requirements], dtype=float))


@dataclass
class BlockResult:
    """The partial reducers of the blocks [start, stop) of one rotor count (numpy arrays and
    ints only, so it pickles and saves as .npz). Phase 1 fills the counts, bests, front, top
    k (not by P), sample and P's known-cost maxima; phase 2 fills ``p_*`` and ``ptop_*``."""

    rotors: int
    start: int
    stop: int
    counts: np.ndarray | None = None
    best_value: np.ndarray | None = None
    best_index: np.ndarray | None = None
    best_rows: np.ndarray | None = None
    admissible: int = 0
    unknown_cost: int = 0
    known_maxima: np.ndarray | None = None
    front_index: np.ndarray | None = None
    front_rows: np.ndarray | None = None
    top_index: np.ndarray | None = None
    top_rows: np.ndarray | None = None
    sample_keys: np.ndarray | None = None
    sample_index: np.ndarray | None = None
    sample_rows: np.ndarray | None = None
    p_value: float = -math.inf
    p_index: int = -1
    p_row: np.ndarray | None = None
    ptop_values: np.ndarray | None = None
    ptop_index: np.ndarray | None = None
    ptop_rows: np.ndarray | None = None
    visited: int = 0  # kernel block calls made for this result (0: from a Parquet part)
    cpu_seconds: float = 0.0  # thread CPU time of the task that made it [s]
    pid: int = 0  # its process

    def to_arrays(self) -> dict:
        out = {"rotors": np.int64(self.rotors), "start": np.int64(self.start),
               "stop": np.int64(self.stop)}
        for name in _BLOCK_FIELDS:
            value = getattr(self, name)
            if value is not None:
                out[name] = np.asarray(value)
        return out

    @classmethod
    def from_arrays(cls, arrays) -> BlockResult:
        res = cls(int(arrays["rotors"]), int(arrays["start"]), int(arrays["stop"]))
        for name in _BLOCK_FIELDS:
            if name in arrays:
                value = np.asarray(arrays[name])
                setattr(res, name, value.item() if value.ndim == 0 else value)
        return res


def _merge_known_maxima(a, b):
    if a is None:
        return b
    if b is None:
        return a
    c = CRITERION_TERMS.index("cost_usd")
    out = np.maximum(a, b)
    out[c] = min(a[c], b[c])
    return out


def search_block_range(plan: SearchPlan, n: int, start: int, stop: int, *,
                       maxima=None, parquet_path=None) -> BlockResult:
    """Evaluate the (battery, ESC) blocks ``start ≤ b < stop`` of rotor count ``n``.

    Parameters
    ----------
    plan : SearchPlan
    n : int
        Rotor count (one of ``plan.rotors``).
    start, stop : int
        Block range, 0 ≤ start < stop ≤ ``plan.blocks``; sets ``start·block_sets`` to
        ``stop·block_sets`` in loop order.
    maxima : array of 6 floats or None
        None: phase 1 (counts, bests, Pareto front, top k, sample, P's maxima). Else the
        p_max of P over every block (from :meth:`BlockReducer.criterion_maxima`): phase 2,
        the best set by P and the top k by P.
    parquet_path : path or None
        Phase 1: write the block's admissible rows to this Parquet file (atomically).

    Returns
    -------
    BlockResult
    """

    if not (0 <= start < stop <= plan.blocks):
        raise CopterlabError(f"block range [{start}, {stop}) is outside 0..{plan.blocks}")
    prep = plan.prep
    nb, ne, nm, npr = plan.dims
    rows, row_index = _take_buffer(max(BLOCK_BUFFER_ROWS, nm * npr), _layout.N_METRICS)
    setup = _RunSetup(plan.method, plan.constraints(), rows, row_index, stop - start, None,
                      {"done": 0, "total": 0})
    run = _KernelRun(prep, n, plan.options, setup)
    run.drop_unknown_cost = plan.criterion_uses_cost and plan.unknown_cost
    res = BlockResult(n, start, stop)
    calls = {"n": 0}
    call = run._call

    def counted(*args, _call=call):
        calls["n"] += 1
        return _call(*args)

    run._call = counted
    try:
        if maxima is None:
            run.row_output = _RowOutput.METRICS if plan.need_rows else _RowOutput.NONE
            sample = _Sample(plan.sample_rows, 0)
            sample.rng = np.random.default_rng([plan.seed + n, start])
            writer = _ParquetSink(parquet_path) if parquet_path is not None else None
            pass1 = _FirstPassRows(n, prep, plan, sample, writer)
            front, topk, known = pass1.front, pass1.topk, pass1.known
            try:
                run._run_range(start, stop, pass1, keep_rows=False)
            except BaseException:
                if writer is not None:
                    writer.close(False)
                    writer.path.unlink(missing_ok=True)
                raise
            if writer is not None:
                writer.close(True)
            res.admissible, res.unknown_cost = pass1.admissible, pass1.unknown_cost_sets
            if run.row_output == _RowOutput.NONE:
                res.admissible = res.unknown_cost = run.admitted
            res.counts = run.counts.copy()
            res.best_value, res.best_index = run.best_value.copy(), run.best_index.copy()
            res.best_rows = run.best_rows.copy()
            res.known_maxima = known.values
            res.front_index = front.index[:front.n].copy()
            res.front_rows = front.rows[:front.n].copy()
            res.top_index, res.top_rows = topk.index, topk.rows
            res.sample_keys, res.sample_index = sample.keys, sample.index
            res.sample_rows = sample.rows
        else:
            maxima = np.asarray(maxima, dtype=float)
            acc = _CriterionPartial(plan, maxima)
            run.row_output = _RowOutput.METRICS

            def on_rows(r, idx):
                acc.add(r, idx, run.drop_unknown_cost)

            run._run_range(start, stop, on_rows, keep_rows=False)
            acc.store(res)
    finally:
        _return_buffer(rows, row_index)
    res.visited = calls["n"]
    return res


class _CriterionPartial:
    """Phase 2 of a block: the best set by P and the top k by P over its admissible rows."""

    def __init__(self, plan, maxima):
        self.plan, self.maxima = plan, maxima
        self.best = _BestCriterion()
        self.topk = _TopK(plan.top, plan.top_by) if plan.top_by == CRITERION else None

    def add(self, r, idx, drop_unknown_cost) -> None:
        if drop_unknown_cost:  # as search() keeps them: P cannot use unknown-cost rows
            known = ~np.isnan(r[:, _M["cost_usd"]])
            if not known.all():
                r, idx = r[known], idx[known]
        p = _criterion(r, self.plan.weights, self.maxima)
        self.best.add(r, idx, p)
        if self.topk is not None:
            self.topk.add(r, idx, p)

    def store(self, res: BlockResult) -> None:
        res.p_value, res.p_index = self.best.value, self.best.index
        res.p_row = self.best.row
        if self.topk is not None:
            res.ptop_values, res.ptop_index = self.topk.values, self.topk.index
            res.ptop_rows = self.topk.rows


def criterion_from_rows(plan: SearchPlan, n: int, start: int, stop: int, parquet_path,
                        maxima) -> BlockResult:
    """Phase 2 of the blocks [start, stop) from their Parquet part (written by phase 1)
    instead of the kernel: the same rows, so the same P, best and top k by P."""
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(parquet_path)
    except (OSError, ValueError) as e:
        raise CopterlabError(f"cannot read {parquet_path}: {e}") from None
    ids = plan.prep.ids
    nb, ne, nm, npr = plan.dims
    pos = []
    for q, name in enumerate(("battery", "esc", "motor", "propeller")):
        values = table.column(name).to_numpy()
        p = np.searchsorted(ids[q], values)
        if len(values) and (np.any(p >= len(ids[q])) or np.any(ids[q][np.minimum(
                p, len(ids[q]) - 1)] != values)):
            raise CopterlabError(f"{parquet_path}: column {name!r} holds ids that are not "
                                 f"in the catalog (a part of another search?)")
        pos.append(p.astype(np.int64))
    idx = ((pos[0] * ne + pos[1]) * nm + pos[2]) * npr + pos[3]
    if len(idx) and not (start * nm * npr <= idx.min() and idx.max() < stop * nm * npr):
        raise CopterlabError(f"{parquet_path}: rows outside blocks [{start}, {stop})")
    rows = np.empty((len(idx), len(METRIC_NAMES)))
    for c, name in enumerate(METRIC_NAMES):
        rows[:, c] = table.column(name).to_numpy()
    acc = _CriterionPartial(plan, np.asarray(maxima, dtype=float))
    acc.add(rows, idx, plan.criterion_uses_cost and plan.unknown_cost)
    res = BlockResult(n, start, stop)
    acc.store(res)
    return res


def block_ids_unique(plan: SearchPlan) -> bool:
    """Whether every table's ids are unique (ids then name a set's linear index, which
    :func:`criterion_from_rows` needs)."""
    return all(len(np.unique(x)) == len(x) for x in plan.prep.ids)


class BlockReducer:
    """Merges the :class:`BlockResult` of every block range of one rotor count, in any
    order, into the :class:`RotorSearchResult` :func:`search` returns (ties by the linear
    index: the first set in loop order wins, as in :func:`search`)."""

    def __init__(self, plan: SearchPlan, n: int):

        self.plan, self.n = plan, n
        self.counts = np.zeros(_layout.N_CHECKS + 1, dtype=np.int64)
        self.best_value = np.full(_layout.N_OBJECTIVES, -np.inf)
        self.best_index = np.full(_layout.N_OBJECTIVES, -1, dtype=np.int64)
        self.best_rows = np.zeros((_layout.N_OBJECTIVES, _layout.N_METRICS))
        self.admissible = self.unknown_cost = 0
        self.known_maxima = None
        self.front = _ParetoFront(plan.pareto)
        self.topk = _TopK(plan.top, plan.top_by)
        self.sample = _Sample(plan.sample_rows, 0)
        self.p_value, self.p_index, self.p_row = -math.inf, -1, None
        self.ptop = _TopK(plan.top, plan.top_by) if plan.top_by == CRITERION else None
        self.ptop_parts = 0

    def add(self, part: BlockResult) -> None:
        """Fold in the phase-1 results of one block range."""
        self.counts += part.counts
        for o in range(len(self.best_value)):
            i = part.best_index[o]
            if i < 0:
                continue
            v = part.best_value[o]
            if v > self.best_value[o] or (v == self.best_value[o] and i < self.best_index[o]):
                self.best_value[o], self.best_index[o] = v, i
                self.best_rows[o] = part.best_rows[o]
        self.admissible += int(part.admissible)
        self.unknown_cost += int(part.unknown_cost)
        self.known_maxima = _merge_known_maxima(self.known_maxima, part.known_maxima)
        if len(part.front_index):
            self.front.add(np.ascontiguousarray(part.front_rows),
                           np.ascontiguousarray(part.front_index))
        if len(part.top_index):
            self.topk.add(part.top_rows, part.top_index, None)
        if self.sample.k and len(part.sample_index):
            keys = np.concatenate([self.sample.keys, part.sample_keys])
            index = np.concatenate([self.sample.index, part.sample_index])
            rows = np.concatenate([self.sample.rows, part.sample_rows])
            if len(keys) > self.sample.k:
                keep = np.argpartition(keys, self.sample.k - 1)[: self.sample.k]
                keys, index, rows = keys[keep], index[keep], rows[keep]
            self.sample.keys, self.sample.index, self.sample.rows = keys, index, rows

    def criterion_maxima(self) -> np.ndarray:
        """p_max of the six P terms over every block (after every :meth:`add`)."""
        if self.plan.unknown_cost and self.plan.criterion_uses_cost:
            return np.zeros(6) if self.known_maxima is None else self.known_maxima.copy()
        return _criterion_maxima(self.best_value, self.best_index)

    @property
    def needs_criterion(self) -> bool:
        """Whether phase 2 has anything to rank (False: no block wrote rows)."""
        return self.plan.need_rows

    def add_criterion(self, part: BlockResult) -> None:
        """Fold in the phase-2 results (P) of one block range."""
        if part.p_index >= 0 and (part.p_value > self.p_value or (
                part.p_value == self.p_value and part.p_index < self.p_index)):
            self.p_value, self.p_index, self.p_row = part.p_value, part.p_index, part.p_row
        if self.ptop is not None and part.ptop_index is not None and len(part.ptop_index):
            self.ptop.add(part.ptop_rows, part.ptop_index, part.ptop_values)

    def result(self, evaluated_all: bool = True) -> RotorSearchResult:
        """The merged result (P included when :meth:`add_criterion` saw every block)."""
        plan, prep, n = self.plan, self.plan.prep, self.n
        nb, ne, nm, npr = plan.dims
        res = RotorSearchResult(rotors=n, total_sets=nb * ne * nm * npr)
        res.best = {name: None for name in OBJECTIVES + (CRITERION,)}
        c = self.counts
        res.rejected_by_check = {name: int(c[q]) for q, name in enumerate(CHECK_NAMES)}
        res.feasible_sets = int(c[len(CHECK_NAMES)])
        res.evaluated_sets = int(c.sum())
        for o, name in enumerate(OBJECTIVES):
            if self.best_index[o] >= 0:
                res.best[name] = _set_result(prep, n, self.best_index[o], self.best_rows[o])
        res.admissible_sets, res.unknown_cost_sets = self.admissible, self.unknown_cost
        maxima = self.criterion_maxima()
        res.criterion_maxima = dict(zip(CRITERION_TERMS, maxima.tolist(), strict=True))
        res.pareto = self.front.results(prep, n, plan.weights, maxima)
        res.sample = self.sample.table(prep, n)
        if self.p_index >= 0:
            res.best[CRITERION] = _set_result(prep, n, self.p_index, self.p_row, self.p_value)
        top = self.ptop if self.ptop is not None else self.topk
        res.top = top.results(prep, n, plan.weights, maxima)
        return res
