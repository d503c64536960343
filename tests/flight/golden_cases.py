"""Fingerprints (SHA-256) of full flight trajectories, flight summaries, Monte-Carlo
statistics and mission results, for the bit-identity tests of the kernel restructuring.

The values in tests/flight/test_golden_results.py
were recorded from main before the restructuring (issue 16) with

    python tests/flight/golden_cases.py

Every float is hashed by its IEEE-754 bytes (tolerance 0). A fingerprint depends on the
platform's floating-point code generation (LLVM, libm), so the tests compare only on the
platform they were recorded on (:data:`PLATFORM`) and skip with a reason elsewhere.
"""

from __future__ import annotations

import hashlib
import json
import math
import platform

import numpy as np

PLATFORM = "x86_64/numba-0.68"
"""Machine and numba minor version the fingerprints were recorded with."""


def platform_key() -> str:
    import numba

    return f"{platform.machine()}/numba-{'.'.join(numba.__version__.split('.')[:2])}"


def _canon(x):
    if isinstance(x, dict):
        return {k: _canon(v) for k, v in sorted(x.items()) if k != "sim_time_s"}
    if isinstance(x, list | tuple):
        return [_canon(v) for v in x]
    if isinstance(x, float):
        return float(x).hex() if math.isfinite(x) else repr(x)
    return x


def fingerprint(*items) -> str:
    """SHA-256 of arrays (bytes of float64 / int64, with shape) and JSON-able objects."""
    h = hashlib.sha256()
    for it in items:
        if isinstance(it, np.ndarray) and it.dtype != object:
            a = np.ascontiguousarray(it, dtype=np.int64 if it.dtype.kind in "iub"
                                     else np.float64)
            h.update(repr(a.shape).encode())
            h.update(a.tobytes())
        elif isinstance(it, np.ndarray):
            h.update(json.dumps([str(getattr(v, "value", v)) for v in it]).encode())
        else:
            h.update(json.dumps(_canon(it), sort_keys=True).encode())
    return h.hexdigest()[:24]


_FLIGHT_ARRAYS = ("time_s", "position_e", "velocity_e", "euler_rad", "omega_b",
                  "reference_position_e", "reference_yaw_rad", "command_euler_rad",
                  "thrust_command_n", "torque_command_nm", "mass_estimate_kg", "rotor_speed")


def flight_fingerprint(r) -> str:
    """A FlightResult: every time series and the JSON summary (wall time excluded)."""
    return fingerprint(*(getattr(r, a) for a in _FLIGHT_ARRAYS), r.to_dict(),
                       r.saturation_events, r.exit_reason)


def _multirotor(n, layout="x"):
    from copterlab.flight.vehicle import thesis_vehicle

    v = thesis_vehicle()
    k = math.sqrt(4 / n)
    return v.replace(n_rotors=n, layout=layout, spin=None,
                     rotor_speed_max_rad_s=v.rotor_speed_max_rad_s * k,
                     rotor_speed_min_rad_s=v.rotor_speed_min_rad_s * k)


def _table_vehicle():
    from copterlab.flight.vehicle import RotorCoefficientTable, thesis_vehicle

    v = thesis_vehicle()
    speeds = np.array([200.0, 400.0, 600.0, 800.0, 1000.0, 1200.0])
    kt = v.thrust_coefficient_n_s2 * (0.9 + 0.2 * speeds / 1200.0)
    km = v.torque_coefficient_nm_s2 * (0.95 + 0.1 * speeds / 1200.0)
    return v.with_rotor_table(RotorCoefficientTable(tuple(speeds), tuple(kt), tuple(km)))


def flight_cases() -> dict:
    """name → FlightResult of the scenarios the fingerprints cover."""
    from copterlab.flight.simulate import FlightChecks, simulate
    from copterlab.flight.trajectory import smooth_square, thesis_square
    from copterlab.flight.vehicle import thesis_vehicle

    v = thesis_vehicle()
    return {
        "full_default_smooth_payload": simulate(v, smooth_square(), payload_kg=0.5),
        "full_default_thesis_square": simulate(v, thesis_square()),
        "full_thesis_controller": simulate(v, thesis_square(), controller="thesis"),
        "thesis_mode_thesis_controller": simulate(v, thesis_square(), controller="thesis",
                                                  mode="thesis"),
        "thesis_mode_default_controller": simulate(v, thesis_square(), mode="thesis"),
        "hexa_default": simulate(_multirotor(6), smooth_square(), payload_kg=0.5),
        "octo_plus_default": simulate(_multirotor(8, "+"), smooth_square()),
        "rotor_table_default": simulate(_table_vehicle(), smooth_square(), payload_kg=0.3),
        "crash_tilt": simulate(v, smooth_square(), payload_kg=0.5,
                               plant_vehicle=v.replace(motor_time_constant_s=0.6)),
        "ground_exit": simulate(v, smooth_square(), payload_kg=1.0, duration_s=6.0,
                                checks=FlightChecks(ground_z_m=float(
                                    smooth_square().sample(0.0).position_e[2]) - 0.01)),
        "diverged_distance": simulate(v, smooth_square(), payload_kg=1.0, duration_s=6.0,
                                      checks=FlightChecks(divergence_distance_m=0.02)),
    }


def _batch_fingerprint(b) -> str:
    return fingerprint(b.exit_status, b.exit_time_s, b.max_abs_error_m, b.rms_error_m,
                       b.max_abs_error_after_settle_m, b.max_horizontal_error_m,
                       b.max_horizontal_error_after_settle_m, b.max_tilt_rad, b.steps)


def monte_carlo_cases() -> dict:
    """name → MonteCarloResult (tiled n = 4, 6, 8; per-vehicle kernel paths)."""
    from copterlab.flight.batch import MonteCarloRanges, monte_carlo
    from copterlab.flight.trajectory import smooth_square, thesis_square

    wide = MonteCarloRanges(payload_kg=(0.0, 1.5), motor_time_constant_s=(0.05, 0.3),
                            gain_scale=(0.6, 1.4))
    sq = smooth_square()
    return {
        "mc_quad_tiled": monte_carlo(40, wide, seed=3, trajectory=sq, duration_s=10.0),
        "mc_hexa_tiled": monte_carlo(21, wide, seed=4, vehicle=_multirotor(6), trajectory=sq,
                                     duration_s=8.0),
        "mc_octo_tiled": monte_carlo(17, seed=5, vehicle=_multirotor(8, "+"), trajectory=sq,
                                     duration_s=6.0),
        "mc_thesis_mode": monte_carlo(12, seed=6, trajectory=thesis_square(), mode="thesis",
                                      controller="thesis", duration_s=8.0),
        "mc_thesis_controller_full": monte_carlo(10, seed=7, trajectory=sq,
                                                 controller="thesis", duration_s=6.0),
        "mc_rotor_table": monte_carlo(9, seed=8, vehicle=_table_vehicle(), trajectory=sq,
                                      duration_s=6.0),
    }


def monte_carlo_fingerprint(mc) -> str:
    return fingerprint(_batch_fingerprint(mc.batch), mc.to_dict())


_MISSION_ARRAYS = ("time_s", "position_e", "reference_position_e", "velocity_e",
                   "battery_current_a", "terminal_voltage_v", "charge_used_mah", "energy_wh",
                   "tilt_rad", "available_speed_rad_s", "mass_kg", "thrust_command_n",
                   "mass_estimate_kg", "mean_rotor_speed_rad_s")


def mission_fingerprint(r) -> str:
    return fingerprint(*(getattr(r, a) for a in _MISSION_ARRAYS), r.to_dict(),
                       r.saturation_events)


def mission_cases(build) -> dict:
    """name → MissionResult for a build (the thesis's best quadrotor in the tests)."""
    from copterlab.mission.plan import MissionSpec
    from copterlab.mission.simulate import simulate_mission

    return {
        "mission_1kg_1km": simulate_mission(build, MissionSpec(distance_m=600.0)),
        "mission_wind": simulate_mission(build, MissionSpec(distance_m=400.0, payload_kg=0.5,
                                                            wind_e=(3.0, -2.0, 0.0))),
        "mission_battery_out": simulate_mission(build, MissionSpec(distance_m=300.0),
                                                extra_time_s=3000.0),
    }


def main() -> None:
    from copterlab.catalog import load_catalog
    from copterlab.design.options import DesignOptions
    from copterlab.mission.vehicle_from_build import vehicle_from_build

    print("platform", platform_key())
    out = {k: flight_fingerprint(r) for k, r in flight_cases().items()}
    out.update({k: monte_carlo_fingerprint(r) for k, r in monte_carlo_cases().items()})
    build = vehicle_from_build(load_catalog(), 32, 1, 37, 20, 4,
                               DesignOptions(propeller_coefficients="formula"))
    ms = mission_cases(build)
    out.update({k: mission_fingerprint(r) for k, r in ms.items()})
    for k, v in out.items():
        print(f'    "{k}": "{v}",')
    fc = flight_cases()
    for k, r in fc.items():
        print("#", k, r.exit_status.value, r.steps)
    for k, r in ms.items():
        print("#", k, r.status.value, r.steps)


if __name__ == "__main__":
    main()
