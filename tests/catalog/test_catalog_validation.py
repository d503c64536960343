"""Bad input: every validation rule gives a problem naming file, row and column.

Each test breaks one cell (or header, or file) of a real CSV/XLSX/Parquet copy of the
thesis catalog in tmp_path; in the thesis CSVs component id k is on line k + 1.
"""

import numpy as np
import pandas as pd
import pytest

from copterlab.catalog import (
    SCHEMAS,
    TABLES,
    CatalogError,
    CatalogProblem,
    CatalogValidationError,
    load_catalog,
    save_catalog,
    validate_catalog,
)
from copterlab.catalog.problems import MAX_LISTED
from copterlab.units import INCH


def only_problem(folder) -> CatalogProblem:
    problems = validate_catalog(folder)
    assert len(problems) == 1, "\n".join(map(str, problems))
    return problems[0]


def assert_located(problem, file, row_id, line, column):
    assert (problem.file, problem.row_id, problem.line, problem.column) == (
        file, row_id, line, column), str(problem)
    text = str(problem)
    assert text.startswith(file)
    if column is not None:
        assert f"column {column}" in text
    if row_id is not None:
        assert f"row id={row_id}" in text
    if line is not None:
        assert f"{problem.line_kind} {line}" in text


# --- values -----------------------------------------------------------------------------

def test_non_numeric_value_message_as_specified(thesis_copy):
    thesis_copy.set("motors", 37, "kv_rpm_per_v", "abc")
    problem = only_problem(thesis_copy.path)
    assert str(problem) == ('motors.csv, row id=37 (line 38), column kv_rpm_per_v: '
                            'value "abc" is not a number')


def test_load_raises_catalog_error_naming_file_row_column(thesis_copy):
    thesis_copy.set("motors", 37, "kv_rpm_per_v", "abc")
    with pytest.raises(CatalogError) as info:
        load_catalog(thesis_copy.path)
    message = str(info.value)
    assert "1 problem" in message
    assert 'motors.csv, row id=37 (line 38), column kv_rpm_per_v: value "abc"' in message
    assert isinstance(info.value, CatalogValidationError)
    assert len(info.value.problems) == 1


def test_decimal_comma_gets_a_hint(thesis_copy):
    thesis_copy.set("batteries", 4, "voltage_v", "4,35")
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "batteries.csv", 4, 5, "voltage_v")
    assert "decimal comma" in problem.message


@pytest.mark.parametrize("text", ["nan", "NaN", "inf", "-inf", "Infinity"])
def test_non_finite_value(thesis_copy, text):
    thesis_copy.set("propellers", 12, "mass_kg", text)
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "propellers.csv", 12, 13, "mass_kg")
    assert problem.message == f'value "{text}" is not finite'


def test_empty_cell(thesis_copy):
    thesis_copy.set("escs", 20, "cost_usd", "  ")
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "escs.csv", 20, 21, "cost_usd")
    assert problem.message == "empty cell"


POSITIVE = [(t, c.name) for t in TABLES for c in SCHEMAS[t].columns if c.rule == "positive"
            and not c.empty_ok]  # the optional limit columns: tests/catalog/test_market.py
NON_NEGATIVE = [(t, c.name) for t in TABLES for c in SCHEMAS[t].columns
                if c.rule == "non-negative" and c.required]  # optional: test_catalog_optional


@pytest.mark.parametrize(("table", "column"), POSITIVE)
@pytest.mark.parametrize("text", ["0", "-1.5"])
def test_zero_or_negative_where_positive_required(thesis_copy, table, column, text):
    thesis_copy.set(table, 3, column, text)
    problems = validate_catalog(thesis_copy.path)
    located = [p for p in problems if p.column == column]
    assert len(located) == 1, "\n".join(map(str, problems))
    assert_located(located[0], f"{table}.csv", 3, 4, column)
    assert located[0].message == f'value "{text}" must be > 0'


@pytest.mark.parametrize(("table", "column"), NON_NEGATIVE)
def test_negative_where_non_negative_required(thesis_copy, table, column):
    thesis_copy.set(table, 2, column, "-0.01")
    problems = [p for p in validate_catalog(thesis_copy.path) if p.column == column]
    assert len(problems) == 1
    assert_located(problems[0], f"{table}.csv", 2, 3, column)
    assert problems[0].message == 'value "-0.01" must be >= 0'


@pytest.mark.parametrize(("table", "column"), NON_NEGATIVE)
def test_zero_allowed_where_non_negative(thesis_copy, table, column):
    # An ideal motor/ESC/battery (R = 0, I0 = 0) is a valid model input (eqs 3.12-3.17).
    thesis_copy.set(table, 2, column, "0")
    assert load_catalog(thesis_copy.path).table(table).loc[2, column] == 0.0


def test_motor_back_emf_constant_must_be_positive(thesis_copy):
    # eq 3.12: K_E = (U0 - I0 R)/(KV U0) > 0 needs U0 > I0 R. Motor 1: I0 = 0.6 A, R = 0.3.
    thesis_copy.set("motors", 1, "no_load_voltage_v", "0.18")  # = 0.6 A x 0.3 ohm
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "motors.csv", 1, 2, "no_load_voltage_v")
    assert "back-EMF constant" in problem.message


def test_motor_no_load_current_below_max_current(thesis_copy):
    thesis_copy.set("motors", 1, "no_load_current_a", "22.1")  # = its max_current_a
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "motors.csv", 1, 2, "no_load_current_a")
    assert "max_current_a" in problem.message


# --- ids --------------------------------------------------------------------------------

def test_duplicate_id(thesis_copy):
    thesis_copy.set("escs", 7, "id", "5")
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "escs.csv", 5, 8, "id")
    assert problem.message == "duplicate id 5 (also on line 6)"


@pytest.mark.parametrize(("text", "message"), [
    ("3.5", 'id "3.5" is not a whole number'),
    ("0", 'id "0" must be a positive integer'),
    ("-4", 'id "-4" must be a positive integer'),
    ("four", 'id "four" is not a number'),
    ("", "empty id cell"),
    # beyond 2^53 a float64 id is no longer exact, beyond int64 it used to crash with
    # OverflowError (review finding 1)
    ("1e30", f'id "1e30" is too large (ids must be at most 2^53 = {2**53})'),
    (str(2**53 + 2), f'id "{2**53 + 2}" is too large (ids must be at most 2^53 = {2**53})'),
])
def test_broken_id_names_the_line(thesis_copy, text, message):
    thesis_copy.set("batteries", 30, "id", text)
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "batteries.csv", None, 31, "id")
    assert problem.message == message
    assert str(problem) == f"batteries.csv, line 31, column id: {message}"


def test_huge_values_in_memory_tables_are_rejected_not_wrapped():
    # review finding 1: int beyond int64 in a DataFrame (the calibrate path) is a problem
    from copterlab.catalog import catalog_from_tables
    from copterlab.catalog import load_catalog as load

    thesis = load()
    tables = {name: thesis.table(name).reset_index() for name in TABLES}
    for name, column, value in (("propellers", "blades", 10**20), ("motors", "id", 10**30)):
        tables[name][column] = tables[name][column].astype(object)
        tables[name].loc[0, column] = value
    with pytest.raises(CatalogValidationError) as info:
        catalog_from_tables(tables)
    columns = {(p.file, p.column) for p in info.value.problems}
    assert columns == {("propellers", "blades"), ("motors", "id")}, str(info.value)


def test_designation_with_too_many_blades(thesis_copy):
    thesis_copy.set("propellers", 9, "blades", "")
    huge = "10x4.5x99999999999999999999"
    thesis_copy.add_column("propellers", "designation", {9: huge})
    problems = validate_catalog(thesis_copy.path)
    blades = [p for p in problems if p.column == "blades"]
    assert [(p.row_id, p.line) for p in blades] == [(9, 10)], problems
    assert "2 to 12 are allowed" in blades[0].message


def test_whole_number_written_as_float_is_accepted(thesis_copy):
    thesis_copy.set("batteries", 30, "id", "30.0")
    thesis_copy.set("propellers", 1, "blades", "3.0")
    catalog = load_catalog(thesis_copy.path)
    assert 30 in catalog.batteries.index and catalog.propellers.loc[1, "blades"] == 3


# --- blades -----------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "message"), [
    ("2.5", 'value "2.5" is not a whole number'),
    ("1", 'value "1" must be a whole number from 2 to 12'),
    ("0", 'value "0" must be a whole number from 2 to 12'),
    ("13", 'value "13" must be a whole number from 2 to 12'),
    # 1e20 is beyond int64: it used to wrap round to -9.2e18 (review finding 1)
    ("1e20", 'value "1e20" must be a whole number from 2 to 12'),
])
def test_bad_blade_count(thesis_copy, text, message):
    thesis_copy.set("propellers", 9, "blades", text)
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "propellers.csv", 9, 10, "blades")
    assert problem.message == message


# --- columns, tables, files -------------------------------------------------------------

@pytest.mark.parametrize(("table", "column"), [
    (t, c.name) for t in TABLES for c in SCHEMAS[t].columns
    if c.required or c.name in ("diameter_m", "pitch_m", "blades")])
def test_missing_column(thesis_copy, table, column):
    thesis_copy.drop_column(table, column)
    problems = validate_catalog(thesis_copy.path)
    missing = [p for p in problems if p.message.startswith("missing column")]
    assert len(missing) == 1
    assert_located(missing[0], f"{table}.csv", None, None, column)


def test_missing_column_suggests_misspelling(thesis_copy):
    header, rows = thesis_copy.read("escs")
    header[header.index("resistance_ohm")] = "resistence_ohm"
    thesis_copy.write("escs", header, rows)
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "escs.csv", None, None, "resistance_ohm")
    assert '"resistence_ohm" a misspelling' in problem.message


def test_duplicate_column(thesis_copy):
    header, rows = thesis_copy.read("escs")
    thesis_copy.write("escs", header + ["mass_kg"], [r + ["1"] for r in rows])
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "escs.csv", None, 1, "mass_kg")
    assert "twice" in problem.message


def test_row_with_too_many_cells(thesis_copy):
    header, rows = thesis_copy.read("escs")
    rows[10] = rows[10] + ["surplus"]
    thesis_copy.write("escs", header, rows)
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "escs.csv", 11, 12, None)
    assert "'surplus'" in problem.message


def test_semicolon_separated_file(thesis_copy):
    header, rows = thesis_copy.read("escs")
    thesis_copy.file("escs").write_text(
        "\n".join(";".join(r) for r in [header, *rows]) + "\n")
    problems = validate_catalog(thesis_copy.path)
    assert any("comma-separated" in p.message and p.file == "escs.csv" for p in problems)


def test_table_without_rows(thesis_copy):
    header, _ = thesis_copy.read("escs")
    thesis_copy.write("escs", header, [])
    problem = only_problem(thesis_copy.path)
    assert (problem.file, problem.row_id, problem.column) == ("escs.csv", None, None)
    assert "no components" in problem.message


def test_missing_table_file(thesis_copy):
    thesis_copy.file("motors").unlink()
    problem = only_problem(thesis_copy.path)
    assert problem.file == "motors.*" and "no motors table" in problem.message


def test_same_table_in_two_formats(thesis_copy):
    load_catalog(thesis_copy.path).motors.to_parquet(thesis_copy.path / "motors.parquet")
    problem = only_problem(thesis_copy.path)
    assert problem.file == "motors.csv, motors.parquet"
    assert "keep exactly one" in problem.message


def test_unreadable_files(thesis_copy):
    (thesis_copy.path / "escs.csv").unlink()
    (thesis_copy.path / "escs.xlsx").write_bytes(b"not a zip file")
    (thesis_copy.path / "batteries.csv").write_bytes(b"id,capacity_mah\n\xff\xfe\n")
    problems = validate_catalog(thesis_copy.path)
    assert {p.file for p in problems} == {"escs.xlsx", "batteries.csv"}
    assert all("cannot read file" in p.message for p in problems)


def test_no_such_folder(tmp_path):
    problem = only_problem(tmp_path / "nowhere")
    assert "no such file or folder" in problem.message
    with pytest.raises(CatalogError, match="no such file or folder"):
        load_catalog(tmp_path / "nowhere")


def test_other_file_type_is_rejected(tmp_path):
    path = tmp_path / "catalog.json"
    path.write_text("{}")
    assert "folder of tables" in only_problem(path).message


# --- every problem is collected ---------------------------------------------------------

def test_every_problem_is_reported_not_just_the_first(thesis_copy):
    for k in range(1, 31):
        thesis_copy.set("motors", k, "mass_kg", "-1")
    thesis_copy.set("escs", 2, "cost_usd", "free")
    thesis_copy.drop_column("batteries", "voltage_v")
    problems = validate_catalog(thesis_copy.path)
    assert len(problems) == 32
    assert [p.row_id for p in problems if p.file == "motors.csv"] == list(range(1, 31))
    with pytest.raises(CatalogValidationError) as info:
        load_catalog(thesis_copy.path)
    message = str(info.value)
    assert "32 problems" in message
    assert message.count("\n  ") == MAX_LISTED + 1  # 20 listed, then the count line
    assert f"... and {32 - MAX_LISTED} more" in message
    assert len(info.value.problems) == 32


# --- other formats name their rows the same way -----------------------------------------

def test_xlsx_problem_names_sheet_row(tmp_path):
    catalog = load_catalog()
    save_catalog(catalog, tmp_path, "xlsx")
    import openpyxl

    wb = openpyxl.load_workbook(tmp_path / "motors.xlsx")
    ws = wb.active
    assert ws.cell(row=38, column=1).value == 37
    ws.cell(row=38, column=2).value = "abc"  # kv_rpm_per_v of motor 37
    ws.cell(row=40, column=9).value = None  # max_speed_rpm of motor 39
    wb.save(tmp_path / "motors.xlsx")
    first, second = validate_catalog(tmp_path)
    assert str(first) == ('motors.xlsx, row id=37 (sheet row 38), column kv_rpm_per_v: '
                          'value "abc" is not a number')
    assert_located(second, "motors.xlsx", 39, 40, "max_speed_rpm")
    assert second.message == "empty cell"


def test_workbook_problem_names_sheet(tmp_path):
    catalog = load_catalog()
    workbook = tmp_path / "catalog.xlsx"
    save_catalog(catalog, workbook, "workbook")
    import openpyxl

    wb = openpyxl.load_workbook(workbook)
    wb["escs"].cell(row=3, column=4).value = 0  # mass_kg of ESC 2
    del wb["batteries"]
    wb.save(workbook)
    problems = validate_catalog(workbook)
    assert len(problems) == 2
    missing, zero = problems
    assert missing.file == "catalog.xlsx" and "no sheet named batteries" in missing.message
    assert_located(zero, "catalog.xlsx[escs]", 2, 3, "mass_kg")


def test_parquet_problem_names_record(tmp_path):
    catalog = load_catalog()
    save_catalog(catalog, tmp_path, "parquet")
    frame = catalog.batteries.reset_index()
    frame.loc[frame["id"] == 21, "mass_kg"] = float("inf")
    frame.loc[frame["id"] == 22, "capacity_mah"] = None  # null in Parquet
    frame.to_parquet(tmp_path / "batteries.parquet", index=False)
    infinite, empty = validate_catalog(tmp_path)
    assert_located(infinite, "batteries.parquet", 21, 21, "mass_kg")
    assert "not finite" in infinite.message
    assert_located(empty, "batteries.parquet", 22, 22, "capacity_mah")
    assert empty.message.startswith("empty cell")


def test_text_in_numeric_parquet_column(tmp_path):
    catalog = load_catalog()
    save_catalog(catalog, tmp_path, "parquet")
    frame = catalog.escs.reset_index().astype({"cost_usd": object})
    frame.loc[0, "cost_usd"] = "ten"
    frame["cost_usd"] = frame["cost_usd"].astype(str)
    frame.to_parquet(tmp_path / "escs.parquet", index=False)
    problem = only_problem(tmp_path)
    assert_located(problem, "escs.parquet", 1, 1, "cost_usd")
    assert problem.message == 'value "ten" is not a number'


# --- propeller designations inside a table ----------------------------------------------

def designation_table(thesis_copy, designations: dict[int, str], drop=()):
    thesis_copy.add_column("propellers", "designation", designations)
    for column in drop:
        thesis_copy.drop_column("propellers", column)


def test_designation_replaces_dimensions(thesis_copy):
    designation_table(thesis_copy, {}, drop=("diameter_m", "pitch_m", "blades"))
    header, rows = thesis_copy.read("propellers")
    j = header.index("designation")
    thesis = load_catalog().propellers
    for row in rows:
        d, p, b = thesis.loc[int(row[0]), ["diameter_m", "pitch_m", "blades"]]
        row[j] = f"{d / INCH:.4f}x{p / INCH:.4f}x{int(b)}"
    thesis_copy.write("propellers", header, rows)
    props = load_catalog(thesis_copy.path).propellers
    # Rounding to 1e-4 in is at most 1.27e-6 m.
    assert (props["diameter_m"] - thesis["diameter_m"]).abs().max() < 1.3e-6
    assert (props["pitch_m"] - thesis["pitch_m"]).abs().max() < 1.3e-6
    assert (props["blades"] == thesis["blades"]).all()
    assert props["blades"].dtype == "int64"


def test_designation_fills_empty_cells_only(thesis_copy):
    designation_table(thesis_copy, {20: "6x4.5"})  # propeller 20 is 6 in x 4.5 in, 2 blades
    thesis_copy.set("propellers", 20, "diameter_m", "")
    thesis_copy.set("propellers", 20, "pitch_m", "")
    props = load_catalog(thesis_copy.path).propellers
    assert props.loc[20, "diameter_m"] == pytest.approx(6 * INCH, abs=1e-12)
    assert props.loc[20, "pitch_m"] == pytest.approx(4.5 * INCH, abs=1e-12)
    assert props.loc[20, "designation"] == "6x4.5"


def test_designation_agreeing_within_half_mm(thesis_copy):
    designation_table(thesis_copy, {20: "6045"})
    thesis_copy.set("propellers", 20, "diameter_m", f"{6 * INCH + 0.00049:.6f}")
    assert load_catalog(thesis_copy.path).propellers.loc[20, "diameter_m"] == pytest.approx(
        6 * INCH + 0.00049, abs=1e-9)  # the column's value is kept


def test_designation_disagreeing_beyond_half_mm(thesis_copy):
    designation_table(thesis_copy, {20: "6045"})
    thesis_copy.set("propellers", 20, "pitch_m", f"{4.5 * INCH + 0.00051:.6f}")
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "propellers.csv", 20, 21, "pitch_m")
    assert 'disagrees with designation "6045"' in problem.message


def test_designation_blades_disagree(thesis_copy):
    designation_table(thesis_copy, {20: "6x4.5x3"})  # the blades column says 2
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "propellers.csv", 20, 21, "blades")


def test_designation_without_blades_and_empty_blades_cell(thesis_copy):
    designation_table(thesis_copy, {20: "6045"})
    thesis_copy.set("propellers", 20, "blades", "")
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "propellers.csv", 20, 21, "blades")
    assert "6045x2" in problem.message


def test_designation_garbage(thesis_copy):
    designation_table(thesis_copy, {5: "ten by four"})
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "propellers.csv", 5, 6, "designation")
    assert '"ten by four" is not readable' in problem.message


def test_designation_one_blade(thesis_copy):
    designation_table(thesis_copy, {5: "1.6x3.6x1"})
    thesis_copy.set("propellers", 5, "blades", "")
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "propellers.csv", 5, 6, "blades")


def test_no_dimensions_and_no_designation(thesis_copy):
    designation_table(thesis_copy, {})
    thesis_copy.set("propellers", 5, "diameter_m", "")
    problem = only_problem(thesis_copy.path)
    assert_located(problem, "propellers.csv", 5, 6, "diameter_m")
    assert problem.message == "no value and no designation"


def test_designation_typed_as_number_in_excel(tmp_path):
    catalog = load_catalog()
    save_catalog(catalog, tmp_path, "xlsx")
    props = pd.read_excel(tmp_path / "propellers.xlsx").drop(columns=["diameter_m", "pitch_m"])
    props["designation"] = 1045  # what Excel makes of "1045" typed into a cell
    props.to_excel(tmp_path / "propellers.xlsx", index=False)
    loaded = load_catalog(tmp_path).propellers
    assert (loaded["diameter_m"] - 10 * INCH).abs().max() < 1e-12
    assert (loaded["designation"] == "1045").all()


def test_xlsx_gaps_keep_sheet_row_numbers_and_named_sheet_wins(tmp_path):
    import openpyxl

    save_catalog(load_catalog(), tmp_path, "xlsx")
    wb = openpyxl.Workbook()
    wb.active.title = "readme"
    wb.active.append(["this sheet is not the table"])
    ws = wb.create_sheet("ESCs")
    ws.append(["id", "max_current_a", "resistance_ohm", "mass_kg", "cost_usd"])
    ws.append([1, 30, 0.01, 0.01, 5])
    ws.cell(row=5, column=1).value = 2  # rows 3-4 left empty
    ws.cell(row=5, column=2).value = "x"
    wb.save(tmp_path / "escs.xlsx")
    problems = validate_catalog(tmp_path)
    assert [(p.row_id, p.line, p.column) for p in problems] == [
        (2, 5, "max_current_a"), (2, 5, "resistance_ohm"), (2, 5, "mass_kg"),
        (2, 5, "cost_usd")]
    assert problems[0].message == 'value "x" is not a number'
    assert problems[1].message == "empty cell"


@pytest.mark.parametrize(("value", "message"), [
    (True, "value True is not a number"),
    (pd.Timestamp("2024-01-01"), "(Timestamp) is not a number"),
    ("1_000", 'value "1_000" is not a number'),
    (float("nan"), "empty cell (NaN)"),
    (None, "empty cell"),
])
def test_odd_cell_types_in_memory(value, message):
    from copterlab.catalog import catalog_from_tables

    thesis = load_catalog()
    escs = thesis.escs.reset_index().astype({"mass_kg": object})
    escs.loc[escs["id"] == 9, "mass_kg"] = value
    with pytest.raises(CatalogValidationError) as info:
        catalog_from_tables({name: thesis.table(name) for name in TABLES} | {"escs": escs})
    (problem,) = info.value.problems
    assert_located(problem, "escs", 9, 9, "mass_kg")
    assert message in problem.message


def test_csv_with_byte_order_mark(thesis_copy):
    # Excel's "CSV UTF-8" export starts with a BOM; the id column must still be found.
    path = thesis_copy.file("escs")
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    assert len(load_catalog(thesis_copy.path).escs) == 38


def test_catalog_optional_switching_loss_column(thesis_copy):
    # issue 10 item 4: an optional ESC column; absent or empty means the default 0, a
    # negative value is reported with file, row and column
    from copterlab.catalog import load_catalog

    header, rows = thesis_copy.read("escs")
    header.append("switching_loss_coeff")
    for i, row in enumerate(rows):
        row.append("" if i else "0.04")
    thesis_copy.write("escs", header, rows)
    cat = load_catalog(thesis_copy.path)
    k = cat.arrays().escs.switching_loss_coeff
    assert k[0] == 0.04 and np.all(k[1:] == 0.0)
    rows[1][-1] = "-0.1"
    thesis_copy.write("escs", header, rows)
    located = [p for p in validate_catalog(thesis_copy.path)
               if p.column == "switching_loss_coeff"]
    assert len(located) == 1 and located[0].message == 'value "-0.1" must be >= 0'
