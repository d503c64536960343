"""The forward speed at the maximum pitch without trigonometric functions
(physics.drag.forward_speed_at_max_pitch) against eq 3.33 at θ_max = acos(1/L) (eq 3.27),
computed with np.arccos, np.tan, np.sin and np.cos."""

import numpy as np
import pytest

from copterlab.physics import drag, performance


def test_agrees_with_the_trigonometric_form():
    rng = np.random.default_rng(3)
    ratio = np.concatenate([1.0 + 10.0 ** rng.uniform(-9.0, 1.0, 20_000), [1.5, 2.0, 7.0]])
    mass = rng.uniform(0.3, 30.0, ratio.size)
    rotors = 4.0
    g = 9.81
    t_max = ratio * mass * g / rotors
    theta = performance.max_pitch(t_max, rotors, mass, g)
    reference = drag.forward_speed(theta, mass, 1.225, 0.05, g, 1.0, 0.4)
    speed = drag.forward_speed_at_max_pitch(performance.lift_ratio(t_max, rotors, mass, g),
                                            mass, 1.225, 0.05, g, 1.0, 0.4)
    # the trigonometric form loses precision near L = 1 (acos(1 − δ) is ill-conditioned:
    # an ulp of 1/L moves θ by about 1e-16/θ), the algebraic one does not; so the bound
    # grows as 1/(L − 1) there: 1.4e-13 measured at L − 1 = 1e-4, 1.6e-15 beyond L = 1.01
    bound = 2e-15 + 2e-17 / (ratio - 1.0)
    assert (np.abs(speed / reference - 1.0) <= bound).all()


def test_closed_form_at_sixty_degrees():
    # L = 2: θ_max = 60°, tan = √3, sin = √3/2, cos = 1/2 (eq 3.32, eq 3.33)
    cd = 1.0 * (1.0 - (np.sqrt(3.0) / 2.0) ** 3) + 0.4 * (1.0 - 0.125)
    expected = np.sqrt(2.0 * 2.0 * 9.81 * np.sqrt(3.0) / (1.225 * 0.05 * cd))
    assert drag.forward_speed_at_max_pitch(2.0, 2.0, 1.225, 0.05, 9.81, 1.0, 0.4) == \
        pytest.approx(expected, rel=1e-15)


def test_zero_where_it_cannot_hover():
    speed = drag.forward_speed_at_max_pitch(np.array([0.5, 1.0, 1.0 + 1e-15]), 1.0, 1.225,
                                            0.05, 9.81)
    assert speed[0] == speed[1] == 0.0 and 0.0 < speed[2] < 0.01
    assert np.isfinite(speed).all()
