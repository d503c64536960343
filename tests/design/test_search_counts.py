"""The market search's counts per check, unchanged by the kernel's arithmetic.

Reference: the counts printed by the tree at the start of session 7 (commit 3054d44, before
the changes that re-recorded the digests of tests/design/test_search_digest.py: the
vectorisable exp, log and arccos, V_max without trigonometry, θ_Z scaled from hover). Those
change the last bits of some metrics, never the side of a limit a set is on: every count
and the feasible sets are the same, exactly.
"""

import pytest

from copterlab.catalog import load_catalog
from copterlab.design.options import DesignOptions
from copterlab.design.search import search

_PAIR_COUNTS = {"esc_motor_current_margin": 13797446, "battery_esc_voltage": 780767,
                "battery_motor_cells": 4456894, "propeller_motor_size": 5818314}
RECORDED = {
    # (mode, rotors): (feasible sets, counts of the checks after the pair checks, in order:
    # hover_speed, hover_esc_current, hover_battery_current, full_throttle_speed,
    # full_throttle_esc_current, full_throttle_battery_current, cannot_hover)
    ("default", 3): (1709034, (725149, 6241, 100098, 0, 261312, 414837, 1274080)),
    ("default", 4): (1479100, (720477, 8613, 182450, 0, 258154, 613734, 1228223)),
    ("default", 6): (1074105, (731528, 15048, 413508, 0, 248819, 871069, 1136674)),
    ("thesis", 4): (2507944, (563579, 12183, 154280, 0, 497543, 755222, 0)),
}
_SET_CHECKS = ("hover_speed", "hover_esc_current", "hover_battery_current",
               "full_throttle_speed", "full_throttle_esc_current",
               "full_throttle_battery_current", "cannot_hover")


@pytest.mark.parametrize("mode", ["default", "thesis"])
def test_market_counts_per_check_unchanged(mode):
    rotors = (3, 4, 6) if mode == "default" else (4,)
    result = search(load_catalog("market"), rotors=rotors, options=DesignOptions(mode=mode),
                    pareto=None)
    for n, r in result.rotors.items():
        feasible, counts = RECORDED[(mode, n)]
        assert r.feasible_sets == feasible, n
        assert tuple(r.rejected_by_check[c] for c in _SET_CHECKS) == counts, n
        assert {c: r.rejected_by_check[c] for c in _PAIR_COUNTS} == _PAIR_COUNTS, n
        assert all(r.rejected_by_check[c] == 0 for c in
                   ("distance_speed", "distance_esc_current", "distance_battery_current")), n
