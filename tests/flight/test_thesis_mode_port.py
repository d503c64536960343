"""Thesis mode against a port of the spec's "What appendix G actually does", written here.

The spec (flight.md) quotes an independent port at max |x| ≈ 0.63 m, |y| ≈ 0.26 m,
|z| ≈ 2.8 cm; copterlab's thesis mode gives 0.604 / 0.213 / 0.0291 m. The spec does not
say how that port sampled the program's two-step mean, so its figures are a loose
reference. This module ports the listed behaviour once more, in plain numpy and straight
from the spec's text and Tables 25-27 (no copterlab kernel, controller, mixer or
trajectory code), with the sampling written out: the linearised plant (eqs 4.30-4.31),
controller at 100 Hz, each step integrated over 2·dt from the current state with frozen
inputs by RK4 at 1 ms and the state set to the mean of the 21 samples; the integral as a
plain sum; reference velocity and acceleration as backward differences of the 100 Hz
position samples; commanded attitude rates as backward differences of the clipped
commands; ψ_d = ψ0; per-scalar clipping; the start-up ramp ω = ω_d·(1 − e^(−t/T_m)) with
the program's allocation u = M·(M⁻¹·u_c) = u_c (so the wrench is (f_d, τ_d) times the ramp
factor squared, negative ω_d² included); no rotor-speed limits; f_min = 0.1·m·g.

It gives the kernel's errors to the last bit (measured difference ≤ 1.1e-16 m; tested to
1e-9 m): the 0.213 m y error is what the spec's listed behaviour produces. The quoted
0.26 m is 22 % above it and outside what other readings of the sampling give (0.204 m
with 3 samples per mean at a 100 Hz plant, 0.213 m at 1 kHz, 0.224 m with an ideal fixed
step instead of the mean; docs/flight.md), so the quoted port differed elsewhere.
"""

import math

import numpy as np
import pytest

from copterlab.flight.simulate import simulate

# Table 25 / 26 (spec flight.md)
M, G = 1.3420, 9.81
J = (0.0034, 0.0054, 0.0050)
F_MAX, F_MIN = 68.9839, 0.1 * 1.3420 * 9.81  # the program's f_min
THETA_MAX, T_M, ARM = 1.4299, 0.09, 0.1829
C_T, C_M = 1.4865e-7, 2.925e-9  # eq 4.23 [N/rpm²], [N·m/rpm²]
# Table 25's τ_max as the program computed them (printed 12.6172 and 0.6787 N·m): f_max·l
# and f_max·c_M/(2·c_T); the pitch torque reaches its limit at the corners.
TAU_XY, TAU_Z = F_MAX * ARM, 0.5 * F_MAX * C_M / C_T
KP, KD, KI = (16.0, 16.0, 64.0), (8.0, 8.0, 160.0), (0.01, 0.01, 0.4)
KPA, KDA = (0.273, 0.435, 0.405), (0.0607, 0.0967, 0.0900)
DT, H = 0.01, 0.001  # controller step, RK4 sub-step


def _square(t):
    """Table 27: z_d = −10 m, 2 m/s legs of 5 s around a 10 m square."""
    if t < 5:
        return 2 * t, 0.0, -10.0
    if t < 10:
        return 10.0, 2 * (t - 5), -10.0
    if t < 15:
        return 10 - 2 * (t - 10), 10.0, -10.0
    return 0.0, max(10 - 2 * (t - 15), 0.0), -10.0


def _body(s, f, tx, ty, tz):
    """Eqs 4.30-4.31 (ψ enters ẍ, ÿ): s = position, velocity, (φ, θ, ψ), their rates."""
    phi, theta, psi = s[6], s[7], s[8]
    sp, cp = math.sin(psi), math.cos(psi)
    return (s[3], s[4], s[5],
            G * (phi * sp + theta * cp), G * (-phi * cp + theta * sp), f / M - G,
            s[9], s[10], s[11],
            tx / J[0], ty / J[1], (tz - s[9] * s[10] * (J[1] - J[0])) / J[2])


def _rk4(x, f, tx, ty, tz):
    k1 = _body(x, f, tx, ty, tz)
    k2 = _body([a + 0.5 * H * b for a, b in zip(x, k1, strict=True)], f, tx, ty, tz)
    k3 = _body([a + 0.5 * H * b for a, b in zip(x, k2, strict=True)], f, tx, ty, tz)
    k4 = _body([a + H * b for a, b in zip(x, k3, strict=True)], f, tx, ty, tz)
    return [a + H / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True)]


def _clip(x, a):
    return min(max(x, -a), a)


def port(duration_s=20.0):
    """Max |error| per axis [m] at the 100 Hz instants and the end."""
    steps = int(round(duration_s / DT))
    ref = np.array([_square(k * DT) for k in range(steps + 1)])
    vel = np.diff(np.vstack([ref[:1], ref]), axis=0) / DT  # backward, first = 0
    acc = np.diff(np.vstack([np.zeros((1, 3)), vel]), axis=0) / DT
    s = np.zeros(12)
    s[2] = -10.0
    integral = np.zeros(3)
    prev = None
    worst = np.zeros(3)
    for k in range(steps):
        t = k * DT
        e = ref[k] - s[0:3]
        worst = np.maximum(worst, np.abs(e))
        integral += e
        a = acc[k] + np.array(KD) * (vel[k] - s[3:6]) + np.array(KP) * e + np.array(KI) * integral
        psi_d = 0.0
        phi_d = _clip((a[0] * math.sin(psi_d) - a[1] * math.cos(psi_d)) / G, THETA_MAX)
        theta_d = _clip((a[0] * math.cos(psi_d) + a[1] * math.sin(psi_d)) / G, THETA_MAX)
        mid, half = 0.5 * (F_MIN + F_MAX), 0.5 * (F_MAX - F_MIN)
        f = _clip(M * (G + a[2]) - mid, half) + mid
        cmd = np.array([phi_d, theta_d, psi_d])
        rates = np.zeros(3) if prev is None else (cmd - prev) / DT
        prev = cmd
        err = cmd - s[6:9]
        err[2] = math.atan2(math.sin(err[2]), math.cos(err[2]))
        tau = np.array(KPA) * err + np.array(KDA) * (rates - s[9:12])
        tau = [_clip(tau[0], TAU_XY), _clip(tau[1], TAU_XY), _clip(tau[2], TAU_Z)]
        ramp = (1.0 - math.exp(-t / T_M)) ** 2  # ω = ω_d·(1 − e^(−t/T_m)), wrench ∝ ω²
        f, tau = ramp * f, [ramp * x for x in tau]
        x = list(s)
        total = list(s)
        count = int(round(2 * DT / H))
        for _ in range(count):
            x = _rk4(x, f, tau[0], tau[1], tau[2])
            total = [a + b for a, b in zip(total, x, strict=True)]
        s = np.array(total) / (count + 1)
    return np.maximum(worst, np.abs(ref[steps] - s[0:3]))


@pytest.fixture(scope="module")
def port_errors():
    return port()


def test_thesis_mode_equals_the_port_of_the_spec(port_errors):
    # Reference: the port above. Tolerance 1e-9 m: the two differ only in rounding (the
    # kernel allocates through the mixer and back, M·(M⁻¹·u_c)).
    r = simulate(controller="thesis", mode="thesis", record=False)
    np.testing.assert_allclose(r.max_abs_error_m, port_errors, rtol=0, atol=1e-9)
    # the values of docs/flight.md, to their printed rounding
    documented = np.array([0.604, 0.213, 0.0291])
    assert np.all(np.abs(r.max_abs_error_m - documented) <= [5e-4, 5e-4, 5e-5])


def test_the_quoted_port_figures_are_a_loose_reference(port_errors):
    # The spec's "≈ 0.63 / 0.26 m / 2.8 cm": z within its 3 cm claim, x within 5 %, y
    # 18 % below it and inside the spread of the sampling readings (0.204-0.224 m, module
    # docstring), not at 0.26 m.
    x, y, z = port_errors
    assert z < 0.03
    assert x == pytest.approx(0.63, rel=0.05)
    assert 0.20 < y < 0.23
