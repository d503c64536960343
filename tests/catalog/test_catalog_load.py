"""Loading catalogs: the built-in thesis catalog, and the same data as CSV, XLSX, Parquet
and one workbook. Reference counts: shared/spec/propulsion.md and the catalog README
(43 propellers, 50 motors, 38 ESCs, 36 batteries; 8,823,600 sets over n = 3, 4, 6)."""

import shutil

import numpy as np
import pandas as pd
import pandas.testing as pdt
import pytest

from copterlab.catalog import (
    SCHEMAS,
    TABLES,
    Catalog,
    CatalogError,
    catalog_from_tables,
    load_catalog,
    save_catalog,
    thesis_catalog_dir,
    validate_catalog,
)
from copterlab.catalog.arrays import OPTIONAL_DEFAULTS
from copterlab.units import INCH


def assert_same_catalog(a: Catalog, b: Catalog) -> None:
    for name in TABLES:
        pdt.assert_frame_equal(a.table(name), b.table(name), check_exact=True)


def test_thesis_catalog_counts_match_spec():
    # spec (propulsion.md) and catalog README: 43/50/38/36 rows, exact.
    catalog = load_catalog()
    assert catalog.counts == {"propellers": 43, "motors": 50, "escs": 38, "batteries": 36}
    # spec: "the product is 8,823,600 sets" for n = 3, 4 and 6 together (3 x the product).
    assert 3 * catalog.set_count == 8_823_600
    assert validate_catalog() == []


def test_thesis_catalog_ids_sorted_and_dtypes():
    catalog = load_catalog()
    for name in TABLES:
        frame = catalog.table(name)
        assert frame.index.name == "id"
        assert frame.index.dtype == np.int64
        assert list(frame.index) == list(range(1, len(frame) + 1))  # thesis ids 1..N
        for column in (c for c in SCHEMAS[name].numeric if not c.empty_ok):
            expected = np.int64 if column.kind == "int" else np.float64
            assert frame[column.name].dtype == expected, (name, column.name)


def test_thesis_values_equal_shared_csv(shared_data_dir):
    # The shipped copy must equal shared/data/thesis-catalog exactly (SOURCE.md: unchanged).
    catalog = load_catalog()
    for name in TABLES:
        raw = pd.read_csv(shared_data_dir / "thesis-catalog" / f"{name}.csv", index_col="id")
        for column in (c for c in SCHEMAS[name].numeric if not c.empty_ok):
            np.testing.assert_array_equal(catalog.table(name)[column.name].to_numpy(),
                                          raw[column.name].to_numpy(dtype=float))


def test_thesis_spot_values():
    # Catalog README: diameters are inch-grid values, e.g. 6 in = 0.1524 m (propeller 20,
    # part of the published best-by-P set (32, 1, 37, 20)); KV of motors 21 and 25 = 700.
    catalog = load_catalog()
    assert catalog.propellers.loc[20, "diameter_m"] == pytest.approx(6 * INCH, abs=1e-12)
    assert catalog.motors.loc[[21, 25], "kv_rpm_per_v"].tolist() == [700.0, 700.0]
    assert catalog.source == str(thesis_catalog_dir())


@pytest.mark.parametrize("fmt", ["csv", "xlsx", "parquet", "workbook"])
def test_round_trip_formats_load_identically(tmp_path, fmt):
    thesis = load_catalog()
    target = tmp_path / ("catalog.xlsx" if fmt == "workbook" else fmt)
    save_catalog(thesis, target, fmt)
    if fmt != "workbook":
        assert sorted(p.name for p in target.iterdir()) == sorted(
            f"{name}.{fmt}" for name in TABLES)  # no temporary files left behind
    again = load_catalog(target)
    assert_same_catalog(thesis, again)
    assert again.source == str(target)


def test_pandas_written_files_load(tmp_path):
    # Files written by plain pandas (not save_catalog): Excel per table, Parquet per table.
    thesis = load_catalog()
    for name in ("propellers", "motors"):
        thesis.table(name).to_excel(tmp_path / f"{name}.xlsx")  # index "id" as a column
    for name in ("escs", "batteries"):
        thesis.table(name).to_parquet(tmp_path / f"{name}.parquet")  # id index kept
    assert_same_catalog(thesis, load_catalog(tmp_path))


def test_rows_are_sorted_by_id(thesis_copy):
    header, rows = thesis_copy.read("escs")
    thesis_copy.write("escs", header, rows[::-1])
    catalog = load_catalog(thesis_copy.path)
    assert list(catalog.escs.index) == list(range(1, 39))
    assert_same_catalog(load_catalog(), catalog)


def test_ids_may_have_gaps(thesis_copy):
    header, rows = thesis_copy.read("escs")
    rows[0][0] = "100"
    thesis_copy.write("escs", header, rows)
    catalog = load_catalog(thesis_copy.path)
    assert list(catalog.escs.index) == list(range(2, 39)) + [100]
    np.testing.assert_array_equal(catalog.arrays().escs.id, list(range(2, 39)) + [100])


def test_arrays_are_float64_in_id_order():
    catalog = load_catalog()
    arrays = catalog.arrays()
    for name in TABLES:
        table = getattr(arrays, name)
        frame = catalog.table(name)
        assert table.id.dtype == np.int64
        np.testing.assert_array_equal(table.id, frame.index.to_numpy())
        for column in (c for c in SCHEMAS[name].numeric if not c.empty_ok):
            values = getattr(table, column.name)
            assert values.dtype == np.float64 and values.flags.c_contiguous
            expected = frame[column.name].to_numpy(dtype=float)
            default = OPTIONAL_DEFAULTS.get(name, {}).get(column.name)
            if default is not None:  # absent optional column: its documented default
                expected = np.where(np.isnan(expected), default, expected)
            np.testing.assert_array_equal(values, expected)
    arrays.motors.kv_rpm_per_v[0] = -1.0  # a copy: the catalog is unchanged
    assert catalog.motors.loc[1, "kv_rpm_per_v"] == 4500.0


def test_header_case_spaces_and_file_name_case(thesis_copy):
    header, rows = thesis_copy.read("motors")
    thesis_copy.write("motors", [f" {h.upper()} " for h in header], rows)
    thesis_copy.file("batteries").rename(thesis_copy.path / "Batteries.CSV")
    assert_same_catalog(load_catalog(), load_catalog(thesis_copy.path))


def test_optional_and_extra_columns_pass_through(thesis_copy):
    thesis_copy.add_column("escs", "name", {1: "Acme 45A"})
    thesis_copy.add_column("escs", "supplier_url", {2: "https://example.com"})
    escs = load_catalog(thesis_copy.path).escs
    assert escs.loc[1, "name"] == "Acme 45A" and pd.isna(escs.loc[2, "name"])
    assert escs.loc[2, "supplier_url"] == "https://example.com"
    assert list(escs.columns[:4]) == ["max_current_a", "resistance_ohm", "mass_kg", "cost_usd"]


def test_other_files_in_folder_are_ignored():
    # The shipped folder also holds the printed-coefficient tables and SOURCE.md.
    assert (thesis_catalog_dir() / "motors_printed_constants.csv").exists()
    assert validate_catalog(thesis_catalog_dir()) == []


def test_blank_lines_are_skipped_and_line_numbers_kept(thesis_copy):
    text = thesis_copy.file("escs").read_text()
    lines = text.splitlines()
    lines.insert(3, "")       # blank line after id=2
    lines.append(",,,,,")      # trailing empty record
    thesis_copy.file("escs").write_text("\n".join(lines) + "\n")
    assert len(load_catalog(thesis_copy.path).escs) == 38
    thesis_copy.set("escs", 3, "mass_kg", "x")
    (problem,) = validate_catalog(thesis_copy.path)
    assert (problem.row_id, problem.line) == (3, 5)  # line 4 blank, id=3 moved to line 5


def test_catalog_from_tables_validates_like_files():
    thesis = load_catalog()
    tables = {name: thesis.table(name) for name in TABLES}
    assert_same_catalog(thesis, catalog_from_tables(tables))
    broken = dict(tables, motors=thesis.motors.assign(mass_kg=-1.0))
    with pytest.raises(CatalogError) as info:
        catalog_from_tables(broken)
    assert len(info.value.problems) == 50
    assert "motors, row id=1 (record 1), column mass_kg: value -1.0 must be > 0" in str(info.value)


def test_save_refuses_mixed_formats(tmp_path):
    thesis = load_catalog()
    save_catalog(thesis, tmp_path, "csv")
    with pytest.raises(CatalogError, match="one format only"):
        save_catalog(thesis, tmp_path, "parquet")
    with pytest.raises(CatalogError, match="unknown catalog format"):
        save_catalog(thesis, tmp_path / "x", "json")


def test_shipped_folder_untouched_by_copying(tmp_path):
    # Copying the package folder wholesale is a valid user catalog too.
    copy = tmp_path / "copy"
    shutil.copytree(thesis_catalog_dir(), copy)
    assert_same_catalog(load_catalog(), load_catalog(copy))


def test_multiline_quoted_note_keeps_line_numbers(thesis_copy):
    thesis_copy.set("escs", 2, "note", "first line\nsecond line")  # id=2 spans lines 3-4
    thesis_copy.set("escs", 3, "mass_kg", "heavy")
    (problem,) = validate_catalog(thesis_copy.path)
    assert (problem.row_id, problem.line) == (3, 5)
    thesis_copy.set("escs", 3, "mass_kg", "0.0045")
    assert load_catalog(thesis_copy.path).escs.loc[2, "note"] == "first line\nsecond line"


def test_docs_schema_tables_match_schema():
    # docs/catalog.md documents every column with its unit and rule; keep them in step.
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "catalog.md").read_text()
    for name in TABLES:
        section = doc.split(f"### {name}\n", 1)[1].split("\n### ", 1)[0].split("\n## ", 1)[0]
        for column in SCHEMAS[name].columns:
            rows = [line for line in section.splitlines()
                    if line.startswith("| `") and f"`{column.name}`" in line.split("|")[1]]
            assert len(rows) == 1, (name, column.name)
            if column.kind != "text":
                assert f"| {column.rule_text} |" in rows[0], (name, column.name)


def test_folder_with_only_a_workbook(tmp_path):
    # A folder holding no table files but exactly one .xlsx: that workbook's sheets.
    save_catalog(load_catalog(), tmp_path / "parts.xlsx", "workbook")
    (tmp_path / "readme.txt").write_text("parts list")
    catalog = load_catalog(tmp_path)
    assert catalog.counts == {"propellers": 43, "motors": 50, "escs": 38, "batteries": 36}
    assert catalog.source == str(tmp_path)
    save_catalog(load_catalog(), tmp_path / "other.xlsx", "workbook")  # two: ambiguous
    assert {p.file for p in validate_catalog(tmp_path)} == {f"{n}.*" for n in TABLES}
