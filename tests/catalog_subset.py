"""Small catalogs of thesis rows for tests (imported by name: ``tests`` is on pytest's path).

One helper for every test module that searches or evaluates a few chosen thesis parts.
"""

import pandas as pd

from copterlab.catalog import Catalog, load_catalog

THESIS = load_catalog()


def thesis_subset(batteries, escs, motors, propellers) -> Catalog:
    """A catalog of thesis rows (ids renumbered 1..n in the order given; repeats allowed)."""
    def take(df, ids):
        out = df.loc[list(ids)].reset_index(drop=True)
        out.index = pd.RangeIndex(1, len(out) + 1, name="id")
        return out
    return Catalog(propellers=take(THESIS.propellers, propellers),
                   motors=take(THESIS.motors, motors), escs=take(THESIS.escs, escs),
                   batteries=take(THESIS.batteries, batteries), source="test subset")
