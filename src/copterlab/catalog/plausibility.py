"""Plausibility warnings of a catalog: values that pass validation (finite, positive, in
the schema's rules) but are unlikely for a multicopter component, such as the thesis
catalog's propeller 7, 13.5 mm in diameter with a 126.7 mm pitch (a lost decimal point in
the printed table, kept as printed).

Warnings do not stop a search; ``copterlab catalog`` lists them after the problems. Hard
physical range errors are part of validation (:mod:`copterlab.catalog.validation`); this
module is the one place for the softer checks.
"""

from __future__ import annotations

import math

from copterlab.catalog.problems import CatalogProblem

PLAUSIBLE_PITCH_RATIO = (0.2, 2.0)
"""Plausible pitch/diameter ratios H/D [-] of a propeller (also the UIUC reader's)."""

PLAUSIBLE_DIAMETER_M = (0.025, 1.6)
"""Plausible multicopter propeller diameters [m]: 1 in to 63 in."""


def plausibility_warnings(tables: dict, file_names: dict | None = None
                          ) -> list[CatalogProblem]:
    """Every plausibility warning of a catalog's valid rows, in id order per table.

    Parameters
    ----------
    tables : dict of str to DataFrame
        Table name → valid rows indexed by id (``Catalog`` attributes or
        ``ValidatedTable.frame``).
    file_names : dict of str to str, optional
        Table name → file name for the messages (default: the table name).

    Returns
    -------
    list of CatalogProblem
        Located by file, row id and column; ``line`` None (the row id names the row).
    """
    out: list[CatalogProblem] = []
    names = file_names or {}
    props = tables.get("propellers")
    if props is not None and len(props):
        file = names.get("propellers", "propellers")
        lo_r, hi_r = PLAUSIBLE_PITCH_RATIO
        lo_d, hi_d = PLAUSIBLE_DIAMETER_M
        for pid, row in props.iterrows():
            d, h = float(row["diameter_m"]), float(row["pitch_m"])
            if not (math.isfinite(d) and math.isfinite(h) and d > 0):
                continue
            if not lo_d <= d <= hi_d:
                out.append(CatalogProblem(
                    file, int(pid), None, "diameter_m",
                    f"diameter {d * 1e3:.4g} mm is outside the plausible "
                    f"{lo_d * 1e3:g}-{hi_d * 1e3:g} mm of multicopter propellers"))
            ratio = h / d
            if not lo_r <= ratio <= hi_r:
                out.append(CatalogProblem(
                    file, int(pid), None, "pitch_m",
                    f"pitch/diameter {ratio:.3g} ({h * 1e3:.4g} mm / {d * 1e3:.4g} mm) is "
                    f"outside the plausible {lo_r:g}-{hi_r:g}"))
    return out
