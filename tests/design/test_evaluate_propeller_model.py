"""The propeller-model option (issue 7: the UIUC refit selectable as a model option)."""

import json

import pytest
from typer.testing import CliRunner

from copterlab.catalog import load_catalog
from copterlab.cli import app
from copterlab.design.evaluate import evaluate_build
from copterlab.design.options import DesignOptions, propeller_constants_for
from copterlab.errors import CopterlabError
from copterlab.measured.propeller_fit import UIUC_REFIT_CONSTANTS
from copterlab.physics import propeller as prop
from copterlab.physics.constants import PropellerConstants


def test_named_models_map_to_their_constants():
    assert propeller_constants_for("formula") == PropellerConstants()  # Table 2
    assert propeller_constants_for("refit") is UIUC_REFIT_CONSTANTS
    with pytest.raises(CopterlabError, match="propeller model must be one of"):
        propeller_constants_for("measured-by-magic")


def test_refit_changes_the_hover_speed_as_its_thrust_coefficient_says():
    # Hover thrust m·g/n does not depend on the propeller model, and ω ∝ C_T^(-1/2)
    # (eq 3.5 inverted), so the ratio of hover speeds is exactly sqrt(C_T,formula/C_T,refit).
    catalog = load_catalog()
    d, h, b = (catalog.propellers.loc[20, c] for c in ("diameter_m", "pitch_m", "blades"))
    ct_formula = prop.thrust_coefficient(d, h, b, PropellerConstants())
    ct_refit = prop.thrust_coefficient(d, h, b, UIUC_REFIT_CONSTANTS)
    assert ct_refit < ct_formula  # the refit corrects the formula's over-prediction
    base = evaluate_build(catalog, 32, 1, 37, 20, 4,
                          DesignOptions(propeller_coefficients="formula"))
    refit = evaluate_build(catalog, 32, 1, 37, 20, 4,
                           DesignOptions(propeller_constants=UIUC_REFIT_CONSTANTS))
    assert refit.mass_kg == base.mass_kg
    assert refit.hover_speed_rpm / base.hover_speed_rpm == pytest.approx(
        (ct_formula / ct_refit) ** 0.5, rel=1e-12)


def test_evaluate_cli_takes_the_propeller_model(tmp_path):
    out = tmp_path / "refit.json"
    res = CliRunner().invoke(app, ["evaluate", "--propeller-model", "refit", "--json", str(out)])
    assert res.exit_code == 0, res.output
    assert "propeller model refit" in res.output
    refit = json.loads(out.read_text())["metrics"]
    expected = evaluate_build(load_catalog(), 32, 1, 37, 20, 4,
                              DesignOptions(propeller_constants=UIUC_REFIT_CONSTANTS))
    assert refit["hover_speed_rpm"] == pytest.approx(expected.hover_speed_rpm, rel=1e-12)
    bad = CliRunner().invoke(app, ["evaluate", "--propeller-model", "nope"])
    assert bad.exit_code == 2 and "propeller model must be one of" in bad.output
