"""Error of the thesis propeller formula against the UIUC static tests, and its refit.

Reference: the UIUC static data (shared/data/measured/uiuc_static_propellers.csv). The
figures asserted are those quoted in docs/measured-data.md, measured on that file, with a
tolerance of ±1 percentage point (medians) / ±2 points (90th percentiles).
"""

from dataclasses import fields

import numpy as np
import pytest

from copterlab.measured.propeller_fit import (
    FITTED,
    UIUC_REFIT_CONSTANTS,
    formula_errors,
    refit,
    validate_propellers,
)
from copterlab.measured.uiuc import read_uiuc
from copterlab.physics import propeller as prop
from copterlab.physics.constants import PropellerConstants


@pytest.fixture(scope="module")
def uiuc(shared_data_dir):
    return read_uiuc(shared_data_dir / "measured" / "uiuc_static_propellers.csv")


@pytest.fixture(scope="module")
def report(uiuc):
    return validate_propellers(uiuc, folds=5)


def test_formula_error_over_the_whole_set(report):
    s = report.formula.summary()
    assert s["propellers"] == 239 and s["points"] == 3903
    # the formula over-predicts both coefficients for nearly every propeller.
    # Regression snapshot: the figures below are copterlab's own output on the UIUC file
    # (quoted in docs/measured-data.md), not an outside reference; the independent check
    # is test_formula_point_errors_computed_from_the_raw_file.
    assert s["thrust"]["median"] == pytest.approx(0.576, abs=0.01)
    assert s["thrust"]["p90"] == pytest.approx(1.196, abs=0.02)
    assert s["torque"]["median"] == pytest.approx(0.656, abs=0.01)
    assert s["torque"]["p90"] == pytest.approx(1.065, abs=0.02)
    assert s["thrust"]["bias"] > 0.5 and s["torque"]["bias"] > 0.5


def test_formula_point_errors_computed_from_the_raw_file(shared_data_dir, report):
    # Independent route: read the UIUC CSV with the csv module (not copterlab's reader),
    # convert D, P from inches (1 in = 0.0254 m) and C_M = C_P/(2π), evaluate the thesis
    # formula (eqs 3.3-3.5) at every point and take the median of |model/measured − 1|
    # over all points; it must equal the reported point medians (to rounding, 1e-12).
    import csv
    import math

    with open(shared_data_dir / "measured" / "uiuc_static_propellers.csv",
              newline="", encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if any(v.strip() for v in r.values())]
    assert len(rows) == 3903
    d = np.array([float(r["D"]) for r in rows]) * 0.0254
    h = np.array([float(r["P"]) for r in rows]) * 0.0254
    b = np.array([float(r["B"]) for r in rows])
    ct = np.array([float(r["CT"]) for r in rows])
    cm = np.array([float(r["CP"]) for r in rows]) / (2 * math.pi)
    thrust = np.median(np.abs(prop.thrust_coefficient(d, h, b) / ct - 1))
    torque = np.median(np.abs(prop.torque_coefficient(d, h, b) / cm - 1))
    s = report.formula.summary()
    assert s["thrust"]["point_median"] == pytest.approx(thrust, rel=1e-12)
    assert s["torque"]["point_median"] == pytest.approx(torque, rel=1e-12)


def test_formula_error_grows_with_pitch_ratio(report):
    # spec: "the formula over-predicts thrust for high pitch/diameter propellers"
    bins = report.formula.by_pitch_ratio().set_index("bin")
    assert bins.loc["0.4-0.5", "thrust_median"] < bins.loc["0.6-0.7", "thrust_median"] < \
        bins.loc["0.8-1", "thrust_median"] < bins.loc["1-2", "thrust_median"]
    assert bins["propellers"].sum() == 239


def test_refit_is_better_in_and_out_of_sample(report):
    f = report.formula.summary()
    cv = report.refit_cross_validated.summary()
    ins = report.refit_in_sample.summary()
    # regression snapshot of copterlab's own cross-validated refit (docs/measured-data.md);
    # the relations below (refit at least 2.5× better, CV close to in-sample) are the check
    assert cv["thrust"]["median"] == pytest.approx(0.111, abs=0.01)
    assert cv["torque"]["median"] == pytest.approx(0.131, abs=0.01)
    assert cv["thrust"]["p90"] == pytest.approx(0.303, abs=0.02)
    assert cv["torque"]["p90"] == pytest.approx(0.362, abs=0.02)
    for q in ("thrust", "torque"):
        for k in ("median", "p90", "point_median", "point_p90"):
            assert cv[q][k] < f[q][k] / 2.5
        # cross-validation costs little: the four constants do not over-fit 235 propellers
        assert abs(cv[q]["median"] - ins[q]["median"]) < 0.01
        assert abs(cv[q]["bias"]) < 0.02


def test_shipped_refit_constants_match_a_refit(uiuc, report):
    fitted = report.refit.constants
    for name in FITTED:
        shipped = getattr(UIUC_REFIT_CONSTANTS, name)
        assert getattr(fitted, name) == pytest.approx(shipped, rel=1e-3, abs=1e-6), name
    for f in fields(PropellerConstants):
        if f.name not in FITTED:  # the others stay at Table 2
            assert getattr(UIUC_REFIT_CONSTANTS, f.name) == getattr(PropellerConstants(), f.name)
    assert report.refit.propellers == 235 and report.refit.points == 3847
    s, ins = report.shipped.summary(), report.refit_in_sample.summary()
    assert s["thrust"]["median"] == pytest.approx(ins["thrust"]["median"], abs=1e-3)


def test_refit_on_formula_generated_data_recovers_constants(uiuc):
    # closed loop: coefficients made by the formula with known constants are refitted to them
    true = PropellerConstants(downwash_correction=0.5, zero_lift_angle_rad=-0.03,
                              zero_lift_drag=0.01, oswald_efficiency=0.6)
    pts = uiuc.points.copy()
    d, h, b = pts["diameter_m"], pts["pitch_m"], pts["blades"].astype(float)
    pts["thrust_coeff"] = prop.thrust_coefficient(d, h, b, true)
    pts["torque_coeff"] = prop.torque_coefficient(d, h, b, true)
    fake = type(uiuc)(uiuc.source, pts, uiuc.propellers)
    got = refit(fake).constants
    for name in FITTED:
        assert getattr(got, name) == pytest.approx(getattr(true, name), rel=1e-6), name
    assert formula_errors(fake, got).summary()["thrust"]["p90"] < 1e-6


def test_error_table_columns(report):
    table = report.summary_table()
    assert list(table["model"]) == ["formula (thesis Table 2)", "refit (in sample)",
                                    "refit (cross-validated)", "refit (leave-one-out)",
                                    "refit (shipped constants)", "fitted (in sample)",
                                    "fitted (leave-one-out)", "fitted (shipped constants)"]
    doc = report.to_dict()
    assert doc["fit_propellers"] == 235
    assert np.isfinite(table.drop(columns="model").to_numpy(float)).all()
