"""One validated component table as numpy columns: the catalog's light core.

The loader keeps every table as a :class:`ComponentTable` (ids, one numpy array per column,
and where each row came from); the design path (the search, evaluation, the uncertainty
bands) reads it directly, so ``copterlab design`` never imports pandas. The
:class:`~copterlab.catalog.loader.Catalog` attributes ``propellers`` … ``batteries`` are
pandas DataFrames built from it on first access (:meth:`ComponentTable.to_frame`), and a
Catalog made from DataFrames gets its core from them (:meth:`ComponentTable.from_frame`).
Nothing here imports pandas at module level.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

NUMERIC, TEXT, RAW = "numeric", "text", "raw"
"""Column kinds: float64/int64 numbers; schema text (str or NaN); a column the schema does
not know, passed through with the cells as read."""


def _frozen(values: np.ndarray) -> np.ndarray:
    values.flags.writeable = False
    return values


def object_array(values) -> np.ndarray:
    """A read-only 1-D object array of ``values`` (each value one element, also a list)."""
    values = list(values)
    out = np.empty(len(values), dtype=object)
    for k, value in enumerate(values):
        out[k] = value
    return _frozen(out)


def number_array(values, dtype=np.float64) -> np.ndarray:
    """A read-only 1-D array of ``values`` as ``dtype``."""
    return _frozen(np.array(values, dtype=dtype))


@dataclass(frozen=True, eq=False)
class ComponentTable:
    """A component table: ids, columns and the origin of each row.

    Attributes
    ----------
    name : str
        Table name (``"motors"``).
    ids : ndarray of int64, shape (n,)
        Component ids in row order (the loader's: ascending).
    data : mapping of str to ndarray, each shape (n,)
        Every column but ``id``, in the order of the DataFrame: numbers as float64 (int64
        for whole-number columns such as ``blades``), text as object arrays (str, NaN where
        empty), unknown columns as object arrays of the cells as read. Read-only.
    kinds : mapping of str to str
        ``"numeric"``, ``"text"`` or ``"raw"`` per column.
    file : str
        The file the rows came from (``"motors.csv"``, ``"catalog.xlsx[motors]"``), or
        ``"<memory>"``.
    lines : ndarray of int64, shape (n,), or None
        Line (CSV), sheet row (Excel) or record number (Parquet) of each row; None for a
        table made in memory.
    line_kind : str
        The word for ``lines`` in messages (``"line"``, ``"sheet row"``, ``"record"``).
    """

    name: str
    ids: np.ndarray
    data: Mapping[str, np.ndarray]
    kinds: Mapping[str, str]
    file: str = "<memory>"
    lines: np.ndarray | None = None
    line_kind: str = "line"
    _frame: list = field(default_factory=list, repr=False)  # the DataFrame, once built

    def __len__(self) -> int:
        return int(self.ids.size)

    def __contains__(self, column: str) -> bool:
        return column in self.data

    def __getitem__(self, column: str) -> np.ndarray:
        """The column ``column`` (read-only); KeyError when the table has none."""
        return self.data[column]

    @property
    def columns(self) -> tuple[str, ...]:
        """Column names (``id`` excluded), in order."""
        return tuple(self.data)

    def column(self, name: str) -> np.ndarray:
        """The column ``name`` (read-only); KeyError when the table has none."""
        return self.data[name]

    def floats(self, name: str) -> np.ndarray:
        """The column ``name`` as float64 (empty text and None as NaN)."""
        return np.asarray(self.data[name], dtype=np.float64)

    def origin(self, position: int) -> str:
        """Where row ``position`` came from: ``"motors.csv, line 5"`` (the file alone for a
        table made in memory)."""
        if self.lines is None:
            return self.file
        return f"{self.file}, {self.line_kind} {int(self.lines[position])}"

    @property
    def is_sorted(self) -> bool:
        """True when the ids are in ascending (non-decreasing) order."""
        return bool(self.ids.size < 2 or (self.ids[1:] >= self.ids[:-1]).all())

    def sorted(self) -> ComponentTable:
        """The rows in ascending id order (stable: equal ids keep their order)."""
        if self.is_sorted:
            return self
        return self.take(np.argsort(self.ids, kind="stable"))

    def take(self, positions) -> ComponentTable:
        """The rows at ``positions`` (an int array), in that order."""
        positions = np.asarray(positions, dtype=np.intp)
        return ComponentTable(
            self.name, _frozen(self.ids[positions]),
            {k: _frozen(v[positions]) for k, v in self.data.items()}, self.kinds, self.file,
            None if self.lines is None else _frozen(self.lines[positions]), self.line_kind)

    def positions(self, ids) -> np.ndarray:
        """Row position of each id of ``ids`` (-1 where the table has no such id; the first
        row of a repeated id), shaped like ``ids``."""
        ids = np.asarray(ids, dtype=np.int64)
        if self.ids.size == 0:
            return np.full(ids.shape, -1, dtype=np.intp)
        order = np.argsort(self.ids, kind="stable")
        ordered = self.ids[order]
        at = np.searchsorted(ordered, ids.ravel())
        found = at < ordered.size
        found[found] = ordered[at[found]] == ids.ravel()[found]
        out = np.where(found, order[np.minimum(at, ordered.size - 1)], -1)
        return out.reshape(ids.shape)

    def select(self, ids: Iterable[int]) -> ComponentTable:
        """The rows of ``ids``, in that order; KeyError naming the first id not in the
        table."""
        wanted = np.asarray(list(ids), dtype=np.int64)
        at = self.positions(wanted)
        if (at < 0).any():
            raise KeyError(int(wanted[np.flatnonzero(at < 0)[0]]))
        return self.take(at)

    def to_frame(self):
        """The table as a pandas DataFrame indexed by ``id`` (built once, then the same
        object; pandas is imported here). Numeric columns keep their dtype; text columns
        have NaN for empty cells (pandas' NaN-backed string dtype where it has one);
        unknown columns hold the cells as read."""
        if self._frame:
            return self._frame[0]
        import pandas as pd

        index = pd.Index(np.array(self.ids, dtype=np.int64), name="id")
        columns = {}
        for name, values in self.data.items():
            kind = self.kinds[name]
            if kind == TEXT:
                columns[name] = pd.Series(values.tolist(), index=index, dtype=_string_dtype())
            elif kind == RAW:
                columns[name] = pd.Series(values.tolist(), index=index)
            else:
                columns[name] = pd.Series(np.array(values), index=index)
        frame = pd.DataFrame(columns, index=index)
        self._frame.append(frame)
        return frame

    @classmethod
    def from_frame(cls, name: str, frame, source: str = "<memory>") -> ComponentTable:
        """The core of a DataFrame indexed by id (any row order; the DataFrame is kept as
        :meth:`to_frame`). Numeric columns become float64 or int64 arrays, the others
        object arrays of their values."""
        import pandas as pd

        data, kinds = {}, {}
        for column in frame.columns:
            series = frame[column]
            key = str(column)
            if pd.api.types.is_bool_dtype(series.dtype) or not (
                    pd.api.types.is_numeric_dtype(series.dtype)):
                data[key] = object_array(series.tolist())
                kinds[key] = RAW
            elif pd.api.types.is_integer_dtype(series.dtype) and not series.hasnans:
                data[key] = _frozen(series.to_numpy(dtype=np.int64, copy=True))
                kinds[key] = NUMERIC
            else:
                data[key] = _frozen(series.to_numpy(dtype=np.float64, na_value=np.nan,
                                                    copy=True))
                kinds[key] = NUMERIC
        ids = _frozen(np.asarray(frame.index, dtype=np.int64).copy())
        return cls(name, ids, data, kinds, source, None, "record", [frame])


def _string_dtype():
    """pandas' NaN-backed string dtype (what its CSV reader makes), object before 2.3."""
    import pandas as pd

    try:
        return pd.StringDtype(na_value=np.nan)
    except TypeError:  # pandas < 2.3: no NaN-backed string dtype
        return object


def core_of(table) -> ComponentTable:
    """A :class:`ComponentTable` as is, or the core of a DataFrame (for the functions of the
    design path that take a table either way)."""
    if isinstance(table, ComponentTable):
        return table
    return ComponentTable.from_frame("", table)
