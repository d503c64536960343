"""Header and file sizes of a catalog table (issue 11, item 12): a 200,000-cell header made
``copterlab catalog`` take 66 s (a quadratic duplicate check); lines and files are now
capped with a clear problem, and the duplicate-column check is linear."""

from typer.testing import CliRunner

from copterlab.catalog import readers, validate_catalog
from copterlab.cli import app


def test_a_200000_cell_header_is_refused_with_one_problem(thesis_copy):
    path = thesis_copy.file("motors")
    lines = path.read_text(encoding="utf-8").splitlines()
    lines[0] += "," + ",".join(f"x{i}" for i in range(200_000))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    problems = validate_catalog(thesis_copy.path)
    assert [str(p) for p in problems] == [
        "motors.csv: cannot read file: line 1 is longer than 65,536 characters"]
    r = CliRunner().invoke(app, ["catalog", str(thesis_copy.path)])
    assert r.exit_code == 2
    assert "line 1 is longer than 65,536 characters" in r.output


def test_a_long_data_line_is_refused(thesis_copy):
    header, rows = thesis_copy.read("escs")
    rows[4][-1] = "n" * 70_000  # the note column
    thesis_copy.write("escs", header, rows)
    problems = validate_catalog(thesis_copy.path)
    assert [str(p) for p in problems] == [
        "escs.csv: cannot read file: line 6 is longer than 65,536 characters"]


def test_file_size_cap(thesis_copy, monkeypatch):
    size = thesis_copy.file("batteries").stat().st_size
    monkeypatch.setattr(readers, "MAX_FILE_BYTES", size - 1)
    problems = validate_catalog(thesis_copy.path)
    assert [p.message for p in problems if p.file == "batteries.csv"] == [
        f"cannot read file: the file is {size:,} bytes; a table may have at most "
        f"{size - 1:,}"]


def test_wide_header_under_the_cap_still_names_duplicates(thesis_copy):
    path = thesis_copy.file("escs")
    lines = path.read_text(encoding="utf-8").splitlines()
    extra = [f"c{i}" for i in range(5_000)] + ["mass_kg", "c7"]
    lines[0] += "," + ",".join(extra)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    problems = validate_catalog(thesis_copy.path)
    twice = sorted(p.column for p in problems if "appears twice" in p.message)
    assert twice == ["c7", "mass_kg"]
