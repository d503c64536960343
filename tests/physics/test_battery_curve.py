"""The LiPo open-circuit voltage against the state of charge (physics.battery): 4.2 V per
cell full, strictly increasing in the charge, and its mean over the usable window is the
catalog's nominal voltage (so the mission's energy matches the design model's U_b·Q)."""

import numba
import numpy as np
import pytest
from scipy.integrate import quad

from copterlab import jit
from copterlab.physics import battery as b


@pytest.mark.parametrize("u_b, bmcf, cells", [(14.8, 0.2, 4), (11.1, 0.2, 3), (22.2, 0.1, 6),
                                              (7.4, 0.0, 2), (14.4, 0.3, 4), (15.2, 0.2, 4)])
def test_curve_is_full_at_4v2_rises_and_averages_to_the_nominal_voltage(u_b, bmcf, cells):
    assert b.lipo_series_cells(u_b) == cells
    k = b.lipo_curve_stretch(u_b, bmcf)
    assert k > 0.0
    # full charge: 4.2 V per cell, whatever the scaling (exact)
    assert b.open_circuit_voltage(1.0, cells, k) == pytest.approx(4.2 * cells, rel=1e-15)
    # strictly increasing in SoC on a fine grid (step 5e-4, the breakpoints among them)
    soc = np.linspace(0.0, 1.0, 2001)
    u = b.open_circuit_voltage(soc, cells, k)
    assert np.all(np.diff(u) > 0.0)
    # charge-average over the usable window SoC ∈ [BMCF, 1] = U_b: an independent adaptive
    # quadrature (breakpoints as points) within 1e-9
    integral, _ = quad(lambda s: float(b.open_circuit_voltage(s, cells, k)), bmcf, 1.0,
                       points=b.LIPO_REST_SOC[(b.LIPO_REST_SOC > bmcf)
                                              & (b.LIPO_REST_SOC < 1.0)],
                       epsabs=0.0, epsrel=1e-13, limit=200)
    assert integral / (1.0 - bmcf) == pytest.approx(u_b, rel=1e-9)
    # the closed form used for the scaling agrees with the quadrature on the raw curve
    raw, _ = quad(lambda s: float(b.lipo_rest_cell_voltage(s)), bmcf, 1.0,
                  points=b.LIPO_REST_SOC[(b.LIPO_REST_SOC > bmcf) & (b.LIPO_REST_SOC < 1.0)],
                  epsabs=0.0, epsrel=1e-13, limit=200)
    assert b.lipo_rest_mean_cell_voltage(bmcf) == pytest.approx(raw / (1.0 - bmcf), rel=1e-12)


def test_typical_curve_values_and_clamping():
    # the published rest chart: 4.20 V full, 3.84 V at 50 %, 3.27 V empty; linear between
    # breakpoints (3.825 V halfway between 45 % and 50 %); constant outside [0, 1]
    assert b.lipo_rest_cell_voltage(1.0) == 4.2
    assert b.lipo_rest_cell_voltage(0.5) == pytest.approx(3.84, abs=1e-12)
    assert b.lipo_rest_cell_voltage(0.475) == pytest.approx(3.83, abs=1e-12)
    assert b.lipo_rest_cell_voltage(0.0) == pytest.approx(3.27, abs=1e-12)
    assert b.lipo_rest_cell_voltage(1.3) == 4.2
    assert b.lipo_rest_cell_voltage(-0.2) == pytest.approx(3.27, abs=1e-12)
    # a nominal 3.7 V per cell is below the rest chart's mean (3.916 V over [0.2, 1]): the
    # drop below 4.2 V is stretched, k = (4.2 − 3.7)/(4.2 − 3.916) = 1.760
    assert b.lipo_rest_mean_cell_voltage(0.2) == pytest.approx(3.9159375, abs=1e-12)
    assert b.lipo_curve_stretch(14.8, 0.2) == pytest.approx(0.5 / (4.2 - 3.9159375), rel=1e-12)


def test_compiled_curve_is_the_numpy_curve():
    k = b.lipo_curve_stretch(14.8, 0.2)

    @numba.njit
    def f(s):
        return jit.open_circuit_voltage(s, 4.0, k)

    for s in (0.0, 0.123, 0.2, 0.5, 0.77, 1.0, 1.2):
        assert f(s) == pytest.approx(float(b.open_circuit_voltage(s, 4, k)), rel=1e-15)
