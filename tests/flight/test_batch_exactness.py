"""The tiled batch kernel against single runs, bit for bit, where its shortcuts switch.

The tiled kernel (copterlab.flight.batch) runs the attitude update first without the
rarely active limits (torque sat_gd, roll/pitch scale, yaw bound, collective
bounds) and repeats it in full
for a tile where a lane reaches one; it takes the rotor wrench at the start of a step from
the end of the step before and runs the position loop and the error statistics across
vehicles. Each of these gives the single kernel's numbers exactly (reference: the single
kernel ``run_setup``, tolerance 0), also in tiles that mix limited and free vehicles.
"""

import dataclasses

import numpy as np

from copterlab.flight import controllers as C
from copterlab.flight.batch import LANES, run_batch
from copterlab.flight.dynamics import P_MASS, P_TM
from copterlab.flight.simulate import build_setup, run_setup
from copterlab.flight.trajectory import smooth_square
from copterlab.flight.vehicle import thesis_vehicle

_FIELDS = ("max_abs_error_m", "rms_error_m", "max_abs_error_after_settle_m",
           "max_horizontal_error_m", "max_horizontal_error_after_settle_m", "max_tilt_rad")


def test_saturating_and_free_vehicles_in_one_tile_match_single_runs_exactly():
    setup = build_setup(thesis_vehicle(), smooth_square(), duration_s=8.0)
    nv = LANES + 3  # a full tile and a padded one
    PP = np.repeat(setup.plant_params[None], nv, axis=0)
    CP = np.repeat(setup.controller_params[None], nv, axis=0)
    PP[:, P_MASS] += np.linspace(0.0, 1.0, nv)  # unknown payloads
    PP[:, P_TM] = np.linspace(0.06, 0.12, nv)
    limited = {1: (C.C_TAU_XY, 0.003),  # roll/pitch torque limit (sat_gd)
               4: (C.C_TAU_Z, 0.0005),  # yaw torque limit
               7: (C.C_USQ_MIN, 8.0),  # ω_min near hover: yaw bound, thrust interval
               10: (C.C_USQ_MAX, 0.3),  # ω_max² 1.3-1.6 × hover: thrust interval
               LANES + 1: (C.C_TAU_XY, 0.003)}  # a limited vehicle in the padded tile
    for i, (slot, factor) in limited.items():
        CP[i, slot] *= factor
    b = run_batch(setup, PP, CP)
    for i in range(nv):
        single = run_setup(dataclasses.replace(setup, plant_params=PP[i],
                                               controller_params=CP[i]), record=False)
        assert b.exit_status[i] is single.exit_status, i
        assert b.steps[i] == single.steps, i
        for name in _FIELDS:
            np.testing.assert_array_equal(getattr(b, name)[i], getattr(single, name),
                                          err_msg=f"vehicle {i}: {name}")
        if i in limited:  # the limit acted: the flight differs from the unlimited one
            free = run_setup(dataclasses.replace(setup, plant_params=PP[i]), record=False)
            assert not np.array_equal(free.max_abs_error_m, single.max_abs_error_m), i
