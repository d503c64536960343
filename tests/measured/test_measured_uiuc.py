"""UIUC static-propeller reader and the MeasuredPropeller table.

References: the UIUC file itself (README in shared/data/measured: 239 propellers, 3903
rows; C_M = C_P/2π), closed-form interpolation checks.
"""

import numpy as np
import pytest

from copterlab.measured import MeasuredDataError
from copterlab.measured.measured_propeller import (
    ConstantPropeller,
    MeasuredPropeller,
    catalog_coefficients,
    propeller_model,
    speed_for_thrust,
)
from copterlab.measured.uiuc import read_uiuc
from copterlab.physics import propeller as prop
from copterlab.units import INCH, RPM

HEADER = "volume,PropName,BladeName,Family,B,D,P,J,N,CT,CP,eta"


@pytest.fixture(scope="module")
def uiuc(shared_data_dir):
    return read_uiuc(shared_data_dir / "measured" / "uiuc_static_propellers.csv")


def test_uiuc_counts_from_readme(uiuc):
    # shared/data/measured/README.md: 239 propellers, 3903 rows (exact counts)
    assert len(uiuc.propellers) == 239
    assert len(uiuc.points) == 3903
    assert uiuc.propellers["points"].sum() == 3903


def test_uiuc_multi_run_and_doubtful_propellers(uiuc):
    # the file holds two propellers with repeated runs and four with a lost decimal point
    runs = uiuc.propellers[uiuc.propellers["runs"] > 1]
    assert sorted(runs["key"]) == ["gwsdd 2.5x0.8 - 2", "gwsdd 5.0x4.3 - 2"]
    assert sorted(uiuc.propellers.loc[uiuc.propellers["doubtful"], "key"]) == [
        "ancf 12.0x65.0 - 2", "ancf 125.0x6.0 - 2", "ancf 125.0x9.0 - 2", "ancf 13.0x65.0 - 2"]
    # names found in two volumes get the volume in their key
    assert "apcsp 9.0x6.0 - 2 [vol 1]" in uiuc.keys()


def test_uiuc_units_and_torque_convention(uiuc):
    # first data line of the file: ance 8.5x6.0, N = 2489 rpm, CT 0.1046, CP 0.0567
    first = uiuc.points.iloc[0]
    assert first["diameter_m"] == pytest.approx(8.5 * INCH, rel=1e-12)
    assert first["pitch_m"] == pytest.approx(6.0 * INCH, rel=1e-12)
    assert first["thrust_coeff"] == pytest.approx(0.1046, rel=1e-12)
    # C_M = C_P / 2π: P = M·ω = 2π·n·M with P = C_P·ρ·n³·D⁵ and M = C_M·ρ·n²·D⁵
    assert first["torque_coeff"] == pytest.approx(0.0567 / (2 * np.pi), rel=1e-12)
    rho, n, d = 1.2, 2489 / 60, first["diameter_m"]
    power = 0.0567 * rho * n**3 * d**5
    torque = prop.torque(first["torque_coeff"], rho, 2489 * RPM, d)
    assert torque * 2489 * RPM == pytest.approx(power, rel=1e-12)


def test_uiuc_measured_propeller_is_sorted_and_merged(uiuc):
    m = uiuc.propeller("gwsdd 2.5x0.8 - 2")  # three runs, 74 points
    assert np.all(np.diff(m.speed_rad_s) > 0)
    assert m.speed_rad_s.size < 74  # points within 1 % of speed were merged
    single = uiuc.propeller("ance 8.5x6.0 - 2")
    assert single.speed_rad_s.size == 16
    assert single.speed_rad_s[0] == pytest.approx(2489 * RPM)


def _write(tmp_path, lines, name="props.csv"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


ROWS = ["1,a 9x6,a,fam,2,9.0,6.0,0.0,3000,0.10,0.05,0.0",
        "1,a 9x6,a,fam,2,9.0,6.0,0.0,4000,0.11,0.05,0.0",
        "1,a 9x6,a,fam,2,9.0,6.0,0.0,5000,0.12,0.05,0.0"]


def test_uiuc_user_file_of_same_shape(tmp_path):
    data = read_uiuc(_write(tmp_path, [HEADER] + ROWS))
    assert data.keys() == ["a 9x6"]
    m = data.propeller("a 9x6")
    assert m.thrust_coeff.tolist() == [0.10, 0.11, 0.12]


def test_uiuc_missing_column_names_file_and_line(tmp_path):
    path = _write(tmp_path, [HEADER.replace(",CP", "")] + [r.rsplit(",", 2)[0] + ",0.0"
                                                           for r in ROWS])
    with pytest.raises(MeasuredDataError, match=r"props\.csv, line 1: missing column CP"):
        read_uiuc(path)


@pytest.mark.parametrize("ct", ["0.0", "-0.11"])
def test_uiuc_non_positive_thrust_coefficient(tmp_path, ct):
    # Review finding 5: a static propeller turning at N > 0 makes thrust, C_T > 0; a zero
    # or negative C_T is bad data, named by file, line and column (and no np.log warning
    # from a later refit can occur).
    rows = list(ROWS)
    rows[1] = rows[1].replace(",0.11,", f",{ct},")
    with pytest.raises(MeasuredDataError,
                       match=rf"props\.csv, line 3, column CT: {float(ct):g} must be > 0"):
        read_uiuc(_write(tmp_path, [HEADER] + rows))


def test_uiuc_blank_lines_keep_the_line_numbers(tmp_path):
    # the shared line-numbered CSV reader counts skipped blank lines
    rows = [ROWS[0], "", ROWS[1].replace("0.11", "abc")]
    with pytest.raises(MeasuredDataError, match=r"props\.csv, line 4, column CT"):
        read_uiuc(_write(tmp_path, [HEADER] + rows))


def test_uiuc_non_numeric_cell(tmp_path):
    rows = list(ROWS)
    rows[1] = rows[1].replace("0.11", "abc")
    with pytest.raises(MeasuredDataError,
                       match=r"props\.csv, line 3, column CT: 'abc' is not a number"):
        read_uiuc(_write(tmp_path, [HEADER] + rows))


def test_uiuc_non_monotonic_speed(tmp_path):
    rows = list(ROWS)
    rows[2] = rows[2].replace("5000", "3500")  # drops 12.5 %: neither a repeat nor a restart
    with pytest.raises(MeasuredDataError,
                       match=r"props\.csv, line 4, column N: speed 3500 rpm is below 4000"):
        read_uiuc(_write(tmp_path, [HEADER] + rows))


def test_uiuc_restart_is_a_new_run(tmp_path):
    rows = ROWS + [ROWS[0].replace("3000", "1500")]  # below half of 5000: a second run
    data = read_uiuc(_write(tmp_path, [HEADER] + rows))
    assert int(data.propellers["runs"].iloc[0]) == 2


def test_uiuc_geometry_change_and_nonstatic_rows(tmp_path):
    rows = list(ROWS)
    rows[1] = rows[1].replace(",9.0,", ",10.0,")
    with pytest.raises(MeasuredDataError, match=r"line 3, column D: 10 differs from 9"):
        read_uiuc(_write(tmp_path, [HEADER] + rows))
    rows = list(ROWS)
    rows[0] = rows[0].replace(",0.0,3000", ",0.3,3000")
    with pytest.raises(MeasuredDataError, match=r"line 2, column J: 0.3; only static"):
        read_uiuc(_write(tmp_path, [HEADER] + rows, "j.csv"))


def test_uiuc_ragged_row_and_empty_file(tmp_path):
    with pytest.raises(MeasuredDataError, match=r"line 3: 11 cells but the header has 12"):
        read_uiuc(_write(tmp_path, [HEADER, ROWS[0], ROWS[1].rsplit(",", 1)[0]]))
    with pytest.raises(MeasuredDataError, match="no data rows"):
        read_uiuc(_write(tmp_path, [HEADER], "h.csv"))
    with pytest.raises(MeasuredDataError, match="no such file"):
        read_uiuc(tmp_path / "absent.csv")


def _table():
    return MeasuredPropeller("t", 0.254, 0.1, 2, [100.0, 200.0, 400.0], [0.10, 0.12, 0.13],
                             [0.005, 0.006, 0.008])


def test_measured_propeller_interpolates_and_clamps():
    m = _table()
    # linear in speed between table points (closed form), end values outside
    assert m.thrust_coeff_at(150.0) == pytest.approx(0.11, rel=1e-12)
    assert m.torque_coeff_at(300.0) == pytest.approx(0.007, rel=1e-12)
    assert m.thrust_coeff_at(10.0) == pytest.approx(0.10)
    assert m.thrust_coeff_at(1e5) == pytest.approx(0.13)
    s = np.array([50.0, 150.0, 1000.0])
    assert np.allclose(m.thrust_coeff_at(s), [m.thrust_coeff_at(x) for x in s])


def test_measured_propeller_rejects_bad_tables():
    with pytest.raises(MeasuredDataError, match="strictly increasing"):
        MeasuredPropeller("t", 0.2, 0.1, 2, [100.0, 100.0], [0.1, 0.1], [0.01, 0.01])
    with pytest.raises(MeasuredDataError, match="non-finite"):
        MeasuredPropeller("t", 0.2, 0.1, 2, [100.0, 200.0], [0.1, np.nan], [0.01, 0.01])


def test_speed_for_thrust_with_measured_coefficients():
    m = _table()
    rho = 1.225
    for w in (120.0, 250.0, 390.0):
        t = prop.thrust(m.thrust_coeff_at(w), rho, w, m.diameter_m)
        assert speed_for_thrust(t, m, rho) == pytest.approx(w, rel=1e-9)
    c = ConstantPropeller("c", 0.254, 0.1, 2, 0.1, 0.005)
    t = prop.thrust(0.1, rho, 300.0, 0.254)
    assert speed_for_thrust(t, c, rho) == pytest.approx(300.0, rel=1e-12)


def test_propeller_model_choices():
    d, h = 10 * INCH, 4.5 * INCH
    f = propeller_model(d, h, 2, "formula")
    assert f.thrust_coeff == pytest.approx(float(prop.thrust_coefficient(d, h, 2)), rel=1e-15)
    assert f.torque_coeff == pytest.approx(float(prop.torque_coefficient(d, h, 2)), rel=1e-15)
    assert propeller_model(d, h, 2, "auto").source == "formula"
    assert propeller_model(d, h, 2, "auto", fallback="refit").source == "refit"
    m = _table()
    assert propeller_model(d, h, 2, "auto", measured=m) is m
    with pytest.raises(MeasuredDataError, match="no measured coefficients"):
        propeller_model(d, h, 2, "measured")
    with pytest.raises(MeasuredDataError, match="unknown propeller model"):
        propeller_model(d, h, 2, "blade-element")


def test_catalog_coefficients_formula_and_measured():
    from copterlab.catalog import load_catalog

    props = load_catalog().propellers
    c = catalog_coefficients(props, "formula")
    d, h, b = (props[k].to_numpy(float) for k in ("diameter_m", "pitch_m", "blades"))
    assert np.allclose(c.thrust_coeff, prop.thrust_coefficient(d, h, b), rtol=1e-15)
    assert np.allclose(c.torque_coeff, prop.torque_coefficient(d, h, b), rtol=1e-15)
    pid = int(props.index[0])
    mixed = catalog_coefficients(props, "auto", {pid: _table()}, speed_rad_s=150.0)
    assert mixed.source[0] == "measured" and set(mixed.source[1:]) == {"formula"}
    assert mixed.thrust_coeff[0] == pytest.approx(0.11)
    assert np.allclose(mixed.thrust_coeff[1:], c.thrust_coeff[1:])


def test_packed_coefficients_match_the_tables(uiuc):
    # packed rows evaluated by the scalar (numba-compilable) interpolation equal np.interp
    import numba

    from copterlab.catalog import load_catalog
    from copterlab.measured.measured_propeller import pack_coefficients, packed_coefficient

    props = load_catalog().propellers
    pid = int(props.index[2])
    m = uiuc.propeller("gwsdd 2.5x0.8 - 2")
    packed = pack_coefficients(props, "auto", {pid: m})
    j = int(np.flatnonzero(packed.ids == pid)[0])
    assert packed.count[j] == m.speed_rad_s.size and packed.source[j] == "measured"
    jit = numba.njit(packed_coefficient)
    for w in np.r_[0.0, m.speed_rad_s[0] * 0.5, np.linspace(m.speed_rad_s[0],
                                                          m.speed_rad_s[-1], 37), 1e5]:
        expect = m.thrust_coeff_at(w)
        assert packed_coefficient(w, packed.speed_rad_s[j], packed.thrust_coeff[j],
                                  packed.count[j]) == pytest.approx(expect, rel=1e-14)
        assert jit(w, packed.speed_rad_s[j], packed.torque_coeff[j],
                   packed.count[j]) == pytest.approx(m.torque_coeff_at(w), rel=1e-14)
    other = (j + 1) % len(props)
    formula = catalog_coefficients(props, "formula")
    assert packed.count[other] == 1
    assert packed_coefficient(1234.0, packed.speed_rad_s[other], packed.thrust_coeff[other],
                              1) == pytest.approx(formula.thrust_coeff[other], rel=1e-15)


def test_speed_for_thrust_on_a_steep_table():
    # C_T falls from 0.2 to 0.01 between 100 and 200 rad/s, so T(ω) has several roots: the
    # former fixed point on C_T(ω) from mid-table ended on a later one (316 rad/s for the
    # first thrust, C_T = 0.01); the first root from rest (speed_for_thrust_table) solves
    # T = C_T(ω)·ρ·n²·D⁴ to rel 1e-12, element-wise over an array of thrusts
    m = MeasuredPropeller("steep", 0.254, 0.1, 2, [100.0, 200.0], [0.2, 0.01], [0.01, 0.01])
    rho = 1.225
    t = np.array([0.5, 1.0, 1.5]) * prop.thrust(0.2, rho, 100.0, 0.254)
    w = speed_for_thrust(t, m, rho)
    assert w.shape == t.shape and np.all(np.diff(w) > 0)
    np.testing.assert_allclose(prop.thrust(m.thrust_coeff_at(w), rho, w, 0.254), t, rtol=1e-12)
    # below the table C_T is clamped at 0.2: the closed form of eq 3.5
    assert w[0] == pytest.approx(prop.speed_for_thrust(t[0], 0.2, rho, 0.254), rel=1e-14)


def test_uiuc_header_with_units_as_the_docs_write_it(tmp_path):
    # issue 11 item 8: docs/measured-data.md gives the header as "PropName, B, D [in],
    # P [in], N [rpm], CT, CP"; both spellings read the same table
    plain = read_uiuc(_write(tmp_path, [HEADER] + ROWS))
    documented = HEADER.replace(",D,P,", ",D [in],P [in],").replace(",N,", ",N [rpm],") \
        .replace(",CT,CP,", ",CT [-],CP,")
    assert documented != HEADER
    (tmp_path / "units").mkdir()
    with_units = read_uiuc(_write(tmp_path / "units", [documented] + ROWS))
    assert with_units.points.equals(plain.points)
    assert with_units.propellers.equals(plain.propellers)


@pytest.mark.parametrize("cell, message", [("D [mm]", r"column 'D \[mm\]' is in \[mm\], but "
                                                      r"D is read in \[in\]"),
                                           ("D [cm]", r"column .* but D is read in")])
def test_uiuc_header_with_another_unit_is_refused(tmp_path, cell, message):
    path = _write(tmp_path, [HEADER.replace(",D,", f",{cell},")] + ROWS)
    with pytest.raises(MeasuredDataError, match=r"props\.csv, line 1: " + message):
        read_uiuc(path)
