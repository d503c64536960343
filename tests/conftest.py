"""Shared test fixtures.

The measured data (UIUC propeller tests, thrust-stand sweeps) carry no licence that lets
copterlab bundle them, so tests read them from ``shared/data`` beside the checkout, where
the project's CI puts a copy.
"""

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO_ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data_dir() -> Path:
    """``shared/data`` beside the repository (thesis catalog and measured data)."""
    if not SHARED_DATA.is_dir():
        pytest.fail(f"shared data folder not found at {SHARED_DATA}")
    return SHARED_DATA


@pytest.fixture(autouse=True)
def fixed_terminal_width(monkeypatch):
    """CLI output is checked at one terminal width (rich wraps at $COLUMNS, 80 when unset),
    so that a long temporary path cannot wrap a phrase a test looks for. Tests that match
    text around paths also collapse whitespace."""
    monkeypatch.setenv("COLUMNS", "200")
