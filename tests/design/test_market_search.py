"""Compatibility checks, unknown costs and the search on the market catalog.

References: hand counts on a small catalog with known answers (each rule rejects exactly
the incompatible sets, counted under the first failing check); the search against one-build
evaluation (:func:`copterlab.design.evaluate.evaluate_sets`, the same model with numpy) at
rel 1e-9 (docs/design-model.md); a catalog with unknown prices against the same catalog
with those parts removed (skipping = as if absent).
"""

import json

import numpy as np
import pandas as pd
import pytest

from copterlab.catalog import Catalog, catalog_from_tables, load_catalog
from copterlab.design import compatibility as compat
from copterlab.design.evaluate import CHECK_NAMES, METRIC_NAMES, evaluate_build, evaluate_sets
from copterlab.design.options import DesignOptions, SearchExecution
from copterlab.design.search import CRITERION, OBJECTIVES, search
from copterlab.units import INCH

THESIS = load_catalog()
REL = 1e-9
PER_COST = ("min_cost", "max_endurance_per_cost", "max_efficiency_per_cost",
            "max_payload_per_cost", "max_distance_per_cost")


def _take(df, ids):
    out = df.loc[list(ids)].reset_index(drop=True)
    out.index = pd.RangeIndex(1, len(out) + 1, name="id")
    return out


def _brute(catalog, n, options):
    ids = [np.asarray(getattr(catalog, t).index) for t in
           ("batteries", "escs", "motors", "propellers")]
    grids = np.meshgrid(*ids, indexing="ij")
    arrays = evaluate_sets(catalog, *grids, n, options)
    return ({k: np.ravel(v) for k, v in arrays.metrics().items()},
            np.ravel(arrays.feasible), np.ravel(arrays.first_failed_check()),
            np.stack([np.ravel(g) for g in grids], axis=1))


def _limits_catalog():
    """Thesis parts around the published pick (32, 1, 37, 20) with limit columns:

    batteries 1 = thesis 32 marked 3S, 2 = thesis 32 marked 6S (same physics);
    ESCs 1 = thesis 1 with max_voltage_v 15 V, 2 = thesis 1 without a limit;
    motors 1 = thesis 37 rated 3-4S and 0.10-0.16 m propellers, 2 = thesis 37 unlimited;
    propellers 1-3 = thesis 20 (0.1524 m), 3 (0.065 m), 19.
    """
    b = _take(THESIS.batteries, [32, 32])
    b["cells"] = [3, 6]
    b["voltage_v"] = [11.1, 22.2]
    e = _take(THESIS.escs, [1, 1])
    e["max_voltage_v"] = [15.0, np.nan]
    m = _take(THESIS.motors, [37, 37])
    m["min_cells"] = [3, np.nan]
    m["max_cells"] = [4, np.nan]
    m["min_propeller_diameter_m"] = [0.10, np.nan]
    m["max_propeller_diameter_m"] = [0.16, np.nan]
    p = _take(THESIS.propellers, [20, 3, 19])
    return Catalog(propellers=p, motors=m, escs=e, batteries=b, source="limits")


def test_compatibility_rules_closed_form():
    assert compat.battery_esc_voltage_ok(22.2, 25.0) and not compat.battery_esc_voltage_ok(
        22.2, 15.0)
    assert compat.battery_esc_voltage_ok(22.2, np.nan)  # not given: no limit
    assert compat.battery_motor_cells_ok([2, 3, 6, 7], 3, 6).tolist() == [False, True, True,
                                                                         False]
    assert compat.battery_motor_cells_ok(np.nan, 3, 6)  # cells not given
    tol = compat.PROPELLER_SIZE_TOLERANCE_M
    assert compat.propeller_motor_size_ok(15 * INCH + 0.9 * tol, np.nan, 15 * INCH)
    assert not compat.propeller_motor_size_ok(15 * INCH + 1.1 * tol, np.nan, 15 * INCH)
    assert not compat.propeller_motor_size_ok(0.2, 0.25, np.nan)


@pytest.mark.parametrize("mode", ["thesis", "default"])
def test_each_rule_rejects_exactly_the_incompatible_sets(mode):
    # Known answer, per rotor count: battery 2 (22.2 V) on ESC 1 (15 V max): 1 x 1 x 2 x 3
    # = 6 sets; battery 2 (6S) with motor 1 (3-4S) on ESC 2: 3 sets; battery 1 with motor 1
    # on either ESC and propeller 2 (0.065 m < 0.10 m): 2 sets. The thesis set (32,1,37,20)
    # is compatible everywhere else.
    catalog = _limits_catalog()
    options = DesignOptions(mode=mode)
    for n in (3, 4, 6):
        r = search(catalog, rotors=[n], options=options, pareto=None).rotors[n]
        assert r.rejected_by_check["battery_esc_voltage"] == 6
        assert r.rejected_by_check["battery_motor_cells"] == 3
        assert r.rejected_by_check["propeller_motor_size"] == 2
        metrics, feasible, first, ids = _brute(catalog, n, options)
        for c, name in enumerate(CHECK_NAMES):
            assert r.rejected_by_check[name] == int((first == c).sum()), name
        assert r.feasible_sets == int(feasible.sum())
    build = evaluate_build(catalog, 2, 1, 1, 2, 4, options)
    assert [c.name for c in build.failed_checks][:3] == [
        "battery_esc_voltage", "battery_motor_cells", "propeller_motor_size"]
    assert [c.message for c in build.failed_checks][:3] == [
        "battery voltage 22.2 V > ESC maximum 15 V",
        "battery 6S outside the motor's rated 3-4S",
        "propeller diameter 2.6 in outside the motor's recommended 3.9-6.3 in"]


def _market_sample():
    """Every 7th market battery, 5th ESC, 9th motor, 13th propeller (a catalog small
    enough for brute force, with every kind of limit and unknown cost)."""
    market = load_catalog("market")
    return Catalog(propellers=market.propellers.iloc[::13], motors=market.motors.iloc[::9],
                   escs=market.escs.iloc[::5], batteries=market.batteries.iloc[::7],
                   source="market sample")


@pytest.mark.parametrize("mode", ["thesis", "default"])
def test_search_equals_evaluate_on_market_sets(mode):
    catalog = _market_sample()
    options = DesignOptions(mode=mode)
    for n in (3, 4, 6):
        metrics, feasible, first, ids = _brute(catalog, n, options)
        r = search(catalog, rotors=[n], options=options, pareto=None,
                   sample_rows=10**6).rotors[n]
        for c, name in enumerate(CHECK_NAMES):
            assert r.rejected_by_check[name] == int((first == c).sum()), name
        assert r.feasible_sets == int(feasible.sum()) > 0
        assert r.unknown_cost_sets == r.feasible_sets  # no propeller has a price
        flat = {tuple(x): q for q, x in enumerate(ids.tolist())}
        rows = r.sample
        assert len(rows) == r.feasible_sets
        for _, row in rows.iterrows():
            q = flat[(row["battery"], row["esc"], row["motor"], row["propeller"])]
            for name in METRIC_NAMES:
                if name == "cost_usd":
                    assert np.isnan(row[name]) and np.isnan(metrics[name][q])
                else:
                    assert row[name] == pytest.approx(metrics[name][q], rel=REL, abs=1e-12)
        for name in PER_COST:
            assert r.best[name] is None, name
        for name in set(OBJECTIVES) - set(PER_COST):
            assert r.best[name] is not None
        # no set has a price: P ranks by its five other terms (cost weight 0)
        assert r.best[CRITERION] is not None


def _priced(unknown_props):
    """The thesis catalog with the propellers ``unknown_props`` of unknown price."""
    p = THESIS.propellers.copy()
    p.loc[list(unknown_props), "cost_usd"] = np.nan
    return catalog_from_tables({"propellers": p, "motors": THESIS.motors,
                                "escs": THESIS.escs, "batteries": THESIS.batteries},
                               allow_unknown_cost=True)


def test_unknown_cost_sets_are_skipped_by_cost_picks_only():
    unknown = [20, 3, 19, 27]  # includes the propeller of the published picks
    partial = _priced(unknown)
    removed = Catalog(propellers=THESIS.propellers.drop(index=unknown), motors=THESIS.motors,
                      escs=THESIS.escs, batteries=THESIS.batteries, source="removed")
    options = DesignOptions(mode="thesis")
    a = search(partial, rotors=(3, 4, 6), options=options, top=5, top_by="min_cost")
    b = search(removed, rotors=(3, 4, 6), options=options, top=5, top_by="min_cost")
    full = search(THESIS, rotors=(3, 4, 6), options=options, pareto=None)
    for n in (3, 4, 6):
        ra, rb, rf = a.rotors[n], b.rotors[n], full.rotors[n]
        assert ra.feasible_sets == rf.feasible_sets  # otherwise evaluated normally
        assert ra.unknown_cost_sets == rf.feasible_sets - rb.feasible_sets > 0
        for name in PER_COST + (CRITERION,):  # as if the unknown-cost sets were absent
            assert ra.best[name].ids == rb.best[name].ids, (n, name)
            assert ra.best[name].metrics == rb.best[name].metrics
        assert ra.best[CRITERION].criterion == rb.best[CRITERION].criterion
        for name in set(OBJECTIVES) - set(PER_COST):
            assert ra.best[name].ids == rf.best[name].ids, (n, name)
        assert [s.ids for s in ra.top] == [s.ids for s in rb.top]
        assert [s.ids for s in ra.pareto] == [s.ids for s in rb.pareto]  # payload vs cost
    document = json.dumps(a.to_json_dict(), allow_nan=False)
    assert '"unknown_cost_sets"' in document


def test_criterion_without_cost_weight_keeps_unknown_cost_sets():
    partial = _priced([20, 3, 19, 27])
    options = DesignOptions(mode="thesis")
    weights = (4, 0, 1, 4, 1, 2)
    a = search(partial, rotors=[4], options=options, weights=weights, pareto=None).rotors[4]
    f = search(THESIS, rotors=[4], options=options, weights=weights, pareto=None).rotors[4]
    assert a.best[CRITERION].ids == f.best[CRITERION].ids
    assert a.best[CRITERION].criterion == f.best[CRITERION].criterion


def test_market_search_every_objective_without_a_price():
    result = search(load_catalog("market"), rotors=(3, 4, 6), pareto=None,
                    options=DesignOptions(mode="thesis"))
    for n, r in result.rotors.items():
        assert r.unknown_cost_sets == r.admissible_sets == r.feasible_sets > 10**6, n
        for name in ("battery_esc_voltage", "battery_motor_cells", "propeller_motor_size"):
            assert r.rejected_by_check[name] > 0, (n, name)
        assert r.best["max_payload"] is not None and r.best["min_cost"] is None
    json.dumps(result.to_json_dict(), allow_nan=False)


@pytest.mark.parametrize("sample_rows", [0, 10**6])  # rows only counted / rows kept
def test_two_threads_and_small_chunks_give_the_same_market_results(sample_rows):
    catalog = _market_sample()
    options = DesignOptions(mode="default")
    one = search(catalog, rotors=(4,), options=options, sample_rows=sample_rows).rotors[4]
    two = search(catalog, rotors=(4,), options=options, sample_rows=sample_rows,
                 execution=SearchExecution(threads=2, chunk_sets=3000)).rotors[4]
    assert one.rejected_by_check == two.rejected_by_check
    assert (one.admissible_sets, one.unknown_cost_sets) == (two.admissible_sets,
                                                            two.unknown_cost_sets)
    assert one.admissible_sets > 0
    for name, s in one.best.items():
        assert (s is None and two.best[name] is None) or s.ids == two.best[name].ids, name


def test_criterion_drops_its_cost_term_when_no_set_has_a_price():
    # every propeller unpriced: P with a cost weight could rank nothing, so it ranks by its
    # other five terms, exactly as the same weights with cost weight 0 on a priced catalog
    unpriced = _priced(list(THESIS.propellers.index))
    options = DesignOptions(mode="thesis")
    a = search(unpriced, rotors=[4], options=options, pareto=None)
    f = search(THESIS, rotors=[4], options=options, weights=(4, 0, 1, 4, 1, 2), pareto=None)
    assert a.cost_term_dropped and not f.cost_term_dropped
    assert a.weights == (4, 0, 1, 4, 1, 2) and a.requested_weights == (4, 1, 1, 4, 1, 2)
    pa, pf = a.rotors[4].best[CRITERION], f.rotors[4].best[CRITERION]
    assert pa is not None and pa.ids == pf.ids and pa.criterion == pf.criterion
    document = a.to_json_dict()
    assert document["cost_term_dropped"] is True
    assert document["requested_weights"] == [4, 1, 1, 4, 1, 2]
    # a partly priced catalog keeps the cost term (P over the sets of known cost)
    partial = search(_priced([20, 3]), rotors=[4], options=options, pareto=None)
    assert not partial.cost_term_dropped and partial.weights == (4, 1, 1, 4, 1, 2)
