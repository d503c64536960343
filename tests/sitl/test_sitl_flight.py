"""Scripted SITL flights (hover, square) with sensor noise and the estimator in the loop,
and the pieces of the loop checked against closed forms.

Bounds and their sources:
- roll/pitch estimate RMS ≤ 1° in hover and ≤ 2° on the square: the issue's acceptance
  criteria;
- hover position hold: |true − reference| ≤ 0.1 m per axis over the 10 s hold, i.e. 5σ of
  the 2 cm position-sensor noise the controller sees;
- square tracking: ≤ 0.3 m per axis (3 % of the 10 m side, the same bound as a smooth
  leg's corner cut of the flight tests); the figures are also reported in the JSON;
- the ESC never passes more than the idle pulse before the arming hold and spool are over
  (spec/onboard.md: no full throttle at power-up).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from sitl_setup import ALTITUDE_M, make_sitl

from copterlab.errors import CopterlabError
from copterlab.flight.vehicle import thesis_vehicle
from copterlab.onboard.esc import pulse_to_command
from copterlab.onboard.flight_controller import (
    FlightController,
    FlightControllerConfig,
    FlightControllerError,
    PropulsionModel,
    gains_from_params,
    onboard_parameter_store,
)
from copterlab.onboard.modes import FlightState
from copterlab.onboard.sim.esc_outputs import RecordingEscOutputs
from copterlab.sitl.harness import Pacing, Sitl
from copterlab.sitl.plant import Plant
from copterlab.sitl.scenario import Pilot, run_scenario


@pytest.fixture(scope="module")
def hover_run():
    sitl = make_sitl(seed=1)
    result = run_scenario(sitl, "hover", altitude_m=ALTITUDE_M)
    return sitl, result


@pytest.fixture(scope="module")
def square_run():
    sitl = make_sitl(seed=2)
    result = run_scenario(sitl, "square", altitude_m=ALTITUDE_M)
    return sitl, result


def test_hover_holds_position_with_estimate_within_1_deg(hover_run):
    sitl, r = hover_run
    assert r.exit_status == "completed", r.exit_reason
    roll, pitch = r.attitude_rms_error_deg
    assert roll <= 1.0 and pitch <= 1.0  # acceptance criterion
    rec = sitl.record
    m = rec.mission
    assert m.sum() * sitl.fc.config.loop_rate_hz ** -1 == pytest.approx(10.0, abs=0.01)
    err = np.abs(rec.reference_e[m] - rec.position_e[m])
    assert np.all(err.max(axis=0) <= 0.1)  # 5σ of the 2 cm position noise
    # the hold is at the take-off point ALTITUDE_M above home
    assert np.allclose(rec.reference_e[m][-1], [0.0, 0.0, ALTITUDE_M], atol=0.05)
    assert r.max_abs_error_m == pytest.approx(tuple(err.max(axis=0)))


def test_hover_with_the_ekf_meets_the_same_bounds():
    from copterlab.flight.vehicle import thesis_vehicle as tv

    cfg = FlightControllerConfig(tv(), calibration_samples=500, estimator="ekf")
    sitl = make_sitl(seed=5, config=cfg)
    # a 4 s hold (the complementary filter's fixture holds 10 s): the EKF starts at its
    # steady-state covariance, so there is no convergence phase that a short hold hides
    r = run_scenario(sitl, "hover", altitude_m=ALTITUDE_M, hover_s=4.0)
    assert r.exit_status == "completed", r.exit_reason
    assert sitl.record.mission.sum() / sitl.fc.config.loop_rate_hz == pytest.approx(
        4.0, abs=0.01)
    assert max(r.attitude_rms_error_deg) <= 1.0  # acceptance criterion
    assert max(r.max_abs_error_m) <= 0.1  # 5σ of the 2 cm position noise


def test_hover_flies_the_whole_state_sequence(hover_run):
    sitl, r = hover_run
    seq = sitl.states_seen()
    assert seq == [FlightState.DISARMED, FlightState.ARMED, FlightState.TAKING_OFF,
                   FlightState.FLYING, FlightState.LANDING, FlightState.DISARMED]
    texts = [e for _, e in r.events]
    assert any(t.startswith("IMU calibrated") for t in texts)
    assert any("mission complete" in t for t in texts)
    assert not any(t.startswith("crash") for t in texts)
    # back on the ground below the hold point, within the hold bound
    assert sitl.plant.on_ground
    assert np.hypot(*sitl.plant.position_e[:2]) <= 0.1


def test_esc_never_above_idle_before_the_spool_is_over(hover_run):
    sitl, r = hover_run
    rec = sitl.record
    idle = sitl.fc.params.get_int("ESC_IDLE_US")
    t_ready = next(t for t, e in r.events if e.startswith("ESC armed"))
    before = rec.time_s < t_ready - 1e-9
    assert rec.pulses_us[before].max() <= idle
    # before arming every pulse is exactly 1000 µs (motors off)
    t_arm = next(t for t, e in r.events if "-> ARMED" in e)
    assert np.all(rec.pulses_us[rec.time_s < t_arm - 1e-9] == 1000)
    assert rec.pulses_us.max() < 2000


def test_square_completes_with_estimate_within_2_deg(square_run):
    sitl, r = square_run
    assert r.exit_status == "completed", r.exit_reason
    roll, pitch = r.attitude_rms_error_deg
    assert roll <= 2.0 and pitch <= 2.0  # acceptance criterion
    ex, ey, ez = r.max_abs_error_m
    assert max(ex, ey, ez) <= 0.3
    rec = sitl.record
    m = rec.mission
    assert m.sum() / sitl.fc.config.loop_rate_hz == pytest.approx(20.0, abs=0.01)
    ref = rec.reference_e[m]
    # the reference visits the four corners of the 10 m square (Table 27) at 3 m
    for corner in ([10.0, 0.0], [10.0, 10.0], [0.0, 10.0]):
        assert np.min(np.hypot(*(ref[:, :2] - corner).T)) < 1e-2
    # at the take-off altitude above the estimated home (a fix-noise-sized offset)
    assert np.ptp(ref[:, 2]) < 1e-9 and ref[0, 2] == pytest.approx(ALTITUDE_M, abs=0.02)
    d = r.to_dict()
    assert set(d["attitude_rms_error_deg"]) == {"roll", "pitch"}
    assert set(d["max_abs_error_m"]) == {"x", "y", "z"}


def test_propulsion_map_inverts_exactly():
    # speed(throttle(ω)) = ω: full_throttle_speed solves the same steady-state chain
    # (eqs 3.5, 3.12-3.14) for ω at U = σ·U_b; relative 1e-9.
    p = PropulsionModel.thesis_build(thesis_vehicle())
    w = np.array([250.0, 493.0, 800.0, 1100.0])
    sig = p.throttles(w, 15.2, np.zeros(4))
    back = p.speeds(sig, 15.2, np.zeros(4))
    assert np.allclose(back, w, rtol=1e-9)
    assert np.all(np.diff(sig) > 0) and np.all(sig < 1.0)
    assert p.speed(0.0, 15.2) == 0.0  # 1000 µs stops the motor
    assert pulse_to_command(1000) == 0.0


def test_plant_rests_on_ground_and_hovers_at_the_hover_speed():
    v = thesis_vehicle()
    plant = Plant(v)
    for _ in range(200):  # rotors at idle-like speed: stays on the ground
        plant.step(np.full(4, 200.0))
    assert plant.on_ground and plant.position_e[2] == 0.0
    assert plant.specific_force_b == pytest.approx((0.0, 0.0, v.gravity_m_s2))
    air = Plant(v, position_e=(0.0, 0.0, 5.0))
    air.s[13:] = v.hover_rotor_speed_rad_s
    for _ in range(1000):  # hover speed √(mg/(n c_T)): no vertical acceleration
        air.step(np.full(4, v.hover_rotor_speed_rad_s))
    assert air.position_e[2] == pytest.approx(5.0, abs=1e-9)
    assert air.specific_force_b[2] == pytest.approx(v.gravity_m_s2, rel=1e-9)
    fall = Plant(v, position_e=(0.0, 0.0, 5.0))
    for _ in range(1000):  # rotors stopped: free fall, z = 5 − g t²/2, accelerometer 0
        fall.step(np.zeros(4))
    assert fall.position_e[2] == pytest.approx(5.0 - 0.5 * v.gravity_m_s2, rel=1e-6)
    assert np.allclose(fall.specific_force_b, 0.0, atol=1e-9)


def test_touchdown_is_recorded_with_its_speed():
    v = thesis_vehicle()
    plant = Plant(v, position_e=(0.0, 0.0, 1.0))
    for _ in range(1000):
        plant.step(np.zeros(4))
    td = plant.touchdowns[0]
    # free fall from 1 m: v = √(2 g h) = 4.43 m/s (step 1 ms: within 0.01 m/s)
    assert td.vertical_speed_m_s == pytest.approx(-math.sqrt(2 * v.gravity_m_s2), abs=0.01)
    assert plant.on_ground and np.allclose(plant.velocity_e, 0.0)


def test_gain_parameters_round_trip_in_their_units():
    v = thesis_vehicle()
    cfg = FlightControllerConfig(v)
    store = onboard_parameter_store(v, cfg.gains)
    # k_p,φ [N·m/rad] = J_xx · k_p [1/s²] (Table 26's units): 0.0034 · 400 = 1.36
    assert store.get_float("ATT_RLL_P") == pytest.approx(0.0034 * cfg.gains.kp_att[0])
    back = gains_from_params(store, v, cfg.gains)
    assert np.allclose(back.kp_att, cfg.gains.kp_att)
    assert np.allclose(back.kd_pos, cfg.gains.kd_pos)
    assert len(store) == 31 and list(store)[0] == "POS_XY_P"


def test_gain_parameter_write_reaches_the_controller():
    from copterlab.flight import controllers as fc

    sitl = make_sitl(seed=7)
    sitl.fc.params.set("ATT_RLL_P", 2.04)  # N·m/rad
    # the controller's k_p is per unit inertia: 2.04 / J_xx (0.0034 kg·m², Table 25) = 600
    assert sitl.fc._cp[fc.C_KPA_X] == pytest.approx(600.0, rel=1e-6)
    sitl.fc.params.set("POS_Z_I", 1.0)
    assert sitl.fc._cp[fc.C_KIZ] == pytest.approx(1.0)


def test_flight_controller_rejects_wrong_channel_count():
    from copterlab.onboard.sim.bus import SimI2CBus
    from copterlab.onboard.sim.clock import SimClock
    from copterlab.sitl.harness import SimBattery, SimPositionSensor

    v = thesis_vehicle()
    with pytest.raises(FlightControllerError, match="6 ESC channels for a vehicle with 4"):
        FlightController(SimI2CBus(), SimClock(), RecordingEscOutputs(6),
                         SimPositionSensor(), SimBattery(), FlightControllerConfig(v))
    with pytest.raises(FlightControllerError, match="estimator"):
        FlightControllerConfig(v, estimator="kalman")


def test_wrong_who_am_i_keeps_the_vehicle_disarmed():
    sitl = make_sitl(seed=3)
    sitl.imu.who_am_i = 0x70  # an MPU6500 at the address
    sitl.run_for(0.5)
    r = sitl.fc.machine.arm(sitl.time_s)
    assert not r.accepted and "IMU" in r.reason
    assert any("WHO_AM_I" in e.event and "MPU6500" in e.event for e in sitl.events)
    assert sitl.fc.machine.state is FlightState.DISARMED
    assert sitl.esc_outputs.last_pulses_us == (1000,) * 4


def test_realtime_pacing_waits_for_the_wall_clock():
    # with realtime=True (what --mavlink selects) simulated time never runs ahead of the
    # wall clock: a lower bound only (a loaded machine may be slower than real time)
    sitl = make_sitl(seed=6, pacing=Pacing(realtime=True))
    import time

    t0 = time.monotonic()
    sitl.run_for(0.3)
    assert time.monotonic() - t0 >= 0.3 - 0.02


def test_bad_altitude_and_seed_are_refused_before_flying():
    # TKOFF_ALT's range [0.5, 120] m (params.py); NaN is not "the default" for a user
    sitl = make_sitl(seed=8)
    for alt in (-5.0, 0.0, 0.49, 120.5, math.nan, math.inf, "ten", True):
        with pytest.raises(CopterlabError, match="take-off altitude must be"):
            run_scenario(sitl, "hover", altitude_m=alt)
    assert sitl.time_s == 0.0  # nothing flown
    for seed in (-1, 1.5, "1", True):
        with pytest.raises(CopterlabError, match="seed must be an integer >= 0"):
            Sitl(seed=seed)
    with pytest.raises(CopterlabError, match="hover time must be > 0 s"):
        run_scenario(sitl, "hover", hover_s=0.0)


def test_denied_take_off_ends_the_script_with_its_reason():
    # the flight controller DENIES an out-of-range altitude (no retry can help): the
    # pilot logs why and stops at once, well before the 600 s limit
    sitl = make_sitl(seed=9)
    pilot = Pilot(sitl, -5.0)

    def refused(s):
        pilot.update()
        return pilot.refused is not None

    assert sitl.run_until(refused, 10.0)
    assert "take-off refused: altitude -5 m outside [0.5, 120]" in pilot.refused
    assert any(e.event == pilot.refused for e in sitl.events)
    assert sitl.fc.machine.state is FlightState.ARMED


def test_arm_rejected_for_good_is_reported_and_nothing_is_measured():
    # battery at 13.5 V < FS_BATT_V 14 V: arming stays temporarily rejected; the script
    # gives up after Pilot.RETRY_S of retries with exit status command_refused, and the
    # never-flown run has no error figures (None, JSON null), not a perfect 0.0
    sitl = make_sitl(seed=10)
    sitl.set_battery_voltage(13.5)
    r = run_scenario(sitl, "hover", altitude_m=ALTITUDE_M)
    assert r.exit_status == "command_refused"
    assert r.exit_reason.startswith("arm refused: arming denied") and "10 s" in r.exit_reason
    assert r.exit_reason in [e for _, e in r.events]
    t_cal = next(t for t, e in r.events if e.startswith("IMU calibrated"))
    assert r.sim_time_s == pytest.approx(t_cal + Pilot.RETRY_S, abs=2 * 0.004)
    assert r.attitude_rms_error_deg == (None, None)
    assert r.max_abs_error_m == (None, None, None)
    d = r.to_dict()
    assert d["attitude_rms_error_deg"] == {"roll": None, "pitch": None}
    assert d["max_abs_error_m"] == {"x": None, "y": None, "z": None}
