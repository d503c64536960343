"""Battery packs in parallel: a catalog option that multiplies the battery table (issue 14).

``k`` identical packs wired in parallel keep the voltage and cell count of one pack and
behave as one battery with k times the capacity (so k times the current at the same C
rate), k times the mass and cost, and 1/k of the internal resistance. Each battery of a
catalog becomes ``packs`` rows, one per pack count 1..packs, with the id
``10·id + k``: battery 32 in 2 packs is battery 322 (:func:`pack_id`, :func:`split_pack_id`);
the name gets the suffix ``" ×k parallel"``. The rows stay in ascending id order (battery,
then pack count), which is the search's loop and tie-break order.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from copterlab.catalog.table import number_array, object_array
from copterlab.errors import CopterlabError

MAX_PACKS = 9
"""Most packs in parallel (the pack count is the last decimal digit of the id)."""


def pack_id(battery_id: int, packs: int) -> int:
    """The id of ``packs`` batteries ``battery_id`` in parallel: ``10·battery_id + packs``."""
    return 10 * int(battery_id) + int(packs)


def split_pack_id(pack: int) -> tuple[int, int]:
    """(battery id, pack count) of an id made by :func:`pack_id`."""
    return int(pack) // 10, int(pack) % 10


def parallel_packs(catalog, packs: int):
    """The catalog with every battery also in 2..``packs`` parallel packs.

    Parameters
    ----------
    catalog : copterlab.catalog.Catalog
    packs : int
        Largest number of packs in parallel, 1 ≤ packs ≤ 9 (1: the catalog unchanged but for
        the ids, ``10·id + 1``).

    Returns
    -------
    Catalog
        Same propellers, motors and ESCs; ``packs`` times as many batteries: capacity_mah,
        mass_kg and cost_usd × k, resistance_ohm / k, voltage_v, max_discharge_c and cells
        unchanged.
    """
    if isinstance(packs, bool) or not (isinstance(packs, int | np.integer)
                                       and 1 <= packs <= MAX_PACKS):
        raise CopterlabError(f"packs must be an integer from 1 to {MAX_PACKS}, got {packs!r}")
    b = catalog.core("batteries")
    if len(b) and int(b.ids.max()) > (np.iinfo(np.int64).max - 9) // 10:
        raise CopterlabError("batteries: ids too large to number their parallel packs")
    k = np.arange(1, int(packs) + 1)
    rows = b.take(np.repeat(np.arange(len(b)), len(k)))
    count = np.tile(k, len(b)).astype(float)
    data = dict(rows.data)
    for column in ("capacity_mah", "mass_kg", "cost_usd"):
        data[column] = number_array(rows.floats(column) * count)
    data["resistance_ohm"] = number_array(rows.floats("resistance_ohm") / count)
    if "name" in rows:
        data["name"] = object_array(
            n if c == 1 else (f"{n} ×{int(c)} parallel" if isinstance(n, str) else n)
            for n, c in zip(rows["name"], count, strict=True))
    ids = number_array(np.repeat(b.ids, len(k)) * 10 + np.tile(k, len(b)), np.int64)
    rows = dataclasses.replace(rows, ids=ids, data=data, _frame=[]).sorted()
    return catalog.with_tables(f"{catalog.source} (batteries in 1-{int(packs)} parallel packs)",
                               batteries=rows)
