"""Declared layouts of the flight and mission kernels: status codes and the batch's tile fields.

Each layout is one declared list, turned by :func:`declare` into a named tuple of integer
offsets (``TILE.QW``, ``STATUS.GROUND``): readable in Python, and a compile-time constant
inside ``numba.njit`` code (a global tuple is frozen into the compiled function, so
``T[b + TILE.QW * L]`` compiles to the same fixed offset as a literal number). The last
field ``SIZE`` is the total width.

To add a field: insert one entry in the list; offsets after it move, and every kernel
reads the new numbers at its next compilation (the numba cache is keyed on the sources).
"""

from __future__ import annotations

from collections import namedtuple

from numba.extending import register_jitable


def declare(name: str, *fields):
    """A named tuple of offsets for ``fields`` in order.

    Parameters
    ----------
    name : str
        Type name of the tuple.
    *fields : str or (str, int)
        A field of width 1, or a field and its width (a block of that many entries).

    Returns
    -------
    namedtuple
        Offsets of every field, and ``SIZE``: the sum of the widths.
    """
    names, offsets = [], []
    off = 0
    for f in fields:
        key, width = (f, 1) if isinstance(f, str) else f
        names.append(key)
        offsets.append(off)
        off += int(width)
    return namedtuple(name, [*names, "SIZE"])(*offsets, off)


STATUS = declare("KernelStatus", "RUNNING", "GROUND", "DIVERGED", "TILT", "BATTERY",
                 "VOLTAGE", "LOST_TRACK")
"""Exit status codes of every kernel (simulator, batch, mission): RUNNING while flying, and
at the end of a flight that reached its last step (completed). The simulator uses the first
four; the mission adds the battery, voltage and tracking verdicts and reports distance as
LOST_TRACK."""

EXIT_DETAIL = declare("ExitDetail", "NONE", "NONFINITE", "DISTANCE", "RATE")
"""Why a flight DIVERGED (summary entry ``S_EXIT_DETAIL``)."""

TILE = declare(
    "TileField",
    # rigid-body state, in the order of the single-vehicle state vector (dynamics.N_BODY)
    "PX", "PY", "PZ", "VX", "VY", "VZ", "QW", "QX", "QY", "QZ", "WX", "WY", "WZ",
    ("WRENCH", 4),  # (f, τx, τy, τz) at the end of the last plant step (τ = 0 of the next)
    # plant parameters and lane bookkeeping
    "MINV", "DRAG", "G", "JX", "JY", "JZ", "IJX", "IJY", "IJZ", "AH", "AF",
    "ALIVE", "MINTC", "NEWST", "DETAIL", "WMIN", "WMAX",
    ("RD", 9),  # R_d, row-major
    # attitude loop: ω_d, f_d, controller inertia and gains, torque limits, feedback, ω² limits,
    # cuts counted
    "WDX", "WDY", "WDZ", "FD", "CJX", "CJY", "CJZ", "KPAX", "KPAY", "KPAZ", "KDAX", "KDAY",
    "KDAZ", "TAUXY", "TAUZ", "KFB", "WMINC", "WMAXC",
    "USQLO", "USQHI", "SATN",
    "FMEAS",  # Σ c_T·ω² of the measured speeds
    "TANT",  # tan(tilt_max)
    ("MEM", 8),  # position-loop memory: started, m̂, previous velocity (3), integral (3)
    ("LIM", 8),  # g, m_nom, mass τ, mass ratio min, max, f_min, f_max, integral limit
    ("GAIN", 9),  # k_p, k_d, k_i per axis
    ("SUM", 12),  # error statistics (simulate.error_stats order)
    "ROT",  # then n rotor speeds, n rotor commands, n allocated ω² (tile_fields)
)
"""Fields of a batch tile (``flight.batch``): field f of lane b at ``T[b + f·LANES]``."""


@register_jitable
def tile_fields(n: int) -> int:
    """Fields of a tile for n rotors: the fixed part, then speed, command and ω² per rotor."""
    return TILE.ROT + 3 * n
