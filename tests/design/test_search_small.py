"""The design search on small hand-made catalogs, against brute force and hand reasoning.

The reference for every pick is one-build evaluation (:func:`copterlab.design.evaluate.
evaluate_sets`, the same model evaluated independently with numpy over every set) plus the
spec's selection rule: only feasible sets, the largest value (smallest for cost and mass),
ties to the first set in loop order battery → ESC → motor → propeller. Metrics agree to
rel 1e-9 (the tolerance of ``docs/design-model.md`` between evaluation and the search).
"""

import numpy as np
import pandas as pd
import pytest

from catalog_subset import thesis_subset
from copterlab.catalog import Catalog, load_catalog
from copterlab.design.evaluate import evaluate_sets
from copterlab.design.options import DesignOptions, SearchExecution
from copterlab.design.search import (
    CHECK_NAMES,
    CRITERION,
    METRIC_NAMES,
    OBJECTIVES,
    ParetoObjective,
    Requirement,
    search,
)
from copterlab.errors import CatalogError, CopterlabError

THESIS = load_catalog()
REL = 1e-9


# Thesis components around the published picks; battery 32 appears twice (ids 1 and 3) and
# propeller 3 twice (ids 2 and 5), so every objective has exact ties to break.
SMALL = thesis_subset(batteries=[32, 12, 32, 28], escs=[1, 6, 37],
                      motors=[37, 41, 3, 17, 14], propellers=[20, 3, 19, 27, 3])


def _brute(catalog, n, options):
    """Every set evaluated by evaluate_sets, flattened in loop order."""
    ids = [np.asarray(getattr(catalog, t).index) for t in
           ("batteries", "escs", "motors", "propellers")]
    grids = np.meshgrid(*ids, indexing="ij")
    arrays = evaluate_sets(catalog, *grids, n, options)
    metrics = {k: np.ravel(v) for k, v in arrays.metrics().items()}
    flat_ids = np.stack([np.ravel(g) for g in grids], axis=1)
    return metrics, np.ravel(arrays.feasible), np.ravel(arrays.first_failed_check()), flat_ids


def _objective(name, m):
    per_cost = name.endswith("_per_cost")
    base = {"max_hover_endurance": "hover_endurance_min", "min_cost": "cost_usd",
            "max_endurance_per_cost": "hover_endurance_min", "max_efficiency": "efficiency",
            "max_efficiency_per_cost": "efficiency", "max_thrust": "max_thrust_per_rotor_n",
            "max_payload": "payload_kg", "max_payload_per_cost": "payload_kg",
            "max_pitch": "max_pitch_rad", "max_speed": "max_speed_m_s",
            "max_distance": "max_distance_m", "max_distance_per_cost": "max_distance_m",
            "min_mass": "mass_kg"}[name]
    x = m[base] / m["cost_usd"] if per_cost else m[base]
    return -x if name.startswith("min_") else x


def _first_best(values, mask):
    v = np.where(mask, values, -np.inf)
    return int(np.argmax(v))  # numpy: first maximiser


def _criterion(m, mask, w=(4, 1, 1, 4, 1, 2)):
    """P of eq 3.46 with the maxima over the feasible sets (spec, "The search")."""
    terms = [m["hover_endurance_min"], None, m["efficiency"], m["payload_kg"],
             m["max_speed_m_s"], m["max_distance_m"]]
    total = np.zeros(len(mask))
    for q, t in enumerate(terms):
        if q == 1:
            total += w[q] * m["cost_usd"][mask].min() / m["cost_usd"]
        else:
            pmax = t[mask].max()
            if pmax > 0:
                total += w[q] * t / pmax
    return np.where(mask, total / sum(w), 0.0)


def _assert_set(found, ids, metrics, k, n):
    assert found is not None
    assert found.rotors == n
    assert found.ids == tuple(int(x) for x in ids[k])
    for name in METRIC_NAMES:
        assert found.metrics[name] == pytest.approx(metrics[name][k], rel=REL, abs=1e-12), name


@pytest.mark.parametrize("mode", ["thesis", "default"])
@pytest.mark.parametrize("n", [3, 4, 6])
def test_every_objective_and_count_matches_brute_force(mode, n):
    options = DesignOptions(mode=mode)
    metrics, feasible, first, ids = _brute(SMALL, n, options)
    result = search(SMALL, rotors=[n], options=options, pareto=None)
    r = result.rotors[n]
    assert result.complete
    assert r.total_sets == len(feasible) == 4 * 3 * 5 * 5
    assert r.feasible_sets == int(feasible.sum())
    for c, name in enumerate(CHECK_NAMES):
        assert r.rejected_by_check[name] == int((first == c).sum()), name
    assert sum(r.rejected_by_check.values()) == r.total_sets - r.feasible_sets
    assert r.feasible_sets > 0
    for name in OBJECTIVES:
        _assert_set(r.best[name], ids, metrics, _first_best(_objective(name, metrics), feasible),
                    n)
    p = _criterion(metrics, feasible)
    k = _first_best(p, feasible)
    _assert_set(r.best[CRITERION], ids, metrics, k, n)
    assert r.best[CRITERION].criterion == pytest.approx(p[k], rel=1e-12)


def test_ties_go_to_the_first_set_in_loop_order():
    # Two identical batteries (ids 1, 2), identical ESCs (1, 2), motors (1, 2) and
    # propellers (1, 2): every set ties with 15 others; each objective must pick id 1 of
    # every component (hand reasoning: strictly better replaces, the loop visits battery,
    # then ESC, motor, propeller in ascending id).
    cat = thesis_subset(batteries=[32, 32], escs=[1, 1], motors=[37, 37], propellers=[20, 20])
    r = search(cat, rotors=[4], options=DesignOptions.thesis(), pareto=None).rotors[4]
    assert r.feasible_sets == 16
    for name in OBJECTIVES + (CRITERION,):
        assert r.best[name].ids == (1, 1, 1, 1), name


def test_row_order_of_the_tables_does_not_matter(tmp_path):
    # Sets are visited in ascending id order whatever the row order of a Catalog built
    # through the library API (load_catalog sorts, a hand-made Catalog need not be): SMALL
    # with every table's rows reversed gives the identical result (same inputs in the same
    # order, so exact equality), and its exact ties (battery ids 1 = 3, propeller ids
    # 2 = 5) still go to the smaller id.
    def reverse(df):
        return df.iloc[::-1]
    rev = Catalog(propellers=reverse(SMALL.propellers), motors=reverse(SMALL.motors),
                  escs=reverse(SMALL.escs), batteries=reverse(SMALL.batteries),
                  source="SMALL reversed")
    assert list(rev.batteries.index) == [4, 3, 2, 1]
    kwargs = dict(rotors=[3, 4, 6], options=DesignOptions.thesis(), top=5, top_by=CRITERION)
    ref = search(SMALL, parquet_path=tmp_path / "ref.parquet", **kwargs)
    got = search(rev, parquet_path=tmp_path / "rev.parquet", **kwargs)
    assert got.to_json_dict() == ref.to_json_dict()
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "rev.parquet"),
                                  pd.read_parquet(tmp_path / "ref.parquet"))
    picks = [b.ids for r in got.rotors.values() for b in r.best.values() if b is not None]
    assert any(ids[0] == 1 for ids in picks)  # a tie between battery ids 1 and 3 was decided
    assert not any(ids[0] == 3 or ids[3] == 5 for ids in picks)


@pytest.mark.parametrize("costs, expected", [
    # (battery, ESC, motor, propeller unit costs of copies 1 and 2) → pick of min_cost.
    # n = 4, cost = c_b + 4·(c_e + c_m + c_p); the requirement cost ≥ 50 USD removes the
    # cheapest set, leaving two sets at exactly 50 USD that differ in two components: the
    # one whose outer-loop component has the smaller id wins (hand computation).
    (((10, 14), (5, 6), (3, 3), (1, 1)), (1, 2, 1, 1)),  # battery before ESC
    (((10, 10), (5, 6), (3, 4), (1, 1)), (1, 1, 2, 1)),  # ESC before motor
    (((10, 10), (5, 5), (3, 4), (1, 2)), (1, 1, 1, 2)),  # motor before propeller
])
def test_tie_order_battery_then_esc_then_motor_then_propeller(costs, expected):
    cat = thesis_subset(batteries=[32, 32], escs=[1, 1], motors=[37, 37], propellers=[20, 20])
    tables = []
    for df, c in zip((cat.batteries, cat.escs, cat.motors, cat.propellers), costs, strict=True):
        df = df.copy()
        df["cost_usd"] = np.asarray(c, dtype=float)
        tables.append(df)
    cat = Catalog(propellers=tables[3], motors=tables[2], escs=tables[1], batteries=tables[0],
                  source="tie order")
    r = search(cat, rotors=[4], options=DesignOptions.thesis(), pareto=None,
               requirements=["cost_usd>=50"]).rotors[4]
    assert r.best["min_cost"].ids == expected
    assert r.best["min_cost"].metrics["cost_usd"] == 50.0


def test_cheaper_copy_wins_cost_objectives_by_hand():
    # Battery 32 twice, the second copy 1 USD cheaper: everything but cost is equal, so the
    # cost-based objectives (min cost, per-cost ratios, and P through its cost term) pick
    # battery 2, every other objective ties and keeps battery 1.
    cat = thesis_subset(batteries=[32, 32], escs=[1], motors=[37], propellers=[20])
    b = cat.batteries.copy()
    b.loc[2, "cost_usd"] -= 1.0
    cat = Catalog(cat.propellers, cat.motors, cat.escs, b, "cheaper copy")
    r = search(cat, rotors=[4], options=DesignOptions.thesis(), pareto=None).rotors[4]
    cost_based = {"min_cost", "max_endurance_per_cost", "max_efficiency_per_cost",
                  "max_payload_per_cost", "max_distance_per_cost", CRITERION}
    for name in OBJECTIVES + (CRITERION,):
        assert r.best[name].battery == (2 if name in cost_based else 1), name
    assert (r.best["min_cost"].metrics["cost_usd"]
            == pytest.approx(r.best["max_hover_endurance"].metrics["cost_usd"] - 1.0, abs=1e-9))


def test_requirements_filter_the_admissible_sets():
    options = DesignOptions.thesis()
    metrics, feasible, _, ids = _brute(SMALL, 4, options)
    admissible = feasible & (metrics["payload_kg"] >= 1.0) & (metrics["cost_usd"] <= 250.0)
    assert 0 < admissible.sum() < feasible.sum()
    r = search(SMALL, rotors=[4], options=options, pareto=None,
               requirements=["payload_kg>=1", Requirement("cost_usd", "<=", 250.0)]).rotors[4]
    assert r.feasible_sets == int(feasible.sum())
    assert r.admissible_sets == int(admissible.sum())
    for name in OBJECTIVES:
        _assert_set(r.best[name], ids, metrics,
                    _first_best(_objective(name, metrics), admissible), 4)
        assert r.best[name].metrics["payload_kg"] >= 1.0
        assert r.best[name].metrics["cost_usd"] <= 250.0
    p = _criterion(metrics, admissible)
    _assert_set(r.best[CRITERION], ids, metrics, _first_best(p, admissible), 4)


def test_impossible_requirement_gives_no_pick():
    r = search(SMALL, rotors=[4], options=DesignOptions.thesis(), pareto=None,
               requirements=["cost_usd<1"]).rotors[4]
    assert r.admissible_sets == 0 and r.feasible_sets > 0
    assert all(v is None for v in r.best.values())


@pytest.mark.parametrize("text", ["payload>=1", "payload_kg=>1", "payload_kg>=abc", "cost_usd"])
def test_bad_requirement_is_a_clear_error(text):
    with pytest.raises(CopterlabError, match="requirement|metric"):
        search(SMALL, rotors=[4], requirements=[text])


def test_unknown_metric_names_the_known_ones():
    with pytest.raises(CopterlabError, match="unknown metric 'payload'.*payload_kg"):
        Requirement.parse("payload>=1")
    with pytest.raises(CopterlabError, match="unknown metric"):
        ParetoObjective.parse("speed:max")


@pytest.mark.parametrize("objectives", [
    ("payload_kg:max", "cost_usd:min"),
    ("hover_endurance_min:max", "max_distance_m:max", "mass_kg:min"),
])
def test_pareto_front_matches_brute_force_dominance(objectives):
    options = DesignOptions.thesis()
    metrics, feasible, _, ids = _brute(SMALL, 4, options)
    parsed = [ParetoObjective.parse(o) for o in objectives]
    values = np.stack([metrics[o.metric] * (1 if o.sense == "max" else -1) for o in parsed],
                      axis=1)[feasible]
    fids = ids[feasible]
    dominated = np.zeros(len(values), bool)
    for a in range(len(values)):
        ge = np.all(values >= values[a], axis=1)
        gt = np.any(values > values[a], axis=1)
        dominated[a] = np.any(ge & gt)
    expected = [tuple(int(x) for x in row) for row in fids[~dominated]]
    front = search(SMALL, rotors=[4], options=options, pareto=objectives,
                   execution=SearchExecution(chunk_sets=50)).rotors[4].pareto
    assert [s.ids for s in front] == expected  # in loop order
    assert len(expected) >= 2


@pytest.mark.parametrize("by", ["max_distance", "min_cost", CRITERION])
@pytest.mark.parametrize("buffer_rows", [10**6, 1])
def test_top_k_and_criterion_with_and_without_second_pass(by, buffer_rows):
    options = DesignOptions.thesis()
    metrics, feasible, _, ids = _brute(SMALL, 4, options)
    v = _criterion(metrics, feasible) if by == CRITERION else _objective(by, metrics)
    order = np.lexsort((np.arange(len(v)), -np.where(feasible, v, -np.inf)))[:7]
    r = search(SMALL, rotors=[4], options=options, pareto=None, top=7, top_by=by,
               execution=SearchExecution(chunk_sets=40,
                                         criterion_buffer_rows=buffer_rows)).rotors[4]
    assert [s.ids for s in r.top] == [tuple(int(x) for x in ids[k]) for k in order]
    p = _criterion(metrics, feasible)
    _assert_set(r.best[CRITERION], ids, metrics, _first_best(p, feasible), 4)


def test_interrupt_keeps_what_is_done():
    calls = []

    def stop_after_two(done, total):
        calls.append((done, total))
        if len(calls) == 2:
            raise KeyboardInterrupt

    full = search(SMALL, rotors=[3, 4], options=DesignOptions.thesis(), pareto=None)
    part = search(SMALL, rotors=[3, 4], options=DesignOptions.thesis(), pareto=None,
                  execution=SearchExecution(chunk_sets=50, progress=stop_after_two))
    assert full.complete and not part.complete
    r = part.rotors[3]
    assert 0 < r.evaluated_sets < r.total_sets
    assert sum(r.rejected_by_check.values()) + r.feasible_sets == r.evaluated_sets
    assert 4 not in part.rotors
    assert calls[-1][0] == r.evaluated_sets
    # The partial counts are those of the first sets in loop order; the picks, P included,
    # are over the sets done.
    assert r.feasible_sets <= full.rotors[3].feasible_sets
    assert r.feasible_sets > 0 and r.best[CRITERION] is not None
    assert r.best["max_distance"].metrics["max_distance_m"] <= (
        full.rotors[3].best["max_distance"].metrics["max_distance_m"])


def test_progress_reaches_the_total():
    seen = []
    search(SMALL, rotors=[3, 4], pareto=None, execution=SearchExecution(
        chunk_sets=100, progress=lambda done, total: seen.append((done, total))))
    assert seen[-1][0] == seen[-1][1] == 2 * 300
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_parquet_round_trip(tmp_path):
    options = DesignOptions.thesis()
    path = tmp_path / "out" / "feasible.parquet"
    result = search(SMALL, rotors=[3, 4], options=options, pareto=None, parquet_path=path,
                    execution=SearchExecution(chunk_sets=60))
    table = pd.read_parquet(path)
    assert list(table.columns) == ["rotors", "battery", "esc", "motor", "propeller",
                                   *METRIC_NAMES]
    for n in (3, 4):
        metrics, feasible, _, ids = _brute(SMALL, n, options)
        part = table[table.rotors == n]
        assert len(part) == result.rotors[n].feasible_sets == int(feasible.sum())
        assert np.array_equal(part[["battery", "esc", "motor", "propeller"]].to_numpy(),
                              ids[feasible])
        for name in METRIC_NAMES:
            np.testing.assert_allclose(part[name].to_numpy(), metrics[name][feasible],
                                       rtol=REL, atol=1e-12)
    assert not list(path.parent.glob("*.tmp"))


def test_scan_reference_gives_the_same_result():
    options = DesignOptions.thesis()
    fast = search(SMALL, rotors=[3, 4, 6], options=options, pareto=None)
    scan = search(SMALL, rotors=[3, 4, 6], options=options, pareto=None,
                  execution=SearchExecution(theta_search="scan"))
    # Same sets, counts and angles; values to rel 1e-12 (the fast path takes V(θ_Z) from the
    # tabulated shape of eq 3.33, a few ulp from the direct evaluation).
    _assert_same(fast.to_json_dict(), scan.to_json_dict())


def _assert_same(a, b, path=""):
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _assert_same(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for x, y in zip(a, b, strict=True):
            _assert_same(x, y, path)
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12), path
    else:
        assert a == b, path


def test_json_document_shape():
    doc = search(SMALL, rotors=[4], options=DesignOptions.thesis()).to_json_dict()
    assert doc["mode"] == "thesis"
    r = doc["rotors"]["4"]
    assert set(r["best"]) == set(OBJECTIVES) | {CRITERION}
    pick = r["best"][CRITERION]
    assert set(pick) == {"set", "metrics", "criterion"}
    assert set(pick["set"]) == {"rotors", "battery", "esc", "motor", "propeller"}
    assert set(pick["metrics"]) == set(METRIC_NAMES)
    assert "criterion" not in r["best"]["max_distance"]
    assert set(r["rejected_by_check"]) == set(CHECK_NAMES)
    assert r["pareto"] and set(r["pareto"][0]) == {"set", "metrics"}


@pytest.mark.parametrize("rotors", [[2], [4.5], [True], []])
def test_bad_rotor_count(rotors):
    with pytest.raises(CopterlabError, match="rotor"):
        search(SMALL, rotors=rotors)


def test_bad_weights():
    with pytest.raises(CopterlabError, match="6 values"):
        search(SMALL, rotors=[4], weights="1,2,3")
    with pytest.raises(CopterlabError, match=">= 0"):
        search(SMALL, rotors=[4], weights=[1, 1, 1, 1, 1, -1])


def test_missing_or_bad_column_names_table_row_and_column():
    bad = SMALL.motors.copy()
    bad.loc[3, "max_speed_rpm"] = np.nan
    cat = Catalog(SMALL.propellers, bad, SMALL.escs, SMALL.batteries, "bad")
    with pytest.raises(CatalogError, match=r"motors, id 3: column 'max_speed_rpm'"):
        search(cat, rotors=[4])
    cat = Catalog(SMALL.propellers.drop(columns="pitch_m"), SMALL.motors, SMALL.escs,
                  SMALL.batteries, "bad")
    with pytest.raises(CatalogError, match="propellers: column 'pitch_m' is missing"):
        search(cat, rotors=[4])


def test_full_throttle_table_and_direct_computation_agree(monkeypatch):
    # Full throttle does not depend on the masses; the search tabulates it per (U_b, R_e)
    # group unless the table would be too large. Both paths call the same physics on the
    # same numbers (the kernel may replace a division by a loop-invariant number with a
    # multiplication by its reciprocal, ≤ 1 ulp): same sets and counts, values to 1e-12.
    import copterlab.design.search as search_module

    options = DesignOptions.thesis()
    tabulated = search(SMALL, rotors=[3, 4], options=options).to_json_dict()
    monkeypatch.setattr(search_module, "FULL_THROTTLE_TABLE_ENTRIES", 0)
    direct = search(SMALL, rotors=[3, 4], options=options).to_json_dict()
    _assert_same(tabulated, direct)


@pytest.mark.parametrize("buffer_rows", [10**6, 30])
def test_two_threads_give_the_same_result(tmp_path, buffer_rows):
    # threads=2 runs the next chunk on a second thread into its own arrays and merges it
    # after the current one: the same counts, picks, P, Pareto front, top-k and Parquet rows
    # (also when the row buffer overflows and P takes a second pass).
    options = DesignOptions.thesis()
    kwargs = dict(rotors=[3, 4], options=options, top=5, top_by=CRITERION)
    one = search(SMALL, parquet_path=tmp_path / "one.parquet", **kwargs,
                 execution=SearchExecution(chunk_sets=40, criterion_buffer_rows=buffer_rows))
    two = search(SMALL, parquet_path=tmp_path / "two.parquet", **kwargs,
                 execution=SearchExecution(chunk_sets=40, criterion_buffer_rows=buffer_rows,
                                           threads=2))
    assert one.to_json_dict() == two.to_json_dict()
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "one.parquet"),
                                  pd.read_parquet(tmp_path / "two.parquet"))
