"""The ESC switching loss (issue 10 item 4) in evaluation and the search: one model, one place.

References: the search against one-build evaluation of every set (same tolerance as
test_search_small, rel 1e-9); the hover chain against the closed form I_e = (σ + k_sw)·I_m;
thesis mode ignores the column bit for bit.
"""

import numpy as np
import pandas as pd
import pytest

from copterlab.catalog import Catalog, load_catalog
from copterlab.design.evaluate import evaluate_sets
from copterlab.design.options import DesignOptions
from copterlab.design.search import METRIC_NAMES, OBJECTIVES, search

THESIS = load_catalog()
K_SW = [0.0, 0.05, 0.12]


def _take(df, ids):
    out = df.loc[list(ids)].reset_index(drop=True)
    out.index = pd.RangeIndex(1, len(out) + 1, name="id")
    return out


# thesis components around the published picks (as test_search_small)
SMALL = Catalog(propellers=_take(THESIS.propellers, [20, 3, 19, 27]),
                motors=_take(THESIS.motors, [37, 41, 3, 17, 14]),
                escs=_take(THESIS.escs, [1, 6, 37]),
                batteries=_take(THESIS.batteries, [32, 12, 28]), source="test subset")

OBJECTIVE_METRIC = {
    "max_hover_endurance": "hover_endurance_min", "min_cost": "cost_usd",
    "max_endurance_per_cost": "hover_endurance_min", "max_efficiency": "efficiency",
    "max_efficiency_per_cost": "efficiency", "max_thrust": "max_thrust_per_rotor_n",
    "max_payload": "payload_kg", "max_payload_per_cost": "payload_kg",
    "max_pitch": "max_pitch_rad", "max_speed": "max_speed_m_s",
    "max_distance": "max_distance_m", "max_distance_per_cost": "max_distance_m",
    "min_mass": "mass_kg"}


def _brute(catalog, n, options):
    ids = [np.asarray(getattr(catalog, t).index) for t in
           ("batteries", "escs", "motors", "propellers")]
    grids = np.meshgrid(*ids, indexing="ij")
    arrays = evaluate_sets(catalog, *grids, n, options)
    metrics = {k: np.ravel(v) for k, v in arrays.metrics().items()}
    flat_ids = np.stack([np.ravel(g) for g in grids], axis=1)
    return metrics, np.ravel(arrays.feasible), flat_ids


def _best(name, m, feasible):
    x = m[OBJECTIVE_METRIC[name]]
    if name.endswith("_per_cost"):
        x = x / m["cost_usd"]
    if name.startswith("min_"):
        x = -x
    return int(np.argmax(np.where(feasible, x, -np.inf)))


def _with_switching(catalog, values):
    escs = catalog.escs.copy()
    escs["switching_loss_coeff"] = values
    return type(catalog)(propellers=catalog.propellers, motors=catalog.motors, escs=escs,
                         batteries=catalog.batteries, source="with k_sw")


LOSSY = _with_switching(SMALL, K_SW)


@pytest.mark.parametrize("n", [4, 6])
def test_search_agrees_with_evaluation_with_switching_loss(n):
    options = DesignOptions(mode="default")
    metrics, feasible, ids = _brute(LOSSY, n, options)
    r = search(LOSSY, rotors=[n], options=options, pareto=None).rotors[n]
    assert r.feasible_sets == int(feasible.sum()) > 0
    for name in OBJECTIVES:
        k = _best(name, metrics, feasible)
        found = r.best[name]
        assert found.ids == tuple(int(x) for x in ids[k]), name
        for metric in METRIC_NAMES:
            assert found.metrics[metric] == pytest.approx(metrics[metric][k], rel=1e-9,
                                                          abs=1e-12), (name, metric)


def test_hover_and_full_throttle_currents_follow_the_closed_form():
    options = DesignOptions(mode="default")
    b, e, m, p = (np.array([1]), np.array([1, 2, 3]), np.array([1]), np.array([1]))
    grid = np.meshgrid(b, e, m, p, indexing="ij")
    lossless = evaluate_sets(SMALL, *grid, 4, options)
    lossy = evaluate_sets(LOSSY, *grid, 4, options)
    h0, h1 = lossless.hover, lossy.hover
    # the motor side is unchanged; I_e = (σ + k_sw)·I_m
    assert np.array_equal(h0.speed_rad_s, h1.speed_rad_s)
    assert np.array_equal(h0.throttle, h1.throttle)
    k = np.array(K_SW)[None, :, None, None]
    np.testing.assert_allclose(h1.esc_current_a, (h0.throttle + k) * h0.motor_current_a,
                               rtol=1e-15)
    np.testing.assert_allclose(h1.battery_current_a - h0.battery_current_a,
                               4 * k * h0.motor_current_a, rtol=1e-12, atol=1e-15)
    f0, f1 = lossless.full, lossy.full
    np.testing.assert_allclose(f1.battery_current_a - f0.battery_current_a,
                               4 * k * f0.motor_current_a, rtol=1e-12, atol=1e-15)
    assert (h1.endurance_s[:, 1:] < h0.endurance_s[:, 1:]).all()


def test_thesis_mode_ignores_the_column_bit_for_bit():
    options = DesignOptions(mode="thesis")
    a = search(SMALL, rotors=[4], options=options, pareto=None).rotors[4]
    b = search(LOSSY, rotors=[4], options=options, pareto=None).rotors[4]
    for name in OBJECTIVES:
        assert a.best[name].ids == b.best[name].ids
        assert a.best[name].metrics == b.best[name].metrics
