"""Payload and maximum pitch from the full-throttle thrust (thesis eqs 3.26, 3.27).

Plain numpy arithmetic on scalars or broadcasting arrays, SI units, so the functions also
compile under ``numba.njit`` (the search's kernels can call them: one model, one place;
under numba a scalar call returns a 0-d array, read it with ``[()]`` or ``float()``).
A set whose rotors cannot lift its mass at full throttle (n·T_max ≤ m·g) has zero payload
and zero maximum pitch, as in the thesis program.
"""

import numpy as np


def lift_ratio(max_thrust_n, rotors, mass_kg, gravity_m_s2):
    """Ratio of the full-throttle lift to the weight, n·T_max/(m·g) [-].

    Parameters
    ----------
    max_thrust_n : float or ndarray
        Full-throttle thrust per rotor T_max [N].
    rotors : float or ndarray
        Number of rotors n [-].
    mass_kg : float or ndarray
        Total mass m without payload [kg] (eq 3.19).
    gravity_m_s2 : float
        g [m/s²].
    """
    return rotors * max_thrust_n / (mass_kg * gravity_m_s2)


def payload_mass(max_thrust_n, rotors, mass_kg, gravity_m_s2):
    """Payload m_load = n·T_max/g − m where n·T_max > m·g, else 0 [kg] (eq 3.26).

    Eq 3.26 prints the payload as a force; the thesis's results are in kg, so the lift is
    divided by g. Parameters as for :func:`lift_ratio`.
    """
    lift = rotors * max_thrust_n
    can = lift / (mass_kg * gravity_m_s2) > 1.0  # lift_ratio, inlined for numba
    return np.where(can, lift / gravity_m_s2 - mass_kg, 0.0)


def max_pitch(max_thrust_n, rotors, mass_kg, gravity_m_s2):
    """Maximum pitch θ_max = acos(m·g/(n·T_max)) where n·T_max > m·g, else 0 [rad]
    (eq 3.27): the tilt at which the full-throttle thrust still carries the weight.

    Parameters as for :func:`lift_ratio`.
    """
    # lift_ratio, inlined for numba
    return max_pitch_from_lift_ratio(rotors * max_thrust_n / (mass_kg * gravity_m_s2))


def max_pitch_from_lift_ratio(lift_ratio):
    """θ_max = acos(1/L) where the lift ratio L = n·T_max/(m·g) > 1, else 0 [rad]
    (eq 3.27; :func:`max_pitch` from its ratio)."""
    can = lift_ratio > 1.0
    return np.where(can, np.arccos(1.0 / np.where(can, lift_ratio, 1.0)), 0.0)
