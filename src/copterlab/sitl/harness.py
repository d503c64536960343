"""The software-in-the-loop harness: the onboard flight controller against the simulator.

Who runs at what rate (docs/sitl.md):

* the **simulated clock** (:class:`~copterlab.onboard.sim.clock.SimClock`) owns time; the
  flight controller sleeps on it until each tick, and every advance of the clock
  integrates the plant over the interval (:meth:`Sitl._advance`);
* the **plant** (:class:`~copterlab.sitl.plant.Plant`): the flight simulator's full
  nonlinear 6-DOF body, RK4 at 1 kHz, rotor lag T_m, flat ground;
* the **simulated MPU6050** on the simulated I2C bus gets the true specific force and body
  rate after every plant step (its DLPF, noise, bias, quantisation run at 1 kHz); the
  flight controller reads it over the bus at its tick rate; rotor vibration (imbalance at
  the rotor frequency, blade passing at twice it) is added to the true specific force;
* the **position sensor** (GPS/motion-capture-like): true position plus white Gaussian
  noise, at 50 Hz, no latency (:class:`SimPositionSensor`);
* the **ESC outputs** record the pulses; each plant step turns the latest pulse into a rotor
  speed command through the inverse of the onboard ESC mapping, the steady-state
  propulsion chain at the true battery voltage (:class:`SimEscMotors`); the plant's rotor
  lag does the rest;
* the **battery**: a voltage, constant or draining linearly (issue 6 brings the energy
  model), read by the flight controller as its only battery sensor (:class:`SimBattery`).

With ``realtime=True`` (or a ``speed_factor`` K) each clock advance also waits for the
wall clock, K simulated seconds per wall second (for a ground station such as
QGroundControl), optionally in lockstep (simulated time held within one tick of K × wall
time); otherwise the loop runs as fast as it can (compiled world steps, docs/sitl.md).

Fault injection (:class:`Sitl` methods): I2C bus errors on the IMU, a stuck IMU
(every channel at full scale: implausible), an IMU brown-out reset, a battery voltage drop,
a disturbance force/torque for a while, a failed rotor, an operator emergency stop, and a
schedule of any of these at a given time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.numbers import random_generator
from copterlab.onboard import mpu6050 as reg
from copterlab.onboard.esc import pulse_to_command
from copterlab.onboard.flight_controller import (
    BatteryReading,
    FlightController,
    FlightControllerConfig,
    PositionFix,
    PropulsionModel,
)
from copterlab.onboard.modes import FlightState
from copterlab.onboard.sim.bus import SimI2CBus
from copterlab.onboard.sim.clock import SimClock
from copterlab.onboard.sim.esc_outputs import RecordingEscOutputs
from copterlab.onboard.sim.mpu6050_device import (
    MPU6050Imperfections,
    SimMPU6050,
    nb_chip_coefficients,
    nb_chip_filter_step,
)
from copterlab.physics.rotation import nb_quat_to_euler_zxy
from copterlab.sitl.plant import O_TOUCHDOWN, Plant, PlantArrays, nb_plant_step

__all__ = ["Pacing", "SimBattery", "SimEscMotors", "SimPositionSensor", "Sitl", "SitlBattery",
           "SitlEvent", "SitlRecord", "SitlSensors", "paced_params"]

_NAN3 = (math.nan, math.nan, math.nan)


@numba.njit(cache=True)
def _euler_rows(Q):
    """ZXY angles of each quaternion row (never raises at gimbal lock, unlike the numpy
    front end)."""
    out = np.empty((Q.shape[0], 3))
    for i in range(Q.shape[0]):
        out[i] = nb_quat_to_euler_zxy(Q[i])
    return out

PLANT_DT_S = 1e-3
"""Plant step [s] (1 kHz fixed-step RK4)."""

MAX_SPEED_FACTOR = 1000.0
"""Largest ``speed_factor`` (simulated seconds per wall second) of a paced run."""


# flags of _nb_world_steps
_STOP_TOUCHDOWN = 1
"""The last step touched down (the harness logs it)."""
_STOP_FIX = 2
"""A position fix is due after the last step."""
_STOP_NOISE = 4
"""The chip's noise block ran out before the next step (the harness draws the next)."""
_DIVERGED = 8
"""A step gave a non-finite specific force or body rate (the chip got zeros)."""


class _Vibration(NamedTuple):
    """The rotor vibration of the compiled loop (as :meth:`Sitl._vibrate`)."""

    amplitude_m_s2: float
    """Amplitude at the hover speed [m/s²] (0: off)."""
    w_hover: float
    """Hover rotor speed [rad/s]."""
    phase: np.ndarray
    """(1,) the rotor phase [rad], updated."""


@numba.njit(cache=True)
def _nb_world_steps(k0, k_end, s, cmd, plant, vibration, chip, cc, next_fix_s, truth):
    """The simulated world from plant step ``k0 + 1`` to ``k_end`` (times k·dt): each step
    the plant (:func:`~copterlab.sitl.plant.nb_plant_step`), the rotor vibration on the
    specific force (as :meth:`Sitl._vibrate`) and the MPU6050's filter
    (:func:`~copterlab.onboard.sim.mpu6050_device.nb_chip_filter_step`), the same
    arithmetic in the same order as the per-step Python path.

    ``plant``, ``vibration`` and ``chip`` are plain tuples (numba types them in C; named
    tuples cost about 1 µs a call) of the fields of
    :class:`~copterlab.sitl.plant.PlantArrays`, :class:`_Vibration` and
    :class:`~copterlab.onboard.sim.mpu6050_device.ChipKernel` (its ``arrays`` a tuple of
    :class:`~copterlab.onboard.sim.mpu6050_device.ChipArrays`' fields; the filter states
    ``x``, ``n`` advance in place; the loop starts at its ``noise_i`` and ``time_s``).
    Stops early after a step that touched down or at which a position fix is due
    (``t + 1e-9 >= next_fix_s``), or before a step when the noise block is used up.
    ``cc`` (13,) coefficient cache (dt, a ×6, g ×6), ``truth`` (12,) gets the last
    body-frame truth (f, ω) and its sensor-frame image.
    Returns (last step done, flags, noise row, chip time).
    """
    pa = PlantArrays(*plant)
    n, dt, out = pa.n, pa.dt, pa.out
    vib, w_hover, phase = vibration
    arrays, dT, x, ns, noise, noise_i, t_chip = chip
    bw, sigma, rng, bias, tempco, M_a, M_g = arrays
    flags = 0
    k = k0
    two_pi = 2.0 * math.pi
    while k < k_end:
        if noise_i >= noise.shape[0]:
            flags |= _STOP_NOISE
            break
        k += 1
        t = k * dt
        nb_plant_step(s, cmd, plant)
        f0, f1, f2, w0, w1, w2 = out[0], out[1], out[2], out[3], out[4], out[5]
        if not (math.isfinite(f0) and math.isfinite(f1) and math.isfinite(f2)
                and math.isfinite(w0) and math.isfinite(w1) and math.isfinite(w2)):
            flags |= _DIVERGED
            f0 = f1 = f2 = w0 = w1 = w2 = 0.0
        elif vib > 0.0:
            wm = 0.0
            for i in range(n):
                wm += s[13 + i]
            wm = wm / n
            if wm > 0.0:
                phase[0] = (phase[0] + wm * dt) % two_pi
                ph = phase[0]
                a1 = vib * (wm / w_hover) ** 2
                a2 = 0.6 * a1
                s1 = math.sin(ph)
                c1 = math.cos(ph)
                s2 = math.sin(2.0 * ph + 0.7)
                f0 = f0 + a1 * s1
                f1 = f1 + a2 * s2
                f2 = f2 + a1 * c1 + a2 * s2
        truth[0], truth[1], truth[2], truth[3], truth[4], truth[5] = f0, f1, f2, w0, w1, w2
        truth[6] = M_a[0, 0] * f0 + M_a[0, 1] * f1 + M_a[0, 2] * f2
        truth[7] = M_a[1, 0] * f0 + M_a[1, 1] * f1 + M_a[1, 2] * f2
        truth[8] = M_a[2, 0] * f0 + M_a[2, 1] * f1 + M_a[2, 2] * f2
        truth[9] = M_g[0, 0] * w0 + M_g[0, 1] * w1 + M_g[0, 2] * w2
        truth[10] = M_g[1, 0] * w0 + M_g[1, 1] * w1 + M_g[1, 2] * w2
        truth[11] = M_g[2, 0] * w0 + M_g[2, 1] * w1 + M_g[2, 2] * w2
        dtc = t - t_chip
        t_chip = t
        if dtc > 0.0:
            if dtc != cc[0]:
                nb_chip_coefficients(bw, sigma, dtc, cc[1:7], cc[7:13])
                cc[0] = dtc
            nb_chip_filter_step(truth[6:12], bias, tempco, dT, rng, cc[1:7], cc[7:13],
                                noise[noise_i], x, ns)
            noise_i += 1
        if out[O_TOUCHDOWN] != 0.0:
            flags |= _STOP_TOUCHDOWN
        if t + 1e-9 >= next_fix_s:
            flags |= _STOP_FIX
        if flags & (_STOP_TOUCHDOWN | _STOP_FIX):
            break
    return k, flags, noise_i, t_chip


# --------------------------------------------------------------------------- sensors


class SimPositionSensor:
    """GPS/motion-capture-like position sensor: truth + white Gaussian noise at a fixed
    rate, no latency, no bias (an RTK GPS or a motion-capture system; a plain GPS is
    metres off).

    Parameters
    ----------
    rate_hz : float
        Fix rate [Hz] (50).
    noise_m : float or 3 floats
        1-σ noise per axis [m] (0.02).
    rng : numpy.random.Generator
    """

    def __init__(self, rate_hz: float = 50.0, noise_m=0.02,
                 rng: np.random.Generator | None = None) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise CopterlabError(f"position sensor rate must be > 0 Hz, got {rate_hz!r}")
        self.rate_hz = float(rate_hz)
        self.period_s = 1.0 / self.rate_hz
        self.noise_m = np.broadcast_to(np.asarray(noise_m, dtype=float), (3,)).copy()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._next_s = 0.0
        self._pending: PositionFix | None = None
        self.enabled = True
        self.n_fixes = 0

    def sample(self, t: float, position_e) -> None:
        """Called by the harness after each plant step with the true position."""
        if t + 1e-9 < self._next_s:
            return
        self._next_s += self.period_s
        if self._next_s <= t:
            self._next_s = t + self.period_s
        if not self.enabled:
            return
        n = self.rng.standard_normal(3) * self.noise_m
        p = position_e
        self._pending = PositionFix(float(t), (float(p[0] + n[0]), float(p[1] + n[1]),
                                               float(p[2] + n[2])))
        self.n_fixes += 1

    @property
    def next_sample_s(self) -> float:
        """Time of the next fix [s]: :meth:`sample` does nothing while t + 1e-9 is before
        it (a compiled simulator loop calls it only from then on)."""
        return self._next_s

    def read(self) -> PositionFix | None:
        """The newest fix not yet read (the :class:`PositionSensor` interface)."""
        fix = self._pending
        self._pending = None
        return fix


class SimBattery:
    """Battery voltage: ``voltage_v − drain_v_per_s·t``, or an injected value.

    The thesis build has no current sensor; the flight controller sees the voltage only.
    """

    def __init__(self, voltage_v: float = 16.0, drain_v_per_s: float = 0.0) -> None:
        self.voltage0_v = float(voltage_v)
        self.drain_v_per_s = float(drain_v_per_s)
        self.override_v: float | None = None
        self.time_s = 0.0

    @property
    def voltage_constant(self) -> bool:
        """True while the voltage does not change with time (no drain, or forced): the
        simulator may then hold the rotor commands over several plant steps. A subclass
        with its own voltage model (``voltage_v`` overridden, e.g. an energy model fed by
        the plant every step) is not constant unless it overrides this too."""
        if self.override_v is not None:
            return True
        if type(self).voltage_v is not SimBattery.voltage_v:
            return False
        return self.drain_v_per_s == 0.0

    @property
    def voltage_constant_until_s(self) -> float:
        """Time [s] before which the voltage stays as it is now: ∞ while
        :attr:`voltage_constant`, else −∞ (it changes every step). A battery model that
        updates its voltage at intervals returns its next update time, so that the
        simulator's compiled loop holds the rotor commands until then."""
        return math.inf if self.voltage_constant else -math.inf

    @property
    def voltage_v(self) -> float:
        """True terminal voltage now [V]."""
        if self.override_v is not None:
            return self.override_v
        return max(self.voltage0_v - self.drain_v_per_s * self.time_s, 0.0)

    def read(self) -> BatteryReading:
        """The :class:`BatteryMonitor` interface."""
        return BatteryReading(self.voltage_v)


class SimEscMotors:
    """ESC + motor model: pulse → throttle σ (the inverse of ``command_to_pulse_us``) →
    steady-state rotor speed at the battery voltage (the propulsion chain), which the
    plant's first-order rotor lag then follows. 1000 µs (σ = 0) stops the motor."""

    def __init__(self, outputs: RecordingEscOutputs, propulsion: PropulsionModel,
                 battery: SimBattery) -> None:
        self.outputs = outputs
        self.propulsion = propulsion
        self.battery = battery
        self._key = None
        self._cmd = np.zeros(outputs.n_channels)
        self._sigma = np.zeros(outputs.n_channels)

    def rotor_commands_rad_s(self) -> np.ndarray:
        pulses = self.outputs.last_pulses_us
        v = self.battery.voltage_v
        key = (pulses, v)
        if key != self._key:
            for i, p in enumerate(pulses):
                self._sigma[i] = pulse_to_command(p)
            self.propulsion.speeds(self._sigma, v, self._cmd)
            self._key = key
        return self._cmd


class _FaultyImu:
    """Bus-side wrapper of the simulated MPU6050 that can report a stuck chip: every data
    register at the positive rail (0x7FFF)."""

    def __init__(self, device: SimMPU6050) -> None:
        self.device = device
        self.stuck = False

    def write(self, register: int, data: bytes) -> None:
        self.device.write(register, data)

    def read(self, register: int, length: int) -> bytes:
        data = self.device.read(register, length)
        if not self.stuck:
            return data
        out = bytearray(data)
        for i in range(length):
            r = register + i
            if reg.ACCEL_XOUT_H <= r <= reg.GYRO_ZOUT_L:
                out[i] = 0x7F if (r - reg.ACCEL_XOUT_H) % 2 == 0 else 0xFF
        return bytes(out)


# --------------------------------------------------------------------------- records


@dataclass(frozen=True)
class SitlEvent:
    """An entry of the SITL event log (flight controller, plant and injected faults)."""

    time_s: float
    event: str


class SitlRecord:
    """Time series, one row per control tick.

    Rows are appended while running (plain lists, cheap); the array views are built on
    first access: ``time_s`` (T,), ``state`` (T,) FlightState numbers, ``position_e``,
    ``velocity_e``, ``reference_e`` (NaN while the controller is inactive),
    ``position_estimate_e`` (T, 3), ``euler_rad``, ``euler_estimate_rad`` (T, 3) ZXY,
    ``rotor_speed_rad_s``, ``pulses_us`` (T, n), ``airborne``, ``mission`` (T,) bool.
    """

    def __init__(self) -> None:
        self._rows: list = []
        self._cache: dict = {}
        self._n_cached = -1

    def append(self, row: tuple) -> None:
        self._rows.append(row)

    def __len__(self) -> int:
        return len(self._rows)

    def _arrays(self) -> dict:
        if self._n_cached == len(self._rows):
            return self._cache
        rows = self._rows
        a = {}
        if rows:
            cols = list(zip(*rows, strict=True))
            a["time_s"] = np.array(cols[0], dtype=float)
            a["state"] = np.array(cols[1], dtype=int)
            s = np.array(cols[2], dtype=float)
            a["position_e"] = s[:, 0:3]
            a["velocity_e"] = s[:, 3:6]
            a["euler_rad"] = _euler_rows(np.ascontiguousarray(s[:, 6:10]))
            a["rotor_speed_rad_s"] = s[:, 13:]
            a["reference_e"] = np.array(cols[3], dtype=float)
            a["position_estimate_e"] = np.array(cols[4], dtype=float)
            a["euler_estimate_rad"] = np.array(cols[5], dtype=float)
            a["airborne"] = np.array(cols[6], dtype=bool)
            a["mission"] = np.array(cols[7], dtype=bool)
            a["pulses_us"] = np.array(cols[8], dtype=int)
        else:
            for k in ("time_s", "state", "airborne", "mission"):
                a[k] = np.zeros(0)
            for k in ("position_e", "velocity_e", "euler_rad", "reference_e",
                      "position_estimate_e", "euler_estimate_rad", "rotor_speed_rad_s",
                      "pulses_us"):
                a[k] = np.zeros((0, 3))
        self._cache = a
        self._n_cached = len(rows)
        return a

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        a = self._arrays()
        if name in a:
            return a[name]
        raise AttributeError(name)

    def to_dataframe(self):
        """One row per tick, columns with units in their names."""
        import pandas as pd

        a = self._arrays()
        d = {"time_s": a["time_s"], "state": [FlightState(s).name for s in a["state"]]}
        for i, c in enumerate("xyz"):
            d[f"{c}_m"] = a["position_e"][:, i]
            d[f"{c}_ref_m"] = a["reference_e"][:, i]
            d[f"{c}_est_m"] = a["position_estimate_e"][:, i]
        for i, c in enumerate(("roll", "pitch", "yaw")):
            d[f"{c}_rad"] = a["euler_rad"][:, i]
            d[f"{c}_est_rad"] = a["euler_estimate_rad"][:, i]
        d["airborne"] = a["airborne"]
        d["mission"] = a["mission"]
        return pd.DataFrame(d)


# --------------------------------------------------------------------------- harness


def paced_params(speed_factor: float | None) -> dict:
    """Parameters for a run at ``speed_factor`` K × real time with a ground station: the
    link-loss timeout ``FS_GCS_TIMEOUT`` is measured on the simulated clock, where the
    station's heartbeats (1 Hz on its wall clock) come every K s, so it is K × its default
    (capped at the parameter's maximum). Empty for K ≤ 1 or None."""
    if speed_factor is None or not speed_factor > 1.0:
        return {}
    from copterlab.onboard.params import DEFAULT_PARAMETERS

    spec = next(p for p in DEFAULT_PARAMETERS if p.name == "FS_GCS_TIMEOUT")
    return {"FS_GCS_TIMEOUT": min(float(spec.default) * float(speed_factor),
                                  float(spec.max_value))}



@dataclass(frozen=True)
class SitlSensors:
    """The simulated sensors of :class:`Sitl`.

    Attributes
    ----------
    imu_imperfections : MPU6050Imperfections, optional
        Chip errors (default: a chip drawn from the harness's ``seed`` within the
        datasheet tolerances, at ``imu_spread`` of the bands).
    imu_spread : float
        Fraction of the datasheet tolerance bands for the default chip draw (0.5).
    position_rate_hz, position_noise_m : float
        Position sensor rate [Hz] and 1-σ noise [m].
    vibration_m_s2 : float
        Rotor-vibration amplitude on the accelerometer at the hover speed [m/s²] (3 m/s²
        at the rotor frequency, 78 Hz in hover, plus 0.6 of it at twice that; 0: off).
    """

    imu_imperfections: MPU6050Imperfections | None = None
    imu_spread: float = 0.5
    position_rate_hz: float = 50.0
    position_noise_m: float = 0.02
    vibration_m_s2: float = 3.0


@dataclass(frozen=True)
class SitlBattery:
    """The battery of :class:`Sitl`: a voltage-only model or the energy model.

    Attributes
    ----------
    voltage_v, drain_v_per_s : float
        Voltage-only model (:class:`SimBattery`) [V], [V/s].
    energy : EnergyParameters or True, optional
        Fly on the energy model's battery instead (:class:`copterlab.sitl.battery.
        SimEnergyBattery`; True: the thesis pack).
    state_of_charge : float
        Its charge at the start (0..1).
    """

    voltage_v: float = 16.0
    drain_v_per_s: float = 0.0
    energy: object = None
    state_of_charge: float = 1.0


@dataclass(frozen=True)
class Pacing:
    """How :class:`Sitl` follows the wall clock.

    Attributes
    ----------
    realtime : bool
        Pace the simulation on the wall clock (at ``speed_factor``, default 1).
    speed_factor : float, optional
        Pace the simulation at K × real time (implies ``realtime``; (0, 1000]).
    lockstep : bool
        With pacing: keep simulated time at K × wall time within one control tick at
        every tick (docs/sitl.md, "Speed"): when the machine cannot keep up, the
        simulation slips (:attr:`Sitl.lockstep_slip_s`) instead of catching up in a burst.
    """

    realtime: bool = False
    speed_factor: float | None = None
    lockstep: bool = False


class Sitl:
    """The onboard flight controller in the loop with the simulator.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Nominal vehicle of the flight controller (default the thesis quadrotor).
    config : FlightControllerConfig, optional
        Flight-controller settings (default for ``vehicle``).
    plant_vehicle : Vehicle, optional
        The vehicle flown, if different from the nominal one (payload, other lag ...).
    seed : int
        Seed of every random source (IMU chip draw and noise, position noise).
    sensors : SitlSensors, optional
        IMU chip, position sensor and rotor vibration (default ``SitlSensors()``).
    battery : SitlBattery, optional
        Battery model (default ``SitlBattery()``: 16 V, no drain).
    mavlink_url : str, optional
        Telemetry link of the flight controller.
    pacing : Pacing, optional
        Wall-clock pacing (default ``Pacing()``: as fast as it can).
    params : dict, optional
        Parameter values set before the first tick (name → value).
    home : GeodeticPoint, optional
        Geodetic datum of the position sensor = where the vehicle starts (default
        :data:`copterlab.sitl.gnss.DEFAULT_HOME`).
    payload_kg : float
        Parcel carried by the plant (not known to the controller); a DO_GRIPPER release
        drops it (:meth:`Plant.set_payload_mass_kg`).
    """

    def __init__(self, vehicle=None, config: FlightControllerConfig | None = None, *,
                 plant_vehicle=None, seed: int = 0, sensors: SitlSensors | None = None,
                 battery: SitlBattery | None = None, mavlink_url: str | None = None,
                 pacing: Pacing | None = None, params: dict | None = None, home=None,
                 payload_kg: float = 0.0) -> None:
        from copterlab.flight.vehicle import thesis_vehicle

        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise CopterlabError(f"seed must be an integer >= 0, got {seed!r}")
        vehicle = thesis_vehicle() if vehicle is None else vehicle
        config = FlightControllerConfig(vehicle) if config is None else config
        sensors = SitlSensors() if sensors is None else sensors
        battery = SitlBattery() if battery is None else battery
        pacing = Pacing() if pacing is None else pacing
        self.vehicle = vehicle
        self.plant = Plant(plant_vehicle if plant_vehicle is not None else vehicle,
                           dt_s=PLANT_DT_S)
        rng = random_generator(seed)
        imu_imperfections = sensors.imu_imperfections
        if imu_imperfections is None:
            imu_imperfections = MPU6050Imperfections.sample(rng, spread=sensors.imu_spread)
        self.imu = SimMPU6050(imu_imperfections, seed=rng)
        self._imu_port = _FaultyImu(self.imu)
        self.bus = SimI2CBus()
        self.bus.attach(reg.DEFAULT_ADDRESS, self._imu_port)
        self.clock = SimClock(0.0, on_advance=self._advance)
        self.esc_outputs = RecordingEscOutputs(vehicle.n_rotors, keep_history=False)
        self.position_sensor = SimPositionSensor(sensors.position_rate_hz,
                                                 sensors.position_noise_m, rng)
        self._samplers: list = [self.position_sensor]
        self.battery = SimBattery(battery.voltage_v, battery.drain_v_per_s)
        if battery.energy is not None:  # the energy model of copterlab mission
            from copterlab.sitl.battery import SimEnergyBattery, thesis_energy_parameters

            e = thesis_energy_parameters(vehicle) if battery.energy is True else \
                battery.energy
            self.battery = SimEnergyBattery(e, self.plant, battery.state_of_charge)
        speed_factor = pacing.speed_factor
        if speed_factor is not None:
            k = speed_factor
            if isinstance(k, bool) or not isinstance(k, int | float) or not (
                    math.isfinite(k) and 0.0 < k <= MAX_SPEED_FACTOR):
                raise CopterlabError(f"speed factor must be a number in (0, "
                                     f"{MAX_SPEED_FACTOR:g}], got {speed_factor!r}")
        self.realtime = bool(pacing.realtime) or speed_factor is not None
        self.speed_factor = float(speed_factor) if speed_factor is not None else 1.0
        """Simulated seconds per wall-clock second while paced (``realtime``)."""
        self.lockstep = bool(pacing.lockstep)
        self.lockstep_slip_s = 0.0
        """Simulated time by which lockstep pacing let the simulation fall behind K × the
        wall clock, in total [s] (0 while the machine keeps up)."""
        self.n_lockstep_slips = 0
        self.events: list[SitlEvent] = []
        self._schedule: list[tuple[float, str, Callable[[], None]]] = []
        self._disturbance_until: float | None = None
        from copterlab.sitl.gnss import DEFAULT_HOME

        self.home = DEFAULT_HOME if home is None else home
        self.fc = FlightController(self.bus, self.clock, self.esc_outputs,
                                   self.position_sensor, self.battery, config,
                                   mavlink_url=mavlink_url, geo_datum=self.home)
        if payload_kg:
            self.plant.set_payload_mass_kg(payload_kg)
        self.fc.on_gripper = self._gripper
        self.motors = SimEscMotors(self.esc_outputs, self.fc.propulsion, self.battery)
        self._k_plant = 0
        self.imu.set_truth(self.plant.specific_force_b, self.plant.omega_b, time_s=0.0)
        self.record = SitlRecord()
        self._fc_events_seen = 0
        self._wall0: float | None = None
        self.max_tilt_rad = 0.0
        self.diverged = False
        self.vibration_m_s2 = float(sensors.vibration_m_s2)
        self._rotor_phase = 0.0
        self._phase = np.zeros(1)  # the rotor phase, as the compiled loop keeps it
        self._coef_cache = np.full(13, math.nan)  # chip filter coefficients of the last dt
        self._truth_buf = np.zeros(12)  # last truth given to the chip (body, sensor frame)
        self._w_hover = self.plant.vehicle.hover_rotor_speed_rad_s
        for name, value in (params or {}).items():
            self.fc.params.set(name, value)

    # ----------------------------------------------------------------- time
    def add_step_sampler(self, sampler) -> None:
        """Feed ``sampler.sample(t, state)`` the plant state after every plant step at which
        it is due (a simulated sensor such as the position sensor: it checks its own
        rate). With a ``next_sample_s`` attribute (the time of its next sample [s], due
        once t + 1e-9 reaches it) the compiled loop runs until then and calls it only
        from then on; without one it is called after every step (one compiled step per
        call). Samplers are called in the order they were added, the position sensor
        first (their random draws keep that order)."""
        if not callable(getattr(sampler, "sample", None)):
            raise CopterlabError("a step sampler needs a sample(t, state) method")
        self._samplers.append(sampler)

    @property
    def time_s(self) -> float:
        """Simulation time [s]."""
        return self.clock.now_s()

    def _advance(self, t_from: float, t_to: float) -> None:
        """Integrate the world over the clock's move from ``t_from`` to ``t_to`` [s]: every
        plant step k with k·dt ≤ t_to, each followed by the sensors.

        The steps run in the compiled :func:`_nb_world_steps` (plant, vibration, chip
        filter) whenever the chip is sampling and the battery voltage is constant; it
        hands back to Python for what needs it (a position fix, a touchdown, a new block
        of chip noise). Otherwise (chip asleep or resetting, a draining battery) the steps
        run one by one in :meth:`_python_step`. Both give the same numbers.
        """
        plant = self.plant
        dt = plant.dt_s
        k_end = self._k_plant
        while (k_end + 1) * dt <= t_to + 1e-9:
            k_end += 1
        while self._k_plant < k_end:
            ck = self.imu.chip_kernel()
            if ck is None:
                self._python_step()
                continue
            self.battery.time_s = (self._k_plant + 1) * dt
            k_stop = self._k_plant + self._steps_at_constant_voltage(k_end - self._k_plant, dt)
            cmd = self.motors.rotor_commands_rad_s()
            nxt = min(getattr(x, "next_sample_s", -math.inf) for x in self._samplers)
            vibration = (self.vibration_m_s2 if self.vibration_m_s2 > 0.0 else 0.0,
                         self._w_hover, self._phase)  # the fields of _Vibration
            chip = (tuple(ck.arrays),) + tuple(ck)[1:]  # ChipKernel, plain tuples
            k, flags, noise_i, t_chip = _nb_world_steps(
                self._k_plant, k_stop, plant.s, cmd, plant.kernel_arrays(), vibration, chip,
                self._coef_cache, nxt, self._truth_buf)
            done = k - self._k_plant
            if done:
                self._k_plant = k
                t = k * dt
                self.battery.time_s = t
                tb = self._truth_buf.tolist()
                self.imu.kernel_done(t_chip, noise_i, tb[0:6], tb[6:12])
                self._rotor_phase = float(self._phase[0])
                td = plant.steps_done(done)
                if flags & _DIVERGED:
                    self.diverged = True
                if flags & _STOP_FIX:
                    for sampler in self._samplers:
                        sampler.sample(t, plant.s)
                if td is not None:
                    self._log_touchdown(t, td)
            if flags & _STOP_NOISE:
                self.imu.refill_noise()
        if self.realtime:
            self._pace(t_from, t_to)

    def _steps_at_constant_voltage(self, n_max: int, dt: float) -> int:
        """How many of the next ``n_max`` plant steps (from the one whose time the
        battery was just given) may hold the rotor commands: all while the battery says
        ``voltage_constant``; up to its ``voltage_constant_until_s`` [s] (a model that
        updates its voltage at intervals: the steps strictly before that time); else 1."""
        b = self.battery
        until = getattr(b, "voltage_constant_until_s", None)
        if until is None:
            until = math.inf if getattr(b, "voltage_constant", False) else -math.inf
        if until == math.inf:
            return n_max
        k0 = self._k_plant
        n = 1
        while n < n_max and (k0 + n + 1) * dt < until:
            n += 1
        return n

    def _python_step(self) -> None:
        """One plant step and its sensors, in Python (the reference of the compiled
        path)."""
        plant = self.plant
        dt = plant.dt_s
        self._k_plant += 1
        t = self._k_plant * dt
        self.battery.time_s = t
        td = plant.step(self.motors.rotor_commands_rad_s())
        f, w = plant.specific_force_b, plant.omega_b
        isfinite = math.isfinite
        if not (isfinite(f[0]) and isfinite(f[1]) and isfinite(f[2])
                and isfinite(w[0]) and isfinite(w[1]) and isfinite(w[2])):
            self.diverged = True
            f, w = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        elif self.vibration_m_s2 > 0.0:
            f = self._vibrate(f, dt)
        self._phase[0] = self._rotor_phase
        self.imu.set_truth(f, w, time_s=t)
        for sampler in self._samplers:
            sampler.sample(t, plant.s)
        if td is not None:
            self._log_touchdown(t, td)

    def _log_touchdown(self, t: float, td) -> None:
        hard = td.vertical_speed_m_s < -2.0 or td.tilt_rad > math.radians(30.0)
        self.log(t, (f"{'crash' if hard else 'touchdown'}: vz "
                     f"{td.vertical_speed_m_s:.2f} m/s, vh "
                     f"{td.horizontal_speed_m_s:.2f} m/s, tilt "
                     f"{math.degrees(td.tilt_rad):.0f} deg"))

    def _pace(self, t_from: float, t_to: float) -> None:
        """Hold simulated time ``t_to`` until wall time wall0 + t_to / K (K the speed
        factor). Behind schedule, free pacing runs on without sleeping until it has
        caught up (the average rate stays K); lockstep pacing instead moves wall0 by the
        delay once it exceeds this advance's own length, so that simulated and wall time
        stay within one tick of t = K·(wall − wall0)."""
        k = self.speed_factor
        now = time.monotonic()
        if self._wall0 is None:
            self._wall0 = now - t_from / k
        wait = self._wall0 + t_to / k - now
        if wait > 0:
            time.sleep(wait)
        elif self.lockstep and -wait > (t_to - t_from) / k:
            self._wall0 -= wait
            self.lockstep_slip_s += -wait * k
            self.n_lockstep_slips += 1

    def _vibrate(self, f, dt):
        """Rotor vibration on the accelerometer: imbalance at the rotor frequency (along
        body x and z) and blade passing at twice it (along y and z), amplitudes
        ``vibration_m_s2`` and 0.6 of it at the hover speed, scaling with ω² (imbalance
        force ∝ ω²)."""
        rotor = self.plant.s[13:].tolist()  # plain arithmetic: numpy's mean is slow here
        w = sum(rotor) / len(rotor)
        if w <= 0.0:
            return f
        self._rotor_phase = (self._rotor_phase + w * dt) % (2.0 * math.pi)
        ph = self._rotor_phase
        a1 = self.vibration_m_s2 * (w / self._w_hover) ** 2
        a2 = 0.6 * a1
        s1, c1 = math.sin(ph), math.cos(ph)
        s2 = math.sin(2.0 * ph + 0.7)
        return (f[0] + a1 * s1, f[1] + a2 * s2, f[2] + a1 * c1 + a2 * s2)

    # ----------------------------------------------------------------- running
    def log(self, time_s: float, text: str) -> None:
        """Add a harness event."""
        self.events.append(SitlEvent(float(time_s), text))

    def step(self) -> None:
        """One control tick of the flight controller (the plant follows on the clock)."""
        t_now = self.clock.now_s()
        while self._schedule and self._schedule[0][0] <= t_now + 1e-9:
            _, what, fn = self._schedule.pop(0)
            self.log(t_now, what)
            fn()
        if self._disturbance_until is not None and t_now >= self._disturbance_until:
            self.plant.set_disturbance()
            self._disturbance_until = None
            self.log(t_now, "disturbance removed")
        self.fc.step()
        fc = self.fc
        for ev in fc.events[self._fc_events_seen:]:
            self.events.append(SitlEvent(ev.time_s, ev.text))
        self._fc_events_seen = len(fc.events)
        self._record()

    def _record(self) -> None:
        fc = self.fc
        plant = self.plant
        st = fc.machine.state
        e = fc.estimate
        self.record.append((
            self.clock.now_s(), int(st), plant.s.tolist(),
            fc.reference_e.tolist() if fc.controller_active else _NAN3,
            fc.nav.x[:, 0].tolist(),
            (e.roll_rad, e.pitch_rad, e.yaw_rad) if e is not None else _NAN3,
            not plant.on_ground,
            st is FlightState.FLYING and fc.mission_started_s is not None
            and not fc.mission_complete,
            fc.pulses_us))
        tilt = plant.tilt_rad
        if tilt > self.max_tilt_rad:
            self.max_tilt_rad = tilt

    def run_for(self, duration_s: float, progress: Callable[[float], None] | None = None
                ) -> None:
        """Run ticks for ``duration_s`` [s] of simulated time."""
        t_end = self.clock.now_s() + duration_s
        k = 0
        while self.clock.now_s() < t_end - 1e-9:
            self.step()
            k += 1
            if progress is not None and k % 250 == 0:
                progress(self.clock.now_s())

    def run_until(self, predicate: Callable[[Sitl], bool], timeout_s: float) -> bool:
        """Run ticks until ``predicate(self)`` is true (returns True) or ``timeout_s`` of
        simulated time passed (returns False)."""
        t_end = self.clock.now_s() + timeout_s
        while self.clock.now_s() < t_end:
            if predicate(self):
                return True
            self.step()
        return predicate(self)

    def close(self) -> None:
        """Close the flight controller's telemetry link."""
        self.fc.close()

    def _gripper(self, time_s: float, grab: bool) -> None:
        """DO_GRIPPER: a release drops the parcel's mass from the plant (a grab in the
        air picks nothing up)."""
        if not grab and getattr(self.plant, "payload_kg", 0.0) > 0.0:
            self.log(time_s, f"payload {self.plant.payload_kg:g} kg released")
            self.plant.set_payload_mass_kg(0.0)

    # ----------------------------------------------------------------- faults
    def at(self, time_s: float, what: str, fn: Callable[[], None]) -> None:
        """Schedule ``fn`` at simulated ``time_s`` [s] (logged as ``what``)."""
        self._schedule.append((float(time_s), what, fn))
        self._schedule.sort(key=lambda e: e[0])

    def inject_imu_bus_error(self, kind: str = "nack") -> None:
        """Every IMU data read fails on the bus (until :meth:`clear_imu_faults`)."""
        self.log(self.time_s, f"fault: IMU bus {kind}")
        self.bus.inject_fault(kind, address=reg.DEFAULT_ADDRESS, count=None)

    def inject_imu_stuck(self) -> None:
        """The IMU's data registers stick at the positive rail (implausible data)."""
        self.log(self.time_s, "fault: IMU stuck at full scale")
        self._imu_port.stuck = True

    def inject_imu_reset(self) -> None:
        """Brown-out: the IMU resets to its power-on state (asleep, reads zeros)."""
        self.log(self.time_s, "fault: IMU reset (brown-out)")
        self.imu.write(reg.PWR_MGMT_1, bytes([reg.DEVICE_RESET]))

    def clear_imu_faults(self) -> None:
        self.bus.clear_faults()
        self._imu_port.stuck = False

    def set_battery_voltage(self, voltage_v: float | None) -> None:
        """Force the battery voltage [V] (None: back to the model)."""
        self.log(self.time_s, f"fault: battery at {voltage_v} V")
        self.battery.override_v = None if voltage_v is None else float(voltage_v)

    def disturb(self, torque_b=(0.0, 0.0, 0.0), force_e=(0.0, 0.0, 0.0),
                duration_s: float = 0.1) -> None:
        """Apply an external torque (body) [N·m] and force (Earth) [N] for ``duration_s``."""
        self.log(self.time_s, f"fault: disturbance torque {tuple(torque_b)} N.m, force "
                              f"{tuple(force_e)} N for {duration_s} s")
        self.plant.set_disturbance(force_e, torque_b)
        self._disturbance_until = self.time_s + float(duration_s)

    def fail_rotor(self, index: int) -> None:
        """Rotor ``index`` stops."""
        self.log(self.time_s, f"fault: rotor {index + 1} failed")
        self.plant.fail_rotor(index)

    def emergency_stop(self) -> None:
        """The operator's emergency-stop switch."""
        self.log(self.time_s, "operator emergency stop")
        self.fc.machine.emergency_stop(self.time_s, reason="operator emergency stop")

    # ----------------------------------------------------------------- metrics
    def attitude_rms_error_deg(self, mask=None) -> tuple[float | None, float | None]:
        """RMS of the estimated minus true roll and pitch [°] over the airborne ticks
        (or ``mask``); ``(None, None)`` when there is no such tick (nothing to measure:
        never 0, which would read as a perfect estimate)."""
        r = self.record
        if not len(r):
            return (None, None)
        est = r.euler_estimate_rad
        true = r.euler_rad
        m = r.airborne if mask is None else np.asarray(mask, bool)
        m = m & np.all(np.isfinite(est), axis=1)
        if not m.any():
            return (None, None)
        err = np.degrees(est[m, :2] - true[m, :2])
        return (float(np.sqrt(np.mean(err[:, 0] ** 2))),
                float(np.sqrt(np.mean(err[:, 1] ** 2))))

    def max_abs_error_m(self, mask=None) -> tuple[float | None, float | None, float | None]:
        """Largest |reference − true position| per axis [m] over the mission ticks (or
        ``mask``); ``(None, None, None)`` when there is no such tick."""
        r = self.record
        if not len(r):
            return (None, None, None)
        ref = r.reference_e
        pos = r.position_e
        m = r.mission if mask is None else np.asarray(mask, bool)
        m = m & np.all(np.isfinite(ref), axis=1)
        if not m.any():
            return (None, None, None)
        e = np.max(np.abs(ref[m] - pos[m]), axis=0)
        return (float(e[0]), float(e[1]), float(e[2]))

    def states_seen(self) -> list[FlightState]:
        """Flight states in the order they were entered (consecutive repeats removed)."""
        out: list[FlightState] = []
        for s in self.record.state:
            if not out or out[-1] != s:
                out.append(FlightState(s))
        return out
