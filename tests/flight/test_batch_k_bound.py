"""The fast attitude pass's division-free collective test (mixer.alloc_k_bound_hit) against
the priority allocation's own steps (mixer.alloc_k_bounds, alloc_k).

Reference: the allocation steps themselves, exactly. Wherever the test passes a rotor
(returns 0), the bounds computed by division must contain f, so that alloc_k returns f
with no cut, to the last bit; it must also flag (return 1) lanes clearly outside.
"""

import numpy as np

from copterlab.flight.mixer import alloc_k, alloc_k_bound_hit, alloc_k_bounds


def _alloc(f, c, v, lo, hi):
    klo, khi = alloc_k_bounds(-1e300, 1e300, c, v, lo, hi)
    return alloc_k(f, klo, khi)


def test_pass_means_alloc_k_keeps_f_exactly_also_at_the_boundaries():
    rng = np.random.default_rng(0)
    lo, hi = 26841.98947069076, 1272272.308263834  # the thesis vehicle's ω² limits
    passed = flagged = 0
    for _ in range(20000):
        c = 18443.03247951818 * rng.uniform(0.5, 2.0)
        v = rng.uniform(-2e5, 2e5)
        # f at a bound's exact quotient, a few ulps off it, or anywhere
        edge = (lo - v) / c if rng.random() < 0.5 else (hi - v) / c
        f = rng.choice([edge, np.nextafter(edge, np.inf), np.nextafter(edge, -np.inf),
                        edge * (1 + 1e-11), edge * (1 - 1e-11), rng.uniform(0.0, 100.0)])
        if alloc_k_bound_hit(f, c, v, lo, hi) == 0:
            passed += 1
            assert _alloc(f, c, v, lo, hi) == (f, 0), (f, c, v)
        else:
            flagged += 1
    assert passed > 1000 and flagged > 1000  # both outcomes exercised


def test_outside_negative_or_nan_is_flagged():
    lo, hi, c, v = 26841.98947069076, 1272272.308263834, 18443.03247951818, 1000.0
    assert alloc_k_bound_hit(0.5 * (lo - v) / c, c, v, lo, hi) == 1  # below the lower bound
    assert alloc_k_bound_hit(2.0 * (hi - v) / c, c, v, lo, hi) == 1  # above the upper bound
    assert alloc_k_bound_hit(30.0, -c, v, lo, hi) == 1  # c ≤ 0: full update
    assert alloc_k_bound_hit(float("nan"), c, v, lo, hi) == 1
    assert alloc_k_bound_hit(30.0, c, v, lo, hi) == 0  # hover-like: inside
    assert _alloc(30.0, c, v, lo, hi) == (30.0, 0)
