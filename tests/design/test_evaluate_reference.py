"""One-build evaluation against the two published quadrotor rows of the thesis
(propulsion spec, "Reference values"), thesis mode, at the published rounding:
hover endurance ±0.05 min, efficiency ±0.05 points, thrust ±0.01 N, payload ±0.005 kg,
pitch equal after rounding to 0.01 rad (the published degrees are that rounded angle),
speed ±0.05 m/s, mass ±0.0005 kg, cost ±0.2 USD (appendix B prints the costs of motors
27-50 to one decimal, so costs come out ~0.1 USD above the table). Distance: printed to
0.01 m, but thesis mode is 0.127 m and 0.052 m above the two published values (2.3e-5 and
6.8e-6 relative, an offset not explained by ρ, the θ grid or the printed coefficients;
docs/design-model.md), so ±0.15 m against the table, and ±0.005 m against the figures
docs/design-model.md gives for copterlab (5484.97 m, 7579.99 m) so that a change shows.
"""

import math

import pytest

from copterlab.catalog import load_catalog
from copterlab.design.evaluate import (
    METRIC_NAMES,
    build_parameters,
    evaluate_build,
    operating_point,
)
from copterlab.design.options import DesignOptions
from copterlab.units import RPM

REFERENCE = {
    # (battery, esc, motor, propeller): t_hover [min], η [%], T_max [N], m_load [kg],
    # θ_max [deg], V_max [m/s], Z_max [m], m [kg], cost [USD]
    (32, 1, 37, 20): (21.5, 77.92, 13.68, 4.798, 81.93, 23.51, 5484.84, 0.781, 199.48),
    (32, 6, 41, 3): (17.24, 69.46, 5.47, 1.778, 78.49, 33.74, 7579.94, 0.4525, 153.09),
}
# Z_max of thesis mode as docs/design-model.md prints it ("Reference figures") [m]
DOCUMENTED_DISTANCE = {(32, 1, 37, 20): 5484.97, (32, 6, 41, 3): 7579.99}


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


@pytest.mark.parametrize("build", list(REFERENCE))
def test_published_row(catalog, build):
    t, eta, thrust, payload, pitch_deg, speed, distance, mass, cost = REFERENCE[build]
    perf = evaluate_build(catalog, *build, rotors=4, options=DesignOptions(mode="thesis"))
    assert perf.feasible and perf.failed_checks == ()
    assert perf.hover_endurance_min == pytest.approx(t, abs=0.05)
    assert 100 * perf.efficiency == pytest.approx(eta, abs=0.05)
    assert perf.max_thrust_per_rotor_n == pytest.approx(thrust, abs=0.01)
    assert perf.payload_kg == pytest.approx(payload, abs=0.005)
    assert round(perf.max_pitch_rad, 2) == round(math.radians(pitch_deg), 2)
    assert perf.max_speed_m_s == pytest.approx(speed, abs=0.05)
    assert perf.max_distance_m == pytest.approx(distance, abs=0.15)
    assert perf.max_distance_m == pytest.approx(DOCUMENTED_DISTANCE[build], abs=0.005)
    assert perf.mass_kg == pytest.approx(mass, abs=0.0005)
    assert perf.cost_usd == pytest.approx(cost, abs=0.2)


@pytest.mark.parametrize("build", list(REFERENCE))
def test_default_mode_gives_the_same_numbers(catalog, build):
    # Both published sets can hover, so default mode (pinned to the thesis formula) rejects
    # nothing (semantics, step 5);
    # its exact K_T = K_E (vs the program's 9.55·K_E[V/rpm], 7.37e-5 larger) moves every
    # metric by less than 2e-4 relative, inside the published rounding.
    thesis = evaluate_build(catalog, *build, rotors=4, options=DesignOptions(mode="thesis"))
    default = evaluate_build(catalog, *build, rotors=4,
                             options=DesignOptions(propeller_coefficients="formula"))
    assert default.feasible
    assert default.metrics_dict() == pytest.approx(thesis.metrics_dict(), rel=2e-4)


def test_payload_and_max_pitch_need_exactly_full_throttle(catalog):
    # Independent route (closed form of eqs 3.26-3.27): carrying the maximum payload in
    # hover, or hovering level-flight at θ_max, needs exactly T_max per rotor, so the hover
    # chain (eq 3.5 inverted, eqs 3.12-3.14) must come out at throttle σ = 1 — the root that
    # the full-throttle quadratic (physics.powertrain) found by another route (1e-9).
    options = DesignOptions(mode="thesis")
    perf = evaluate_build(catalog, 32, 1, 37, 20, 4, options)
    params = build_parameters(catalog, 32, 1, 37, 20, 4, options)
    g = options.gravity_m_s2
    loaded = operating_point(params, (perf.mass_kg + perf.payload_kg) * g / 4, options)
    tilted = operating_point(params, perf.mass_kg * g / (4 * math.cos(perf.max_pitch_rad)),
                             options)
    assert float(loaded.throttle) == pytest.approx(1.0, rel=1e-9)
    assert float(tilted.throttle) == pytest.approx(1.0, rel=1e-9)
    assert float(loaded.speed_rad_s) / RPM == pytest.approx(perf.full_throttle_speed_rpm,
                                                            rel=1e-9)
    # the distance-optimal angle lies on the 0.01 rad grid below θ_max
    k = perf.max_distance_pitch_rad / 0.01
    assert k == pytest.approx(round(k), abs=1e-9)
    assert perf.max_distance_pitch_rad <= perf.max_pitch_rad
    # hover endurance, eq 3.18 with the battery's 3700 mAh and BMCF 0.2: 1 mAh = 3.6 C, so
    # t [min] = 3.6·3700·0.8/(60·I_b)
    assert perf.hover_endurance_min == pytest.approx(
        3.6 * 3700 * 0.8 / (60 * perf.hover_current_a), rel=1e-12)


def test_json_shape(catalog):
    # The JSON shape of the issue: set, feasible, failed_checks, metrics.
    d = evaluate_build(catalog, 32, 1, 37, 20, 4).to_dict()
    assert d["set"] == {"rotors": 4, "battery": 32, "esc": 1, "motor": 37, "propeller": 20}
    assert d["feasible"] is True and d["failed_checks"] == []
    assert set(METRIC_NAMES) <= set(d["metrics"])
    for key in ("hover_endurance_min", "hover_speed_rpm", "hover_current_a", "hover_throttle",
                "efficiency", "max_thrust_per_rotor_n", "payload_kg", "max_pitch_rad",
                "max_speed_m_s", "max_distance_m", "mass_kg", "cost_usd"):
        assert math.isfinite(d["metrics"][key])
    assert 0 < d["metrics"]["efficiency"] < 1  # a fraction, not percent
