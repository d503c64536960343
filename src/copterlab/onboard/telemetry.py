"""MAVLink 2 telemetry, parameter and command link of the onboard flight controller.

:class:`MavlinkLink` speaks MAVLink 2 (common dialect, pymavlink) over UDP with a ground
station (QGroundControl, MAVProxy, or the pymavlink ground station of the tests):

* :meth:`MavlinkLink.poll` reads every pending datagram without blocking and answers
  HEARTBEAT (ground-station liveness), the parameter protocol (PARAM_REQUEST_LIST,
  PARAM_REQUEST_READ, PARAM_SET) and COMMAND_LONG / COMMAND_INT (arm, disarm, take-off,
  land, return, emergency stop) with COMMAND_ACK. Malformed datagrams are counted and
  dropped; no input can raise out of :meth:`poll`.
* :meth:`MavlinkLink.send_telemetry` sends HEARTBEAT, SYS_STATUS, ATTITUDE,
  LOCAL_POSITION_NED, BATTERY_STATUS and SERVO_OUTPUT_RAW at configurable rates from a
  :class:`TelemetrySnapshot`.
* :meth:`MavlinkLink.send_event` turns a state-machine :class:`~copterlab.onboard.modes.Event`
  into a STATUSTEXT.

Frames: copterlab's Earth frame E is z-up with x east and y north (ENU); its body frame
is forward-left-up (FLU). MAVLink uses north-east-down (NED) and forward-right-down (FRD):
``NED = (y_E, x_E, −z_E)``, ``FRD = (x_B, −y_B, −z_B)``; see :func:`enu_to_ned`,
:func:`attitude_ned` and docs/onboard-link.md.

Each UDP datagram is parsed on its own (the decoder's buffer is emptied before every
datagram), so a corrupt datagram can never swallow the valid messages of the next ones.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, make_dataclass
from typing import Protocol

import numpy as np

from copterlab.errors import CopterlabError
from copterlab.numbers import NumberError, is_integer, parse_int
from copterlab.onboard.modes import CommandResult, CommandStatus, Event, EventCause, FlightState
from copterlab.onboard.params import ParameterStore, ParamType

__all__ = [
    "CommandTarget",
    "LinkStats",
    "MavlinkLink",
    "PERIODIC_MESSAGES",
    "TelemetryError",
    "TelemetryRates",
    "TelemetrySnapshot",
    "attitude_ned",
    "body_rates_frd",
    "enu_to_ned",
    "mavlink2_connection",
    "mavlink2_module",
]

FORCE_MAGIC = 21196
"""param2 of MAV_CMD_COMPONENT_ARM_DISARM that forces arming / disarming."""

_UINT16_MAX = 65535
_INT16_MAX = 32767
_SW_VERSION = 0x00010000  # 0.1.0 (major.minor.patch.type bytes)

MAX_STREAM_RATE_HZ = 100.0
"""Highest rate MAV_CMD_SET_MESSAGE_INTERVAL may ask for [Hz]."""
MIN_STREAM_RATE_HZ = 0.01
"""Lowest non-zero rate MAV_CMD_SET_MESSAGE_INTERVAL may ask for [Hz]."""

PERIODIC_MESSAGES = (
    # kind, MAVLink message (id), default rate [Hz] (the field ``kind_hz`` of TelemetryRates)
    ("heartbeat", "HEARTBEAT", 0, 1.0),
    ("sys_status", "SYS_STATUS", 1, 1.0),
    ("attitude", "ATTITUDE", 30, 10.0),
    ("local_position", "LOCAL_POSITION_NED", 32, 5.0),
    ("battery", "BATTERY_STATUS", 147, 1.0),
    ("servo_output", "SERVO_OUTPUT_RAW", 36, 5.0),
    ("gps_raw", "GPS_RAW_INT", 24, 5.0),
    ("global_position", "GLOBAL_POSITION_INT", 33, 5.0),
    ("vfr_hud", "VFR_HUD", 74, 4.0),
    ("extended_sys_state", "EXTENDED_SYS_STATE", 245, 1.0),
    ("mission_current", "MISSION_CURRENT", 42, 1.0),
    ("home_position", "HOME_POSITION", 242, 0.5),
)
"""The periodic messages, declared once: their kinds, the :class:`TelemetryRates` fields
and the message ids that MAV_CMD_SET_MESSAGE_INTERVAL and REQUEST_MESSAGE accept all come
from this table."""

_KINDS = tuple(row[0] for row in PERIODIC_MESSAGES)
# MAVLink message id -> periodic message kind (each can be requested and re-timed)
_PERIODIC = {row[2]: row[0] for row in PERIODIC_MESSAGES}

# PX4 custom_mode = main_mode << 16 | sub_mode << 24 (px4_custom_mode.h), docs/onboard-link.md
PX4_MAIN_POSCTL = 3
PX4_MAIN_AUTO = 4
PX4_SUB_AUTO_READY = 1
PX4_SUB_AUTO_TAKEOFF = 2
PX4_SUB_AUTO_LOITER = 3
PX4_SUB_AUTO_MISSION = 4
PX4_SUB_AUTO_RTL = 5
PX4_SUB_AUTO_LAND = 6
PX4_MAIN_MANUAL = 1


def px4_custom_mode(main_mode: int, sub_mode: int = 0) -> int:
    """PX4's custom_mode word of HEARTBEAT for a main mode and an AUTO sub-mode."""
    return (int(main_mode) << 16) | (int(sub_mode) << 24)


def custom_mode_for(state: FlightState, auto: bool = False) -> int:
    """The PX4 custom_mode shown for a flight state (``auto``: a mission is running):
    AUTO.MISSION while a mission runs; else DISARMED/ARMED/FLYING → AUTO.LOITER (Hold),
    TAKING_OFF → AUTO.TAKEOFF, RETURNING → AUTO.RTL, LANDING → AUTO.LAND, EMERGENCY_STOP →
    MANUAL (motors off: no automatic mode is flying)."""
    if state is FlightState.EMERGENCY_STOP:
        return px4_custom_mode(PX4_MAIN_MANUAL)
    if auto:
        return px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_MISSION)
    sub = {FlightState.TAKING_OFF: PX4_SUB_AUTO_TAKEOFF, FlightState.RETURNING: PX4_SUB_AUTO_RTL,
           FlightState.LANDING: PX4_SUB_AUTO_LAND}.get(state, PX4_SUB_AUTO_LOITER)
    return px4_custom_mode(PX4_MAIN_AUTO, sub)


class TelemetryError(CopterlabError):
    """The link cannot be opened (bad URL, port in use)."""


def mavlink2_module():
    """The pymavlink MAVLink 2 ``common`` dialect module (imported on first use)."""
    from pymavlink.dialects.v20 import common

    return common


def mavlink2_connection(url: str, system_id: int, component_id: int):
    """Open a pymavlink UDP connection that speaks MAVLink 2 (common dialect).

    The connection comes from ``pymavlink.mavutil.mavlink_connection`` (socket handling,
    ``udpin`` client tracking); its encoder/decoder is replaced by a MAVLink 2 ``common``
    instance so that the result does not depend on the process-wide ``MAVLINK20``
    environment variable or dialect.

    Parameters
    ----------
    url : str
        ``"udpin:HOST:PORT"`` (listen; port 0 picks a free one) or
        ``"udpout:HOST:PORT"`` (send to a listener).
    system_id, component_id : int
        Our MAVLink system and component ids (1-255).

    Raises
    ------
    TelemetryError
        If the URL is not udpin/udpout or the socket cannot be opened.
    """
    if not isinstance(url, str) or not (url.startswith("udpin:") or url.startswith("udpout:")):
        raise TelemetryError(f"telemetry URL must be udpin:HOST:PORT or udpout:HOST:PORT, "
                             f"got {url!r}")
    scheme, _, rest = url.partition(":")
    host, _, port_text = rest.rpartition(":")
    try:
        port = parse_int(port_text, "port")
    except NumberError:
        port = None
    low = 1 if scheme == "udpout" else 0
    if not host or port is None or not low <= port <= 65535:
        raise TelemetryError(f"telemetry URL {url!r}: expected {scheme}:HOST:PORT with a port "
                             f"from {low} to 65535")
    for label, v in (("system_id", system_id), ("component_id", component_id)):
        if not (is_integer(v) and 1 <= v <= 255):
            raise TelemetryError(f"{label} must be an integer in 1..255, got {v!r}")
    from pymavlink import mavutil

    try:
        conn = mavutil.mavlink_connection(url, source_system=system_id,
                                          source_component=component_id)
    except (OSError, ValueError, OverflowError) as e:
        raise TelemetryError(f"cannot open telemetry link {url}: {e}") from e
    mav = mavlink2_module()
    conn.mav = mav.MAVLink(conn, srcSystem=system_id, srcComponent=component_id)
    conn.mav.robust_parsing = True
    conn.WIRE_PROTOCOL_VERSION = mav.WIRE_PROTOCOL_VERSION
    conn.first_byte = False  # never auto-switch the (process-wide) protocol version
    return conn


# --- frames ---------------------------------------------------------------------------------
_T_NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
_T_FRD_FLU = np.diag([1.0, -1.0, -1.0])


def enu_to_ned(v_e: Sequence[float]) -> tuple[float, float, float]:
    """Vector of copterlab's Earth frame (x east, y north, z up) in NED: (y, x, −z)."""
    return (float(v_e[1]), float(v_e[0]), -float(v_e[2]))


def body_rates_frd(omega_b: Sequence[float]) -> tuple[float, float, float]:
    """Body angular rate of copterlab's FLU body frame in FRD: (p, −q, −r) [rad/s]."""
    return (float(omega_b[0]), -float(omega_b[1]), -float(omega_b[2]))


def attitude_ned(R_eb) -> tuple[float, float, float]:
    """MAVLink roll, pitch, yaw [rad] (aerospace ZYX Euler angles of FRD in NED) from
    copterlab's body→Earth rotation ``R_eb`` (FLU body, ENU Earth), shape (3, 3).

    ``R_ned_frd = T·R_eb·T_b`` with ``T`` swapping x/y and negating z, ``T_b = diag(1, −1,
    −1)``; then roll = atan2(r32, r33), pitch = −asin(r31), yaw = atan2(r21, r11).
    A level vehicle at copterlab yaw ψ (counter-clockwise from east) has MAVLink yaw
    π/2 − ψ (clockwise from north), wrapped to (−π, π].
    """
    R = _T_NED_ENU @ np.asarray(R_eb, dtype=float).reshape(3, 3) @ _T_FRD_FLU
    roll = math.atan2(R[2, 1], R[2, 2])
    pitch = -math.asin(min(max(R[2, 0], -1.0), 1.0))
    yaw = math.atan2(R[1, 0], R[0, 0])
    return (roll, pitch, yaw)


# --- snapshot and configuration -------------------------------------------------------------
@dataclass(frozen=True)
class TelemetrySnapshot:
    """What the vehicle reports, at one instant.

    Attributes
    ----------
    state : FlightState
        Current flight mode.
    failsafe : bool
        True if the current state was entered by a failsafe.
    R_eb : array (3, 3)
        Estimated body→Earth rotation (FLU body, ENU Earth).
    omega_b : array (3,)
        Estimated body angular rate, FLU [rad/s].
    position_e, velocity_e : array (3,)
        Estimated position [m] and velocity [m/s] relative to home, ENU.
    battery_voltage_v, battery_current_a : float
        Battery terminal voltage [V], current [A]; NaN if unknown.
    battery_fraction : float
        Remaining charge 0..1; NaN if unknown.
    battery_low : bool
        True if below a low-battery threshold.
    motor_pulses_us : sequence of int
        ESC pulse per rotor [µs].
    imu_healthy : bool
        Gyro and accelerometer present and delivering plausible data.
    load_fraction : float
        Loop load (busy time / period), 0..1.
    global_position : (lat [deg], lon [deg], alt AMSL [m]) or None
        Estimated position in geodetic coordinates (None: no datum or no estimate).
    relative_alt_m : float
        Height above home [m].
    home_global : (lat, lon, alt) or None
        Home position (None: not set yet).
    home_local_e : 3 floats
        Home in the local frame relative to the datum [m] (ENU).
    gps_fix : (lat, lon, alt, fix_type, satellites, h_acc_m, v_acc_m) or None
        The latest raw GNSS fix (None: none received).
    gps_ok, ahrs_ok, prearm_ok, geofence_ok : bool
        Health of the GNSS (a fix younger than 1 s), of the attitude estimate, the pre-arm
        checks passing, no geofence breach.
    landed_state : int
        MAV_LANDED_STATE (1 on ground, 2 in air, 3 taking off, 4 landing).
    custom_mode : int
        PX4 custom_mode word (:func:`custom_mode_for`).
    throttle_fraction : float
        Mean ESC command 0..1.
    mission_seq, mission_total, mission_state : int
        Current item, number of items, MISSION_STATE.
    """

    state: FlightState = FlightState.DISARMED
    failsafe: bool = False
    R_eb: np.ndarray = field(default_factory=lambda: np.eye(3))
    omega_b: np.ndarray = field(default_factory=lambda: np.zeros(3))
    position_e: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity_e: np.ndarray = field(default_factory=lambda: np.zeros(3))
    battery_voltage_v: float = math.nan
    battery_current_a: float = math.nan
    battery_fraction: float = math.nan
    battery_low: bool = False
    motor_pulses_us: Sequence[int] = ()
    imu_healthy: bool = True
    load_fraction: float = 0.0
    global_position: tuple | None = None
    relative_alt_m: float = 0.0
    home_global: tuple | None = None
    home_local_e: tuple = (0.0, 0.0, 0.0)
    gps_fix: tuple | None = None
    gps_ok: bool = False
    ahrs_ok: bool = False
    prearm_ok: bool = False
    geofence_ok: bool = True
    landed_state: int = 1
    custom_mode: int | None = None
    throttle_fraction: float = 0.0
    mission_seq: int = 0
    mission_total: int = 0
    mission_state: int = 1

    @property
    def armed(self) -> bool:
        """True unless DISARMED or EMERGENCY_STOP."""
        return self.state not in (FlightState.DISARMED, FlightState.EMERGENCY_STOP)


def _check_rates(self) -> None:
    for name, v in self.__dict__.items():
        if not (math.isfinite(v) and v >= 0.0):
            raise TelemetryError(f"telemetry rate {name} must be finite and >= 0, got {v!r}")


TelemetryRates = make_dataclass(
    "TelemetryRates",
    [(f"{kind}_hz", float, field(default=rate)) for kind, _, _, rate in PERIODIC_MESSAGES],
    frozen=True, namespace={"__post_init__": _check_rates})
TelemetryRates.__module__ = __name__
TelemetryRates.__doc__ = (
    "Send rates [Hz] of the periodic messages; 0 disables a message.\n\n"
    "One float field ``kind_hz`` per row of :data:`PERIODIC_MESSAGES`, with its default: "
    + ", ".join(f"``{kind}_hz`` ({name}, {rate:g} Hz)"
                for kind, name, _, rate in PERIODIC_MESSAGES) + ".")


PEER_TIMEOUT_S = 10.0
"""``udpin``: a peer silent this long (the link's clock) stops receiving telemetry (a ground
station sends HEARTBEAT at 1 Hz)."""

MAX_PEERS = 8
"""``udpin``: most peers telemetry is sent to. A new sender is admitted only by a valid
MAVLink message and only while there is room, so a flood of datagrams from many ports can
neither grow the list nor push out the ground station already there."""


@dataclass
class LinkStats:
    """Counters of a :class:`MavlinkLink` (monotonic, never reset)."""

    datagrams: int = 0
    """UDP datagrams received."""
    messages: int = 0
    """Valid MAVLink messages decoded."""
    bad_datagrams: int = 0
    """Datagrams with undecodable bytes (bad prefix, CRC, length, truncated, empty)."""
    unknown_messages: int = 0
    """Messages with a message id outside the common dialect."""
    ignored: int = 0
    """Valid messages not for us or not handled."""
    handler_errors: int = 0
    """Exceptions caught while handling a message (bugs; the loop survives)."""
    socket_errors: int = 0
    gcs_heartbeats: int = 0
    commands: int = 0
    commands_rejected: int = 0
    param_sets: int = 0
    param_sets_rejected: int = 0
    param_unknown: int = 0
    sent: int = 0
    peers_joined: int = 0
    """``udpin``: senders admitted to the peer list (their first valid MAVLink message)."""
    peers_refused: int = 0
    """``udpin``: valid messages from a new sender while the list was full of live peers."""
    peers_aged_out: int = 0
    """``udpin``: peers dropped after :data:`PEER_TIMEOUT_S` of silence."""


class CommandTarget(Protocol):
    """What the link needs from the state machine
    (:class:`~copterlab.onboard.modes.FlightModeMachine` implements it)."""

    def arm(self, time_s: float | None = None, force: bool = False) -> CommandResult: ...

    def disarm(self, time_s: float | None = None, force: bool = False) -> CommandResult: ...

    def takeoff(self, time_s: float | None = None,
                altitude_m: float | None = None) -> CommandResult: ...

    def land(self, time_s: float | None = None) -> CommandResult: ...

    def return_to_home(self, time_s: float | None = None) -> CommandResult: ...

    def emergency_stop(self, time_s: float | None = None,
                       reason: str = "emergency stop") -> CommandResult: ...


# --- the link -------------------------------------------------------------------------------
class MavlinkLink:
    """MAVLink 2 link to a ground station over UDP.

    Parameters
    ----------
    url : str
        ``"udpout:127.0.0.1:14550"`` (send to a listening ground station, the usual SITL
        set-up) or ``"udpin:0.0.0.0:14551"`` (listen; answer whoever sends).
    params : ParameterStore
        Served by the parameter protocol.
    commands : CommandTarget
        Receives arm/disarm/take-off/land/return/emergency-stop commands.
    system_id, component_id : int
        Our MAVLink ids (defaults 1, 1 = MAV_COMP_ID_AUTOPILOT1).
    rates : TelemetryRates
        Periodic message rates.
    mav_type : int
        HEARTBEAT type (default MAV_TYPE_QUADROTOR = 2; 13 for a hexarotor).
    boot_time_s : float
        Clock time of boot [s]; ``time_boot_ms`` fields count from it.
    max_datagrams_per_poll : int
        Bound of the work one :meth:`poll` may do (a flood cannot stall the loop).
    params_per_poll : int
        PARAM_VALUE messages one :meth:`poll` sends while streaming the parameter list
        (PARAM_REQUEST_LIST is answered over several polls, not in one burst).

    Raises
    ------
    TelemetryError
        Bad URL or ids, socket cannot be opened.
    """

    def __init__(self, url: str, params: ParameterStore, commands: CommandTarget, *,
                 system_id: int = 1, component_id: int = 1,
                 rates: TelemetryRates | None = None, mav_type: int = 2,
                 boot_time_s: float = 0.0, max_datagrams_per_poll: int = 200,
                 params_per_poll: int = 10) -> None:
        self._m = mavlink2_module()
        self._conn = mavlink2_connection(url, system_id, component_id)
        self.url = url
        self.params = params
        self.commands = commands
        self.system_id = system_id
        self.component_id = component_id
        self.rates = rates if rates is not None else TelemetryRates()
        self.mav_type = int(mav_type)
        self.boot_time_s = float(boot_time_s)
        self.max_datagrams_per_poll = int(max_datagrams_per_poll)
        self.params_per_poll = max(int(params_per_poll), 1)
        self._param_queue: list[int] = []
        self.stats = LinkStats()
        self.last_gcs_heartbeat_s: float | None = None
        """Time [s] (the caller's clock) of the last ground-station HEARTBEAT."""
        self.last_gcs_system_id: int | None = None
        self._now_s = self.boot_time_s
        self._due: dict[str, float] = {}
        self._default_rates = {k: getattr(self.rates, k + "_hz") for k in _KINDS}
        self.mission = None
        """:class:`~copterlab.onboard.mission.MissionProtocol` answering the mission
        messages (None: the mission protocol is not offered)."""
        self._rates_hz = dict(self._default_rates)
        self._last_snapshot = TelemetrySnapshot()
        self._parser = None
        self._listening = bool(getattr(self._conn, "udp_server", False))
        self._peers: dict[tuple, float] = {}
        """``udpin``: address → last time a valid message came from it (the caller's clock);
        replaces pymavlink's own list, which admits every sender for good."""
        if self._listening:
            self._conn.timeout = 0  # pymavlink must not age or prune: the link does
            self._conn.clients = set()
            self._conn.clients_last_alive = {}

    # --- lifecycle ----------------------------------------------------------------------
    @property
    def local_address(self) -> tuple[str, int]:
        """(host, port) of our UDP socket (for ``udpin`` with port 0, the picked port)."""
        return self._conn.port.getsockname()[:2]

    def close(self) -> None:
        """Close the socket."""
        self._conn.close()

    def __enter__(self) -> MavlinkLink:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- receive ------------------------------------------------------------------------
    def poll(self, now_s: float) -> int:
        """Read and handle every pending datagram (up to ``max_datagrams_per_poll``).

        Never blocks and never raises for anything a peer can send.

        Returns
        -------
        int
            Number of valid messages handled.
        """
        self._now_s = float(now_s)
        if self._listening:
            self._age_peers()
        handled = 0
        for _ in range(self.max_datagrams_per_poll):
            sender = None
            try:
                if self._listening:  # read the socket ourselves: no automatic admission
                    data, sender = self._conn.port.recvfrom(65535)
                else:
                    data = self._conn.recv()
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                self.stats.socket_errors += 1
                break
            if isinstance(data, str):  # mavutil returns "" when nothing is pending
                break
            handled += self.feed(bytes(data), sender)
        if self.mission is not None:
            try:
                self.mission.tick(self._now_s)
            except Exception:  # noqa: BLE001
                self.stats.handler_errors += 1
        if self._param_queue:
            batch = self._param_queue[: self.params_per_poll]
            del self._param_queue[: self.params_per_poll]
            for i in batch:
                self._send_param(self.params.name_at(i))
        return handled

    def feed(self, data: bytes, sender: tuple | None = None) -> int:
        """Handle one received datagram as :meth:`poll` does (decode on its own, answer
        every valid message; never raises); returns the number of valid messages. Also the
        entry point of the fuzz test (scripts/fuzz_mavlink.py)."""
        self.stats.datagrams += 1
        messages = self._parse_datagram(data)
        if sender is not None and messages:
            self._heard(sender)
        for msg in messages:
            try:
                self._handle(msg)
            except Exception:  # noqa: BLE001 - the loop must survive any bug here
                self.stats.handler_errors += 1
        return len(messages)

    @property
    def peers(self) -> tuple:
        """``udpin``: addresses telemetry currently goes to (empty for ``udpout``)."""
        return tuple(self._peers)

    def _heard(self, address: tuple) -> None:
        """A valid message came from ``address``: refresh it, or admit it if there is room
        once the silent peers are aged out."""
        if address not in self._peers:
            self._age_peers()
            if len(self._peers) >= MAX_PEERS:
                self.stats.peers_refused += 1
                return
            self.stats.peers_joined += 1
        self._peers[address] = self._now_s
        self._conn.clients = set(self._peers)

    def _age_peers(self) -> None:
        limit = self._now_s - PEER_TIMEOUT_S
        silent = [a for a, t in self._peers.items() if t < limit]
        for a in silent:
            del self._peers[a]
        if silent:
            self.stats.peers_aged_out += len(silent)
            self._conn.clients = set(self._peers)

    def _parse_datagram(self, data: bytes) -> list:
        if not data:
            self.stats.bad_datagrams += 1
            return []
        parser = self._fresh_parser()
        out = []
        bad = False
        try:
            msg = parser.parse_char(data)
            for _ in range(len(data)):  # each message consumes >= 1 byte: bounded
                if msg is None:
                    break
                if msg.get_type() == "BAD_DATA":
                    bad = True
                elif isinstance(msg, self._m.MAVLink_unknown):
                    self.stats.unknown_messages += 1
                else:
                    out.append(msg)
                msg = parser.parse_char(b"")
            if parser.buf_len() > 0:
                bad = True  # truncated frame at the end of the datagram
        except Exception:  # noqa: BLE001 - pymavlink raises various types on garbage
            bad = True
        if bad:
            self.stats.bad_datagrams += 1
        self.stats.messages += len(out)
        return out

    def _fresh_parser(self):
        """A decoder with an empty buffer: the cached one reset (its buffer state is
        plain attributes of pymavlink's generated MAVLink class), or a new one if this
        pymavlink lays them out differently."""
        parser = self._parser
        if parser is not None:
            try:
                parser.buf = bytearray()
                parser.buf_index = 0
                parser.expected_length = self._m.HEADER_LEN_V1 + 2
                parser.have_prefix_error = False
                return parser
            except AttributeError:
                pass
        parser = self._m.MAVLink(None, srcSystem=self.system_id,
                                 srcComponent=self.component_id)
        parser.robust_parsing = True
        if all(hasattr(parser, a) for a in ("buf", "buf_index", "expected_length",
                                            "have_prefix_error")):
            self._parser = parser
        return parser

    def _for_us(self, target_system: int, target_component: int) -> bool:
        return target_system in (0, self.system_id) and \
            target_component in (0, self.component_id)

    def _handle(self, msg) -> None:
        m = self._m
        if msg.get_srcSystem() == self.system_id and \
                msg.get_srcComponent() == self.component_id:
            self.stats.ignored += 1  # our own echo
            return
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type == m.MAV_TYPE_GCS:
                self.last_gcs_heartbeat_s = self._now_s
                self.last_gcs_system_id = msg.get_srcSystem()
                self.stats.gcs_heartbeats += 1
            else:
                self.stats.ignored += 1
        elif kind == "PARAM_REQUEST_LIST":
            if self._for_us(msg.target_system, msg.target_component):
                # (Re)start the list; it is streamed by poll(), params_per_poll at a time.
                self._param_queue = list(range(len(self.params)))
            else:
                self.stats.ignored += 1
        elif kind == "PARAM_REQUEST_READ":
            if self._for_us(msg.target_system, msg.target_component):
                self._param_read(msg)
            else:
                self.stats.ignored += 1
        elif kind == "PARAM_SET":
            if self._for_us(msg.target_system, msg.target_component):
                self._param_set(msg)
            else:
                self.stats.ignored += 1
        elif kind == "COMMAND_LONG":
            if self._for_us(msg.target_system, msg.target_component):
                p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6,
                     msg.param7)
                self._command(msg, msg.command, p)
            else:
                self.stats.ignored += 1
        elif kind.startswith("MISSION_") and self.mission is not None:
            if self._for_us(msg.target_system, msg.target_component):
                self.mission.handle(msg, self._now_s)
            else:
                self.stats.ignored += 1
        elif kind == "COMMAND_INT":
            if self._for_us(msg.target_system, msg.target_component):
                p = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x),
                     float(msg.y), msg.z)
                self._command(msg, msg.command, p)
            else:
                self.stats.ignored += 1
        else:
            self.stats.ignored += 1

    # --- parameter protocol --------------------------------------------------------------
    def _send_param(self, name: str) -> None:
        spec = self.params.spec(name)
        value = self.params.get(name)
        # Integers are sent C-cast (exact below 2**24), see docs/onboard-link.md.
        self._conn.mav.param_value_send(name.encode("ascii"), float(value),
                                        int(spec.param_type), len(self.params),
                                        self.params.index_of(name))
        self.stats.sent += 1

    def _param_read(self, msg) -> None:
        index = int(msg.param_index)
        if index >= 0:
            if index >= len(self.params):
                self.stats.param_unknown += 1
                self.send_statustext(f"param index {index} out of range", severity=4)
                return
            self._send_param(self.params.name_at(index))
            return
        name = msg.param_id
        if name not in self.params:
            self.stats.param_unknown += 1
            self.send_statustext(f"unknown param {_printable(name)}", severity=4)
            return
        self._send_param(name)

    def _param_set(self, msg) -> None:
        name = msg.param_id
        self.stats.param_sets += 1
        if name not in self.params:
            self.stats.param_unknown += 1
            self.stats.param_sets_rejected += 1
            self.send_statustext(f"unknown param {_printable(name)}", severity=4)
            return
        spec = self.params.spec(name)
        try:
            sent_type = ParamType(int(msg.param_type))
        except ValueError:
            sent_type = None
        if sent_type is not spec.param_type:
            reason = f"type {msg.param_type} != {spec.param_type.name}"
            ok = False
        else:
            result = self.params.try_set(name, float(msg.param_value))
            ok, reason = result.accepted, result.reason
        if not ok:
            self.stats.param_sets_rejected += 1
            self.send_statustext(f"{name} rejected: {reason}", severity=4)
        # Accepted: echo the new value; rejected: echo the unchanged current value.
        self._send_param(name)

    # --- commands -----------------------------------------------------------------------
    def _command(self, msg, command: int, p: tuple) -> None:
        m = self._m
        self.stats.commands += 1
        after = None
        try:
            code, reason, *rest = self._dispatch(int(command), p)
            after = rest[0] if rest else None
        except Exception:  # noqa: BLE001 - a bug in the target must not kill the link
            self.stats.handler_errors += 1
            code, reason = m.MAV_RESULT_FAILED, "internal error"
        if code != m.MAV_RESULT_ACCEPTED:
            self.stats.commands_rejected += 1
            if reason:
                self.send_statustext(reason, severity=4)
        self._conn.mav.command_ack_send(int(command), int(code), 0, 0, msg.get_srcSystem(),
                                        msg.get_srcComponent())
        self.stats.sent += 1
        if after is not None:  # the requested message follows its ACK
            try:
                after()
            except Exception:  # noqa: BLE001
                self.stats.handler_errors += 1

    def _dispatch(self, command: int, p: tuple) -> tuple:
        m = self._m
        t = self._now_s
        c = self.commands
        if command == m.MAV_CMD_COMPONENT_ARM_DISARM:
            p1, p2 = p[0], p[1]
            if not _finite(p1):
                return m.MAV_RESULT_DENIED, "arm/disarm: param1 not a number"
            # NaN (MAVSDK's unused parameters) or any other value: not forced
            force = _finite(p2) and int(round(p2)) == FORCE_MAGIC
            if p1 == 1.0:
                return _mav_result(m, c.arm(t, force=force))
            if p1 == 0.0:
                return _mav_result(m, c.disarm(t, force=force))
            return m.MAV_RESULT_DENIED, f"arm/disarm: param1 {p1:g} not 0 or 1"
        if command == m.MAV_CMD_NAV_TAKEOFF:
            alt = p[6]
            if alt is None or (isinstance(alt, float) and math.isinf(alt)):
                return m.MAV_RESULT_DENIED, "takeoff: altitude not finite"
            return _mav_result(m, c.takeoff(t, altitude_m=float(alt)))
        if command == m.MAV_CMD_NAV_LAND:
            return _mav_result(m, c.land(t))
        if command == m.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return _mav_result(m, c.return_to_home(t))
        if command == m.MAV_CMD_DO_FLIGHTTERMINATION:
            p1 = p[0]
            if not _finite(p1):
                return m.MAV_RESULT_DENIED, "termination: NaN parameter"
            if p1 > 0.5:
                return _mav_result(m, c.emergency_stop(t, reason="flight termination"))
            return m.MAV_RESULT_FAILED, "termination: param1 <= 0.5, not activated"
        if command == m.MAV_CMD_SET_MESSAGE_INTERVAL:
            return self._set_interval(p[0], p[1])
        if command == m.MAV_CMD_REQUEST_MESSAGE:
            return self._request_message(p[0])
        if command == m.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            if not _finite(p[0]) or p[0] != 1.0:
                return m.MAV_RESULT_DENIED, "capabilities: param1 must be 1"
            return m.MAV_RESULT_ACCEPTED, "", self.send_autopilot_version
        if command == m.MAV_CMD_GET_HOME_POSITION:
            return self._request_message(m.MAVLINK_MSG_ID_HOME_POSITION)
        if command == m.MAV_CMD_DO_SET_MODE:
            fn = getattr(c, "set_mode", None)
            if fn is None:
                return m.MAV_RESULT_UNSUPPORTED, ""
            if not (_finite(p[0]) and _finite(p[1])):
                return m.MAV_RESULT_DENIED, "set mode: NaN mode"
            if not int(p[0]) & m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return m.MAV_RESULT_DENIED, "set mode: only custom (PX4) modes"
            sub = int(p[2]) if _finite(p[2]) else 0
            return _mav_result(m, fn(t, int(p[1]), sub))
        if command == m.MAV_CMD_MISSION_START:
            fn = getattr(c, "mission_start", None)
            if fn is None:
                return m.MAV_RESULT_UNSUPPORTED, ""
            first = int(p[0]) if _finite(p[0]) and 0 <= p[0] < 65536 else 0
            last = int(p[1]) if _finite(p[1]) and 0 < p[1] < 65536 else None
            return _mav_result(m, fn(t, first, last))
        if command == m.MAV_CMD_DO_GRIPPER:
            fn = getattr(c, "gripper", None)
            if fn is None:
                return m.MAV_RESULT_UNSUPPORTED, ""
            if p[1] not in (0.0, 1.0):
                return m.MAV_RESULT_DENIED, "gripper: param2 must be 0 (release) or 1 (grab)"
            return _mav_result(m, fn(t, p[1] == 1.0))
        return m.MAV_RESULT_UNSUPPORTED, ""

    def _set_interval(self, msg_id, interval_us) -> tuple:
        m = self._m
        if not (_finite(msg_id) and _finite(interval_us)):
            return m.MAV_RESULT_DENIED, "interval: NaN parameter"
        kind = _PERIODIC.get(int(msg_id)) if float(msg_id).is_integer() else None
        if kind is None:
            return m.MAV_RESULT_DENIED, f"interval: message {msg_id:g} not streamed"
        iv = float(interval_us)
        if iv == 0.0:
            rate = self._default_rates[kind]
        elif iv == -1.0:
            if kind == "heartbeat":
                return m.MAV_RESULT_DENIED, "interval: HEARTBEAT cannot be disabled"
            rate = 0.0
        elif iv >= 1e6 / MAX_STREAM_RATE_HZ and iv <= 1e6 / MIN_STREAM_RATE_HZ:
            rate = 1e6 / iv
        else:
            return m.MAV_RESULT_DENIED, (f"interval: {iv:g} us outside "
                                         f"[{1e6 / MAX_STREAM_RATE_HZ:g}, "
                                         f"{1e6 / MIN_STREAM_RATE_HZ:g}]")
        self._rates_hz[kind] = rate
        self._due.pop(kind, None)
        return m.MAV_RESULT_ACCEPTED, ""

    def _request_message(self, msg_id) -> tuple:
        m = self._m
        if not _finite(msg_id) or not float(msg_id).is_integer():
            return m.MAV_RESULT_DENIED, "request: bad message id"
        i = int(msg_id)
        if i == m.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return m.MAV_RESULT_ACCEPTED, "", self.send_autopilot_version
        kind = _PERIODIC.get(i)
        if kind is None:
            return m.MAV_RESULT_DENIED, f"request: message {i} not available"
        snap = self._last_snapshot
        if kind == "home_position" and snap.home_global is None:
            return m.MAV_RESULT_TEMPORARILY_REJECTED, "request: home not set yet"
        return m.MAV_RESULT_ACCEPTED, "", lambda: self._send_kind(kind, self._now_s, snap)

    def send_autopilot_version(self) -> None:
        """AUTOPILOT_VERSION with the capabilities this link implements: MAVLink 2,
        COMMAND_INT, MISSION_INT (the mission protocol), flight termination, C-cast
        parameter encoding."""
        m = self._m
        caps = (m.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | m.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | m.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | m.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | m.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION
                | m.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST)
        self._conn.mav.autopilot_version_send(caps, _SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8,
                                              [0] * 8, 0, 0, 0)
        self.stats.sent += 1

    # --- send ---------------------------------------------------------------------------
    def send_statustext(self, text: str, severity: int = 6) -> None:
        """Send a STATUSTEXT (severity: MAV_SEVERITY, 0 emergency ... 6 info); the text
        is made ASCII and cut to 50 characters."""
        raw = str(text).encode("ascii", errors="replace")[:50]
        self._conn.mav.statustext_send(int(severity), raw)
        self.stats.sent += 1

    def send_event(self, event: Event) -> None:
        """Announce a state-machine event as a STATUSTEXT (failsafes as CRITICAL,
        emergency stops as ALERT, the rest as NOTICE)."""
        if event.to_state is FlightState.EMERGENCY_STOP and event.is_transition:
            severity = 1
        elif event.cause is EventCause.FAILSAFE:
            severity = 2
        else:
            severity = 5
        self.send_statustext(f"{event.to_state.name}: {event.reason}", severity)

    def _time_boot_ms(self, now_s: float) -> int:
        return int(max(now_s - self.boot_time_s, 0.0) * 1000.0) & 0xFFFFFFFF

    def _is_due(self, kind: str, rate_hz: float, now_s: float) -> bool:
        if rate_hz <= 0.0:
            return False
        due = self._due.get(kind)
        if due is None or now_s >= due:
            period = 1.0 / rate_hz
            nxt = (now_s if due is None else due) + period
            if nxt <= now_s:  # fell behind by more than a period: do not burst
                nxt = now_s + period
            self._due[kind] = nxt
            return True
        return False

    def any_due(self, now_s: float) -> bool:
        """True if :meth:`send_telemetry` at ``now_s`` [s] would send anything (the caller
        can skip building a snapshot otherwise)."""
        due = self._due
        for kind in _KINDS:
            d = due.get(kind)
            if d == -math.inf:
                return True
            if self._rates_hz[kind] > 0.0 and (d is None or now_s >= d):
                return True
        return False

    def send_now(self, kind: str) -> None:
        """Make the periodic message ``kind`` due at the next :meth:`send_telemetry` (an
        "on change" message: HOME_POSITION, MISSION_CURRENT)."""
        self._due[kind] = -math.inf

    @property
    def stream_rates_hz(self) -> dict[str, float]:
        """Current rate of each periodic message [Hz] (changed by
        MAV_CMD_SET_MESSAGE_INTERVAL)."""
        return dict(self._rates_hz)

    def send_telemetry(self, now_s: float, snapshot: TelemetrySnapshot) -> int:
        """Send the periodic messages that are due at ``now_s`` [s].

        Returns
        -------
        int
            Number of messages sent.
        """
        t = float(now_s)
        self._last_snapshot = snapshot
        n = 0
        for kind in _KINDS:
            if self._due.get(kind) == -math.inf:
                self._due.pop(kind)
                self._send_kind(kind, t, snapshot)
                n += 1
            elif self._is_due(kind, self._rates_hz[kind], t):
                self._send_kind(kind, t, snapshot)
                n += 1
        return n

    def _send_kind(self, kind: str, t: float, snapshot: TelemetrySnapshot) -> None:
        if kind == "heartbeat":
            self.send_heartbeat(snapshot)
        elif kind == "sys_status":
            self._send_sys_status(snapshot)
        elif kind == "attitude":
            self._send_attitude(t, snapshot)
        elif kind == "local_position":
            self._send_local_position(t, snapshot)
        elif kind == "battery":
            self._send_battery(snapshot)
        elif kind == "servo_output":
            self._send_servo_output(t, snapshot)
        elif kind == "gps_raw":
            self._send_gps_raw(t, snapshot)
        elif kind == "global_position":
            self._send_global_position(t, snapshot)
        elif kind == "vfr_hud":
            self._send_vfr_hud(snapshot)
        elif kind == "extended_sys_state":
            self._conn.mav.extended_sys_state_send(0, int(snapshot.landed_state))
        elif kind == "mission_current":
            self.send_mission_current(snapshot)
        else:
            self.send_home_position(snapshot)
        self.stats.sent += 1

    def send_heartbeat(self, snapshot: TelemetrySnapshot) -> None:
        """HEARTBEAT: type, autopilot MAV_AUTOPILOT_PX4 (the dialect of modes and commands
        this link speaks), base_mode (custom mode enabled, armed flag), custom_mode = the
        PX4 mode word of the state (:func:`custom_mode_for`), system_status."""
        m = self._m
        base = m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if snapshot.armed:
            base |= m.MAV_MODE_FLAG_SAFETY_ARMED
        state = FlightState(snapshot.state)
        if state is FlightState.EMERGENCY_STOP:
            status = m.MAV_STATE_EMERGENCY
        elif snapshot.failsafe:
            status = m.MAV_STATE_CRITICAL
        elif state is FlightState.DISARMED:
            status = m.MAV_STATE_STANDBY
        else:
            status = m.MAV_STATE_ACTIVE
        mode = snapshot.custom_mode if snapshot.custom_mode is not None else \
            custom_mode_for(state)
        self._conn.mav.heartbeat_send(self.mav_type, m.MAV_AUTOPILOT_PX4, base, int(mode),
                                      status)

    def _send_sys_status(self, s: TelemetrySnapshot) -> None:
        """SYS_STATUS: present = enabled = gyro, accelerometer, GPS, AHRS, motor outputs,
        battery, geofence, pre-arm check (no magnetometer, barometer or RC on the thesis
        build); each healthy bit from the snapshot (docs/onboard-link.md)."""
        m = self._m
        imu = m.MAV_SYS_STATUS_SENSOR_3D_GYRO | m.MAV_SYS_STATUS_SENSOR_3D_ACCEL
        sensors = (imu | m.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | m.MAV_SYS_STATUS_SENSOR_BATTERY
                   | m.MAV_SYS_STATUS_SENSOR_GPS | m.MAV_SYS_STATUS_AHRS
                   | m.MAV_SYS_STATUS_GEOFENCE | m.MAV_SYS_STATUS_PREARM_CHECK)
        health = sensors
        for ok, bit in ((s.imu_healthy, imu), (not s.battery_low, m.MAV_SYS_STATUS_SENSOR_BATTERY),
                        (s.gps_ok, m.MAV_SYS_STATUS_SENSOR_GPS),
                        (s.ahrs_ok, m.MAV_SYS_STATUS_AHRS),
                        (s.geofence_ok, m.MAV_SYS_STATUS_GEOFENCE),
                        (s.prearm_ok, m.MAV_SYS_STATUS_PREARM_CHECK)):
            if not ok:
                health &= ~bit
        load = int(min(max(_nan_to(s.load_fraction, 0.0), 0.0), 1.0) * 1000)
        errors = min(self.stats.bad_datagrams, _UINT16_MAX)
        self._conn.mav.sys_status_send(sensors, sensors, health, load,
                                       _mv(s.battery_voltage_v), _ca(s.battery_current_a),
                                       _pct(s.battery_fraction), 0, errors, 0, 0, 0, 0)

    def _send_attitude(self, t: float, s: TelemetrySnapshot) -> None:
        roll, pitch, yaw = attitude_ned(s.R_eb)
        p, q, r = body_rates_frd(s.omega_b)
        self._conn.mav.attitude_send(self._time_boot_ms(t), roll, pitch, yaw, p, q, r)

    def _send_local_position(self, t: float, s: TelemetrySnapshot) -> None:
        x, y, z = enu_to_ned(s.position_e)
        vx, vy, vz = enu_to_ned(s.velocity_e)
        self._conn.mav.local_position_ned_send(self._time_boot_ms(t), x, y, z, vx, vy, vz)

    def _send_battery(self, s: TelemetrySnapshot) -> None:
        m = self._m
        voltages = [_UINT16_MAX] * 10
        mv = _mv(s.battery_voltage_v)
        if mv != _UINT16_MAX:
            voltages[0] = mv  # cell voltages unknown: total in cell 0 (MAVLink rule)
        state = (m.MAV_BATTERY_CHARGE_STATE_LOW if s.battery_low
                 else m.MAV_BATTERY_CHARGE_STATE_OK)
        self._conn.mav.battery_status_send(0, m.MAV_BATTERY_FUNCTION_ALL,
                                           m.MAV_BATTERY_TYPE_LIPO, _INT16_MAX, voltages,
                                           _ca(s.battery_current_a), -1, -1,
                                           _pct(s.battery_fraction), 0, state)

    def _send_gps_raw(self, t: float, s: TelemetrySnapshot) -> None:
        usec = int(max(t - self.boot_time_s, 0.0) * 1e6)
        f = s.gps_fix
        if f is None:
            self._conn.mav.gps_raw_int_send(usec, 0, 0, 0, 0, _UINT16_MAX, _UINT16_MAX,
                                            _UINT16_MAX, _UINT16_MAX, 255)
            return
        lat, lon, alt, fix_type, sats, h_acc, v_acc = f
        v = s.velocity_e
        vel = int(min(round(math.hypot(v[0], v[1]) * 100.0), _UINT16_MAX - 1))
        cog = int(round(math.degrees(math.atan2(v[0], v[1])) * 100.0)) % 36000
        self._conn.mav.gps_raw_int_send(usec, int(fix_type), _e7(lat), _e7(lon),
                                        int(round(alt * 1000.0)), 100, 100, vel, cog,
                                        int(sats), 0, _mm_u32(h_acc), _mm_u32(v_acc), 0, 0, 0)

    def _send_global_position(self, t: float, s: TelemetrySnapshot) -> None:
        g = s.global_position
        if g is None:
            return
        vn, ve, vd = enu_to_ned(s.velocity_e)
        yaw = attitude_ned(s.R_eb)[2]
        hdg = int(round(math.degrees(yaw) * 100.0)) % 36000
        self._conn.mav.global_position_int_send(
            self._time_boot_ms(t), _e7(g[0]), _e7(g[1]), int(round(g[2] * 1000.0)),
            int(round(s.relative_alt_m * 1000.0)), _cm_s(vn), _cm_s(ve), _cm_s(vd), hdg)

    def _send_vfr_hud(self, s: TelemetrySnapshot) -> None:
        v = s.velocity_e
        ground = math.hypot(float(v[0]), float(v[1]))
        yaw = attitude_ned(s.R_eb)[2]
        heading = int(round(math.degrees(yaw))) % 360
        alt = s.global_position[2] if s.global_position is not None else s.relative_alt_m
        throttle = int(min(max(round(100.0 * _nan_to(s.throttle_fraction, 0.0)), 0), 100))
        self._conn.mav.vfr_hud_send(ground, ground, heading, throttle, float(alt),
                                    float(v[2]))

    def send_home_position(self, s: TelemetrySnapshot | None = None) -> None:
        """HOME_POSITION (geodetic and local NED relative to the datum); nothing while home
        is not set."""
        s = self._last_snapshot if s is None else s
        h = s.home_global
        if h is None:
            return
        x, y, z = enu_to_ned(s.home_local_e)
        self._conn.mav.home_position_send(_e7(h[0]), _e7(h[1]), int(round(h[2] * 1000.0)),
                                          x, y, z, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
                                          int(max(self._now_s - self.boot_time_s, 0.0) * 1e6))
        self.stats.sent += 1

    def send_mission_current(self, s: TelemetrySnapshot | None = None) -> None:
        """MISSION_CURRENT: current item, item count, MISSION_STATE."""
        s = self._last_snapshot if s is None else s
        self._conn.mav.mission_current_send(int(s.mission_seq) & 0xFFFF,
                                            int(s.mission_total) & 0xFFFF,
                                            int(s.mission_state), 0)

    def send_mission_item_reached(self, seq: int) -> None:
        """MISSION_ITEM_REACHED for item ``seq``."""
        self._conn.mav.mission_item_reached_send(int(seq) & 0xFFFF)
        self.stats.sent += 1

    def _send_servo_output(self, t: float, s: TelemetrySnapshot) -> None:
        pulses = [0] * 16
        for i, v in enumerate(list(s.motor_pulses_us)[:16]):
            pulses[i] = int(min(max(_nan_to(float(v), 0.0), 0.0), _UINT16_MAX))
        usec = int(max(t - self.boot_time_s, 0.0) * 1e6) & 0xFFFFFFFF
        self._conn.mav.servo_output_raw_send(usec, 0, *pulses)


def _mav_result(m, result: CommandResult) -> tuple[int, str]:
    code = {
        CommandStatus.ACCEPTED: m.MAV_RESULT_ACCEPTED,
        CommandStatus.TEMPORARILY_REJECTED: m.MAV_RESULT_TEMPORARILY_REJECTED,
        CommandStatus.DENIED: m.MAV_RESULT_DENIED,
        CommandStatus.FAILED: m.MAV_RESULT_FAILED,
    }[result.status]
    return code, result.reason


def _finite(x) -> bool:
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def _nan_to(x: float, default: float) -> float:
    return default if not math.isfinite(x) else x


def _mv(volts: float) -> int:
    """Voltage [V] → MAVLink mV (uint16, UINT16_MAX when unknown)."""
    if not math.isfinite(volts) or volts < 0.0:
        return _UINT16_MAX
    return int(min(round(volts * 1000.0), _UINT16_MAX - 1))


def _ca(amps: float) -> int:
    """Current [A] → MAVLink cA (int16, −1 when unknown)."""
    if not math.isfinite(amps):
        return -1
    return int(min(max(round(amps * 100.0), -_INT16_MAX), _INT16_MAX))


def _e7(deg: float) -> int:
    """Degrees → int32 degrees × 10⁷ (0 for NaN)."""
    if not math.isfinite(deg):
        return 0
    return int(min(max(round(deg * 1e7), -2_147_483_647), 2_147_483_647))


def _cm_s(v: float) -> int:
    """m/s → int16 cm/s (clipped; 0 for NaN)."""
    if not math.isfinite(v):
        return 0
    return int(min(max(round(v * 100.0), -_INT16_MAX), _INT16_MAX))


def _mm_u32(metres: float) -> int:
    if not math.isfinite(metres) or metres < 0:
        return 0
    return int(min(round(metres * 1000.0), 0xFFFFFFFE))


def _pct(fraction: float) -> int:
    """Fraction 0..1 → MAVLink % (int8, −1 when unknown)."""
    if not math.isfinite(fraction):
        return -1
    return int(min(max(round(fraction * 100.0), 0), 100))


def _printable(name: str) -> str:
    return "".join(ch if ch.isprintable() and ord(ch) < 128 else "?" for ch in name)[:16]
