"""The fitted model's speed (Reynolds) trend in the physics functions (issue 10):
C(ω) = C0·(clip(ω, ω_lo, ω_hi)/ω0)^a (physics.propeller), its closed-form hover inversion
and the Newton full-throttle root (physics.powertrain), each against a definition or a
brute-force root."""

import numpy as np
import pytest

from copterlab.physics import powertrain as pt
from copterlab.physics import propeller as prop
from copterlab.physics.constants import FittedPropellerConstants

C = FittedPropellerConstants()
D = 0.254  # 10 in
RHO = 1.225
W0, WLO, WHI = prop.trend_speeds(D, C.reference_nd2_m2_s, C.nd2_min_m2_s, C.nd2_max_m2_s)
CT0, CM0 = 0.11, 0.0075


def test_trend_speeds_are_the_n_d2_range():
    # ω = 2π·X/D²: n·D² back at the three speeds
    for w, x in ((W0, C.reference_nd2_m2_s), (WLO, C.nd2_min_m2_s), (WHI, C.nd2_max_m2_s)):
        assert w / (2 * np.pi) * D**2 == pytest.approx(x, rel=1e-15)


def test_factor_is_a_clamped_power_law():
    w = np.array([0.0, WLO / 2, WLO, W0, 2 * W0, WHI, 3 * WHI])
    f = prop.speed_trend_factor(w, W0, WLO, WHI, C.thrust_speed_exponent)
    expect = (np.clip(w, WLO, WHI) / W0) ** C.thrust_speed_exponent
    np.testing.assert_array_equal(f, expect)
    assert f[3] == 1.0  # C0 at X0
    assert f[0] == f[2] and f[-1] == f[-2]  # constant outside the data's range


@pytest.mark.parametrize("a", [C.thrust_speed_exponent, -0.2, 0.0])
def test_hover_inversion_is_exact(a):
    # thrust(C_T(ω), ω) at the closed-form ω gives T back, in all three pieces
    w = np.geomspace(WLO / 5, WHI * 5, 400)
    t = prop.thrust(CT0 * prop.speed_trend_factor(w, W0, WLO, WHI, a), RHO, w, D)
    back = prop.speed_for_thrust_trend(t, CT0, RHO, D, W0, WLO, WHI, a)
    np.testing.assert_allclose(back, w, rtol=4e-15, atol=0)


def _bisect_full_throttle(u, cm0, ke, kt, im0, rm, re, b):
    """Brute-force root of the voltage balance U = K_E·ω + R·(M(ω)/K_T + I_m0)."""
    r = rm + re

    def g(w):
        m = prop.torque(cm0 * prop.speed_trend_factor(w, W0, WLO, WHI, b), RHO, w, D)
        return ke * w + r * (m / kt + im0) - u

    lo, hi = 0.0, u / ke
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("kv", [100.0, 400.0, 775.0, 2300.0, 8000.0])
@pytest.mark.parametrize("b", [C.torque_speed_exponent, 0.3, -0.3])
def test_newton_root_against_bisection(kv, b):
    # ω_f from the Newton steps within 1e-12 of a 200-step bisection, over motors whose
    # full-throttle n·D² falls below, inside and above the data's range (and both signs)
    ke = 60 / (2 * np.pi * kv)
    for u in (3.7, 11.1, 22.2, 50.0):
        for rm in (0.02, 0.2):
            args = (u, CM0, RHO, D, ke, ke, 0.5, rm, 0.01, (W0, WLO, WHI, b))
            w = float(pt.full_throttle_speed_trend(*args))
            ref = _bisect_full_throttle(u, CM0, ke, ke, 0.5, rm, 0.01, b)
            assert w == pytest.approx(ref, rel=1e-12)


def test_newton_root_with_exponent_zero_is_the_closed_form():
    # b = 0: the constant-coefficient quadratic's root (Newton leaves it, to rounding)
    ke = 60 / (2 * np.pi * 775)
    args = (11.1, CM0, RHO, D, ke, ke, 0.5, 0.069, 0.0)
    w = pt.full_throttle_speed_trend(*args, (W0, WLO, WHI, 0.0))
    assert w == pytest.approx(pt.full_throttle_speed(*args), rel=1e-15)


def test_stopped_rotor():
    # supply below the no-load loss: 0, no NaN (0**b with b < 0 never formed)
    ke = 60 / (2 * np.pi * 775)
    w = pt.full_throttle_speed_trend(0.01, CM0, RHO, D, ke, ke, 0.5, 0.069, 0.0,
                                     (W0, WLO, WHI, C.torque_speed_exponent))
    assert w == 0.0


def test_design_twin_of_the_hover_inversion():
    # the design model's division-free twin (design/_twins.py, one log and two exp per
    # call) against the plain forms: same ω and M to rel 1e-13 in all three pieces
    from copterlab.design import _twins

    at, am = C.thrust_speed_exponent, C.torque_speed_exponent
    consts = _twins.trend_hover_constants(CT0, CM0, RHO, D, W0, WLO, WHI, at, am)
    for w in np.geomspace(WLO / 5, WHI * 5, 200):
        t = prop.thrust(CT0 * prop.speed_trend_factor(w, W0, WLO, WHI, at), RHO, w, D)
        m = prop.torque(CM0 * prop.speed_trend_factor(w, W0, WLO, WHI, am), RHO, w, D)
        tw, tm = _twins.rotor_for_thrust_trend(t, W0, WLO, WHI, *consts, 1 / (2 + at),
                                               (2 + am) / (2 + at))
        assert tw == pytest.approx(w, rel=1e-13) and tm == pytest.approx(m, rel=1e-13)
