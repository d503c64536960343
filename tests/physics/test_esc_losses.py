"""ESC switching loss (issue 10 item 4) against its closed form.

Closed form: battery power U_b·I_e = U_m·I_m + R_e·I_m² + k_sw·U_b·I_m (energy balance of
the converter with conduction loss R_e·I_m², eq 3.13, and switching loss k_sw·U_b·I_m), and
at k_sw = 0 the thesis's I_e = σ·I_m (eq 3.15) bit for bit.
"""

import numpy as np
import pytest

from copterlab.physics import esc


@pytest.fixture
def chain():
    rng = np.random.default_rng(10)
    um = rng.uniform(1.0, 20.0, 1000)       # motor terminal voltage [V]
    im = rng.uniform(0.1, 40.0, 1000)       # motor current [A]
    re = rng.uniform(0.0, 0.05, 1000)       # ESC resistance [Ω]
    ub = um + im * re + rng.uniform(0.0, 10.0, 1000)  # supply above U_e0
    ksw = rng.uniform(0.0, 0.2, 1000)
    return um, im, re, ub, ksw


def test_battery_power_is_motor_power_plus_conduction_plus_switching(chain):
    um, im, re, ub, ksw = chain
    sigma = esc.throttle(esc.esc_input_voltage(um, im, re), ub)
    ie = esc.esc_input_current_with_switching(sigma, im, ksw)
    np.testing.assert_allclose(ub * ie, um * im + re * im**2 + ksw * ub * im, rtol=1e-13)
    np.testing.assert_allclose(ub * ie - um * im, esc.esc_loss_power(ub, im, re, ksw),
                               rtol=1e-9, atol=1e-12)
    # the switching loss grows with the supply at the same motor operating point: on a
    # higher supply the ESC runs at lower duty and draws k_sw·ΔU·I_m more power
    ie2 = esc.esc_input_current_with_switching(esc.throttle(um + im * re, 2 * ub), im, ksw)
    np.testing.assert_allclose(2 * ub * ie2 - ub * ie, ksw * ub * im, rtol=1e-9)


def test_zero_switching_is_the_thesis_bit_for_bit(chain):
    um, im, re, ub, _ = chain
    sigma = esc.throttle(esc.esc_input_voltage(um, im, re), ub)
    assert np.array_equal(esc.esc_input_current_with_switching(sigma, im, 0.0),
                          esc.esc_input_current(sigma, im))
    assert esc.esc_input_current_with_switching(0.5, 10.0, 0.0) == 5.0  # scalar


def test_operating_point_uses_the_loss(chain):
    from copterlab.measured.measured_propeller import ConstantPropeller
    from copterlab.measured.operating import MotorConstants, operating_at_speed
    from copterlab.units import INCH, RPM

    motor = MotorConstants(1 / (800 * RPM), 0.6, 0.1)
    prop = ConstantPropeller("p", 10 * INCH, 4.5 * INCH, 2, 0.11, 0.0075, "t")
    w = np.array([3000.0, 6000.0]) * RPM
    a = operating_at_speed(w, prop, motor, 12.0, esc_resistance_ohm=0.01)
    b = operating_at_speed(w, prop, motor, 12.0, esc_resistance_ohm=0.01,
                           esc_switching_coeff=0.05)
    assert np.array_equal(a.speed_rad_s, b.speed_rad_s)  # the motor side is unchanged
    np.testing.assert_allclose(b.power_w - a.power_w, 0.05 * 12.0 * a.motor_current_a,
                               rtol=1e-12)
