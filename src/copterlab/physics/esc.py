"""Electronic speed controller as a lossy linear voltage converter (thesis eqs 3.13-3.15)."""


def esc_input_voltage(motor_voltage_v, motor_current_a, esc_resistance_ohm):
    """Voltage the ESC must be fed, eq 3.13: U_e0 = U_m + I_m·R_e [V].

    (The thesis text prints R_m here; the ESC's own resistance R_e is right.)
    """
    return motor_voltage_v + motor_current_a * esc_resistance_ohm


def throttle(esc_input_voltage_v, battery_voltage_v):
    """Throttle command as a voltage fraction, eq 3.14: σ = U_e0/U_b [-]."""
    return esc_input_voltage_v / battery_voltage_v


def esc_input_current(throttle_fraction, motor_current_a):
    """ESC input (battery-side) current, eq 3.15: I_e = σ·I_m [A]."""
    return throttle_fraction * motor_current_a
