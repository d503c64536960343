"""Properties of the design model that hold for every set (docs/design-model.md), checked
on a random batch of real catalog sets and with hypothesis on synthetic components."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from copterlab.catalog import load_catalog
from copterlab.design.evaluate import evaluate_build, evaluate_sets
from copterlab.design.options import DesignOptions

THESIS = DesignOptions(mode="thesis")


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


@pytest.fixture(scope="module")
def batch(catalog):
    rng = np.random.default_rng(11)
    count = 5_000  # random sets of the thesis catalog, both modes (both on the formula)
    ids = [rng.integers(1, len(t) + 1, count) for t in
           (catalog.batteries, catalog.escs, catalog.motors, catalog.propellers)]
    rotors = rng.choice([3, 4, 6], count)
    return (evaluate_sets(catalog, *ids, rotors, THESIS),
            evaluate_sets(catalog, *ids, rotors, DesignOptions(propeller_coefficients="formula")))


def test_default_feasible_is_thesis_feasible_minus_cannot_hover(batch):
    thesis, default = batch
    can = thesis.manoeuvre.lift_ratio > 1
    assert np.array_equal(default.feasible, thesis.feasible & can)


def test_distance_angle_on_grid_below_max_pitch(batch):
    a, _ = batch
    k = a.distance.pitch_rad / 0.01
    assert np.allclose(k, np.round(k), rtol=0, atol=1e-9)
    assert np.all(a.distance.pitch_rad <= a.manoeuvre.max_pitch_rad)
    assert np.all(a.distance.max_distance_m >= 0)
    cannot = ~(a.manoeuvre.lift_ratio > 1)
    assert np.all(a.metrics()["payload_kg"][cannot] == 0)
    assert np.all(a.distance.max_distance_m[cannot] == 0)


def test_distance_checks_implied_by_full_throttle_checks(batch):
    # At θ_Z ≤ θ_max the thrust is ≤ T_max, so speed and currents are ≤ full throttle's.
    a, _ = batch
    can = a.manoeuvre.lift_ratio > 1
    for dist, full in (("distance_speed", "full_throttle_speed"),
                       ("distance_esc_current", "full_throttle_esc_current"),
                       ("distance_battery_current", "full_throttle_battery_current")):
        assert np.all(a.checks[dist][0][can] <= a.checks[full][0][can] * (1 + 1e-12))
        assert np.all(a.checks[dist][2][can] | ~a.checks[full][2][can])


def test_hover_throttle_below_one_iff_it_can_hover(batch):
    # σ_h < 1 exactly when the hover thrust is below the full-throttle thrust.
    a, _ = batch
    can = a.manoeuvre.lift_ratio > 1 + 1e-9
    cannot = a.manoeuvre.lift_ratio < 1 - 1e-9
    assert np.all(a.hover.throttle[can] < 1) and np.all(a.hover.throttle[cannot] > 1)


@settings(max_examples=15, deadline=None)
@given(extra=st.floats(0.0, 3.0), discharge=st.floats(1.0, 200.0))
def test_heavier_battery_lowers_payload_by_the_mass(extra, discharge):
    # Adding Δm_b of battery mass (program model) lowers payload by exactly 1.25·Δm_b and
    # never lengthens hover; the C rating only moves the battery-current checks.
    catalog = _catalog()
    base = evaluate_build(catalog, 32, 1, 37, 20, 4, THESIS)
    frame = catalog.batteries.copy()
    frame.loc[32, "mass_kg"] += extra
    frame.loc[32, "max_discharge_c"] = discharge
    heavier = evaluate_build(dataclasses.replace(catalog, batteries=frame), 32, 1, 37, 20, 4,
                             THESIS)
    if heavier.lift_ratio > 1:
        assert base.payload_kg - heavier.payload_kg == pytest.approx(1.25 * extra, abs=1e-9)
    assert heavier.hover_endurance_min <= base.hover_endurance_min
    names = {c.name for c in heavier.failed_checks}
    assert names <= {"hover_battery_current", "full_throttle_battery_current",
                     "distance_battery_current", "hover_esc_current", "hover_speed",
                     "distance_esc_current", "distance_speed"}


_CATALOG = []


def _catalog():
    if not _CATALOG:
        _CATALOG.append(load_catalog())
    return _CATALOG[0]
