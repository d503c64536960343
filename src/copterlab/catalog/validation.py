"""Checking and converting a raw table against its schema, collecting every problem.

The rules are those of :mod:`copterlab.catalog.schema` (documented in docs/catalog.md):
missing column, empty cell, value that is not a number, not finite, not whole (id,
blades), outside its rule (> 0, >= 0, 2..12 blades, id 1..2^53), duplicate id, a propeller
designation that cannot be read or disagrees with the dimensions, and two cross-column rules
of the motor model (eq 3.12). No row is dropped silently: a row with a problem is reported and
left out of the table only for display purposes; :func:`load_catalog` refuses the catalog.
"""

import difflib
import math
import numbers
from dataclasses import dataclass, replace

import numpy as np

from copterlab.catalog.designation import PropellerSize, parse_propeller_designation
from copterlab.catalog.problems import CatalogProblem
from copterlab.catalog.readers import RawTable, is_empty
from copterlab.catalog.schema import (
    DESIGNATION_TOLERANCE_M,
    MAX_BLADES,
    MAX_ID,
    MIN_BLADES,
    SCHEMAS,
    Column,
    TableSchema,
)
from copterlab.catalog.table import (
    NUMERIC,
    RAW,
    TEXT,
    ComponentTable,
    number_array,
    object_array,
)
from copterlab.numbers import NumberError, parse_int, parse_real

_DIMENSIONS = ("diameter_m", "pitch_m", "blades")


@dataclass(frozen=True)
class ValidatedTable:
    """A table after validation.

    Attributes
    ----------
    table : ComponentTable
        The valid rows, sorted by id; numeric columns float64 (``blades`` int64), with the
        file and line of each row. Equals the whole table when ``problems`` is empty.
    rows_read : int
        Number of non-empty rows in the file.
    problems : tuple of CatalogProblem
        Every problem of the table, in file order.
    """

    table: ComponentTable
    rows_read: int
    problems: tuple[CatalogProblem, ...]

    @property
    def frame(self):
        """:attr:`table` as a pandas DataFrame indexed by int ``id`` (imports pandas)."""
        return self.table.to_frame()


def show(cell) -> str:
    """A cell as shown in messages: text quoted, numbers plain."""
    if isinstance(cell, str):
        return f'"{cell}"'
    return str(cell)


def _empty(cell) -> str:
    return "empty cell (NaN)" if isinstance(cell, float) else "empty cell"


def parse_number(cell) -> tuple[float | None, str | None]:
    """Parse a numeric cell: ``(value, None)`` or ``(None, what is wrong)``.

    Accepts ints, floats and number text of the one grammar of :mod:`copterlab.numbers`
    (ASCII decimal; no ``_`` separators, no non-ASCII digits); refuses empty cells,
    booleans, non-finite values and decimal commas (with a hint)."""
    if is_empty(cell):
        return None, _empty(cell)
    if isinstance(cell, bool):
        return None, f"value {show(cell)} is not a number"
    if isinstance(cell, numbers.Real):
        try:
            value = float(cell)
        except OverflowError:  # an int beyond float range
            return None, f"value {show(cell)} is not finite"
    elif isinstance(cell, str):
        try:
            value = parse_real(cell)
        except NumberError as e:
            if "out of range" in str(e) or "not finite" in str(e):
                return None, f"value {show(cell)} is not finite"
            hint = " (decimal comma? use a point)" if "decimal comma" in str(e) else ""
            return None, f"value {show(cell)} is not a number{hint}"
    else:
        return None, f"value {show(cell)} ({type(cell).__name__}) is not a number"
    if not math.isfinite(value):
        return None, f"value {show(cell)} is not finite"
    return value, None


def _check_rule(column: Column, value: float, cell) -> str | None:
    if column.kind in ("int", "id") and value != round(value):
        return f"value {show(cell)} is not a whole number"
    if column.rule == "positive" and not value > 0:
        return f"value {show(cell)} must be > 0"
    if column.rule == "non-negative" and not value >= 0:
        return f"value {show(cell)} must be >= 0"
    if column.rule == "blades" and not MIN_BLADES <= value <= MAX_BLADES:
        return f"value {show(cell)} must be a whole number from {MIN_BLADES} to {MAX_BLADES}"
    if column.plausible is not None:
        low, high = column.plausible
        if not low <= value <= high:
            return (f"value {show(cell)} is outside the plausible range {low:g} to {high:g}"
                    f"{' ' + column.unit if column.unit else ''}")
    if column.rule == "id" and value < 1:
        return f"id {show(cell)} must be a positive integer"
    if column.rule == "id" and value > MAX_ID:
        return f"id {show(cell)} is too large (ids must be at most 2^53 = {MAX_ID})"
    return None


def _text(cell) -> str | float:
    if is_empty(cell):
        return np.nan
    if isinstance(cell, float) and math.isfinite(cell) and cell == round(cell):
        return str(int(cell))
    return str(cell).strip()


def validate_table(raw: RawTable, schema: TableSchema | None = None,
                   allow_unknown_cost: bool = False) -> ValidatedTable:
    """Check a raw table against its schema and convert it.

    Parameters
    ----------
    raw : RawTable
        The table as read by :mod:`copterlab.catalog.readers`.
    schema : TableSchema, optional
        Defaults to the schema of ``raw.name``.
    allow_unknown_cost : bool
        An empty ``cost_usd`` cell is an unknown price (NaN) instead of a problem (a
        catalog whose ``catalog.toml`` says ``allow_unknown_cost = true``).

    Returns
    -------
    ValidatedTable
        The valid rows as a ComponentTable and every problem found (reading problems
        included).
    """
    schema = schema if schema is not None else SCHEMAS[raw.name]
    problems: list[CatalogProblem] = list(raw.problems)
    position: dict[str, int] = {}
    for j, name in enumerate(raw.header):
        if name:
            position.setdefault(name, j)  # the first of a repeated name (linear)

    def problem(row_id, line, column, message):
        problems.append(CatalogProblem(raw.file, row_id, line, column, message, raw.line_kind))

    if not raw.readable:
        return ValidatedTable(_core([], [], schema, [], raw), 0, tuple(problems))
    has_designation = schema.name == "propellers" and "designation" in position
    for column in schema.columns:
        needed = column.required or (column.name in _DIMENSIONS and not has_designation
                                     and schema.name == "propellers")
        if needed and column.name not in position:
            problem(None, None, column.name, _missing_message(column.name, raw.header, schema))
    if not raw.rows and not raw.problems:
        problem(None, None, None, "the table has no components (no rows below the header)")

    ragged_lines = {p.line for p in raw.problems if p.line is not None}
    clean = {c.name: _clean_column([row[position[c.name]] for row in raw.rows], c)
             for c in schema.columns if c.kind != "text" and c.name in position}
    extras = [name for name in position if name not in schema.names]
    ids: list[int | None] = []
    records: list[dict] = []
    valid: list[bool] = []
    for i, (cells, line) in enumerate(zip(raw.rows, raw.lines, strict=True)):
        before = len(problems)
        if clean.get("id") is not None:
            row_id = int(clean["id"][i])
        else:
            row_id = _row_id(cells, position, schema, line, problem)
        record: dict = {"id": row_id}
        for column in schema.columns[1:]:
            j = position.get(column.name)
            cell = cells[j] if j is not None else None
            if column.kind == "text":
                record[column.name] = _text(cell)
                continue
            if clean.get(column.name) is not None:
                record[column.name] = clean[column.name][i]  # whole column already checked
                continue
            if j is None:
                record[column.name] = None  # missing column: reported above (or designation)
                continue
            if is_empty(cell):
                if column.empty_ok or (allow_unknown_cost and column.name == "cost_usd"):
                    record[column.name] = np.nan  # not given: no limit / unknown price
                    continue
                if column.name in _DIMENSIONS and has_designation:
                    record[column.name] = None  # may come from the designation
                    continue
                problem(row_id, line, column.name, _empty(cell))
                record[column.name] = None
                continue
            value, error = parse_number(cell)
            if error is None:
                error = _check_rule(column, value, cell)
            if error is not None:
                problem(row_id, line, column.name, error)
                record[column.name] = np.nan  # marks "bad", distinct from "absent"
                continue
            record[column.name] = value
        if schema.name == "propellers":
            _propeller_dimensions(record, has_designation, row_id, line, problem)
        elif schema.name == "motors":
            _motor_cross_rules(record, row_id, line, problem)
        for name in extras:
            record[name] = cells[position[name]]  # extra column: passed through as read
        ids.append(row_id)
        records.append(record)
        valid.append(len(problems) == before and row_id is not None
                     and line not in ragged_lines)

    _duplicates(ids, raw.lines, valid, problem, raw.line_kind)
    # Reading problems of a row (too many cells) learn the row's id once it is known.
    id_of_line = {line: row_id for line, row_id in zip(raw.lines, ids, strict=True)}
    problems = [replace(p, row_id=id_of_line.get(p.line)) if k < len(raw.problems)
                and p.row_id is None and p.column is None and p.line in id_of_line else p
                for k, p in enumerate(problems)]
    kept = [k for k, ok in enumerate(valid) if ok]
    table = _core([records[k] for k in kept], [raw.lines[k] for k in kept], schema, raw.header,
                  raw)
    return ValidatedTable(table, len(raw.rows), tuple(problems))


def _clean_column(cells: list, column: Column) -> np.ndarray | None:
    """The column as float64 when every cell is a finite number obeying the rule, else
    None (then each cell is checked on its own, to say exactly what is wrong where)."""
    types = set(map(type, cells))
    try:
        if types <= {str}:
            joined = "".join(cells)
            if "_" in joined or not joined.isascii():
                return None  # float() accepts "1_000" and "٣"; the one grammar does not
            values = np.array([float(c) for c in cells], dtype=np.float64)
        elif types <= {float, int}:
            values = np.array(cells, dtype=np.float64)
        else:
            return None
    except (ValueError, OverflowError):
        return None
    if not np.isfinite(values).all():
        return None
    if column.kind in ("int", "id") and not (values == np.round(values)).all():
        return None
    if column.kind in ("int", "id") and (np.abs(values) >= 2.0**53).any():
        return None  # near 2^53 float() may round: each cell is parsed exactly instead
    ok = {
        "positive": lambda v: v > 0,
        "non-negative": lambda v: v >= 0,
        "blades": lambda v: (v >= MIN_BLADES) & (v <= MAX_BLADES),
        "id": lambda v: (v >= 1) & (v <= MAX_ID),
        "none": lambda v: np.ones(v.shape, dtype=bool),
    }[column.rule](values)
    if column.plausible is not None:
        ok &= (values >= column.plausible[0]) & (values <= column.plausible[1])
    return values if ok.all() else None


def _missing_message(name: str, header: list[str], schema: TableSchema) -> str:
    message = "missing column"
    unknown = [h for h in header if h and h not in schema.names]
    close = difflib.get_close_matches(name, unknown, n=1, cutoff=0.75)
    if close:
        message += f' (is "{close[0]}" a misspelling of it?)'
    if name in _DIMENSIONS:
        message += " (or give a designation column such as 10x4.5)"
    return message


def _row_id(cells, position, schema, line, problem) -> int | None:
    j = position.get("id")
    if j is None:
        return None
    cell = cells[j]
    if is_empty(cell):
        problem(None, line, "id", _empty(cell).replace("cell", "id cell"))
        return None
    value, error = parse_number(cell)
    if error is not None:
        problem(None, line, "id", error.replace("value", "id", 1))
        return None
    exact = _exact_integer(cell)
    if exact is not None and exact > MAX_ID:  # 2^53 + 1 must not round to 2^53
        problem(None, line, "id", f"id {show(cell)} is too large (ids must be at most "
                                  f"2^53 = {MAX_ID})")
        return None
    error = _check_rule(schema.column("id"), value, cell)
    if error is not None:
        problem(None, line, "id", error.replace("value", "id", 1))
        return None
    return int(value)


def _exact_integer(cell) -> int | None:
    """The exact integer of a whole-number cell (text of digits, or an int), else None."""
    if isinstance(cell, numbers.Integral) and not isinstance(cell, bool):
        return int(cell)
    if isinstance(cell, str):
        try:
            return parse_int(cell)
        except NumberError:
            return None
    return None


def _propeller_dimensions(record, has_designation, row_id, line, problem) -> None:
    size: PropellerSize | None = None
    designation = record.get("designation")
    if has_designation and isinstance(designation, str):
        try:
            size = parse_propeller_designation(designation)
        except ValueError as e:
            problem(row_id, line, "designation", str(e))
            for name in _DIMENSIONS:
                if record[name] is None:
                    record[name] = np.nan  # unknown because the designation is broken
            return
    for name, from_designation in (("diameter_m", size and size.diameter_m),
                                   ("pitch_m", size and size.pitch_m)):
        value = record[name]
        if value is None:
            if size is None:
                if has_designation:
                    problem(row_id, line, name, "no value and no designation")
                record[name] = np.nan
            else:
                record[name] = from_designation
        elif size is not None and not np.isnan(value) and (
                abs(value - from_designation) > DESIGNATION_TOLERANCE_M):
            problem(row_id, line, name,
                    f"value {value:g} m disagrees with designation \"{designation}\" "
                    f"({from_designation:.5g} m) by more than "
                    f"{DESIGNATION_TOLERANCE_M * 1e3:g} mm")
    blades = record["blades"]
    if blades is None:
        if size is not None and size.blades is not None:
            if not MIN_BLADES <= size.blades <= MAX_BLADES:
                problem(row_id, line, "blades",
                        f"designation \"{designation}\" gives {size.blades} blade(s); "
                        f"{MIN_BLADES} to {MAX_BLADES} are allowed")
                record["blades"] = np.nan
            else:
                record["blades"] = float(size.blades)
        else:
            if has_designation:
                hint = (f'designation "{designation}" gives no blade count (write e.g. '
                        f'"{designation}x2")' if size is not None else "no designation")
                problem(row_id, line, "blades", f"no value and {hint}")
            record["blades"] = np.nan
    elif size is not None and size.blades is not None and not np.isnan(blades) and (
            blades != size.blades):
        problem(row_id, line, "blades",
                f"value {blades:g} disagrees with designation \"{designation}\" "
                f"({size.blades} blades)")


def _ok(*values) -> bool:
    return all(v is not None and not (isinstance(v, float) and math.isnan(v)) for v in values)


def _motor_cross_rules(record, row_id, line, problem) -> None:
    u0, i0 = record["no_load_voltage_v"], record["no_load_current_a"]
    r, imax = record["resistance_ohm"], record["max_current_a"]
    if _ok(u0, i0, r) and not u0 > i0 * r:
        problem(row_id, line, "no_load_voltage_v",
                f"value {u0:g} V must exceed no_load_current_a x resistance_ohm = "
                f"{i0 * r:g} V, else the back-EMF constant (eq 3.12) is not positive")
    if _ok(i0, imax) and not i0 < imax:
        problem(row_id, line, "no_load_current_a",
                f"value {i0:g} A must be below max_current_a = {imax:g} A")
    for low, high, unit in (("min_cells", "max_cells", ""),
                            ("min_propeller_diameter_m", "max_propeller_diameter_m", " m")):
        lo, hi = record.get(low), record.get(high)
        if _ok(lo, hi) and not lo <= hi:
            problem(row_id, line, low, f"value {lo:g}{unit} must not exceed {high} = "
                                       f"{hi:g}{unit}")


def _duplicates(ids, lines, valid, problem, line_kind) -> None:
    first: dict[int, int] = {}
    for k, (row_id, line) in enumerate(zip(ids, lines, strict=True)):
        if row_id is None:
            continue
        if row_id in first:
            j = first[row_id]
            problem(row_id, line, "id",
                    f"duplicate id {row_id} (also on {line_kind} {lines[j]})")
            valid[k] = False
            valid[j] = False
        else:
            first[row_id] = k


def _core(records: list[dict], lines: list[int], schema: TableSchema, header: list[str],
          raw: RawTable) -> ComponentTable:
    """The valid rows as a :class:`ComponentTable` in ascending id order: the schema's
    columns the header has (numeric columns also when absent, as NaN, but for optional
    limits), then the unknown columns as read."""
    order = sorted(range(len(records)), key=lambda k: records[k]["id"])
    records = [records[k] for k in order]
    data: dict[str, np.ndarray] = {}
    kinds: dict[str, str] = {}
    for column in schema.columns[1:]:
        if column.kind == "text":
            if column.name not in header:
                continue
            data[column.name] = object_array(r[column.name] for r in records)
            kinds[column.name] = TEXT
        else:
            if column.empty_ok and column.name not in header:
                continue  # optional limit column not given: no column, no limit
            values = np.array([r[column.name] for r in records], dtype=np.float64)
            if column.kind == "int" and np.isfinite(values).all():
                values = values.astype(np.int64)  # else a missing column: keep NaN, float
            data[column.name] = number_array(values, values.dtype)
            kinds[column.name] = NUMERIC
    for name in (h for h in dict.fromkeys(header) if h and h not in schema.names):
        data[name] = object_array(r[name] for r in records)
        kinds[name] = RAW
    ids = number_array([r["id"] for r in records], np.int64)
    return ComponentTable(schema.name, ids, data, kinds, raw.file,
                          number_array([lines[k] for k in order], np.int64), raw.line_kind)
