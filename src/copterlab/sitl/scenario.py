"""Scripted SITL flights: hover and the thesis square, flown by the onboard controller.

A scenario is a mission (loaded into the flight controller, flown in FLYING relative to the
point where the take-off ends) and a pilot script that gives the commands a ground
station would give: arm once the IMU is calibrated, take off once the ESCs have spooled to
idle, land when the mission is complete, finish once disarmed on the ground.

* ``hover``: hold the take-off point for 10 s (``hover_s``);
* ``square``: the Table 27 square (10 m sides, 5 s legs, 20 s) flown with minimum-jerk
  legs (:func:`copterlab.flight.trajectory.smooth_square`), at the take-off altitude;
* ``idle``: no script; the vehicle waits for a ground station's commands (with a link).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from copterlab.errors import CopterlabError
from copterlab.onboard.modes import CommandStatus, FlightState
from copterlab.sitl.harness import Sitl

SCENARIOS = ("hover", "square", "idle")

EXIT_STATUSES = ("completed", "crashed_ground", "diverged", "tilt_limit_exceeded",
                 "emergency_stop", "duration_reached", "command_refused")
"""``completed``: the script ended landed and disarmed; ``command_refused``: the flight
controller denied a scripted command (arm, take-off), or still rejected it after
:attr:`Pilot.RETRY_S` of retries (the reason is the exit reason and an event);
``crashed_ground``: a touchdown
faster than 2 m/s or tilted more than 30°; ``diverged``: non-finite state or more than
50 m from the reference; ``tilt_limit_exceeded``: tilt beyond 80° (the flight simulator's
loss-of-control limit); ``emergency_stop``: the flight controller cut the motors;
``duration_reached``: the time limit came first."""


def mission_for(name: str, hover_s: float = 10.0, side_m: float = 10.0,
                leg_s: float = 5.0):
    """The mission trajectory of a scenario (relative to the take-off end point)."""
    from copterlab.flight.trajectory import hover, smooth_square

    if name == "hover":
        return hover(position_e=(0.0, 0.0, 0.0), duration_s=hover_s)
    if name == "square":
        return smooth_square(side_m=side_m, leg_duration_s=leg_s, altitude_m=0.0)
    if name == "idle":
        return None
    raise CopterlabError(f"unknown scenario {name!r}; choose from {', '.join(SCENARIOS)}")


class Pilot:
    """The scenario's command script, one :meth:`update` per tick."""

    RETRY_S = 10.0
    """How long a temporarily rejected command is retried (every tick) [s] before the
    script gives up; a denied (invalid) command is not retried."""

    def __init__(self, sitl: Sitl, altitude_m: float | None = None) -> None:
        self.sitl = sitl
        self.altitude_m = altitude_m
        self.phase = "calibrate"
        self.done = False
        self.refused: str | None = None
        """Why the script gave up on a command (denied, or still rejected after
        :attr:`RETRY_S`), else None; the reason is also logged as an event."""
        self._rejected_since: float | None = None

    def _refused(self, what: str, r) -> None:
        t = self.sitl.time_s
        if r.status is CommandStatus.TEMPORARILY_REJECTED:
            if self._rejected_since is None:
                self._rejected_since = t
            if t - self._rejected_since < self.RETRY_S - 1e-9:
                return
            self.refused = (f"{what} refused: {r.reason} (still rejected after "
                            f"{self.RETRY_S:g} s of retries)")
        else:
            self.refused = f"{what} refused: {r.reason}"
        self.sitl.log(t, self.refused)
        self.phase = "refused"

    def update(self) -> None:
        s = self.sitl
        m = s.fc.machine
        t = s.time_s
        if self.phase == "calibrate" and s.fc.calibrated:
            r = m.arm(t)
            if r.accepted:
                self.phase = "arming"
                self._rejected_since = None
            else:
                self._refused("arm", r)
        elif self.phase == "arming" and s.fc.esc.ready:
            r = m.takeoff(t, self.altitude_m)
            if r.accepted:
                self.phase = "flying"
                self._rejected_since = None
            else:
                self._refused("take-off", r)
        elif self.phase == "flying" and s.fc.mission_complete:
            if m.land(t).accepted:
                self.phase = "landing"
        elif self.phase in ("flying", "landing") and m.state is FlightState.DISARMED \
                and s.plant.on_ground:
            self.phase = "done"
            self.done = True


@dataclass(frozen=True)
class SitlResult:
    """Outcome of a scripted SITL flight.

    Attributes
    ----------
    scenario : str
    exit_status : str
        One of :data:`EXIT_STATUSES`.
    exit_reason : str
    sim_time_s : float
        Simulated time flown [s].
    wall_time_s : float
        Wall-clock time of the run [s].
    attitude_rms_error_deg : (float or None, float or None)
        RMS of the roll and pitch estimate errors while airborne [°]; None if the vehicle
        never flew (JSON null, never a misleading 0).
    max_abs_error_m : (float or None, float or None, float or None)
        Largest |reference − true position| per axis during the mission [m]; None if no
        mission tick was flown.
    max_tilt_deg : float
        Largest true tilt [°].
    ticks : int
        Control ticks run.
    events : list of (time_s, event)
    """

    scenario: str
    exit_status: str
    exit_reason: str
    sim_time_s: float
    wall_time_s: float
    attitude_rms_error_deg: tuple[float | None, float | None]
    max_abs_error_m: tuple[float | None, float | None, float | None]
    max_tilt_deg: float
    ticks: int
    events: tuple

    def to_dict(self) -> dict:
        """The JSON summary of ``copterlab sitl --json``."""
        r, p = self.attitude_rms_error_deg
        x, y, z = self.max_abs_error_m
        return {
            "scenario": self.scenario,
            "exit_status": self.exit_status,
            "exit_reason": self.exit_reason,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "attitude_rms_error_deg": {"roll": r, "pitch": p},
            "max_abs_error_m": {"x": x, "y": y, "z": z},
            "max_tilt_deg": self.max_tilt_deg,
            "ticks": self.ticks,
            "events": [{"time_s": t, "event": e} for t, e in self.events],
        }


def _check_exit(sitl: Sitl) -> tuple[str, str] | None:
    plant = sitl.plant
    if sitl.diverged or not plant.finite():
        return "diverged", "the plant state became non-finite"
    for ev in sitl.events:
        if ev.event.startswith("crash"):
            return "crashed_ground", ev.event
    if plant.tilt_rad > math.radians(80.0):
        return "tilt_limit_exceeded", "tilt beyond 80 deg (loss of control)"
    fc = sitl.fc
    if fc.controller_active:
        d = float(((plant.s[0:3] - fc.reference_e) ** 2).sum()) ** 0.5
        if d > 50.0:
            return "diverged", f"position error {d:.1f} m > 50 m"
    if fc.machine.state is FlightState.EMERGENCY_STOP:
        return "emergency_stop", fc.machine.events[-1].reason
    return None


def check_altitude(sitl: Sitl, altitude_m) -> None:
    """Raise :class:`CopterlabError` unless ``altitude_m`` [m] is None (the ``TKOFF_ALT``
    default) or a finite number in the range of the ``TKOFF_ALT`` parameter.

    Stricter than the flight controller's take-off command, which reads NaN and 0 as "the
    default" (the MAVLink convention for an unset parameter): a user who types an
    altitude means that altitude.
    """
    if altitude_m is None:
        return
    spec = sitl.fc.params.spec("TKOFF_ALT")
    try:
        alt = float(altitude_m)
    except (TypeError, ValueError):
        raise CopterlabError(f"take-off altitude must be a number, got {altitude_m!r}"
                             ) from None
    if isinstance(altitude_m, bool) or not (
            math.isfinite(alt) and spec.min_value <= alt <= spec.max_value):
        raise CopterlabError(f"take-off altitude must be finite and within "
                             f"[{spec.min_value:g}, {spec.max_value:g}] m (TKOFF_ALT range), "
                             f"got {altitude_m!r}")


MAX_SITL_DURATION_S = 86_400.0
"""Longest SITL run [s of simulated time] (a day; scenarios take about a minute)."""


def run_scenario(sitl: Sitl, name: str, *, duration_s: float | None = None,
                 altitude_m: float | None = None, max_duration_s: float = 600.0,
                 hover_s: float = 10.0, progress=None) -> SitlResult:
    """Fly scenario ``name`` on ``sitl`` until it ends, fails or ``duration_s`` [s] passes.

    Parameters
    ----------
    sitl : Sitl
    name : {"hover", "square", "idle"}
    duration_s : float, optional
        Simulated-time limit [s] (``idle`` needs one). Default: until the script ends,
        at most ``max_duration_s``.
    altitude_m : float, optional
        Take-off altitude above home [m] (default the ``TKOFF_ALT`` parameter, 10 m);
        must be finite and within the ``TKOFF_ALT`` range (:func:`check_altitude`).
    hover_s : float
        Length of the ``hover`` scenario's hold [s] (10).
    progress : callable, optional
        Called with the simulated time every 250 ticks.
    """
    if not (math.isfinite(hover_s) and hover_s > 0):
        raise CopterlabError(f"hover time must be > 0 s, got {hover_s!r}")
    mission = mission_for(name, hover_s=hover_s)
    check_altitude(sitl, altitude_m)
    if name == "idle" and duration_s is None:
        raise CopterlabError("the idle scenario needs a duration")
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0):
        raise CopterlabError(f"duration must be > 0 s, got {duration_s!r}")
    if duration_s is not None and duration_s > MAX_SITL_DURATION_S:
        raise CopterlabError(f"duration {duration_s:g} s is beyond the plausible range (at "
                             f"most {MAX_SITL_DURATION_S:g} s, a day)")
    if mission is not None:
        sitl.fc.load_mission(mission)
    pilot = Pilot(sitl, altitude_m) if name != "idle" else None
    limit = duration_s if duration_s is not None else max_duration_s
    t0 = sitl.time_s
    wall0 = time.perf_counter()
    status, reason = "duration_reached", f"time limit {limit:g} s reached"
    k = 0
    while sitl.time_s - t0 < limit - 1e-9:
        if pilot is not None:
            pilot.update()
            if pilot.done:
                status, reason = "completed", "landed and disarmed after the mission"
                break
            if pilot.refused is not None:
                status, reason = "command_refused", pilot.refused
                break
        sitl.step()
        k += 1
        ex = _check_exit(sitl)
        if ex is not None:
            status, reason = ex
            break
        if progress is not None and k % 250 == 0:
            progress(sitl.time_s)
    wall = time.perf_counter() - wall0
    return SitlResult(
        scenario=name, exit_status=status, exit_reason=reason,
        sim_time_s=float(sitl.time_s - t0), wall_time_s=float(wall),
        attitude_rms_error_deg=sitl.attitude_rms_error_deg(),
        max_abs_error_m=sitl.max_abs_error_m(),
        max_tilt_deg=math.degrees(sitl.max_tilt_rad), ticks=k,
        events=tuple((e.time_s, e.event) for e in sorted(sitl.events,
                                                         key=lambda e: e.time_s)))
