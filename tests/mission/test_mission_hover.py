"""Done-when check: hovering the thesis's best quadrotor drains the battery at the rate of the
design model's hover endurance (within 2 %)."""

import dataclasses

import pytest

from copterlab.mission.energy import EnergyParameters
from copterlab.mission.plan import hover_plan
from copterlab.mission.simulate import simulate_mission
from copterlab.units import MAH

HOVER_S = 60.0


@pytest.fixture(scope="module")
def hover(best_quad):
    return simulate_mission(best_quad, plan=hover_plan(HOVER_S, altitude_m=10.0))


def test_hover_drain_rate_matches_design_endurance(best_quad, hover):
    # mean battery current over 60 s of simulated hover vs the design hover current
    # I_b = 8.2514 A (t_hover = 21.52 min, spec table 21.5 min): within 2 % (issue 6);
    # measured +0.80 %, the terminal-voltage sag R_b·I_b/U_b that the design model ignores
    assert hover.completed
    mean_current = hover.charge_total_mah * MAH / HOVER_S
    assert mean_current == pytest.approx(best_quad.hover_current_a, rel=0.02)
    usable = best_quad.capacity_mah * MAH * (1 - best_quad.options.min_charge_fraction)
    endurance_s = usable / mean_current
    assert endurance_s == pytest.approx(best_quad.hover_endurance_s, rel=0.02)
    assert best_quad.hover_endurance_s / 60 == pytest.approx(21.5, abs=0.05)


def test_hover_drain_without_sag_is_the_design_rate(best_quad):
    # with the design model's ESC (σ = U_e0/U_b) the loop reproduces I_b to 0.1 %: the
    # rotors settle at the design hover speed (the remaining error is the start transient)
    e = dataclasses.replace(EnergyParameters.from_build(best_quad), esc_at_terminal_voltage=False)
    r = simulate_mission(best_quad, plan=hover_plan(HOVER_S), energy=e)
    mean_current = r.charge_total_mah * MAH / HOVER_S
    assert mean_current == pytest.approx(best_quad.hover_current_a, rel=1e-3)


def test_hover_holds_position_and_voltage(best_quad, hover):
    # steady hover: the rotors sit at the design hover speed (rel 1e-4), no tracking error
    # beyond 1 mm, terminal voltage U_b − I_b·R_b (eq 3.17) with the hover current
    w_h = best_quad.vehicle.hover_rotor_speed_rad_s
    assert hover.mean_rotor_speed_rad_s[-1] == pytest.approx(w_h, rel=1e-4)
    assert hover.max_tracking_error_m < 1e-3
    u = best_quad.battery_voltage_v - hover.battery_current_a[-1] * best_quad.battery_resistance_ohm
    assert hover.terminal_voltage_v[-1] == pytest.approx(u, rel=1e-6)
    # energy at the terminals = ∫U_t·I_b dt ≈ U_t·Q for a steady voltage (rel 1e-3)
    assert hover.energy_total_wh == pytest.approx(
        hover.min_voltage_v * hover.charge_total_mah / 1000.0, rel=1e-3)
