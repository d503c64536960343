"""Measured propeller tables of a catalog folder: ``copterlab catalog`` lists them and
reports their file's problems like the tables' (file, line, column), and ``save_catalog``
writes them back so that ``load_catalog`` links them again (docs/catalog.md)."""

import dataclasses
import json
import shutil

import numpy as np
import pytest
from typer.testing import CliRunner

from copterlab.catalog import inspect_catalog, load_catalog, save_catalog, thesis_catalog_dir
from copterlab.cli import app
from copterlab.errors import CatalogError
from copterlab.measured import MeasuredDataError
from copterlab.measured.measured_propeller import MEASURED_FILE, MeasuredPropeller
from copterlab.units import RPM

runner = CliRunner()
UIUC_HEADER = "volume,PropName,BladeName,Family,B,D,P,J,N,CT,CP,eta"


@pytest.fixture
def folder(tmp_path):
    """The thesis catalog as CSV files, propeller 20 (6×4.5 in) named "p6" with a measured
    table of three points (3000, 4000, 5000 rpm)."""
    out = tmp_path / "cat"
    shutil.copytree(thesis_catalog_dir(), out, ignore=shutil.ignore_patterns("__*"))
    props = load_catalog(out).propellers.copy()
    props["name"] = ["p6" if i == 20 else "" for i in props.index]
    props.to_csv(out / "propellers.csv")
    rows = [f"1,p6,p6,fam,2,6.0,4.5,0.0,{rpm},{ct},0.05,0.0"
            for rpm, ct in ((3000, 0.10), (4000, 0.11), (5000, 0.12))]
    (out / MEASURED_FILE).write_text("\n".join([UIUC_HEADER, *rows]) + "\n")
    return out


def test_catalog_cli_lists_the_measured_tables(folder, tmp_path):
    out = tmp_path / "inspect.json"
    r = runner.invoke(app, ["catalog", str(folder), "--json", str(out)])
    assert r.exit_code == 0, r.output
    text = " ".join(r.output.split())
    assert f"measured propeller tables ({MEASURED_FILE}): 1" in text
    assert "propeller id 20 'p6': 3 points, 3,000-5,000 rpm, C_T 0.1-0.12" in text
    assert json.loads(out.read_text())["measured_propellers"] == [20]
    r = runner.invoke(app, ["catalog"])
    assert "measured propeller tables: none" in r.output


def test_catalog_cli_reports_a_bad_measured_file_as_a_problem(folder):
    text = (folder / MEASURED_FILE).read_text().replace(",0.11,", ",abc,")
    (folder / MEASURED_FILE).write_text(text)
    inspection = inspect_catalog(folder)
    assert len(inspection.problems) == 1
    problem = inspection.problems[0]
    assert (problem.file, problem.line, problem.column) == (MEASURED_FILE, 3, "CT")
    r = runner.invoke(app, ["catalog", str(folder)])
    assert r.exit_code == 2
    assert f"{MEASURED_FILE}, line 3, column CT:" in " ".join(r.output.split())
    # loading still raises the reader's own error (file, line, column in its message)
    with pytest.raises(MeasuredDataError, match="line 3, column CT"):
        load_catalog(folder)


def test_unlinked_measured_table_is_a_problem(folder):
    text = (folder / MEASURED_FILE).read_text().replace("p6", "p7")
    (folder / MEASURED_FILE).write_text(text)
    r = runner.invoke(app, ["catalog", str(folder)])
    assert r.exit_code == 2
    assert "measured propeller 'p7' matches no propeller name" in " ".join(r.output.split())


def test_save_catalog_writes_the_tables_back(folder, tmp_path):
    cat = load_catalog(folder)
    for fmt in ("csv", "parquet"):
        target = tmp_path / f"saved_{fmt}"
        save_catalog(cat, target, format=fmt)
        back = load_catalog(target)
        assert sorted(back.measured_propellers) == [20]
        a, b = back.measured_propellers[20], cat.measured_propellers[20]
        # shortest round-trip text; rpm → rad/s and C_P → C_M conversions round by an ulp
        np.testing.assert_allclose(a.speed_rad_s, b.speed_rad_s, rtol=1e-15)
        np.testing.assert_array_equal(a.thrust_coeff, b.thrust_coeff)
        np.testing.assert_allclose(a.torque_coeff, b.torque_coeff, rtol=1e-15)
        assert a.speed_rad_s[0] == pytest.approx(3000 * RPM, rel=1e-15)


def test_save_catalog_refuses_what_would_not_load_back(folder, tmp_path):
    cat = load_catalog(folder)
    with pytest.raises(CatalogError, match="a workbook cannot hold the measured propeller"):
        save_catalog(cat, tmp_path / "cat.xlsx", format="workbook")
    unnamed = cat.propellers.copy()
    unnamed.loc[20, "name"] = ""
    with pytest.raises(CatalogError, match="id 20: has a measured coefficient table but no "
                                           "name"):
        save_catalog(dataclasses.replace(cat, propellers=unnamed), tmp_path / "unnamed")
    bare = dataclasses.replace(cat, measured_propellers={})
    with pytest.raises(CatalogError, match=f"{MEASURED_FILE}: already there, but the catalog "
                                           "has no measured propeller tables"):
        save_catalog(bare, folder)


def test_saved_table_links_under_the_catalog_name(folder, tmp_path):
    # a table named otherwise (e.g. its UIUC name) is written under the propeller's name
    cat = load_catalog(folder)
    m = cat.measured_propellers[20]
    renamed = MeasuredPropeller("apc 6x4.5 - 2", m.diameter_m, m.pitch_m, m.blades,
                                m.speed_rad_s, m.thrust_coeff, m.torque_coeff)
    save_catalog(dataclasses.replace(cat, measured_propellers={20: renamed}), tmp_path / "out")
    assert load_catalog(tmp_path / "out").measured_propellers[20].name == "p6"


def test_measured_table_with_another_blade_count_is_an_error(folder):
    # the measured table says 3 blades, catalog propeller 20 (the thesis's 6×4.5) has 2
    assert int(load_catalog(thesis_catalog_dir()).propellers.loc[20, "blades"]) == 2
    text = (folder / MEASURED_FILE).read_text().replace(",p6,p6,fam,2,", ",p6,p6,fam,3,")
    (folder / MEASURED_FILE).write_text(text)
    with pytest.raises(MeasuredDataError) as err:
        load_catalog(folder)
    message = str(err.value)
    assert MEASURED_FILE in message
    assert "measured propeller 'p6' has 3 blades but catalog propeller id 20 has 2" in message
