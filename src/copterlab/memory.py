"""Refusing work whose memory would not fit, before allocating it (issue 11, item 11).

A size the user controls (vehicles of a Monte-Carlo, samples of a sensor run) is turned
into the bytes the run would hold at its peak, with a per-item figure measured on the run
itself (stated where it is used); more than :data:`BUDGET_FRACTION` of the memory the
system reports available is refused with a :class:`~copterlab.errors.CopterlabError` that
gives the memory needed, the memory available and the largest size that fits, rather than
being killed by the kernel part way.
"""

from __future__ import annotations

import os

from copterlab.errors import CopterlabError

__all__ = ["BUDGET_FRACTION", "available_bytes", "check_memory", "format_bytes"]

BUDGET_FRACTION = 0.5
"""Share of the available memory one run may plan to use."""

_FALLBACK_BYTES = 4 * 2**30
"""Assumed available memory where the system does not say (4 GiB)."""


def available_bytes() -> int:
    """Memory the system reports available [B] (Linux ``MemAvailable``, else the free
    physical pages, else 4 GiB)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return _FALLBACK_BYTES


def format_bytes(n: float) -> str:
    """``1.5 GB``-style size (powers of 1000)."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n) < 1000 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} PB"  # pragma: no cover


def check_memory(count: float, bytes_each: float, what: str, unit: str,
                 fixed_bytes: float = 0.0) -> None:
    """Refuse ``count`` items of ``bytes_each`` when they exceed the budget.

    Parameters
    ----------
    count : float
        Number of items (may be huge; a float is fine).
    bytes_each : float
        Peak bytes per item [B].
    what : str
        The request as the message names it (``"montecarlo --vehicles 1000000000"``).
    unit : str
        The item's name in the message (``"vehicle"``, ``"sample"``).
    fixed_bytes : float
        Bytes independent of ``count`` [B].

    Raises
    ------
    CopterlabError
        ``"<what> would need about 1.5 TB of memory (1.5 kB per vehicle); 8.0 GB are
        available, so at most 2,666,666 vehicles fit"``.
    """
    need = fixed_bytes + float(count) * bytes_each
    have = available_bytes()
    budget = BUDGET_FRACTION * have
    if need > budget:
        most = max(0, int((budget - fixed_bytes) // bytes_each))
        raise CopterlabError(
            f"{what} would need about {format_bytes(need)} of memory "
            f"({format_bytes(bytes_each)} per {unit}); {format_bytes(have)} is available, "
            f"so at most {most:,} {unit}s fit (half of it)")
