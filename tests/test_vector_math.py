"""copterlab.vector_math against libm (``math.exp``, ``math.log``: correctly rounded or
within 1 ulp on glibc): the error bounds its docstring states, and the special values."""

import math

import numba
import numpy as np
import pytest

from copterlab import vector_math


def _elementwise(fn):
    """``fn`` applied to every element of a 1-D array, in a compiled loop (as the search
    kernel calls it)."""

    @numba.njit
    def apply(x):
        out = np.empty_like(x)
        for q in range(x.shape[0]):
            out[q] = fn(x[q])
        return out

    return apply


_exp_all = _elementwise(vector_math.exp)
_log_all = _elementwise(vector_math.log)
_acos_all = _elementwise(vector_math.acos)


def _ulps(value, reference):
    return np.abs(value - reference) / np.array([math.ulp(r) for r in reference])


def test_exp_within_2_ulp():
    rng = np.random.default_rng(11)
    y = np.concatenate([rng.uniform(-708.0, 708.0, 100_000), rng.uniform(-1.0, 1.0, 100_000),
                        rng.uniform(-1e-6, 1e-6, 10_000), np.arange(-708.0, 708.5, 0.5)])
    reference = np.array([math.exp(v) for v in y])
    assert _ulps(_exp_all(y), reference).max() <= 2.0


def test_log_within_3_ulp():
    rng = np.random.default_rng(12)
    x = np.concatenate([10.0 ** rng.uniform(-300.0, 300.0, 100_000),
                        rng.uniform(0.5, 2.0, 100_000), 1.0 + rng.uniform(-1e-6, 1e-6, 10_000),
                        rng.uniform(1e-320, 2e-308, 10_000), 2.0 ** np.arange(-1074.0, 1024.0)])
    reference = np.array([math.log(v) for v in x])
    ulps = _ulps(_log_all(x), reference)
    assert ulps[reference != 0.0].max() <= 3.0
    assert _log_all(np.array([1.0]))[0] == 0.0


def test_special_values_as_libm():
    y = np.array([math.nan, math.inf, -math.inf, 709.0, 1e308, -709.0, -1e308, 0.0])
    e = _exp_all(y)
    assert math.isnan(e[0])
    assert e[1:5].tolist() == [math.inf, 0.0, math.inf, math.inf]
    assert e[5:].tolist() == [0.0, 0.0, 1.0]
    x = np.array([math.nan, -1.0, -math.inf, 0.0, -0.0, math.inf])
    v = _log_all(x)
    assert np.isnan(v[:3]).all()
    assert v[3:].tolist() == [-math.inf, -math.inf, math.inf]


@pytest.mark.parametrize("y", [-700.0, -20.0, -0.3, 0.0, 0.7, 35.0, 700.0])
def test_exp_log_round_trip(y):
    x = _exp_all(np.array([y]))[0]
    assert x == pytest.approx(math.exp(y), rel=4.5e-16)
    assert _log_all(np.array([x]))[0] == pytest.approx(y, rel=1e-15, abs=1e-15)


def test_acos_within_2_ulp():
    rng = np.random.default_rng(13)
    x = np.concatenate([rng.uniform(-1.0, 1.0, 200_000),
                        1.0 - 10.0 ** rng.uniform(-16, 0, 50_000),
                        -1.0 + 10.0 ** rng.uniform(-16, 0, 20_000),
                        0.5 + rng.uniform(-1e-6, 1e-6, 10_000),
                        10.0 ** rng.uniform(-300, 0, 10_000), [0.0, -0.0, 0.5, -0.5, 1.0, -1.0]])
    reference = np.array([math.acos(v) for v in x])
    value = _acos_all(x)
    exact_zero = reference == 0.0
    assert (value[exact_zero] == 0.0).all()
    assert _ulps(value[~exact_zero], reference[~exact_zero]).max() <= 2.0


def test_acos_outside_its_domain_is_nan():
    x = np.array([1.0 + 2.3e-16, -1.0 - 2.3e-16, 2.0, math.inf, math.nan])
    assert np.isnan(_acos_all(x)).all()
