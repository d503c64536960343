"""``copterlab mission --via-sitl``: the delivery of ``copterlab mission`` flown by the
onboard flight controller, commanded through the MAVLink mission protocol.

The same :class:`~copterlab.mission.plan.MissionSpec` and cruise speeds
(:func:`~copterlab.mission.simulate.mission_plan_for_build`) become mission items —
NAV_TAKEOFF to the cruise altitude, DO_CHANGE_SPEED (out), NAV_WAYPOINT over each path
point, NAV_WAYPOINT down to the release height, NAV_LOITER_TIME for the release delay,
DO_GRIPPER (release), NAV_LOITER_TIME for the rest of the hold, NAV_WAYPOINT up to the
cruise altitude, DO_CHANGE_SPEED (back), NAV_RETURN_TO_LAUNCH, NAV_LAND — uploaded by a
lock-step pymavlink ground station over UDP on 127.0.0.1 and started with
MAV_CMD_MISSION_START. The vehicle is the build's (:func:`vehicle_from_build`): the flight
controller's ESC map is the build's propulsion chain (:meth:`PropulsionModel.from_energy`)
and the battery is the energy model of ``copterlab mission``
(:class:`~copterlab.sitl.battery.SimEnergyBattery`), one model in both.

Differences to ``copterlab mission`` (docs/sitl.md): the SITL plant has no aerodynamic
drag and no wind; legs are rest-to-rest minimum-jerk at the cruise speed as peak (not the
mission planner's cruise profile); the controller is the onboard one on estimates, with
sensor noise.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from copterlab.errors import CopterlabError
from copterlab.onboard.mission import (
    CMD_DO_CHANGE_SPEED,
    CMD_DO_GRIPPER,
    CMD_NAV_LAND,
    CMD_NAV_LOITER_TIME,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    MissionItem,
)
from copterlab.onboard.modes import FlightState
from copterlab.units import MAH

__all__ = ["ViaSitlResult", "delivery_items", "fly_delivery_via_sitl"]


def delivery_items(spec, plan, home) -> list[MissionItem]:
    """The mission items of a delivery (module docstring), positions as lat/lon around
    ``home`` (GeodeticPoint), altitudes above home (MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)."""
    nan = math.nan
    items: list[MissionItem] = []

    def add(command, x=0.0, y=0.0, z=nan, p1=0.0, p2=0.0, frame=6, pos=False):
        lat = lon = 0
        if pos:
            la, lo, _ = home.from_local(float(x), float(y), 0.0)
            lat, lon = int(round(la * 1e7)), int(round(lo * 1e7))
        items.append(MissionItem(len(items), frame, command, 1 if not items else 0, 1,
                                 float(p1), float(p2), -1.0 if command == CMD_DO_CHANGE_SPEED
                                 else 0.0, nan, lat, lon, float(z)))

    cruise = spec.cruise_altitude_m
    path = spec.horizontal_path_e
    dest = path[-1]
    add(CMD_NAV_TAKEOFF, z=cruise)
    add(CMD_DO_CHANGE_SPEED, p1=1, p2=plan.cruise_speed_out_m_s, frame=2)
    for p in path[1:]:
        add(CMD_NAV_WAYPOINT, p[0], p[1], cruise, pos=True)
    add(CMD_NAV_WAYPOINT, dest[0], dest[1], spec.release_altitude_m, pos=True)
    if spec.payload_kg > 0:
        add(CMD_NAV_LOITER_TIME, dest[0], dest[1], spec.release_altitude_m,
            p1=spec.release_delay_s, pos=True)
        add(CMD_DO_GRIPPER, p1=1, p2=0, frame=2)
        add(CMD_NAV_LOITER_TIME, dest[0], dest[1], spec.release_altitude_m,
            p1=max(spec.hold_s - spec.release_delay_s, 0.0), pos=True)
    else:
        add(CMD_NAV_LOITER_TIME, dest[0], dest[1], spec.release_altitude_m, p1=spec.hold_s,
            pos=True)
    add(CMD_NAV_WAYPOINT, dest[0], dest[1], cruise, pos=True)
    add(CMD_DO_CHANGE_SPEED, p1=1, p2=plan.cruise_speed_back_m_s, frame=2)
    for p in path[-2:0:-1]:
        add(CMD_NAV_WAYPOINT, p[0], p[1], cruise, pos=True)
    add(CMD_NAV_RETURN_TO_LAUNCH, frame=2)
    add(CMD_NAV_LAND, z=0.0)
    return items


@dataclass(frozen=True)
class ViaSitlResult:
    """Outcome of a delivery flown through the SITL (the keys of ``copterlab mission``'s
    summary that the SITL measures)."""

    completed: bool
    reason: str
    flight_time_s: float
    energy_wh: float
    charge_used_mah: float
    reserve_fraction: float
    min_voltage_v: float
    max_current_a: float
    max_tracking_error_m: float
    distance_from_home_m: float
    items_reached: int
    items: int
    payload_released: bool
    sim_time_s: float
    wall_time_s: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


class _Ground:
    """Lock-step pymavlink ground station (runs between SITL ticks)."""

    def __init__(self) -> None:
        from copterlab.onboard.telemetry import mavlink2_connection, mavlink2_module

        self.m = mavlink2_module()
        self.conn = mavlink2_connection("udpin:127.0.0.1:0", 255, 190)
        self.url = f"udpout:127.0.0.1:{self.conn.port.getsockname()[1]}"

    def pump(self) -> list:
        out = []
        while (msg := self.conn.recv_msg()) is not None:
            if msg.get_type() != "BAD_DATA":
                out.append(msg)
        return out

    def close(self) -> None:
        self.conn.close()


def fly_delivery_via_sitl(build, spec, *, seed: int = 0, max_time_s: float | None = None,
                          calibration_samples: int = 500, fast_start: bool = True,
                          progress=None) -> ViaSitlResult:
    """Fly ``spec`` with ``build`` through the onboard controller and the mission protocol.

    Parameters
    ----------
    build : BuildVehicle
    spec : MissionSpec
    seed : int
        Sensor noise and chip draw.
    max_time_s : float, optional
        Simulated-time limit [s] (default: planned duration × 2 + 120 s).
    calibration_samples : int
        IMU calibration samples at rest (500: 2 s; appendix H uses 2000).
    fast_start : bool
        ESC hold 0.5 s and spool 0.2 s (the parameter minimum) instead of 3 s + 1 s.
    progress : callable, optional
        Called with the simulated time now and then.
    """
    from copterlab.mission.energy import EnergyParameters
    from copterlab.mission.simulate import mission_plan_for_build
    from copterlab.onboard.flight_controller import FlightControllerConfig, PropulsionModel
    from copterlab.sitl.gnss import DEFAULT_HOME
    from copterlab.sitl.harness import Sitl, SitlBattery

    plan = mission_plan_for_build(build, spec)
    energy = EnergyParameters.from_build(build)
    home = DEFAULT_HOME
    items = delivery_items(spec, plan, home)
    reach = float(np.max(np.linalg.norm(spec.horizontal_path_e, axis=1)))
    params = {"GF_RADIUS": min(max(500.0, reach + 100.0), 100000.0),
              "GF_ALT_MAX": min(max(120.0, spec.cruise_altitude_m + 20.0), 10000.0),
              "FS_GCS_ACT": 0, "FS_BATT_V": 0.0,
              "FS_BATT_PCT": 100.0 * build.options.min_charge_fraction}
    if fast_start:
        params.update(ESC_HOLD_S=0.5, ESC_SPOOL_S=0.2)
    limit = float(max_time_s) if max_time_s is not None else 2.0 * plan.duration_s + 120.0
    gcs = _Ground()
    m = gcs.m
    cfg = FlightControllerConfig(build.vehicle, calibration_samples=calibration_samples)
    sitl = None
    wall0 = time.perf_counter()
    try:
        sitl = Sitl(build.vehicle, cfg, seed=seed, mavlink_url=gcs.url, params=params,
                    home=home, payload_kg=spec.payload_kg, battery=SitlBattery(energy=energy))
        # the build's ESC map on board and in the simulated ESCs (one chain in both)
        sitl.fc.propulsion = PropulsionModel.from_energy(energy)
        sitl.motors.propulsion = sitl.fc.propulsion
        sitl.motors._key = None
        fc = sitl.fc
        state = {"phase": "wait", "reached": 0, "t_takeoff": None, "t_landed": None}
        track = {"err": 0.0, "umin": math.inf, "imax": 0.0, "energy_j": 0.0}
        t_prev = sitl.time_s
        reason = ""
        while sitl.time_s < limit:
            sitl.step()
            t = sitl.time_s
            b = sitl.battery
            track["energy_j"] += b.voltage_v * b.current_a * (t - t_prev)
            t_prev = t
            if fc.machine.airborne:
                track["umin"] = min(track["umin"], b.voltage_v)
                track["imax"] = max(track["imax"], b.current_a)
                if fc.controller_active:
                    track["err"] = max(track["err"], float(np.linalg.norm(
                        fc.reference_e - sitl.plant.position_e)))
                if state["t_takeoff"] is None:
                    state["t_takeoff"] = t
            ph = state["phase"]
            for msg in gcs.pump():
                k = msg.get_type()
                if k == "MISSION_REQUEST_INT" and ph == "upload":
                    it = items[msg.seq]
                    gcs.conn.mav.mission_item_int_send(
                        1, 1, it.seq, it.frame, it.command, it.current, it.autocontinue,
                        it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, 0)
                elif k == "MISSION_ACK" and ph == "upload":
                    if msg.type != m.MAV_MISSION_ACCEPTED:
                        raise CopterlabError(f"the vehicle refused the mission (MISSION_ACK "
                                             f"{msg.type}): {reason or 'see its STATUSTEXT'}")
                    state["phase"] = "arm"
                elif k == "STATUSTEXT":
                    reason = msg.text
                elif k == "MISSION_ITEM_REACHED":
                    state["reached"] = max(state["reached"], msg.seq + 1)
                elif k == "COMMAND_ACK" and msg.command == m.MAV_CMD_COMPONENT_ARM_DISARM \
                        and msg.result == m.MAV_RESULT_ACCEPTED and ph == "arm":
                    gcs.conn.mav.command_long_send(1, 1, m.MAV_CMD_MISSION_START, 0, 0, 0, 0,
                                                   0, 0, 0, 0)
                    state["phase"] = "start"
                elif k == "COMMAND_ACK" and msg.command == m.MAV_CMD_MISSION_START:
                    if msg.result != m.MAV_RESULT_ACCEPTED:
                        raise CopterlabError(f"mission start refused: {reason}")
                    state["phase"] = "flying"
            if ph == "wait" and fc.calibrated and fc.nav.initialized:
                gcs.conn.mav.mission_count_send(1, 1, len(items), 0)
                state["phase"] = "upload"
            elif ph == "arm" and fc.n_ticks % 25 == 0:
                gcs.conn.mav.command_long_send(1, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1,
                                               math.nan, math.nan, math.nan, math.nan,
                                               math.nan, math.nan)
            elif ph == "flying":
                if fc.machine.state is FlightState.DISARMED and sitl.plant.on_ground and \
                        state["t_takeoff"] is not None:
                    state["t_landed"] = t
                    break
                if fc.machine.state is FlightState.EMERGENCY_STOP or sitl.diverged:
                    break
            if progress is not None and fc.n_ticks % 500 == 0:
                progress(t)
        e = track["energy_j"]
        b = sitl.battery
        usable = (1.0 - energy.min_charge_fraction) * energy.capacity_c
        d_home = float(np.hypot(*sitl.plant.position_e[:2]))
        done = (state["t_landed"] is not None and state["reached"] == len(items)
                and d_home <= 1.0)
        if done:
            why = f"landed at home {d_home:.2f} m from the start after all {len(items)} items"
        elif state["t_landed"] is not None:
            why = (f"landed {d_home:.1f} m from home after {state['reached']} of "
                   f"{len(items)} items ({reason})")
        elif fc.machine.state is FlightState.EMERGENCY_STOP:
            why = f"emergency stop: {fc.machine.events[-1].reason}"
        else:
            why = f"time limit {limit:g} s reached ({fc.machine.state.name})"
        t0 = state["t_takeoff"] if state["t_takeoff"] is not None else sitl.time_s
        t1 = state["t_landed"] if state["t_landed"] is not None else sitl.time_s
        return ViaSitlResult(
            completed=done, reason=why, flight_time_s=float(t1 - t0), energy_wh=e / 3600.0,
            charge_used_mah=b.charge_used_c / MAH,
            reserve_fraction=max(1.0 - b.charge_used_c / usable, 0.0),
            min_voltage_v=float(track["umin"]) if math.isfinite(track["umin"]) else
            float(b.voltage_v),
            max_current_a=float(track["imax"]), max_tracking_error_m=float(track["err"]),
            distance_from_home_m=d_home, items_reached=int(state["reached"]),
            items=len(items), payload_released=bool(fc.payload_released),
            sim_time_s=float(sitl.time_s), wall_time_s=time.perf_counter() - wall0)
    finally:
        if sitl is not None:
            sitl.close()
        gcs.close()
