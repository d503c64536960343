"""Done-when check: hovering the thesis's best quadrotor drains the battery at the rate of the
design model's hover endurance (within 2 %), and the open-circuit voltage falls along the
LiPo charge curve with the loop's own charge."""

import dataclasses

import numpy as np
import pytest

from copterlab.mission.energy import EnergyParameters
from copterlab.mission.plan import hover_plan
from copterlab.mission.simulate import MissionStatus, simulate_mission
from copterlab.physics import battery as phys
from copterlab.units import MAH, WATT_HOUR

HOVER_S = 60.0


@pytest.fixture(scope="module")
def hover(best_quad):
    """60 s hover with the default battery model (the charge curve)."""
    return simulate_mission(best_quad, plan=hover_plan(HOVER_S, altitude_m=10.0))


@pytest.fixture(scope="module")
def constant(best_quad):
    """The thesis's battery: constant U_b."""
    return EnergyParameters.from_build(best_quad, voltage_curve=False)


def test_hover_drain_rate_matches_design_endurance(best_quad, constant):
    # mean battery current over 60 s of simulated hover vs the design hover current
    # I_b = 8.2514 A (t_hover = 21.52 min, spec table 21.5 min): within 2 % (issue 6);
    # measured +0.80 %, the terminal-voltage sag R_b·I_b/U_b that the design model ignores
    # (constant U_b as the design: a full pack on the charge curve draws less, below)
    r = simulate_mission(best_quad, plan=hover_plan(HOVER_S, altitude_m=10.0), energy=constant)
    assert r.completed
    mean_current = r.charge_total_mah * MAH / HOVER_S
    assert mean_current == pytest.approx(best_quad.hover_current_a, rel=0.02)
    usable = best_quad.capacity_mah * MAH * (1 - best_quad.options.min_charge_fraction)
    endurance_s = usable / mean_current
    assert endurance_s == pytest.approx(best_quad.hover_endurance_s, rel=0.02)
    assert best_quad.hover_endurance_s / 60 == pytest.approx(21.5, abs=0.05)


def test_hover_drain_without_sag_is_the_design_rate(best_quad, constant):
    # with the design model's ESC (σ = U_e0/U_b) the loop reproduces I_b to 0.1 %: the
    # rotors settle at the design hover speed (the remaining error is the start transient)
    e = dataclasses.replace(constant, esc_at_terminal_voltage=False)
    r = simulate_mission(best_quad, plan=hover_plan(HOVER_S), energy=e)
    mean_current = r.charge_total_mah * MAH / HOVER_S
    assert mean_current == pytest.approx(best_quad.hover_current_a, rel=1e-3)


def test_hover_holds_position_and_voltage(best_quad, hover):
    # steady hover: the rotors sit at the design hover speed (rel 1e-4), no tracking error
    # beyond 1 mm, terminal voltage U_oc − I_b·R_b (eq 3.17) with the hover current
    w_h = best_quad.vehicle.hover_rotor_speed_rad_s
    assert hover.voltage_curve
    assert hover.mean_rotor_speed_rad_s[-1] == pytest.approx(w_h, rel=1e-4)
    assert hover.max_tracking_error_m < 1e-3
    u = hover.open_circuit_series_v[-1] - (hover.battery_current_a[-1]
                                           * best_quad.battery_resistance_ohm)
    assert hover.terminal_voltage_v[-1] == pytest.approx(u, rel=1e-6)


def test_hover_voltage_falls_along_the_charge_curve(best_quad, hover):
    # the open-circuit voltage is the curve (4 cells, 4.2 V full, mean 14.8 V over SoC in
    # [0.2, 1]) at the loop's own charge: U_t + R_b·I_b = U_oc(1 − Q/C_b) in every sample,
    # so the terminal voltage falls from start to end by the curve's drop
    # U_oc(SoC_end) − U_oc(SoC_start) less the sag change R_b·ΔI_b (rel 1e-9)
    cells = phys.lipo_series_cells(best_quad.battery_voltage_v)
    k = phys.lipo_curve_stretch(best_quad.battery_voltage_v,
                                best_quad.options.min_charge_fraction)
    assert cells == 4
    soc = 1.0 - hover.charge_used_mah / best_quad.capacity_mah
    u_oc = phys.open_circuit_voltage(soc, cells, k)
    r_b = best_quad.battery_resistance_ohm
    i_b, u_t = hover.battery_current_a, hover.terminal_voltage_v
    np.testing.assert_allclose(u_t + r_b * i_b, u_oc, rtol=1e-9)
    np.testing.assert_allclose(hover.open_circuit_series_v, u_oc, rtol=1e-12)
    assert u_oc[0] == pytest.approx(4 * 4.2, rel=1e-15)  # a full pack at the start
    curve_drop = u_oc[-1] - u_oc[0]
    assert u_t[-1] - u_t[0] == pytest.approx(curve_drop - r_b * (i_b[-1] - i_b[0]), rel=1e-9)
    # the fall is the charge curve's, not the current's: 0.237 V in 60 s, the sag change
    # (the current rises as the voltage falls) adds < 2 % to it
    assert curve_drop < -0.2
    assert 0.0 < r_b * (i_b[-1] - i_b[0]) < 0.02 * -curve_drop
    # energy at the terminals = ∫U_t·I_b dt of the loop's series (100 Hz trapezoid of the
    # 1 kHz loop's trapezoid: rel 1e-8)
    e_series = np.trapezoid(u_t * i_b, hover.time_s) / WATT_HOUR
    assert hover.energy_total_wh == pytest.approx(e_series, rel=1e-8)


def test_full_discharge_on_the_curve_is_the_design_energy_and_endurance(best_quad):
    # hover until the minimum charge with the design's ESC (σ = U_e0/U_oc). The curve's mean
    # over the usable charge is U_b, so:
    # (1) without internal resistance the terminal energy is ∫U_oc dQ over the charge drawn,
    #     the closed form C_b·∫U_oc dSoC = U_b·(1 − BMCF)·C_b (rel 1e-6);
    # (2) the hover endurance is the design's (constant power P = U·(I_b − I_other): the time
    #     is ∫U dQ/P; measured −0.04 % with I_other, rel 1e-3), although a full pack draws
    #     12 % less current than the design and an empty one 10 % more.
    plan = hover_plan(2000.0, altitude_m=10.0)
    base = EnergyParameters.from_build(best_quad, esc_at_terminal_voltage=False)
    assert base.voltage_curve
    cells, k = base.curve_constants
    ideal = simulate_mission(best_quad, plan=plan,
                             energy=dataclasses.replace(base, battery_resistance_ohm=0.0))
    assert ideal.status is MissionStatus.BATTERY_MIN_CHARGE
    soc_end = float(ideal.state_of_charge[-1])
    mean_cell = phys.lipo_rest_mean_cell_voltage(soc_end)  # exact mean over [SoC_end, 1]
    exact = cells * (4.2 - k * (4.2 - mean_cell)) * (1.0 - soc_end) * base.capacity_c
    assert ideal.energy_total_wh == pytest.approx(exact / WATT_HOUR, rel=1e-6)
    nominal = base.battery_voltage_v * ideal.charge_total_mah * MAH
    assert ideal.energy_total_wh == pytest.approx(nominal / WATT_HOUR, rel=1e-4)
    r = simulate_mission(best_quad, plan=plan, energy=base)
    assert r.status is MissionStatus.BATTERY_MIN_CHARGE
    assert r.time_to_min_charge_s == pytest.approx(best_quad.hover_endurance_s, rel=1e-3)
    assert r.battery_current_a[0] < 0.9 * best_quad.hover_current_a
    assert r.battery_current_a[-1] > 1.05 * best_quad.hover_current_a
