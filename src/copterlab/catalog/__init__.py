"""Component catalogs: the thesis catalog shipped with the package, and user catalogs.

A catalog is four tables — ``propellers``, ``motors``, ``escs``, ``batteries`` — indexed
by a positive integer ``id``, SI units in the column names (schema:
:mod:`copterlab.catalog.schema`, docs/catalog.md). They load from a folder of CSV, Excel
(.xlsx) or Parquet files, or from one .xlsx workbook with a sheet per table, and are
validated on load: every problem is reported with its file, row and column.

>>> from copterlab.catalog import load_catalog
>>> catalog = load_catalog()            # the thesis catalog
>>> catalog.counts
{'propellers': 43, 'motors': 50, 'escs': 38, 'batteries': 36}
"""

from copterlab.catalog.arrays import (
    BatteryArrays,
    CatalogArrays,
    EscArrays,
    MotorArrays,
    PropellerArrays,
)
from copterlab.catalog.designation import (
    DesignationError,
    PropellerSize,
    format_propeller_designation,
    parse_propeller_designation,
)
from copterlab.catalog.loader import (
    BUILT_IN_CATALOGS,
    Catalog,
    CatalogInspection,
    catalog_from_tables,
    inspect_catalog,
    load_catalog,
    market_catalog_dir,
    resolve_catalog,
    save_catalog,
    thesis_catalog_dir,
    validate_catalog,
)
from copterlab.catalog.problems import CatalogProblem, CatalogValidationError
from copterlab.catalog.schema import SCHEMAS, TABLES, Column, TableSchema
from copterlab.errors import CatalogError

__all__ = [
    "BUILT_IN_CATALOGS",
    "BatteryArrays",
    "Catalog",
    "CatalogArrays",
    "CatalogError",
    "CatalogInspection",
    "CatalogProblem",
    "CatalogValidationError",
    "Column",
    "DesignationError",
    "EscArrays",
    "MotorArrays",
    "PropellerArrays",
    "PropellerSize",
    "SCHEMAS",
    "TABLES",
    "TableSchema",
    "catalog_from_tables",
    "format_propeller_designation",
    "inspect_catalog",
    "load_catalog",
    "market_catalog_dir",
    "parse_propeller_designation",
    "resolve_catalog",
    "save_catalog",
    "thesis_catalog_dir",
    "validate_catalog",
]
