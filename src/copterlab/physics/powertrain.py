"""The propeller-motor-ESC chain at full throttle (thesis section 3.3, metric 2).

At σ = 1 the battery voltage drives the motor through the ESC resistance:
U_b = U_m + I_m·R_e with U_m = K_E·ω + R_m·I_m, I_m = M(ω)/K_T + I_m0 and
M(ω) = C_M·ρ·(ω/2π)²·D⁵, a quadratic in ω whose positive root is the full-throttle speed
(the thesis program found the same root with fsolve from 5000 rpm).
"""

import numpy as np

from copterlab.physics.propeller import TWO_PI


def full_throttle_speed(battery_voltage_v, torque_coeff, air_density_kg_m3, diameter_m,
                        back_emf_constant_v_s_rad, torque_constant_nm_a, no_load_current_a,
                        motor_resistance_ohm, esc_resistance_ohm):
    """Rotor speed at full throttle [rad/s].

    Solves (R_m + R_e)·k/K_T·ω² + K_E·ω + (R_m + R_e)·I_m0 − U_b = 0 with
    k = C_M·ρ·D⁵/(2π)², taking the positive root in the cancellation-free form
    ω = 2·(U_b − (R_m + R_e)·I_m0) / (K_E + sqrt(K_E² + 4·a·(U_b − (R_m + R_e)·I_m0))).
    Zero when the supply cannot overcome the no-load loss.
    """
    series_resistance = motor_resistance_ohm + esc_resistance_ohm
    quadratic = (series_resistance * torque_coeff * air_density_kg_m3 * diameter_m**5
                 / (TWO_PI * TWO_PI * torque_constant_nm_a))
    drive = np.maximum(battery_voltage_v - series_resistance * no_load_current_a, 0.0)
    return 2.0 * drive / (back_emf_constant_v_s_rad
                          + np.sqrt(back_emf_constant_v_s_rad**2 + 4.0 * quadratic * drive))


FULL_THROTTLE_NEWTON_STEPS = 4
"""Newton steps of :func:`full_throttle_speed_trend` from the constant-coefficient root
(quadratic convergence from a start a few % off: ~1e-16 relative after 4; tested against a
bisection)."""


def full_throttle_speed_trend(battery_voltage_v, torque_coeff, air_density_kg_m3, diameter_m,
                              back_emf_constant_v_s_rad, torque_constant_nm_a,
                              no_load_current_a, motor_resistance_ohm, esc_resistance_ohm,
                              torque_law):
    """Rotor speed at full throttle [rad/s] with C_M(ω) = C_M0·(clip(ω, ω_lo, ω_hi)/ω0)^b.

    ``torque_law`` is the speed law of C_M: the tuple (ω0, ω_lo, ω_hi [rad/s], b); the
    other arguments are :func:`full_throttle_speed`'s.

    The root of g(ω) = K_E·ω + (R_m + R_e)·M(ω)/K_T + (R_m + R_e)·I_m0 − U_b, with
    M(ω) = C_M(ω)·ρ·(ω/2π)²·D⁵ (eq 3.5), increasing in ω. When the root lies beyond ω_hi
    (or below ω_lo), C_M is constant there and the root is :func:`full_throttle_speed`'s
    closed form with C_M(ω_hi) (C_M(ω_lo)); between them g is convex (2 + b > 1) and
    :data:`FULL_THROTTLE_NEWTON_STEPS` Newton steps from the constant-coefficient root
    (C_M0) converge to it. Zero when the supply cannot overcome the no-load loss.
    """
    reference_speed_rad_s, low_speed_rad_s, high_speed_rad_s, exponent = torque_law
    r = motor_resistance_ohm + esc_resistance_ohm
    q0 = (r * torque_coeff * air_density_kg_m3 * diameter_m**5
          / (TWO_PI * TWO_PI * torque_constant_nm_a))
    drive = np.maximum(battery_voltage_v - r * no_load_current_a, 0.0)
    ke = back_emf_constant_v_s_rad
    w_lo = low_speed_rad_s
    w_hi = high_speed_rad_s
    q_lo = q0 * (w_lo / reference_speed_rad_s) ** exponent
    q_hi = q0 * (w_hi / reference_speed_rad_s) ** exponent
    # constant-coefficient roots (cancellation-free form of full_throttle_speed)
    root_lo = 2.0 * drive / (ke + np.sqrt(ke * ke + 4.0 * q_lo * drive))
    root_hi = 2.0 * drive / (ke + np.sqrt(ke * ke + 4.0 * q_hi * drive))
    # Newton from the C_M0 root; a stopped rotor (drive 0, answer 0) iterates on drive 1
    # instead, so that 0**b (b < 0) is never formed
    moving = np.where(drive > 0.0, drive, 1.0)
    w = 2.0 * moving / (ke + np.sqrt(ke * ke + 4.0 * q0 * moving))
    p = 2.0 + exponent
    for _ in range(FULL_THROTTLE_NEWTON_STEPS):
        s = q0 * (w / reference_speed_rad_s) ** exponent * w
        w = w - (ke * w + s * w - moving) / (ke + p * s)
    g_hi = ke * w_hi + q_hi * w_hi * w_hi - drive
    g_lo = ke * w_lo + q_lo * w_lo * w_lo - drive
    w = np.where(g_hi < 0.0, root_hi, np.where(g_lo > 0.0, root_lo, w))
    return np.where(drive > 0.0, w, 0.0)
