"""The motor/ESC/battery chain in the loop against the design model (eqs 3.12-3.18)."""

import dataclasses

import numpy as np
import pytest

from copterlab.mission.energy import EnergyParameters, battery_state
from copterlab.units import RPM


@pytest.fixture(scope="module")
def energy(best_quad):
    return EnergyParameters.from_build(best_quad)


def test_without_sag_the_chain_is_the_design_hover_chain(best_quad, energy):
    # σ = U_e0/U_b (the design model's ESC): the battery current at the hover speed is the
    # design's hover current I_b = 8.2514 A, identical equations, rel 1e-12
    # and the design's constant U_b (no charge curve)
    e = dataclasses.replace(energy, esc_at_terminal_voltage=False, voltage_curve=False)
    w = best_quad.design.hover_speed_rpm * RPM
    st = battery_state(e, [w] * 4)
    assert st["battery_current_a"] == pytest.approx(best_quad.hover_current_a, rel=1e-12)
    assert st["open_circuit_voltage_v"] == best_quad.battery_voltage_v
    assert best_quad.hover_current_a == pytest.approx(8.2514, abs=1e-4)


@pytest.mark.parametrize("curve, charge_fraction", [(False, 0.0), (True, 0.0), (True, 0.5)])
def test_with_sag_the_esc_power_is_conserved(best_quad, energy, curve, charge_fraction):
    # power balance: U_t·(I_b − I_other) = Σ U_e0·I_m = U_b·(I_b,design − I_other) with the
    # nominal U_b of the design, and U_t = U_oc − I_b·R_b (eq 3.17) with the open-circuit
    # voltage at the charge drawn (U_b constant; on the curve 4 × 4.2 V full); rel 1e-9
    e = dataclasses.replace(energy, voltage_curve=curve)
    q = charge_fraction * e.usable_charge_c
    w = best_quad.design.hover_speed_rpm * RPM
    st = battery_state(e, [w] * 4, charge_used_c=q)
    i_other = energy.other_current_a
    u_b = energy.battery_voltage_v
    u_oc = st["open_circuit_voltage_v"]
    assert u_oc == (e.open_circuit_voltage_at(q) if curve else u_b)
    if curve and q == 0.0:
        assert u_oc == pytest.approx(4 * 4.2, rel=1e-15)
    lhs = st["terminal_voltage_v"] * (st["battery_current_a"] - i_other)
    rhs = u_b * (best_quad.hover_current_a - i_other)
    assert lhs == pytest.approx(rhs, rel=1e-9)
    assert st["terminal_voltage_v"] == pytest.approx(
        u_oc - st["battery_current_a"] * energy.battery_resistance_ohm, rel=1e-12)
    if not curve:  # sag raises the current by about R_b·I_b/U_b ≈ 0.9 %
        assert 1.0 < st["battery_current_a"] / best_quad.hover_current_a < 1.02


def test_shaft_power_is_torque_times_speed(best_quad, energy):
    # Σ M·ω with M = c_M·ω² (the flight model's rotor torque), rel 1e-12
    w = np.array([700.0, 800.0, 900.0, 1000.0])
    st = battery_state(energy, w)
    assert st["shaft_power_w"] == pytest.approx(
        float(np.sum(best_quad.vehicle.torque_coefficient_nm_s2 * w**3)), rel=1e-12)


def test_available_speed_falls_with_the_voltage(best_quad, energy):
    # at rest (I_b = I_other + no-load currents) the available speed is the full-throttle
    # speed at a voltage just below U_b; a larger load sags the voltage and lowers it
    # (with the constant U_b); on the charge curve the available speed falls with the charge
    const = dataclasses.replace(energy, voltage_curve=False)
    low = battery_state(const, [100.0] * 4)
    high = battery_state(const, [1500.0] * 4)
    assert high["terminal_voltage_v"] < low["terminal_voltage_v"] < energy.battery_voltage_v
    assert high["available_speed_rad_s"] < low["available_speed_rad_s"]
    assert low["available_speed_rad_s"] < best_quad.full_throttle_speed_rad_s
    full = battery_state(energy, [800.0] * 4)
    empty = battery_state(energy, [800.0] * 4, charge_used_c=energy.usable_charge_c)
    assert empty["open_circuit_voltage_v"] < energy.battery_voltage_v < full[
        "open_circuit_voltage_v"]
    assert empty["terminal_voltage_v"] < full["terminal_voltage_v"]
    assert empty["available_speed_rad_s"] < full["available_speed_rad_s"]


def test_stopped_rotors_draw_the_no_load_chain(energy):
    # ω = 0: I_m = I_m0, U_e0 = (R_m + R_e)·I_m0 (eqs 3.12-3.13); I_b = n·σ·I_m0 + I_other
    st = battery_state(energy, [0.0] * 4)
    im0 = energy.no_load_current_a
    ue0 = (energy.motor_resistance_ohm + energy.esc_resistance_ohm) * im0
    expected = 4 * ue0 / st["terminal_voltage_v"] * im0 + energy.other_current_a
    assert st["battery_current_a"] == pytest.approx(expected, rel=1e-9)
    assert st["shaft_power_w"] == 0.0
    # negative speeds count as stopped (no NaN, no negative power)
    neg = battery_state(energy, [-50.0] * 4)
    assert neg["battery_current_a"] == pytest.approx(st["battery_current_a"], rel=1e-12)


def test_sagged_full_throttle(best_quad, energy):
    from copterlab.mission.energy import sagged_full_throttle

    s = sagged_full_throttle(energy, 4)
    # self-consistent: U_t = U_b − I_b·R_b (eq 3.17) at the full-throttle current, rel 1e-9
    assert s.terminal_voltage_v == pytest.approx(
        energy.battery_voltage_v - s.battery_current_a * energy.battery_resistance_ohm, rel=1e-9)
    # without internal resistance it is the design's full throttle: payload 4.798 kg (spec
    # table), rel 1e-9
    ideal = sagged_full_throttle(dataclasses.replace(energy, battery_resistance_ohm=0.0), 4)
    g = best_quad.options.gravity_m_s2
    assert ideal.payload_kg(4, best_quad.mass_kg, g) == pytest.approx(
        best_quad.design.payload_kg, rel=1e-9)
    # with R_b = 16 mΩ at ≈ 107 A the voltage sags ≈ 1.7 V and the payload drops to ≈ 3.74 kg
    assert s.payload_kg(4, best_quad.mass_kg, g) == pytest.approx(3.74, abs=0.01)
    assert s.speed_rad_s < best_quad.full_throttle_speed_rad_s


def test_curve_is_the_default_except_in_thesis_mode(catalog, best_quad, energy):
    from copterlab.design.options import DesignOptions
    from copterlab.mission.vehicle_from_build import vehicle_from_build

    assert energy.voltage_curve and energy.curve_constants[0] == 4
    thesis = vehicle_from_build(catalog, 32, 1, 37, 20, 4, DesignOptions(mode="thesis"))
    e = EnergyParameters.from_build(thesis)
    assert not e.voltage_curve
    assert e.open_circuit_voltage_at(1000.0) == thesis.battery_voltage_v
    assert EnergyParameters.from_build(thesis, voltage_curve=True).voltage_curve


def test_a_nominal_voltage_without_a_falling_curve_is_refused(energy):
    from copterlab.errors import CopterlabError

    # 8.5 V: 2 cells of 4.25 V nominal, above the 4.2 V of a full cell
    bad = dataclasses.replace(energy, battery_voltage_v=8.5)
    with pytest.raises(CopterlabError, match=r"battery voltage 8.5 V: no LiPo charge curve"):
        bad.vector()
    assert dataclasses.replace(bad, voltage_curve=False).vector()[0] > 0.0


def test_a_pack_without_a_curve_flies_the_constant_voltage(best_quad):
    # a 1S pack listed at 4.35 V (thesis catalog): no 4.2 V-full curve has that mean, so
    # from_build keeps U_b constant (and says so in voltage_curve); asked for, it is refused
    from copterlab.errors import CopterlabError
    from copterlab.mission.energy import has_lipo_curve

    assert not has_lipo_curve(4.35, 0.2) and has_lipo_curve(3.8, 0.2)
    hv = dataclasses.replace(best_quad, battery_voltage_v=4.35)
    assert not EnergyParameters.from_build(hv).voltage_curve
    with pytest.raises(CopterlabError, match="no LiPo charge curve"):
        EnergyParameters.from_build(hv, voltage_curve=True).vector()
