"""Catalog rows from a calibration, and the measured side files of a catalog folder.

``copterlab calibrate --out DIR`` writes a complete catalog folder: the base catalog (the
thesis catalog unless ``--catalog`` names another) with three rows appended, each with the
next free id of its table,

- ``motors.csv``: the calibrated motor. Its ``kv_rpm_per_v`` is chosen so that eq 3.12
  gives back the fitted K_E with ``no_load_voltage_v`` = the test voltage:
  K_V0 = (U_m0 − I_m0·R_m)/(K_E·U_m0) (in rpm/V); ``resistance_ohm`` is the fitted series
  resistance minus the ESC's;
- ``escs.csv``: the ESC of the test, with the resistance given (default 0: all of it is in
  the motor row, since only the sum is identifiable);
- ``propellers.csv``: the propeller, whose ``name`` links it to its measured table,

plus two side files the component tables do not have columns for:

- ``measured_propellers.csv``: C_T(ω), C_P(ω) tables in UIUC shape, linked by ``PropName``
  = the catalog propeller's ``name`` (see
  :func:`copterlab.measured.measured_propeller.read_catalog_measured`);
- ``throttle_maps.csv``: ``esc_id, throttle, voltage_fraction`` knots of each calibrated
  ESC's throttle map (:func:`read_throttle_maps`).

Side files of the base catalog are carried over. Mass and cost cannot be measured on a
thrust stand; unless given they are placeholders (1 g, 1 USD) and the rows' ``note`` says
so. Every file is written atomically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from copterlab.io import check_writable, write_text
from copterlab.measured import MeasuredDataError
from copterlab.measured.measured_propeller import (
    MEASURED_FILE,
    MeasuredPropeller,
    write_measured_propellers,
)
from copterlab.measured.motor_fit import Calibration
from copterlab.measured.operating import ThrottleMap
from copterlab.physics import motor as mot
from copterlab.units import INCH, RPM

THROTTLE_MAP_FILE = "throttle_maps.csv"
"""Name of the ESC throttle-map table inside a catalog folder."""

PLACEHOLDER_MASS_KG = 1e-3
PLACEHOLDER_COST_USD = 1.0


@dataclass(frozen=True)
class CalibratedCatalog:
    """Where :func:`write_calibrated_catalog` put the calibrated components.

    Attributes
    ----------
    directory : Path
        The catalog folder written.
    motor_id, propeller_id, esc_id : int
        Ids of the appended rows.
    motor_name, propeller_name, esc_name : str
        Their ``name`` cells.
    placeholders : tuple of str
        Columns filled with placeholders (``"motor mass_kg"``, ...).
    """

    directory: Path
    motor_id: int
    propeller_id: int
    esc_id: int
    motor_name: str
    propeller_name: str
    esc_name: str
    placeholders: tuple[str, ...]


def atomic_write_text(path: Path, text: str) -> None:
    """Write text to a file atomically (see :func:`copterlab.io.write_text`)."""
    write_text(path, text)


def read_throttle_maps(directory, esc_ids=None) -> dict[int, ThrottleMap]:
    """Throttle maps of a catalog folder (``throttle_maps.csv``), keyed by ESC id; empty
    if the folder has none.

    Parameters
    ----------
    directory : path or None
        Catalog folder.
    esc_ids : iterable of int, optional
        ESC ids of the catalog: a map for any other id is an error (None: not checked).

    Raises
    ------
    MeasuredDataError
        Naming file, line and column: unreadable or empty file (not UTF-8, no header),
        missing column, empty or non-numeric cell, ``esc_id`` not a whole number >= 1 or
        not an ESC of the catalog, a map that is not increasing.
    """
    from copterlab.catalog.readers import read_csv_cells
    from copterlab.catalog.validation import parse_number, show

    if directory is None:
        return {}
    path = Path(directory) / THROTTLE_MAP_FILE
    if not path.is_file():
        return {}
    raw = read_csv_cells(path, name="throttle_maps")
    if raw.problems:
        raise MeasuredDataError(str(raw.problems[0]))
    columns = ("esc_id", "throttle", "voltage_fraction")
    if not raw.header:
        raise MeasuredDataError(f"{path}: the file is empty (expected the header "
                                f"{','.join(columns)})")
    missing = [c for c in columns if c not in raw.header]
    if missing:
        raise MeasuredDataError(f"{path}, line 1: missing column(s) {', '.join(missing)}")
    position = {c: raw.header.index(c) for c in columns}
    known = None if esc_ids is None else {int(k) for k in esc_ids}
    knots: dict[int, tuple[list[float], list[float]]] = {}
    for cells, line in zip(raw.rows, raw.lines, strict=True):
        values = {}
        for c in columns:
            value, error = parse_number(cells[position[c]])
            if error is not None:
                raise MeasuredDataError(f"{path}, line {line}, column {c}: {error}")
            values[c] = value
        esc = values["esc_id"]
        if esc != round(esc) or esc < 1:
            raise MeasuredDataError(f"{path}, line {line}, column esc_id: value "
                                    f"{show(cells[position['esc_id']])} is not a whole "
                                    f"number >= 1")
        esc = int(esc)
        if known is not None and esc not in known:
            raise MeasuredDataError(f"{path}, line {line}, column esc_id: no ESC with id "
                                    f"{esc} in the catalog")
        u, sigma = knots.setdefault(esc, ([], []))
        u.append(values["throttle"])
        sigma.append(values["voltage_fraction"])
    maps = {}
    for esc, (u, sigma) in knots.items():
        try:
            maps[esc] = ThrottleMap(np.array(u), np.array(sigma), str(path))
        except MeasuredDataError as e:
            raise MeasuredDataError(f"{path}, esc_id {esc}: {e}") from None
    return maps


def _next_id(frame) -> int:
    return int(frame.index.max()) + 1 if len(frame) else 1


def _append(frame, row_id: int, values: dict):
    import pandas as pd

    row = pd.DataFrame([values], index=pd.Index([row_id], name=frame.index.name or "id"))
    out = pd.concat([frame, row], axis=0)
    out.index.name = "id"
    return out


def _ceil(value: float, step: float) -> float:
    return math.ceil(value / step - 1e-9) * step


@dataclass(frozen=True)
class CatalogRowValues:
    """What the calibrated rows need beyond the fit (a thrust stand does not measure it).

    Attributes
    ----------
    esc_resistance_ohm : float
        Part of the fitted series resistance that belongs to the ESC [Ω].
    motor_mass_kg, motor_cost_usd, propeller_mass_kg, propeller_cost_usd, esc_mass_kg,
    esc_cost_usd : float or None
        Mass [kg] and cost [USD]; None: placeholder (1 g, 1 USD), noted.
    motor_max_current_a : float or None
        I_mMAX [A]; None: the largest motor current of the sweep, rounded up to 0.1 A.
    esc_max_current_a : float or None
        I_eMAX [A]; None: 1.2·I_mMAX rounded up to 1 A (so the pair passes the thesis check).
    max_speed_rpm : float or None
        N_max [rpm]; None: the highest measured speed rounded up to 100 rpm.
    """

    esc_resistance_ohm: float = 0.0
    motor_mass_kg: float | None = None
    motor_cost_usd: float | None = None
    propeller_mass_kg: float | None = None
    propeller_cost_usd: float | None = None
    esc_mass_kg: float | None = None
    esc_cost_usd: float | None = None
    motor_max_current_a: float | None = None
    esc_max_current_a: float | None = None
    max_speed_rpm: float | None = None


def write_calibrated_catalog(calibration: Calibration, directory, base=None,
                             name: str = "calibrated",
                             values: CatalogRowValues | None = None) -> CalibratedCatalog:
    """Write the base catalog plus the calibrated motor, ESC and propeller (module doc).

    Parameters
    ----------
    calibration : Calibration
    directory : path
        Output catalog folder (created; existing tables in it are replaced).
    base : path or None
        Base catalog folder (None: the thesis catalog).
    name : str
        Stem of the new rows' names: ``"<name> motor"``, ``"<name> ESC"``,
        ``"<name> propeller <D>x<P>"``.
    values : CatalogRowValues, optional
        The ESC's share of the resistance, masses, costs and limits (default: none given:
        resistance 0, placeholders and limits from the sweep).
    """
    from copterlab.catalog import catalog_from_tables, load_catalog, resolve_catalog
    from copterlab.errors import CatalogError

    v = CatalogRowValues() if values is None else values
    m = calibration.motor
    if not 0 <= v.esc_resistance_ohm <= m.resistance_ohm:
        raise MeasuredDataError(
            f"ESC resistance {v.esc_resistance_ohm:g} Ω must lie within 0 and the fitted "
            f"series resistance {m.resistance_ohm:.4g} Ω")
    base_dir = resolve_catalog(base)  # "thesis", "market" or a folder
    cat = load_catalog(base)
    out = Path(directory)
    check_writable(out, folder=True)

    motor_id, esc_id, prop_id = (_next_id(cat.motors), _next_id(cat.escs),
                                 _next_id(cat.propellers))
    d, h = calibration.propeller.diameter_m, calibration.propeller.pitch_m
    names = (f"{name} motor", f"{name} ESC", f"{name} propeller {d / INCH:g}x{h / INCH:g}")
    placeholders: list[str] = []
    motor_row, esc_row, prop_row = _rows(calibration, v, names, placeholders)
    tables = {"motors": _append(cat.motors, motor_id, motor_row),
              "escs": _append(cat.escs, esc_id, esc_row),
              "propellers": _append(cat.propellers, prop_id, prop_row),
              "batteries": cat.batteries.copy()}
    # the rows must pass the catalog's own validation before anything is written, else
    # the folder would not load (e.g. a K_V0 <= 0 when I_m0·R_m >= U_m0, or blades < 2)
    unknown_cost = any(frame["cost_usd"].isna().any() for frame in tables.values())
    try:
        catalog_from_tables(tables, source=f"calibrated rows for {out}",
                            allow_unknown_cost=unknown_cost)
    except CatalogError as e:
        raise MeasuredDataError(f"the calibrated rows would not make a valid catalog: {e}"
                                ) from None
    for table, frame in tables.items():
        frame.index.name = "id"
        atomic_write_text(out / f"{table}.csv", frame.to_csv())
    if unknown_cost:  # a base such as the market catalog: keep its unknown prices loadable
        atomic_write_text(out / "catalog.toml", "allow_unknown_cost = true\n")
    _write_side_files(calibration, out, base_dir, cat, names[2], esc_id)
    return CalibratedCatalog(out, motor_id, prop_id, esc_id, names[0], names[2], names[1],
                             tuple(placeholders))


def _rows(calibration: Calibration, v: CatalogRowValues, names: tuple,
          placeholders: list) -> tuple[dict, dict, dict]:
    """The motor, ESC and propeller rows (module doc); the columns filled with placeholders
    are appended to ``placeholders``."""
    m = calibration.motor
    run = calibration.points[calibration.used]
    # I_m = M/K_T + I_m0 (eq 3.12) with the fitted I_m0 = α/K: I_m = (M + α)/K, M measured
    # or (without a torque cell) from the fitted C_M
    motor_current = mot.motor_current(run["torque_model_nm"].to_numpy(),
                                      m.torque_constant_nm_a, m.no_load_current_a)
    imax = v.motor_max_current_a if v.motor_max_current_a is not None else _ceil(
        float(motor_current.max()), 0.1)
    emax = v.esc_max_current_a if v.esc_max_current_a is not None else _ceil(1.2 * imax, 1.0)
    nmax = v.max_speed_rpm if v.max_speed_rpm is not None else _ceil(
        float(run["speed_rpm"].max()), 100.0)

    def value(given, label):
        if given is None:
            placeholders.append(label)
            return PLACEHOLDER_MASS_KG if label.endswith("mass_kg") else PLACEHOLDER_COST_USD
        return float(given)

    u0 = calibration.supply_voltage_v
    r_motor = m.resistance_ohm - v.esc_resistance_ohm
    kv = (u0 - m.no_load_current_a * r_motor) / (m.back_emf_constant_v_s_rad * RPM * u0)
    d, h = calibration.propeller.diameter_m, calibration.propeller.pitch_m
    origin = (f"calibrated from {Path(calibration.source).name} at {u0:g} V")
    motor_row = {"kv_rpm_per_v": kv, "max_current_a": imax,
                 "no_load_current_a": m.no_load_current_a, "no_load_voltage_v": u0,
                 "resistance_ohm": r_motor,
                 "mass_kg": value(v.motor_mass_kg, "motor mass_kg"),
                 "cost_usd": value(v.motor_cost_usd, "motor cost_usd"),
                 "max_speed_rpm": nmax, "name": names[0]}
    esc_row = {"max_current_a": emax, "resistance_ohm": v.esc_resistance_ohm,
               "mass_kg": value(v.esc_mass_kg, "esc mass_kg"),
               "cost_usd": value(v.esc_cost_usd, "esc cost_usd"), "name": names[1],
               "switching_loss_coeff": calibration.esc_switching_coeff}
    prop_row = {"diameter_m": d, "pitch_m": h, "blades": calibration.propeller.blades,
                "mass_kg": value(v.propeller_mass_kg, "propeller mass_kg"),
                "cost_usd": value(v.propeller_cost_usd, "propeller cost_usd"),
                "name": names[2]}
    for row, kind in ((motor_row, "motor"), (esc_row, "esc"), (prop_row, "propeller")):
        mine = [p.split()[1] for p in placeholders if p.startswith(kind + " ")]
        row["note"] = origin + (f"; {' and '.join(mine)} placeholder (not measured)"
                                if mine else "")
    return motor_row, esc_row, prop_row


def _write_side_files(calibration: Calibration, out: Path, base_dir: Path, cat,
                      prop_name: str, esc_id: int) -> None:
    """The measured propeller tables and the throttle maps: the base's, then the
    calibrated ones."""
    from copterlab.measured.uiuc import read_uiuc

    measured: list[MeasuredPropeller] = []
    base_measured = base_dir / MEASURED_FILE
    if base_measured.is_file():
        data = read_uiuc(base_measured)
        measured.extend(data.propeller(k) for k in data.keys())
    t = calibration.propeller_table
    measured.append(MeasuredPropeller(prop_name, t.diameter_m, t.pitch_m, t.blades,
                                      t.speed_rad_s, t.thrust_coeff, t.torque_coeff, t.source))
    write_measured_propellers(out / MEASURED_FILE, measured)

    maps = read_throttle_maps(base_dir, cat.escs.index)
    maps[esc_id] = calibration.throttle_map
    lines = ["esc_id,throttle,voltage_fraction"]
    for eid, tm in maps.items():
        lines += [f"{eid},{u!r},{s!r}" for u, s in zip(tm.throttle.tolist(),
                                                       tm.voltage_fraction.tolist(),
                                                       strict=True)]
    atomic_write_text(out / THROTTLE_MAP_FILE, "\n".join(lines) + "\n")
