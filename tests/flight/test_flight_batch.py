"""Batched simulation and Monte Carlo: agreement with single runs, failure rate."""

import dataclasses
import json
import math

import numpy as np
import pytest

from copterlab.errors import CopterlabError
from copterlab.flight.batch import MonteCarloRanges, monte_carlo, run_batch
from copterlab.flight.dynamics import P_MASS, P_TM
from copterlab.flight.simulate import ExitStatus, FlightChecks, build_setup, run_setup, simulate
from copterlab.flight.trajectory import smooth_square
from copterlab.flight.vehicle import thesis_vehicle


def test_single_and_batched_runs_agree():
    # The batched (tiled, vectorised) kernel calls the same scalar functions as the single
    # kernel in the same order, without fastmath: the statistics must agree to the last bit
    # (we allow 1e-12 relative; measured difference 0).
    v = thesis_vehicle()
    traj = smooth_square()
    setup = build_setup(v, traj)
    PP = np.repeat(setup.plant_params[None], 3, axis=0)
    CP = np.repeat(setup.controller_params[None], 3, axis=0)
    PP[1, P_MASS] += 0.5
    PP[1, P_TM] = 0.11
    PP[2, P_TM] = 0.06
    CP[2, 9:12] *= 1.05  # position k_p
    b = run_batch(setup, PP, CP)
    for i in range(3):
        single = run_setup(dataclasses.replace(setup, plant_params=PP[i],
                                               controller_params=CP[i]), record=False)
        assert b.exit_status[i] is single.exit_status
        np.testing.assert_allclose(b.max_abs_error_m[i], single.max_abs_error_m, rtol=1e-12)
        np.testing.assert_allclose(b.rms_error_m[i], single.rms_error_m, rtol=1e-12)
        assert b.max_tilt_rad[i] == pytest.approx(single.max_tilt_rad, rel=1e-12)
    # and the public single-vehicle API gives the same as the batch row
    plant = v.replace(motor_time_constant_s=0.11).with_payload(0.5)
    r = simulate(v, traj, plant_vehicle=plant, record=False)
    np.testing.assert_allclose(b.max_abs_error_m[1], r.max_abs_error_m, rtol=1e-12)


@pytest.mark.parametrize("limits", [{"tilt_exit_rad": math.radians(4.0)},
                                    {"divergence_distance_m": 0.01},
                                    {"ground_z_m": -10.002}])
def test_batched_exits_agree_with_single_runs(limits):
    # Exits in the tiled kernel (tilt, distance, ground) at the same step with the same
    # statistics as single runs; 37 vehicles in chunks of 20 (tiles of 16 lanes: full and
    # padded tiles, two thread groups in the first chunk).
    v = thesis_vehicle()
    setup = build_setup(v, smooth_square(), checks=FlightChecks(**limits))
    nv = 37
    rng = np.random.default_rng(3)
    PP = np.repeat(setup.plant_params[None], nv, axis=0)
    CP = np.repeat(setup.controller_params[None], nv, axis=0)
    PP[:, P_MASS] += rng.uniform(0.0, 1.0, nv)
    PP[:, P_TM] = rng.uniform(0.06, 0.12, nv)
    CP[:, 9:12] *= rng.uniform(0.9, 1.1, (nv, 3))
    b = run_batch(setup, PP, CP, chunk=20)
    assert sum(s is not ExitStatus.COMPLETED for s in b.exit_status) >= 1
    for i in range(nv):
        single = run_setup(dataclasses.replace(setup, plant_params=PP[i],
                                               controller_params=CP[i]), record=False)
        assert b.exit_status[i] is single.exit_status
        assert b.steps[i] == single.steps
        np.testing.assert_allclose(b.max_abs_error_m[i], single.max_abs_error_m, rtol=1e-12)
        np.testing.assert_allclose(b.rms_error_m[i], single.rms_error_m, rtol=1e-12)
        np.testing.assert_allclose(b.max_abs_error_after_settle_m[i],
                                   single.max_abs_error_after_settle_m, rtol=1e-12)
        assert b.max_tilt_rad[i] == pytest.approx(single.max_tilt_rad, rel=1e-12)


def test_monte_carlo_failure_rate_small_sample(tmp_path):
    # Done criterion: payload 0-1 kg, inertia ±20 %, T_m 0.06-0.12 s, gains ±10 % fail in
    # at most 1 % of cases. 200 vehicles here (the 10 000-vehicle figure is in
    # docs/flight.md); with 0 failures in 200 the 95 % upper bound is 1.5 %.
    r = monte_carlo(200, MonteCarloRanges(), seed=7)
    assert r.vehicles == 200
    assert r.failure_rate <= 0.01
    d = r.to_dict()
    assert set(d) >= {"vehicles", "failure_rate", "max_horizontal_error_m"}
    assert set(d["max_horizontal_error_m"]) == {"p50", "p95"}
    assert d["max_horizontal_error_m"]["p95"] <= 0.5
    json.dumps(d)  # plain JSON types
    assert len(r.to_dataframe()) == 200
    assert np.all((r.payload_kg >= 0) & (r.payload_kg <= 1))
    assert np.all((r.motor_time_constant_s >= 0.06) & (r.motor_time_constant_s <= 0.12))
    p = r.plot(tmp_path / "mc.png")
    assert p.stat().st_size > 1000
    # same seed, same study
    again = monte_carlo(5, seed=7)
    np.testing.assert_array_equal(again.payload_kg, r.payload_kg[:5])


def test_monte_carlo_reports_failures():
    # The thesis controller with its gains on the smooth square and T_m up to 0.2 s: the
    # slow motors make it lose control (see test_flight_simulate), and the batch says so.
    r = monte_carlo(4, MonteCarloRanges(payload_kg=(0.0, 0.0), inertia_scale=(1.0, 1.0),
                                        motor_time_constant_s=(0.15, 0.2),
                                        gain_scale=(1.0, 1.0)),
                    seed=1, controller="thesis")
    assert r.failure_rate == 1.0
    assert all(s is not ExitStatus.COMPLETED for s in r.batch.exit_status)


def test_bad_monte_carlo_input():
    with pytest.raises(CopterlabError, match="vehicles"):
        monte_carlo(0)
    with pytest.raises(CopterlabError, match="payload_kg"):
        MonteCarloRanges(payload_kg=(1.0, 0.0))


def test_cli_montecarlo_json(tmp_path):
    from typer.testing import CliRunner

    from copterlab.cli import app

    out = tmp_path / "mc.json"
    res = CliRunner().invoke(app, ["montecarlo", "--vehicles", "8", "--json", str(out)])
    assert res.exit_code == 0, res.output
    d = json.loads(out.read_text())
    assert d["vehicles"] == 8
    assert 0.0 <= d["failure_rate"] <= 1.0
    assert set(d["max_horizontal_error_m"]) == {"p50", "p95"}
