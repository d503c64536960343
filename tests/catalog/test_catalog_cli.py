"""``copterlab catalog [DIR]`` through typer's CliRunner, on real files. Reference counts:
the catalog README (43 propellers, 50 motors, 38 ESCs, 36 batteries)."""

import json

from typer.testing import CliRunner

from copterlab.catalog import load_catalog, save_catalog
from copterlab.cli import app

runner = CliRunner()


def test_builtin_catalog_lists_tables_and_exits_0():
    result = runner.invoke(app, ["catalog"])
    assert result.exit_code == 0, result.output
    for line in ("propellers: 43 components", "motors: 50 components",
                 "escs: 38 components", "batteries: 36 components"):
        assert line in result.stdout
    assert "no problems" in result.stdout
    assert "[rpm/V]" in result.stdout and "[mAh]" in result.stdout  # headers carry units


def test_broken_catalog_exits_2_and_names_file_row_column(thesis_copy, tmp_path):
    thesis_copy.set("motors", 37, "kv_rpm_per_v", "abc")
    thesis_copy.set("escs", 4, "id", "2")
    report = tmp_path / "out" / "report.json"
    result = runner.invoke(app, ["catalog", str(thesis_copy.path), "--json", str(report)])
    assert result.exit_code == 2
    assert "motors: 49 valid of 50 rows" in result.stdout
    assert ('motors.csv, row id=37 (line 38), column kv_rpm_per_v: value "abc" is not a '
            'number') in result.stdout
    assert "escs.csv, row id=2 (line 5), column id: duplicate id 2 (also on line 3)" in (
        result.stdout)
    assert "2 problems" in result.stdout
    data = json.loads(report.read_text())
    assert data["ok"] is False and data["problem_count"] == 2
    assert data["rows_read"] == {"propellers": 43, "motors": 50, "escs": 38, "batteries": 36}
    assert data["valid_rows"]["escs"] == 36  # both rows with id 2 are held back
    assert data["problems"][1] == {  # table order: propellers, motors, escs, batteries
        "file": "escs.csv", "row_id": 2, "line": 5, "column": "id",
        "message": "duplicate id 2 (also on line 3)", "line_kind": "line"}
    assert [p.name for p in report.parent.iterdir()] == ["report.json"]  # no temp left


def test_clean_json_report(tmp_path):
    report = tmp_path / "r.json"
    result = runner.invoke(app, ["catalog", "--json", str(report)])
    assert result.exit_code == 0
    data = json.loads(report.read_text())
    assert data["ok"] is True and data["problems"] == []


def test_workbook_argument(tmp_path):
    workbook = tmp_path / "catalog.xlsx"
    save_catalog(load_catalog(), workbook, "workbook")
    result = runner.invoke(app, ["catalog", str(workbook)])
    assert result.exit_code == 0, result.output
    assert "batteries: 36 components" in result.stdout


def test_missing_folder_exits_2(tmp_path):
    result = runner.invoke(app, ["catalog", str(tmp_path / "nowhere")])
    assert result.exit_code == 2
    assert "no such file or folder" in result.stdout


def test_markup_like_text_is_printed_verbatim(thesis_copy):
    thesis_copy.add_column("escs", "name", {1: "[bold]ESC[/bold]"})
    thesis_copy.set("escs", 2, "mass_kg", "[red]")
    result = runner.invoke(app, ["catalog", str(thesis_copy.path)])
    assert result.exit_code == 2
    assert "[bold]ESC[/bold]" in result.stdout
    assert 'value "[red]" is not a number' in result.stdout


def test_notes_option_lists_flagged_components():
    # Catalog README: "motors 3-5 cost 1 USD as printed" is flagged in the note column.
    result = runner.invoke(app, ["catalog", "--notes"])
    assert result.exit_code == 0
    assert "motors id=3: doubtful: cost printed 1 USD" in result.stdout


def test_implausible_propellers_are_warned_about(thesis_copy, tmp_path):
    # issue 11 item 7: not "no problems" alone for the thesis's 13.5 mm propeller with a
    # 126.7 mm pitch (id 7, as printed) and the 40.64 mm × 91.44 mm one (id 5, H/D 2.25);
    # warnings, not errors: exit code 0
    result = runner.invoke(app, ["catalog"])
    assert result.exit_code == 0, result.output
    out = " ".join(result.stdout.split())
    assert "3 plausibility warnings" in out
    assert ("propellers, row id=7, column pitch_m: pitch/diameter 9.39 (126.7 mm / 13.5 mm) "
            "is outside the plausible 0.2-2") in out
    assert "row id=7, column diameter_m: diameter 13.5 mm is outside the plausible" in out
    assert "row id=5, column pitch_m: pitch/diameter 2.25" in out
    # a plausible value instead: no warning for that row; the JSON lists the rest
    thesis_copy.set("propellers", 7, "diameter_m", "0.135")
    report = tmp_path / "r.json"
    result = runner.invoke(app, ["catalog", str(thesis_copy.path), "--json", str(report)])
    assert result.exit_code == 0, result.output
    warnings = json.loads(report.read_text())["warnings"]
    assert [(w["row_id"], w["column"]) for w in warnings] == [(5, "pitch_m")]
