"""The tiled batch kernel against single runs, bit for bit, for n = 3, 4, 6, 8 rotors and
every option the tiled kernel accepts (``batch._tiled_supported``).

Reference: the per-vehicle kernel ``run_setup`` on each vehicle's parameter rows; tolerance
0 (exit status, steps and every statistic equal). The vehicles of a case differ in payload,
motor lag and gains, and fill a whole tile and a padded one. n = 3 is not a ``Vehicle``
(a tricopter needs a tilting tail rotor, so it is refused); its case takes three rotors of
the hexacopter's mixers and pseudo-inverse as a kernel-level check of the generic path
(it loses control: the exits are exercised too).
"""

import dataclasses
import math

import numpy as np
import pytest

from copterlab.flight import controllers as C
from copterlab.flight.batch import LANES, _tiled_supported, run_batch
from copterlab.flight.dynamics import N_BODY, P_MASS, P_TM
from copterlab.flight.simulate import (
    ExitStatus,
    FlightChecks,
    SimulationOptions,
    ThesisQuirks,
    build_setup,
    run_setup,
)
from copterlab.flight.trajectory import smooth_square
from copterlab.flight.vehicle import thesis_vehicle

_FIELDS = ("max_abs_error_m", "rms_error_m", "max_abs_error_after_settle_m",
           "max_horizontal_error_m", "max_horizontal_error_after_settle_m", "max_tilt_rad")


def _vehicle(n):
    v = thesis_vehicle()
    k = math.sqrt(4 / n)
    return v.replace(n_rotors=n, layout="x", spin=None,
                     rotor_speed_max_rad_s=v.rotor_speed_max_rad_s * k,
                     rotor_speed_min_rad_s=v.rotor_speed_min_rad_s * k)


def _three_rotor_setup(**options):
    s = build_setup(_vehicle(6), smooth_square(), **options)
    Mc = np.ascontiguousarray(s.controller_mixer[:, :3])
    return dataclasses.replace(
        s, state0=s.state0[:N_BODY + 3].copy(),
        plant_mixer=np.ascontiguousarray(s.plant_mixer[:, :3]), controller_mixer=Mc,
        controller_inverse=np.ascontiguousarray(np.linalg.pinv(Mc)))


OPTIONS = {
    "default": {},
    "finite_difference_reference": {"quirks": ThesisQuirks(finite_difference_reference=True)},
    "program_allocation": {"quirks": ThesisQuirks(program_allocation=True)},
    "program_f_min": {"quirks": ThesisQuirks(program_f_min=True)},
    "attitude_1khz": {"options": SimulationOptions(attitude_rate_hz=1000.0)},
    "position_50hz": {"options": SimulationOptions(position_rate_hz=50.0,
                                                   attitude_rate_hz=250.0)},
    "tight_exits": {"checks": FlightChecks(divergence_distance_m=0.08, tilt_exit_rad=0.25,
                                           divergence_rate_rad_s=3.0)},
    "plant_vehicle_and_ground": {"checks": FlightChecks(ground_z_m=-10.02),
                                 "options": SimulationOptions(initial_rotor_speed_rad_s=400.0)},
}


def _setup(n, name):
    opts = dict(OPTIONS[name], duration_s=3.0)
    opts["checks"] = dataclasses.replace(opts.get("checks", FlightChecks()), settle_time_s=1.0)
    if n == 3:
        return _three_rotor_setup(**opts)
    v = _vehicle(n)
    if name == "plant_vehicle_and_ground":
        opts["plant_vehicle"] = v.replace(motor_time_constant_s=0.12).with_payload(0.4)
    return build_setup(v, smooth_square(), **opts)


def _check_batch_equals_single(setup):
    nv = LANES + 2
    PP = np.repeat(setup.plant_params[None], nv, axis=0)
    CP = np.repeat(setup.controller_params[None], nv, axis=0)
    PP[:, P_MASS] += np.linspace(0.0, 0.8, nv)
    PP[:, P_TM] = np.linspace(0.05, 0.2, nv)
    CP[:, C.C_KPA_X] *= np.linspace(0.7, 1.3, nv)
    CP[1, C.C_TAU_XY] *= 0.003  # a torque-limited vehicle among free ones
    assert _tiled_supported(setup, PP)  # the case exercises the tiled kernel
    b = run_batch(setup, PP, CP)
    statuses = set()
    for i in range(nv):
        single = run_setup(dataclasses.replace(setup, plant_params=PP[i],
                                               controller_params=CP[i]), record=False)
        assert b.exit_status[i] is single.exit_status, i
        assert b.steps[i] == single.steps, i
        for name in _FIELDS:
            np.testing.assert_array_equal(getattr(b, name)[i], getattr(single, name),
                                          err_msg=f"vehicle {i}: {name}")
        statuses.add(single.exit_status)
    return statuses


@pytest.mark.parametrize("n", [3, 4, 6, 8])
def test_tiled_batch_matches_single_runs_for_each_rotor_count(n):
    statuses = _check_batch_equals_single(_setup(n, "default"))
    if n == 3:
        assert ExitStatus.COMPLETED not in statuses  # 3 fixed rotors cannot hold yaw
    else:
        assert ExitStatus.COMPLETED in statuses


@pytest.mark.parametrize("name", sorted(set(OPTIONS) - {"default"}))
@pytest.mark.parametrize("n", [4, 6])
def test_tiled_batch_matches_single_runs_for_each_accepted_option(n, name):
    statuses = _check_batch_equals_single(_setup(n, name))
    if name == "tight_exits":
        assert statuses - {ExitStatus.COMPLETED}
