"""Reading component tables as raw cells, with where each row came from.

Every format is read into the same :class:`RawTable` (header, rows of Python values, the
line/row number of each row); :mod:`copterlab.catalog.validation` then checks and converts
the cells. Nothing here interprets values, so one validator serves CSV, Excel, Parquet and
in-memory DataFrames alike.
"""

import csv
from dataclasses import dataclass, field
from pathlib import Path

from copterlab.catalog.problems import CatalogProblem
from copterlab.catalog.schema import TABLES

FORMATS: tuple[str, ...] = (".csv", ".xlsx", ".parquet")
"""File suffixes a table may have (one file per table)."""


@dataclass
class RawTable:
    """One table as read: normalised header, cells and the origin of each row."""

    name: str
    """Table name (``"motors"``)."""
    file: str
    """Label used in messages (``"motors.csv"``, ``"catalog.xlsx[motors]"``)."""
    header: list[str]
    """Column names, stripped and lower-cased, one per cell of a row."""
    rows: list[list]
    """Cells (str, int, float, None, ...) of each non-empty row, as long as the header."""
    lines: list[int]
    """Line (CSV), sheet row (Excel) or record number (Parquet) of each row."""
    line_kind: str = "line"
    """Word for ``lines`` in messages."""
    problems: list[CatalogProblem] = field(default_factory=list)
    """Problems found while reading (unreadable file, duplicate header, ragged row)."""
    readable: bool = True
    """False when the file could not be read at all (its one problem says why)."""


@dataclass(frozen=True)
class TableSource:
    """Where one table of a catalog lives."""

    name: str
    path: Path
    label: str
    sheet: str | None = None
    """Sheet name for a table inside a workbook; None for a file of its own."""


def is_empty(cell) -> bool:
    """True for a cell that holds nothing (None, blank text, float NaN)."""
    if cell is None:
        return True
    if isinstance(cell, str):
        return cell.strip() == ""
    return isinstance(cell, float) and cell != cell


def locate_tables(path: Path) -> tuple[list[TableSource], list[CatalogProblem]]:
    """Find the four tables of a catalog folder or workbook.

    Parameters
    ----------
    path : Path
        A folder holding ``propellers``, ``motors``, ``escs`` and ``batteries`` each as
        ``.csv``, ``.xlsx`` or ``.parquet`` (file names matched case-insensitively; other
        files are ignored), or one ``.xlsx`` workbook with a sheet per table (also found
        as the only ``.xlsx`` file of a folder that holds no table files).

    Returns
    -------
    sources, problems
        The tables found, and a problem for each table missing or given twice.
    """
    problems: list[CatalogProblem] = []
    if not path.exists():
        return [], [CatalogProblem(str(path), None, None, None, "no such file or folder")]
    if path.is_file():
        if path.suffix.lower() != ".xlsx":
            return [], [CatalogProblem(
                path.name, None, None, None,
                "a catalog is a folder of tables or one .xlsx workbook with a sheet per table")]
        return _locate_sheets(path)
    found: dict[str, list[Path]] = {name: [] for name in TABLES}
    try:
        entries = sorted(path.iterdir())
    except OSError as e:
        return [], [CatalogProblem(str(path), None, None, None, f"cannot list folder: {e}")]
    for entry in entries:
        if entry.is_file() and entry.stem.lower() in found and entry.suffix.lower() in FORMATS:
            found[entry.stem.lower()].append(entry)
    if not any(found.values()):
        workbooks = [e for e in entries if e.is_file() and e.suffix.lower() == ".xlsx"
                     and not e.name.startswith(("~$", "."))]
        if len(workbooks) == 1:  # a folder holding just one workbook: read its sheets
            return _locate_sheets(workbooks[0])
    sources = []
    for name in TABLES:
        files = found[name]
        if not files:
            problems.append(CatalogProblem(
                f"{name}.*", None, None, None,
                f"no {name} table in the folder (expected {name}.csv, {name}.xlsx or "
                f"{name}.parquet)"))
        elif len(files) > 1:
            problems.append(CatalogProblem(
                ", ".join(f.name for f in files), None, None, None,
                f"{name} is given {len(files)} times; keep exactly one of these files"))
        else:
            sources.append(TableSource(name, files[0], files[0].name))
    return sources, problems


def _locate_sheets(path: Path) -> tuple[list[TableSource], list[CatalogProblem]]:
    try:
        sheets = _sheet_names(path)
    except Exception as e:  # any openpyxl/zip failure means an unreadable workbook
        return [], [CatalogProblem(path.name, None, None, None, f"cannot read workbook: {e}")]
    by_name: dict[str, list[str]] = {}
    for sheet in sheets:
        by_name.setdefault(sheet.strip().lower(), []).append(sheet)
    sources, problems = [], []
    for name in TABLES:
        matches = by_name.get(name, [])
        label = f"{path.name}[{name}]"
        if not matches:
            problems.append(CatalogProblem(
                path.name, None, None, None,
                f"no sheet named {name} (the workbook has: {', '.join(sheets) or 'none'})"))
        elif len(matches) > 1:
            problems.append(CatalogProblem(
                path.name, None, None, None,
                f"sheets {', '.join(matches)} all name the {name} table; keep one"))
        else:
            sources.append(TableSource(name, path, label, sheet=matches[0]))
    return sources, problems


def _sheet_names(path: Path) -> list[str]:
    import openpyxl

    wb = openpyxl.load_workbook(path, read_only=True, data_only=True)
    try:
        return list(wb.sheetnames)
    finally:
        wb.close()


MAX_FILE_BYTES = 100_000_000
"""Largest table file read [B] (100 MB: about a million CSV rows, far beyond any parts
catalog; the cells of a larger file would take several GB of memory)."""

MAX_LINE_CHARS = 65_536
"""Longest CSV line read [characters] (a catalog row is about 100; the cap keeps a
200,000-cell header from taking minutes and memory)."""


class TableTooLarge(Exception):
    """A table file or one of its lines is beyond :data:`MAX_FILE_BYTES` /
    :data:`MAX_LINE_CHARS` (reported as a problem, not raised to the caller)."""


def read_table(source: TableSource, suffix: str | None = None) -> RawTable:
    """Read one table's cells; an unreadable file gives a table with a problem and no rows.

    ``suffix`` overrides the format given by the file name (``".csv"``, ...)."""
    suffix = source.path.suffix.lower() if suffix is None else suffix
    reader = {".csv": _read_csv, ".xlsx": _read_xlsx, ".parquet": _read_parquet}[suffix]
    try:
        size = source.path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise TableTooLarge(f"the file is {size:,} bytes; a table may have at most "
                                f"{MAX_FILE_BYTES:,}")
        return reader(source)
    except Exception as e:  # unreadable file of whatever kind: report, don't crash
        kind = {".csv": "line", ".xlsx": "sheet row", ".parquet": "record"}[suffix]
        table = RawTable(source.name, source.label, [], [], [], kind, readable=False)
        hint = " (CSV files must be UTF-8 text)" if isinstance(e, UnicodeDecodeError) else ""
        what = str(e) if isinstance(e, TableTooLarge) else f"{type(e).__name__}: {e}"
        table.problems.append(CatalogProblem(
            source.label, None, None, None, f"cannot read file: {what}{hint}"))
        return table


def _bounded_lines(f):
    """The lines of an open text file, refusing one longer than :data:`MAX_LINE_CHARS`
    (read in bounded pieces, so a huge line is never held whole)."""
    number = 0
    while True:
        line = f.readline(MAX_LINE_CHARS + 1)
        if not line:
            return
        number += 1
        if len(line) > MAX_LINE_CHARS:
            raise TableTooLarge(f"line {number} is longer than {MAX_LINE_CHARS:,} characters")
        yield line


def read_csv_cells(path, label: str | None = None, name: str = "") -> RawTable:
    """Read any CSV file (UTF-8, optional BOM) as a :class:`RawTable` with line numbers.

    The one line-numbered CSV reader of copterlab (catalog tables and the measured side
    files use it): blank lines are skipped but counted, so ``lines`` are the file's line
    numbers; a quoted cell spanning lines is numbered by the line it starts on. An
    unreadable file (missing, not UTF-8, not CSV) gives ``readable=False`` and one problem;
    an empty file gives an empty ``header``.

    Parameters
    ----------
    path : str or Path
    label : str, optional
        File label used in problems (default: the path as given).
    name : str
        Table name recorded in the result.
    """
    path = Path(path)
    return read_table(TableSource(name, path, str(path) if label is None else label),
                      suffix=".csv")


def csv_records(f, comments: bool = False):
    """``(line number, cells)`` of each non-blank record of an open CSV text file.

    Blank records are skipped but counted, so the numbers are the file's lines (a quoted
    cell spanning lines is numbered by the line it starts on). With ``comments`` a record
    whose first cell starts with ``#`` is skipped too. Open the file with ``newline=""``.
    """
    reader = csv.reader(f)
    previous_end = 0
    for record in reader:
        start = previous_end + 1
        previous_end = reader.line_num
        if all(is_empty(c) for c in record):
            continue
        if comments and record[0].strip().startswith("#"):
            continue
        yield start, record


def _read_csv(source: TableSource) -> RawTable:
    table = RawTable(source.name, source.label, [], [], [], "line")
    with open(source.path, newline="", encoding="utf-8-sig") as f:
        header_found = False
        for start, record in csv_records(_bounded_lines(f)):
            if not header_found:
                header_found = True
                _set_header(table, record, start)
                continue
            _add_row(table, record, start)
    return table


def _read_xlsx(source: TableSource) -> RawTable:
    import openpyxl

    table = RawTable(source.name, source.label, [], [], [], "sheet row")
    wb = openpyxl.load_workbook(source.path, read_only=True, data_only=True)
    try:
        if source.sheet is not None:
            ws = wb[source.sheet]
        else:  # a file of its own: the sheet named like the table, else the first sheet
            named = [n for n in wb.sheetnames if n.strip().lower() == source.name]
            ws = wb[named[0]] if named else wb.worksheets[0]
        ws.reset_dimensions()  # don't trust the stored sheet size: read every row
        header_found = False
        for number, record in enumerate(ws.iter_rows(min_row=1, values_only=True), start=1):
            record = list(record)
            if all(is_empty(c) for c in record):
                continue
            if not header_found:
                header_found = True
                _set_header(table, record, number)
                continue
            _add_row(table, record, number)
    finally:
        wb.close()
    return table


def _read_parquet(source: TableSource) -> RawTable:
    import pyarrow.parquet as pq

    arrow = pq.read_table(source.path)
    table = RawTable(source.name, source.label, [], [], [], "record")
    columns = [arrow.column(i).to_pylist() for i in range(arrow.num_columns)]
    _set_header(table, list(arrow.column_names), None)
    for i in range(arrow.num_rows):
        record = [col[i] for col in columns]
        if all(is_empty(c) for c in record):
            continue
        _add_row(table, record, i + 1)
    return table


def read_frame(name: str, frame, label: str) -> RawTable:
    """Read an in-memory DataFrame as a table (an index named ``id`` becomes the id column)."""
    if frame.index.name is not None:
        frame = frame.reset_index()
    table = RawTable(name, label, [], [], [], "record")
    _set_header(table, [str(c) for c in frame.columns], None)
    columns = [frame.iloc[:, j].tolist() for j in range(frame.shape[1])]
    for i in range(frame.shape[0]):
        record = [col[i] for col in columns]
        if all(is_empty(c) for c in record):
            continue
        _add_row(table, record, i + 1)
    return table


def _set_header(table: RawTable, record: list, line: int | None) -> None:
    names = ["" if c is None else str(c).strip().lower() for c in record]
    # Trailing unnamed columns are dropped only if no row fills them (checked in _add_row).
    while names and names[-1] == "":
        names.pop()
    table.header = names
    seen: dict[str, int] = {}
    for position, name in enumerate(names, start=1):
        if name == "":
            table.problems.append(CatalogProblem(
                table.file, None, line, f"#{position}", "column without a name in the header",
                table.line_kind))
        elif name in seen:
            table.problems.append(CatalogProblem(
                table.file, None, line, name,
                f"column appears twice in the header (positions {seen[name]} and {position})",
                table.line_kind))
        else:
            seen[name] = position
    if len(names) == 1 and ";" in names[0]:
        table.problems.append(CatalogProblem(
            table.file, None, line, None,
            "the header is one column containing ';': the file must be comma-separated",
            table.line_kind))


def _add_row(table: RawTable, record: list, line: int) -> None:
    width = len(table.header)
    if len(record) > width:
        extra = record[width:]
        if not all(is_empty(c) for c in extra):
            table.problems.append(CatalogProblem(
                table.file, None, line, None,
                f"row has {width + len(extra)} cells but the header names only {width} "
                f"columns (extra: {', '.join(repr(c) for c in extra if not is_empty(c))})",
                table.line_kind))
        record = record[:width]
    elif len(record) < width:
        record = record + [None] * (width - len(record))
    table.rows.append(record)
    table.lines.append(line)
