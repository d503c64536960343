"""Payload and maximum pitch (thesis eqs 3.26-3.27), ``copterlab.physics.performance``.

References: closed forms (a quadrotor of 1 kg with 4 × 5 N of full-throttle thrust lifts
20/9.81 − 1 = 1.0387 kg and tilts to acos(9.81/20) = 1.0577 rad), the force balance
n·T_max·cos θ_max = m·g, and the thesis program's zero payload and pitch for a set that
cannot hover. (That the functions compile under numba.njit was checked by hand; a test
would spend ~5-15 s compiling on the shared machine.)
"""

import math

import numpy as np
import pytest

from copterlab.physics.performance import lift_ratio, max_pitch, payload_mass


def test_closed_form_quadrotor():
    assert lift_ratio(5.0, 4, 1.0, 9.81) == pytest.approx(20 / 9.81, rel=1e-15)
    assert payload_mass(5.0, 4, 1.0, 9.81) == pytest.approx(20 / 9.81 - 1.0, rel=1e-15)
    assert max_pitch(5.0, 4, 1.0, 9.81) == pytest.approx(math.acos(9.81 / 20), rel=1e-15)


def test_force_balance_at_max_pitch():
    # vertical component of the full-throttle thrust carries the weight at θ_max
    thrust = np.array([2.0, 5.0, 13.68])
    mass = np.array([0.5, 1.2, 0.781])
    theta = max_pitch(thrust, 4, mass, 9.81)
    assert np.allclose(4 * thrust * np.cos(theta), mass * 9.81, rtol=1e-13)
    # and the payload is what the lift carries on top of the mass
    assert np.allclose((mass + payload_mass(thrust, 4, mass, 9.81)) * 9.81, 4 * thrust,
                       rtol=1e-13)


@pytest.mark.parametrize("thrust", [0.0, 2.0, 2.4525])  # 4·2.4525 N = 1 kg·9.81 m/s²
def test_cannot_hover_gives_zero(thrust):
    # saturation: n·T_max ≤ m·g leaves zero payload and zero pitch (never negative, no NaN)
    assert payload_mass(thrust, 4, 1.0, 9.81) == 0.0
    assert max_pitch(thrust, 4, 1.0, 9.81) == 0.0
