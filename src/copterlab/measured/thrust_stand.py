"""Readers of thrust-stand sweeps: RCbenchmark whitespace text and CSV with named columns.

Two formats (``docs/measured-data.md``):

``rcbenchmark``
    Whitespace-separated numbers, no header, one test point per line, as in the example
    sweep of an RCbenchmark 1580: ESC command [µs], torque [N·m], thrust [N], speed [rpm],
    current [A], and optionally a sixth column, the supply voltage [V]. Lines starting with
    ``#`` are comments.
``csv``
    Comma-separated with a header naming the columns. Accepted names (case-insensitive):
    command ``command_us``, ``esc_us``, ``ESC signal (µs)``; torque ``torque_nm``,
    ``Torque (N·m)``; thrust ``thrust_n``, ``Thrust (N)``; speed ``speed_rpm``, ``rpm``,
    ``Motor Electrical Speed (rpm)``, ``Motor Optical Speed (rpm)``; current ``current_a``,
    ``Current (A)``; optional voltage ``voltage_v``, ``Voltage (V)``. Other columns are
    ignored. Thrust must be in newtons (an RCbenchmark export in kgf must be converted).

Rows are kept in file order (the example sweeps up and then down: both directions are kept).
Rows with zero speed (motor stopped) are kept and marked by :attr:`ThrustStandSweep.running`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from copterlab.catalog.readers import csv_records
from copterlab.measured import MeasuredDataError
from copterlab.units import INCH, RPM

FORMATS = ("rcbenchmark", "csv")

RCBENCHMARK_COLUMNS = ("command_us", "torque_nm", "thrust_n", "speed_rpm", "current_a",
                       "voltage_v")
"""Column order of the rcbenchmark text format (the sixth, voltage, is optional)."""

ALIASES: dict[str, tuple[str, ...]] = {
    "command_us": ("command_us", "esc_us", "command (us)", "command (µs)", "esc signal (µs)",
                   "esc signal (us)", "esc (µs)", "esc (us)", "pwm_us", "throttle_us"),
    "torque_nm": ("torque_nm", "torque (n·m)", "torque (n.m)", "torque (nm)", "torque (n m)",
                  "torque (n*m)"),
    "thrust_n": ("thrust_n", "thrust (n)"),
    "speed_rpm": ("speed_rpm", "rpm", "speed (rpm)", "motor electrical speed (rpm)",
                  "motor optical speed (rpm)"),
    "current_a": ("current_a", "current (a)"),
    "voltage_v": ("voltage_v", "voltage (v)"),
}
"""Accepted CSV header names of each quantity (compared lower-case, spaces collapsed)."""

REQUIRED = ("command_us", "torque_nm", "thrust_n", "speed_rpm", "current_a")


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
    torque_nm : ndarray, shape (k,)
        Shaft torque M [N·m].
    thrust_n : ndarray, shape (k,)
        Thrust T [N].
    speed_rad_s : ndarray, shape (k,)
        Rotor speed ω ≥ 0 [rad/s].
    current_a : ndarray, shape (k,)
        Supply (ESC input) current [A].
    voltage_v : ndarray, shape (k,), or None
        Supply voltage per point [V], when the file has it.
    lines : ndarray of int, shape (k,)
        File line of each point.
    """

    source: str
    format: str
    command_us: np.ndarray
    torque_nm: np.ndarray
    thrust_n: np.ndarray
    speed_rad_s: np.ndarray
    current_a: np.ndarray
    voltage_v: np.ndarray | None
    lines: np.ndarray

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
        """The points as a DataFrame (``line, command_us, torque_nm, thrust_n, speed_rpm,
        current_a``, ``voltage_v`` if measured, ``running``)."""
        import pandas as pd

        cols = {"line": self.lines, "command_us": self.command_us, "torque_nm": self.torque_nm,
                "thrust_n": self.thrust_n, "speed_rpm": self.speed_rpm,
                "current_a": self.current_a}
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


def detect_format(path) -> str:
    """``"rcbenchmark"`` if every cell of the first non-comment line is a number, else
    ``"csv"`` (a header)."""
    with open(path, encoding="utf-8-sig", errors="replace") as f:
        for raw in f:
            text = raw.strip()
            if text and not text.startswith("#"):
                try:
                    [float(c) for c in text.replace(",", " ").split()]
                except ValueError:
                    return "csv"
                return "rcbenchmark"
    return "rcbenchmark"


def read_thrust_stand(path, format: str | None = None) -> ThrustStandSweep:
    """Read a thrust-stand sweep.

    Parameters
    ----------
    path : str or Path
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
    fmt = detect_format(path) if format is None else format
    if fmt not in FORMATS:
        raise MeasuredDataError(f"unknown thrust-stand format {fmt!r}; choose one of "
                                f"{', '.join(FORMATS)}")
    try:
        rows, lines, has_voltage = (_read_rcbenchmark(path, file) if fmt == "rcbenchmark"
                                    else _read_csv(path, file))
    except UnicodeDecodeError as e:
        raise MeasuredDataError(f"{file}: not a text file ({e})") from None
    if not rows:
        raise MeasuredDataError(f"{file}: no data rows")
    a = np.array(rows, dtype=float)
    for j, name in enumerate(RCBENCHMARK_COLUMNS[:6 if has_voltage else 5]):
        bad = {"command_us": a[:, j] <= 0, "speed_rpm": a[:, j] < 0,
               "voltage_v": a[:, j] <= 0}.get(name)
        if bad is not None and bad.any():
            i = int(np.argmax(bad))
            rule = ">= 0" if name == "speed_rpm" else "> 0"
            raise MeasuredDataError(f"{file}, line {lines[i]}, column {name}: {a[i, j]:g} must "
                                    f"be {rule}")
    return ThrustStandSweep(file, fmt, a[:, 0], a[:, 1], a[:, 2], a[:, 3] * RPM, a[:, 4],
                            a[:, 5] if has_voltage else None, np.array(lines, dtype=np.int64))


def _read_rcbenchmark(path: Path, file: str):
    rows, lines = [], []
    width = None
    with open(path, encoding="utf-8-sig") as f:
        for number, raw in enumerate(f, start=1):
            text = raw.strip()
            if not text or text.startswith("#"):
                continue
            cells = text.replace(",", " ").split()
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
    return rows, lines, width == 6


def _normal(name: str) -> str:
    return " ".join(name.strip().lower().replace("μ", "µ").split())


def _read_csv(path: Path, file: str):
    with open(path, newline="", encoding="utf-8-sig") as f:
        records = list(csv_records(f, comments=True))
    if not records:
        return [], [], False
    header_line, header = records[0]
    names = [_normal(h) for h in header]
    index: dict[str, int] = {}
    for quantity, aliases in ALIASES.items():
        hits = [i for i, n in enumerate(names) if n in aliases]
        if len(hits) > 1 and quantity != "speed_rpm":
            raise MeasuredDataError(
                f"{file}, line {header_line}: columns {', '.join(header[i] for i in hits)} "
                f"all give {quantity}; keep one")
        if hits:
            index[quantity] = hits[0]
    missing = [q for q in REQUIRED if q not in index]
    if missing:
        raise MeasuredDataError(
            f"{file}, line {header_line}: missing column{'s' if len(missing) > 1 else ''} "
            f"{', '.join(missing)} (the header has: {', '.join(h.strip() for h in header)})")
    has_voltage = "voltage_v" in index
    order = list(RCBENCHMARK_COLUMNS[:6 if has_voltage else 5])
    rows, lines = [], []
    for line, record in records[1:]:
        if len(record) < len(header):
            raise MeasuredDataError(f"{file}, line {line}: {len(record)} cells but the header "
                                    f"has {len(header)} columns")
        rows.append([_number(record[index[q]], file, line, header[index[q]].strip())
                     for q in order])
        lines.append(line)
    return rows, lines, has_voltage
