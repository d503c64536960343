"""The Monte-Carlo on the 2-worker LocalCluster against the in-process
:func:`copterlab.flight.batch.monte_carlo` (the reference): the same draws per vehicle, so
the same failure rate, exit counts and exact percentiles, bit for bit."""

import numpy as np
import pytest

pytest.importorskip("distributed", reason="needs dask[distributed]")

from copterlab.design.distributed import ClusterOptions  # noqa: E402
from copterlab.flight.batch import MonteCarloRanges, monte_carlo  # noqa: E402
from copterlab.flight.distributed import (  # noqa: E402
    _Study,
    _uniform,
    draws,
    monte_carlo_distributed,
)
from copterlab.flight.trajectory import hover  # noqa: E402
from copterlab.flight.vehicle import thesis_vehicle  # noqa: E402


def test_a_batch_draws_exactly_the_in_process_vehicles():
    # the stream of default_rng(seed), jumped to a batch's first vehicle
    ref = np.random.default_rng(7)
    whole = ref.uniform(0.5, 2.0, size=10)
    assert np.array_equal(_uniform(7, 4, 0.5, 2.0, 6), whole[4:])
    r = MonteCarloRanges(mass_scale=(0.9, 1.1))
    study = _Study(50, 7, r, thesis_vehicle(), hover((0, 0, -10), 0, 2.0), "default", "full",
                   None, {}, 100)
    full = monte_carlo(50, r, seed=7, trajectory=study.trajectory)
    part = draws(study, 13, 29)
    assert np.array_equal(part["payload"], full.payload_kg[13:29])
    assert np.array_equal(part["mass"], full.mass_kg[13:29])
    assert np.array_equal(part["inertia"], full.inertia_kg_m2[13:29])
    assert np.array_equal(part["tm"], full.motor_time_constant_s[13:29])
    assert np.array_equal(part["gscale"], full.gain_scale[13:29])


def test_statistics_on_the_cluster_equal_in_process(client):
    # wide gain scatter and payload: some vehicles fail (tilt limit), so the failure rate,
    # the exit counts and the percentiles over the completed flights are all exercised
    r = MonteCarloRanges(gain_scale=(0.2, 3.0), payload_kg=(0.0, 1.5))
    ref = monte_carlo(60, r, seed=4).to_dict()
    got = monte_carlo_distributed(60, r, seed=4,
                                  cluster=ClusterOptions(client=client, task_size=7))
    assert 0 < ref["failure_rate"] < 1
    assert got.to_dict() == ref
    assert got.vehicle_steps > 0
