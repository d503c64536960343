"""Propeller coefficients from the formula, the UIUC refit or measured data, in one place.

Conventions (thesis eqs 3.3, 3.4, 3.5, ``copterlab.physics.propeller``): T = C_T·ρ·n²·D⁴ and
M = C_M·ρ·n²·D⁵ with n = ω/2π in rev/s. The UIUC tables use the same C_T and
C_P = P/(ρ·n³·D⁵); since P = M·ω = 2π·n·M, C_M = C_P/2π.

Three propeller models share one small interface (``diameter_m``, ``thrust_coeff_at(ω)``,
``torque_coeff_at(ω)``):

- :class:`ConstantPropeller`: speed-independent coefficients, from the thesis formula with
  Table 2 constants (``model="formula"``), with the UIUC refit constants
  (``model="refit"``, :data:`copterlab.measured.propeller_fit.UIUC_REFIT_CONSTANTS`), from
  the empirical static model fitted to the UIUC data (``model="fitted"``,
  :data:`copterlab.measured.propeller_fit.UIUC_FITTED_CONSTANTS`), or given directly (a
  thrust-stand calibration).
- :class:`MeasuredPropeller`: C_T(ω), C_M(ω) tabulated against speed, linearly
  interpolated, clamped to the end values outside the measured range (``model="measured"``).

:func:`propeller_model` picks one for a propeller; :func:`design_coefficients` turns the
design option ``propeller_coefficients`` into packed tables (the entry point for evaluation,
the search and the mission vehicle; :func:`pack_coefficients` and
:func:`catalog_coefficients` are its building blocks); :func:`speed_for_thrust` inverts the
thrust law (eq 3.5) with either model. Nothing here does I/O except
:func:`read_catalog_measured` and :func:`write_measured_propellers`, which read and write
the ``measured_propellers.csv`` file of a catalog folder (UIUC shape, linked to catalog
rows by ``name``).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from copterlab.measured import MeasuredDataError
from copterlab.physics import propeller as prop
from copterlab.physics.coefficient_table import speed_for_thrust_table, table_coefficient
from copterlab.physics.constants import (
    FittedPropellerConstants,
    PropellerConstants,
    PropellerSeriesOffsets,
)
from copterlab.units import INCH, RPM

PropellerModelName = Literal["formula", "refit", "fitted", "measured", "auto"]
"""``formula``: thesis eqs 3.3, 3.4, 3.5 with Table 2 constants; ``refit``: the same formula with
the constants refitted to the UIUC data; ``fitted``: the empirical static model fitted to the
UIUC data (``physics.propeller.fitted_thrust_coefficient``); ``measured``: the propeller's
measured table (error if it has none); ``auto``: measured where a table exists, else the
fallback model."""

MODELS: tuple[str, ...] = ("formula", "refit", "fitted", "measured", "auto")

FALLBACK_MODELS: tuple[str, ...] = ("formula", "refit", "fitted")
"""Constant models that ``auto`` may fall back to."""

FallbackName = Literal["formula", "refit", "fitted"]

MEASURED_FILE = "measured_propellers.csv"
"""Name of the measured-coefficient table inside a catalog folder."""

SPEED_MERGE_TOLERANCE = 0.01
"""Samples whose speeds differ by less than this fraction are averaged into one table
point, so that the table's speeds strictly increase [-]."""

@dataclass(frozen=True)
class ConstantPropeller:
    """A propeller with speed-independent coefficients.

    Attributes
    ----------
    name : str
        Label for messages and reports.
    diameter_m : float
        Diameter D [m].
    pitch_m : float
        Pitch H [m].
    blades : int
        Number of blades B [-].
    thrust_coeff : float
        C_T [-] (T = C_T·ρ·n²·D⁴, n in rev/s).
    torque_coeff : float
        C_M [-] (M = C_M·ρ·n²·D⁵).
    source : str
        Where the coefficients come from (``"formula"``, ``"refit"``, ``"calibration"``,
        ``"fitted"``, ``"fitted-series"``).
    trend : tuple of float
        The speed trend (a_T, a_M, X0, X_lo, X_hi) of the fitted model
        (``physics.constants.FittedPropellerConstants``): C(ω) = C·(clip(n·D²)/X0)^a,
        ``thrust_coeff`` and ``torque_coeff`` being C0 at X0; () (default): constant.
    """

    name: str
    diameter_m: float
    pitch_m: float
    blades: int
    thrust_coeff: float
    torque_coeff: float
    source: str = "formula"
    trend: tuple = ()

    is_constant = True
    """No table (``thrust_coeff``, ``torque_coeff`` are numbers; with a ``trend`` they
    still change with speed, see :attr:`has_speed_trend`)."""

    @property
    def has_speed_trend(self) -> bool:
        """Whether C_T or C_M changes with speed (a trend with a nonzero exponent)."""
        return bool(self.trend) and (self.trend[0] != 0.0 or self.trend[1] != 0.0)

    def trend_speeds(self) -> tuple[float, float, float]:
        """ω0, ω_lo, ω_hi of the trend [rad/s] (``physics.propeller.trend_speeds``)."""
        return prop.trend_speeds(self.diameter_m, *self.trend[2:5])

    def thrust_coeff_at(self, speed_rad_s):
        """C_T at a speed [-] (broadcast to the shape of ``speed_rad_s``): constant, or
        C_T0·``physics.propeller.speed_trend_factor`` with a trend."""
        if self.has_speed_trend:
            return (self.thrust_coeff * prop.speed_trend_factor(
                np.asarray(speed_rad_s, float), *self.trend_speeds(), self.trend[0]))[()]
        return np.full(np.shape(speed_rad_s), self.thrust_coeff, dtype=float)[()]

    def torque_coeff_at(self, speed_rad_s):
        """C_M at a speed [-] (as :meth:`thrust_coeff_at`)."""
        if self.has_speed_trend:
            return (self.torque_coeff * prop.speed_trend_factor(
                np.asarray(speed_rad_s, float), *self.trend_speeds(), self.trend[1]))[()]
        return np.full(np.shape(speed_rad_s), self.torque_coeff, dtype=float)[()]


@dataclass(frozen=True, eq=False)
class MeasuredPropeller:
    """A propeller whose coefficients are a measured table in speed.

    Attributes
    ----------
    name : str
        Name of the propeller (UIUC ``PropName`` or the catalog row's ``name``).
    diameter_m, pitch_m : float
        Diameter D and pitch H [m].
    blades : int
        Number of blades B [-].
    speed_rad_s : ndarray, shape (k,)
        Table speeds, strictly increasing [rad/s].
    thrust_coeff : ndarray, shape (k,)
        Measured C_T at each speed [-].
    torque_coeff : ndarray, shape (k,)
        Measured C_M = C_P/2π at each speed [-].
    source : str
        File (and line range) the table came from.

    Between table speeds the coefficients are interpolated linearly in speed; outside the
    measured range they stay at the end values (clamped, never extrapolated).
    """

    name: str
    diameter_m: float
    pitch_m: float
    blades: int
    speed_rad_s: np.ndarray
    thrust_coeff: np.ndarray
    torque_coeff: np.ndarray
    source: str = ""

    is_constant = False

    def __post_init__(self):
        arrays = {}
        for name in ("speed_rad_s", "thrust_coeff", "torque_coeff"):
            a = np.array(getattr(self, name), dtype=float).reshape(-1)
            a.setflags(write=False)
            arrays[name] = a
            object.__setattr__(self, name, a)
        k = arrays["speed_rad_s"].size
        if k == 0 or any(a.size != k for a in arrays.values()):
            raise MeasuredDataError(
                f"measured propeller {self.name!r}: speed and coefficient tables must be "
                f"non-empty and of equal length")
        if not all(np.all(np.isfinite(a)) for a in arrays.values()):
            raise MeasuredDataError(f"measured propeller {self.name!r}: non-finite table value")
        if np.any(np.diff(arrays["speed_rad_s"]) <= 0) or arrays["speed_rad_s"][0] <= 0:
            raise MeasuredDataError(
                f"measured propeller {self.name!r}: table speeds must be positive and "
                f"strictly increasing")

    @classmethod
    def from_samples(cls, name: str, diameter_m: float, pitch_m: float, blades: int,
                     speed_rad_s, thrust_coeff, torque_coeff, source: str = "",
                     merge_tolerance: float = SPEED_MERGE_TOLERANCE) -> MeasuredPropeller:
        """Build a table from samples in any order (several runs, up and down sweeps).

        Samples are sorted by speed; consecutive samples whose speed lies within
        ``merge_tolerance`` (relative) of the first sample of their group are averaged into
        one table point (speed and both coefficients averaged).
        """
        speed = np.asarray(speed_rad_s, dtype=float).reshape(-1)
        ct = np.asarray(thrust_coeff, dtype=float).reshape(-1)
        cm = np.asarray(torque_coeff, dtype=float).reshape(-1)
        order = np.argsort(speed, kind="stable")
        speed, ct, cm = speed[order], ct[order], cm[order]
        groups: list[list[int]] = []
        for i in range(speed.size):
            if groups and speed[i] <= speed[groups[-1][0]] * (1.0 + merge_tolerance):
                groups[-1].append(i)
            else:
                groups.append([i])
        return cls(name, float(diameter_m), float(pitch_m), int(blades),
                   np.array([speed[g].mean() for g in groups]),
                   np.array([ct[g].mean() for g in groups]),
                   np.array([cm[g].mean() for g in groups]), source)

    def thrust_coeff_at(self, speed_rad_s):
        """C_T at a speed, interpolated linearly, clamped at the table ends [-]."""
        return np.interp(speed_rad_s, self.speed_rad_s, self.thrust_coeff)[()]

    def torque_coeff_at(self, speed_rad_s):
        """C_M at a speed, interpolated linearly, clamped at the table ends [-]."""
        return np.interp(speed_rad_s, self.speed_rad_s, self.torque_coeff)[()]

    @property
    def mean_thrust_coeff(self) -> float:
        """Mean C_T over the table points [-] (a speed-independent summary)."""
        return float(self.thrust_coeff.mean())

    @property
    def mean_torque_coeff(self) -> float:
        """Mean C_M over the table points [-]."""
        return float(self.torque_coeff.mean())

    def to_dataframe(self):
        """The table as a DataFrame: ``speed_rpm, thrust_coeff, torque_coeff, power_coeff``."""
        import pandas as pd

        return pd.DataFrame({
            "speed_rpm": self.speed_rad_s / RPM,
            "thrust_coeff": self.thrust_coeff,
            "torque_coeff": self.torque_coeff,
            "power_coeff": power_coefficient(self.torque_coeff),
        })


def power_coefficient(torque_coeff):
    """Power coefficient C_P = 2π·C_M of a static propeller [-] (P = C_P·ρ·n³·D⁵ with
    P = M·ω = 2π·n·M; UIUC tables give C_P, the thesis model C_M, eq 3.5)."""
    return prop.TWO_PI * torque_coeff


def torque_coefficient_from_power(power_coeff):
    """Torque coefficient C_M = C_P/(2π) [-]; the inverse of :func:`power_coefficient`."""
    return power_coeff / prop.TWO_PI


def formula_propeller(diameter_m: float, pitch_m: float, blades: int,
                      constants: PropellerConstants | None = None, name: str = "",
                      source: str = "formula") -> ConstantPropeller:
    """The thesis formula (eqs 3.3, 3.4, 3.5) as a :class:`ConstantPropeller`."""
    c = constants if constants is not None else PropellerConstants()
    return ConstantPropeller(name, float(diameter_m), float(pitch_m), int(blades),
                             float(prop.thrust_coefficient(diameter_m, pitch_m, blades, c)),
                             float(prop.torque_coefficient(diameter_m, pitch_m, blades, c)),
                             source)


_SHIPPED_SERIES = frozenset(PropellerSeriesOffsets().series)


def has_series_offset(series) -> bool:
    """Whether a propeller ``series`` (catalog column; None, NaN or "" for none) has an
    offset in the shipped fitted model (``physics.constants.PropellerSeriesOffsets``)."""
    return isinstance(series, str) and series in _SHIPPED_SERIES


def fitted_propeller(diameter_m: float, pitch_m: float, blades: int,
                     constants: FittedPropellerConstants | None = None, name: str = "",
                     series=None) -> ConstantPropeller:
    """The fitted static model (``physics.propeller.fitted_thrust_coefficient``) as a
    :class:`ConstantPropeller`: source ``"fitted-series"`` with the offset of a ``series``
    that has one, else ``"fitted"`` (the pooled model; also for an unknown or empty
    series)."""
    c = constants if constants is not None else FittedPropellerConstants()
    known = has_series_offset(series)
    s = series if known else None
    return ConstantPropeller(
        name, float(diameter_m), float(pitch_m), int(blades),
        float(prop.fitted_thrust_coefficient(diameter_m, pitch_m, blades, c, s)),
        float(prop.fitted_torque_coefficient(diameter_m, pitch_m, blades, c, s)),
        "fitted-series" if known else "fitted", fitted_trend(c))


TREND_TABLE_POINTS = 256
"""Points of :func:`trend_table` (geometric in ω from ω_lo to ω_hi: linear interpolation
between them reproduces the power law within 4e-6 relative for |a| ≤ 0.11)."""


def trend_table(diameter_m: float, thrust_coeff: float, torque_coeff: float, trend,
                points: int = TREND_TABLE_POINTS, through_speeds_rad_s=()):
    """The speed trend of a fitted propeller as a C(ω) table, for the consumers that take
    speed-dependent coefficients as tables (the mission energy model, the flight plant,
    SITL): speeds geometric from ω_lo to ω_hi (beyond them the trend is constant, as the
    table's clamped ends), C_T0 and C_M0 times :func:`copterlab.physics.propeller.
    speed_trend_factor` there. ``through_speeds_rad_s`` are added as nodes (those between
    ω_lo and ω_hi), so that the table is the law itself there (the design's hover speed:
    the plant then hovers at the design's ω_h, not within the interpolation's 4e-6 of it).

    Returns
    -------
    (speed_rad_s, thrust_coeff, torque_coeff) : three tuples of float
    """
    w0, w_lo, w_hi = prop.trend_speeds(float(diameter_m), *trend[2:5])
    w = np.geomspace(w_lo, w_hi, points)
    extra = np.asarray(through_speeds_rad_s, dtype=float).ravel()
    extra = extra[(extra > w_lo) & (extra < w_hi)]
    if extra.size:
        w = np.unique(np.concatenate([w, extra]))
    ct = thrust_coeff * prop.speed_trend_factor(w, w0, w_lo, w_hi, trend[0])
    cm = torque_coeff * prop.speed_trend_factor(w, w0, w_lo, w_hi, trend[1])
    return tuple(map(float, w)), tuple(map(float, ct)), tuple(map(float, cm))


def fitted_trend(constants: FittedPropellerConstants | None = None) -> tuple:
    """The speed trend (a_T, a_M, X0, X_lo, X_hi) of the fitted model
    (:attr:`ConstantPropeller.trend`); () when both exponents are 0."""
    c = constants if constants is not None else FittedPropellerConstants()
    if c.thrust_speed_exponent == 0.0 and c.torque_speed_exponent == 0.0:
        return ()
    return (float(c.thrust_speed_exponent), float(c.torque_speed_exponent),
            float(c.reference_nd2_m2_s), float(c.nd2_min_m2_s), float(c.nd2_max_m2_s))


def _refit_constants() -> PropellerConstants:
    from copterlab.measured.propeller_fit import UIUC_REFIT_CONSTANTS

    return UIUC_REFIT_CONSTANTS


def propeller_model(diameter_m: float, pitch_m: float, blades: int,
                    model: PropellerModelName = "formula",
                    measured: MeasuredPropeller | None = None,
                    fallback: FallbackName = "formula",
                    constants: PropellerConstants | None = None, name: str = "",
                    series=None):
    """The propeller model of one propeller.

    Parameters
    ----------
    diameter_m, pitch_m : float
        D and H [m].
    blades : int
        B [-].
    model : {"formula", "refit", "fitted", "measured", "auto"}
        See :data:`PropellerModelName`.
    measured : MeasuredPropeller or None
        The propeller's measured table, if it has one.
    fallback : {"formula", "refit", "fitted"}
        Model used by ``"auto"`` when there is no measured table.
    constants : PropellerConstants or None
        Constants of ``"formula"`` (default: thesis Table 2). Ignored by the others.
    name : str
        Label of the propeller in messages.
    series : str or None
        The propeller's ``series`` (catalog column): used by ``"fitted"`` (its series
        offset, :func:`fitted_propeller`), ignored by the others.

    Returns
    -------
    ConstantPropeller or MeasuredPropeller
    """
    if model not in MODELS:
        raise MeasuredDataError(f"unknown propeller model {model!r}; choose one of "
                                f"{', '.join(MODELS)}")
    if fallback not in FALLBACK_MODELS:
        raise MeasuredDataError(f"unknown fallback propeller model {fallback!r}")
    if model == "auto":
        model = "measured" if measured is not None else fallback
    if model == "measured":
        if measured is None:
            label = name or f"propeller {diameter_m / INCH:g}x{pitch_m / INCH:g}"
            raise MeasuredDataError(
                f"{label} has no measured coefficients (add it to {MEASURED_FILE} of the "
                f"catalog folder or use another propeller model)")
        return measured
    if model == "refit":
        return formula_propeller(diameter_m, pitch_m, blades, _refit_constants(), name, "refit")
    if model == "fitted":
        return fitted_propeller(diameter_m, pitch_m, blades, None, name, series)
    return formula_propeller(diameter_m, pitch_m, blades, constants, name, "formula")


def table_series(propellers) -> list:
    """The ``series`` of every row of a catalog propeller table (None where the column is
    absent or the cell empty)."""
    if "series" not in propellers.columns:
        return [None] * len(propellers)
    return [v.strip() or None if isinstance(v, str) else None for v in propellers["series"]]


@dataclass(frozen=True, eq=False)
class CatalogCoefficients:
    """Propeller coefficients for every row of a catalog's propeller table.

    Attributes
    ----------
    ids : ndarray of int, shape (n,)
        Catalog propeller ids, in table order.
    thrust_coeff, torque_coeff : ndarray, shape (n,) or broadcast with ``speed_rad_s``
        C_T and C_M [-].
    source : ndarray of str, shape (n,)
        ``"formula"``, ``"refit"``, ``"fitted"``, ``"fitted-series"`` or ``"measured"`` per
        propeller.
    """

    ids: np.ndarray
    thrust_coeff: np.ndarray
    torque_coeff: np.ndarray
    source: np.ndarray


def catalog_coefficients(propellers, model: PropellerModelName = "auto",
                         measured: Mapping[int, MeasuredPropeller] | None = None,
                         speed_rad_s=None, fallback: FallbackName = "formula",
                         constants: PropellerConstants | None = None) -> CatalogCoefficients:
    """C_T and C_M of every propeller of a catalog table.

    Parameters
    ----------
    propellers : DataFrame
        Catalog propeller table indexed by id with ``diameter_m, pitch_m, blades``.
    model : {"formula", "refit", "fitted", "measured", "auto"}
        Model for every propeller (``"measured"`` fails for a propeller without a table).
    measured : mapping of catalog id to MeasuredPropeller, optional
        Measured tables (e.g. from :func:`read_catalog_measured`).
    speed_rad_s : float or array broadcasting with shape (n,), optional
        Speed at which measured coefficients are taken [rad/s]. ``None``: the mean of each
        measured table (a speed-independent summary).
    fallback, constants
        As in :func:`propeller_model`.
    """
    measured = dict(measured or {})
    ids = np.asarray(propellers.index, dtype=np.int64)
    n = ids.size
    speed = None if speed_rad_s is None else np.broadcast_to(np.asarray(speed_rad_s, float),
                                                             np.broadcast_shapes(
                                                                 np.shape(speed_rad_s), (n,)))
    shape = (n,) if speed is None else speed.shape
    ct = np.empty(shape)
    cm = np.empty(shape)
    source = np.empty(n, dtype=object)
    d = propellers["diameter_m"].to_numpy(float)
    h = propellers["pitch_m"].to_numpy(float)
    b = propellers["blades"].to_numpy()
    series = table_series(propellers)
    for j in range(n):
        m = propeller_model(d[j], h[j], int(b[j]), model, measured.get(int(ids[j])), fallback,
                            constants, name=f"propeller id {ids[j]}", series=series[j])
        source[j] = "measured" if not m.is_constant else m.source
        if speed is None:
            t, q = ((m.mean_thrust_coeff, m.mean_torque_coeff) if not m.is_constant
                    else (m.thrust_coeff, m.torque_coeff))
            ct[j], cm[j] = t, q
        else:
            ct[..., j] = m.thrust_coeff_at(speed[..., j])
            cm[..., j] = m.torque_coeff_at(speed[..., j])
    return CatalogCoefficients(ids, ct, cm, source.astype(str))


def speed_for_thrust(thrust_n, propeller, air_density_kg_m3):
    """Rotor speed that gives a thrust, eq 3.5 solved for ω with the propeller's C_T [rad/s].

    A constant propeller: ``physics.propeller.speed_for_thrust`` (closed form). A measured
    one: :func:`copterlab.physics.coefficient_table.speed_for_thrust_table` element-wise,
    the first root of T = C_T(ω)·ρ·(ω/2π)²·D⁴ from rest (no iteration on C_T(ω)).

    Parameters
    ----------
    thrust_n : float or array
        Thrust T ≥ 0 [N].
    propeller : ConstantPropeller or MeasuredPropeller
    air_density_kg_m3 : float
        ρ [kg/m³].
    """
    thrust_n = np.asarray(thrust_n, dtype=float)
    d = propeller.diameter_m
    if getattr(propeller, "has_speed_trend", False):
        return np.asarray(prop.speed_for_thrust_trend(
            thrust_n, propeller.thrust_coeff, air_density_kg_m3, d, *propeller.trend_speeds(),
            propeller.trend[0]), float)[()]
    if propeller.is_constant:
        return prop.speed_for_thrust(thrust_n, propeller.thrust_coeff, air_density_kg_m3, d)
    speed, ct = propeller.speed_rad_s, propeller.thrust_coeff

    def root(t):
        return speed_for_thrust_table(t, air_density_kg_m3, d, speed, ct, speed.size)

    return np.vectorize(root, otypes=[float])(thrust_n)[()]


def read_catalog_measured(directory, propellers) -> dict[int, MeasuredPropeller]:
    """Measured tables of a catalog folder, keyed by catalog propeller id.

    Reads ``<directory>/measured_propellers.csv`` (UIUC shape, see
    :func:`copterlab.measured.uiuc.read_uiuc`) if it exists, and links each measured
    propeller to the catalog row whose ``name`` equals its ``PropName`` (case and
    surrounding spaces ignored). A measured propeller with no matching row, whose diameter
    or pitch differs from the row's by more than 0.5 mm, or whose blade count differs from
    the row's, is an error.

    Parameters
    ----------
    directory : path or None
        Catalog folder (None: none, an empty mapping).
    propellers : DataFrame
        The catalog's propeller table (index id; ``name`` column optional).
    """
    if directory is None:
        return {}
    path = Path(directory) / MEASURED_FILE
    if not path.is_file():
        return {}
    from copterlab.measured.uiuc import read_uiuc

    data = read_uiuc(path)
    names: dict[str, list[int]] = {}
    if "name" in propellers.columns:
        for pid, value in propellers["name"].items():
            if isinstance(value, str) and value.strip():
                names.setdefault(value.strip().lower(), []).append(int(pid))
    result: dict[int, MeasuredPropeller] = {}
    linked_by: dict[int, str] = {}
    for key in data.keys():
        m = data.propeller(key)
        pids = names.get(m.name.strip().lower())
        if pids is None:
            raise MeasuredDataError(f"{path}: measured propeller {m.name!r} matches no "
                                    f"propeller name in the catalog")
        if len(pids) > 1:
            raise MeasuredDataError(
                f"{path}: measured propeller {m.name!r} matches catalog propellers "
                f"{' and '.join(f'id {p}' for p in pids)}, which share that name; give each "
                f"catalog propeller a name of its own")
        pid = pids[0]
        if pid in linked_by:
            raise MeasuredDataError(
                f"{path}: measured tables {linked_by[pid]!r} and {key!r} both link to "
                f"catalog propeller id {pid}; keep one")
        linked_by[pid] = key
        row = propellers.loc[pid]
        for col, value in (("diameter_m", m.diameter_m), ("pitch_m", m.pitch_m)):
            if abs(float(row[col]) - value) > 0.5e-3:
                raise MeasuredDataError(
                    f"{path}: measured propeller {m.name!r} has {col} {value:.4f} m but "
                    f"catalog propeller id {pid} has {float(row[col]):.4f} m")
        if int(row["blades"]) != m.blades:
            raise MeasuredDataError(
                f"{path}: measured propeller {m.name!r} has {m.blades} blades but catalog "
                f"propeller id {pid} has {int(row['blades'])}")
        result[pid] = m
    return result


UIUC_COLUMNS = ("volume", "PropName", "BladeName", "Family", "B", "D", "P", "J", "N", "CT",
                "CP", "eta")


def write_measured_propellers(path, propellers: list[MeasuredPropeller]) -> Path:
    """Write measured tables in UIUC shape (D and P in inches), atomically.

    Numbers are written with the shortest text that reads back to the same float, so a
    table survives a write and a read (``save_catalog`` → ``load_catalog``) unchanged up to
    the unit conversions (rpm, inches, C_P = 2π·C_M: a few ulp).

    Returns the path written.
    """
    from copterlab.io import write_text

    def text(x) -> str:
        return repr(float(x))

    buffer = io.StringIO()
    w = csv.writer(buffer)
    w.writerow(UIUC_COLUMNS)
    for m in propellers:
        for s, ct, cm in zip(m.speed_rad_s, m.thrust_coeff, m.torque_coeff, strict=True):
            w.writerow(["", m.name, m.name, "", m.blades, text(m.diameter_m / INCH),
                        text(m.pitch_m / INCH), 0.0, text(s / RPM),
                        text(ct), text(power_coefficient(cm)), 0.0])
    return write_text(path, buffer.getvalue())


@dataclass(frozen=True, eq=False)
class PackedCoefficients:
    """Every catalog propeller's coefficients as padded arrays, for vectorised and
    ``numba``-compiled code (the search, the simulator).

    Row j holds propeller ``ids[j]``: ``count[j]`` table points in
    ``speed_rad_s[j, :count[j]]`` (strictly increasing), ``thrust_coeff[j, :count[j]]`` and
    ``torque_coeff[j, :count[j]]``; the rest of the row repeats the last point. A constant
    propeller (formula, refit, fitted) has one point (its speed 0). Evaluate with
    :func:`packed_coefficient`, which is plain numpy-free arithmetic and compiles under
    ``numba.njit``.

    Attributes
    ----------
    ids : ndarray of int64, shape (n,)
    count : ndarray of int64, shape (n,)
    speed_rad_s, thrust_coeff, torque_coeff : ndarray of float64, shape (n, k_max)
    source : ndarray of str, shape (n,)
    trend : ndarray of float64, shape (n, 5), or None
        Per row the speed trend (a_T, a_M, X0, X_lo, X_hi) of a constant propeller
        (:attr:`ConstantPropeller.trend`; its coefficients are then C0), zeros for a row
        without one; None: no row has one.
    """

    ids: np.ndarray
    count: np.ndarray
    speed_rad_s: np.ndarray
    thrust_coeff: np.ndarray
    torque_coeff: np.ndarray
    source: np.ndarray
    trend: np.ndarray | None = None


def pack_coefficients(propellers, model: PropellerModelName = "auto",
                      measured: Mapping[int, MeasuredPropeller] | None = None,
                      fallback: FallbackName = "formula",
                      constants: PropellerConstants | None = None) -> PackedCoefficients:
    """:class:`PackedCoefficients` of a catalog propeller table (arguments as in
    :func:`catalog_coefficients`). Under ``"measured"`` every propeller without a table is
    named in one error."""
    from copterlab.catalog.table import core_of

    measured = dict(measured or {})
    propellers = core_of(propellers)  # a DataFrame or the catalog's core
    ids = np.asarray(propellers.ids, dtype=np.int64)
    d = propellers.floats("diameter_m")
    h = propellers.floats("pitch_m")
    b = propellers["blades"]
    if model == "measured":
        missing = [int(i) for i in ids if int(i) not in measured]
        if len(missing) > 1:  # one error for all (a single one: propeller_model's own)
            raise MeasuredDataError(
                f"propeller ids {', '.join(map(str, missing))} have no measured coefficients "
                f"({len(missing)} of {ids.size}; add them to {MEASURED_FILE} of the catalog "
                f"folder or use another propeller model)")
    series = table_series(propellers)
    models = [propeller_model(d[j], h[j], int(b[j]), model, measured.get(int(ids[j])),
                              fallback, constants, name=f"propeller id {ids[j]}",
                              series=series[j])
              for j in range(ids.size)]
    count = np.array([1 if m.is_constant else m.speed_rad_s.size for m in models], np.int64)
    k = int(count.max()) if count.size else 1
    speed = np.zeros((ids.size, k))
    ct = np.zeros((ids.size, k))
    cm = np.zeros((ids.size, k))
    for j, m in enumerate(models):
        if m.is_constant:
            ct[j, :], cm[j, :] = m.thrust_coeff, m.torque_coeff
        else:
            c = m.speed_rad_s.size
            speed[j, :c], ct[j, :c], cm[j, :c] = m.speed_rad_s, m.thrust_coeff, m.torque_coeff
            speed[j, c:], ct[j, c:], cm[j, c:] = speed[j, c - 1], ct[j, c - 1], cm[j, c - 1]
    source = np.array(["measured" if not m.is_constant else m.source for m in models])
    trend = None
    if any(m.is_constant and m.has_speed_trend for m in models):
        trend = np.zeros((ids.size, 5))
        for j, m in enumerate(models):
            if m.is_constant and m.has_speed_trend:
                trend[j] = m.trend
    return PackedCoefficients(ids, count, speed, ct, cm, source, trend)


packed_coefficient = table_coefficient
"""Linear interpolation in one packed row, clamped at the ends [-]:
:func:`copterlab.physics.coefficient_table.table_coefficient` (scalar code that compiles
under ``numba.njit``; equal to ``np.interp(ω, table_speed[:count], table_value[:count])``)."""


def design_coefficients(catalog, options, propeller_ids=None) -> PackedCoefficients:
    """The propeller coefficients a design model uses, as packed tables.

    The one place that turns ``DesignOptions.propeller_coefficients`` into coefficients
    (evaluation, the search, the mission vehicle): ``"formula"`` gives every propeller the
    constants of eqs 3.3, 3.4 with ``options.propeller_constants``; ``"fitted"`` those of the
    fitted static model (:func:`fitted_propeller`, with the offset of the propeller's
    ``series`` where the table has the column and the series has one: source
    ``"fitted-series"``); ``"measured"`` the catalog's measured
    table (error for a propeller without one); ``"auto"`` the measured table where the
    catalog has one, else ``options.propeller_fallback`` (the formula or the fitted model).
    The formula's rows have source ``"refit"`` when ``options.propeller_constants`` are the
    UIUC refit constants (:data:`copterlab.measured.propeller_fit.UIUC_REFIT_CONSTANTS`),
    else ``"formula"``. ``options.propeller_coefficient_factors`` multiply the C_T and C_M
    of every row that is not a measured table (``design --robust``).

    Parameters
    ----------
    catalog : Catalog
        Its ``measured_propellers`` are the measured tables.
    options : DesignOptions
    propeller_ids : sequence of int, optional
        Propellers to pack, in this order (default: the whole table in id order).
    """
    table = catalog.core("propellers")
    if propeller_ids is not None:
        table = table.select(propeller_ids)
    # the formula with the UIUC refit constants is labelled "refit" (same numbers)
    formula = "refit" if options.propeller_constants == _refit_constants() else "formula"
    model = {"formula": formula, "fitted": "fitted", "measured": "measured",
             "auto": "auto"}[options.propeller_coefficients]
    fallback = "fitted" if options.propeller_fallback == "fitted" else formula
    packed = pack_coefficients(table, model, catalog.measured_propellers, fallback,
                               options.propeller_constants)
    ct_factor, cm_factor = options.propeller_coefficient_factors
    if (ct_factor, cm_factor) == (1.0, 1.0):
        return packed
    # design --robust: the model rows (not measured tables) at a corner of their error
    model_rows = (packed.source != "measured")[:, None]
    return PackedCoefficients(packed.ids, packed.count, packed.speed_rad_s,
                              np.where(model_rows, packed.thrust_coeff * ct_factor,
                                       packed.thrust_coeff),
                              np.where(model_rows, packed.torque_coeff * cm_factor,
                                       packed.torque_coeff), packed.source, packed.trend)
