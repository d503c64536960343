"""Reader of UIUC-shaped static propeller tables.

The UIUC Propeller Data Site (Brandt, Deters, Ananda, Dantsker, Selig) publishes static
(J = 0) tests: for each propeller the thrust and power coefficients against speed,
C_T = T/(ρ·n²·D⁴) and C_P = P/(ρ·n³·D⁵) with n in rev/s. The combined file
``uiuc_static_propellers.csv`` and any user file of the same shape are read here:

======== ======== =====================================================
column   required meaning
======== ======== =====================================================
PropName yes      propeller name (with volume: one propeller)
B        yes      blades [-], whole number ≥ 1
D        yes      diameter [in]
P        yes      pitch [in]
N        yes      speed [rpm]
CT       yes      thrust coefficient [-]
CP       yes      power coefficient [-]
volume   no       UIUC volume; (volume, PropName) identifies a propeller
J        no       advance ratio; must be 0 (static tests only)
BladeName, Family, eta  no  kept as text / ignored
======== ======== =====================================================

A header cell may carry its unit in brackets, ``D [in], P [in], N [rpm]`` (``[-]`` for
B, J, CT, CP, eta), as docs/measured-data.md writes it; another unit is an error.

Rows are grouped into propellers by (volume, PropName) in order of first appearance.
Within a propeller the speed must increase from row to row, with two exceptions found in
the published data: a decrease of less than 1 % is a repeated set-point, and a drop to
below half of the previous speed starts a new run (two propellers of the UIUC set hold two
or three consecutive runs). Anything else is an error naming the file, the line and the
column, as is a missing column, a cell that is not a number, a non-positive D, P, N or C_P,
or a geometry that changes within a propeller.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from copterlab.catalog.plausibility import PLAUSIBLE_PITCH_RATIO
from copterlab.catalog.readers import csv_records
from copterlab.measured import MeasuredDataError
from copterlab.measured.measured_propeller import (
    MeasuredPropeller,
    torque_coefficient_from_power,
)
from copterlab.units import INCH, RPM

REQUIRED = ("PropName", "B", "D", "P", "N", "CT", "CP")
"""Columns a UIUC-shaped file must have (matched case-insensitively)."""

OPTIONAL = ("volume", "BladeName", "Family", "J", "eta")
"""Columns that may be present."""

REPEAT_TOLERANCE = 0.01
"""A speed decrease smaller than this fraction is taken as a repeated set-point [-]."""

RESTART_FRACTION = 0.5
"""A speed below this fraction of the previous row's speed starts a new run [-]."""

# Pitch/diameter ratios outside PLAUSIBLE_PITCH_RATIO (the catalog's plausibility range)
# are flagged ``doubtful`` (in the UIUC file: four ``ancf`` propellers whose D or P column
# lost a decimal point, e.g. ``ancf 12.0x65.0`` with D = 1.2 in).

_NUMERIC = ("B", "D", "P", "N", "CT", "CP", "J", "eta")


@dataclass(frozen=True, eq=False)
class UiucData:
    """Static propeller tests as read from one file.

    Attributes
    ----------
    source : str
        The file read.
    points : DataFrame
        One row per test point: ``propeller`` (1-based id in order of first appearance),
        ``key``, ``volume``, ``name``, ``family``, ``blades``, ``diameter_m``, ``pitch_m``,
        ``pitch_ratio``, ``speed_rpm``, ``thrust_coeff``, ``power_coeff``, ``torque_coeff``
        (= C_P/2π), ``run`` (1-based run within the propeller), ``line`` (file line).
    propellers : DataFrame
        One row per propeller, indexed by ``propeller``: ``key``, ``volume``, ``name``,
        ``family``, ``blades``, ``diameter_m``, ``pitch_m``, ``pitch_ratio``, ``points``,
        ``runs``, ``first_line``, ``doubtful`` (pitch ratio outside
        :data:`PLAUSIBLE_PITCH_RATIO`).
    """

    source: str
    points: object
    propellers: object

    def keys(self) -> list[str]:
        """Propeller keys: the name, or ``"name [vol V]"`` where a name is in two volumes."""
        return list(self.propellers["key"])

    def propeller(self, key) -> MeasuredPropeller:
        """The measured table of one propeller, by key (str) or 1-based id (int)."""
        props = self.propellers
        if isinstance(key, str):
            hits = props.index[props["key"] == key]
            if len(hits) == 0:
                raise MeasuredDataError(f"{self.source}: no propeller {key!r}")
            pid = int(hits[0])
        else:
            pid = int(key)
            if pid not in props.index:
                raise MeasuredDataError(f"{self.source}: no propeller with id {pid}")
        row = props.loc[pid]
        pts = self.points[self.points["propeller"] == pid]
        lines = f"{self.source}, lines {int(pts['line'].min())}-{int(pts['line'].max())}"
        return MeasuredPropeller.from_samples(
            row["name"], row["diameter_m"], row["pitch_m"], int(row["blades"]),
            pts["speed_rpm"].to_numpy() * RPM, pts["thrust_coeff"].to_numpy(),
            pts["torque_coeff"].to_numpy(), lines)

    def measured_propellers(self) -> dict[str, MeasuredPropeller]:
        """Every propeller's table, by key."""
        return {k: self.propeller(k) for k in self.keys()}


def _number(cell: str, file: str, line: int, column: str) -> float:
    text = cell.strip()
    try:
        value = float(text)
    except ValueError:
        what = "empty cell" if text == "" else f"{text!r} is not a number"
        raise MeasuredDataError(f"{file}, line {line}, column {column}: {what}") from None
    if not math.isfinite(value):
        raise MeasuredDataError(
            f"{file}, line {line}, column {column}: {text!r} is not a finite number")
    return value


UNITS = {"D": "in", "P": "in", "N": "rpm", "B": "-", "J": "-", "CT": "-", "CP": "-",
         "eta": "-"}
"""The unit a header may give in brackets (``D [in]``, ``N [rpm]``; ``[-]`` for ratios)."""

_UNIT = re.compile(r"^(?P<name>[^\[\]]*?)\s*\[(?P<unit>[^\[\]]*)\]$")


def _column_name(header: str, file: str, line: int) -> str:
    """``"D [in]"`` → ``"D"``: a header cell without its unit, which must be the one the
    reader wants (:data:`UNITS`); other names pass unchanged."""
    m = _UNIT.match(header)
    if m is None:
        return header
    name, unit = m["name"].strip(), m["unit"].strip()
    want = next((u for c, u in UNITS.items() if c.lower() == name.lower()), None)
    if want is None:
        return header
    if unit.lower() not in ({want} if want != "-" else {"-", ""}):
        raise MeasuredDataError(f"{file}, line {line}: column {header!r} is in [{unit}], but "
                                f"{name} is read in [{want}]")
    return name


def read_uiuc(path) -> UiucData:
    """Read a UIUC-shaped static propeller table (see the module docstring).

    Parameters
    ----------
    path : str or Path
        CSV file (comma-separated, header on the first non-empty line).

    Returns
    -------
    UiucData

    Raises
    ------
    MeasuredDataError
        Naming the file, line and column of the first problem.
    """
    import pandas as pd

    path = Path(path)
    file = str(path)
    if not path.is_file():
        raise MeasuredDataError(f"{file}: no such file")
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            records = list(csv_records(f))
    except UnicodeDecodeError as e:
        raise MeasuredDataError(f"{file}: not a text file ({e})") from None
    if not records:
        raise MeasuredDataError(f"{file}: the file is empty")
    header_line, header = records[0]
    names = [h.strip() for h in header]
    lower = {_column_name(n, file, header_line).lower(): i for i, n in enumerate(names)}
    missing = [c for c in REQUIRED if c.lower() not in lower]
    if missing:
        raise MeasuredDataError(
            f"{file}, line {header_line}: missing column{'s' if len(missing) > 1 else ''} "
            f"{', '.join(missing)} (the header has: {', '.join(names)})")
    col = {c: lower[c.lower()] for c in REQUIRED + OPTIONAL if c.lower() in lower}
    rows = []
    for line, record in records[1:]:
        if len(record) != len(names):
            raise MeasuredDataError(
                f"{file}, line {line}: {len(record)} cells but the header has {len(names)} "
                f"columns")
        values = {}
        for c in _NUMERIC:
            if c in col and not (c == "eta" and record[col[c]].strip() == ""):
                values[c] = _number(record[col[c]], file, line, c)
        for c, rule in (("D", "> 0"), ("P", "> 0"), ("N", "> 0"), ("CT", "> 0"),
                        ("CP", "> 0")):
            if not values[c] > 0:
                raise MeasuredDataError(f"{file}, line {line}, column {c}: {values[c]:g} must "
                                        f"be {rule}")
        blades = values["B"]
        if blades < 1 or blades != int(blades):
            raise MeasuredDataError(
                f"{file}, line {line}, column B: {blades:g} is not a whole number >= 1")
        if "J" in values and abs(values["J"]) > 1e-9:
            raise MeasuredDataError(
                f"{file}, line {line}, column J: {values['J']:g}; only static tests (J = 0) "
                f"are supported")
        name = record[col["PropName"]].strip()
        if not name:
            raise MeasuredDataError(f"{file}, line {line}, column PropName: empty name")
        volume = record[col["volume"]].strip() if "volume" in col else ""
        family = record[col["Family"]].strip() if "Family" in col else ""
        rows.append((line, volume, name, family, int(blades), values["D"], values["P"],
                     values["N"], values["CT"], values["CP"]))
    if not rows:
        raise MeasuredDataError(f"{file}: no data rows below the header")

    groups: dict[tuple[str, str], list[tuple]] = {}
    for r in rows:
        groups.setdefault((r[1], r[2]), []).append(r)
    name_volumes: dict[str, set[str]] = {}
    for volume, name in groups:
        name_volumes.setdefault(name, set()).add(volume)

    point_rows, prop_rows = [], []
    for pid, ((volume, name), grows) in enumerate(groups.items(), start=1):
        first = grows[0]
        run = 1
        point_rows.append((pid, first, 1))
        for prev, r in zip(grows, grows[1:], strict=False):
            for c, i in (("B", 4), ("D", 5), ("P", 6)):
                if r[i] != first[i]:
                    raise MeasuredDataError(
                        f"{file}, line {r[0]}, column {c}: {r[i]:g} differs from {first[i]:g} "
                        f"on line {first[0]} for the same propeller {name!r}")
            if r[7] < RESTART_FRACTION * prev[7]:
                run += 1
            elif r[7] < prev[7] * (1.0 - REPEAT_TOLERANCE):
                raise MeasuredDataError(
                    f"{file}, line {r[0]}, column N: speed {r[7]:g} rpm is below {prev[7]:g} rpm "
                    f"on line {prev[0]} within propeller {name!r}; speeds must increase within "
                    f"a run (a new run starts below {RESTART_FRACTION:g} of the previous speed)")
            point_rows.append((pid, r, run))
        key = name if len(name_volumes[name]) == 1 else f"{name} [vol {volume}]"
        d, p = first[5] * INCH, first[6] * INCH
        ratio = first[6] / first[5]
        lo, hi = PLAUSIBLE_PITCH_RATIO
        prop_rows.append({"propeller": pid, "key": key, "volume": volume, "name": name,
                          "family": first[3], "blades": first[4], "diameter_m": d,
                          "pitch_m": p, "pitch_ratio": ratio, "points": len(grows),
                          "runs": run, "first_line": first[0],
                          "doubtful": bool(ratio < lo or ratio > hi)})
    props = pd.DataFrame(prop_rows).set_index("propeller")
    pts = pd.DataFrame([{
        "propeller": pid, "line": r[0], "run": run, "speed_rpm": r[7], "thrust_coeff": r[8],
        "power_coeff": r[9], "torque_coeff": torque_coefficient_from_power(r[9])}
        for pid, r, run in point_rows])
    pts = pts.join(props[["key", "volume", "name", "family", "blades", "diameter_m", "pitch_m",
                          "pitch_ratio"]], on="propeller")
    pts = pts.sort_values(["propeller", "line"], kind="stable").reset_index(drop=True)
    return UiucData(file, pts, props)
