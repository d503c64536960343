"""Propeller coefficients, thrust and torque (thesis eq 3.3, eq 3.4, eq 3.5).

The coefficients follow the thesis convention with the rotational speed in revolutions
per second n = ω/2π: thrust T = C_T·ρ·n²·D⁴, torque M = C_M·ρ·n²·D⁵ (so C_M = C_P/2π in
the UIUC convention). Speeds enter and leave these functions in rad/s.
"""

import numpy as np

from copterlab.physics.constants import (
    FittedPropellerConstants,
    PropellerConstants,
    PropellerSeriesOffsets,
)

_THESIS = PropellerConstants()
_FITTED = FittedPropellerConstants()
_SERIES = PropellerSeriesOffsets()  # the shipped UIUC series offsets
TWO_PI = 2.0 * np.pi


def _effective_angle_rad(diameter_m, pitch_m, downwash_correction, zero_lift_angle_rad):
    """Effective angle of attack a = ε·atan(H/(π·D)) − α0 [rad] (eq 3.3)."""
    return downwash_correction * np.arctan(pitch_m / (np.pi * diameter_m)) - zero_lift_angle_rad


def thrust_coefficient(diameter_m, pitch_m, blades, constants: PropellerConstants = _THESIS):
    """Thrust coefficient C_T of eq 3.3.

    C_T = 0.25·π³·λ·ξ²·B·K0·a / (π·A + K0),  a = ε·atan(H/(π·D)) − α0

    Parameters
    ----------
    diameter_m, pitch_m : float or array
        Propeller diameter D and pitch H [m].
    blades : int or array
        Number of blades B [-].
    constants : PropellerConstants
        Model constants (Table 2).

    Returns
    -------
    float or array
        C_T [-], with T = C_T·ρ·n²·D⁴, n in rev/s.
    """
    c = constants
    a = _effective_angle_rad(diameter_m, pitch_m, c.downwash_correction, c.zero_lift_angle_rad)
    return (0.25 * np.pi**3 * c.chord_ratio * c.span_fraction**2 * blades * c.lift_slope * a
            / (np.pi * c.aspect_ratio + c.lift_slope))


def blade_drag_coefficient(diameter_m, pitch_m, constants: PropellerConstants = _THESIS):
    """Blade drag coefficient C_d of eq 3.4 (profile drag plus induced drag).

    C_d = C_fd + π·A·K0²/e · a²/(π·A + K0)²

    Returns
    -------
    float or array
        C_d [-].
    """
    c = constants
    a = _effective_angle_rad(diameter_m, pitch_m, c.downwash_correction, c.zero_lift_angle_rad)
    return (c.zero_lift_drag + np.pi * c.aspect_ratio * c.lift_slope**2 / c.oswald_efficiency
            * a**2 / (np.pi * c.aspect_ratio + c.lift_slope) ** 2)


def torque_coefficient(diameter_m, pitch_m, blades, constants: PropellerConstants = _THESIS):
    """Torque coefficient C_M of eq 3.5.

    C_M = π²·C_d·ξ²·λ·B² / (8·A)

    Returns
    -------
    float or array
        C_M [-], with M = C_M·ρ·n²·D⁵, n in rev/s.
    """
    c = constants
    drag = blade_drag_coefficient(diameter_m, pitch_m, constants)
    return np.pi**2 * drag * c.span_fraction**2 * c.chord_ratio * blades**2 / (8.0 * c.aspect_ratio)


def _fitted_log_coefficient(diameter_m, pitch_m, blades, c: FittedPropellerConstants,
                            prefix: str):
    """ln C of the fitted static model (``prefix`` "thrust" or "torque")."""
    diameter_m = np.asarray(diameter_m, dtype=float)
    ratio = np.clip(np.asarray(pitch_m, dtype=float) / diameter_m, c.pitch_ratio_min,
                    c.pitch_ratio_max)
    size = np.clip(diameter_m, c.diameter_min_m, c.diameter_max_m) / c.reference_diameter_m
    x = np.log(ratio)
    return (getattr(c, f"{prefix}_log_coeff")
            + getattr(c, f"{prefix}_pitch_ratio_exponent") * x
            + getattr(c, f"{prefix}_pitch_ratio_curvature") * x * x
            + getattr(c, f"{prefix}_blade_exponent")
            * np.log(np.asarray(blades, dtype=float) / c.reference_blades)
            + getattr(c, f"{prefix}_diameter_exponent") * np.log(size))


def fitted_thrust_coefficient(diameter_m, pitch_m, blades,
                              constants: FittedPropellerConstants = _FITTED, series=None,
                              offsets: PropellerSeriesOffsets | None = None):
    """Static thrust coefficient C_T of the empirical model fitted to measured data.

    ln C_T = c0 + c1·x + c2·x² + c3·ln(B/B_ref) + c4·ln(D/D_ref) + o_T(s),  x = ln(H/D)

    with o_T(s) the log offset of the propeller's series s (0 without a series or for one
    the offsets do not list: the pooled model), and H/D and D clamped to the range of the
    fitted propellers (never extrapolated).
    Speed-independent, like :func:`thrust_coefficient`; the fit and its cross-validated
    error are in :mod:`copterlab.measured.propeller_fit` (docs/measured-data.md).

    Parameters
    ----------
    diameter_m, pitch_m : float or array
        Propeller diameter D and pitch H [m].
    blades : int or array
        Number of blades B [-].
    constants : FittedPropellerConstants
        Fitted constants (default: the UIUC static fit).
    series : str, None or array of them, optional
        Propeller series (``PROPELLER_SERIES``); None or "" : none (pooled model).
    offsets : PropellerSeriesOffsets, optional
        Per-series offsets (default: the UIUC fit shipped in ``physics.constants``).

    Returns
    -------
    float or array
        C_T [-], with T = C_T·ρ·n²·D⁴, n in rev/s.
    """
    log = _fitted_log_coefficient(diameter_m, pitch_m, blades, constants, "thrust")
    if series is not None:
        log = log + (offsets if offsets is not None else _SERIES).log_offsets(series)[0]
    return np.exp(log)[()]


def fitted_torque_coefficient(diameter_m, pitch_m, blades,
                              constants: FittedPropellerConstants = _FITTED, series=None,
                              offsets: PropellerSeriesOffsets | None = None):
    """Static torque coefficient C_M of the empirical model fitted to measured data.

    ln C_M = c0 + c1·x + c2·x² + c3·ln(B/B_ref) + c4·ln(D/D_ref) + o_M(s),  x = ln(H/D)

    (the ``torque_*`` constants and series offsets; H/D and D clamped, ``series`` and
    ``offsets`` as in :func:`fitted_thrust_coefficient`).

    Returns
    -------
    float or array
        C_M [-], with M = C_M·ρ·n²·D⁵, n in rev/s (C_M = C_P/2π).
    """
    log = _fitted_log_coefficient(diameter_m, pitch_m, blades, constants, "torque")
    if series is not None:
        log = log + (offsets if offsets is not None else _SERIES).log_offsets(series)[1]
    return np.exp(log)[()]


def thrust(thrust_coeff, air_density_kg_m3, speed_rad_s, diameter_m):
    """Thrust of one propeller, eq 3.5: T = C_T·ρ·(ω/2π)²·D⁴ [N]."""
    rev_s = speed_rad_s / TWO_PI
    return thrust_coeff * air_density_kg_m3 * rev_s * rev_s * diameter_m**4


def torque(torque_coeff, air_density_kg_m3, speed_rad_s, diameter_m):
    """Drag torque of one propeller, eq 3.5: M = C_M·ρ·(ω/2π)²·D⁵ [N·m]."""
    rev_s = speed_rad_s / TWO_PI
    return torque_coeff * air_density_kg_m3 * rev_s * rev_s * diameter_m**5


def speed_for_thrust(thrust_n, thrust_coeff, air_density_kg_m3, diameter_m):
    """Rotor speed that produces a thrust, inverse of :func:`thrust` [rad/s].

    ω = 2π·sqrt(T / (ρ·D⁴·C_T))   (the thesis's N = 60·sqrt(T/(ρ·D⁴·C_T)) in rpm)
    """
    return TWO_PI * np.sqrt(thrust_n / (air_density_kg_m3 * diameter_m**4 * thrust_coeff))


def torque_for_thrust(thrust_n, thrust_coeff, torque_coeff, diameter_m):
    """Torque of a propeller while it produces a thrust: M = T·C_M·D / C_T [N·m].

    Same as :func:`torque` at :func:`speed_for_thrust`, without the square root.
    """
    return thrust_n * torque_coeff * diameter_m / thrust_coeff


# --- the speed (Reynolds) trend of the fitted model (issue 10) -------------------------
# C(ω) = C0·(X/X0)^a with X = n·D² clamped to [X_lo, X_hi]. With the clamped speed
# ω_c = clip(ω, ω_lo, ω_hi) and ω = 2π·X/D², X/X0 = ω_c/ω0: the functions take the three
# speeds ω0, ω_lo, ω_hi of the propeller (:func:`trend_speeds`). They are written for
# scalars and arrays alike (np.minimum/np.maximum/np.where), and compile under numba.


def trend_speeds(diameter_m, reference_nd2_m2_s, nd2_min_m2_s, nd2_max_m2_s):
    """Speeds ω0, ω_lo, ω_hi [rad/s] at which n·D² is X0, X_lo and X_hi: ω = 2π·X/D²."""
    d2 = diameter_m * diameter_m
    return (TWO_PI * reference_nd2_m2_s / d2, TWO_PI * nd2_min_m2_s / d2,
            TWO_PI * nd2_max_m2_s / d2)


def speed_trend_factor(speed_rad_s, reference_speed_rad_s, low_speed_rad_s, high_speed_rad_s,
                       exponent):
    """Factor C(ω)/C0 = (clip(ω, ω_lo, ω_hi)/ω0)^a of the speed trend [-]."""
    clipped = np.minimum(np.maximum(speed_rad_s, low_speed_rad_s), high_speed_rad_s)
    return (clipped / reference_speed_rad_s) ** exponent


def speed_for_thrust_trend(thrust_n, thrust_coeff, air_density_kg_m3, diameter_m,
                           reference_speed_rad_s, low_speed_rad_s, high_speed_rad_s, exponent):
    """Rotor speed that produces a thrust with C_T(ω) = C_T0·(clip(ω)/ω0)^a [rad/s].

    T(ω) = T0·(ω/ω0)^(2+a) between ω_lo and ω_hi (T0 = C_T0·ρ·n0²·D⁴, the thrust at
    ω0, eq 3.5), so ω = ω0·(T/T0)^(1/(2+a)) exactly; below ω_lo and above ω_hi C_T is
    constant and ω = ω_e·sqrt(T/T_e) with T_e the thrust at the end ω_e. Exact inverse of
    :func:`thrust` at C_T0·:func:`speed_trend_factor`.
    """
    t0 = thrust(thrust_coeff, air_density_kg_m3, reference_speed_rad_s, diameter_m)
    p = 2.0 + exponent
    t_lo = t0 * (low_speed_rad_s / reference_speed_rad_s) ** p
    t_hi = t0 * (high_speed_rad_s / reference_speed_rad_s) ** p
    middle = reference_speed_rad_s * (thrust_n / t0) ** (1.0 / p)
    low = low_speed_rad_s * np.sqrt(thrust_n / t_lo)
    high = high_speed_rad_s * np.sqrt(thrust_n / t_hi)
    return np.where(thrust_n > t_hi, high, np.where(thrust_n < t_lo, low, middle))
