"""Fixtures of the catalog tests: a writable copy of the thesis catalog as real CSV files."""

import csv
import shutil
from pathlib import Path

import pytest

from copterlab.catalog import TABLES, thesis_catalog_dir


class CsvCatalog:
    """A catalog folder of CSV files with small editing helpers (text-level edits, so the
    files stay exactly what a user would write)."""

    def __init__(self, path: Path):
        self.path = path

    def file(self, table: str) -> Path:
        return self.path / f"{table}.csv"

    def read(self, table: str) -> tuple[list[str], list[list[str]]]:
        with open(self.file(table), newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
        return rows[0], rows[1:]

    def write(self, table: str, header: list[str], rows: list[list[str]]) -> None:
        with open(self.file(table), "w", newline="", encoding="utf-8") as f:
            csv.writer(f, lineterminator="\n").writerows([header, *rows])

    def set(self, table: str, row_id: int, column: str, text: str) -> None:
        """Put ``text`` into the cell of the row whose id cell reads ``row_id``."""
        header, rows = self.read(table)
        j = header.index(column)
        matches = [r for r in rows if r and r[0] == str(row_id)]
        assert len(matches) == 1, f"{table} has no single row id={row_id}"
        matches[0][j] = text
        self.write(table, header, rows)

    def drop_column(self, table: str, column: str) -> None:
        header, rows = self.read(table)
        j = header.index(column)
        self.write(table, header[:j] + header[j + 1:], [r[:j] + r[j + 1:] for r in rows])

    def add_column(self, table: str, column: str, values: dict[int, str]) -> None:
        header, rows = self.read(table)
        self.write(table, header + [column],
                   [r + [values.get(int(r[0]), "")] for r in rows])


@pytest.fixture
def thesis_copy(tmp_path) -> CsvCatalog:
    """The four thesis tables copied to a temporary folder (ids 1..N on lines 2..N+1)."""
    folder = tmp_path / "catalog"
    folder.mkdir()
    for name in TABLES:
        shutil.copy(thesis_catalog_dir() / f"{name}.csv", folder / f"{name}.csv")
    return CsvCatalog(folder)
