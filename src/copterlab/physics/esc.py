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


def inverse_battery_voltage(battery_voltage_v):
    """1/U_b [1/V], once per battery for :func:`throttle_inverse`."""
    return 1.0 / battery_voltage_v


def throttle_inverse(esc_input_voltage_v, inverse_battery_voltage_1_v):
    """Throttle command, eq 3.14 with 1/U_b precomputed: σ = U_e0·(1/U_b) [-].

    The form of :func:`throttle` (same equation, another rounding) that the design model's
    hover and flight-distance chains use (search and evaluation alike), with
    :func:`inverse_battery_voltage` computed once per battery: no division per set.
    """
    return esc_input_voltage_v * inverse_battery_voltage_1_v
