"""Feasibility checks of one build: names, canonical order, messages with numbers, and the
thesis/default mode difference (docs/design-model.md, semantics step 5).

Each case starts from the published best quadrotor (32, 1, 37, 20), which passes every
check (propulsion spec), and changes one catalog value of a real component in memory so
that the check of interest fails; the expected numbers are those of the reference build
(hover 7,684 rpm, full throttle 20,537 rpm and 32.5 A motor / 131.2 A battery current,
see test_evaluate_reference.py) against the changed limit.
"""

import dataclasses

import numpy as np
import pytest

from copterlab.catalog import load_catalog
from copterlab.design.evaluate import CHECK_NAMES, evaluate_build, evaluate_sets
from copterlab.design.options import DesignOptions

SET = dict(battery=32, esc=1, motor=37, propeller=20, rotors=4)
THESIS = DesignOptions(mode="thesis")
FORMULA = DesignOptions(propeller_coefficients="formula")
"""Default mode pinned to the thesis formula: the reference numbers above are its."""


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


def _changed(catalog, table, row, **values):
    frame = getattr(catalog, table).copy()
    for column, value in values.items():
        frame.loc[row, column] = value
    return dataclasses.replace(catalog, **{table: frame}, source="<test>")


CASES = {
    # name: (table, row, changes, expected failed checks, expected first message)
    "esc_motor_current_margin": (
        "escs", 1, {"max_current_a": 44.0}, ["esc_motor_current_margin"],
        "ESC max current 44.0 A < 1.2 × motor max current 37.2 A = 44.6 A"),
    "hover_speed": (
        "motors", 37, {"max_speed_rpm": 7000.0},
        ["hover_speed", "full_throttle_speed", "distance_speed"],
        "hover motor speed 7,684 rpm > motor limit 7,000 rpm"),
    "full_throttle_speed": (
        "motors", 37, {"max_speed_rpm": 20000.0}, ["full_throttle_speed"],
        "full-throttle motor speed 20,537 rpm > motor limit 20,000 rpm"),
    "full_throttle_battery_current": (
        "batteries", 32, {"max_discharge_c": 30.0}, ["full_throttle_battery_current"],
        "full-throttle battery current 131.2 A > battery limit 111.0 A (3700 mAh × 30 C)"),
    "hover_battery_current": (
        "batteries", 32, {"max_discharge_c": 2.0},
        ["hover_battery_current", "full_throttle_battery_current", "distance_battery_current"],
        "hover battery current 8.3 A > battery limit 7.4 A (3700 mAh × 2 C)"),
    "hover_esc_current": (
        "escs", 1, {"max_current_a": 1.5},
        ["esc_motor_current_margin", "hover_esc_current", "full_throttle_esc_current",
         "distance_esc_current"],
        "ESC max current 1.5 A < 1.2 × motor max current 37.2 A = 44.6 A"),
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("mode", ["thesis", "default"])
def test_failing_check(catalog, case, mode):
    table, row, changes, expected, message = CASES[case]
    cat = _changed(catalog, table, row, **changes)
    perf = evaluate_build(cat, **SET, options=DesignOptions(mode=mode,
                                                            propeller_coefficients="formula"))
    assert not perf.feasible
    assert [c.name for c in perf.failed_checks] == expected
    assert perf.failed_checks[0].message == message
    assert perf.to_dict()["failed_checks"][0] == message


def test_full_throttle_esc_current_alone(catalog):
    # ESC 32 A ≥ 1.2 × motor 25 A passes the margin; the full-throttle 32.5 A fails.
    cat = _changed(catalog, "escs", 1, max_current_a=32.0)
    cat = dataclasses.replace(cat, motors=_changed(catalog, "motors", 37,
                                                   max_current_a=25.0).motors)
    perf = evaluate_build(cat, **SET, options=THESIS)
    assert [c.name for c in perf.failed_checks] == ["full_throttle_esc_current"]
    check = perf.failed_checks[0]
    assert check.message == "full-throttle motor current 32.5 A > ESC limit 32.0 A"
    assert check.unit == "A" and check.limit == 32.0
    assert check.value == pytest.approx(perf.full_throttle_motor_current_a, rel=1e-15)


def test_distance_check_message(catalog):
    # At θ_Z = 0.78 rad the thrust is m·g/(n·cos θ): speed = hover speed/sqrt(cos 0.78).
    cat = _changed(catalog, "motors", 37, max_speed_rpm=7000.0)
    perf = evaluate_build(cat, **SET, options=THESIS)
    check = perf.failed_checks[-1]
    assert check.name == "distance_speed" and check.unit == "rpm"
    assert check.value == pytest.approx(perf.hover_speed_rpm / np.sqrt(np.cos(0.78)),
                                        rel=1e-12)
    assert check.message.startswith("at the distance-optimal pitch 0.78 rad, motor speed 9,1")


def test_value_equal_to_limit_passes(catalog):
    # Semantics step 5: comparisons are non-strict; I_eMAX = 1.2·I_mMAX exactly passes.
    cat = _changed(catalog, "escs", 1, max_current_a=1.2 * 37.2)
    perf = evaluate_build(cat, **SET, options=THESIS)
    assert perf.feasible


# Battery 32 made heavier (4.36 kg) so that n·T_max = 0.95·m·g: it cannot hover but every
# limit still holds (hover at 95 % of the full-throttle thrust).
def test_cannot_hover_kept_in_thesis_mode(catalog):
    cat = _changed(catalog, "batteries", 32, mass_kg=4.36)
    perf = evaluate_build(cat, **SET, options=THESIS)
    assert perf.lift_ratio == pytest.approx(0.95, abs=0.005)
    assert perf.feasible and perf.failed_checks == ()
    assert perf.payload_kg == 0 and perf.max_pitch_rad == 0
    assert perf.max_speed_m_s == 0 and perf.max_distance_m == 0
    assert perf.max_distance_pitch_rad == 0
    assert perf.hover_throttle > 1  # the hover chain is still reported (σ > 1)


def test_cannot_hover_rejected_in_default_mode(catalog):
    cat = _changed(catalog, "batteries", 32, mass_kg=4.36)
    perf = evaluate_build(cat, **SET, options=FORMULA)
    assert not perf.feasible
    assert [c.name for c in perf.failed_checks] == ["cannot_hover"]
    check = perf.failed_checks[0]
    lift = 4 * perf.max_thrust_per_rotor_n
    weight = perf.mass_kg * 9.81
    assert check.message == (f"cannot hover: full-throttle lift {lift:.2f} N <= weight "
                             f"{weight:.2f} N (lift ratio {lift / weight:.3f})")
    assert check.value == pytest.approx(lift / weight, rel=1e-12) and check.limit == 1.0


def test_real_catalog_set_failing_many_checks(catalog):
    # A real thesis set: 450 mAh 1S battery, 25 A ESC, motor 3 with a 30-inch propeller.
    perf = evaluate_build(catalog, battery=1, esc=4, motor=3, propeller=30, rotors=4,
                          options=FORMULA)
    assert [c.name for c in perf.failed_checks] == [
        "esc_motor_current_margin", "hover_esc_current", "hover_battery_current",
        "cannot_hover", "distance_esc_current", "distance_battery_current"]
    assert perf.failed_checks[2].message.endswith("> battery limit 72.0 A (450 mAh × 160 C)")
    thesis = evaluate_build(catalog, battery=1, esc=4, motor=3, propeller=30, rotors=4,
                            options=THESIS)
    assert "cannot_hover" not in [c.name for c in thesis.failed_checks]


def test_first_failed_check_and_ranking_metrics(catalog):
    # The search counts a rejected set under its first failing check; infeasible sets rank
    # with zero metrics and infinite mass and cost (thesis Table 5).
    arrays = evaluate_sets(catalog, np.array([32, 1]), np.array([1, 4]), np.array([37, 3]),
                           np.array([20, 30]), 4, THESIS)
    assert arrays.feasible.tolist() == [True, False]
    assert arrays.first_failed_check().tolist() == [
        -1, CHECK_NAMES.index("esc_motor_current_margin")]
    ranking = arrays.ranking_metrics()
    assert ranking["mass_kg"][1] == np.inf and ranking["cost_usd"][1] == np.inf
    assert ranking["hover_endurance_min"][1] == 0 and ranking["payload_kg"][1] == 0
    assert ranking["mass_kg"][0] == arrays.metrics()["mass_kg"][0]


def test_check_names_are_canonical():
    assert CHECK_NAMES == (
        "esc_motor_current_margin", "battery_esc_voltage", "battery_motor_cells",
        "propeller_motor_size", "hover_speed", "hover_esc_current",
        "hover_battery_current", "full_throttle_speed", "full_throttle_esc_current",
        "full_throttle_battery_current", "cannot_hover", "distance_speed",
        "distance_esc_current", "distance_battery_current")
