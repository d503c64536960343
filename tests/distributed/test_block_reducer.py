"""The block-range entry of the search without a cluster: evaluating the (battery, ESC)
blocks in ranges and merging the partial reducers in any order gives exactly the result of
:func:`copterlab.design.search.search` (the reference: the in-process search, itself tested
against one-build evaluation in tests/design). Ties are decided by the linear index, so a
merge in reverse order must still pick the first set in loop order."""

import numpy as np
import pytest

from catalog_subset import thesis_subset  # noqa: E402
from copterlab.catalog import Catalog, load_catalog
from copterlab.design.distributed import task_ranges
from copterlab.design.options import DesignOptions
from copterlab.design.search import (
    CRITERION,
    BlockReducer,
    BlockResult,
    SearchPlan,
    SearchQuery,
    search,
    search_block_range,
)

THESIS = load_catalog()


def _merged(plan, ranges, order):
    """Phase 1 and 2 of every range, merged in ``order`` (a permutation of the ranges)."""
    out = {}
    for n in plan.rotors:
        red = BlockReducer(plan, n)
        for q in order:
            red.add(search_block_range(plan, n, *ranges[q]))
        maxima = red.criterion_maxima()
        for q in order:
            part = search_block_range(plan, n, *ranges[q], maxima=maxima)
            # a block result survives its .npz form (what --resume reads back)
            red.add_criterion(BlockResult.from_arrays(part.to_arrays()))
        out[n] = red.result()
    return out


def _json(rotor_results):
    return {n: r.to_dict() for n, r in rotor_results.items()}


@pytest.mark.parametrize("mode", ["thesis", "default"])
def test_ranges_merged_in_any_order_equal_search_on_the_thesis_catalog(mode):
    options = DesignOptions(mode=mode)
    kwargs = dict(top=30, pareto=["payload_kg:max", "cost_usd:min", "max_distance_m:max"])
    ref = search(THESIS, rotors=(3, 4, 6), options=options, **kwargs)
    plan = SearchPlan(THESIS, (3, 4, 6), options, SearchQuery(**kwargs))
    ranges = task_ranges(plan, 1 << 18)  # 12 ranges of 114 blocks
    assert len(ranges) == 12 and ranges[0] == (0, 114) and ranges[-1][1] == 36 * 38
    order = np.random.default_rng(1).permutation(len(ranges))
    got = _merged(plan, ranges, order)
    assert _json(got) == {n: r.to_dict() for n, r in ref.rotors.items()}
    assert [s.ids for s in got[4].top] == [s.ids for s in ref.rotors[4].top]


def test_exact_ties_merged_in_reverse_go_to_the_first_set_in_loop_order():
    # every component twice (identical rows): each set ties with 15 others, and the ranges
    # are merged last block first; every pick and the top 4 must stay those of search()
    cat = thesis_subset(batteries=[32, 32], escs=[1, 1], motors=[37, 37], propellers=[20, 20])
    kwargs = dict(top=4, top_by="max_distance", pareto=None)
    ref = search(cat, rotors=[4], options=DesignOptions.thesis(), **kwargs).rotors[4]
    plan = SearchPlan(cat, (4,), DesignOptions.thesis(), SearchQuery(**kwargs))
    got = _merged(plan, [(0, 1), (1, 2), (2, 3), (3, 4)], [3, 2, 1, 0])[4]
    for name in got.best:
        assert got.best[name].ids == (1, 1, 1, 1) == ref.best[name].ids, name
    assert [s.ids for s in got.top] == [s.ids for s in ref.top]
    assert got.to_dict() == ref.to_dict()


def test_unknown_costs_and_requirements_merge_like_search():
    # a motor and a propeller without a price: the per-cost picks, P (cost weight 1) and the
    # cost front skip their sets; P's maxima come from the known-cost sets of every range
    motors = THESIS.motors.copy()
    motors.loc[[37, 41], "cost_usd"] = np.nan
    props = THESIS.propellers.copy()
    props.loc[20, "cost_usd"] = np.nan
    cat = Catalog(propellers=props, motors=motors, escs=THESIS.escs,
                  batteries=THESIS.batteries, source="thesis, two unknown prices")
    kwargs = dict(top=10, top_by=CRITERION, requirements=["payload_kg>=0.5"])
    ref = search(cat, rotors=(4,), options=DesignOptions(), **kwargs)
    plan = SearchPlan(cat, (4,), DesignOptions(), SearchQuery(**kwargs))
    assert plan.unknown_cost and plan.criterion_uses_cost
    ranges = task_ranges(plan, 1 << 19)
    got = _merged(plan, ranges, list(reversed(range(len(ranges)))))
    assert ref.rotors[4].unknown_cost_sets > 0
    assert _json(got) == {4: ref.rotors[4].to_dict()}


def test_block_range_outside_the_catalog_is_an_error():
    from copterlab.errors import CopterlabError

    plan = SearchPlan(THESIS, (4,), DesignOptions())
    with pytest.raises(CopterlabError, match="outside"):
        search_block_range(plan, 4, 0, plan.blocks + 1)
