"""A delivery flown from a ground station through the mission protocol (pymavlink, real UDP
on 127.0.0.1, lock-step with the SITL so no test waits on the wall clock).

Expected values: the MAVLink common message set and the mission microservice
(https://mavlink.io/en/services/mission.html: MISSION_COUNT / MISSION_REQUEST_INT /
MISSION_ITEM_INT / MISSION_ACK, MISSION_ITEM_REACHED, MISSION_CURRENT), PX4's custom_mode
encoding (main << 16 | sub << 24) and docs/onboard-link.md.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from mavgcs import LockstepGcs, item, mav
from sitl_setup import make_sitl

from copterlab.onboard.mission import (
    CMD_DO_CHANGE_SPEED,
    CMD_DO_GRIPPER,
    CMD_NAV_LAND,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
)
from copterlab.onboard.modes import FlightState
from copterlab.onboard.telemetry import custom_mode_for
from copterlab.sitl.gnss import DEFAULT_HOME
from copterlab.sitl.harness import SitlBattery

PAYLOAD_KG = 0.3
NAN = math.nan


def delivery(home=DEFAULT_HOME, east_m=8.0, north_m=6.0, alt_m=3.0):
    """Take off, two waypoints, release, return, land."""
    lat1, lon1, _ = home.from_local(east_m, 0.0, 0.0)
    lat2, lon2, _ = home.from_local(east_m, north_m, 0.0)
    return [
        item(0, CMD_NAV_TAKEOFF, alt=alt_m),
        item(1, CMD_DO_CHANGE_SPEED, p1=1, p2=4.0, p3=-1, frame=2),
        item(2, CMD_NAV_WAYPOINT, lat1, lon1, alt_m, p2=0.5),
        item(3, CMD_NAV_WAYPOINT, lat2, lon2, alt_m, p1=0.5, p2=0.5),
        item(4, CMD_DO_GRIPPER, p1=1, p2=0, frame=2),
        item(5, CMD_NAV_RETURN_TO_LAUNCH),
        item(6, CMD_NAV_LAND, alt=0.0),
    ]


@pytest.fixture
def flight():
    gcs = LockstepGcs()
    sitl = make_sitl(seed=3, mavlink_url=gcs.url, payload_kg=PAYLOAD_KG,
                     params={"FS_GCS_ACT": 0})
    gcs.attach(sitl)
    yield sitl, gcs
    sitl.close()
    gcs.close()


def test_delivery_mission_over_mavlink(flight):
    sitl, gcs = flight
    gcs.heartbeat()
    gcs.wait("HEARTBEAT")
    # health: GNSS fix, home, pre-arm checks (after the IMU calibration)
    st = gcs.wait("SYS_STATUS", lambda m: m.onboard_control_sensors_health
                  & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout_s=10.0)
    for bit in (mav.MAV_SYS_STATUS_SENSOR_GPS, mav.MAV_SYS_STATUS_SENSOR_3D_GYRO,
                mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL, mav.MAV_SYS_STATUS_AHRS):
        assert st.onboard_control_sensors_present & bit
        assert st.onboard_control_sensors_enabled & bit
        assert st.onboard_control_sensors_health & bit
    assert not st.onboard_control_sensors_present & mav.MAV_SYS_STATUS_SENSOR_3D_MAG
    ack = gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    home = gcs.wait("HOME_POSITION")
    assert home.latitude == pytest.approx(DEFAULT_HOME.lat_deg * 1e7, abs=5)  # 5e-7° ~ 5 cm
    assert home.longitude == pytest.approx(DEFAULT_HOME.lon_deg * 1e7, abs=8)
    gp = gcs.wait("GLOBAL_POSITION_INT")
    assert abs(gp.relative_alt) < 100 and gp.alt == pytest.approx(488000, abs=100)
    raw = gcs.wait("GPS_RAW_INT")
    assert raw.fix_type >= 3 and raw.satellites_visible > 0
    assert gcs.wait("EXTENDED_SYS_STATE").landed_state == mav.MAV_LANDED_STATE_ON_GROUND
    for msg_id in (74, 245, 24, 33, 147, 42):
        assert gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 200000).result == \
            mav.MAV_RESULT_ACCEPTED

    # upload, then read back identical
    items = delivery()
    ack, requests = gcs.upload(items)
    assert ack.type == mav.MAV_MISSION_ACCEPTED and requests == list(range(len(items)))
    back = gcs.download()
    assert len(back) == len(items)
    assert all(a.same_as(b) for a, b in zip(items, back, strict=True))

    # arm with MAVSDK's NaN parameters, start the mission
    ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, NAN, NAN, NAN, NAN, NAN, NAN)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    ack = gcs.command(mav.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    hb = gcs.wait("HEARTBEAT")
    assert hb.custom_mode == custom_mode_for(FlightState.ARMED, auto=True)
    assert hb.custom_mode == 4 << 16 | 4 << 24  # PX4 AUTO.MISSION

    reached = []
    masses = []
    t_end = sitl.time_s + 90.0
    while sitl.time_s < t_end and (len(reached) < len(items)):
        masses.append(sitl.plant.vehicle.mass_kg)
        for m in gcs.step():
            if m.get_type() == "MISSION_ITEM_REACHED":
                reached.append((m.seq, len(masses)))
        if int(sitl.time_s * 250) % 250 == 0:
            gcs.heartbeat()
    assert [r[0] for r in reached] == list(range(len(items)))
    m0 = sitl.vehicle.mass_kg
    k3 = dict(reached)[3]
    assert masses[k3 - 1] == pytest.approx(m0 + PAYLOAD_KG)  # carried to the drop point
    assert masses[k3] == pytest.approx(m0)  # released there, with item 4
    assert dict(reached)[4] == k3
    # ... and dropped at the second waypoint
    drop = next(e.time_s for e in sitl.events if e.event.startswith("payload 0.3 kg"))
    k = int(np.searchsorted(sitl.record.time_s, drop))
    assert np.hypot(*(sitl.record.position_e[k, :2] - (8.0, 6.0))) < 0.5
    # landed at home: true position within 1 m of the start, disarmed on the ground
    gcs.step(50)
    assert sitl.fc.machine.state is FlightState.DISARMED and sitl.plant.on_ground
    assert np.hypot(*sitl.plant.position_e[:2]) < 1.0
    cur = gcs.wait("MISSION_CURRENT")
    assert cur.mission_state == 5  # MISSION_STATE_COMPLETE
    assert sitl.fc.link.stats.handler_errors == 0


def test_geofence_breach_returns_home(flight):
    sitl, gcs = flight
    gcs.wait("SYS_STATUS", lambda m: m.onboard_control_sensors_health
             & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout_s=10.0)
    items = delivery(east_m=12.0, north_m=0.0)
    ack, requests = gcs.upload(items, lose={2})  # item 2 lost on the way
    assert ack.type == mav.MAV_MISSION_ACCEPTED
    assert requests == [0, 1, 2, 2, 3, 4, 5, 6]  # ... and requested again
    dt = gcs.request_times[3] - gcs.request_times[2]
    assert 0.25 - 1e-9 <= dt <= 0.25 + 0.0041  # the item timeout, within one 4 ms tick
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    assert gcs.command(mav.MAV_CMD_MISSION_START).result == 0
    gcs.wait("MISSION_ITEM_REACHED", lambda m: m.seq == 0, timeout_s=20.0)
    # the fence shrinks in flight: the way to item 2 leaves it
    gcs.conn.mav.param_set_send(1, 1, b"GF_RADIUS", 5.0, mav.MAV_PARAM_TYPE_REAL32)
    txt = gcs.wait("STATUSTEXT", lambda m: "geofence" in m.text, timeout_s=20.0)
    assert txt.severity <= mav.MAV_SEVERITY_CRITICAL
    assert sitl.fc.machine.state is FlightState.RETURNING
    assert not sitl.fc.executor.active
    d = np.hypot(*sitl.plant.position_e[:2])
    assert 4.9 < d < 5.5  # caught at the fence (the estimate crosses it; σ = 2 cm)
    st = gcs.wait("SYS_STATUS")
    assert not st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_GEOFENCE
    hb = gcs.wait("HEARTBEAT")
    assert hb.custom_mode == 4 << 16 | 5 << 24  # PX4 AUTO.RTL
    assert gcs.wait("EXTENDED_SYS_STATE", lambda m: m.landed_state == 1,
                    timeout_s=30.0)
    assert np.hypot(*sitl.plant.position_e[:2]) < 1.0


def test_low_battery_from_the_energy_model_returns_home():
    """The thesis pack at 20.3 % (the energy model of copterlab mission): in flight the
    charge falls below FS_BATT_PCT (20 %) and the failsafe (action 2, return) interrupts
    the mission and brings the vehicle home."""
    gcs = LockstepGcs()
    sitl = make_sitl(seed=5, mavlink_url=gcs.url,
                     battery=SitlBattery(energy=True, state_of_charge=0.203),
                     params={"FS_GCS_ACT": 0, "FS_BATT_ACT": 2, "FS_BATT_TIME": 0.5,
                             "FS_BATT_V": 0.0})
    gcs.attach(sitl)
    try:
        gcs.wait("SYS_STATUS", lambda m: m.onboard_control_sensors_health
                 & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout_s=10.0)
        b = gcs.wait("BATTERY_STATUS")
        assert b.battery_remaining == 20 and 0 < b.current_battery < 200  # idle: < 2 A
        assert gcs.upload(delivery(east_m=30.0, north_m=0.0))[0].type == 0
        assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
        assert gcs.command(mav.MAV_CMD_MISSION_START).result == 0
        b = gcs.wait("BATTERY_STATUS", lambda m: m.current_battery > 800, timeout_s=20.0)
        assert b.current_battery < 3000  # hover of the 1.34 kg quadrotor: 8-30 A
        txt = gcs.wait("STATUSTEXT", lambda m: "battery low" in m.text, timeout_s=30.0)
        assert "< 20 %" in txt.text
        assert sitl.fc.machine.state is FlightState.RETURNING
        assert not sitl.fc.executor.active
        gcs.wait("EXTENDED_SYS_STATE", lambda m: m.landed_state == 1, timeout_s=40.0)
        assert np.hypot(*sitl.plant.position_e[:2]) < 1.0
        assert sitl.fc.machine.state is FlightState.DISARMED
        assert sitl.battery.state_of_charge < 0.2
    finally:
        sitl.close()
        gcs.close()


def test_delivery_items_of_a_mission_spec():
    """copterlab mission --via-sitl: the MissionSpec becomes mission items that the vehicle
    accepts (check_item), with the path, release and speeds of the plan."""
    from types import SimpleNamespace

    from copterlab.mission.plan import MissionSpec
    from copterlab.onboard.mission import check_item
    from copterlab.onboard.params import default_parameter_store
    from copterlab.sitl.delivery import delivery_items

    spec = MissionSpec(distance_m=300.0, bearing_deg=90.0, payload_kg=0.5,
                       cruise_altitude_m=20.0, release_altitude_m=3.0, hold_s=6.0,
                       release_delay_s=2.0)
    plan = SimpleNamespace(cruise_speed_out_m_s=9.0, cruise_speed_back_m_s=11.0)
    items = delivery_items(spec, plan, DEFAULT_HOME)
    assert [i.command for i in items] == [22, 178, 16, 16, 19, 211, 19, 16, 178, 20, 21]
    params = default_parameter_store()
    assert all(check_item(i, params, DEFAULT_HOME) is None for i in items)
    east, north, _ = DEFAULT_HOME.to_local(items[2].x / 1e7, items[2].y / 1e7, 0.0)
    assert (east, north) == pytest.approx((300.0, 0.0), abs=0.02)  # bearing 90°: due east
    assert [items[k].z for k in (0, 2, 3, 7)] == [20.0, 20.0, 3.0, 20.0]
    assert (items[1].param2, items[8].param2) == (9.0, 11.0)
    assert (items[4].param1, items[6].param1) == (2.0, 4.0)  # release 2 s into the 6 s hold
    assert items[5].param2 == 0.0  # DO_GRIPPER release
