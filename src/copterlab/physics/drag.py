"""Body drag and the steady forward speed at a pitch angle (thesis eqs 3.31, 3.32, 3.33)."""

import numpy as np

from copterlab.physics.constants import BodyDragConstants

_THESIS = BodyDragConstants()


def drag_coefficient(pitch_rad, level=_THESIS.level, tilted=_THESIS.tilted):
    """Body drag coefficient at a tilt, eq 3.32: C_D1·(1 − sin³θ) + C_D2·(1 − cos³θ) [-]."""
    return drag_coefficient_sin_cos(np.sin(pitch_rad), np.cos(pitch_rad), level, tilted)


def drag_coefficient_sin_cos(sin_pitch, cos_pitch, level=_THESIS.level,
                             tilted=_THESIS.tilted):
    """Eq 3.32 from sin θ and cos θ: C_D1·(1 − sin³θ) + C_D2·(1 − cos³θ) [-]."""
    s = sin_pitch
    c = cos_pitch
    return level * (1.0 - s * s * s) + tilted * (1.0 - c * c * c)


def forward_speed(pitch_rad, mass_kg, air_density_kg_m3, area_m2, gravity_m_s2,
                  level=_THESIS.level, tilted=_THESIS.tilted):
    """Steady level-flight speed at a constant pitch, eq 3.33 [m/s].

    The horizontal thrust m·g·tanθ balances the drag ½·ρ·V²·S·C_D(θ):
    V(θ) = sqrt(2·m·g·tanθ / (ρ·S·C_D(θ))), the whole expression under the root.

    Parameters
    ----------
    pitch_rad : float or array
        Tilt of the thrust from vertical θ ∈ [0, π/2) [rad].
    mass_kg : float or array
        Vehicle mass m [kg].
    air_density_kg_m3 : float or array
        ρ [kg/m³].
    area_m2 : float or array
        Reference area S of eqs 3.10, 3.11 [m²].
    gravity_m_s2 : float
        g [m/s²].
    """
    return np.sqrt(2.0 * mass_kg * gravity_m_s2 * np.tan(pitch_rad)
                   / (air_density_kg_m3 * area_m2 * drag_coefficient(pitch_rad, level, tilted)))


def forward_speed_at_max_pitch(lift_ratio, mass_kg, air_density_kg_m3, area_m2, gravity_m_s2,
                               level=_THESIS.level, tilted=_THESIS.tilted):
    """The forward speed of eq 3.33 at the maximum pitch θ_max = acos(1/L) of eq 3.27, from
    the lift ratio L = n·T_max/(m·g) > 1 [m/s]; 0 where L ≤ 1 (the build cannot hover).

    The same equation as ``forward_speed(max_pitch(...), ...)`` without trigonometric
    functions: cos θ_max = 1/L, tan θ_max = sqrt((L − 1)·(L + 1)) (L − 1 is exact near
    L = 1, so a small θ_max keeps its precision), sin θ_max = tan θ_max·cos θ_max. Agrees
    with the trigonometric form to a few ulp (tests/physics/test_drag.py).

    Parameters
    ----------
    lift_ratio : float or array
        L = n·T_max/(m·g) [-] (``physics.performance.lift_ratio``).
    mass_kg, air_density_kg_m3, area_m2, gravity_m_s2, level, tilted
        As for :func:`forward_speed`.
    """
    can = lift_ratio > 1.0
    ratio = np.where(can, lift_ratio, 2.0)  # any L > 1: the result is replaced by 0
    c = 1.0 / ratio
    t = np.sqrt((ratio - 1.0) * (ratio + 1.0))
    drag = drag_coefficient_sin_cos(t * c, c, level, tilted)  # eq 3.32
    return np.where(can, np.sqrt(2.0 * mass_kg * gravity_m_s2 * t
                                 / (air_density_kg_m3 * area_m2 * drag)), 0.0)
