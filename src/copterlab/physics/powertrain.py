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
