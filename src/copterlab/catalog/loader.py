"""Loading, validating and saving catalogs."""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from copterlab.catalog.arrays import CatalogArrays, table_arrays
from copterlab.catalog.problems import CatalogProblem, CatalogValidationError
from copterlab.catalog.readers import FORMATS, locate_tables, read_frame, read_table
from copterlab.catalog.schema import TABLES
from copterlab.catalog.table import ComponentTable, core_of
from copterlab.catalog.validation import ValidatedTable, validate_table
from copterlab.errors import CatalogError
from copterlab.io import check_writable, write_file

if TYPE_CHECKING:  # the DataFrames are built on demand: loading a catalog needs no pandas
    import pandas as pd


class _Table:
    """A table field of :class:`Catalog`: it keeps what was given (a DataFrame or a
    :class:`ComponentTable`) and reads as a DataFrame (built from the core on first read,
    which imports pandas); :meth:`Catalog.core` gives the core without pandas."""

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, catalog, owner=None):
        if catalog is None:
            raise AttributeError(self.name)  # a required field: no class-level default
        given = catalog.__dict__[f"_given_{self.name}"]
        return given.to_frame() if isinstance(given, ComponentTable) else given

    def __set__(self, catalog, value) -> None:
        catalog.__dict__[f"_given_{self.name}"] = value
        catalog.__dict__.pop(f"_core_{self.name}", None)


@dataclass(frozen=True, eq=False)
class Catalog:
    """Four component tables indexed by 1-based int ``id``, SI units in the column names.

    Rows are in ascending id order (the search's tie-break order). Numeric columns are
    float64 except ``blades`` (int64); optional text columns (``name``, ``note``,
    ``designation``) appear when the source has them. Schema: docs/catalog.md.

    A loaded catalog holds each table as a :class:`ComponentTable` (numpy columns and the
    file and line of each row, :meth:`core`), which is all the search and evaluation read;
    the DataFrame attributes are built from it on first access (pandas is imported then).
    A Catalog may also be made from DataFrames (or a mix), which are kept as given.

    Attributes
    ----------
    propellers, motors, escs, batteries : pandas.DataFrame
        The validated tables.
    source : str
        Where the catalog came from (folder or workbook path, or ``"<memory>"``).
    measured_propellers : mapping of propeller id to MeasuredPropeller
        Measured C_T(ω), C_M(ω) tables of some propellers, from the folder's
        ``measured_propellers.csv`` (docs/measured-data.md); empty when there is none.
    """

    propellers: pd.DataFrame = _Table()
    motors: pd.DataFrame = _Table()
    escs: pd.DataFrame = _Table()
    batteries: pd.DataFrame = _Table()
    source: str
    measured_propellers: Mapping = field(default_factory=dict)

    def table(self, name: str) -> pd.DataFrame:
        """The table called ``name`` (``"propellers"``, ``"motors"``, ``"escs"``,
        ``"batteries"``) as a DataFrame."""
        if name not in TABLES:
            raise KeyError(f"no table {name!r}; the tables are {', '.join(TABLES)}")
        return getattr(self, name)

    def core(self, name: str) -> ComponentTable:
        """The table called ``name`` as a :class:`ComponentTable` (no pandas needed for a
        loaded catalog; made once from a DataFrame given instead)."""
        if name not in TABLES:
            raise KeyError(f"no table {name!r}; the tables are {', '.join(TABLES)}")
        cached = self.__dict__.get(f"_core_{name}")
        if cached is None:
            cached = core_of(self.__dict__[f"_given_{name}"])
            self.__dict__[f"_core_{name}"] = cached
        return cached

    def with_tables(self, source: str, **tables) -> Catalog:
        """A copy with some tables (DataFrames or ComponentTables) and the source replaced,
        the other tables kept as they are (no DataFrame built)."""
        given = {name: tables.pop(name, self.__dict__[f"_given_{name}"]) for name in TABLES}
        if tables:
            raise KeyError(f"no table {', '.join(tables)}; the tables are {', '.join(TABLES)}")
        return Catalog(**given, source=source, measured_propellers=self.measured_propellers)

    @property
    def counts(self) -> dict[str, int]:
        """Number of components per table."""
        return {name: len(self.core(name)) for name in TABLES}

    @property
    def set_count(self) -> int:
        """Number of (battery, ESC, motor, propeller) sets: the product of the counts."""
        n = 1
        for count in self.counts.values():
            n *= count
        return n

    def arrays(self) -> CatalogArrays:
        """Every table as float64 numpy arrays in ascending id order (see
        :mod:`copterlab.catalog.arrays`); fresh copies on each call."""
        return CatalogArrays(**{name: table_arrays(name, self.core(name)) for name in TABLES})


@dataclass(frozen=True)
class CatalogInspection:
    """Everything found when reading a catalog, valid or not (what ``copterlab catalog``
    shows).

    Attributes
    ----------
    source : str
        The folder or workbook read.
    tables : dict of str to ValidatedTable
        The tables that could be found and read (valid rows, rows read, problems).
    problems : tuple of CatalogProblem
        Every problem: missing or duplicated table files first, then table by table, then
        the problem of ``measured_propellers.csv`` (its reader stops at the first one).
    measured_propellers : mapping of propeller id to MeasuredPropeller
        The measured coefficient tables of a folder's ``measured_propellers.csv`` (empty
        when there is none or it has a problem).
    measured_error : Exception or None
        The error reading ``measured_propellers.csv`` raised (a ``MeasuredDataError``),
        also listed in ``problems``.
    """

    source: str
    tables: dict[str, ValidatedTable]
    problems: tuple[CatalogProblem, ...]
    measured_propellers: Mapping = field(default_factory=dict)
    measured_error: Exception | None = None

    @property
    def ok(self) -> bool:
        """True when the catalog has no problem at all."""
        return not self.problems

    @property
    def rows_read(self) -> dict[str, int]:
        """Non-empty rows read per table (0 for a table not found)."""
        return {name: (self.tables[name].rows_read if name in self.tables else 0)
                for name in TABLES}

    def to_catalog(self) -> Catalog:
        """The catalog; raises :class:`CatalogValidationError` listing every problem."""
        if self.problems:
            raise CatalogValidationError(self.source, self.problems)
        return Catalog(**{name: self.tables[name].table for name in TABLES},
                       source=self.source, measured_propellers=dict(self.measured_propellers))


def thesis_catalog_dir() -> Path:
    """Folder of the thesis catalog shipped inside the package (appendices A-D)."""
    return Path(str(resources.files("copterlab.catalog") / "data"))


BUILT_IN_CATALOGS = ("thesis", "market")
"""Names accepted wherever a catalog folder is (``--catalog market``): the thesis catalog
(appendices A-D) and the market catalog of real parts (``data/market``, docs/catalog.md)."""


def market_catalog_dir() -> Path:
    """Folder of the built-in market catalog of real, current parts (data/market)."""
    return thesis_catalog_dir() / "market"


def resolve_catalog(directory=None) -> Path:
    """The folder or workbook a catalog argument means.

    Parameters
    ----------
    directory : str, Path or None
        None or ``"thesis"``: the thesis catalog; ``"market"``: the market catalog; any
        other value is a path. The bare names always mean the built-in catalogs; a folder
        called ``market`` in the working directory is ``./market``.
    """
    if directory is None:
        return thesis_catalog_dir()
    if str(directory) == "thesis":
        return thesis_catalog_dir()
    if str(directory) == "market":
        return market_catalog_dir()
    return Path(directory)


def _settings(path: Path, problems: list) -> bool:
    """``allow_unknown_cost`` of the folder's ``catalog.toml`` (False without one); a
    malformed file is a problem."""
    import tomllib

    from copterlab.catalog.schema import CATALOG_SETTINGS_FILE

    file = path / CATALOG_SETTINGS_FILE
    if not (path.is_dir() and file.is_file()):
        return False
    try:
        settings = tomllib.loads(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        problems.append(CatalogProblem(CATALOG_SETTINGS_FILE, None, None, None,
                                       f"cannot read the settings: {e}"))
        return False
    value = settings.get("allow_unknown_cost", False)
    unknown = sorted(set(settings) - {"allow_unknown_cost"})
    if not isinstance(value, bool) or unknown:
        problems.append(CatalogProblem(
            CATALOG_SETTINGS_FILE, None, None, "allow_unknown_cost" if not unknown else None,
            "allow_unknown_cost must be true or false" if not isinstance(value, bool)
            else f"unknown setting(s) {', '.join(unknown)}; the only one is "
                 "allow_unknown_cost"))
        return False
    return value


def inspect_catalog(directory=None) -> CatalogInspection:
    """Read and check a catalog without raising on its problems.

    Parameters
    ----------
    directory : str or Path, optional
        A folder with ``propellers``, ``motors``, ``escs`` and ``batteries`` tables (each
        ``.csv``, ``.xlsx`` or ``.parquet``) or one ``.xlsx`` workbook with a sheet per
        table. None: the built-in thesis catalog.
    """
    path = resolve_catalog(directory)
    sources, problems = locate_tables(path)
    allow_unknown_cost = _settings(path, problems)
    tables: dict[str, ValidatedTable] = {}
    for source in sources:
        checked = validate_table(read_table(source), allow_unknown_cost=allow_unknown_cost)
        tables[source.name] = checked
        problems.extend(checked.problems)
    measured: Mapping = {}
    error = None
    from copterlab.measured.measured_propeller import MEASURED_FILE

    if (path != thesis_catalog_dir() and path.is_dir() and "propellers" in tables
            and (path / MEASURED_FILE).is_file()):
        from copterlab.measured import MeasuredDataError
        from copterlab.measured.measured_propeller import read_catalog_measured

        try:
            measured = read_catalog_measured(path, tables["propellers"].frame)
        except MeasuredDataError as e:
            error = e
            problems.append(_measured_problem(path, e))
    return CatalogInspection(str(path), tables, tuple(problems), measured, error)


def _measured_problem(folder: Path, error: Exception) -> CatalogProblem:
    """A problem of ``measured_propellers.csv`` as a :class:`CatalogProblem` (file, line and
    column taken from the reader's message where it names them)."""
    from copterlab.measured.measured_propeller import MEASURED_FILE

    text = str(error)
    prefix = str(folder / MEASURED_FILE)
    if text.startswith(prefix):
        text = text[len(prefix):]
    match = re.match(r"(?:, line (\d+))?(?:, column ([^:]+))?: (.*)", text, re.S)
    if match is None:
        return CatalogProblem(MEASURED_FILE, None, None, None, str(error))
    line, column, message = match.groups()
    return CatalogProblem(MEASURED_FILE, None, int(line) if line else None, column, message)


def validate_catalog(directory=None) -> list[CatalogProblem]:
    """Every problem of a catalog (empty list: the catalog is valid).

    Parameters
    ----------
    directory : str or Path, optional
        Catalog folder or workbook as for :func:`load_catalog`; None: the thesis catalog.
    """
    return list(inspect_catalog(directory).problems)


def load_catalog(directory=None) -> Catalog:
    """Load and validate a catalog.

    Parameters
    ----------
    directory : str or Path, optional
        A folder with ``propellers``, ``motors``, ``escs`` and ``batteries`` tables (each
        ``.csv``, ``.xlsx`` or ``.parquet``) or one ``.xlsx`` workbook with a sheet per
        table. None: the built-in thesis catalog (43 propellers, 50 motors, 38 ESCs,
        36 batteries). A folder may also hold ``measured_propellers.csv``: measured
        coefficient tables linked to its propellers by name (docs/measured-data.md),
        loaded into :attr:`Catalog.measured_propellers`.

    Returns
    -------
    Catalog

    Raises
    ------
    CatalogValidationError
        (a :class:`~copterlab.errors.CatalogError`) listing every problem, each naming the
        file, row (id, and line) and column.
    MeasuredDataError
        When ``measured_propellers.csv`` is malformed or does not match the propellers.
    """
    inspection = inspect_catalog(directory)
    if inspection.measured_error is not None and len(inspection.problems) == 1:
        raise inspection.measured_error  # the component tables are fine
    return inspection.to_catalog()


def catalog_from_tables(tables: Mapping[str, pd.DataFrame], source: str = "<memory>",
                        allow_unknown_cost: bool = False) -> Catalog:
    """Validate in-memory DataFrames as a catalog (same rules as files).

    Parameters
    ----------
    tables : mapping of str to DataFrame
        The four tables by name; ``id`` either a column or the index name.
    source : str
        Name used in messages and as ``Catalog.source``.
    allow_unknown_cost : bool
        An empty (NaN) ``cost_usd`` is an unknown price, as with a folder's
        ``catalog.toml`` setting ``allow_unknown_cost = true``.
    """
    problems: list[CatalogProblem] = []
    checked: dict[str, ValidatedTable] = {}
    for name in TABLES:
        if name not in tables:
            problems.append(CatalogProblem(name, None, None, None, f"no {name} table given"))
            continue
        result = validate_table(read_frame(name, tables[name], name),
                                allow_unknown_cost=allow_unknown_cost)
        checked[name] = result
        problems.extend(result.problems)
    unknown = sorted(set(tables) - set(TABLES))
    for name in unknown:
        problems.append(CatalogProblem(name, None, None, None,
                                       f"unknown table; the tables are {', '.join(TABLES)}"))
    return CatalogInspection(source, checked, tuple(problems)).to_catalog()


def save_catalog(catalog: Catalog, path, format: str = "csv") -> Path:
    """Write a catalog atomically (temp file, then rename), readable by :func:`load_catalog`.

    Parameters
    ----------
    catalog : Catalog
    path : str or Path
        Target folder (created if needed) for ``"csv"``, ``"xlsx"`` and ``"parquet"``;
        the workbook file for ``"workbook"`` (one ``.xlsx`` with a sheet per table).
    format : {"csv", "xlsx", "parquet", "workbook"}

    The measured coefficient tables (:attr:`Catalog.measured_propellers`) go to
    ``measured_propellers.csv`` of the folder (any folder format), each under the name of
    its catalog propeller so that :func:`load_catalog` links it back; a workbook cannot
    hold them.

    Returns
    -------
    Path
        The folder or workbook written.

    Raises
    ------
    CatalogError
        For an unknown format, a folder that already holds a table in another format
        (the result would not load), measured tables with the workbook format or for a
        propeller without a name, or a folder holding a ``measured_propellers.csv`` that
        the catalog has no tables for (it would link stale tables on loading).
    CopterlabError
        When the folder or a file cannot be written.
    """
    from copterlab.measured.measured_propeller import MEASURED_FILE

    path = Path(path)
    measured = _named_measured(catalog)
    unknown_cost = any(catalog.table(name)["cost_usd"].isna().any() for name in TABLES)
    if format == "workbook" and unknown_cost:
        raise CatalogError(f"{path}: the catalog has unknown costs, which need the "
                           "allow_unknown_cost setting of a folder's catalog.toml; save to a "
                           "folder")
    if format == "workbook":
        if path.suffix.lower() != ".xlsx":
            raise CatalogError(f"{path}: a workbook must end in .xlsx")
        if measured:
            raise CatalogError(f"{path}: a workbook cannot hold the measured propeller "
                               f"tables of {len(measured)} propeller(s); save to a folder")

        def write_workbook(tmp: Path) -> None:
            import pandas as pd

            with pd.ExcelWriter(tmp, engine="openpyxl") as writer:
                for name in TABLES:
                    catalog.table(name).reset_index().to_excel(writer, sheet_name=name,
                                                               index=False)

        write_file(path, write_workbook)
        return path
    suffix = f".{format}"
    if suffix not in FORMATS:
        raise CatalogError(f"unknown catalog format {format!r}; use csv, xlsx, parquet or "
                           "workbook")
    check_writable(path, folder=True)
    for name in TABLES:
        for other in FORMATS:
            clash = path / f"{name}{other}"
            if other != suffix and clash.exists():
                raise CatalogError(f"{clash}: already there; a folder holds each table in "
                                   "one format only")
    if not measured and (path / MEASURED_FILE).exists():
        raise CatalogError(f"{path / MEASURED_FILE}: already there, but the catalog has no "
                           "measured propeller tables; remove it or save elsewhere")
    for name in TABLES:
        frame = catalog.table(name).reset_index()
        writer = {
            ".csv": lambda tmp, f=frame: f.to_csv(tmp, index=False),
            ".xlsx": lambda tmp, f=frame, n=name: f.to_excel(tmp, sheet_name=n, index=False,
                                                            engine="openpyxl"),
            ".parquet": lambda tmp, f=frame: f.to_parquet(tmp, index=False),
        }[suffix]
        write_file(path / f"{name}{suffix}", writer)
    if unknown_cost:
        from copterlab.catalog.schema import CATALOG_SETTINGS_FILE

        write_file(path / CATALOG_SETTINGS_FILE, lambda tmp: Path(tmp).write_text(
            "# An empty cost_usd cell is an unknown price (docs/catalog.md).\n"
            "allow_unknown_cost = true\n", encoding="utf-8"))
    if measured:
        from copterlab.measured.measured_propeller import write_measured_propellers

        write_measured_propellers(path / MEASURED_FILE, measured)
    return path


def _named_measured(catalog: Catalog) -> list:
    """The catalog's measured tables in id order, each named as its propeller row (the
    link :func:`load_catalog` follows)."""
    out = []
    for pid in sorted(catalog.measured_propellers):
        table = catalog.propellers
        name = table.at[pid, "name"] if ("name" in table.columns and pid in table.index) \
            else None
        if not (isinstance(name, str) and name.strip()):
            raise CatalogError(f"propellers table, id {pid}: has a measured coefficient table "
                               "but no name to link it by; give the propeller a name")
        out.append(dataclasses.replace(catalog.measured_propellers[pid], name=name.strip()))
    return out
