"""Fixtures of the mission tests: the thesis's best quadrotor (32, 1, 37, 20) as a vehicle."""

import pytest


@pytest.fixture(scope="session")
def catalog():
    from copterlab.catalog import load_catalog

    return load_catalog()


@pytest.fixture(scope="session")
def best_quad(catalog):
    """The thesis's best quadrotor by P, default design options pinned to the thesis
    propeller formula (the mission tests' reference numbers are the formula's)."""
    from copterlab.design.options import DesignOptions
    from copterlab.mission.vehicle_from_build import vehicle_from_build

    return vehicle_from_build(catalog, 32, 1, 37, 20, 4,
                              DesignOptions(propeller_coefficients="formula"))
