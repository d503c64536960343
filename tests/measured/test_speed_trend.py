"""The within-propeller speed (Reynolds) trend of measured propeller coefficients
(measured/propeller_fit.py ``speed_trend``): recovered exactly from synthetic data, measured
on UIUC, and what it explains of the spec-sheet misfit on the KDE sweep (issue 10)."""

import numpy as np
import pytest

from copterlab.measured import MeasuredDataError
from copterlab.measured.propeller_fit import speed_trend
from copterlab.measured.uiuc import read_uiuc

HEADER = "volume,PropName,BladeName,Family,B,D,P,J,N,CT,CP,eta\n"


def _write(path, props, a_t, a_m, rng):
    """UIUC-format rows: C = C0 · (n D²)^a, each propeller its own C0 and speeds."""
    rows = []
    for k, (d_in, p_in) in enumerate(props):
        ct0, cp0 = rng.uniform(0.07, 0.14), rng.uniform(0.03, 0.08)
        for rpm in np.sort(rng.uniform(1500, 9000, 6)):
            nd2 = rpm / 60 * (d_in * 0.0254) ** 2
            rows.append(f"1,p{k},p{k},fam,2,{d_in},{p_in},0,{rpm:.6f},"
                        f"{ct0 * nd2 ** a_t:.9g},{cp0 * nd2 ** a_m:.9g},0\n")
    path.write_text(HEADER + "".join(rows))
    return path


def test_recovers_a_known_slope(tmp_path):
    rng = np.random.default_rng(5)
    props = [(d, p) for d in (5.0, 8.0, 11.0, 14.0) for p in (3.0, 4.5)]
    t = speed_trend(read_uiuc(_write(tmp_path / "s.csv", props, 0.12, -0.04, rng)))
    # exact power laws: the fixed-effects slope is the exponent (to the file's 9 digits)
    assert t.thrust_slope == pytest.approx(0.12, abs=1e-6)
    assert t.torque_slope == pytest.approx(-0.04, abs=1e-6)
    assert t.propellers == 8 and t.points == 48
    assert t.thrust_slope_se < 1e-6
    ct, cm = t.correction(2 * np.pi * np.exp(t.median_log_nd2) / 0.2 ** 2, 0.2)
    assert (ct, cm) == pytest.approx((1.0, 1.0))  # no correction at the median condition


def test_one_speed_per_propeller_is_refused(tmp_path):
    path = tmp_path / "one.csv"
    path.write_text(HEADER + "1,a,a,f,2,8,4,0,3000,0.1,0.05,0\n1,b,b,f,2,9,4,0,3000,0.1,0.05,0\n")
    with pytest.raises(MeasuredDataError, match="at least two propellers tested at two"):
        speed_trend(read_uiuc(path))


def test_uiuc_trend(shared_data_dir):
    # measured on the 239 UIUC propellers, 3903 points: +0.103 ± 0.006 (C_T), −0.053 ± 0.011
    # (C_M), clustered standard errors; median n·D² of the tests 3.65 m²/s
    t = speed_trend(read_uiuc(shared_data_dir / "measured" / "uiuc_static_propellers.csv"))
    assert t.propellers == 239 and t.points == 3903
    assert t.thrust_slope == pytest.approx(0.103, abs=0.002)
    assert t.torque_slope == pytest.approx(-0.053, abs=0.002)
    assert t.thrust_slope > 10 * t.thrust_slope_se and -t.torque_slope > 3 * t.torque_slope_se
    assert np.exp(t.median_log_nd2) == pytest.approx(3.65, abs=0.01)


def _kde_errors(sweep, propeller):
    from copterlab.design.bench import validate_sweep
    from copterlab.measured.operating import MotorConstants
    from copterlab.physics import motor as mot

    spec = MotorConstants(float(mot.back_emf_constant(775.0, 0.5, 10.0, 0.069)), 0.5, 0.069,
                          "KDE2814XF-775 spec sheet")
    return validate_sweep(sweep, spec, propeller, 11.1).errors()


def _kde_sweep(shared_data_dir):
    from copterlab.measured.thrust_stand import read_thrust_stand

    return read_thrust_stand(shared_data_dir / "measured" /
                             "thrust_stand_KDE2814XF-775_10x3.3_3S.txt")


def test_default_model_meets_the_spec_sheet_target_on_the_kde_sweep(shared_data_dir):
    # Issue 10's "done when": from the KDE2814XF-775 spec sheet alone (Kv 775, Io 0.5 A at
    # 10 V, Rm 69 mOhm) and the default (fitted, shipped constants, speed trend) model of
    # the 10x3.3 in two-blade propeller, at 11.1 V: current and speed at thrust within 8 %
    # median. Measured: 2.9 % and 1.3 % (docs/measured-data.md); the tolerance below is
    # the figure +-0.3 points, the target is the bound.
    from copterlab.measured.measured_propeller import fitted_propeller
    from copterlab.units import INCH

    model = fitted_propeller(10 * INCH, 3.3 * INCH, 2)
    assert model.has_speed_trend
    e = _kde_errors(_kde_sweep(shared_data_dir), model)
    assert e["current_at_thrust"]["median"] <= 0.08
    assert e["speed_at_thrust"]["median"] <= 0.08
    assert e["current_at_thrust"]["median"] == pytest.approx(0.029, abs=0.003)
    assert e["speed_at_thrust"]["median"] == pytest.approx(0.013, abs=0.003)


def test_trend_explains_the_spec_sheet_misfit_on_the_kde_sweep(shared_data_dir):
    # The speed-independent fit (the first release's default) misses the current at thrust
    # by 9.7 % and the speed by 3.3 % (median) with the same spec sheet: the trend is what
    # closes the gap (static C_T 4.9 % low against the sweep's, which runs at n·D² ≈ 8.6
    # m²/s, 2.4 times the UIUC median).
    from dataclasses import replace

    from copterlab.measured.measured_propeller import fitted_propeller
    from copterlab.measured.propeller_fit import fit_static_model
    from copterlab.units import INCH

    uiuc = read_uiuc(shared_data_dir / "measured" / "uiuc_static_propellers.csv")
    static = fit_static_model(uiuc, with_speed_trend=False).constants
    assert static.thrust_speed_exponent == 0.0 and static.torque_speed_exponent == 0.0
    sweep = _kde_sweep(shared_data_dir)
    e = _kde_errors(sweep, fitted_propeller(10 * INCH, 3.3 * INCH, 2, static))
    assert e["current_at_thrust"]["median"] == pytest.approx(0.097, abs=0.003)
    assert e["speed_at_thrust"]["median"] == pytest.approx(0.033, abs=0.003)
    # the trend alone (the static constants, the shipped exponents): most of the gain
    trend = fit_static_model(uiuc).constants
    carried = replace(static, **{k: getattr(trend, k) for k in (
        "thrust_speed_exponent", "torque_speed_exponent", "reference_nd2_m2_s",
        "nd2_min_m2_s", "nd2_max_m2_s")})
    t = _kde_errors(sweep, fitted_propeller(10 * INCH, 3.3 * INCH, 2, carried))
    assert t["current_at_thrust"]["median"] < 0.05
    assert t["speed_at_thrust"]["median"] < 0.02
