"""Bad input of a catalog folder's measured side files and of ``calibrate --out``, and the
one-line errors of every measured-data command on an unwritable output path.

Every test writes real files into tmp_path (a copy of the thesis catalog and, where
needed, the synthetic thrust-stand sweep of tests/data) and checks that the error
names the file, the line and the column.
"""

import dataclasses
import shutil
import warnings

import numpy as np
import pytest
from typer.testing import CliRunner

from copterlab.catalog import load_catalog, thesis_catalog_dir
from copterlab.cli import app
from copterlab.errors import CopterlabError
from copterlab.measured import MeasuredDataError
from copterlab.measured.catalog_rows import (
    THROTTLE_MAP_FILE,
    read_throttle_maps,
    write_calibrated_catalog,
)
from copterlab.measured.measured_propeller import MEASURED_FILE, read_catalog_measured
from copterlab.measured.motor_fit import calibrate
from copterlab.measured.operating import MotorConstants
from copterlab.measured.propeller_fit import refit
from copterlab.measured.thrust_stand import read_thrust_stand
from copterlab.measured.uiuc import read_uiuc
from copterlab.units import INCH

runner = CliRunner()
UIUC_HEADER = "volume,PropName,BladeName,Family,B,D,P,J,N,CT,CP,eta"


@pytest.fixture
def folder(tmp_path):
    out = tmp_path / "cat"
    shutil.copytree(thesis_catalog_dir(), out, ignore=shutil.ignore_patterns("__*"))
    return out


def _maps(folder, text: str | bytes):
    path = folder / THROTTLE_MAP_FILE
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


# --- throttle_maps.csv (review finding 4) -----------------------------------------------

def test_throttle_maps_read_with_line_numbers(folder):
    _maps(folder, "esc_id,throttle,voltage_fraction\n1,0,0\n\n1,1,1\n")
    maps = read_throttle_maps(folder, range(1, 39))
    assert maps[1].voltage_fraction_at(0.5) == pytest.approx(0.5)  # linear knots (0,0)-(1,1)


def test_empty_throttle_maps_file(folder):
    path = _maps(folder, "")
    with pytest.raises(MeasuredDataError, match=rf"{path}: the file is empty"):
        read_throttle_maps(folder)


def test_throttle_maps_not_utf8(folder):
    path = _maps(folder, "esc_id,throttle,voltage_fraction\n1,0,0\n1,1,1 \xb5s\n".encode(
        "latin-1"))
    with pytest.raises(MeasuredDataError, match=rf"{path}: cannot read file: .*UTF-8"):
        read_throttle_maps(folder)


def test_throttle_maps_blank_lines_keep_line_numbers(folder):
    path = _maps(folder, "esc_id,throttle,voltage_fraction\n1,0,0\n\n\n1,abc,1\n")
    with pytest.raises(MeasuredDataError,
                       match=rf'{path}, line 5, column throttle: value "abc" is not a number'):
        read_throttle_maps(folder)


def test_throttle_maps_fractional_esc_id(folder):
    path = _maps(folder, "esc_id,throttle,voltage_fraction\n1.5,0,0\n1.5,1,1\n")
    with pytest.raises(MeasuredDataError,
                       match=rf'{path}, line 2, column esc_id: value "1.5" is not a whole'):
        read_throttle_maps(folder)


def test_throttle_maps_unknown_esc_id(folder):
    path = _maps(folder, "esc_id,throttle,voltage_fraction\n99,0,0\n99,1,1\n")
    with pytest.raises(MeasuredDataError,
                       match=rf"{path}, line 2, column esc_id: no ESC with id 99"):
        read_throttle_maps(folder, load_catalog(folder).escs.index)


def test_bench_refuses_maps_of_unknown_escs(folder):
    _maps(folder, "esc_id,throttle,voltage_fraction\n99,0,0\n99,1,1\n")
    r = runner.invoke(app, ["bench", "--motor", "37", "--propeller", "20", "--voltage", "11",
                            "--esc", "1", "--catalog", str(folder)])
    assert r.exit_code == 2 and "no ESC with id 99" in r.output, r.output


# --- measured_propellers.csv links (review finding 6) ------------------------------------

def _measured(folder, names):
    rows = [f"1,{n},{n},fam,2,6.0,4.5,0.0,{rpm},0.1,0.05,0.0"
            for n in names for rpm in (3000, 4000)]
    (folder / MEASURED_FILE).write_text("\n".join([UIUC_HEADER, *rows]) + "\n")


def _name_propellers(folder, names: dict[int, str]):
    cat = load_catalog(folder)
    frame = cat.propellers.copy()
    frame["name"] = [names.get(int(i), "") for i in frame.index]
    frame.to_csv(folder / "propellers.csv")
    return load_catalog(folder)


def test_two_measured_tables_for_one_propeller(folder):
    # propeller 20 is a 6x4.5; two volumes of the same name both link to it
    cat = _name_propellers(folder, {20: "p6"})
    rows = [f"{vol},p6,p6,fam,2,6.0,4.5,0.0,{rpm},0.1,0.05,0.0"
            for vol in (1, 2) for rpm in (3000, 4000)]
    (folder / MEASURED_FILE).write_text("\n".join([UIUC_HEADER, *rows]) + "\n")
    with pytest.raises(MeasuredDataError,
                       match=r"measured tables 'p6 \[vol 1\]' and 'p6 \[vol 2\]' both link "
                             r"to catalog propeller id 20"):
        read_catalog_measured(folder, cat.propellers)


def test_duplicate_catalog_names_are_ambiguous(folder):
    # propellers 20 and 21 share a name (21 is a 6x4.5 too in the thesis catalog? the
    # name check comes first, so the geometry does not matter)
    cat = _name_propellers(folder, {20: "p6", 21: "P6 "})
    _measured(folder, ["p6"])
    with pytest.raises(MeasuredDataError, match=r"matches catalog propellers id 20 and id 21"):
        read_catalog_measured(folder, cat.propellers)


# --- UIUC refit input (review finding 5) --------------------------------------------------

def test_refit_rejects_non_positive_power_coefficient_without_warnings(tmp_path):
    rows = [f"1,p{k},p{k},fam,2,{6 + k}.0,4.0,0.0,{rpm},0.1,{cp},0.0"
            for k in range(5) for rpm, cp in ((3000, 0.05), (4000, 0.05))]
    path = tmp_path / "u.csv"
    path.write_text("\n".join([UIUC_HEADER, *rows]) + "\n")
    data = read_uiuc(path)
    data.points.loc[3, "torque_coeff"] = 0.0  # only possible in memory: the reader refuses
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(MeasuredDataError, match=r"line 5: refit needs positive measured"):
            refit(data)


# --- calibrate --out (review finding 7) ---------------------------------------------------

@pytest.fixture(scope="module")
def example_calibration(synthetic_sweep_txt):
    sweep = read_thrust_stand(synthetic_sweep_txt)
    return calibrate(sweep, 10 * INCH, 3.3 * INCH, 11.1)


def test_calibrated_rows_that_would_not_load_are_refused(example_calibration, tmp_path):
    # a no-load current so large that U_m0 <= I_m0·R_m (400 A × 0.0387 Ω = 15.5 V above
    # the 11.1 V of the test): eq 3.12 then gives K_V0 < 0, which used to be written into a
    # motors.csv that does not load
    cal = example_calibration
    m = cal.motor
    assert 400.0 * m.resistance_ohm > 11.1
    broken = dataclasses.replace(cal, motor=MotorConstants(
        m.back_emf_constant_v_s_rad, 400.0, m.resistance_ohm, m.name))
    out = tmp_path / "out"
    with pytest.raises(MeasuredDataError,
                       match=r"(?s)would not make a valid catalog.*motors, row id=51.*"
                             r"kv_rpm_per_v: value -?[\d.e+-]+ must be > 0"):
        write_calibrated_catalog(broken, out)
    assert not (out / "motors.csv").exists()  # nothing written


@pytest.mark.parametrize("blades", ["0", "1", "13"])
def test_calibrate_blade_count(synthetic_sweep_txt, tmp_path, blades):
    r = runner.invoke(app, ["calibrate", str(synthetic_sweep_txt),
                            "--voltage", "11.1", "--blades", blades, "--no-plot",
                            "--out", str(tmp_path / "c")])
    assert r.exit_code == 2, r.output
    assert f"--blades {blades}: a propeller has 2 to 12 blades" in r.output
    assert not (tmp_path / "c" / "motors.csv").exists()


# --- unwritable output paths (review finding 3) -------------------------------------------

def _blocked(tmp_path):
    blocker = tmp_path / "f"
    blocker.write_text("")
    return blocker / "x.json"


def _one_line_error(r, target):
    assert r.exit_code == 2, r.output
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    assert f"cannot write {target}" in r.output


def test_catalog_json_unwritable(tmp_path):
    target = _blocked(tmp_path)
    _one_line_error(runner.invoke(app, ["catalog", "--json", str(target)]), target)


def test_bench_json_unwritable(tmp_path):
    target = _blocked(tmp_path)
    r = runner.invoke(app, ["bench", "--motor", "37", "--propeller", "20", "--voltage", "11",
                            "--json", str(target)])
    _one_line_error(r, target)


@pytest.mark.parametrize("option", ["--out", "--plot", "--json"])
def test_calibrate_outputs_unwritable(synthetic_sweep_txt, tmp_path, option):
    target = _blocked(tmp_path)
    args = ["calibrate", str(synthetic_sweep_txt), "--voltage", "11.1",
            option, str(target)]
    if option != "--plot":
        args.append("--no-plot")
    _one_line_error(runner.invoke(app, args), target)


@pytest.mark.parametrize("option", ["--plot", "--json"])
def test_validate_outputs_unwritable(tmp_path, option):
    target = _blocked(tmp_path)
    uiuc = tmp_path / "u.csv"
    uiuc.write_text(UIUC_HEADER + "\n1,a,a,fam,2,9.0,6.0,0.0,3000,0.1,0.05,0.0\n")
    args = ["validate", "propellers", "--uiuc", str(uiuc), option, str(target)]
    if option != "--plot":
        args.append("--no-plot")
    _one_line_error(runner.invoke(app, args), target)


def test_io_writers_turn_os_errors_into_copterlab_errors(tmp_path):
    from copterlab.io import check_writable, write_json, write_text

    target = _blocked(tmp_path)
    for call in (lambda: write_text(target, "x"), lambda: write_json(target, {}),
                 lambda: check_writable(target)):
        with pytest.raises(CopterlabError, match=rf"cannot write {target}"):
            call()
    with pytest.raises(CopterlabError, match="Out of range float values are not JSON"):
        write_json(tmp_path / "nan.json", {"x": float("nan")})
    assert not (tmp_path / "nan.json").exists()
    # atomic: a failing write leaves the old content and no temporary file
    good = write_text(tmp_path / "a.txt", "old")
    with pytest.raises(CopterlabError):
        write_json(good, {"x": np.inf})
    assert good.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == [
        "a.txt", "f"]
