"""A build whose propeller has a measured C_T(ω), C_M(ω) table flies and drains its battery
by that table.

The catalog is a copy of the thesis catalog with a ``measured_propellers.csv`` for
propeller 20 (6 × 4.5 in, the thesis's best quadrotor's): the thesis formula's C_T, C_M
times a factor that rises with speed (C_T 0.80 → 1.10, C_M 0.90 → 1.25 between 2,000 and
20,000 rpm: the low-Reynolds-number shape of the UIUC and thrust-stand data), written and
read back through the catalog's own file format. References: the measured package's
operating-point functions (``copterlab.measured.operating``,
``measured_propeller.speed_for_thrust``; since they share the table root of
``physics.coefficient_table`` they check the wiring, while the defining equations
T = C_T(ω)·ρ·n²·D⁴ and eqs 3.12-3.16 check the physics).
"""

import dataclasses
import math
import shutil

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from copterlab.catalog import load_catalog, thesis_catalog_dir
from copterlab.cli import app
from copterlab.design.options import DesignOptions
from copterlab.measured.measured_propeller import (
    MEASURED_FILE,
    MeasuredPropeller,
    formula_propeller,
    speed_for_thrust,
    write_measured_propellers,
)
from copterlab.measured.operating import MotorConstants, operating_at_speed, speed_at_esc_voltage
from copterlab.mission.energy import EnergyParameters, battery_state, sagged_full_throttle
from copterlab.mission.plan import hover_plan
from copterlab.mission.simulate import simulate_mission
from copterlab.mission.vehicle_from_build import vehicle_from_build
from copterlab.units import MAH, RPM

BUILD = (32, 1, 37, 20)
NAME = "thesis 6x4.5 measured"


@pytest.fixture(scope="module")
def measured_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("measured_catalog") / "cat"
    shutil.copytree(thesis_catalog_dir(), out, ignore=shutil.ignore_patterns("__*"))
    props = pd.read_csv(out / "propellers.csv")
    props["name"] = ""
    props.loc[props["id"] == 20, "name"] = NAME
    props.to_csv(out / "propellers.csv", index=False)
    row = props.set_index("id").loc[20]
    base = formula_propeller(float(row.diameter_m), float(row.pitch_m), int(row.blades))
    speeds = np.linspace(2000.0, 20000.0, 10) * RPM
    s = (speeds - speeds[0]) / (speeds[-1] - speeds[0])
    m = MeasuredPropeller(NAME, float(row.diameter_m), float(row.pitch_m), int(row.blades),
                          speeds, base.thrust_coeff * (0.80 + 0.30 * s),
                          base.torque_coeff * (0.90 + 0.35 * s))
    write_measured_propellers(out / MEASURED_FILE, [m])
    return out


@pytest.fixture(scope="module")
def measured_catalog(measured_dir):
    return load_catalog(measured_dir)


@pytest.fixture(scope="module")
def measured_quad(measured_catalog):
    return vehicle_from_build(measured_catalog, *BUILD, 4,
                              DesignOptions(propeller_coefficients="measured"))


@pytest.fixture(scope="module")
def propeller_table(measured_catalog):
    return measured_catalog.measured_propellers[20]


def _motor(b):
    return MotorConstants(b.back_emf_constant_v_s_rad, b.no_load_current_a,
                          b.motor_resistance_ohm)


def test_formula_and_auto_without_table_are_today(measured_catalog, best_quad):
    # "formula" on the measured catalog is the thesis build exactly (no table, same c_T);
    # "auto" on the thesis catalog (no measured file) too
    f = vehicle_from_build(measured_catalog, *BUILD, 4,
                           DesignOptions(propeller_coefficients="formula"))
    a = vehicle_from_build(load_catalog(), *BUILD, 4, DesignOptions(
        propeller_coefficients="auto", propeller_fallback="formula"))
    for b in (f, a):
        assert b.vehicle.rotor_table is None and b.coefficient_table is None
        assert b.vehicle == best_quad.vehicle


def test_vehicle_follows_the_measured_table(measured_quad, propeller_table):
    b = measured_quad
    v = b.vehicle
    assert v.has_rotor_table and b.propeller_source == "measured"
    # k_T(ω) = C_T(ω)·ρ·D⁴/(2π)² at every table point (rel 1e-14)
    rho, D = b.air_density_kg_m3, b.diameter_m
    np.testing.assert_allclose(v.rotor_table.thrust_coefficient_n_s2,
                               propeller_table.thrust_coeff * rho * D**4 / (2 * math.pi)**2,
                               rtol=1e-14)
    np.testing.assert_allclose(v.rotor_table.torque_coefficient_nm_s2,
                               propeller_table.torque_coeff * rho * D**5 / (2 * math.pi)**2,
                               rtol=1e-14)
    # hover: the measured package's hover speed (same table root: checks the wiring and the
    # unit conversion k_T = C_T·ρ·D⁴/(2π)², rel 1e-9), and the
    # nominal (controller) constants are the table at that speed
    w_h = float(speed_for_thrust(v.weight_n / 4, propeller_table, rho))
    assert v.hover_rotor_speed_rad_s == pytest.approx(w_h, rel=1e-9)
    assert v.thrust_coefficient_n_s2 == pytest.approx(v.thrust_coefficient_at(w_h), rel=1e-9)
    assert b.thrust_coeff == pytest.approx(float(propeller_table.thrust_coeff_at(w_h)), rel=1e-9)
    # full throttle at U_b: the measured package's operating point with C_M(ω) (rel 1e-9)
    w_f = float(speed_at_esc_voltage(b.battery_voltage_v, propeller_table, _motor(b), rho,
                                     b.esc_resistance_ohm))
    assert b.full_throttle_speed_rad_s == pytest.approx(w_f, rel=1e-9)
    # the defining equations themselves, with np.interp of the table (rel 1e-12):
    # 4·C_T(ω_h)·ρ·(ω_h/2π)²·D⁴ = m·g and U_b = K_E·ω_f + (R_m + R_e)·(M(ω_f)/K_T + I_m0)
    speeds = propeller_table.speed_rad_s
    w_h = v.hover_rotor_speed_rad_s
    thrust = np.interp(w_h, speeds, propeller_table.thrust_coeff) * rho * (
        w_h / (2 * math.pi))**2 * D**4
    assert 4 * thrust == pytest.approx(v.weight_n, rel=1e-12)
    m = _motor(b)
    wf = b.full_throttle_speed_rad_s
    torque = np.interp(wf, speeds, propeller_table.torque_coeff) * rho * (
        wf / (2 * math.pi))**2 * D**5
    balance = m.back_emf_constant_v_s_rad * wf + (m.resistance_ohm + b.esc_resistance_ohm) * (
        torque / m.torque_constant_nm_a + m.no_load_current_a)
    assert balance == pytest.approx(b.battery_voltage_v, rel=1e-12)
    assert v.rotor_speed_max_rad_s == pytest.approx(min(w_f, b.motor_max_speed_rad_s),
                                                    rel=1e-9)


def test_energy_chain_uses_the_measured_torque(measured_quad, propeller_table):
    # battery current at given rotor speeds = Σ σ·I_m of eqs 3.12-3.15 with C_M(ω_i) from the
    # table (operating_at_speed) + I_other (eq 3.16), with the design's σ = U_e0/U_b (rel 1e-12)
    b = measured_quad
    e = dataclasses.replace(EnergyParameters.from_build(b), esc_at_terminal_voltage=False,
                            voltage_curve=False)  # the design's constant U_b
    w = np.array([500.0, 900.0, 1300.0, 1700.0])
    state = battery_state(e, w)
    ops = operating_at_speed(w, propeller_table, _motor(b), b.battery_voltage_v,
                             b.air_density_kg_m3, b.esc_resistance_ohm)
    assert state["battery_current_a"] == pytest.approx(
        float(np.sum(ops.current_a)) + b.options.other_current_a, rel=1e-12)
    # available speed at the sagged voltage: the full-throttle root with C_M(ω) (rel 1e-9)
    u = state["terminal_voltage_v"]
    ref = float(speed_at_esc_voltage(u, propeller_table, _motor(b), b.air_density_kg_m3,
                                     b.esc_resistance_ohm))
    assert state["available_speed_rad_s"] == pytest.approx(min(ref, b.motor_max_speed_rad_s),
                                                           rel=1e-9)
    # the constant C_M would give another current: the test separates the two models
    const = dataclasses.replace(e, coefficient_table=None)
    assert abs(battery_state(const, w)["battery_current_a"] / state["battery_current_a"] - 1) \
        > 0.01


def test_hover_drain_is_the_measured_hover_current(measured_quad, propeller_table):
    # 60 s hover with the design's ESC (σ = U_e0/U_b): the mean battery current equals the
    # steady hover current of the measured table, I_b = n·I_e(ω_h) + I_other with ω_h the
    # root of n·T(ω) = m·g on C_T(ω) and I_e from C_M(ω_h) (operating_at_speed): rel 1e-3,
    # the start transient (as the formula build's test_hover_drain_without_sag)
    b = measured_quad
    e = dataclasses.replace(EnergyParameters.from_build(b), esc_at_terminal_voltage=False,
                            voltage_curve=False)  # the design's constant U_b
    r = simulate_mission(b, plan=hover_plan(60.0), energy=e)
    assert r.completed
    rho = b.air_density_kg_m3
    w_h = float(speed_for_thrust(b.vehicle.weight_n / 4, propeller_table, rho))
    op = operating_at_speed(w_h, propeller_table, _motor(b), b.battery_voltage_v, rho,
                            b.esc_resistance_ohm)
    hover_current = 4 * float(op.current_a) + b.options.other_current_a
    assert r.charge_total_mah * MAH / 60.0 == pytest.approx(hover_current, rel=1e-3)
    assert r.mean_rotor_speed_rad_s[-1] == pytest.approx(w_h, rel=1e-4)
    # the design evaluation with the same table (evaluate_build, measured coefficients)
    # gives that hover current too (rel 1e-9; measured 4e-14)
    assert b.hover_current_a == pytest.approx(hover_current, rel=1e-9)
    # the formula's C_M at the same speed gives a measurably different current (> 1 %;
    # measured 1.5 %): the drain follows the table, not the formula
    formula = 4 * float(operating_at_speed(
        b.vehicle.nominal().hover_rotor_speed_rad_s,
        formula_propeller(b.diameter_m, 0.1143, 2), _motor(b), b.battery_voltage_v, rho,
        b.esc_resistance_ohm).current_a) + b.options.other_current_a
    assert abs(formula / hover_current - 1) > 0.01


def test_sagged_full_throttle_with_the_table(measured_quad, propeller_table):
    # with R_b = 0 the sagged full throttle is the table's full-throttle speed at U_b and its
    # thrust C_T(ω_f)·ρ·(ω_f/2π)²·D⁴ (rel 1e-9)
    b = measured_quad
    e = dataclasses.replace(EnergyParameters.from_build(b), battery_resistance_ohm=0.0)
    sag = sagged_full_throttle(e, 4)
    w_f = min(b.full_throttle_speed_rad_s, b.motor_max_speed_rad_s)
    assert sag.speed_rad_s == pytest.approx(w_f, rel=1e-9)
    t = float(propeller_table.thrust_coeff_at(w_f)) * b.air_density_kg_m3 * (
        w_f / (2 * math.pi))**2 * b.diameter_m**4
    assert sag.thrust_per_rotor_n == pytest.approx(t, rel=1e-9)


def test_cli_mission_propeller_model(measured_dir, tmp_path):
    out = tmp_path / "m.json"
    r = CliRunner().invoke(app, ["mission", "--build", "rotors=4,battery=32,esc=1,motor=37,"
                                 "propeller=20", "--catalog", str(measured_dir),
                                 "--propeller-model", "measured", "--payload-kg", "0.5",
                                 "--distance-m", "200", "--json", str(out)])
    assert r.exit_code == 0, r.output
    assert "measured table at hover, 10 points" in r.output
    assert out.is_file()
    bad = CliRunner().invoke(app, ["mission", "--build", "rotors=4,battery=32,esc=1,motor=37,"
                                   "propeller=20", "--propeller-model", "measured"])
    assert bad.exit_code == 2
    assert "measured" in bad.output
    # --fallback only with auto, as for copterlab evaluate
    wrong = CliRunner().invoke(app, ["mission", "--build", "rotors=4,battery=32,esc=1,motor=37,"
                                     "propeller=20", "--propeller-model", "measured",
                                     "--fallback", "refit"])
    assert wrong.exit_code == 2 and "auto only" in wrong.output
