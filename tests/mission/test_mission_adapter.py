"""The flight internals the mission loop uses, checked by name, so that a change in the
flight half shows up here with a clear message (fix it in mission/flight_adapter.py)."""

import inspect

import pytest

from copterlab.mission import flight_adapter as F

EXPECTED = {
    "default_position_update": ("pos", "vel", "R", "rotor", "Mc", "ref", "cp", "mem", "dt", "n"),
    "default_attitude_update": ("R", "w", "rotor", "inv", "cp", "mem", "n", "w_cmd"),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_controller_kernel_signatures(name):
    fn = getattr(F, name)
    params = tuple(inspect.signature(fn.py_func).parameters)
    assert params == EXPECTED[name], (
        f"flight.controllers.{name} now takes {params}; update mission/flight_adapter.py "
        "and mission/simulate.py")


def test_layout_constants_exist():
    for name in ("C_FMAX", "C_USQ_MAX", "M_F_D", "M_MASS_HAT", "M_SATURATED", "N_CTRL_MEMORY",
                 "N_BODY", "P_MASS"):
        assert isinstance(getattr(F, name), int), name
    assert callable(F.plant_step) and callable(F.reference_table)
