"""MAVSDK's native library (the ``mavsdk`` wheel, C++ core through ctypes) as the ground
station, unchanged: it connects, sees health OK (GNSS, home, pre-arm check), uploads a
delivery mission with MissionRaw, reads it back identical, arms (its COMMAND_LONG carries
NaN in the unused parameters), starts the mission (PX4: DO_SET_MODE AUTO.MISSION) and
follows its progress to the landing at home.

The SITL runs in a background thread as fast as it can (no real-time pacing: the test
must stay short); MAVSDK's own timeouts are wall-clock and generous. Expected values:
MAVSDK's telemetry rules (health from SYS_STATUS present/enabled/healthy bits, armable from
MAV_SYS_STATUS_PREARM_CHECK, home from HOME_POSITION) and docs/onboard-link.md.
"""

from __future__ import annotations

import math
import socket
import threading
import time

import numpy as np
import pytest
from sitl_setup import make_sitl

from copterlab.onboard.mission import (
    CMD_DO_GRIPPER,
    CMD_NAV_LAND,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
)
from copterlab.onboard.modes import FlightState
from copterlab.sitl.gnss import DEFAULT_HOME
from copterlab.sitl.harness import SitlBattery

mavsdk = pytest.importorskip("mavsdk", reason="MAVSDK's native library (pip install mavsdk, "
                                              "the gcs extra) drives this test")
pytest.importorskip("mavsdk.plugins.mission_raw", reason="mavsdk >= 3 with MissionRaw")

DEADLINE_S = 60.0


def _free_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class _Runner(threading.Thread):
    def __init__(self, sitl):
        super().__init__(daemon=True)
        self.sitl = sitl
        self.stop = threading.Event()
        self.error = None

    def run(self):
        try:
            while not self.stop.is_set():
                self.sitl.step()
                if self.sitl.time_s > 600.0:
                    break
        except BaseException as e:  # noqa: BLE001 - reported by the test
            self.error = e


def _until(pred, what, timeout_s=DEADLINE_S):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        v = pred()
        if v:
            return v
        time.sleep(0.02)
    raise AssertionError(f"{what} not within {timeout_s} s")


def test_mavsdk_flies_the_delivery():
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission_raw import MissionItem, MissionRaw
    from mavsdk.plugins.telemetry import Telemetry

    port = _free_port()
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
    sitl = make_sitl(seed=6, mavlink_url=f"udpout:127.0.0.1:{port}", payload_kg=0.2,
                     battery=SitlBattery(energy=True, state_of_charge=0.8),
                     params={"FS_GCS_ACT": 0})
    sitl.run_for(0.02)  # compile (numba) before the clocks start to matter
    runner = _Runner(sitl)
    runner.start()
    try:
        # (first_autopilot blocks while holding the GIL, which would stall the SITL thread)
        _until(lambda: sdk.system_count() > 0, "MAVSDK sees the vehicle")
        system = sdk.get_systems()[0]
        tel = Telemetry(system)
        action = Action(system)
        mission = MissionRaw(system)
        h = _until(lambda: (lambda h: h if h.is_global_position_ok and h.is_home_position_ok
                            and h.is_armable else None)(tel.health()), "health OK")
        assert h.is_gyrometer_calibration_ok and h.is_accelerometer_calibration_ok
        pos = tel.position()
        assert pos.latitude_deg == pytest.approx(DEFAULT_HOME.lat_deg, abs=1e-6)
        assert pos.absolute_altitude_m == pytest.approx(DEFAULT_HOME.alt_m, abs=0.2)
        bat = _until(lambda: (lambda b: b if b.remaining_percent >= 0 else None)(
            tel.battery()), "battery status")
        assert bat.remaining_percent == pytest.approx(80.0, abs=1.0)  # the energy model
        assert 0.0 < bat.current_battery_a < 2.0  # disarmed: electronics only
        assert 15.0 < bat.voltage_v < 16.8  # 4S LiPo at 80 %
        from mavsdk.plugins.telemetry import FlightMode

        assert _until(lambda: tel.flight_mode() == FlightMode.HOLD, "mode HOLD (AUTO.LOITER)")

        lat, lon, _ = DEFAULT_HOME.from_local(5.0, 3.0, 0.0)
        nan = math.nan
        items = [
            MissionItem(0, 6, CMD_NAV_TAKEOFF, 1, 1, 0, 0, 0, nan, 0, 0, 2.5, 0),
            MissionItem(1, 6, CMD_NAV_WAYPOINT, 0, 1, 0, 0.5, 0, nan, int(lat * 1e7),
                        int(lon * 1e7), 2.5, 0),
            MissionItem(2, 2, CMD_DO_GRIPPER, 0, 1, 1, 0, 0, 0, 0, 0, 0, 0),
            MissionItem(3, 2, CMD_NAV_RETURN_TO_LAUNCH, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0),
            MissionItem(4, 6, CMD_NAV_LAND, 0, 1, 0, 0, 0, nan, 0, 0, 0, 0),
        ]
        mission.upload_mission(items)
        back = mission.download_mission()
        assert len(back) == len(items)
        for a, b in zip(items, back, strict=True):
            for f in ("seq", "frame", "command", "x", "y", "param1", "param2", "z"):
                va, vb = getattr(a, f), getattr(b, f)
                assert (math.isnan(va) and math.isnan(vb)) if isinstance(va, float) and \
                    math.isnan(va) else va == vb, (f, va, vb)

        action.arm()  # MAVSDK: NaN in the unused parameters
        mission.start_mission()  # PX4 dialect: DO_SET_MODE AUTO.MISSION
        _until(lambda: tel.in_air(), "in air")
        _until(lambda: tel.flight_mode() == FlightMode.MISSION, "PX4 mode AUTO.MISSION")
        _until(lambda: sitl.fc.payload_released, "payload released")
        assert sitl.plant.vehicle.mass_kg == pytest.approx(sitl.vehicle.mass_kg)
        _until(lambda: sitl.fc.executor.complete, "mission complete", 2 * DEADLINE_S)
        prog = mission.mission_progress()
        assert prog.total == len(items)
        _until(lambda: not tel.armed(), "disarmed after the landing")
        assert sitl.fc.machine.state is FlightState.DISARMED and sitl.plant.on_ground
        assert np.hypot(*sitl.plant.position_e[:2]) < 1.0
        assert sitl.fc.link.stats.handler_errors == 0
    finally:
        runner.stop.set()
        runner.join(timeout=10.0)
        sitl.close()
        sdk.destroy()
    assert runner.error is None, repr(runner.error)
