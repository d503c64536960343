"""Uncertainty bands of evaluate and design (issue 10, item 5).

References: (a) with no perturbation the sampled evaluations are the evaluation itself
(exact); (b) the propeller part of the band is the validated leave-one-propeller-out error
of the UIUC static tests, so the UIUC propellers held out and the independent KDE 10×3.3
sweep (shared/data/measured) must fall inside it (≈ 80 % of held-out propellers inside the
p10-p90 band, measured 78.7 % for C_T and 80.9 % for C_M; every sweep point inside);
(c) the robust search is the search with the pessimistic-corner coefficients.
"""

import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from copterlab.catalog import Catalog, load_catalog
from copterlab.cli import app
from copterlab.design.evaluate import METRIC_NAMES, evaluate_build
from copterlab.design.options import DesignOptions
from copterlab.design.search import search
from copterlab.design.uncertainty import (
    NO_TOLERANCES,
    CatalogTolerances,
    build_band,
    build_bands,
    pessimistic_factors,
)
from copterlab.errors import CopterlabError
from copterlab.measured.measured_propeller import MeasuredPropeller, design_coefficients
from copterlab.measured.propeller_fit import UIUC_LOPO_ERRORS
from copterlab.physics import propeller as prop

THESIS = load_catalog()
BUILDS = [(32, 1, 37, 20, 4), (32, 6, 41, 3, 6), (12, 6, 3, 18, 3)]
MAIN = ("hover_endurance_min", "max_thrust_per_rotor_n", "payload_kg", "max_speed_m_s",
        "max_distance_m", "efficiency", "hover_current_a", "full_throttle_current_a")


def test_no_perturbation_is_the_evaluation():
    bands = build_bands(THESIS, BUILDS, tolerances=NO_TOLERANCES, model_error=False)
    for band, build in zip(bands, BUILDS, strict=True):
        nominal = evaluate_build(THESIS, *build).metrics_dict()
        for name in METRIC_NAMES:
            assert np.all(band.samples[name] == nominal[name]), name


@pytest.mark.parametrize("build", BUILDS)
def test_band_is_ordered_finite_and_holds_the_nominal_value(build):
    band = build_band(THESIS, *build)
    assert band.source == "fitted"
    nominal = evaluate_build(THESIS, *build).metrics_dict()
    for name, (low, high) in band.band().items():
        assert np.isfinite(low) and np.isfinite(high) and low <= high, name
    for name in MAIN:
        low, high = band.band()[name]
        assert low < nominal[name] < high, name
    # mass and cost have no tolerance here: a zero-width band
    assert band.band()["mass_kg"][0] == band.band()["mass_kg"][1] == nominal["mass_kg"]


def test_band_is_seeded_and_batches_equal_single_builds():
    a = build_band(THESIS, *BUILDS[0])
    assert a.band() == build_band(THESIS, *BUILDS[0]).band()
    other = build_band(THESIS, *BUILDS[0], seed=11).band()
    assert other != a.band()
    assert other["payload_kg"] == pytest.approx(a.band()["payload_kg"], rel=0.05)
    batched = build_bands(THESIS, BUILDS)
    for band, build in zip(batched, BUILDS, strict=True):
        assert band.band() == build_band(THESIS, *build).band()


def test_the_band_widens_with_the_tolerances():
    only_model = build_band(THESIS, *BUILDS[0], tolerances=NO_TOLERANCES).band()
    only_tol = build_band(THESIS, *BUILDS[0], model_error=False).band()
    both = build_band(THESIS, *BUILDS[0]).band()
    width = {k: b[1] - b[0] for k, b in (("model", only_model["payload_kg"]),
                                         ("tol", only_tol["payload_kg"]),
                                         ("both", both["payload_kg"]))}
    assert 0 < width["tol"] < width["model"] < width["both"]
    with pytest.raises(CopterlabError, match="kv_fraction must be in"):
        CatalogTolerances(kv_fraction=-0.1)
    with pytest.raises(CopterlabError, match="at least 2 samples"):
        build_band(THESIS, *BUILDS[0], samples=1)


def test_measured_tables_carry_no_model_error():
    d, h = (float(THESIS.propellers.loc[20, c]) for c in ("diameter_m", "pitch_m"))
    table = MeasuredPropeller("p20", d, h, 2, np.array([500.0, 1500.0]),
                              np.array([0.1, 0.1]), np.array([0.008, 0.008]), "test")
    cat = Catalog(propellers=THESIS.propellers, motors=THESIS.motors, escs=THESIS.escs,
                  batteries=THESIS.batteries, source="thesis + one table",
                  measured_propellers={20: table})
    band = build_band(cat, *BUILDS[0], tolerances=NO_TOLERANCES)
    assert band.source == "measured"
    low, high = band.band()["payload_kg"]
    assert low == high == evaluate_build(cat, *BUILDS[0]).payload_kg
    assert pessimistic_factors("measured") == (1.0, 1.0)


def test_held_out_uiuc_propellers_fall_in_the_band(shared_data_dir):
    from copterlab.measured.propeller_fit import leave_one_out_errors
    from copterlab.measured.uiuc import read_uiuc

    data = read_uiuc(shared_data_dir / "measured" / "uiuc_static_propellers.csv")
    e = leave_one_out_errors(data, "fitted").propellers
    e = e[~e["doubtful"]]
    err = UIUC_LOPO_ERRORS["fitted"]
    low, high = err.quantile_factors(0.1), err.quantile_factors(0.9)
    for i, name in enumerate(("thrust", "torque")):
        ratio = e[f"{name}_coeff"] / e[f"model_{name}_coeff"]
        inside = ((ratio >= low[i]) & (ratio <= high[i])).mean()
        assert 0.72 < inside < 0.88, name  # a p10-p90 band holds ≈ 80 %


def test_kde_sweep_falls_in_the_band(shared_data_dir):
    # thrust at every measured speed of the KDE2814XF-775 + 10×3.3 in sweep (ρ = 1.225) lies
    # in the p10-p90 band of the fitted model's thrust at that speed
    from copterlab.measured.thrust_stand import read_thrust_stand

    s = read_thrust_stand(shared_data_dir / "measured" /
                          "thrust_stand_KDE2814XF-775_10x3.3_3S.txt")
    run = s.speed_rad_s > 2000 * 2 * np.pi / 60
    d, h = 10 * 0.0254, 3.3 * 0.0254
    nominal = prop.thrust(prop.fitted_thrust_coefficient(d, h, 2), 1.225, s.speed_rad_s[run], d)
    low, high = (UIUC_LOPO_ERRORS["fitted"].quantile_factors(q)[0] for q in (0.1, 0.9))
    measured = s.thrust_n[run]
    assert np.all((measured >= low * nominal) & (measured <= high * nominal))


def test_robust_search_ranks_at_the_pessimistic_corner():
    ct_f, cm_f = pessimistic_factors("fitted")
    err = UIUC_LOPO_ERRORS["fitted"]
    assert ct_f == pytest.approx(np.exp(err.thrust_log_mean - 1.2815516 * err.thrust_log_sd))
    assert cm_f == pytest.approx(np.exp(err.torque_log_mean + 1.2815516 * err.torque_log_sd))
    assert ct_f < 1 < cm_f
    robust = DesignOptions(propeller_coefficient_factors=(ct_f, cm_f))
    nominal = design_coefficients(THESIS, DesignOptions(), [20, 3])
    corner = design_coefficients(THESIS, robust, [20, 3])
    np.testing.assert_array_equal(corner.thrust_coeff, nominal.thrust_coeff * ct_f)
    np.testing.assert_array_equal(corner.torque_coeff, nominal.torque_coeff * cm_f)
    light = dataclasses.replace(THESIS, batteries=THESIS.batteries.loc[[32]],
                                escs=THESIS.escs.loc[[1]], motors=THESIS.motors.loc[[37, 41]])
    best = search(light, rotors=(4,), options=robust).rotors[4].best["best_criterion"]
    perf = evaluate_build(light, best.battery, best.esc, best.motor, best.propeller, 4, robust)
    for name, value in best.metrics.items():
        assert value == pytest.approx(perf.metrics_dict()[name], rel=1e-9, abs=1e-12), name
    # the corner is pessimistic for what the propeller limits
    plain = evaluate_build(light, best.battery, best.esc, best.motor, best.propeller, 4)
    for name in ("payload_kg", "max_thrust_per_rotor_n", "hover_endurance_min",
                 "max_distance_m", "max_speed_m_s"):
        assert perf.metrics_dict()[name] < plain.metrics_dict()[name], name
    with pytest.raises(CopterlabError, match="propeller_coefficient_factors"):
        DesignOptions(propeller_coefficient_factors=(0.0, 1.0))


def test_evaluate_and_design_cli_carry_the_band(tmp_path):
    runner = CliRunner()
    out = tmp_path / "e.json"
    r = runner.invoke(app, ["evaluate", "--json", str(out)])
    assert r.exit_code == 0, r.output
    doc = json.loads(out.read_text())
    assert set(doc["metrics_band"]) == set(doc["metrics"])
    low, high = doc["metrics_band"]["payload_kg"]
    assert low < doc["metrics"]["payload_kg"] < high
    assert f"{low:.3f}–{high:.3f}" in r.output and "p10–p90" in r.output
    assert doc["metrics_band"] == {k: list(v) for k, v in build_band(
        THESIS, *BUILDS[0]).band().items()}
    out = tmp_path / "d.json"
    r = runner.invoke(app, ["design", "--rotors", "4", "--pareto", "", "--robust",
                            "--json", str(out)])
    assert r.exit_code == 0, r.output
    doc = json.loads(out.read_text())
    pick = doc["rotors"]["4"]["best"]["best_criterion"]
    s = pick["set"]
    band = build_band(THESIS, s["battery"], s["esc"], s["motor"], s["propeller"], 4).band()
    assert pick["metrics_band"] == {k: list(v) for k, v in band.items()}
    assert doc["robust"]["propeller_coefficient_factors"] == list(pessimistic_factors("fitted"))
    assert "robust: searched and ranked at the pessimistic corner" in " ".join(r.output.split())
