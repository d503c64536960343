"""Fixtures of the plot tests: the thesis's best quadrotor (32, 1, 37, 20) as a vehicle."""

import pytest


@pytest.fixture(scope="session")
def best_quad():
    from copterlab.catalog import load_catalog
    from copterlab.mission.vehicle_from_build import vehicle_from_build

    return vehicle_from_build(load_catalog(), 32, 1, 37, 20, 4)
