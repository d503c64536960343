"""The design model's division-free twins of physics functions (same equation, another
rounding), in one place.

Each function here computes the same equation as a plain function of
:mod:`copterlab.physics` with a per-component constant formed once (per propeller, motor,
battery or rotor count) instead of a division per set:

=========================================  =============================================
twin (with its constant)                   plain form in copterlab.physics
=========================================  =============================================
ω = sqrt(T)·wk, wk = 2π/sqrt(ρ·D⁴·C_T)     ``propeller.speed_for_thrust`` (eq 3.5)
M = T·mk, mk = C_M·D/C_T                   ``propeller.torque_for_thrust`` (eq 3.5)
I_m = M·(1/K_T) + I_m0                     ``motor.motor_current`` (eq 3.12)
σ = U_e0·(1/U_b)                           ``esc.throttle`` (eq 3.14)
T_h = m·(g/n)                              m·g/n (step 1)
=========================================  =============================================

Why the rounding matters. x·(1/y) and x/y differ in the last bit for about a third of
random inputs; sqrt(T)·(2π/sqrt(ρ·D⁴·C_T)) and 2π·sqrt(T/(ρ·D⁴·C_T)) likewise. The search
kernel (:mod:`copterlab.design._kernels`) and one-build evaluation
(:mod:`copterlab.design.evaluate`) both use these forms, with the constants computed with
numpy by both, so that they agree to the last bit or two and classify a set lying close to
a limit (the checks are non-strict ≤) alike; the counts per check are tested to be
identical. The thesis mode's published picks do not depend on the form (the closest thesis
sets are about 1e-6 relative from their limits), but the digests of every row do
(tests/design/test_search_digest.py): changing a form here, or its order of operations,
changes results in the last bits, so it is a deliberate, recorded change, not a cleanup.
The division-free forms are the main speed gain of the search (docs/search.md,
"Numerics": the divider is the bottleneck).

The flight simulator and the mission use the plain forms; only the design model uses these.
"""

import math

import numpy as np

from copterlab.vector_math import exp, log

TWO_PI = 2.0 * np.pi


def speed_per_root_thrust(thrust_coeff, air_density_kg_m3, diameter_m):
    """Rotor speed per square root of thrust, wk = 2π/sqrt(ρ·D⁴·C_T) [rad/s/√N], once per
    propeller, for :func:`speed_for_thrust_factor` (eq 3.5 inverted)."""
    return TWO_PI / np.sqrt(air_density_kg_m3 * diameter_m**4 * thrust_coeff)


def speed_for_thrust_factor(thrust_n, speed_per_root_thrust_value):
    """Rotor speed that produces a thrust, ω = sqrt(T)·wk [rad/s] (eq 3.5 inverted; the
    twin of ``physics.propeller.speed_for_thrust``)."""
    return np.sqrt(thrust_n) * speed_per_root_thrust_value


def torque_per_thrust(thrust_coeff, torque_coeff, diameter_m):
    """Torque per thrust of a propeller, mk = C_M·D/C_T [N·m/N], once per propeller (eq 3.5:
    T = C_T·ρ·n²·D⁴ and M = C_M·ρ·n²·D⁵ at one speed)."""
    return torque_coeff * diameter_m / thrust_coeff


def torque_for_thrust_factor(thrust_n, torque_per_thrust_value):
    """Torque while producing a thrust, M = T·mk [N·m] (eq 3.5; the twin of
    ``physics.propeller.torque_for_thrust``)."""
    return thrust_n * torque_per_thrust_value


def inverse_torque_constant(torque_constant_nm_a):
    """1/K_T [A/(N·m)], once per motor, for :func:`motor_current_inverse`."""
    return 1.0 / torque_constant_nm_a


def motor_current_inverse(torque_nm, inverse_torque_constant_a_nm, no_load_current_a):
    """Motor current for a shaft torque, I_m = M·(1/K_T) + I_m0 [A] (eq 3.12; the twin of
    ``physics.motor.motor_current``)."""
    return torque_nm * inverse_torque_constant_a_nm + no_load_current_a


def inverse_battery_voltage(battery_voltage_v):
    """1/U_b [1/V], once per battery, for :func:`throttle_inverse`."""
    return 1.0 / battery_voltage_v


def throttle_inverse(esc_input_voltage_v, inverse_battery_voltage_1_v):
    """Throttle command, σ = U_e0·(1/U_b) [-] (eq 3.14; the twin of
    ``physics.esc.throttle``)."""
    return esc_input_voltage_v * inverse_battery_voltage_1_v


def hover_thrust_per_mass(gravity_m_s2, rotors):
    """Hover thrust per rotor and kg of mass, g/n [N/kg], once per rotor count."""
    return gravity_m_s2 / rotors


def hover_thrust(mass_kg, thrust_per_mass_n_kg):
    """Thrust per rotor in hover, T_h = m·(g/n) [N] (step 1; the twin of m·g/n)."""
    return mass_kg * thrust_per_mass_n_kg


# --- the fitted model's speed trend (issue 10) ------------------------------------------
# C(ω) = C0·(clip(ω, ω_lo, ω_hi)/ω0)^a: T(ω) and M(ω) are power laws in each piece, so the
# hover speed and torque follow from the thrust with per-propeller constants (the thrust and
# torque at ω0, ω_lo and ω_hi) and one log and two exp, instead of the pow and the clamped
# factor of the plain forms (physics.propeller.speed_for_thrust_trend, then
# torque(C_M(ω))). Same equations, another rounding (tests/design/test_speed_trend_chain.py:
# rel 1e-13; the log and exp of copterlab.vector_math are within 3 and 2 ulp of libm's).


def trend_hover_constants(thrust_coeff, torque_coeff, air_density_kg_m3, diameter_m,
                          reference_speed_rad_s, low_speed_rad_s, high_speed_rad_s,
                          thrust_exponent, torque_exponent):
    """Per propeller, once: 1/T0, 1/T_lo, 1/T_hi [1/N] and M0, M_lo, M_hi [N·m], the
    thrust and torque of the trend at ω0, ω_lo, ω_hi (eq 3.5 with C(ω)), for
    :func:`rotor_for_thrust_trend`."""
    from copterlab.physics import propeller as prop

    speeds = (reference_speed_rad_s, low_speed_rad_s, high_speed_rad_s)
    out = []
    for w in speeds:
        f = prop.speed_trend_factor(w, *speeds, thrust_exponent)
        out.append(1.0 / prop.thrust(thrust_coeff * f, air_density_kg_m3, w, diameter_m))
    for w in speeds:
        f = prop.speed_trend_factor(w, *speeds, torque_exponent)
        out.append(prop.torque(torque_coeff * f, air_density_kg_m3, w, diameter_m))
    return tuple(out)


def rotor_for_thrust_trend(thrust_n, reference_speed_rad_s, low_speed_rad_s,
                           high_speed_rad_s, inverse_reference_thrust, inverse_low_thrust,
                           inverse_high_thrust, reference_torque, low_torque, high_torque,
                           speed_exponent, torque_exponent):
    """Rotor speed [rad/s] and torque [N·m] at a thrust with the speed trend (scalars).

    Between ω_lo and ω_hi T = T0·(ω/ω0)^(2+a_T) and M = M0·(ω/ω0)^(2+a_M), so with
    x = T/T0: ω = ω0·x^(1/(2+a_T)) and M = M0·x^((2+a_M)/(2+a_T)) (``speed_exponent``,
    ``torque_exponent``); beyond ω_hi (below ω_lo) the coefficients are constant:
    ω = ω_e·sqrt(T/T_e), M = M_e·T/T_e at the end e (eq 3.5). The twin of
    ``physics.propeller.speed_for_thrust_trend`` and ``torque(C_M(ω))``.

    Every piece is computed and the one that holds selected, without a branch, with the
    vectorisable log and exp of :mod:`copterlab.vector_math`: the search's loop over the
    sets calls this for every visited set, and so it vectorises.
    """
    x_high = thrust_n * inverse_high_thrust
    x_low = thrust_n * inverse_low_thrust
    lx = log(thrust_n * inverse_reference_thrust)
    w_law = reference_speed_rad_s * exp(lx * speed_exponent)
    m_law = reference_torque * exp(lx * torque_exponent)
    w_high, m_high = high_speed_rad_s * math.sqrt(x_high), high_torque * x_high
    w_low, m_low = low_speed_rad_s * math.sqrt(x_low), low_torque * x_low
    beyond = x_high > 1.0
    below = x_low < 1.0
    return (w_high if beyond else (w_low if below else w_law),
            m_high if beyond else (m_low if below else m_law))
