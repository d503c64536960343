"""Delivery missions of the thesis's best quadrotor: inside and beyond the range, payload
release, wind, and the steady cruise against eq 3.33."""

import math
import re

import numpy as np
import pytest

from copterlab.errors import CopterlabError
from copterlab.mission.energy import EnergyParameters
from copterlab.mission.plan import MissionSpec, plan_mission
from copterlab.mission.radius import steady_tilt
from copterlab.mission.simulate import MissionStatus, simulate_mission
from copterlab.units import MAH


def _phase(result, name):
    return {p.name: p for p in result.plan.phases}[name]


def _phase_energy_wh(result, name):
    return {p["name"]: p for p in result.phase_summary()}[name]["energy_wh"]


@pytest.fixture(scope="module")
def inside(best_quad):
    """1 kg to 600 m: well inside the simulated radius of ≈ 1.44 km."""
    return simulate_mission(best_quad, MissionSpec(distance_m=600.0, payload_kg=1.0))


@pytest.fixture(scope="module")
def beyond(best_quad):
    """1 kg to 2.5 km: beyond even the static estimate (1.8 km delivery, 1.34 km both ways)."""
    return simulate_mission(best_quad, MissionSpec(distance_m=2500.0, payload_kg=1.0))


def test_mission_inside_the_range_completes_with_its_reserve(best_quad, inside):
    assert inside.completed, inside.reason
    assert inside.status is MissionStatus.COMPLETED
    assert inside.reason.startswith("landed at home")
    # reserve = 1 − used/usable, usable = (1 − BMCF)·C_b = 0.8 × 3700 mAh (eq 3.18)
    usable_mah = 0.8 * best_quad.capacity_mah
    assert inside.reserve_fraction == pytest.approx(
        1.0 - inside.charge_total_mah / usable_mah, rel=1e-12)
    assert inside.charge_used_mah[-1] == pytest.approx(inside.charge_total_mah, rel=1e-12)
    assert 0.3 < inside.reserve_fraction < 0.7  # measured 0.485
    # back on the spot within the landing tolerance (1 m)
    assert np.linalg.norm(inside.exit_position_e) < 1.0
    assert inside.time_to_min_charge_s is None
    # predicted: flight time + remaining usable charge / design hover current (empty)
    left_c = (usable_mah - inside.charge_total_mah) * MAH
    assert inside.predicted_time_to_min_charge_s == pytest.approx(
        inside.flight_time_s + left_c / best_quad.hover_current_a, rel=1e-12)
    # the charge is the integral of the current (trapezoid at 100 Hz vs 1 kHz: rel 1e-3)
    q = np.trapezoid(inside.battery_current_a, inside.time_s) / MAH
    assert q == pytest.approx(inside.charge_total_mah, rel=1e-3)
    # tracking stays within ~1 m (the accelerations of the cruise legs)
    assert inside.max_tracking_error_m < 2.0
    assert inside.min_voltage_v < best_quad.battery_voltage_v
    # the phases partition the flight: their charges add up to the total, up to the < 10 ms
    # between the plan's end and the last position-loop instant (rel 1e-4)
    phases = inside.phase_summary()
    assert [p["name"] for p in phases][0] == "takeoff"
    assert sum(p["charge_mah"] for p in phases) == pytest.approx(inside.charge_total_mah,
                                                                rel=1e-4)
    df = inside.to_dataframe()
    assert len(df) == len(inside.time_s) and "terminal_voltage_v" in df.columns


def test_mission_beyond_the_range_stops_with_reason_time_and_place(best_quad, beyond):
    assert not beyond.completed
    assert beyond.status is MissionStatus.BATTERY_MIN_CHARGE
    # the charge used is the usable charge to within one plant step's charge (I_b·1 ms)
    usable_mah = 0.8 * best_quad.capacity_mah
    assert beyond.charge_total_mah == pytest.approx(usable_mah, abs=60.0 * 1e-3 / MAH)
    assert beyond.reserve_fraction == 0.0
    m = re.fullmatch(r"battery reached minimum charge at ([0-9.]+) s, ([0-9]+) m from home "
                     r"\((\w+)\)", beyond.reason)
    assert m, beyond.reason
    assert float(m.group(1)) == pytest.approx(beyond.flight_time_s, abs=0.05)
    assert float(m.group(2)) == pytest.approx(beyond.distance_from_home_m, abs=0.5)
    assert beyond.distance_from_home_m == pytest.approx(
        math.hypot(*beyond.exit_position_e[:2]), rel=1e-12)
    assert beyond.time_to_min_charge_s == beyond.flight_time_s
    assert beyond.predicted_time_to_min_charge_s == beyond.flight_time_s
    assert beyond.phase == "cruise_out"  # 2.5 km loaded: the battery is empty on the way out
    assert beyond.flight_time_s < beyond.plan.duration_s


def test_payload_release_is_a_mass_step_the_controller_absorbs(best_quad, inside):
    t = inside.time_s
    rel = inside.plan.release_time_s
    before = inside.mass_kg[t < rel - 0.02]
    after = inside.mass_kg[t > rel + 0.02]
    assert np.all(before == pytest.approx(best_quad.mass_kg + 1.0, rel=1e-12))
    assert np.all(after == pytest.approx(best_quad.mass_kg, rel=1e-12))
    # altitude error from the release to the end of the hold: bounded by 0.3 m (the 56 %
    # mass step at 3 m height; measured 0.16 m), and the hover-thrust estimate converges to
    # the empty mass (rel 1 %) before the climb
    assert inside.release_max_altitude_error_m < 0.3
    hold = _phase(inside, "hold")
    end = (t > hold.end_s - 0.5) & (t < hold.end_s)
    assert inside.mass_estimate_kg[end].mean() == pytest.approx(best_quad.mass_kg, rel=0.01)


def test_steady_cruise_matches_the_design_speed_at_its_tilt(best_quad, inside):
    # mid cruise: the ground speed is the planned range-optimal V(θ_Z) and the tilt is the
    # steady tilt of eq 3.33 at that speed (same drag model in flight): within 0.05°
    t = inside.time_s
    p = _phase(inside, "cruise_out")
    span = p.end_s - p.start_s
    mid = (t > p.start_s + 0.4 * span) & (t < p.start_s + 0.6 * span)
    speed = np.linalg.norm(inside.velocity_e[mid, :2], axis=1).mean()
    assert speed == pytest.approx(inside.plan.cruise_speed_out_m_s, rel=1e-4)
    expected = steady_tilt(best_quad, best_quad.mass_kg + 1.0, speed)
    assert math.degrees(inside.tilt_rad[mid].mean()) == pytest.approx(math.degrees(expected),
                                                                      abs=0.05)
    # the design's range-optimal pitch with 1 kg is θ_Z = 0.69 rad (design model)
    assert expected == pytest.approx(0.69, abs=1e-3)


def test_headwind_costs_energy_on_the_upwind_leg(best_quad):
    # same ground speed (5 m/s), destination due north; wind towards south (−y) is a
    # headwind out and a tailwind back. The drag grows with the air speed, so the upwind
    # leg needs more energy and the downwind leg less than in still air.
    base = dict(distance_m=300.0, payload_kg=1.0, cruise_speed_m_s=5.0)
    calm = simulate_mission(best_quad, MissionSpec(**base))
    windy = simulate_mission(best_quad, MissionSpec(**base, wind_e=(0.0, -3.0, 0.0)))
    assert calm.completed and windy.completed
    assert _phase_energy_wh(windy, "cruise_out") > 1.1 * _phase_energy_wh(calm, "cruise_out")
    assert _phase_energy_wh(windy, "cruise_back") < _phase_energy_wh(calm, "cruise_back")
    assert windy.plan.cruise_speed_out_m_s == 5.0


def test_waypoint_mission_returns_along_the_reversed_path(best_quad):
    spec = MissionSpec(waypoints_e=((0.0, 150.0), (150.0, 150.0)), payload_kg=0.5,
                       cruise_speed_m_s=6.0)
    r = simulate_mission(best_quad, spec)
    assert r.completed, r.reason
    assert spec.path_length_m == pytest.approx(300.0)
    # the path visits the corner (0, 150) twice, at cruise altitude
    d = np.linalg.norm(r.position_e[:, :2] - np.array([0.0, 150.0]), axis=1)
    assert d.min() < 0.5


def test_plan_phases_in_order_and_release_inside_the_hold():
    spec = MissionSpec(distance_m=500.0, payload_kg=1.0)
    plan = plan_mission(spec, 8.0, 6.0)
    names = [p.name for p in plan.phases]
    assert names == ["takeoff", "cruise_out", "descent", "hold", "climb", "cruise_back",
                     "landing", "settle"]
    hold = plan.phases[3]
    assert hold.start_s < plan.release_time_s < hold.end_s
    end = plan.trajectory.sample(plan.trajectory.end_time_s)
    assert np.allclose(end.position_e, 0.0, atol=1e-9)
    # the destination at bearing 0 is due north (ENU: +y)
    mid = plan.trajectory.sample(hold.start_s)
    assert mid.position_e == pytest.approx([0.0, 500.0, spec.release_altitude_m], abs=1e-6)
    # bearing 90° is due east (+x)
    east = plan_mission(MissionSpec(distance_m=500.0, bearing_deg=90.0), 8.0)
    p = east.trajectory.sample(east.phases[3].start_s).position_e
    assert p == pytest.approx([500.0, 0.0, spec.release_altitude_m], abs=1e-6)
    # speed profile: the cruise speed is reached and never exceeded
    t = np.linspace(0, plan.duration_s, 20001)
    v = np.linalg.norm(plan.trajectory.sample(t).velocity_e[:, :2], axis=1)
    assert v.max() == pytest.approx(8.0, rel=1e-6)


@pytest.mark.parametrize("field, value, message", [
    ("distance_m", -1.0, "distance_m must be a finite number > 0"),
    ("payload_kg", -0.5, "payload_kg must be >= 0"),
    ("release_altitude_m", 100.0, "release_altitude_m must not exceed"),
    ("wind_e", (1.0, 2.0), "wind_e must be three"),
    ("cruise_speed_m_s", 0.0, "cruise_speed_m_s must be > 0"),
])
def test_bad_mission_spec(field, value, message):
    with pytest.raises(CopterlabError, match=message):
        MissionSpec(**{field: value})


def test_payload_above_the_sagged_lift_cannot_take_off(best_quad):
    # 4.5 kg is below the design's 4.80 kg maximum payload but above the 3.74 kg that full
    # throttle lifts once the battery sags (energy.sagged_full_throttle, at the nominal U_b):
    # no take-off with the constant U_b (a full pack on the charge curve, 16.8 V, lifts it)
    e = EnergyParameters.from_build(best_quad, voltage_curve=False)
    r = simulate_mission(best_quad, MissionSpec(distance_m=200.0, payload_kg=4.5), energy=e)
    assert r.status is MissionStatus.CRASHED_GROUND
    assert r.phase == "takeoff"
    assert "voltage sag" in r.reason
    assert r.min_voltage_v < best_quad.battery_voltage_v - 1.0
