"""Problems found in a catalog, and the error that lists them."""

from collections.abc import Sequence
from dataclasses import asdict, dataclass

from copterlab.errors import CatalogError

MAX_LISTED = 20
"""How many problems a :class:`CatalogValidationError` message lists before a count."""


@dataclass(frozen=True)
class CatalogProblem:
    """One problem of a catalog, located as precisely as possible.

    Attributes
    ----------
    file : str
        File name, e.g. ``"motors.csv"``; for a workbook ``"catalog.xlsx[motors]"``.
    row_id : int or None
        Component id of the row; None for a table-level problem or when the id itself
        is broken.
    line : int or None
        Where the row is in the file: the line number for CSV (header = line 1), the
        sheet row for Excel (header = row 1), the 1-based record number for Parquet and
        in-memory tables. None for a table-level problem.
    column : str or None
        Column the problem is in; None when it concerns a whole file or row.
    message : str
        What is wrong, with the offending value.
    line_kind : str
        Word for ``line`` in messages: ``"line"``, ``"sheet row"`` or ``"record"``.
    """

    file: str
    row_id: int | None
    line: int | None
    column: str | None
    message: str
    line_kind: str = "line"

    def location(self) -> str:
        """``motors.csv, row id=37 (line 38), column kv_rpm_per_v``."""
        parts = [self.file]
        if self.row_id is not None:
            row = f"row id={self.row_id}"
            if self.line is not None:
                row += f" ({self.line_kind} {self.line})"
            parts.append(row)
        elif self.line is not None:
            parts.append(f"{self.line_kind} {self.line}")
        if self.column is not None:
            parts.append(f"column {self.column}")
        return ", ".join(parts)

    def __str__(self) -> str:
        return f"{self.location()}: {self.message}"

    def to_dict(self) -> dict:
        """Plain dict of the fields (for JSON)."""
        return asdict(self)


class CatalogValidationError(CatalogError):
    """A catalog has problems; ``problems`` holds every one of them.

    The message lists the first :data:`MAX_LISTED` and counts the rest.
    """

    def __init__(self, source: str, problems: Sequence[CatalogProblem]):
        self.source = source
        self.problems: tuple[CatalogProblem, ...] = tuple(problems)
        super().__init__(format_problems(source, self.problems))


def format_problems(source: str, problems: Sequence[CatalogProblem],
                    limit: int = MAX_LISTED) -> str:
    """Multi-line summary: a headline, up to ``limit`` problems and a count of the rest."""
    n = len(problems)
    head = f"catalog {source}: {n} problem{'s' if n != 1 else ''}"
    lines = [head] + [f"  {p}" for p in problems[:limit]]
    if n > limit:
        lines.append(f"  ... and {n - limit} more (`copterlab catalog` lists all)")
    return "\n".join(lines)
