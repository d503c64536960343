"""Compiling the shared physics functions for the numba kernels (one model, one place).

The physics functions of :mod:`copterlab.physics` are plain numpy/``math`` code. The
compiled kernels (the search, the simulator, the mission) inline them with
:func:`inline`, which also binds the global names of a function that calls other physics
functions to their compiled versions, so no formula is re-typed in a kernel.
``table_coefficient``, ``first_speed_root``, ``speed_for_thrust_table`` and
``full_throttle_speed_table`` here are the compiled functions of
:mod:`copterlab.physics.coefficient_table`; ``open_circuit_voltage`` is the compiled
:func:`copterlab.physics.battery.open_circuit_voltage` (the LiPo charge curve).
"""

from __future__ import annotations

import types

import numba

from copterlab.physics import battery as _battery
from copterlab.physics import coefficient_table as _table


def inline(fn, **callees):
    """``fn`` compiled with ``numba.njit(inline="always")``, its global names ``callees``
    bound to compiled callees."""
    if callees:
        glb = dict(fn.__globals__)
        glb.update(callees)
        fn = types.FunctionType(fn.__code__, glb, fn.__name__, fn.__defaults__, fn.__closure__)
    return numba.njit(inline="always")(fn)


# Compiled :mod:`copterlab.physics.coefficient_table` (module-level names, so that a kernel
# can call them: numba cannot type a namespace object).
_quadratic_root = inline(_table._quadratic_root)
_bracketed_root = inline(_table._bracketed_root)
_segment_first_root = inline(_table._segment_first_root, _bracketed_root=_bracketed_root)
table_coefficient = inline(_table.table_coefficient)
first_speed_root = inline(_table.first_speed_root, _quadratic_root=_quadratic_root,
                          _segment_first_root=_segment_first_root)
speed_for_thrust_table = inline(_table.speed_for_thrust_table,
                                first_speed_root=first_speed_root)
full_throttle_speed_table = inline(_table.full_throttle_speed_table,
                                   first_speed_root=first_speed_root)

lipo_rest_cell_voltage = inline(_battery.lipo_rest_cell_voltage)
open_circuit_voltage = inline(_battery.open_circuit_voltage,
                              lipo_rest_cell_voltage=lipo_rest_cell_voltage)
