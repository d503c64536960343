"""The fitted model's speed trend in the one design chain (issue 10): rows without a trend
take exactly the constant-coefficient arithmetic inside the trend-enabled kernels, and the
search and one-build evaluation agree on a trend propeller (docs/measured-data.md, "The
speed trend in the default model")."""

import numpy as np
import pytest

from catalog_subset import thesis_subset
from copterlab.catalog import load_catalog
from copterlab.design import _kernels as K
from copterlab.design.evaluate import evaluate_build
from copterlab.design.options import DesignOptions
from copterlab.design.search import search

THESIS = load_catalog()


SMALL = thesis_subset(batteries=[32, 12, 28], escs=[1, 6, 37], motors=[37, 41, 3, 17],
                propellers=[20, 3, 19, 27])


def _zero_trend(trend_rows, d, ct, cm, rho):
    """A PropTrend whose every row has no trend (ω0 = 0): the kernels compiled with the
    trend's branches, every propeller on the constant path."""
    z = np.zeros(len(d))
    return K.PropTrend(z, z, z, z, z, np.ascontiguousarray(ct, float),
                       np.ascontiguousarray(cm, float), z, z, z, z, z, z, 0.5, 1.0)


def _digest(result):
    out = []
    for n, r in sorted(result.rotors.items()):
        out.append((n, dict(r.rejected_by_check), r.feasible_sets,
                    {k: (v.battery, v.esc, v.motor, v.propeller, tuple(v.metrics.values()))
                     for k, v in r.best.items() if v is not None}))
    return out


def test_rows_without_a_trend_are_bit_identical_in_the_trend_kernel(monkeypatch):
    # formula coefficients (no trend: kernel without the branches) against the same search
    # with a PropTrend of ω0 = 0 rows (kernel with them): equal to the last bit
    options = DesignOptions(propeller_coefficients="formula")
    plain = _digest(search(SMALL, rotors=(4,), options=options))
    monkeypatch.setattr(K, "propeller_trend", _zero_trend)
    branched = _digest(search(SMALL, rotors=(4,), options=options))
    assert branched == plain


def test_full_throttle_table_mixed_rows():
    # per row: ω0 = 0 takes the closed form bit for bit, a trend row the Newton root
    d = np.array([0.254, 0.254])
    ct, cm = np.array([0.11, 0.11]), np.array([0.0075, 0.0075])
    wk = 2 * np.pi / np.sqrt(1.225 * d**4 * ct)
    mk = cm * d / ct
    one = np.ones(2)
    plain = K.Propellers(d, ct, cm, wk, mk, one, one, one, one)
    w0, wlo, whi = (np.array([0.0, x]) for x in (2 * np.pi * 3.66 / d[1]**2,
                                                  2 * np.pi * 0.2 / d[1]**2,
                                                  2 * np.pi * 19.0 / d[1]**2))
    trend = K.propeller_trend(np.array([[0.0] * 5, [0.1, -0.05, 3.66, 0.2, 19.0]]), d, ct, cm,
                              1.225)
    assert trend.w0[1] == pytest.approx(w0[1]) and trend.whi[1] == pytest.approx(whi[1])
    mixed = plain._replace(trend=trend)
    motor = K.Motors(*(np.array([x]) for x in (0.0123, 0.0123, 1 / 0.0123, 0.5, 0.069,
                                               3000.0, 0.1, 1.0)))
    args = (np.array([11.1, 22.2]), np.array([0.0, 0.01]))
    a = K.full_throttle_table(*args, plain, motor, 1.225, None)
    b = K.full_throttle_table(*args, mixed, motor, 1.225, None)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x[..., 0], y[..., 0])
        assert np.all(np.abs(x[..., 1] / y[..., 1] - 1) > 1e-4)  # the trend row differs


def test_search_and_evaluate_agree_on_a_trend_propeller():
    # default mode (fitted model with the trend): every pick re-evaluated one build at a time
    # gives the search's metrics (the same inlined chain; docs/design-model.md: rel 1e-9)
    options = DesignOptions()
    result = search(SMALL, rotors=(4,), options=options)
    picks = [v for v in result.rotors[4].best.values() if v is not None]
    assert picks
    for v in picks:
        b = evaluate_build(SMALL, v.battery, v.esc, v.motor, v.propeller, 4, options)
        for name, value in v.metrics.items():
            assert b.metrics_dict()[name] == pytest.approx(value, rel=1e-9, abs=1e-12), name
