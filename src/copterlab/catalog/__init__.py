"""Component catalogs: the thesis catalog shipped with the package, and user catalogs.

Provisional minimal loader (no validation yet); the catalog issue replaces it, keeping
``load_catalog`` and the :class:`Catalog` fields.
"""

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import pandas as pd


@dataclass(frozen=True)
class Catalog:
    """Four component tables indexed by 1-based id, SI units in the column names."""

    propellers: pd.DataFrame
    motors: pd.DataFrame
    escs: pd.DataFrame
    batteries: pd.DataFrame
    source: str


def thesis_catalog_dir() -> Path:
    """Folder of the thesis catalog shipped inside the package."""
    return Path(str(resources.files("copterlab.catalog") / "data"))


def load_catalog(directory=None) -> Catalog:
    """Load a catalog folder (``None``: the built-in thesis catalog)."""
    folder = Path(directory) if directory is not None else thesis_catalog_dir()
    tables = {name: pd.read_csv(folder / f"{name}.csv", index_col="id")
              for name in ("propellers", "motors", "escs", "batteries")}
    return Catalog(**tables, source=str(folder))
