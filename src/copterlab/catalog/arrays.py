"""The catalog as float64 numpy arrays in id order, for the search's hot loops.

``catalog.arrays()`` gives one small frozen dataclass per table. Every array of a table has
the same length and order (ascending id, the search's tie-break order); ``id`` is int64,
everything else float64 (``blades`` included, so the arrays go straight into the
vectorised physics and numba kernels). The arrays are writable C-contiguous copies:
changing them does not change the catalog.

The fields of each class are declared once, by the schema (:mod:`copterlab.catalog.schema`):
``id``, then every numeric column a table always has (not the optional limits such as
``min_cells``), then the optional columns with a default (:data:`OPTIONAL_DEFAULTS`), each
with the schema's unit and description in the class docstring.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, make_dataclass

import numpy as np

from copterlab.catalog.schema import ESC_SWITCHING_DEFAULT, SCHEMAS

OPTIONAL_DEFAULTS = {"escs": {"switching_loss_coeff": ESC_SWITCHING_DEFAULT}}
"""Value of an optional column where a table lacks it or a cell is empty."""


def _array_class(table: str, class_name: str, noun: str):
    """The frozen dataclass of one table's arrays: one ``np.ndarray`` field per column."""
    schema = SCHEMAS[table]
    columns = [c for c in schema.numeric
               if not c.empty_ok or c.name in OPTIONAL_DEFAULTS.get(table, {})]
    lines = [f"{noun}, shape (n_{table},) each.", "", "Attributes", "----------",
             "id : ndarray of int64", "    Component ids."]
    for c in columns:
        unit = f" [{c.unit}]" if c.unit and c.unit != "-" else ""
        default = OPTIONAL_DEFAULTS.get(table, {}).get(c.name)
        lines += [f"{c.name} : ndarray of float64",
                  f"    {c.description}{unit}"
                  + ("" if default is None else f"; absent or empty: {default:g}") + "."]
    cls = make_dataclass(class_name, [("id", np.ndarray)] + [(c.name, np.ndarray)
                                                               for c in columns],
                         frozen=True)
    cls.__module__ = __name__
    cls.__doc__ = "\n".join(lines)
    return cls


PropellerArrays = _array_class("propellers", "PropellerArrays", "Propellers")
MotorArrays = _array_class("motors", "MotorArrays", "Motors")
EscArrays = _array_class("escs", "EscArrays", "ESCs")
BatteryArrays = _array_class("batteries", "BatteryArrays", "Batteries")


@dataclass(frozen=True)
class CatalogArrays:
    """All four tables as arrays."""

    propellers: PropellerArrays
    motors: MotorArrays
    escs: EscArrays
    batteries: BatteryArrays


ARRAY_CLASSES = {
    "propellers": PropellerArrays,
    "motors": MotorArrays,
    "escs": EscArrays,
    "batteries": BatteryArrays,
}


def table_arrays(name: str, table):
    """One validated table (a :class:`~copterlab.catalog.table.ComponentTable`, or a
    DataFrame indexed by id) as its arrays dataclass, in ascending id order."""
    from copterlab.catalog.table import core_of

    table = core_of(table).sorted()
    values = {"id": np.array(table.ids, dtype=np.int64, order="C", copy=True)}
    for f in fields(ARRAY_CLASSES[name]):
        if f.name == "id":
            continue
        default = OPTIONAL_DEFAULTS.get(name, {}).get(f.name)
        if default is None:
            column = table.floats(f.name)  # KeyError when a required column is missing
        else:
            column = (table.floats(f.name) if f.name in table
                      else np.full(len(table), np.nan))
            column = np.where(np.isnan(column), default, column)
        values[f.name] = np.array(column, dtype=np.float64, order="C", copy=True)
    return ARRAY_CLASSES[name](**values)
