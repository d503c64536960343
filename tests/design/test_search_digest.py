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
"""

import importlib.util
from pathlib import Path

import pytest

_SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "search_digest.py"
_spec = importlib.util.spec_from_file_location("search_digest", _SCRIPT)
search_digest = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(search_digest)

RECORDED = {
    "thesis-thesis": "8c84f801c65e36a84f5d4068754db6f92ebd0285c68ebfae99c27c92f7148e84",
    "thesis-default": "b6835071185651d75295e04b7291f63ecac4d3eab4c013e7d87496d231ce511a",
    "thesis-formula": "7247f4e9d0190a6bbfeb329dc37aa9fc8317c9cc7db975da438a8ec48b12ea77",
    "market-default": "1789f2e0111e4cdd5df4b69f6838a869656a9e7e98ab914cae150d6a7960459f",
    "market-thesis": "bb8f2a3dcaada9b8ad7466062ca34b16ec289a3c2e19028b8782e3cd021f0a32",
    "market-formula": "e8d87c6422a03e11ffc82054ceda8c6303fd60f937a97dbfabd1ad6f6852f951",
    "tables-default": "578b7e65254686e57c4f21bd52fd50f4fea1b1640655d2e7066edede2adea334",
    "tables-thesis": "8f363511f11362b127d0ad783dc3495c63c8b6ff2f4126c2c96bb434827f5083",
}


def test_every_case_is_recorded():
    assert set(RECORDED) == set(search_digest.CASES)


@pytest.mark.parametrize("case", sorted(RECORDED))
def test_search_digest_unchanged(case):
    assert search_digest.digest(*search_digest.CASES[case]) == RECORDED[case]
