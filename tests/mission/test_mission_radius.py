"""Static delivery radius of the design model and the radius found by simulation."""

import pytest

from copterlab.errors import CopterlabError
from copterlab.mission.plan import MissionSpec
from copterlab.mission.radius import max_radius, static_leg, static_radius


def test_static_legs_are_the_design_distance_search(best_quad):
    # without payload Z_max is the design's 5484.61 m at θ_Z = 0.78 rad (spec: published
    # 5484.84 m, prototype 5484.61 m); rel 1e-9 against evaluate_build
    empty = static_leg(best_quad, best_quad.mass_kg)
    assert empty.max_distance_m == pytest.approx(best_quad.design.max_distance_m, rel=1e-9)
    assert empty.max_distance_m == pytest.approx(5484.61, abs=0.01)
    assert empty.pitch_rad == pytest.approx(0.78, abs=1e-9)
    # V(θ_Z)·t(θ_Z) = Z_max: the speed times the endurance at I_b(θ_Z) (eq 3.18)
    usable_c = best_quad.capacity_mah * 3.6 * 0.8
    assert empty.speed_m_s * usable_c / empty.battery_current_a == pytest.approx(
        empty.max_distance_m, rel=1e-9)


def test_static_radius_formulas(best_quad):
    s = static_radius(best_quad, 1.0)
    zl, ze = s.loaded.max_distance_m, s.empty.max_distance_m
    assert s.both_ways_m == pytest.approx(zl / 2, rel=1e-12)
    assert s.delivery_m == pytest.approx(1 / (1 / zl + 1 / ze), rel=1e-12)
    # figures of the design model for 1 kg (docs/mission.md): Z_max 2671.7 m loaded,
    # 1335.8 m both ways (the thesis's "about 1.4 km"), 1796.5 m loaded out, empty back
    assert zl == pytest.approx(2671.69, abs=0.05)
    assert s.both_ways_m == pytest.approx(1335.84, abs=0.05)
    assert s.delivery_m == pytest.approx(1796.55, abs=0.05)
    with pytest.raises(CopterlabError, match="payload_kg"):
        static_radius(best_quad, -1.0)


def test_radius_by_simulation_brackets_the_verdict(best_quad):
    # coarse bisection (±100 m): the mission at the radius completes, the one at the upper
    # bracket does not; the radius lies below the static delivery estimate (the static model
    # ignores take-off, descent, hold and acceleration) and above 70 % of it
    r = max_radius(best_quad, 1.0, tolerance_m=100.0)
    assert r.completed_result.completed
    assert not r.failed_result.completed
    assert 0 < r.failed_radius_m - r.radius_m <= 100.0
    assert 0.7 * r.static.delivery_m < r.radius_m < r.static.delivery_m
    # measured with ±10 m: 1445 m (the thesis's "about 1.4 km")
    assert r.radius_m == pytest.approx(1445.0, abs=110.0)


def test_radius_search_refuses_waypoints(best_quad):
    with pytest.raises(CopterlabError, match="waypoints"):
        max_radius(best_quad, 1.0, MissionSpec(waypoints_e=((0.0, 100.0),)))


def test_design_range_checked_by_flight(best_quad):
    import dataclasses

    from copterlab.mission.energy import EnergyParameters
    from copterlab.mission.radius import range_by_flight

    # a straight cruise at V(θ_Z) = 6.48 m/s from hover until the minimum charge flies the
    # design's Z_max = 5484.6 m: with the design's ESC (no sag in σ) within 1 % (measured
    # −0.2 %, the acceleration at the start), with the sagging terminal voltage within 3 %
    # (measured −1.5 %: +1.1 % current from R_b·I_b/U_t)
    ideal = range_by_flight(best_quad, 0.0, energy=dataclasses.replace(
        EnergyParameters.from_build(best_quad), esc_at_terminal_voltage=False))
    assert ideal.flown_distance_m == pytest.approx(ideal.static.max_distance_m, rel=0.01)
    assert ideal.mean_current_a == pytest.approx(ideal.static.battery_current_a, rel=0.005)
    sag = range_by_flight(best_quad, 0.0)
    assert sag.flown_distance_m == pytest.approx(sag.static.max_distance_m, rel=0.03)
    assert sag.flown_distance_m < ideal.flown_distance_m
