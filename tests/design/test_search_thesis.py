"""The design search on the thesis catalog (spec "The search" and its reference table).

References: the published quadrotor picks of the spec's table (tolerances: endurance
±0.05 min, efficiency ±0.05 points, thrust ±0.01 N, payload ±0.005 kg, θ equal after
rounding to 0.01 rad, speed ±0.05 m/s, distance ±0.15 m (thesis mode is 0.127 m and 0.052 m
above the published values, tests/design/test_evaluate_reference.py), mass ±0.0005 kg, cost
±0.2 USD);
the feasible-set counts of the spec; one-build evaluation (rel 1e-9, docs/design-model.md);
the reference linear θ scan (exact grid argmax).
"""

import math

import numpy as np
import pandas as pd
import pytest

from copterlab.catalog import Catalog, load_catalog
from copterlab.design.evaluate import (
    build_parameters,
    distance_at_pitch,
    evaluate_build,
    evaluate_sets,
)
from copterlab.design.options import DesignOptions, SearchExecution
from copterlab.design.search import CHECK_NAMES, CRITERION, METRIC_NAMES, search

CATALOG = load_catalog()
THESIS = DesignOptions.thesis()


@pytest.fixture(scope="module")
def thesis_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("search") / "feasible.parquet"
    result = search(CATALOG, rotors=(3, 4, 6), options=THESIS, parquet_path=path)
    return result, pd.read_parquet(path)


PUBLISHED = {
    # spec table "Published results for the quadrotor"; costs +0.2 USD tolerance because
    # appendix B prints motor costs to 0.1 USD (the spec: about 0.1 USD above).
    CRITERION: ((32, 1, 37, 20), dict(t=21.5, eta=77.92, thrust=13.68, payload=4.798,
                                      theta_deg=81.93, v=23.51, z=5484.84, m=0.781,
                                      cost=199.48)),
    "max_distance": ((32, 6, 41, 3), dict(t=17.24, eta=69.46, thrust=5.47, payload=1.778,
                                          theta_deg=78.49, v=33.74, z=7579.94, m=0.4525,
                                          cost=153.09)),
}


@pytest.mark.parametrize("objective", sorted(PUBLISHED))
def test_quadrotor_picks_and_published_values(thesis_run, objective):
    ids, ref = PUBLISHED[objective]
    pick = thesis_run[0].rotors[4].best[objective]
    assert pick.ids == ids
    m = pick.metrics
    # t_hover published to 0.1 min for the P pick (21.5), 0.01 min for the other.
    assert m["hover_endurance_min"] == pytest.approx(ref["t"], abs=0.05)
    assert 100 * m["efficiency"] == pytest.approx(ref["eta"], abs=0.05)
    assert m["max_thrust_per_rotor_n"] == pytest.approx(ref["thrust"], abs=0.01)
    assert m["payload_kg"] == pytest.approx(ref["payload"], abs=0.005)
    # published θ: the angle rounded to 0.01 rad, shown in degrees
    assert round(m["max_pitch_rad"], 2) == round(math.radians(ref["theta_deg"]), 2)
    assert m["max_speed_m_s"] == pytest.approx(ref["v"], abs=0.05)
    assert m["max_distance_m"] == pytest.approx(ref["z"], abs=0.15)
    assert m["mass_kg"] == pytest.approx(ref["m"], abs=0.0005)
    assert m["cost_usd"] == pytest.approx(ref["cost"], abs=0.2)


@pytest.mark.parametrize("n, count", [(3, 177_530), (4, 135_920), (6, 84_990)])
def test_feasible_counts_of_the_spec(thesis_run, n, count):
    # spec: "found 135,920 feasible quadrotor sets (177,530 tricopter, 84,990 hexacopter)";
    # thesis mode uses the thesis's K_T = 9.55·K_E[V/rpm] (DesignOptions.torque_constant_factor)
    assert thesis_run[0].rotors[n].feasible_sets == count


@pytest.mark.parametrize("n", [3, 4, 6])
def test_counts_add_up(thesis_run, n):
    r = thesis_run[0].rotors[n]
    assert r.total_sets == r.evaluated_sets == 36 * 38 * 50 * 43 == 2_941_200
    assert sum(r.rejected_by_check.values()) == r.total_sets - r.feasible_sets
    assert list(r.rejected_by_check) == list(CHECK_NAMES)
    assert r.rejected_by_check["cannot_hover"] == 0  # thesis mode keeps them
    assert r.admissible_sets == r.feasible_sets
    assert len(thesis_run[1].query("rotors == @n")) == r.feasible_sets


def test_counts_per_check_equal_one_build_evaluation_for_battery_32():
    # Every set with battery 32 (81,700 per n) through evaluate_sets: the same first
    # failing check for every set, hence the same counts.
    # (in default mode battery 32 has sets that cannot hover, so check 8 is exercised)
    cat = Catalog(CATALOG.propellers, CATALOG.motors, CATALOG.escs,
                  CATALOG.batteries.loc[[32]], "battery 32")
    e, m, p = (np.asarray(getattr(cat, t).index) for t in ("escs", "motors", "propellers"))
    # n = 4 in thesis mode, n = 6 in default mode (check 8, cannot_hover, counted too)
    for n, options in ((4, THESIS), (6, DesignOptions())):
        arrays = evaluate_sets(cat, 32, e[:, None, None], m[None, :, None], p[None, None, :], n,
                               options)
        first = arrays.first_failed_check()
        r = search(cat, rotors=[n], options=options, pareto=None).rotors[n]
        for c, name in enumerate(CHECK_NAMES):
            assert r.rejected_by_check[name] == int((first == c).sum()), (n, name)
        assert r.feasible_sets == int((first == -1).sum())


def test_metrics_and_feasibility_equal_evaluate_build_on_random_sets(thesis_run):
    # 200 random feasible sets and 200 random sets of the whole product: feasibility and
    # every metric against one-build evaluation (evaluate_sets for all 400, evaluate_build
    # for 60 of them), rel 1e-9 (docs/design-model.md).
    table = thesis_run[1].set_index(["rotors", "battery", "esc", "motor", "propeller"])
    rng = np.random.default_rng(20261213)
    feasible_keys = table.index.to_numpy()
    picks = [tuple(int(x) for x in feasible_keys[i])
             for i in rng.choice(len(feasible_keys), 200, replace=False)]
    for _ in range(200):
        picks.append((int(rng.choice([3, 4, 6])), int(rng.integers(1, 37)),
                      int(rng.integers(1, 39)), int(rng.integers(1, 51)),
                      int(rng.integers(1, 44))))
    keys = np.array(picks)
    arrays = evaluate_sets(CATALOG, keys[:, 1], keys[:, 2], keys[:, 3], keys[:, 4], keys[:, 0],
                           THESIS)
    metrics = arrays.metrics()
    in_search = np.array([key in table.index for key in picks])
    assert np.array_equal(np.asarray(arrays.feasible), in_search)
    assert in_search.sum() >= 200
    for q, key in enumerate(picks):
        if in_search[q]:
            row = table.loc[key]
            for name in METRIC_NAMES:
                assert row[name] == pytest.approx(float(metrics[name][q]), rel=1e-9,
                                                  abs=1e-12), (key, name)
    for q in list(range(0, 400, 7))[:60]:
        key = picks[q]
        build = evaluate_build(CATALOG, *key[1:], key[0], THESIS)
        assert build.feasible == in_search[q], key
        if build.feasible:
            expected = build.metrics_dict()
            row = table.loc[key]
            for name in METRIC_NAMES:
                assert row[name] == pytest.approx(expected[name], rel=1e-9, abs=1e-12), \
                    (key, name)


def test_fast_theta_search_equals_linear_scan_on_every_thesis_set(thesis_run, tmp_path):
    # The exactness argument of docs/search.md, checked exhaustively: the bisection on the
    # sign of Z(k+1) − Z(k) finds the same first maximiser as the scan over every grid
    # angle, for every set of the thesis catalog that reaches the distance search.
    path = tmp_path / "scan.parquet"
    scan = search(CATALOG, rotors=(3, 4, 6), options=THESIS, pareto=None, parquet_path=path,
                  execution=SearchExecution(theta_search="scan"))
    fast_table = thesis_run[1]
    scan_table = pd.read_parquet(path)
    for n in (3, 4, 6):
        assert scan.rotors[n].rejected_by_check == thesis_run[0].rotors[n].rejected_by_check
    keys = ["rotors", "battery", "esc", "motor", "propeller"]
    assert np.array_equal(fast_table[keys].to_numpy(), scan_table[keys].to_numpy())
    assert np.array_equal(fast_table["max_distance_pitch_rad"].to_numpy(),
                          scan_table["max_distance_pitch_rad"].to_numpy())
    np.testing.assert_allclose(fast_table["max_distance_m"], scan_table["max_distance_m"],
                               rtol=1e-12)


def test_flight_distance_is_unimodal_on_the_grid(thesis_run):
    # Z(θ_k) strictly increases up to its first maximum and does not increase after it,
    # for 300 random feasible thesis sets (the property the bisection relies on).
    table = thesis_run[1]
    rng = np.random.default_rng(7)
    rows = table.iloc[rng.choice(len(table), 300, replace=False)]
    for row in rows.itertuples():
        if row.max_pitch_rad <= 0:
            continue
        params = build_parameters(CATALOG, row.battery, row.esc, row.motor, row.propeller,
                                  row.rotors, THESIS)
        kmax = int(math.floor(row.max_pitch_rad / 0.01 + 1e-12))
        z = np.asarray(distance_at_pitch(params, np.arange(kmax + 1) * 0.01, THESIS)[0],
                       dtype=float).ravel()
        assert len(z) == kmax + 1
        top = int(np.argmax(z))
        assert np.all(np.diff(z[: top + 1]) > 0)
        assert np.all(np.diff(z[top:]) <= 0)
        assert top * 0.01 == pytest.approx(row.max_distance_pitch_rad, abs=1e-12)
