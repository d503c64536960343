"""Physical constants and the thesis's model constants (Tables 1-2, section 3)."""

from dataclasses import dataclass

GRAVITY = 9.81
"""Gravitational acceleration used by the thesis [m/s²]."""

AIR_DENSITY_0C = 1.293
"""Air density at 0 °C and sea level, ρ0 of eq 3.2 [kg/m³]."""

SEA_LEVEL_AIR_DENSITY = 1.225
"""ISA sea-level air density (15 °C, 101325 Pa), the default of a thrust stand [kg/m³]."""


@dataclass(frozen=True)
class PropellerConstants:
    """Blade-element constants of the propeller model (thesis Table 2, eqs 3.3-3.5).

    Attributes
    ----------
    aspect_ratio : float
        Blade aspect ratio A [-].
    downwash_correction : float
        ε, correction of the geometric pitch angle [-].
    chord_ratio : float
        λ, mean chord correction [-].
    span_fraction : float
        ξ, effective radius fraction [-].
    oswald_efficiency : float
        e, Oswald efficiency of the blade [-].
    zero_lift_drag : float
        C_fd, zero-lift drag coefficient of the blade [-].
    zero_lift_angle_rad : float
        α0, zero-lift angle of attack [rad].
    lift_slope : float
        K0, lift-curve slope of the blade section [1/rad].
    """

    aspect_ratio: float = 5.0
    downwash_correction: float = 0.85
    chord_ratio: float = 0.75
    span_fraction: float = 0.55
    oswald_efficiency: float = 0.83
    zero_lift_drag: float = 0.015
    zero_lift_angle_rad: float = 0.0
    lift_slope: float = 6.11


@dataclass(frozen=True)
class FittedPropellerConstants:
    """Constants of the empirical static propeller model (``physics.propeller``,
    :func:`~copterlab.physics.propeller.fitted_thrust_coefficient`).

    ln C = c0 + c1·x + c2·x² + c3·ln(B/B_ref) + c4·ln(D/D_ref) for C_T (``thrust_*``) and
    C_M (``torque_*``), with x = ln(H/D); H/D and D are first clamped to the fitted range.
    The defaults are the fit to the 235 plausible propellers of the UIUC static set
    (volumes 1-3), :data:`copterlab.measured.propeller_fit.UIUC_FITTED_CONSTANTS`.

    Attributes
    ----------
    thrust_log_coeff, torque_log_coeff : float
        c0, ln C at H/D = 1, B = B_ref, D = D_ref [-].
    thrust_pitch_ratio_exponent, torque_pitch_ratio_exponent : float
        c1, slope in ln(H/D) [-].
    thrust_pitch_ratio_curvature, torque_pitch_ratio_curvature : float
        c2, curvature in ln(H/D) [-].
    thrust_blade_exponent, torque_blade_exponent : float
        c3, exponent of the blade count [-].
    thrust_diameter_exponent, torque_diameter_exponent : float
        c4, exponent of the diameter (the size, a Reynolds-number proxy) [-].
    reference_blades : float
        B_ref [-].
    reference_diameter_m : float
        D_ref [m] (10 in).
    pitch_ratio_min, pitch_ratio_max : float
        Range of H/D of the fitted propellers; H/D outside it is clamped [-].
    diameter_min_m, diameter_max_m : float
        Range of D of the fitted propellers; D outside it is clamped (in the size term
        only) [m].
    """

    thrust_log_coeff: float = -2.1032629
    thrust_pitch_ratio_exponent: float = 0.093569084
    thrust_pitch_ratio_curvature: float = -0.42351067
    thrust_blade_exponent: float = 0.57669372
    thrust_diameter_exponent: float = -0.12468986
    torque_log_coeff: float = -4.1984501
    torque_pitch_ratio_exponent: float = 1.5878582
    torque_pitch_ratio_curvature: float = 0.37231745
    torque_blade_exponent: float = 0.78669664
    torque_diameter_exponent: float = -0.29676131
    reference_blades: float = 2.0
    reference_diameter_m: float = 0.254
    pitch_ratio_min: float = 0.27272727
    pitch_ratio_max: float = 1.2857143
    diameter_min_m: float = 0.057
    diameter_max_m: float = 0.4826


@dataclass(frozen=True)
class AirframeConstants:
    """Geometry and material of the thesis's sized airframe (eqs 3.6-3.11).

    Attributes
    ----------
    arm_factor : float
        Arm length is ``arm_factor · D / sin(π/n)`` [-] (eq 3.6; 0.6 leaves 20 % tip clearance).
    arm_width_ratio : float
        Arm width l as a fraction of the propeller diameter [-] (l = D/8).
    arm_thickness_m : float
        Arm plate thickness d [m].
    material_density_kg_m3 : float
        Frame material density ρ_af [kg/m³] (carbon composite).
    mass_factor : float
        Allowance for fasteners, wiring and mounts applied to frame and component masses [-].
    """

    arm_factor: float = 0.6
    arm_width_ratio: float = 0.125
    arm_thickness_m: float = 0.010
    material_density_kg_m3: float = 1800.0
    mass_factor: float = 1.25


@dataclass(frozen=True)
class BodyDragConstants:
    """Body drag fit of eq 3.32: C_D(θ) = C_D1·(1 − sin³θ) + C_D2·(1 − cos³θ).

    Attributes
    ----------
    level : float
        C_D1, drag coefficient of the level body [-].
    tilted : float
        C_D2, drag coefficient added as the body tilts [-].
    """

    level: float = 3.0
    tilted: float = 1.5
