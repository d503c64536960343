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

All eight were re-recorded in session 7 (issue 10, the market search's speed), for two
deliberate changes of the arithmetic, each the same equation with another rounding:
V_max at θ_max from the lift ratio without trigonometric functions
(``physics.drag.forward_speed_at_max_pitch``: every mode), and the speed trend's hover
inversion with the vectorisable log and exp of ``copterlab.vector_math`` and θ_Z's rotor
state scaled from the hover state as in the bisection (the default modes). The counts per
check did not change in any case.
"""

import importlib.util
from pathlib import Path

import pytest

_SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "search_digest.py"
_spec = importlib.util.spec_from_file_location("search_digest", _SCRIPT)
search_digest = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(search_digest)

RECORDED = {
    "thesis-thesis": "eff82ab29398840b45a4885d8c5ce9541a341c7e83443e60491caeb63c8e533c",
    "thesis-default": "04b04a7210ebf6f987de25b2c340432f539fc41d35030c2e3adc3dbcbd5ffe4f",
    "thesis-formula": "55ed7c6b1094b6d1a086c9d5a70fd034382a2466dbc0671e7ba0d4f33b86f4dc",
    "market-default": "f45567630d29a944104d038c83bec0c67304e7e94e8e4eb9d347dda79dfbbc0a",
    "market-thesis": "2a90cd4bcf22964a094c8604ae60363171b35b4882b99bee09725bcfe46def5a",
    "market-formula": "0a90de92cf096531e1605102568c7b9ca67431f15e8cdcf50d8152e34a91aa7d",
    "tables-default": "ac3082b7eec07a282bef60f04ece416db263fb58532124d7e0aafeaf6069401a",
    "tables-thesis": "e18a37d02139567157388dfe20880864cecc354be4fd1cdde05ed3327e6baefb",
}


def test_every_case_is_recorded():
    assert set(RECORDED) == set(search_digest.CASES)


@pytest.mark.parametrize("case", sorted(RECORDED))
def test_search_digest_unchanged(case):
    assert search_digest.digest(*search_digest.CASES[case]) == RECORDED[case]
