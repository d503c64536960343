"""Compatibility rules of real parts: whether a battery, an ESC, a motor and a propeller fit
together at all (docs/catalog.md, "Compatibility checks").

Three pairwise rules, each a feasibility check of :data:`copterlab.design.evaluate.
CHECK_NAMES` (after ``esc_motor_current_margin``, before the powertrain checks):

``battery_esc_voltage``
    the battery's nominal voltage U_b is at most the ESC's ``max_voltage_v``;
``battery_motor_cells``
    the battery's cell count is within the motor's ``min_cells`` .. ``max_cells``;
``propeller_motor_size``
    the propeller's diameter D is within the motor's recommended
    ``min_propeller_diameter_m`` .. ``max_propeller_diameter_m``, with a tolerance of
    :data:`PROPELLER_SIZE_TOLERANCE_M` (catalog diameters are inch values converted to m).

A limit that is not given (NaN: an empty cell or a table without the column) is no
constraint, and a battery without a cell count passes the cell rule. The functions take
numpy arrays that broadcast (the search builds its per-pair tables with them, evaluate
applies them per set: one rule, one place).
"""

from __future__ import annotations

import numpy as np

PROPELLER_SIZE_TOLERANCE_M = 0.5e-3
"""Slack of the propeller size rule [m] (the catalog's designation tolerance): a 15 in
propeller (0.381 m) fits a motor rated "up to 15 in" whatever the rounding of either."""


def _nan(value) -> np.ndarray:
    return np.nan if value is None else np.asarray(value, dtype=float)


def battery_esc_voltage_ok(battery_voltage_v, esc_max_voltage_v) -> np.ndarray:
    """U_b ≤ the ESC's maximum voltage [V] (True where the maximum is not given)."""
    return ~(np.asarray(battery_voltage_v, dtype=float) > _nan(esc_max_voltage_v))


def battery_motor_cells_ok(battery_cells, motor_min_cells, motor_max_cells) -> np.ndarray:
    """min_cells ≤ cells ≤ max_cells (True where a value is not given)."""
    cells = _nan(battery_cells)
    return ~(cells < _nan(motor_min_cells)) & ~(cells > _nan(motor_max_cells))


def cells_limit(battery_cells, motor_min_cells, motor_max_cells) -> np.ndarray:
    """The bound a cell count is compared with for messages: the minimum when below it,
    else the maximum."""
    cells = _nan(battery_cells)
    return np.where(cells < _nan(motor_min_cells), _nan(motor_min_cells),
                    _nan(motor_max_cells))


def propeller_motor_size_ok(diameter_m, motor_min_diameter_m, motor_max_diameter_m
                            ) -> np.ndarray:
    """min − tol ≤ D ≤ max + tol [m] (True where a bound is not given)."""
    d = np.asarray(diameter_m, dtype=float)
    tol = PROPELLER_SIZE_TOLERANCE_M
    return ~(d < _nan(motor_min_diameter_m) - tol) & ~(d > _nan(motor_max_diameter_m) + tol)


def size_limit(diameter_m, motor_min_diameter_m, motor_max_diameter_m) -> np.ndarray:
    """The bound a diameter is compared with for messages [m]: the minimum when below it,
    else the maximum."""
    d = np.asarray(diameter_m, dtype=float)
    low = _nan(motor_min_diameter_m)
    return np.where(d < low - PROPELLER_SIZE_TOLERANCE_M, low, _nan(motor_max_diameter_m))
