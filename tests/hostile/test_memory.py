"""Refusing work that would not fit in memory (issue 11, item 11): the message gives the
memory needed, the memory available and the largest size that fits; nothing is allocated."""

import pytest

from copterlab import memory
from copterlab.errors import CopterlabError
from copterlab.flight.batch import MC_BYTES_PER_VEHICLE, monte_carlo


def test_check_memory_message(monkeypatch):
    monkeypatch.setattr(memory, "available_bytes", lambda: 8_000_000_000)
    memory.check_memory(2_000_000, 1536, "x", "vehicle")  # 3.1 GB < 4 GB: fine
    with pytest.raises(CopterlabError) as e:
        memory.check_memory(1_000_000_000, 1536, "a Monte-Carlo of 1,000,000,000 vehicles",
                            "vehicle")
    assert str(e.value) == (
        "a Monte-Carlo of 1,000,000,000 vehicles would need about 1.5 TB of memory (1.5 kB "
        "per vehicle); 8.0 GB is available, so at most 2,604,166 vehicles fit (half of it)")


def test_monte_carlo_refuses_before_allocating(monkeypatch):
    monkeypatch.setattr(memory, "available_bytes", lambda: 1_000_000)
    # 1,000 vehicles need 1.5 MB > half of 1 MB: refused (a real run of 1,000 works)
    with pytest.raises(CopterlabError, match=r"would need about 1\.5 MB of memory"):
        monte_carlo(1000)
    assert MC_BYTES_PER_VEHICLE >= 840  # the measured peak per vehicle


def test_available_memory_is_positive():
    assert memory.available_bytes() > 0
