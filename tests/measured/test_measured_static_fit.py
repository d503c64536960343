"""The fitted static propeller model (issue 10, item 1): its fit to the UIUC static tests
and its leave-one-propeller-out (LOPO) error.

Reference: the UIUC static data (shared/data/measured/uiuc_static_propellers.csv). The
error figures asserted are those quoted in docs/measured-data.md, measured on that file,
with a tolerance of ±1 percentage point (medians) / ±2 points (90th percentiles); the
independent checks are the closed loops on model-generated data and the LOPO recomputed
here by hand for a few propellers.
"""

from dataclasses import fields, replace

import numpy as np
import pytest

from copterlab.errors import CopterlabError
from copterlab.measured.propeller_fit import (
    UIUC_FITTED_CONSTANTS,
    fit_static_model,
    fitted_errors,
    fitted_points,
    leave_one_out_errors,
    point_trend_factors,
)
from copterlab.measured.uiuc import read_uiuc
from copterlab.physics import propeller as prop
from copterlab.physics.constants import FittedPropellerConstants


@pytest.fixture(scope="module")
def uiuc(shared_data_dir):
    return read_uiuc(shared_data_dir / "measured" / "uiuc_static_propellers.csv")


@pytest.fixture(scope="module")
def lopo(uiuc):
    return {m: leave_one_out_errors(uiuc, m) for m in ("formula", "refit", "fitted")}


def test_model_closed_form():
    # ln C = c0 + c1·x + c2·x² + c3·ln(B/2) + c4·ln(D/0.254), x = ln(H/D), by hand
    c = FittedPropellerConstants()
    d, h, b = 0.3, 0.15, 3
    x = np.log(h / d)
    want_t = np.exp(c.thrust_log_coeff + c.thrust_pitch_ratio_exponent * x
                    + c.thrust_pitch_ratio_curvature * x * x
                    + c.thrust_blade_exponent * np.log(b / 2)
                    + c.thrust_diameter_exponent * np.log(d / 0.254))
    want_m = np.exp(c.torque_log_coeff + c.torque_pitch_ratio_exponent * x
                    + c.torque_pitch_ratio_curvature * x * x
                    + c.torque_blade_exponent * np.log(b / 2)
                    + c.torque_diameter_exponent * np.log(d / 0.254))
    assert prop.fitted_thrust_coefficient(d, h, b) == pytest.approx(want_t, rel=1e-14)
    assert prop.fitted_torque_coefficient(d, h, b) == pytest.approx(want_m, rel=1e-14)
    # at the reference point only c0 is left
    assert prop.fitted_thrust_coefficient(0.254, 0.254, 2) == pytest.approx(
        np.exp(c.thrust_log_coeff), rel=1e-14)


def test_model_clamps_outside_the_fitted_range():
    c = FittedPropellerConstants()
    hi = prop.fitted_thrust_coefficient(0.25, 0.25 * c.pitch_ratio_max, 2)
    assert prop.fitted_thrust_coefficient(0.25, 0.25 * 3.0, 2) == hi
    big = prop.fitted_torque_coefficient(c.diameter_max_m, 0.5 * c.diameter_max_m, 2)
    assert prop.fitted_torque_coefficient(2.0, 1.0, 2) == big  # same H/D, D clamped
    # blade scaling is the power law with the fitted exponent (no clamp)
    ratio = prop.fitted_thrust_coefficient(0.25, 0.15, 6) / prop.fitted_thrust_coefficient(
        0.25, 0.15, 2)
    assert ratio == pytest.approx(3.0 ** c.thrust_blade_exponent, rel=1e-12)
    # arrays broadcast, values positive and finite
    v = prop.fitted_torque_coefficient(np.array([0.1, 0.2]), np.array([0.05, 0.1]), 2)
    assert v.shape == (2,) and np.all(np.isfinite(v) & (v > 0))


def test_shipped_constants_match_a_fit_of_the_file(uiuc):
    fit = fit_static_model(uiuc)
    assert fit.propellers == 235 and fit.points == 3847  # the 4 doubtful ones left out
    for f in fields(FittedPropellerConstants):
        assert getattr(fit.constants, f.name) == pytest.approx(
            getattr(UIUC_FITTED_CONSTANTS, f.name), rel=1e-6, abs=1e-9), f.name


def test_fit_recovers_constants_of_model_generated_data(uiuc):
    true = replace(UIUC_FITTED_CONSTANTS, thrust_log_coeff=-2.0, thrust_blade_exponent=0.9,
                   thrust_diameter_exponent=-0.2, torque_log_coeff=-4.0,
                   torque_pitch_ratio_curvature=0.1, torque_blade_exponent=1.3)
    pts = uiuc.points.copy()
    d, h, b = pts["diameter_m"], pts["pitch_m"], pts["blades"].astype(float)
    # with the speed trend at every point (its exponents, X0 and range are the shipped
    # ones: X0 and the range are the plausible points' median and extremes)
    ft, fm = point_trend_factors(pts, true)
    pts["thrust_coeff"] = prop.fitted_thrust_coefficient(d, h, b, true) * ft
    pts["torque_coeff"] = prop.fitted_torque_coefficient(d, h, b, true) * fm
    fake = type(uiuc)(uiuc.source, pts, uiuc.propellers)
    got = fit_static_model(fake).constants
    for f in fields(FittedPropellerConstants):
        assert getattr(got, f.name) == pytest.approx(getattr(true, f.name), rel=1e-6,
                                                     abs=1e-9), f.name
    # and leave-one-out on exact data has no error for the plausible propellers
    s = leave_one_out_errors(fake, "fitted").summary(doubtful=False)
    assert s["thrust"]["p90"] < 1e-9 and s["torque"]["p90"] < 1e-9


def test_leave_one_out_holds_the_propeller_out(uiuc, lopo):
    # recompute three propellers by hand: fit without it, predict it
    props = uiuc.propellers
    plausible = props.index[~props["doubtful"]]
    e = lopo["fitted"].propellers
    for pid in (plausible[0], plausible[100], props.index[props["blades"] == 4][0]):
        c = fit_static_model(uiuc, propeller_ids=plausible[plausible != pid]).constants
        # the model's mean over the propeller's points (C0 times the trend at each speed)
        ct = fitted_points(uiuc, c)[0][uiuc.points["propeller"].to_numpy() == pid].mean()
        assert e.loc[pid, "model_thrust_coeff"] == pytest.approx(ct, rel=1e-12)
    # out of sample is worse than in sample (the fit is not just memorising)
    ins = fitted_errors(uiuc, UIUC_FITTED_CONSTANTS).propellers
    assert (np.abs(e["thrust_error"]) >= np.abs(ins["thrust_error"]) - 1e-12).mean() > 0.9


def test_leave_one_out_error_of_every_model(lopo):
    # regression snapshot of copterlab's own LOPO figures on the UIUC file (all 239
    # propellers, docs/measured-data.md); the relations below are the check
    f, r, s = (lopo[m].summary() for m in ("formula", "refit", "fitted"))
    assert s["thrust"]["median"] == pytest.approx(0.097, abs=0.01)
    assert s["thrust"]["p90"] == pytest.approx(0.295, abs=0.02)
    assert s["torque"]["median"] == pytest.approx(0.115, abs=0.01)
    assert s["torque"]["p90"] == pytest.approx(0.287, abs=0.02)
    assert r["thrust"]["median"] == pytest.approx(0.112, abs=0.01)
    assert r["torque"]["median"] == pytest.approx(0.134, abs=0.01)
    assert f["thrust"]["median"] == pytest.approx(0.576, abs=0.01)
    for q in ("thrust", "torque"):
        assert s[q]["median"] < r[q]["median"] < f[q]["median"]
        assert abs(s[q]["bias"]) < 0.03
    assert s["torque"]["p90"] < r["torque"]["p90"] - 0.05
    # the blade-count term: 3- and 4-blade propellers much better than formula and refit
    fitted_b = lopo["fitted"].by_blades().set_index("bin")
    refit_b = lopo["refit"].by_blades().set_index("bin")
    assert list(fitted_b.index) == ["2", "3", "4+"]
    assert list(fitted_b["propellers"]) == [228, 6, 5]
    for b in ("3", "4+"):
        assert fitted_b.loc[b, "torque_median"] < refit_b.loc[b, "torque_median"] / 1.5
        assert fitted_b.loc[b, "torque_median"] < 0.35


def test_fit_needs_enough_positive_data(uiuc):
    with pytest.raises(CopterlabError, match="at least 10 propellers"):
        fit_static_model(uiuc, propeller_ids=uiuc.propellers.index[:5])
    pts = uiuc.points.copy()
    pts.loc[pts.index[3], "torque_coeff"] = 0.0
    with pytest.raises(CopterlabError, match=r"line \d+: the static fit needs positive"):
        fit_static_model(type(uiuc)(uiuc.source, pts, uiuc.propellers))
    with pytest.raises(CopterlabError, match="unknown propeller model"):
        leave_one_out_errors(uiuc, "measured")


def test_fitted_model_predicts_the_kde_sweep(shared_data_dir):
    # Independent propeller, not in the fit: the 10×3.3 in two-blade carbon propeller of
    # the KDE2814XF-775 thrust-stand sweep (shared/data/measured). Its static C_T, C_M are
    # the means over the points above 2,000 rpm of T/(ρ·n²·D⁴) and M/(ρ·n²·D⁵) with
    # ρ = 1.225 kg/m³ (the stand's ISA default; the file gives no density). Measured:
    # fitted −4.9 % (C_T), +0.4 % (C_M); the thesis formula +28 %, +47 %.
    from copterlab.measured.thrust_stand import read_thrust_stand

    s = read_thrust_stand(shared_data_dir / "measured" /
                          "thrust_stand_KDE2814XF-775_10x3.3_3S.txt")
    run = s.speed_rad_s > 2000 * 2 * np.pi / 60
    n = s.speed_rad_s[run] / (2 * np.pi)
    d, h = 10 * 0.0254, 3.3 * 0.0254
    ct = np.mean(s.thrust_n[run] / (1.225 * n**2 * d**4))
    cm = np.mean(s.torque_nm[run] / (1.225 * n**2 * d**5))
    assert abs(prop.fitted_thrust_coefficient(d, h, 2) / ct - 1) < 0.08
    assert abs(prop.fitted_torque_coefficient(d, h, 2) / cm - 1) < 0.08
    assert prop.thrust_coefficient(d, h, 2) / ct - 1 > 0.2  # the formula does not


def test_shipped_error_distributions_match_the_file(lopo):
    # the uncertainty bands' propeller error (design.uncertainty) is the LOPO distribution
    from copterlab.measured.propeller_fit import UIUC_LOPO_ERRORS, coefficient_error

    for model, errs in lopo.items():
        got, shipped = coefficient_error(errs), UIUC_LOPO_ERRORS[model]
        for f in fields(shipped):
            assert getattr(got, f.name) == pytest.approx(getattr(shipped, f.name), rel=1e-3,
                                                         abs=1e-5), (model, f.name)
    fitted = UIUC_LOPO_ERRORS["fitted"]
    assert abs(fitted.thrust_log_mean) < 0.01 and 0.7 < fitted.correlation < 0.9
    assert UIUC_LOPO_ERRORS["formula"].thrust_log_mean < -0.4  # the formula over-predicts
