"""Battery current, terminal voltage and endurance (thesis eqs 3.16-3.18)."""

from copterlab.units import MAH


def battery_current(esc_current_a, rotors, other_current_a):
    """Battery current, eq 3.16: I_b = n·I_e + I_other [A]."""
    return rotors * esc_current_a + other_current_a


def terminal_voltage(battery_voltage_v, battery_current_a, battery_resistance_ohm):
    """Terminal voltage under load, eq 3.17: U_e = U_b − I_b·R_b [V]."""
    return battery_voltage_v - battery_current_a * battery_resistance_ohm


def max_battery_current(capacity_mah, max_discharge_c):
    """Largest continuous current the battery allows: I_bmax = C_b·K_b/1000 [A]."""
    return capacity_mah * max_discharge_c / 1000.0


def endurance(capacity_mah, battery_current_a, min_charge_fraction):
    """Time until the battery reaches its minimum charge, eq 3.18 [s].

    t = (C_b − C_min)/I_b with C_min = BMCF·C_b (the thesis's 0.06·(C_b − C_min)/I_b in
    minutes with C_b in mAh).

    Parameters
    ----------
    capacity_mah : float or array
        Capacity C_b [mAh].
    battery_current_a : float or array
        Steady battery current I_b [A].
    min_charge_fraction : float
        BMCF, the fraction of capacity that is never used [-].
    """
    return capacity_mah * MAH * (1.0 - min_charge_fraction) / battery_current_a
