"""The onboard flight controller: the code that would run on the vehicle.

One :meth:`FlightController.step` per control tick does, in this order (docs/sitl.md):

1. wait for the tick on the :class:`~copterlab.onboard.hal.Clock` (fixed rate, guarded dt,
   :class:`~copterlab.onboard.loop.FixedRateLoop`);
2. poll the ground-station link (MAVLink 2, optional);
3. read the MPU6050 over I2C (a bus error or an implausible sample is counted, never
   raised); at start-up collect the calibration samples at rest (appendix H: 2000), then
   apply the calibration and update the attitude estimator (complementary filter by
   default, EKF optional);
4. navigation: a Kalman filter per Earth axis (position, velocity, accelerometer bias)
   driven by the accelerometer rotated with the *estimated* attitude and corrected by the
   position sensor;
5. the flight-mode state machine with its failsafes (:mod:`copterlab.onboard.modes`);
6. the reference of the current mode (take-off climb, mission, hold, return, landing);
7. the flight controller cascade and mixer of :mod:`copterlab.flight` (position loop at a
   divider of the tick rate, attitude loop and priority allocation every tick) on the
   estimates, never the true state; rotor speeds are not measured on the thesis build, so
   the rotor-speed feedback of the default controller uses a model of the rotors driven by
   the pulses actually sent;
8. rotor speed → ESC throttle (steady-state propulsion chain, measured battery voltage) →
   pulse through the arming sequence (:mod:`copterlab.onboard.esc`, never full throttle at
   power-up);
9. telemetry.

Only the :mod:`~copterlab.onboard.hal` interfaces and the two small sensor interfaces of
this module (:class:`PositionSensor`, :class:`BatteryMonitor`) reach the outside; nothing
here imports the simulator's plant.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.flight import controllers as fc
from copterlab.flight.controllers import DefaultGains
from copterlab.flight.trajectory import PiecewisePolynomial, nb_sample_trajectory, waypoints
from copterlab.numbers import is_integer
from copterlab.onboard.calibration import (
    CalibrationError,
    ImuCalibration,
    calibrate_at_rest,
)
from copterlab.onboard.esc import EscArming, SpeedToThrottle, pulse_to_command
from copterlab.onboard.estimators import AttitudeEKF, ComplementaryFilter
from copterlab.onboard.geodesy import GeodeticPoint
from copterlab.onboard.hal import BusError, Clock, EscOutputs, I2CBus, ImuSample
from copterlab.onboard.loop import FixedRateLoop
from copterlab.onboard.mission import (
    CMD_NAV_TAKEOFF,
    MissionExecutor,
    MissionItem,
    MissionProtocol,
    MissionStore,
    check_item,
)
from copterlab.onboard.modes import (
    CommandResult,
    CommandStatus,
    Event,
    FlightModeMachine,
    FlightState,
    ModeInputs,
    MotorMode,
    imu_sample_plausible,
)
from copterlab.onboard.mpu6050 import MPU6050, MPU6050Error
from copterlab.onboard.params import DEFAULT_PARAMETERS, ParameterStore
from copterlab.physics import esc as _esc_model
from copterlab.physics import motor as _motor_model
from copterlab.physics import powertrain as _powertrain
from copterlab.physics import propeller as _propeller_model
from copterlab.physics.constants import AIR_DENSITY_0C
from copterlab.physics.rotation import nb_quat_integrate, nb_quat_to_matrix

__all__ = [
    "BatteryMonitor",
    "BatteryReading",
    "FlightController",
    "FlightControllerConfig",
    "FlightControllerError",
    "PositionFix",
    "PositionSensor",
    "PropulsionModel",
    "gains_from_params",
    "onboard_parameter_store",
]


IMU_INIT_RETRY_S = 1.0
"""Interval between attempts to initialise an absent or failed MPU6050 [s]."""


class FlightControllerError(CopterlabError):
    """The flight controller was configured inconsistently."""


# --------------------------------------------------------------------------- interfaces


@dataclass(frozen=True, slots=True)
class PositionFix:
    """One position measurement (GPS, RTK, motion capture ...).

    Attributes
    ----------
    time_s : float
        Time of validity [s] (the controller's clock).
    position_e : 3 floats
        Position [m], Earth frame, z up, relative to the navigation origin.
    """

    time_s: float
    position_e: tuple[float, float, float]


@runtime_checkable
class PositionSensor(Protocol):
    """A source of position fixes."""

    def read(self) -> PositionFix | None:
        """The newest fix not yet returned, or None if there is none."""
        ...


@dataclass(frozen=True, slots=True)
class BatteryReading:
    """Battery measurement.

    Attributes
    ----------
    voltage_v : float
        Terminal voltage [V] (NaN if unknown).
    current_a : float
        Current [A] (NaN: the thesis build has no current sensor, the ESC's CURR pin is
        unused).
    fraction : float
        Remaining charge 0..1 (NaN if unknown).
    """

    voltage_v: float
    current_a: float = math.nan
    fraction: float = math.nan


@runtime_checkable
class BatteryMonitor(Protocol):
    """A battery voltage (and optionally current/charge) monitor."""

    def read(self) -> BatteryReading:
        """The present reading."""
        ...


# --------------------------------------------------------------------------- propulsion

# The physics functions compiled as they are (one model, one place), for the per-tick maps.
_nb_torque = numba.njit(cache=True)(_propeller_model.torque)
_nb_motor_current = numba.njit(cache=True)(_motor_model.motor_current)
_nb_motor_voltage = numba.njit(cache=True)(_motor_model.motor_voltage)
_nb_esc_input_voltage = numba.njit(cache=True)(_esc_model.esc_input_voltage)
_nb_throttle = numba.njit(cache=True)(_esc_model.throttle)
_nb_full_throttle_speed = numba.njit(cache=True)(_powertrain.full_throttle_speed)


@numba.njit(cache=True)
def nb_throttles(speed_rad_s, battery_voltage_v, c_m, rho, d, k_e, i0, r_m, r_e, out):
    """σ per rotor [-] for the speeds ``speed_rad_s`` (n,) [rad/s] (eqs 3.5, 3.12, 3.13, 3.14,
    K_T = K_E); 0 at ω ≤ 0, not clipped above 1. Into ``out`` (n,)."""
    for i in range(speed_rad_s.shape[0]):
        w = speed_rad_s[i]
        if not w > 0.0:
            out[i] = 0.0
            continue
        m = _nb_torque(c_m, rho, w, d)
        current = _nb_motor_current(m, k_e, i0)
        u_m = _nb_motor_voltage(w, current, k_e, r_m)
        out[i] = _nb_throttle(_nb_esc_input_voltage(u_m, current, r_e), battery_voltage_v)


@numba.njit(cache=True)
def nb_speeds(throttle, battery_voltage_v, c_m, rho, d, k_e, i0, r_m, r_e, out):
    """Steady rotor speed [rad/s] per rotor at the throttles ``throttle`` (n,) [-]: the
    full-throttle speed at the voltage σ·U_b (the inverse of :func:`nb_throttles`)."""
    for i in range(throttle.shape[0]):
        sg = throttle[i]
        if not sg > 0.0:
            out[i] = 0.0
        else:
            out[i] = _nb_full_throttle_speed(sg * battery_voltage_v, c_m, rho, d, k_e, k_e,
                                             i0, r_m, r_e)


@dataclass(frozen=True)
class PropulsionModel:
    """Steady-state ESC-motor-propeller chain: rotor speed ↔ ESC throttle σ (eqs 3.5,
    3.12, 3.13, 3.14), wrapping :class:`copterlab.onboard.esc.SpeedToThrottle` and its exact
    inverse :func:`copterlab.physics.powertrain.full_throttle_speed` at the voltage σ·U_b
    (the speed that the chain holds when the ESC passes σ of the battery voltage).
    """

    chain: SpeedToThrottle

    @classmethod
    def thesis_build(cls, vehicle) -> PropulsionModel:
        """The build of the thesis (spec/onboard.md): XING CAMO X2306 1700 KV motors
        (I_m0 = 1 A, R_m = 0.076 Ω, catalog motor 37), T-Motor F45A ESC (R_e = 0.01 Ω),
        6-inch propellers (catalog propeller 20, D = 0.1524 m) whose torque coefficient
        C_M is taken from the vehicle's c_M (eq 4.23) so that the propeller torque of the
        chain matches the plant: C_M = c_M·(2π)²/(ρ·D⁵), ρ at 0 °C as in the thesis."""
        d = 0.1524
        rho = AIR_DENSITY_0C
        c_m = vehicle.torque_coefficient_nm_s2 * (2.0 * math.pi) ** 2 / (rho * d**5)
        k_e = 1.0 / (1700.0 * 2.0 * math.pi / 60.0)
        return cls(SpeedToThrottle(torque_coeff=c_m, air_density_kg_m3=rho, diameter_m=d,
                                   back_emf_constant_v_s_rad=k_e, no_load_current_a=1.0,
                                   motor_resistance_ohm=0.0764, esc_resistance_ohm=0.01))

    @classmethod
    def from_energy(cls, energy) -> PropulsionModel:
        """The chain of a build's :class:`~copterlab.mission.energy.EnergyParameters`
        (constant C_M; a measured propeller table is represented by its hover value)."""
        return cls(SpeedToThrottle(
            torque_coeff=energy.torque_coeff, air_density_kg_m3=energy.air_density_kg_m3,
            diameter_m=energy.diameter_m,
            back_emf_constant_v_s_rad=energy.back_emf_constant_v_s_rad,
            no_load_current_a=energy.no_load_current_a,
            motor_resistance_ohm=energy.motor_resistance_ohm,
            esc_resistance_ohm=energy.esc_resistance_ohm))

    def throttle(self, speed_rad_s: float, battery_voltage_v: float) -> float:
        """σ [-] that holds ``speed_rad_s`` [rad/s] at ``battery_voltage_v`` [V]."""
        return self.chain.throttle(speed_rad_s, battery_voltage_v)

    def speed(self, throttle: float, battery_voltage_v: float) -> float:
        """Steady rotor speed [rad/s] at throttle σ [-] and ``battery_voltage_v`` [V]."""
        out = np.zeros(1)
        self.speeds(np.array([float(throttle)]), battery_voltage_v, out)
        return float(out[0])

    @property
    def constants(self) -> tuple:
        """(C_M, ρ, D, K_E, I_m0, R_m, R_e) for the njit kernels."""
        c = self.chain
        return (c.torque_coeff, c.air_density_kg_m3, c.diameter_m,
                c.back_emf_constant_v_s_rad, c.no_load_current_a, c.motor_resistance_ohm,
                c.esc_resistance_ohm)

    def throttles(self, speed_rad_s: np.ndarray, battery_voltage_v: float,
                  out: np.ndarray) -> np.ndarray:
        """σ [-] per rotor for speeds (n,) [rad/s], into ``out``."""
        nb_throttles(speed_rad_s, float(battery_voltage_v), *self.constants, out)
        return out

    def speeds(self, throttle: np.ndarray, battery_voltage_v: float,
               out: np.ndarray) -> np.ndarray:
        """Steady speeds [rad/s] per rotor for throttles (n,) [-], into ``out``."""
        nb_speeds(throttle, float(battery_voltage_v), *self.constants, out)
        return out


# --------------------------------------------------------------------------- parameters

_GAIN_PARAMS = ("POS_XY_P", "POS_XY_I", "POS_XY_D", "POS_Z_P", "POS_Z_I", "POS_Z_D",
                "ATT_RLL_P", "ATT_RLL_D", "ATT_PIT_P", "ATT_PIT_D", "ATT_YAW_P", "ATT_YAW_D")


def _gain_values(gains: DefaultGains, vehicle) -> dict[str, float]:
    jx, jy, jz = vehicle.inertia_kg_m2
    return {
        "POS_XY_P": gains.kp_pos[0], "POS_XY_I": gains.ki_pos[0], "POS_XY_D": gains.kd_pos[0],
        "POS_Z_P": gains.kp_pos[2], "POS_Z_I": gains.ki_pos[2], "POS_Z_D": gains.kd_pos[2],
        "ATT_RLL_P": gains.kp_att[0] * jx, "ATT_RLL_D": gains.kd_att[0] * jx,
        "ATT_PIT_P": gains.kp_att[1] * jy, "ATT_PIT_D": gains.kd_att[1] * jy,
        "ATT_YAW_P": gains.kp_att[2] * jz, "ATT_YAW_D": gains.kd_att[2] * jz,
    }


def onboard_parameter_store(vehicle, gains: DefaultGains) -> ParameterStore:
    """The onboard parameter set (:data:`copterlab.onboard.params.DEFAULT_PARAMETERS`,
    same names, units, ranges and order) with the gain defaults of the controller that
    flies the real plant.

    The stored gains keep their documented units: position gains per axis [1/s², 1/s³,
    1/s]; attitude gains as torque per error, k_p,φ = J_xx·k_p [N·m/rad], k_d,φ = J_xx·k_d
    [N·m·s/rad] (Table 26's units). Table 26's own values are the defaults of the generic
    store; with the real 90 ms rotor lag they diverge (spec/flight.md), so the vehicle
    starts with :class:`~copterlab.flight.controllers.DefaultGains` converted to these units.
    """
    values = _gain_values(gains, vehicle)
    specs = []
    for s in DEFAULT_PARAMETERS:
        if s.name in values:
            v = float(values[s.name])
            if not s.min_value <= v <= s.max_value:
                raise FlightControllerError(f"gain {s.name} = {v:g} {s.unit} outside the "
                                            f"parameter range [{s.min_value:g}, "
                                            f"{s.max_value:g}]")
            s = dataclasses.replace(s, default=v)
        specs.append(s)
    return ParameterStore(specs)


def gains_from_params(params: ParameterStore, vehicle, base: DefaultGains) -> DefaultGains:
    """The :class:`DefaultGains` the parameters describe (inverse of the conversion in
    :func:`onboard_parameter_store`); fields without a parameter come from ``base``."""
    jx, jy, jz = vehicle.inertia_kg_m2
    g = params.get_float
    return dataclasses.replace(
        base,
        kp_pos=(g("POS_XY_P"), g("POS_XY_P"), g("POS_Z_P")),
        ki_pos=(g("POS_XY_I"), g("POS_XY_I"), g("POS_Z_I")),
        kd_pos=(g("POS_XY_D"), g("POS_XY_D"), g("POS_Z_D")),
        kp_att=(g("ATT_RLL_P") / jx, g("ATT_PIT_P") / jy, g("ATT_YAW_P") / jz),
        kd_att=(g("ATT_RLL_D") / jx, g("ATT_PIT_D") / jy, g("ATT_YAW_D") / jz),
    )


# --------------------------------------------------------------------------- configuration


def _onboard_gains() -> DefaultGains:
    # No hover-thrust (mass) adaptation onboard: it differentiates the velocity, which the
    # navigation filter estimates with noise; the integral term carries the hover thrust.
    return DefaultGains(mass_estimator_time_constant_s=0.0)


@dataclass(frozen=True)
class FlightControllerConfig:
    """Settings of :class:`FlightController` (fixed at build time; tunable gains, limits
    and failsafe thresholds are parameters).

    Attributes
    ----------
    vehicle : Vehicle
        Nominal vehicle the controller is built for (mass, inertia, mixer, speed limits).
    gains : DefaultGains
        Start gains (become the parameter defaults) and the fixed controller settings.
    loop_rate_hz : float
        Control tick rate [Hz]: IMU read, estimator and attitude loop (250-500 Hz).
    position_divider : int
        Position loop every this many ticks (250 Hz / 2 = 125 Hz).
    gyro_range_dps, accel_range_g, dlpf_hz : int
        MPU6050 configuration (±2000 °/s so that a tumble or a hit is still measured
        and the tilt failsafe sees it, ±8 g, 42 Hz DLPF).
    calibration_samples : int
        Samples averaged at rest for the gyro bias and accelerometer offset (appendix H:
        2000), one per tick, with the vehicle standing level.
    estimator : {"complementary", "ekf"}
        Attitude estimator. The complementary filter is the default; the EKF (with its
        tilt-only gain, no heading correction and no z-bias learning without a heading
        aid) matches it on the SITL square: yaw at the end 0.02° against 0.03°, tracking
        within 3 mm (docs/sitl.md).
    accel_compensation : bool
        Subtract the navigation filter's acceleration, rotated into the body frame, from
        the accelerometer before the attitude update, so that the estimator sees gravity
        only (without it, the thrust-only specific force of a drag-free multirotor pulls
        the tilt estimate towards level in every acceleration).
    position_noise_m : float
        1-σ noise the navigation filter assumes for a position fix [m].
    accel_noise_density_m_s2_rthz : float
        Process noise: white acceleration error density [m/s²/√Hz]. Small, because the
        accelerometer is good (400 µg/√Hz) and its bias is a state: a large value makes
        the velocity follow the position noise, and the position loop's D term turns
        that into tilt commands (0.3 gives ±3° of attitude noise with 2 cm fixes).
    accel_bias_walk_m_s3_rthz : float
        Random walk of the accelerometer bias states [m/s³/√Hz].
    takeoff_speed_m_s, return_speed_m_s : float
        Peak climb speed of the take-off, peak speed of a return [m/s].
    landing_accel_m_s2 : float
        Vertical acceleration with which the landing reaches ``LAND_SPEED`` [m/s²].
    landed_altitude_m, landed_speed_m_s, landed_time_s : float
        Landing detector: estimated height above home below this, speed below this and
        thrust command below half the weight (or motors idle), for this long.
    system_id : int
        MAVLink system id.
    """

    vehicle: object
    gains: DefaultGains = field(default_factory=_onboard_gains)
    loop_rate_hz: float = 250.0
    position_divider: int = 2
    gyro_range_dps: int = 2000
    accel_range_g: int = 8
    dlpf_hz: int = 42
    calibration_samples: int = 2000
    estimator: str = "complementary"
    accel_compensation: bool = True
    position_noise_m: float = 0.02
    accel_noise_density_m_s2_rthz: float = 0.02
    accel_bias_walk_m_s3_rthz: float = 0.005
    landing_accel_m_s2: float = 1.0
    takeoff_speed_m_s: float = 2.0
    return_speed_m_s: float = 3.0
    landed_altitude_m: float = 0.25
    landed_speed_m_s: float = 0.3
    landed_time_s: float = 0.5
    system_id: int = 1

    def __post_init__(self) -> None:
        if self.estimator not in ("ekf", "complementary"):
            raise FlightControllerError(f"estimator must be 'ekf' or 'complementary', got "
                                        f"{self.estimator!r}")
        if not (math.isfinite(self.loop_rate_hz) and 50.0 <= self.loop_rate_hz <= 1000.0):
            raise FlightControllerError(f"loop_rate_hz must be in [50, 1000] Hz, got "
                                        f"{self.loop_rate_hz!r}")
        if not (is_integer(self.position_divider) and self.position_divider >= 1):
            raise FlightControllerError("position_divider must be an integer >= 1")
        if self.calibration_samples < 10:
            raise FlightControllerError("calibration_samples must be >= 10")


# --------------------------------------------------------------------------- navigation


@numba.njit(cache=True)
def _nav_predict(x, P, acc_e, dt, qa, qb):
    """Per-axis Kalman prediction, x (3 axes, 3) = position, velocity, accelerometer bias;
    P (3, 3, 3); the measured acceleration acc_e (3,) minus the bias drives the velocity."""
    dt2 = dt * dt
    for a in range(3):
        u = acc_e[a] - x[a, 2]
        x[a, 0] += x[a, 1] * dt + 0.5 * u * dt2
        x[a, 1] += u * dt
        # P ← F P Fᵀ + Q, F = [[1, dt, −dt²/2], [0, 1, −dt], [0, 0, 1]]
        F = np.array([[1.0, dt, -0.5 * dt2], [0.0, 1.0, -dt], [0.0, 0.0, 1.0]])
        Pa = P[a]
        T = F @ Pa @ F.T
        T[0, 0] += qa * dt2 * dt / 3.0
        T[0, 1] += qa * dt2 / 2.0
        T[1, 0] += qa * dt2 / 2.0
        T[1, 1] += qa * dt
        T[2, 2] += qb * dt
        P[a] = T


@numba.njit(cache=True)
def _nav_update(x, P, z, r):
    """Per-axis position update, z (3,) [m], variance r [m²]."""
    for a in range(3):
        Pa = P[a]
        s = Pa[0, 0] + r
        k0 = Pa[0, 0] / s
        k1 = Pa[1, 0] / s
        k2 = Pa[2, 0] / s
        y = z[a] - x[a, 0]
        x[a, 0] += k0 * y
        x[a, 1] += k1 * y
        x[a, 2] += k2 * y
        K = np.array([k0, k1, k2])
        row0 = Pa[0].copy()
        for i in range(3):
            for j in range(3):
                Pa[i, j] -= K[i] * row0[j]
        P[a] = 0.5 * (Pa + Pa.T)


@numba.njit(cache=True)
def _nb_gravity_only(q, w, dt, fx, fy, fz, nav_x, g, out):
    """The accelerometer sample f with the navigation filter's acceleration removed:
    f − R̂ᵀ·â_e, â_e = R̂·f − g·e3 − b̂, R̂ the attitude ``q`` propagated by the bias-corrected
    rate ``w`` over ``dt``, b̂ = ``nav_x[:, 2]``; into ``out`` (3,) (FlightController,
    acceleration compensation)."""
    R = nb_quat_to_matrix(nb_quat_integrate(q, w, dt))
    ax = R[0, 0] * fx + R[0, 1] * fy + R[0, 2] * fz - nav_x[0, 2]
    ay = R[1, 0] * fx + R[1, 1] * fy + R[1, 2] * fz - nav_x[1, 2]
    az = R[2, 0] * fx + R[2, 1] * fy + R[2, 2] * fz - g - nav_x[2, 2]
    out[0] = fx - (R[0, 0] * ax + R[1, 0] * ay + R[2, 0] * az)
    out[1] = fy - (R[0, 1] * ax + R[1, 1] * ay + R[2, 1] * az)
    out[2] = fz - (R[0, 2] * ax + R[1, 2] * ay + R[2, 2] * az)


class _Navigation:
    """Position/velocity estimate from the accelerometer and position fixes."""

    def __init__(self, position_noise_m, accel_noise, bias_walk):
        self.x = np.zeros((3, 3))
        self.P = np.zeros((3, 3, 3))
        self.r = float(position_noise_m) ** 2
        self.qa = float(accel_noise) ** 2
        self.qb = float(bias_walk) ** 2
        self.initialized = False
        self.acc_e = np.zeros(3)
        self._z = np.zeros(3)

    def reset(self, position_e):
        self.x[:] = 0.0
        self.x[:, 0] = position_e
        for a in range(3):
            self.P[a] = np.diag([self.r, 0.01, 0.05**2])
        self.initialized = True

    def predict(self, acc_e, dt):
        if self.initialized:
            _nav_predict(self.x, self.P, acc_e, dt, self.qa, self.qb)

    def update(self, position_e):
        if not self.initialized:
            self.reset(position_e)
            return
        self._z[:] = position_e
        _nav_update(self.x, self.P, self._z, self.r)


# --------------------------------------------------------------------------- references


class _Reference:
    """A reference trajectory shifted in time and space: r(t) = origin + traj(t − t0)."""

    def __init__(self, traj: PiecewisePolynomial, t0: float, origin=(0.0, 0.0, 0.0)):
        self.breaks = np.ascontiguousarray(traj.breaks_s)
        self.coef = np.ascontiguousarray(traj.coefficients)
        self.t0 = float(t0) - float(traj.breaks_s[0])
        self.end_s = float(t0) + traj.duration_s
        self.origin = np.asarray(origin, dtype=float)
        self._buf = np.zeros((5, 4))

    def sample(self, t: float, out: np.ndarray) -> None:
        b = nb_sample_trajectory(self.breaks, self.coef, t - self.t0, self._buf)
        out[0:3] = b[0, 0:3] + self.origin
        out[3:6] = b[1, 0:3]
        out[6:9] = b[2, 0:3]
        out[9:12] = b[3, 0:3]
        out[12] = b[0, 3]
        out[13] = b[1, 3]


class _LandingReference:
    """Descend at ``speed`` reached with a constant acceleration ``accel`` (no step in the
    velocity reference: a sudden drop to minimum thrust would leave no attitude
    authority); horizontally follow ``xy`` (a reference, or a fixed point (2,))."""

    def __init__(self, xy, z0: float, speed: float, t0: float, yaw_rad: float,
                 accel: float = 1.0):
        self.xy = xy
        self.z0 = float(z0)
        self.speed = float(speed)
        self.ramp_s = self.speed / float(accel)
        self.accel = float(accel)
        self.t0 = float(t0)
        self.yaw_rad = float(yaw_rad)
        self.end_s = math.inf

    def sample(self, t: float, out: np.ndarray) -> None:
        if isinstance(self.xy, np.ndarray):
            out[:] = 0.0
            out[0:2] = self.xy
            out[12] = self.yaw_rad
        else:
            self.xy.sample(t, out)
        tau = max(t - self.t0, 0.0)
        if tau < self.ramp_s:
            out[2] = self.z0 - 0.5 * self.accel * tau * tau
            out[5] = -self.accel * tau
            out[8] = -self.accel
        else:
            out[2] = self.z0 - 0.5 * self.speed * self.ramp_s - self.speed * (tau - self.ramp_s)
            out[5] = -self.speed
            out[8] = 0.0
        out[11] = 0.0


def _hold(position_e, yaw_rad: float, t0: float) -> _Reference:
    p = np.asarray(position_e, dtype=float)
    coef = np.zeros((1, 4, 1))
    coef[0, :3, 0] = p
    coef[0, 3, 0] = yaw_rad
    return _Reference(PiecewisePolynomial(np.array([0.0, 1.0]), coef), t0)


# --------------------------------------------------------------------------- controller


@dataclass(frozen=True)
class FcEvent:
    """A flight-controller event (state-machine transitions and the controller's own:
    calibration, IMU errors, ESC ready, mission start and end).

    Attributes
    ----------
    time_s : float
        [s]
    text : str
    """

    time_s: float
    text: str


class FlightController:
    """The onboard flight controller.

    Parameters
    ----------
    bus : I2CBus
        Bus of the MPU6050 (address 0x68).
    clock : Clock
        Time source; :meth:`step` sleeps on it until each tick.
    esc_outputs : EscOutputs
        ESC pulse outputs (one channel per rotor).
    position_sensor : PositionSensor
        Position fixes (GPS / motion capture).
    battery : BatteryMonitor
        Battery voltage.
    config : FlightControllerConfig
    mavlink_url : str, optional
        Telemetry link, e.g. ``"udpout:127.0.0.1:14550"`` (None: no link).
    params : ParameterStore, optional
        Parameter store (default :func:`onboard_parameter_store`).
    propulsion : PropulsionModel, optional
        Rotor speed ↔ throttle map (default :meth:`PropulsionModel.thesis_build`).
    geo_datum : GeodeticPoint, optional
        Geodetic position of the navigation origin (the GNSS receiver's datum: position
        fixes are ENU metres from it). None: no geodetic position, no GLOBAL_POSITION_INT
        and no missions in global frames.
    """

    def __init__(self, bus: I2CBus, clock: Clock, esc_outputs: EscOutputs,
                 position_sensor: PositionSensor, battery: BatteryMonitor,
                 config: FlightControllerConfig, mavlink_url: str | None = None,
                 params: ParameterStore | None = None,
                 propulsion: PropulsionModel | None = None,
                 geo_datum: GeodeticPoint | None = None) -> None:
        v = config.vehicle
        if esc_outputs.n_channels != v.n_rotors:
            raise FlightControllerError(f"{esc_outputs.n_channels} ESC channels for a vehicle "
                                        f"with {v.n_rotors} rotors")
        self.config = config
        self.vehicle = v
        self.n = v.n_rotors
        self.clock = clock
        self.position_sensor = position_sensor
        self.battery = battery
        self.propulsion = propulsion if propulsion is not None else \
            PropulsionModel.thesis_build(v)
        self.params = params if params is not None else onboard_parameter_store(v, config.gains)
        self.events: list[FcEvent] = []
        self.machine = FlightModeMachine(self.params, on_event=self._on_machine_event)
        self.esc = EscArming.with_params(esc_outputs, self.params)
        self.loop = FixedRateLoop(clock, config.loop_rate_hz)
        self.driver = MPU6050(bus, clock=clock, gyro_range_dps=config.gyro_range_dps,
                              accel_range_g=config.accel_range_g, dlpf_hz=config.dlpf_hz,
                              sample_rate_hz=_imu_rate(config.loop_rate_hz, config.dlpf_hz))
        self.geo_datum = geo_datum
        self.mission_store = MissionStore()
        self.executor = MissionExecutor(self.mission_store, self.params)
        self.commands = GcsCommands(self)
        """What the ground station commands (the state machine, plus modes and missions)."""
        self.on_gripper = None
        """Called as ``on_gripper(time_s, grab)`` by DO_GRIPPER (the payload hook)."""
        self.payload_released = False
        self.geofence_breached = False
        self.last_fix: PositionFix | None = None
        self.link = None
        if mavlink_url is not None:
            from copterlab.onboard.telemetry import MavlinkLink

            self.link = MavlinkLink(mavlink_url, self.params, self.commands,
                                    system_id=config.system_id, boot_time_s=clock.now_s(),
                                    mav_type=2 if self.n == 4 else 13)
            proto = MissionProtocol(self.mission_store, self.link._conn.mav, self.params,
                                    self.home_geodetic, self.link.send_statustext,
                                    busy=self._mission_busy)
            proto.on_replaced = self.executor.reset
            self.link.mission = proto
        # controller
        mixer = v.mixer
        self._Mc = np.ascontiguousarray(mixer.matrix)
        self._inv = np.ascontiguousarray(mixer.inverse)
        self._gains = config.gains
        self._cp = fc.controller_parameters(fc.DEFAULT, self._gains, v)
        self._mem = np.zeros(fc.N_CTRL_MEMORY)
        self._ref = np.zeros(14)
        self._w_cmd = np.zeros(self.n)
        self._rotor_hat = np.zeros(self.n)
        self._sigma = np.zeros(self.n)
        self._sigma_out = np.zeros(self.n)
        self._speed_ss = np.zeros(self.n)
        self._R = np.eye(3)
        self._omega = np.zeros(3)
        self._q_est = np.array([1.0, 0.0, 0.0, 0.0])
        self._w_tmp = np.zeros(3)
        self._f_comp = np.zeros(3)
        self._pos = np.zeros(3)
        self._vel = np.zeros(3)
        self._acc_e = np.zeros(3)
        self.params.subscribe(self._on_param)
        # sensors and estimation
        self.imu_initialized = False
        self.calibration: ImuCalibration | None = None
        self._cal_samples: list[ImuSample] = []
        self.estimator = (AttitudeEKF(nominal_dt_s=1.0 / config.loop_rate_hz)
                          if config.estimator == "ekf" else ComplementaryFilter())
        self.estimate = None
        """Latest :class:`~copterlab.onboard.estimators.AttitudeEstimate` (None before)."""
        self.nav = _Navigation(config.position_noise_m, config.accel_noise_density_m_s2_rthz,
                               config.accel_bias_walk_m_s3_rthz)
        self.last_imu_time_s: float | None = None
        self.imu_plausible = True
        self.n_imu_errors = 0
        self.n_imu_implausible = 0
        self._last_sample_t: float | None = None
        self._imu_error_logged = False
        self._next_init_s = -math.inf
        self.battery_reading = BatteryReading(math.nan)
        # modes and references
        self.home_e: np.ndarray | None = None
        self.mission: PiecewisePolynomial | None = None
        """Mission flown in FLYING, relative to the point where the take-off ends."""
        self.mission_started_s: float | None = None
        self.mission_complete = False
        self._reference = None
        self._takeoff_top: np.ndarray | None = None
        self._state = FlightState.DISARMED
        self._landed_since: float | None = None
        self.landed = True
        self.tick = None
        self.n_ticks = 0
        self.pulses_us: tuple[int, ...] = self.esc.pulses_us
        self.thrust_command_n = 0.0
        self.controller_active = False
        self.yaw_rad = 0.0

    # ----------------------------------------------------------------- public helpers
    @property
    def state(self) -> FlightState:
        """Current flight mode."""
        return self.machine.state

    @property
    def reference_e(self) -> np.ndarray:
        """Position reference of the last tick [m] (a copy)."""
        return self._ref[0:3].copy()

    @property
    def position_estimate_e(self) -> np.ndarray:
        """Navigation position estimate [m] (a copy)."""
        return self.nav.x[:, 0].copy()

    @property
    def velocity_estimate_e(self) -> np.ndarray:
        """Navigation velocity estimate [m/s] (a copy)."""
        return self.nav.x[:, 1].copy()

    @property
    def calibrated(self) -> bool:
        return self.calibration is not None

    def load_mission(self, trajectory: PiecewisePolynomial) -> None:
        """Fly ``trajectory`` (positions relative to the take-off end point, yaw absolute)
        once the take-off is complete."""
        self.mission = trajectory
        self.mission_started_s = None
        self.mission_complete = False

    def log(self, time_s: float, text: str) -> None:
        """Add an event to :attr:`events`."""
        self.events.append(FcEvent(float(time_s), text))

    def close(self) -> None:
        """Close the telemetry link."""
        if self.link is not None:
            self.link.close()

    # ----------------------------------------------------------------- internals
    def _on_machine_event(self, ev: Event) -> None:
        self.events.append(FcEvent(ev.time_s, f"{ev.from_state.name} -> {ev.to_state.name}: "
                                              f"{ev.reason}"))
        if self.link is not None:
            self.link.send_event(ev)

    def _on_param(self, name: str, old, new) -> None:
        if name in _GAIN_PARAMS:
            self._gains = gains_from_params(self.params, self.vehicle, self._gains)
            mem = self._mem.copy()
            self._cp = fc.controller_parameters(fc.DEFAULT, self._gains, self.vehicle)
            self._mem[:] = mem  # keep the integrators

    def _status(self, t: float, text: str, severity: int = 6) -> None:
        self.log(t, text)
        if self.link is not None:
            self.link.send_statustext(text, severity)

    def _read_imu(self, t: float) -> ImuSample | None:
        if not self.imu_initialized:
            if t < self._next_init_s:
                return None
            self._next_init_s = t + IMU_INIT_RETRY_S
            try:
                self.driver.initialize()
            except (MPU6050Error, BusError) as e:
                if not self._imu_error_logged:
                    self._status(t, f"IMU init failed: {e}"[:200], 2)
                    self._imu_error_logged = True
                self.n_imu_errors += 1
                return None
            self.imu_initialized = True
            self._imu_error_logged = False
            self._status(self.clock.now_s(), "IMU initialised")
            return None
        try:
            sample = self.driver.read()
        except (MPU6050Error, BusError) as e:
            self.n_imu_errors += 1
            if not self._imu_error_logged:
                self._status(t, f"IMU read failed: {e}"[:200], 3)
                self._imu_error_logged = True
            if isinstance(e, MPU6050Error) and not self.machine.armed:
                # the chip reset (brown-out): configure it again, on the ground only (the
                # 100 ms reset wait would stall the loop; in the air the IMU failsafe acts)
                self.imu_initialized = False
                self._next_init_s = t
            return None
        self._imu_error_logged = False
        ok = imu_sample_plausible(sample.accel_m_s2, sample.gyro_rad_s,
                                  self.driver.accel_range_m_s2, self.driver.gyro_range_rad_s)
        raw = self.driver.last_raw
        if ok and raw is not None:
            # every channel at a rail at once is no motion: a stuck chip or bus
            ok = not all(r in (-32768, 32767) for i, r in enumerate(raw) if i != 3)
        if not ok:
            self.n_imu_implausible += 1
            if self.imu_plausible:
                self._status(t, "IMU sample implausible", 3)
            self.imu_plausible = False
            return None
        self.imu_plausible = True
        return sample

    def _estimate_attitude(self, t: float, sample: ImuSample) -> None:
        s = self.calibration.apply(sample)
        f = s.accel_m_s2
        g = self.vehicle.gravity_m_s2
        dt = (t - self._last_sample_t) if self._last_sample_t is not None else \
            1.0 / self.config.loop_rate_hz
        dt = min(max(dt, 0.0), 0.1)
        if self.config.accel_compensation and self.nav.initialized and \
                self.estimate is not None:
            # â_e = R̂·f − g·e3 − b̂ (the navigation filter's bias state is where position
            # fixes put a tilt error); the estimator gets f − R̂ᵀ·â_e, i.e. gravity only.
            # R̂ is the attitude propagated to this sample with the bias-corrected gyro,
            # the one the estimator compares the measurement with.
            b = self.estimate.gyro_bias_rad_s
            gy = s.gyro_rad_s
            w = self._w_tmp
            w[0], w[1], w[2] = gy[0] - b[0], gy[1] - b[1], gy[2] - b[2]
            c = self._f_comp
            _nb_gravity_only(self._q_est, w, dt, f[0], f[1], f[2], self.nav.x, g, c)
            s = ImuSample(s.time_s, tuple(c.tolist()), s.gyro_rad_s, s.temperature_c,
                          s.saturated)
        est = self.estimator.update(s, dt)
        self._last_sample_t = t
        self.estimate = est
        self._q_est[:] = est.quaternion
        R = self._R
        R[:] = nb_quat_to_matrix(self._q_est)
        self._omega[:] = est.omega_b
        self.yaw_rad = est.yaw_rad
        # Earth-frame acceleration for the navigation filter: R̂·f − g·e3
        self._acc_e[:] = R @ np.asarray(f)
        self._acc_e[2] -= g

    def _calibrate(self, t: float, sample: ImuSample) -> None:
        self._cal_samples.append(sample)
        if len(self._cal_samples) < self.config.calibration_samples:
            return
        try:
            cal = calibrate_at_rest(self._cal_samples, reference_up_b=(0.0, 0.0, 1.0),
                                    gravity=self.vehicle.gravity_m_s2)
        except CalibrationError as e:
            self._status(t, f"calibration failed: {e}"[:200], 3)
            self._cal_samples.clear()
            return
        self.calibration = cal
        self._cal_samples = []
        self.estimator.initialize_from_accel(cal.gravity_direction_b)
        self._last_sample_t = t
        self.last_imu_time_s = t
        self._status(t, f"IMU calibrated ({cal.n_samples} samples)")

    def _mode_inputs(self, t: float) -> ModeInputs:
        tilt = math.acos(min(max(self._R[2, 2], -1.0), 1.0)) if self.estimate else 0.0
        home = self.home_e
        pos = self.nav.x[:, 0]
        alt = float(pos[2] - home[2]) if home is not None else 0.0
        dist = float(math.hypot(pos[0] - home[0], pos[1] - home[1])) if home is not None \
            else None
        b = self.battery_reading
        return ModeInputs(
            altitude_m=alt, tilt_rad=tilt, battery_voltage_v=b.voltage_v,
            battery_fraction=b.fraction, last_imu_time_s=self.last_imu_time_s,
            imu_plausible=self.imu_plausible, imu_calibrated=self.calibrated,
            last_gcs_heartbeat_s=(self.link.last_gcs_heartbeat_s if self.link else None),
            landed=self.landed, home_distance_m=dist)

    def _update_landed(self, t: float) -> None:
        home = self.home_e
        z0 = home[2] if home is not None else self.nav.x[2, 0]
        alt = self.nav.x[2, 0] - z0
        vx, vy, vz = self.nav.x[:, 1].tolist()
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        low_thrust = (not self.controller_active or
                      self.thrust_command_n < 0.5 * self.vehicle.weight_n)
        cond = alt < self.config.landed_altitude_m and speed < self.config.landed_speed_m_s \
            and low_thrust
        if not cond:
            self._landed_since = None
            self.landed = False
            return
        if self._landed_since is None:
            self._landed_since = t
        self.landed = (t - self._landed_since >= self.config.landed_time_s - 1e-9
                       or not self.machine.airborne)

    def _on_state_change(self, t: float, old: FlightState, new: FlightState) -> None:
        pos = self.nav.x[:, 0].copy()
        yaw = self.yaw_rad
        if new is FlightState.ARMED:
            self.home_e = pos.copy()
            self.mission_started_s = None
            self.mission_complete = False
            self.geofence_breached = False
            if self.link is not None:
                self.link.send_now("home_position")
        if new is FlightState.TAKING_OFF:
            if self.home_e is None:
                self.home_e = pos.copy()
            top = self.home_e + np.array([0.0, 0.0, self.machine.takeoff_altitude_m])
            start = np.array([pos[0], pos[1], self.home_e[2]])
            traj = waypoints(np.stack([start, top]), speed_m_s=self.config.takeoff_speed_m_s,
                             yaw_rad=yaw)
            self._reference = _Reference(traj, t)
            self._takeoff_top = top
        elif new is FlightState.FLYING:
            pass  # the take-off climb finishes, then the mission or a hold (see _reference_at)
        elif new is FlightState.RETURNING:
            home = self.home_e if self.home_e is not None else pos
            z = pos[2]
            alt_max = self.params.get_float("GF_ALT_MAX")
            if alt_max > 0 and self.home_e is not None:
                z = min(z, home[2] + max(alt_max - 2.0, 0.5 * alt_max))
            target = np.array([home[0], home[1], z])
            if np.linalg.norm(target - pos) > 1e-3:
                traj = waypoints(np.stack([pos, target]),
                                 speed_m_s=self.config.return_speed_m_s, yaw_rad=yaw)
                self._reference = _Reference(traj, t)
            else:
                self._reference = _hold(pos, yaw, t)
        elif new is FlightState.LANDING:
            speed = self.params.get_float("LAND_SPEED")
            if old is FlightState.RETURNING and self._reference is not None:
                xy = self._reference
            else:
                xy = np.array([pos[0], pos[1]])
            self._reference = _LandingReference(xy, pos[2], speed, t, yaw,
                                                self.config.landing_accel_m_s2)
        elif new in (FlightState.DISARMED, FlightState.EMERGENCY_STOP, FlightState.ARMED):
            self._reference = None

    def _reference_at(self, t: float) -> None:
        st = self.machine.state
        ref = self._reference
        if st is FlightState.FLYING and ref is not None and t >= ref.end_s:
            if self.mission is not None and self.mission_started_s is None:
                origin = self.nav.x[:, 0].copy() if self._takeoff_top is None \
                    else self._takeoff_top
                self._reference = _Reference(self.mission, t, origin)
                self.mission_started_s = t
                self.log(t, "mission started")
            elif self.mission_started_s is not None and not self.mission_complete:
                self.mission_complete = True
                self.log(t, "mission complete")
                end = np.zeros(14)
                ref.sample(t, end)
                self._reference = _hold(end[0:3], end[12], t)
        if self._reference is None:
            self._reference = _hold(self.nav.x[:, 0], self.yaw_rad, t)
        self._reference.sample(t, self._ref)

    def _controller(self, t: float, dt: float, voltage: float) -> list[float] | None:
        """Run the cascade; returns the normalised ESC commands or None."""
        active = (self.machine.motor_mode is MotorMode.ACTIVE and self.esc.ready
                  and self.estimate is not None)
        if not active:
            if self.controller_active:
                self._mem[:] = 0.0
            self.controller_active = False
            self.thrust_command_n = 0.0
            return None
        if not self.controller_active and self.machine.state is FlightState.TAKING_OFF:
            # a take-off commanded during the ESC hold starts its climb now, from here
            self._on_state_change(t, FlightState.ARMED, FlightState.TAKING_OFF)
        self._reference_at(t)
        self.controller_active = True
        self._pos[:] = self.nav.x[:, 0]
        self._vel[:] = self.nav.x[:, 1]
        pd = self.config.position_divider
        if self.n_ticks % pd == 0 or self._mem[fc.M_STARTED] == 0.0:
            fc.default_position_update(self._pos, self._vel, self._R, self._rotor_hat,
                                       self._Mc, self._ref, self._cp, self._mem, dt * pd,
                                       self.n)
        fc.default_attitude_update(self._R, self._omega, self._rotor_hat, self._inv,
                                   self._cp, self._mem, self.n, self._w_cmd)
        self.thrust_command_n = float(self._mem[fc.M_F_D])
        u = voltage if math.isfinite(voltage) and voltage > 1.0 else 14.8
        return self.propulsion.throttles(self._w_cmd, u, self._sigma).tolist()

    def _update_rotor_model(self, dt: float, voltage: float) -> None:
        u = voltage if math.isfinite(voltage) and voltage > 1.0 else 14.8
        a = 1.0 - math.exp(-dt / self.vehicle.motor_time_constant_s)
        for i, p in enumerate(self.pulses_us):
            self._sigma_out[i] = pulse_to_command(p)
        ss = self.propulsion.speeds(self._sigma_out, u, self._speed_ss)
        self._rotor_hat += a * (ss - self._rotor_hat)

    # ----------------------------------------------------------------- the tick
    def step(self):
        """Wait for the next tick and run one control step; returns the
        :class:`~copterlab.onboard.loop.LoopTick`."""
        tick = self.loop.wait()
        self.tick = tick
        t = tick.time_s
        dt = tick.dt_s
        if self.link is not None:
            self.link.poll(t)
        sample = self._read_imu(t)
        if sample is not None:
            if self.calibration is None:
                self._calibrate(t, sample)
            else:
                self._estimate_attitude(t, sample)
                self.last_imu_time_s = t
        self.battery_reading = self.battery.read()
        voltage = self.battery_reading.voltage_v
        # navigation
        if self.estimate is not None:
            self.nav.predict(self._acc_e, dt)
        fix = self.position_sensor.read()
        if fix is not None:
            self.nav.update(fix.position_e)
            self.last_fix = fix
            if self.home_e is None and not self.machine.armed:
                self.home_e = self.nav.x[:, 0].copy()  # home once positioned (PX4 too)
                if self.link is not None:
                    self.link.send_now("home_position")
        self._update_landed(t)
        # modes
        old = self.machine.state
        self.machine.step(t, self._mode_inputs(t))
        new = self.machine.state
        if new is not self._state or new is not old:
            self._on_state_change(t, self._state, new)
            self._state = new
        self._check_geofence(t)
        self._run_mission(t)
        # control and output
        esc_was_ready = self.esc.ready
        commands = self._controller(t, dt, voltage)
        self.pulses_us = self.esc.update(t, self.machine.motor_mode, commands)
        if self.esc.ready and not esc_was_ready:
            self.log(t, "ESC armed and spooled to idle")
        self._update_rotor_model(dt, voltage)
        if self.link is not None:
            self._send_telemetry(t)
        self.n_ticks += 1
        return tick

    def _send_telemetry(self, t: float) -> None:
        from copterlab.onboard.telemetry import TelemetrySnapshot, custom_mode_for

        if not self.link.any_due(t):
            return
        b = self.battery_reading
        p = self.params
        low = ((p.get_float("FS_BATT_V") > 0 and math.isfinite(b.voltage_v)
                and b.voltage_v < p.get_float("FS_BATT_V"))
               or (p.get_float("FS_BATT_PCT") > 0 and math.isfinite(b.fraction)
                   and 100.0 * b.fraction < p.get_float("FS_BATT_PCT")))
        pos = self.nav.x[:, 0]
        home = self.home_e
        datum = self.geo_datum
        glob = home_glob = fix = None
        if datum is not None and self.nav.initialized:
            glob = datum.from_local(float(pos[0]), float(pos[1]), float(pos[2]))
        if datum is not None and home is not None:
            home_glob = datum.from_local(float(home[0]), float(home[1]), float(home[2]))
        lf = self.last_fix
        gps_ok = lf is not None and t - lf.time_s < 1.0
        if datum is not None and lf is not None:
            q = lf.position_e
            fix = datum.from_local(q[0], q[1], q[2]) + (
                6 if gps_ok else 0, 20 if gps_ok else 0, self.config.position_noise_m,
                self.config.position_noise_m)
        st = self.machine.state
        if st is FlightState.TAKING_OFF:
            landed_state = 3
        elif st is FlightState.LANDING:
            landed_state = 4
        elif st in (FlightState.FLYING, FlightState.RETURNING) or not self.landed:
            landed_state = 2
        else:
            landed_state = 1
        ex = self.executor
        snap = TelemetrySnapshot(
            state=st, failsafe=self.machine.failsafe_active,
            R_eb=self._R, omega_b=self._omega,
            position_e=pos - (home if home is not None else 0.0),
            velocity_e=self.nav.x[:, 1], battery_voltage_v=b.voltage_v,
            battery_current_a=b.current_a, battery_fraction=b.fraction, battery_low=low,
            motor_pulses_us=self.pulses_us,
            imu_healthy=self.imu_plausible and self.imu_initialized and self.calibrated,
            global_position=glob,
            relative_alt_m=float(pos[2] - home[2]) if home is not None else 0.0,
            home_global=home_glob,
            home_local_e=tuple(home) if home is not None else (0.0, 0.0, 0.0),
            gps_fix=fix, gps_ok=gps_ok and datum is not None,
            ahrs_ok=self.estimate is not None,
            prearm_ok=(st is not FlightState.DISARMED or not self.machine.prearm_failure(t)),
            geofence_ok=not self.geofence_breached, landed_state=landed_state,
            custom_mode=custom_mode_for(st, auto=ex.active),
            throttle_fraction=float(np.mean([pulse_to_command(q) for q in self.pulses_us])),
            mission_seq=min(ex.index, max(len(self.mission_store) - 1, 0)),
            mission_total=len(self.mission_store), mission_state=ex.state_code)
        self.link.send_telemetry(t, snap)

    # ----------------------------------------------------------------- missions
    def home_geodetic(self) -> GeodeticPoint | None:
        """Geodetic home (None before home is set or without a datum)."""
        if self.geo_datum is None or self.home_e is None:
            return None
        h = self.home_e
        lat, lon, alt = self.geo_datum.from_local(float(h[0]), float(h[1]), float(h[2]))
        return GeodeticPoint(lat, lon, alt)

    def _mission_busy(self) -> str:
        if self.executor.active and self.machine.airborne:
            return "a mission is being flown (switch to hold first)"
        return ""

    def _check_geofence(self, t: float) -> None:
        """Return home (a failsafe) on leaving the fence: ``GF_RADIUS`` from home
        horizontally, ``GF_ALT_MAX`` above it; once per flight."""
        m = self.machine
        if self.home_e is None or self.geofence_breached or \
                m.state not in (FlightState.TAKING_OFF, FlightState.FLYING):
            return
        pos = self.nav.x[:, 0]
        r = self.params.get_float("GF_RADIUS")
        a = self.params.get_float("GF_ALT_MAX")
        d = math.hypot(pos[0] - self.home_e[0], pos[1] - self.home_e[1])
        h = pos[2] - self.home_e[2]
        why = ""
        if r > 0 and d > r:
            why = f"geofence: {d:.0f} m from home > {r:g} m"
        elif a > 0 and h > a:
            why = f"geofence: {h:.0f} m above home > {a:g} m"
        if why:
            self.geofence_breached = True
            if self.executor.active:
                self.executor.stop()
            m.failsafe(t, why, return_home=True)

    def _run_mission(self, t: float) -> None:
        ex = self.executor
        if not ex.active:
            return
        m = self.machine
        if m.state is FlightState.EMERGENCY_STOP or (m.failsafe_active and m.airborne):
            ex.stop()
            self._status(t, f"mission interrupted: {m.failsafe_reason or m.state.name}"[:50],
                         4)
            return
        before = ex.index
        for seq in ex.step(t, self):
            self.log(t, f"mission item {seq} reached")
            if self.link is not None:
                self.link.send_mission_item_reached(seq)
        if self.link is not None and (ex.index != before or not ex.active):
            self.link.send_now("mission_current")

    # the MissionVehicle interface (onboard/mission.py)
    def mission_local(self, item: MissionItem) -> tuple[float, float, float]:
        """Local ENU target [m] of a mission item (see :class:`MissionVehicle`)."""
        pos = self.nav.x[:, 0]
        home = self.home_e if self.home_e is not None else pos
        datum = self.geo_datum
        if item.has_position and datum is not None:
            e, n, _ = datum.to_local(item.x / 1e7, item.y / 1e7, datum.alt_m)
        else:
            e, n = float(pos[0]), float(pos[1])
        z = item.z
        if item.command == CMD_NAV_TAKEOFF and math.isnan(z):
            z = self.params.get_float("TKOFF_ALT")
        if math.isnan(z):
            up = float(pos[2])
        elif item.frame in (3, 6) or datum is None:
            up = float(home[2]) + z
        else:
            up = z - datum.alt_m
        return (e, n, up)

    def position_now(self) -> tuple[float, float, float]:
        p = self.nav.x[:, 0]
        return (float(p[0]), float(p[1]), float(p[2]))

    def cmd_takeoff(self, t: float, altitude_m: float) -> CommandResult:
        home_z = self.home_e[2] if self.home_e is not None else self.nav.x[2, 0]
        return self.machine.takeoff(t, altitude_m - home_z)

    def cmd_goto(self, t: float, target_e, speed_m_s: float) -> None:
        """Fly a rest-to-rest minimum-jerk leg from the present reference to ``target_e``
        [m] with peak speed ``speed_m_s`` [m/s] (FLYING)."""
        start = self._ref[0:3].copy() if self.controller_active else self.nav.x[:, 0].copy()
        target = np.asarray(target_e, dtype=float)
        if np.linalg.norm(target - start) < 1e-3:
            self._reference = _hold(target, self.yaw_rad, t)
            return
        traj = waypoints(np.stack([start, target]), speed_m_s=float(speed_m_s),
                         yaw_rad=float(self._ref[12]) if self.controller_active
                         else self.yaw_rad)
        self._reference = _Reference(traj, t)

    def leg_done(self, t: float) -> bool:
        ref = self._reference
        return ref is None or t >= ref.end_s

    def cmd_hold(self, t: float) -> None:
        """Hold the present reference point (FLYING)."""
        p = self._ref[0:3].copy() if self.controller_active else self.nav.x[:, 0].copy()
        self._reference = _hold(p, float(self._ref[12]) if self.controller_active
                                else self.yaw_rad, t)

    def cmd_land(self, t: float) -> CommandResult:
        return self.machine.land(t)

    def cmd_rtl(self, t: float) -> CommandResult:
        return self.machine.return_to_home(t)

    def cmd_gripper(self, t: float, grab: bool) -> None:
        self._status(t, "payload grabbed" if grab else "payload released")
        if self.on_gripper is not None:
            self.on_gripper(t, grab)
        # set after the hook: a thread that sees the flag also sees the hook's effect
        self.payload_released = not grab

    def mission_status(self, text: str, severity: int) -> None:
        self._status(self.clock.now_s(), text, severity)

    def mission_start(self, t: float, first: int = 0, last: int | None = None
                      ) -> CommandResult:
        """Start (or restart) the stored mission at item ``first`` (AUTO)."""
        items = self.mission_store.items
        if not items:
            return CommandResult(CommandStatus.TEMPORARILY_REJECTED, "no mission stored")
        if not 0 <= first < len(items) or (last is not None and last < first):
            return CommandResult(CommandStatus.DENIED, f"mission start: item {first} / "
                                                       f"{last} outside 0..{len(items) - 1}")
        st = self.machine.state
        if st in (FlightState.EMERGENCY_STOP, FlightState.LANDING, FlightState.RETURNING):
            return CommandResult(CommandStatus.TEMPORARILY_REJECTED,
                                 f"mission start refused in {st.name}")
        if not self.machine.airborne and items[first].command != CMD_NAV_TAKEOFF:
            return CommandResult(CommandStatus.DENIED,
                                 "on the ground the mission must start with NAV_TAKEOFF")
        home = self.home_geodetic()
        for it in items[first:]:
            bad = check_item(it, self.params, home)
            if bad is not None:
                return CommandResult(CommandStatus.DENIED, bad[1])
        self.executor.start(first, last)
        self._status(t, f"mission started at item {first}")
        return CommandResult(CommandStatus.ACCEPTED, "")


def _imu_rate(loop_rate_hz: float, dlpf_hz: int) -> float:
    """The MPU6050 output rate closest to the loop rate that divides 1 kHz (8 kHz without
    the DLPF) into an integer."""
    base = 8000.0 if dlpf_hz == 256 else 1000.0
    div = max(1, min(256, round(base / loop_rate_hz)))
    return base / div



class GcsCommands:
    """The ground station's commands (the link's
    :class:`~copterlab.onboard.telemetry.CommandTarget`): the state machine's, with the
    mission paused by any land, return, take-off or stop, plus PX4 mode changes
    (MAV_CMD_DO_SET_MODE), MAV_CMD_MISSION_START and the gripper."""

    def __init__(self, fc: FlightController) -> None:
        self.fc = fc
        self.machine = fc.machine

    def _pause(self) -> None:
        if self.fc.executor.active:
            self.fc.executor.stop()

    def arm(self, time_s=None, force=False):
        return self.machine.arm(time_s, force=force)

    def disarm(self, time_s=None, force=False):
        r = self.machine.disarm(time_s, force=force)
        if r.accepted:
            self._pause()
        return r

    def takeoff(self, time_s=None, altitude_m=None):
        r = self.machine.takeoff(time_s, altitude_m)
        if r.accepted:
            self._pause()
        return r

    def land(self, time_s=None):
        r = self.machine.land(time_s)
        if r.accepted:
            self._pause()
        return r

    def return_to_home(self, time_s=None):
        r = self.machine.return_to_home(time_s)
        if r.accepted:
            self._pause()
        return r

    def emergency_stop(self, time_s=None, reason="emergency stop"):
        self._pause()
        return self.machine.emergency_stop(time_s, reason=reason)

    def mission_start(self, time_s, first=0, last=None):
        return self.fc.mission_start(time_s, first, last)

    def gripper(self, time_s, grab):
        self.fc.cmd_gripper(time_s, grab)
        return CommandResult(CommandStatus.ACCEPTED, "")

    def set_mode(self, time_s, main_mode: int, sub_mode: int) -> CommandResult:
        """PX4 modes: AUTO.MISSION starts/resumes the mission; AUTO.LOITER and POSCTL
        hold; AUTO.RTL returns; AUTO.LAND lands; AUTO.TAKEOFF takes off to ``TKOFF_ALT``."""
        from copterlab.onboard import telemetry as tm

        fc = self.fc
        st = self.machine.state
        if main_mode == tm.PX4_MAIN_AUTO and sub_mode == tm.PX4_SUB_AUTO_MISSION:
            ex = fc.executor
            if ex.active:
                return CommandResult(CommandStatus.ACCEPTED, "")
            resume = ex.index if (self.machine.airborne and
                                  0 < ex.index < len(fc.mission_store)) else 0
            return fc.mission_start(time_s, resume)
        if (main_mode == tm.PX4_MAIN_AUTO and sub_mode == tm.PX4_SUB_AUTO_LOITER) or \
                main_mode == tm.PX4_MAIN_POSCTL:
            if st in (FlightState.RETURNING, FlightState.LANDING):
                return CommandResult(CommandStatus.TEMPORARILY_REJECTED,
                                     f"hold refused while {st.name.lower()}")
            self._pause()
            if st is FlightState.FLYING:
                fc.cmd_hold(fc.clock.now_s() if time_s is None else time_s)
            return CommandResult(CommandStatus.ACCEPTED, "")
        if main_mode == tm.PX4_MAIN_AUTO and sub_mode == tm.PX4_SUB_AUTO_RTL:
            return self.return_to_home(time_s)
        if main_mode == tm.PX4_MAIN_AUTO and sub_mode == tm.PX4_SUB_AUTO_LAND:
            return self.land(time_s)
        if main_mode == tm.PX4_MAIN_AUTO and sub_mode == tm.PX4_SUB_AUTO_TAKEOFF:
            return self.takeoff(time_s, None)
        return CommandResult(CommandStatus.DENIED,
                             f"mode {main_mode}.{sub_mode} not supported")
