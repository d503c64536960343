"""Closed-form, conservation and scalar-vs-array tests of the shared propulsion physics
(thesis eqs 3.5, 3.12-3.19, 3.31-3.33 and the full-throttle quadratic of the spec)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from copterlab.catalog import load_catalog
from copterlab.physics import airframe, battery, drag, esc, motor, propeller
from copterlab.physics.powertrain import full_throttle_speed
from copterlab.units import MINUTE

RHO = 1.10336  # Table 1 [kg/m³]


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


def _balance_residual(ub, cm, rho, d, ke, kt, i0, rm, re, omega):
    """U_m + I_m·R_e − U_b at a rotor speed (the σ = 1 balance of the spec) [V]."""
    torque = propeller.torque(cm, rho, omega, d)
    current = motor.motor_current(torque, kt, i0)
    return esc.esc_input_voltage(motor.motor_voltage(omega, current, ke, rm), current, re) - ub


def test_full_throttle_root_satisfies_balance_over_catalog(catalog):
    # Every motor × propeller of the catalog on battery 32 (14.8 V): the returned speed
    # solves U_b = U_m + I_m·R_e to rounding (relative 1e-12 of U_b) and is positive.
    m = catalog.motors
    p = catalog.propellers
    b = catalog.batteries.loc[32]
    re = catalog.escs.loc[1].resistance_ohm
    ke = motor.back_emf_constant(m.kv_rpm_per_v.to_numpy(), m.no_load_current_a.to_numpy(),
                                 m.no_load_voltage_v.to_numpy(), m.resistance_ohm.to_numpy())
    ke = ke[:, None]
    cm = propeller.torque_coefficient(p.diameter_m.to_numpy(), p.pitch_m.to_numpy(),
                                      p.blades.to_numpy())[None, :]
    d = p.diameter_m.to_numpy()[None, :]
    i0 = m.no_load_current_a.to_numpy()[:, None]
    rm = m.resistance_ohm.to_numpy()[:, None]
    omega = full_throttle_speed(b.voltage_v, cm, RHO, d, ke, ke, i0, rm, re)
    assert omega.shape == (50, 43)
    assert np.all(omega > 0)
    residual = _balance_residual(b.voltage_v, cm, RHO, d, ke, ke, i0, rm, re, omega)
    assert np.max(np.abs(residual)) <= 1e-12 * b.voltage_v


def test_full_throttle_saturates_at_zero_without_drive():
    # Saturation: a supply below the no-load loss (R_m + R_e)·I_m0 gives ω = 0, not NaN.
    omega = full_throttle_speed(0.1, 0.01, RHO, 0.2, 0.005, 0.005, 1.0, 0.2, 0.01)
    assert omega == 0.0


def test_full_throttle_without_resistance_is_no_load_speed():
    # Closed form: with R_m = R_e = 0 the balance is K_E·ω = U_b.
    omega = full_throttle_speed(12.0, 0.01, RHO, 0.2, 0.006, 0.006, 1.0, 0.0, 0.0)
    assert omega == pytest.approx(12.0 / 0.006, rel=1e-14)


@settings(max_examples=200, deadline=None)
@given(ub=st.floats(1.0, 60.0), cm=st.floats(1e-3, 0.5), d=st.floats(0.02, 0.8),
       ke=st.floats(5e-4, 0.2), i0=st.floats(0.0, 3.0), rm=st.floats(0.0, 1.0),
       re=st.floats(0.0, 0.1))
def test_full_throttle_root_property(ub, cm, d, ke, i0, rm, re):
    # Property: ω ≥ 0 and, when driven, it solves the balance (the positive root).
    omega = full_throttle_speed(ub, cm, RHO, d, ke, ke, i0, rm, re)
    assert omega >= 0.0 and math.isfinite(omega)
    if ub > (rm + re) * i0:
        residual = _balance_residual(ub, cm, RHO, d, ke, ke, i0, rm, re, omega)
        assert abs(residual) <= 1e-9 * ub


@settings(max_examples=200, deadline=None)
@given(thrust=st.floats(1e-3, 200.0), ct=st.floats(1e-3, 1.5), cm=st.floats(1e-3, 1.0),
       d=st.floats(0.02, 0.8))
def test_speed_and_torque_for_thrust_invert_thrust(thrust, ct, cm, d):
    # Inverse functions of eq 3.5: thrust(speed_for_thrust(T)) = T and
    # torque_for_thrust(T) = torque(speed_for_thrust(T)).
    omega = propeller.speed_for_thrust(thrust, ct, RHO, d)
    assert propeller.thrust(ct, RHO, omega, d) == pytest.approx(thrust, rel=1e-12)
    assert propeller.torque_for_thrust(thrust, ct, cm, d) == pytest.approx(
        propeller.torque(cm, RHO, omega, d), rel=1e-12)


def test_endurance_closed_form():
    # Eq 3.18: t = 0.06·(C_b − C_min)/I_b min, C_b = 3700 mAh, BMCF 0.2, I_b = 8 A.
    t = battery.endurance(3700.0, 8.0, 0.2)
    assert t / MINUTE == pytest.approx(0.06 * (3700 - 740) / 8.0, rel=1e-14)


def test_battery_current_and_limit_closed_form():
    # Eqs 3.16 and the limit C_b·K_b/1000: 4·5 A + 1 A; 3700 mAh at 45 C = 166.5 A.
    assert battery.battery_current(5.0, 4, 1.0) == 21.0
    assert battery.max_battery_current(3700.0, 45.0) == pytest.approx(166.5, rel=1e-15)


def test_esc_chain_closed_form():
    # Eqs 3.13-3.15: U_e0 = 10 + 2·0.01 V, σ = U_e0/14.8, I_e = σ·2 A.
    u = esc.esc_input_voltage(10.0, 2.0, 0.01)
    assert u == pytest.approx(10.02, rel=1e-15)
    sigma = esc.throttle(u, 14.8)
    assert esc.esc_input_current(sigma, 2.0) == pytest.approx(2.0 * 10.02 / 14.8, rel=1e-15)


def test_drag_coefficient_limits():
    # Eq 3.32: level body C_D1 = 3.0, body on its side C_D2 = 1.5.
    assert drag.drag_coefficient(0.0) == pytest.approx(3.0, abs=1e-15)
    assert drag.drag_coefficient(math.pi / 2) == pytest.approx(1.5, abs=1e-12)


def test_forward_speed_sign_and_zero():
    # Eq 3.33: no tilt, no speed; speed grows with tilt (sign).
    assert drag.forward_speed(0.0, 1.0, RHO, 0.1, 9.81) == 0.0
    speeds = drag.forward_speed(np.array([0.1, 0.5, 1.0, 1.4]), 1.0, RHO, 0.1, 9.81)
    assert np.all(np.diff(speeds) > 0)


def test_total_mass_models_differ_by_quarter_battery():
    # Program vs eq 3.19: the 1.25 factor on the battery adds exactly 0.25·m_b.
    program = airframe.total_mass(0.2, 0.3, 0.005, 0.03, 0.004, 4)
    printed = airframe.total_mass(0.2, 0.3, 0.005, 0.03, 0.004, 4, battery_in_factor=False)
    assert program - printed == pytest.approx(0.25 * 0.3, rel=1e-12)


def test_scalar_and_array_calls_agree(catalog):
    # Convention 3: one function serves one set or many; every element of an array call
    # equals the scalar call bit for bit.
    p = catalog.propellers
    d, h, b = p.diameter_m.to_numpy(), p.pitch_m.to_numpy(), p.blades.to_numpy()
    ct = propeller.thrust_coefficient(d, h, b)
    cm = propeller.torque_coefficient(d, h, b)
    mf = airframe.airframe_mass(d, 6)
    s = airframe.frontal_area(d, 3)
    omega = full_throttle_speed(14.8, cm, RHO, d, 0.0055, 0.0055, 1.0, 0.08, 0.01)
    for i in range(len(d)):
        assert propeller.thrust_coefficient(d[i], h[i], b[i]) == ct[i]
        assert propeller.torque_coefficient(d[i], h[i], b[i]) == cm[i]
        assert airframe.airframe_mass(d[i], 6) == mf[i]
        assert airframe.frontal_area(d[i], 3) == s[i]
        assert full_throttle_speed(14.8, cm[i], RHO, d[i], 0.0055, 0.0055, 1.0, 0.08,
                                   0.01) == omega[i]
