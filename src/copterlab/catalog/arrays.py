"""The catalog as float64 numpy arrays in id order, for the search's hot loops.

``catalog.arrays()`` gives one small frozen dataclass per table. Every array of a table has
the same length and order (ascending id, the search's tie-break order); ``id`` is int64,
everything else float64 (``blades`` included, so the arrays go straight into the
vectorised physics and numba kernels). The arrays are writable C-contiguous copies:
changing them does not change the catalog.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from copterlab.catalog.schema import ESC_SWITCHING_DEFAULT

if TYPE_CHECKING:  # only for the type hint: importing this module needs no pandas
    import pandas as pd


@dataclass(frozen=True)
class PropellerArrays:
    """Propellers, shape (n_propellers,) each."""

    id: np.ndarray
    """Component ids, int64."""
    diameter_m: np.ndarray
    """Diameter D [m]."""
    pitch_m: np.ndarray
    """Pitch H [m]."""
    blades: np.ndarray
    """Blade count B, as float64."""
    mass_kg: np.ndarray
    """Mass of one propeller [kg]."""
    cost_usd: np.ndarray
    """Price of one propeller [USD]."""


@dataclass(frozen=True)
class MotorArrays:
    """Motors, shape (n_motors,) each."""

    id: np.ndarray
    """Component ids, int64."""
    kv_rpm_per_v: np.ndarray
    """Speed constant K_V0 [rpm/V]."""
    max_current_a: np.ndarray
    """Maximum current I_mMAX [A]."""
    no_load_current_a: np.ndarray
    """No-load current I_m0 [A]."""
    no_load_voltage_v: np.ndarray
    """No-load test voltage U_m0 [V]."""
    resistance_ohm: np.ndarray
    """Winding resistance R_m [Ω]."""
    mass_kg: np.ndarray
    """Mass [kg]."""
    cost_usd: np.ndarray
    """Price [USD]."""
    max_speed_rpm: np.ndarray
    """Maximum speed N_max [rpm]."""


@dataclass(frozen=True)
class EscArrays:
    """ESCs, shape (n_escs,) each."""

    id: np.ndarray
    """Component ids, int64."""
    max_current_a: np.ndarray
    """Maximum current I_eMAX [A]."""
    resistance_ohm: np.ndarray
    """Resistance R_e [Ω]."""
    mass_kg: np.ndarray
    """Mass [kg]."""
    cost_usd: np.ndarray
    """Price [USD]."""
    switching_loss_coeff: np.ndarray
    """ESC switching loss k_sw [-] (optional column; absent or empty: 0)."""


@dataclass(frozen=True)
class BatteryArrays:
    """Batteries, shape (n_batteries,) each."""

    id: np.ndarray
    """Component ids, int64."""
    capacity_mah: np.ndarray
    """Capacity C_b [mAh]."""
    resistance_ohm: np.ndarray
    """Internal resistance R_b [Ω]."""
    voltage_v: np.ndarray
    """Voltage U_b [V]."""
    max_discharge_c: np.ndarray
    """Maximum discharge rate K_b [1/h, "C"]."""
    mass_kg: np.ndarray
    """Mass [kg]."""
    cost_usd: np.ndarray
    """Price [USD]."""


@dataclass(frozen=True)
class CatalogArrays:
    """All four tables as arrays."""

    propellers: PropellerArrays
    motors: MotorArrays
    escs: EscArrays
    batteries: BatteryArrays


ARRAY_CLASSES = {
    "propellers": PropellerArrays,
    "motors": MotorArrays,
    "escs": EscArrays,
    "batteries": BatteryArrays,
}


OPTIONAL_DEFAULTS = {"escs": {"switching_loss_coeff": ESC_SWITCHING_DEFAULT}}
"""Value of an optional column where a table lacks it or a cell is empty."""


def table_arrays(name: str, frame: pd.DataFrame):
    """One validated table (indexed by id) as its arrays dataclass, in ascending id order."""
    cls = ARRAY_CLASSES[name]
    frame = frame.sort_index()
    values = {"id": np.array(frame.index.to_numpy(), dtype=np.int64, order="C", copy=True)}
    for f in fields(cls):
        if f.name != "id":
            if f.name in OPTIONAL_DEFAULTS.get(name, {}):
                default = OPTIONAL_DEFAULTS[name][f.name]
                column = (frame[f.name].to_numpy(dtype=np.float64, na_value=np.nan)
                          if f.name in frame else np.full(len(frame), np.nan))
                values[f.name] = np.array(np.where(np.isnan(column), default, column),
                                          dtype=np.float64, order="C", copy=True)
                continue
            values[f.name] = np.array(frame[f.name].to_numpy(), dtype=np.float64, order="C",
                                      copy=True)
    return cls(**values)
