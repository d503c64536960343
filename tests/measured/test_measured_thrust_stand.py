"""Thrust-stand readers: RCbenchmark whitespace text (the example sweep) and CSV with
named columns. Reference: the example file itself
(shared/data/measured/thrust_stand_KDE2814XF-775_10x3.3_3S.txt, 38 lines, rows 1 and 38
with the motor stopped)."""

import numpy as np
import pytest

from copterlab.measured import MeasuredDataError
from copterlab.measured.thrust_stand import (
    detect_format,
    propeller_size_from_name,
    read_thrust_stand,
)
from copterlab.units import INCH, RPM

EXAMPLE = "thrust_stand_KDE2814XF-775_10x3.3_3S.txt"


@pytest.fixture(scope="module")
def example(shared_data_dir):
    return read_thrust_stand(shared_data_dir / "measured" / EXAMPLE)


def test_rcbenchmark_example(example):
    # the file has 38 lines: 1100..2000 µs up and back down in 50 µs steps
    assert len(example) == 38
    assert example.format == "rcbenchmark"
    assert example.voltage_v is None
    assert example.running.sum() == 36
    assert example.lines[~example.running].tolist() == [1, 38]
    # line 2 of the file: 1150 0.002615 0.12623 1267 0.11171
    assert example.command_us[1] == 1150
    assert example.torque_nm[1] == pytest.approx(0.002615)
    assert example.thrust_n[1] == pytest.approx(0.12623)
    assert example.speed_rad_s[1] == pytest.approx(1267 * RPM)
    assert example.current_a[1] == pytest.approx(0.11171)
    # both sweep directions kept in file order
    assert example.command_us[18] == 2000 and example.command_us[19] == 2000


def test_propeller_size_from_file_name():
    d, h = propeller_size_from_name(EXAMPLE)
    assert d == pytest.approx(10 * INCH) and h == pytest.approx(3.3 * INCH)
    assert propeller_size_from_name("apc_9x4.5E.csv") == pytest.approx((9 * INCH, 4.5 * INCH))
    assert propeller_size_from_name("no_size_here.txt") is None


@pytest.mark.parametrize(("name", "size_in"), [
    # review finding 8: a size just before the extension used to be missed
    ("sweep_10x4.5.csv", (10, 4.5)),
    ("ok_10x3.txt", (10, 3)),
    ("10x3.3", (10, 3.3)),
    ("data/KDE_12.5x4.csv", (12.5, 4)),
])
def test_propeller_size_at_the_end_of_the_name(name, size_in):
    assert propeller_size_from_name(name) == pytest.approx(tuple(v * INCH for v in size_in))


def test_propeller_size_needs_a_complete_number():
    assert propeller_size_from_name("x_10x4.5.5.csv") is None


def _as_csv(sweep, path, header=("ESC signal (µs)", "Torque (N·m)", "Thrust (N)",
                                 "Motor Electrical Speed (rpm)", "Current (A)"), extra=True):
    cols = list(header) + (["Time (s)"] if extra else [])
    lines = [",".join(cols)]
    for i in range(len(sweep)):
        cells = [f"{sweep.command_us[i]:g}", repr(float(sweep.torque_nm[i])),
                 repr(float(sweep.thrust_n[i])),
                 repr(float(sweep.speed_rpm[i])), repr(float(sweep.current_a[i]))]
        lines.append(",".join(cells + ([str(i)] if extra else [])))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_csv_variant_reads_the_same_numbers(example, tmp_path):
    path = _as_csv(example, tmp_path / "sweep.csv")
    assert detect_format(path) == "csv"
    s = read_thrust_stand(path)
    assert s.format == "csv"
    for name in ("command_us", "torque_nm", "thrust_n", "speed_rad_s", "current_a"):
        assert np.allclose(getattr(s, name), getattr(example, name), rtol=1e-14)
    assert s.lines[0] == 2  # header is line 1


def test_csv_with_voltage_and_si_names(tmp_path):
    path = tmp_path / "v.csv"
    path.write_text("command_us,torque_nm,thrust_n,speed_rpm,current_a,voltage_v\n"
                    "1500,0.04,2.9,5500,2.8,11.9\n1600,0.05,3.6,6100,3.6,11.8\n")
    s = read_thrust_stand(path, "csv")
    assert s.voltage_v.tolist() == [11.9, 11.8]


def test_rcbenchmark_six_columns_and_comments(tmp_path):
    path = tmp_path / "six.txt"
    path.write_text("# comment\n1500 0.04 2.9 5500 2.8 11.9\n\n1600 0.05 3.6 6100 3.6 11.8\n")
    s = read_thrust_stand(path)
    assert s.format == "rcbenchmark" and s.voltage_v.tolist() == [11.9, 11.8]
    assert s.lines.tolist() == [2, 4]


def test_csv_missing_column(example, tmp_path):
    path = _as_csv(example, tmp_path / "nocurrent.csv",
                   header=("ESC signal (µs)", "Torque (N·m)", "Thrust (N)",
                           "Motor Electrical Speed (rpm)", "Amps"))
    with pytest.raises(MeasuredDataError,
                       match=r"nocurrent\.csv, line 1: missing column current_a"):
        read_thrust_stand(path, "csv")


def test_rcbenchmark_missing_column_in_a_row(tmp_path):
    path = tmp_path / "short.txt"
    path.write_text("1500 0.04 2.9 5500 2.8\n1600 0.05 3.6 6100\n")
    with pytest.raises(MeasuredDataError,
                       match=r"short\.txt, line 2: 4 cells, expected 5 \(missing column "
                             r"current_a\)"):
        read_thrust_stand(path)


def test_non_numeric_cells(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text("1500 0.04 2.9 5500 2.8\n1600 0.05 x3.6 6100 3.6\n")
    with pytest.raises(MeasuredDataError,
                       match=r"bad\.txt, line 2, column thrust_n: 'x3\.6' is not a number"):
        read_thrust_stand(path, "rcbenchmark")
    path = tmp_path / "bad.csv"
    path.write_text("command_us,torque_nm,thrust_n,speed_rpm,current_a\n"
                    "1500,0.04,2.9,fast,2.8\n")
    with pytest.raises(MeasuredDataError,
                       match=r"bad\.csv, line 2, column speed_rpm: 'fast' is not a number"):
        read_thrust_stand(path)


def test_negative_speed_and_bad_format(tmp_path):
    path = tmp_path / "neg.txt"
    path.write_text("1500 0.04 2.9 -5500 2.8\n")
    with pytest.raises(MeasuredDataError, match=r"line 1, column speed_rpm: -5500 must be >= 0"):
        read_thrust_stand(path)
    with pytest.raises(MeasuredDataError, match="unknown thrust-stand format"):
        read_thrust_stand(path, "xlsx")
    with pytest.raises(MeasuredDataError, match="no such file"):
        read_thrust_stand(tmp_path / "absent.txt")
    empty = tmp_path / "empty.txt"
    empty.write_text("# nothing\n")
    with pytest.raises(MeasuredDataError, match="no data rows"):
        read_thrust_stand(empty)
