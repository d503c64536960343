"""Bit-identity of the design search against digests recorded from main.

Reference: ``scripts/search_digest.py`` run on main (commit 6bf4e06, before the kernels were
split into named structures and shared chains, issue 16). Each digest covers every
admissible row the kernel writes (float64 bytes, in kernel order), the row indices, the
rejection counts, all 13 picks and best_criterion, the top 20 by P and the Pareto front, for
the thesis and market catalogs in default, thesis and formula mode and a catalog with
speed-dependent propeller tables (the table code paths). Tolerance: none (bit for bit).

The three default-mode digests were re-recorded when the fitted model took its speed trend
(issue 10: C = C0·(n·D²/X0)^a, refitted constants; docs/measured-data.md, "The speed trend
in the default model"); the thesis- and formula-mode digests did not change.

All eight were re-recorded in session 7 (issue 10, the market search's speed), for three
deliberate changes of the arithmetic, each the same equation with another rounding:
V_max at θ_max from the lift ratio without trigonometric functions
(``physics.drag.forward_speed_at_max_pitch``) and θ_max with the vectorisable arccos of
``copterlab.vector_math`` (every mode); the speed trend's hover inversion with its
vectorisable log and exp, and θ_Z's rotor state scaled from the hover state as in the
bisection (the default modes). The counts per check did not change in any case
(tests/design/test_search_counts.py).
"""

import importlib.util
from pathlib import Path

import pytest

_SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "search_digest.py"
_spec = importlib.util.spec_from_file_location("search_digest", _SCRIPT)
search_digest = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(search_digest)

RECORDED = {
    "thesis-thesis": "25f986f127ed407ecdb0ad5536ecabd733276e2dfdb318e7e2129166df888f5c",
    "thesis-default": "ff14d4ffc56b7c832cdffbbb4d4dfc49595ea858ccc765345bdb13df817cbe33",
    "thesis-formula": "681beb9d9305afb09ba6690d382cd7a789aab5522742ecc2a008353666c3aa82",
    "market-default": "2e2bdaeb0c3891251af4fd488182574ddaef5abcf079e3b49327d72f77dde953",
    "market-thesis": "452c3389a9b3dc2b33cd4b082379096464f93a1b222b15230624efe1cd32faec",
    "market-formula": "95b0d281d1a7bf1655c953ec75d00b8bbf5ab14cb62e69ae7685690415e6f284",
    "tables-default": "2691a293506825f3b24ef007a301d1540962f375d21a9c8d39cca3d7042eca31",
    "tables-thesis": "8c21a2f8de9d851f0f6545c6027711ae1f29b32ec03fb4aff32abb927970e919",
}


def test_every_case_is_recorded():
    assert set(RECORDED) == set(search_digest.CASES)


@pytest.mark.parametrize("case", sorted(RECORDED))
def test_search_digest_unchanged(case):
    assert search_digest.digest(*search_digest.CASES[case]) == RECORDED[case]
