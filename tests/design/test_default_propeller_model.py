"""The default mode uses the best validated propeller model (issue 10, item 1): measured
tables where the catalog has them, else the fitted static model; thesis mode and
``formula`` stay the thesis formula.

References: the fitted model's own closed form (``physics.propeller.fitted_*``), the
formula (eqs 3.3-3.5), and a measured table built here with known values.
"""

import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from copterlab.catalog import Catalog, load_catalog
from copterlab.cli import app
from copterlab.design.evaluate import evaluate_build
from copterlab.design.options import DesignOptions, propeller_model_options
from copterlab.design.search import search
from copterlab.errors import CopterlabError
from copterlab.measured.measured_propeller import (
    MeasuredPropeller,
    design_coefficients,
    fitted_propeller,
)
from copterlab.measured.propeller_fit import UIUC_REFIT_CONSTANTS
from copterlab.physics import propeller as prop
from copterlab.physics.constants import PropellerConstants
from copterlab.units import RPM

THESIS = load_catalog()
BUILD = (32, 1, 37, 20, 4)


def _geometry(pid):
    row = THESIS.propellers.loc[pid]
    return float(row.diameter_m), float(row.pitch_m), int(row.blades)


def test_option_defaults_depend_on_the_mode():
    d = DesignOptions()
    assert (d.propeller_coefficients, d.propeller_fallback) == ("auto", "fitted")
    t = DesignOptions.thesis()
    assert (t.propeller_coefficients, t.propeller_fallback) == ("formula", "formula")
    assert t == DesignOptions(mode="thesis") == DesignOptions(
        mode="thesis", propeller_coefficients="formula", propeller_fallback="formula")
    assert t.propeller_constants == PropellerConstants()
    # constants given explicitly are used by auto (not silently replaced by fitted)
    r = DesignOptions(propeller_constants=UIUC_REFIT_CONSTANTS)
    assert r.propeller_fallback == "formula"
    with pytest.raises(CopterlabError, match="propeller_fallback must be one of"):
        DesignOptions(propeller_fallback="refit")
    with pytest.raises(CopterlabError, match="propeller_coefficients must be one of"):
        DesignOptions(propeller_coefficients="magic")


def test_named_models_map_to_options():
    assert propeller_model_options(None) == {}
    assert propeller_model_options("fitted")["propeller_coefficients"] == "fitted"
    assert propeller_model_options("auto") == {"propeller_coefficients": "auto"}
    auto_refit = propeller_model_options("auto", "refit")
    assert auto_refit["propeller_fallback"] == "formula"
    assert auto_refit["propeller_constants"] is UIUC_REFIT_CONSTANTS
    assert propeller_model_options("auto", "fitted")["propeller_fallback"] == "fitted"
    with pytest.raises(CopterlabError, match="auto only"):
        propeller_model_options("formula", "fitted")


def test_default_evaluation_uses_the_fitted_model():
    perf = evaluate_build(THESIS, *BUILD)
    d, h, b = _geometry(20)
    assert perf.propeller_coefficients == "fitted"
    # C0 of the fitted model carried to the hover speed by its speed trend
    model = fitted_propeller(d, h, b)
    assert model.thrust_coeff == prop.fitted_thrust_coefficient(d, h, b)
    w = perf.hover_speed_rpm * RPM
    assert perf.hover_thrust_coeff == pytest.approx(model.thrust_coeff_at(w), rel=1e-12)
    assert perf.hover_torque_coeff == pytest.approx(model.torque_coeff_at(w), rel=1e-12)
    assert perf.hover_thrust_coeff != model.thrust_coeff
    fitted = evaluate_build(THESIS, *BUILD, DesignOptions(propeller_coefficients="fitted"))
    assert fitted.metrics_dict() == perf.metrics_dict()
    # the formula over-predicts: the default build lifts less than the formula says
    formula = evaluate_build(THESIS, *BUILD, DesignOptions(propeller_coefficients="formula"))
    assert formula.hover_thrust_coeff == pytest.approx(prop.thrust_coefficient(d, h, b),
                                                       rel=1e-15)
    assert perf.payload_kg < 0.8 * formula.payload_kg


def test_thesis_mode_is_the_formula_bit_for_bit():
    t = evaluate_build(THESIS, *BUILD, DesignOptions.thesis())
    explicit = evaluate_build(THESIS, *BUILD, DesignOptions(
        mode="thesis", **propeller_model_options("formula")))
    assert t.propeller_coefficients == "formula"
    assert t.metrics_dict() == explicit.metrics_dict()


def test_a_tabled_propeller_still_uses_its_table():
    # a catalog where propeller 20 has a measured table (values chosen here) and 19 none
    table = MeasuredPropeller("p20", *_geometry(20)[:2], 2,
                              np.array([500.0, 1500.0]), np.array([0.1, 0.1]),
                              np.array([0.008, 0.008]), "test")
    cat = Catalog(propellers=THESIS.propellers, motors=THESIS.motors, escs=THESIS.escs,
                  batteries=THESIS.batteries, source="thesis + one table",
                  measured_propellers={20: table})
    packed = design_coefficients(cat, DesignOptions(), [19, 20])
    assert list(packed.source) == ["fitted", "measured"]
    d, h, b = _geometry(19)
    assert packed.thrust_coeff[0, 0] == prop.fitted_thrust_coefficient(d, h, b)
    perf = evaluate_build(cat, *BUILD)
    assert perf.propeller_coefficients == "measured"
    assert perf.hover_thrust_coeff == pytest.approx(0.1, rel=1e-12)
    assert perf.hover_torque_coeff == pytest.approx(0.008, rel=1e-12)


def test_default_search_equals_default_evaluation():
    light = dataclasses.replace(
        THESIS, batteries=THESIS.batteries.loc[[32]], escs=THESIS.escs.loc[[1]],
        motors=THESIS.motors.loc[[37, 17]])
    result = search(light, rotors=(4,))
    assert result.coefficient_sources == {"fitted": len(THESIS.propellers)}
    best = result.rotors[4].best["best_criterion"]
    perf = evaluate_build(light, best.battery, best.esc, best.motor, best.propeller, 4)
    for name, value in best.metrics.items():
        assert value == pytest.approx(perf.metrics_dict()[name], rel=1e-9, abs=1e-12), name


def test_cli_default_is_auto_fitted_and_thesis_is_formula(tmp_path):
    runner = CliRunner()
    out = tmp_path / "e.json"
    res = runner.invoke(app, ["evaluate", "--no-band", "--json", str(out)])
    assert res.exit_code == 0, res.output
    assert "propeller model auto (fallback fitted)" in res.output
    doc = json.loads(out.read_text())
    assert doc["options"]["propeller_coefficients"] == "auto"
    assert doc["options"]["propeller_fallback"] == "fitted"
    assert doc["details"]["propeller_coefficients"] == "fitted"
    res = runner.invoke(app, ["evaluate", "--mode", "thesis", "--json", str(out)])
    assert res.exit_code == 0, res.output
    assert "propeller model formula" in res.output
    doc = json.loads(out.read_text())
    assert doc["details"]["propeller_coefficients"] == "formula"
    assert "metrics_band" not in doc
    thesis = evaluate_build(THESIS, *BUILD, DesignOptions.thesis())
    assert doc["metrics"]["payload_kg"] == thesis.payload_kg


def test_bench_defaults_to_auto_with_the_fitted_fallback():
    from copterlab.design.bench import bench_catalog

    table = bench_catalog(THESIS, 37, 20, 14.8)
    assert table.propeller_model == "fitted"
    formula = bench_catalog(THESIS, 37, 20, 14.8, propeller_model="formula")
    assert formula.propeller_model == "formula"
    # same motor and voltage: the fitted propeller (lower C_M) turns faster at full throttle
    assert table.points.speed_rad_s[-1] > formula.points.speed_rad_s[-1]


def test_mission_vehicle_names_its_propeller_source():
    from copterlab.mission.vehicle_from_build import vehicle_from_build

    assert vehicle_from_build(THESIS, *BUILD).propeller_source == "fitted"
    thesis = vehicle_from_build(THESIS, *BUILD, DesignOptions.thesis())
    assert thesis.propeller_source == "formula"
