"""Tabulated propeller coefficients: interpolation and the steady-speed root.

References: the closed forms of eq 3.5 (``propeller.speed_for_thrust``) and of the
full-throttle quadratic (``powertrain.full_throttle_speed``) for a one-point table, and the
defining equation a·ω + b·C(ω)·ω² = c itself (residual) for real tables.
"""

import math

import numba
import numpy as np
import pytest

from copterlab.physics import coefficient_table as ct
from copterlab.physics import propeller as prop
from copterlab.physics.powertrain import full_throttle_speed

RHO, D = 1.2, 0.254


def _residual(a, b, c, speeds, coeffs, w):
    return a * w + b * np.interp(w, speeds, coeffs) * w * w - c


def test_one_point_table_is_the_closed_form_of_eq_3_5():
    speeds, coeffs = np.array([0.0]), np.array([0.11])
    for thrust in (0.0, 0.3, 4.5, 17.0):
        w = ct.speed_for_thrust_table(thrust, RHO, D, speeds, coeffs, 1)
        ref = prop.speed_for_thrust(thrust, 0.11, RHO, D)
        assert w == pytest.approx(ref, rel=1e-14, abs=0.0)


def test_one_point_table_is_the_full_throttle_quadratic():
    speeds, coeffs = np.array([0.0]), np.array([0.0072])
    args = (11.1, RHO, D, 0.0123, 0.0123, 0.6, 0.08, 0.01)
    w = ct.full_throttle_speed_table(*args, speeds, coeffs, 1)
    ref = full_throttle_speed(11.1, 0.0072, RHO, D, 0.0123, 0.0123, 0.6, 0.08, 0.01)
    assert w == pytest.approx(float(ref), rel=1e-14)
    # a supply below the no-load loss turns nothing (as the closed form)
    assert ct.full_throttle_speed_table(0.04, *args[1:], speeds, coeffs, 1) == 0.0


@pytest.mark.parametrize("seed", range(20))
def test_root_solves_the_equation_on_random_tables(seed):
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 30))
    speeds = np.cumsum(rng.uniform(5.0, 80.0, k))
    coeffs = rng.uniform(0.02, 0.2, k)  # noisy, non-monotonic: the hard case
    for a in (0.0, 0.012):
        b = RHO * D**4 / (4 * math.pi**2)
        for c in rng.uniform(0.0, 1.5, 10) * (a * speeds[-1] + b * coeffs[-1] * speeds[-1]**2):
            w = ct.first_speed_root(a, b, c, speeds, coeffs, k)
            assert math.isfinite(w) and w >= 0.0
            assert abs(_residual(a, b, c, speeds, coeffs, w)) <= 1e-12 * max(c, 1e-300)
            # first root: the left side stays below c on a fine grid below w
            grid = np.linspace(0.0, w, 2001)[:-1]
            assert np.all(_residual(a, b, c, speeds, coeffs, grid) < 1e-12 * c)


def test_clamped_ends_use_the_end_coefficients():
    speeds = np.array([300.0, 600.0, 900.0])
    coeffs = np.array([0.08, 0.10, 0.12])
    low = prop.thrust(0.08, RHO, 150.0, D)  # below the first point: C_T(300)
    high = prop.thrust(0.12, RHO, 1500.0, D)  # above the last: C_T(900)
    assert ct.speed_for_thrust_table(low, RHO, D, speeds, coeffs, 3) == pytest.approx(150.0)
    assert ct.speed_for_thrust_table(high, RHO, D, speeds, coeffs, 3) == pytest.approx(1500.0)
    mid = prop.thrust(0.09, RHO, 450.0, D)  # C_T(450) = 0.09 by interpolation
    assert ct.speed_for_thrust_table(mid, RHO, D, speeds, coeffs, 3) == pytest.approx(450.0)


def test_interpolation_equals_numpy_interp():
    speeds = np.array([100.0, 250.0, 400.0, 800.0, 0.0, 0.0])
    values = np.array([0.1, 0.14, 0.12, 0.13, 9.0, 9.0])
    for w in (0.0, 100.0, 180.0, 250.0, 399.0, 799.9, 800.0, 1e4):
        assert ct.table_coefficient(w, speeds, values, 4) == pytest.approx(
            np.interp(w, speeds[:4], values[:4]), rel=1e-15)


def test_compiled_and_python_give_the_same_root():
    from copterlab.jit import first_speed_root

    @numba.njit
    def root(a, b, c, speeds, coeffs, k):
        return first_speed_root(a, b, c, speeds, coeffs, k)

    speeds = np.array([200.0, 320.0, 330.0, 700.0, 1100.0])
    coeffs = np.array([0.14, 0.02, 0.15, 0.11, 0.10])  # a steep, merged low-speed point
    b = RHO * D**4 / (4 * math.pi**2)
    for c in (0.01, 0.4, 0.5, 2.0, 9.0, 40.0):
        assert root(0.0, b, c, speeds, coeffs, 5) == ct.first_speed_root(0.0, b, c, speeds,
                                                                        coeffs, 5)


def test_steepest_uiuc_table_solves(shared_data_dir):
    """The UIUC file's steepest merged table (C_P jumps by a factor ~2 between two nearly
    equal speeds) still gives roots that satisfy the equation."""
    from copterlab.measured.uiuc import read_uiuc

    data = read_uiuc(shared_data_dir / "measured" / "uiuc_static_propellers.csv")
    m = data.propeller("gwsdd 5.0x4.3 - 2")
    b = RHO * m.diameter_m**5 / (4 * math.pi**2) * 0.05 / 0.006
    speeds, coeffs = m.speed_rad_s, m.torque_coeff
    for u in np.linspace(0.5, 12.0, 40):
        w = ct.first_speed_root(0.006, b, u, speeds, coeffs, speeds.size)
        assert abs(_residual(0.006, b, u, speeds, coeffs, w)) <= 1e-12 * u


def test_first_root_inside_a_segment_where_the_coefficient_falls_steeply():
    """When C falls faster than ω⁻², b·C(ω)·ω² rises above c and falls back within one
    segment: the first root lies inside it, though the table points straddle no root.
    Toy case a = 0, b = 1, C from 0.2 to 0.01 over 100-200 rad/s, c = 2200: h is the cubic
    −0.0019·ω³ + 0.39·ω² − 2200, whose first root is 110.593 rad/s (from numpy.roots)."""
    speeds, coeffs = np.array([100.0, 200.0]), np.array([0.2, 0.01])
    ref = min(r.real for r in np.roots([-0.0019, 0.39, 0.0, -2200.0])
              if abs(r.imag) < 1e-9 and 100.0 < r.real < 200.0)
    w = ct.first_speed_root(0.0, 1.0, 2200.0, speeds, coeffs, 2)
    assert w == pytest.approx(ref, rel=1e-12)
    assert w == pytest.approx(110.593, abs=0.001)
    # the merged-point table of test_compiled_and_python_give_the_same_root at c = 0.72:
    # the root is in the first segment (206.35 rad/s), not after the dip (322.7 rad/s)
    speeds = np.array([200.0, 320.0, 330.0, 700.0, 1100.0])
    coeffs = np.array([0.14, 0.02, 0.15, 0.11, 0.10])
    b = RHO * D**4 / (4 * math.pi**2)
    w = ct.first_speed_root(0.0, b, 0.72, speeds, coeffs, 5)
    assert w == pytest.approx(206.35, abs=0.01)
    assert abs(_residual(0.0, b, 0.72, speeds, coeffs, w)) <= 1e-12


@pytest.mark.parametrize("seed", range(20))
def test_first_root_on_tables_with_steep_drops(seed):
    """Coefficients log-uniform over a factor 50 between close speeds: the left side is
    non-monotonic inside segments; the root must be the first crossing on a fine grid."""
    rng = np.random.default_rng(100 + seed)
    k = int(rng.integers(2, 12))
    speeds = np.cumsum(rng.uniform(5.0, 60.0, k)) + 50.0
    coeffs = np.exp(rng.uniform(np.log(0.004), np.log(0.2), k))
    b = 1.0
    top = float(np.max(b * np.interp(np.linspace(0, speeds[-1], 20001), speeds, coeffs)
                       * np.linspace(0, speeds[-1], 20001)**2))
    for a in (0.0, 0.5):
        for c in rng.uniform(0.01, 1.2, 12) * top:
            w = ct.first_speed_root(a, b, c, speeds, coeffs, k)
            assert abs(_residual(a, b, c, speeds, coeffs, w)) <= 1e-11 * c
            grid = np.linspace(0.0, w, 20001)[:-1]
            assert np.all(_residual(a, b, c, speeds, coeffs, grid) < 1e-12 * c)
