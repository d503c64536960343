"""Options of the design model and bad input of one-build evaluation.

Numbers asserted are closed forms of the model (eqs 3.2, 3.16-3.19): the mass-model
difference 0.25·m_b, the endurance scaling with BMCF, the current offset of I_other.
"""

import math

import numpy as np
import pytest

from copterlab.catalog import load_catalog
from copterlab.design.evaluate import METRIC_NAMES, evaluate_build, evaluate_sets
from copterlab.design.options import DesignOptions
from copterlab.errors import CopterlabError
from copterlab.physics.constants import AirframeConstants, BodyDragConstants, PropellerConstants

SET = dict(battery=32, esc=1, motor=37, propeller=20, rotors=4)


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


@pytest.fixture(scope="module")
def reference(catalog):
    return evaluate_build(catalog, **SET, options=DesignOptions(mode="thesis"))


def test_default_options_are_the_thesis_values():
    # Propulsion spec, Constants: h = 200 m, 40 °C, BMCF 0.2, I_other 1 A, g = 9.81.
    o = DesignOptions()
    assert (o.mode, o.mass_model) == ("default", "program")
    assert (o.altitude_m, o.temperature_c, o.min_charge_fraction, o.other_current_a,
            o.gravity_m_s2, o.pitch_step_rad, o.esc_current_margin) == (
        200.0, 40.0, 0.20, 1.0, 9.81, 0.01, 1.2)
    assert o.air_density_kg_m3 == pytest.approx(1.10336, abs=0.5e-5)  # Table 1
    assert DesignOptions.thesis().mode == "thesis"


def test_eq319_mass_model_subtracts_a_quarter_battery(catalog, reference):
    # Program m_af + 1.25·(m_b + …) vs eq 3.19 m_af + m_b + 1.25·(…): Δm = 0.25·m_b.
    perf = evaluate_build(catalog, **SET, options=DesignOptions(mode="thesis",
                                                                mass_model="eq3.19"))
    m_b = catalog.batteries.loc[32, "mass_kg"]
    assert reference.mass_kg - perf.mass_kg == pytest.approx(0.25 * m_b, rel=1e-12)
    assert perf.payload_kg - reference.payload_kg == pytest.approx(0.25 * m_b, rel=1e-9)
    assert perf.hover_endurance_min > reference.hover_endurance_min  # lighter: longer


def test_bmcf_scales_endurance(catalog, reference):
    # Eq 3.18: t ∝ (1 − BMCF) at an unchanged current.
    perf = evaluate_build(catalog, **SET, options=DesignOptions(mode="thesis",
                                                                min_charge_fraction=0.3))
    assert perf.hover_current_a == reference.hover_current_a
    assert perf.hover_endurance_min / reference.hover_endurance_min == pytest.approx(
        0.7 / 0.8, rel=1e-12)


def test_other_current_offsets_battery_current(catalog, reference):
    # Eq 3.16: I_b = n·I_e + I_other, so +2 A of I_other adds exactly 2 A.
    perf = evaluate_build(catalog, **SET, options=DesignOptions(mode="thesis",
                                                                other_current_a=3.0))
    assert perf.hover_current_a - reference.hover_current_a == pytest.approx(2.0, rel=1e-12)
    assert perf.full_throttle_current_a - reference.full_throttle_current_a == pytest.approx(
        2.0, rel=1e-12)
    assert perf.efficiency < reference.efficiency


def test_altitude_and_temperature_change_density(catalog, reference):
    # Eq 3.2 at sea level, 0 °C: ρ0 = 1.293; hover speed ∝ 1/sqrt(ρ) (eq 3.5).
    perf = evaluate_build(catalog, **SET, options=DesignOptions(
        mode="thesis", altitude_m=0.0, temperature_c=0.0))
    assert perf.air_density_kg_m3 == pytest.approx(1.293, rel=1e-14)
    assert perf.hover_speed_rpm / reference.hover_speed_rpm == pytest.approx(
        math.sqrt(reference.air_density_kg_m3 / 1.293), rel=1e-12)


def test_mode_does_not_change_metrics(catalog):
    # Mode adds the cannot_hover check (semantics, step 5) and, in thesis mode, the
    # program's K_T = 9.55·K_E[V/rpm], 7.37e-5 above the exact K_T = K_E: currents move by
    # at most that fraction, so every metric agrees to 2e-4 relative.
    # (default mode pinned to the thesis formula, thesis mode's propeller model)
    a = evaluate_build(catalog, battery=1, esc=4, motor=3, propeller=30, rotors=4,
                       options=DesignOptions(propeller_coefficients="formula"))
    b = evaluate_build(catalog, battery=1, esc=4, motor=3, propeller=30, rotors=4,
                       options=DesignOptions(mode="thesis"))
    assert a.metrics_dict() == pytest.approx(b.metrics_dict(), rel=2e-4)
    assert a.metrics_dict() != b.metrics_dict()


def test_scalar_and_array_calls_agree(catalog):
    # Convention 3: a broadcast batch gives each set's own evaluation (40 random sets,
    # n = 3, 4, 6, the two published sets first); feasibility identical, metrics to
    # rounding (relative 1e-12).
    rng = np.random.default_rng(7)
    count = 40
    ids = {name: rng.integers(1, len(getattr(catalog, table)) + 1, count)
           for name, table in (("battery", "batteries"), ("esc", "escs"),
                               ("motor", "motors"), ("propeller", "propellers"))}
    ids["battery"][:2], ids["esc"][:2] = 32, [1, 6]
    ids["motor"][:2], ids["propeller"][:2] = [37, 41], [20, 3]
    rotors = rng.choice([3, 4, 6], count)
    rotors[:2] = 4  # the two published sets
    options = DesignOptions(mode="thesis")
    arrays = evaluate_sets(catalog, ids["battery"], ids["esc"], ids["motor"],
                           ids["propeller"], rotors, options)
    metrics = arrays.metrics()
    for i in range(count):
        perf = evaluate_build(catalog, int(ids["battery"][i]), int(ids["esc"][i]),
                              int(ids["motor"][i]), int(ids["propeller"][i]), int(rotors[i]),
                              options)
        assert perf.feasible == bool(arrays.feasible[i])
        for name in METRIC_NAMES:
            assert getattr(perf, name) == pytest.approx(metrics[name][i], rel=1e-12, abs=1e-12)
    assert arrays.feasible[:2].all()


def test_broadcasting_over_a_grid(catalog):
    # Ids broadcast like numpy arrays: 2 motors × 3 propellers.
    arrays = evaluate_sets(catalog, 32, 1, np.array([[37], [41]]), np.array([20, 3, 1]), 4)
    assert arrays.feasible.shape == (2, 3)
    assert arrays.metrics()["mass_kg"].shape == (2, 3)
    assert len(arrays.to_dataframe()) == 6


def test_no_nan_or_inf_in_metrics(catalog):
    # Convention 7: every metric finite, feasible or not, over a slice of the catalog.
    arrays = evaluate_sets(catalog, np.arange(1, 37)[:, None], 5, np.arange(1, 51)[None, :],
                           7, 4)
    for name, value in arrays.metrics().items():
        assert np.all(np.isfinite(value)), name


# --- bad input ----------------------------------------------------------------------

@pytest.mark.parametrize("kind, table, field, value", [
    ("battery", "batteries", "battery", 37),
    ("esc", "escs", "esc", 0),
    ("motor", "motors", "motor", 51),
    ("propeller", "propellers", "propeller", 44),
])
def test_unknown_id_names_table_and_id(catalog, kind, table, field, value):
    ids = dict(SET)
    ids[field] = value
    with pytest.raises(CopterlabError, match=rf"{kind} id {value} is not in the {table} table"):
        evaluate_build(catalog, **ids)


@pytest.mark.parametrize("rotors", [2, 0, -4, 3.5, True, "4"])
def test_bad_rotor_count(catalog, rotors):
    ids = dict(SET, rotors=rotors)
    with pytest.raises(CopterlabError, match="rotors"):
        evaluate_build(catalog, **ids)


@pytest.mark.parametrize("field, value", [("battery", 1.5), ("motor", "37"), ("esc", None),
                                          ("propeller", False)])
def test_bad_id_type(catalog, field, value):
    ids = dict(SET)
    ids[field] = value
    with pytest.raises(CopterlabError, match=f"{field} id must be an integer"):
        evaluate_build(catalog, **ids)


def test_bad_ids_in_arrays(catalog):
    with pytest.raises(CopterlabError, match="motor id 99 is not in the motors table"):
        evaluate_sets(catalog, 32, 1, np.array([37, 99]), 20, 4)
    with pytest.raises(CopterlabError, match="rotors"):
        evaluate_sets(catalog, 32, 1, 37, 20, np.array([4, 2]))


@pytest.mark.parametrize("changes, match", [
    ({"mode": "strict"}, "mode must be one of thesis, default"),
    ({"mass_model": "eq3.20"}, "mass_model must be one of program, eq3.19"),
    ({"min_charge_fraction": -0.1}, r"min_charge_fraction \(BMCF\) must be in \[0, 1\)"),
    ({"min_charge_fraction": 1.0}, r"min_charge_fraction \(BMCF\) must be in \[0, 1\)"),
    ({"min_charge_fraction": float("nan")}, "min_charge_fraction"),
    ({"other_current_a": -1.0}, r"other_current_a \(I_other\) must be a finite number >= 0"),
    ({"other_current_a": float("inf")}, "other_current_a"),
    ({"altitude_m": float("nan")}, "altitude_m must be a finite number"),
    ({"temperature_c": "hot"}, "temperature_c must be a finite number"),
    ({"temperature_c": -273.0}, "temperature must be above"),
    ({"altitude_m": 60000.0}, "beyond the troposphere"),
    ({"gravity_m_s2": 0.0}, "gravity_m_s2 must be a finite number > 0"),
    ({"pitch_step_rad": -0.01}, "pitch_step_rad must be a finite number > 0"),
    ({"esc_current_margin": float("nan")}, "esc_current_margin must be a finite number > 0"),
    ({"propeller_constants": PropellerConstants(aspect_ratio=float("nan"))},
     r"propeller_constants\.aspect_ratio must be a finite number"),
    # sign rules (review finding 9): each of these used to give NaN, infinite or
    # meaningless metrics instead of an error
    ({"propeller_constants": PropellerConstants(aspect_ratio=0.0)},
     r"propeller_constants\.aspect_ratio must be > 0, got 0\.0"),
    ({"propeller_constants": PropellerConstants(lift_slope=0.0)},
     r"propeller_constants\.lift_slope must be > 0"),
    ({"propeller_constants": PropellerConstants(span_fraction=1.5)},
     r"propeller_constants\.span_fraction must be in \(0, 1\]"),
    ({"propeller_constants": PropellerConstants(zero_lift_angle_rad=2.0)},
     r"propeller_constants\.zero_lift_angle_rad must be in \(-π/2, π/2\)"),
    ({"airframe_constants": AirframeConstants(material_density_kg_m3=-5.0)},
     r"airframe_constants\.material_density_kg_m3 must be > 0, got -5\.0"),
    ({"drag_constants": BodyDragConstants(level=0.0)}, r"drag_constants\.level must be > 0"),
    ({"drag_constants": BodyDragConstants(tilted=-1.0)},
     r"drag_constants\.tilted must be >= 0"),
    ({"pitch_step_rad": 1e-9}, r"pitch_step_rad must be >= 0\.0001 rad"),
    ({"drag_constants": None}, "drag_constants must be BodyDragConstants"),
    ({"mode": True}, "mode must be one of"),
    ({"altitude_m": True}, "altitude_m must be a finite number"),
])
def test_bad_options(changes, match):
    with pytest.raises(CopterlabError, match=match):
        DesignOptions(**changes)


def test_options_must_be_design_options(catalog):
    with pytest.raises(CopterlabError, match="options must be DesignOptions"):
        evaluate_build(catalog, **SET, options={"mode": "thesis"})


def test_options_are_frozen():
    with pytest.raises(AttributeError):
        DesignOptions().mode = "thesis"


def test_catalog_without_a_needed_column(catalog):
    import dataclasses

    from copterlab.errors import CatalogError

    broken = dataclasses.replace(catalog, motors=catalog.motors.drop(columns="max_speed_rpm"))
    with pytest.raises(CatalogError, match="motors table of .*: missing column 'max_speed_rpm'"):
        evaluate_build(broken, **SET)


def test_non_positive_thrust_coefficient_names_the_propeller(catalog):
    # Review finding 9: α0 = 0.5 rad exceeds ε·atan(H/(πD)) = 0.85·0.234 = 0.199 rad of the
    # 6x4.5 propeller 20, so eq 3.3 gives C_T < 0 and every metric NaN; it must be an error
    # naming the propeller.
    options = DesignOptions(propeller_constants=PropellerConstants(zero_lift_angle_rad=0.5))
    with pytest.raises(CopterlabError, match=r"propeller id 20 .*give C_T = -.*must be > 0"):
        evaluate_build(catalog, **SET, options=options)


def test_non_finite_metric_is_an_error_not_a_result(catalog):
    # The last guard (convention: no NaN/inf in results): a battery of zero capacity
    # (impossible in a validated catalog) makes every current infinite relative to it;
    # evaluate_arrays refuses the result and names a metric.
    from copterlab.design.evaluate import build_parameters, evaluate_arrays, replace_parameters

    options = DesignOptions(mode="thesis")
    params = build_parameters(catalog, 32, 1, 37, 20, 4, options)
    broken = replace_parameters(params, mass_kg=np.asarray(float("nan")))
    with pytest.raises(CopterlabError, match=r"metric \w+ is not finite"):
        evaluate_arrays(broken, options)


@pytest.mark.parametrize("value", [1e30, 2.0**60, float("inf")])
def test_huge_float_ids_are_rejected_not_wrapped(catalog, value):
    # Review finding 1/10: floats beyond 2^53 are not exact integers (and beyond int64
    # wrap round); they are bad ids, not ids that happen to be missing.
    with pytest.raises(CopterlabError, match="battery id must be an integer"):
        evaluate_sets(catalog, np.array([value]), 1, 37, 20, 4)
