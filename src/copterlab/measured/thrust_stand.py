"""Readers of thrust-stand sweeps: RCbenchmark whitespace text and CSV with named columns.

Two formats (``docs/measured-data.md``):

``rcbenchmark``
    Whitespace-separated numbers, no header, one test point per line, as in the example
    sweep of an RCbenchmark 1580: ESC command [µs], torque [N·m], thrust [N], speed [rpm],
    current [A], and optionally a sixth column, the supply voltage [V]. Lines starting with
    ``#`` are comments.
``csv``
    Comma-separated with a header naming the columns, as the RCbenchmark/Tyto software
    exports it (UTF-8 with or without BOM, or Windows-1252; CR, LF or CRLF line endings).
    Accepted names (case-insensitive): command ``command_us``, ``esc_us``,
    ``ESC signal (µs)``; thrust ``thrust_n``, ``Thrust (N)``, ``Thrust (gf)``,
    ``Thrust (kgf)``, ``Thrust (lbf)``, ``Thrust (ozf)`` (converted to N with standard
    gravity); speed ``speed_rpm``, ``rpm``, ``Motor Electrical Speed (RPM)``, ``Motor Optical
    Speed (RPM)`` (with both, the one with the most non-zero readings); current
    ``current_a``, ``Current (A)``; optional torque ``torque_nm``, ``Torque (N·m)`` (stands
    without a torque cell: ``torque_nm`` is None) and voltage ``voltage_v``,
    ``Voltage (V)``. Other columns (``Time (s)``, powers, efficiencies, ...) are ignored.

Rows are kept in file order (the example sweeps up and then down: both directions are kept).
Rows with zero speed (motor stopped) are kept and marked by :attr:`ThrustStandSweep.running`.
"""

from __future__ import annotations

import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from copterlab.catalog.readers import csv_records
from copterlab.measured import MeasuredDataError
from copterlab.units import GRAM_FORCE, INCH, KILOGRAM_FORCE, OUNCE_FORCE, POUND_FORCE, RPM

FORMATS = ("rcbenchmark", "csv")

RCBENCHMARK_COLUMNS = ("command_us", "torque_nm", "thrust_n", "speed_rpm", "current_a",
                       "voltage_v")
"""Column order of the rcbenchmark text format (the sixth, voltage, is optional)."""

ALIASES: dict[str, tuple[str, ...]] = {
    "command_us": ("command_us", "esc_us", "command (us)", "command (µs)", "esc signal (µs)",
                   "esc signal (us)", "esc (µs)", "esc (us)", "pwm_us", "throttle_us"),
    "torque_nm": ("torque_nm", "torque (n·m)", "torque (n.m)", "torque (nm)", "torque (n m)",
                  "torque (n*m)", "torque (n⋅m)"),
    "thrust_n": ("thrust_n", "thrust (n)", "thrust_gf", "thrust (gf)", "thrust (g)",
                 "thrust_kgf", "thrust (kgf)", "thrust (kg)", "thrust_lbf", "thrust (lbf)",
                 "thrust (lb)", "thrust_ozf", "thrust (ozf)", "thrust (oz)"),
    "speed_rpm": ("speed_rpm", "rpm", "speed (rpm)", "motor electrical speed (rpm)",
                  "motor optical speed (rpm)"),
    "current_a": ("current_a", "current (a)"),
    "voltage_v": ("voltage_v", "voltage (v)"),
}
"""Accepted CSV header names of each quantity (compared lower-case, spaces collapsed).

The RCbenchmark/Tyto software writes ``Time (s), ESC signal (µs), Servo 1-3 (µs),
[AccX/Y/Z (g), Torque (N·m),] Thrust (gf|kgf|N|lbf), Voltage (V), Current (A), Motor
Electrical Speed (RPM), Motor Optical Speed (RPM), Electrical Power (W), [Mechanical Power
(W), Motor Efficiency (%), Propeller Mech. Efficiency (gf/W),] Overall Efficiency (gf/W),
App message``; the columns not listed here are ignored."""

THRUST_UNITS: dict[str, float] = {
    "thrust_n": 1.0, "thrust (n)": 1.0,
    "thrust_gf": GRAM_FORCE, "thrust (gf)": GRAM_FORCE, "thrust (g)": GRAM_FORCE,
    "thrust_kgf": KILOGRAM_FORCE, "thrust (kgf)": KILOGRAM_FORCE, "thrust (kg)": KILOGRAM_FORCE,
    "thrust_lbf": POUND_FORCE, "thrust (lbf)": POUND_FORCE, "thrust (lb)": POUND_FORCE,
    "thrust_ozf": OUNCE_FORCE, "thrust (ozf)": OUNCE_FORCE, "thrust (oz)": OUNCE_FORCE,
}
"""Newtons per unit of each thrust header (gram-force etc. with standard gravity)."""

REQUIRED = ("command_us", "thrust_n", "speed_rpm", "current_a")
"""Columns every CSV sweep needs; torque and voltage are optional."""


@dataclass(frozen=True, eq=False)
class ThrustStandSweep:
    """One thrust-stand sweep: one motor, propeller and ESC on one supply.

    Attributes
    ----------
    source : str
        File read.
    format : str
        ``"rcbenchmark"`` or ``"csv"``.
    command_us : ndarray, shape (k,)
        ESC command pulse width [µs].
    torque_nm : ndarray, shape (k,), or None
        Shaft torque M [N·m]; None when the stand has no torque cell.
    thrust_n : ndarray, shape (k,)
        Thrust T [N] (converted from the file's unit).
    speed_rad_s : ndarray, shape (k,)
        Rotor speed ω ≥ 0 [rad/s].
    current_a : ndarray, shape (k,)
        Supply (ESC input) current [A].
    voltage_v : ndarray, shape (k,), or None
        Supply voltage per point [V], when the file has it.
    lines : ndarray of int, shape (k,)
        File line of each point.
    notes : tuple of str
        What the reader decided (thrust unit converted, which speed column, encoding).
    """

    source: str
    format: str
    command_us: np.ndarray
    torque_nm: np.ndarray | None
    thrust_n: np.ndarray
    speed_rad_s: np.ndarray
    current_a: np.ndarray
    voltage_v: np.ndarray | None
    lines: np.ndarray
    notes: tuple[str, ...] = ()

    @property
    def has_torque(self) -> bool:
        """True when the sweep has measured torque."""
        return self.torque_nm is not None

    @property
    def running(self) -> np.ndarray:
        """True where the rotor turns (speed > 0); stopped rows are excluded from fits."""
        return self.speed_rad_s > 0

    @property
    def speed_rpm(self) -> np.ndarray:
        """Speed [rpm]."""
        return self.speed_rad_s / RPM

    def __len__(self) -> int:
        return int(self.command_us.size)

    def to_dataframe(self):
        """The points as a DataFrame (``line, command_us``, ``torque_nm`` if measured,
        ``thrust_n, speed_rpm, current_a``, ``voltage_v`` if measured, ``running``)."""
        import pandas as pd

        cols = {"line": self.lines, "command_us": self.command_us}
        if self.torque_nm is not None:
            cols["torque_nm"] = self.torque_nm
        cols.update({"thrust_n": self.thrust_n, "speed_rpm": self.speed_rpm,
                     "current_a": self.current_a})
        if self.voltage_v is not None:
            cols["voltage_v"] = self.voltage_v
        cols["running"] = self.running
        return pd.DataFrame(cols)


def propeller_size_from_name(name: str) -> tuple[float, float] | None:
    """Diameter and pitch [m] from a ``DxP`` designation in inches inside a name.

    ``"thrust_stand_KDE2814XF-775_10x3.3_3S.txt"`` and ``"sweep_10x3.3.csv"`` give
    (0.254, 0.08382); None when the name holds no such designation.
    """
    # the size may end the name right before the extension ("sweep_10x4.5.csv"): a point
    # after it ends the number unless a digit follows
    m = re.search(r"(?<![\d.])(\d+(?:\.\d+)?)[xX](\d+(?:\.\d+)?)(?!\d|\.\d)",
                  Path(name).name)
    if m is None:
        return None
    return float(m.group(1)) * INCH, float(m.group(2)) * INCH


def _number(text: str, file: str, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        what = "empty cell" if text.strip() == "" else f"{text.strip()!r} is not a number"
        raise MeasuredDataError(f"{file}, line {line}, column {column}: {what}") from None
    if not math.isfinite(value):
        raise MeasuredDataError(f"{file}, line {line}, column {column}: {text.strip()!r} is "
                                f"not a finite number")
    return value


def _text(path: Path, file: str) -> tuple[str, tuple[str, ...]]:
    """The file's text: UTF-8 (with or without BOM), else Windows-1252 (older RCbenchmark
    exports write µ as the single byte 0xB5), with a note saying so."""
    data = path.read_bytes()
    if b"\x00" in data:
        raise MeasuredDataError(f"{file}: not a text file (NUL bytes)")
    try:
        return data.decode("utf-8-sig"), ()
    except UnicodeDecodeError:
        pass
    try:
        return data.decode("cp1252"), ("not UTF-8: read as Windows-1252",)
    except UnicodeDecodeError as e:
        raise MeasuredDataError(f"{file}: not a text file ({e})") from None


def _detect(text: str) -> str:
    for raw in text.splitlines():
        line = raw.strip()
        if line and not line.startswith("#"):
            try:
                [float(c) for c in line.replace(",", " ").split()]
            except ValueError:
                return "csv"
            return "rcbenchmark"
    return "rcbenchmark"


def detect_format(path) -> str:
    """``"rcbenchmark"`` if every cell of the first non-comment line is a number, else
    ``"csv"`` (a header). CR, LF and CRLF line endings and a UTF-8 BOM are accepted."""
    path = Path(path)
    return _detect(_text(path, str(path))[0])


def read_thrust_stand(path, format: str | None = None) -> ThrustStandSweep:
    """Read a thrust-stand sweep.

    Parameters
    ----------
    path : str or Path
        UTF-8 (a BOM is skipped) or Windows-1252 text with CR, LF or CRLF line endings.
    format : {"rcbenchmark", "csv"} or None
        None: :func:`detect_format`.

    Raises
    ------
    MeasuredDataError
        Naming file, line and column: missing column, non-numeric cell, wrong number of
        cells, negative speed, non-positive command or voltage, fewer than 1 data row.
    """
    path = Path(path)
    file = str(path)
    if not path.is_file():
        raise MeasuredDataError(f"{file}: no such file")
    if format is not None and format not in FORMATS:
        raise MeasuredDataError(f"unknown thrust-stand format {format!r}; choose one of "
                                f"{', '.join(FORMATS)}")
    text, notes = _text(path, file)
    fmt = _detect(text) if format is None else format
    columns, lines, more = (_read_rcbenchmark(text, file) if fmt == "rcbenchmark"
                            else _read_csv(text, file))
    if not lines:
        raise MeasuredDataError(f"{file}: no data rows")
    for name, values in columns.items():
        bad = {"command_us": values <= 0, "speed_rpm": values < 0,
               "voltage_v": values <= 0}.get(name)
        if bad is not None and bad.any():
            i = int(np.argmax(bad))
            rule = ">= 0" if name == "speed_rpm" else "> 0"
            raise MeasuredDataError(f"{file}, line {lines[i]}, column "
                                    f"{more['headers'].get(name, name)}: {values[i]:g} must "
                                    f"be {rule}")
    return ThrustStandSweep(file, fmt, columns["command_us"], columns.get("torque_nm"),
                            columns["thrust_n"], columns["speed_rpm"] * RPM,
                            columns["current_a"], columns.get("voltage_v"),
                            np.array(lines, dtype=np.int64), notes + tuple(more["notes"]))


def _read_rcbenchmark(text: str, file: str):
    rows, lines = [], []
    width = None
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = line.replace(",", " ").split()
        if width is None:
            width = len(cells)
            if width not in (5, 6):
                raise MeasuredDataError(
                    f"{file}, line {number}: {width} columns; the rcbenchmark format has "
                    f"5 (command µs, torque N·m, thrust N, speed rpm, current A) or 6 "
                    f"(and voltage V)")
        elif len(cells) != width:
            missing = RCBENCHMARK_COLUMNS[len(cells)] if len(cells) < width else None
            detail = f" (missing column {missing})" if missing else ""
            raise MeasuredDataError(f"{file}, line {number}: {len(cells)} cells, expected "
                                    f"{width}{detail}")
        rows.append([_number(c, file, number, RCBENCHMARK_COLUMNS[j])
                     for j, c in enumerate(cells)])
        lines.append(number)
    a = np.array(rows, dtype=float).reshape(len(rows), width or 5)
    columns = {name: a[:, j] for j, name in enumerate(RCBENCHMARK_COLUMNS[:a.shape[1]])}
    return columns, lines, {"headers": {}, "notes": []}


def _normal(name: str) -> str:
    return " ".join(name.strip().lower().replace("μ", "µ").split())


def _read_csv(text: str, file: str):
    records = list(csv_records(io.StringIO(text, newline=""), comments=True))
    if not records:
        return {}, [], {"headers": {}, "notes": []}
    header_line, header = records[0]
    names = [_normal(h) for h in header]
    index: dict[str, list[int]] = {}
    for quantity, aliases in ALIASES.items():
        hits = [i for i, n in enumerate(names) if n in aliases]
        if len(hits) > 1 and quantity != "speed_rpm":
            raise MeasuredDataError(
                f"{file}, line {header_line}: columns {', '.join(header[i] for i in hits)} "
                f"all give {quantity}; keep one")
        if hits:
            index[quantity] = hits
    missing = [q for q in REQUIRED if q not in index]
    if missing:
        raise MeasuredDataError(
            f"{file}, line {header_line}: missing column{'s' if len(missing) > 1 else ''} "
            f"{', '.join(missing)} (the header has: {', '.join(h.strip() for h in header)})")
    body = records[1:]
    for line, record in body:
        if len(record) < len(header):
            raise MeasuredDataError(f"{file}, line {line}: {len(record)} cells but the header "
                                    f"has {len(header)} columns")
    notes = []
    speed_hits = index["speed_rpm"]
    if len(speed_hits) > 1:
        # e.g. both "Motor Electrical Speed" and "Motor Optical Speed": the stand writes 0 in
        # the one without a sensor; take the column with the most positive readings
        def positives(i):
            n = 0
            for _, record in body:
                try:
                    n += float(record[i]) > 0
                except ValueError:
                    pass
            return n

        best = max(speed_hits, key=positives)
        notes.append(f"speed from column {header[best].strip()!r} (of "
                     f"{', '.join(repr(header[i].strip()) for i in speed_hits)})")
        index["speed_rpm"] = [best]
    thrust_name = names[index["thrust_n"][0]]
    factor = THRUST_UNITS.get(thrust_name, 1.0)
    if factor != 1.0:
        notes.append(f"thrust converted from {header[index['thrust_n'][0]].strip()!r} to N")
    headers = {q: header[hits[0]].strip() for q, hits in index.items()}
    columns = {}
    for quantity, hits in index.items():
        j = hits[0]
        columns[quantity] = np.array(
            [_number(record[j], file, line, headers[quantity]) for line, record in body],
            dtype=float)
    columns["thrust_n"] = columns["thrust_n"] * factor
    return columns, [line for line, _ in body], {"headers": headers, "notes": notes}
