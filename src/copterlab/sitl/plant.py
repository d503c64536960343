"""The simulated vehicle of software-in-the-loop: a thin adapter around the flight plant.

This is the **only** module of copterlab's SITL that touches the internals of
:mod:`copterlab.flight.dynamics` (state layout, ``rk4_step``, ``derivative_full``,
``plant_parameters``): if the flight module changes them, only this file adapts.

What it adds to the flight simulator's free-flying rigid body (docs/sitl.md):

* a flat ground at ``ground_z_m`` (z up): the vehicle rests on it while the thrust is below
  the weight (position, velocity and body rates held at zero, attitude kept), lifts off
  when the integration takes it above the ground, and a touchdown is recorded with its
  vertical and horizontal speed and tilt (a hard one is a crash);
* disturbances: an external force (Earth frame) and torque (body frame), applied by
  operator splitting after each RK4 step (v += F/m·dt, ω += J⁻¹·τ·dt) and seen by the
  accelerometer (a contact force is a specific force);
* a failed rotor (its speed command forced to 0);
* the truth the sensors need: specific force f_b = R_ebᵀ·(a_e + g·e3) at the centre of
  mass and the body rate ω_b, after every step.

Frames: z-up Earth, body b3 along thrust, quaternion [w, x, y, z] of R_eb (docs/frames.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.flight.dynamics import (
    FULL,
    N_BODY,
    P_G,
    P_JX,
    P_JY,
    P_JZ,
    P_MASS,
    P_WMAX,
    derivative_full,
    initial_state,
    lag_factors,
    plant_parameters,
    rk4_step,
)
from copterlab.physics.rotation import nb_quat_to_matrix, quat_to_euler_zxy, quat_to_matrix

# layout of the kernel's output vector
O_FX, O_FY, O_FZ, O_WX, O_WY, O_WZ, O_TOUCHDOWN, O_TD_VZ, O_TD_VH, O_TD_TILT = range(10)
N_OUT = 10


class PlantArrays(NamedTuple):
    """The plant's constants and work arrays for :func:`nb_plant_step`, in this order (one
    tuple instead of 14 arguments; numba unpacks it at no cost). :meth:`Plant.kernel_arrays`
    hands them over as a plain tuple: numba types a plain tuple in C at each call from
    Python, a named tuple in Python (about 1 µs more per call, measured)."""

    alive: np.ndarray
    """(n,) 0 for a failed rotor, else 1."""
    w_cmd: np.ndarray
    """(n,) work: the clipped rotor speed commands [rad/s]."""
    p: np.ndarray
    """Plant parameters (``flight.dynamics.P_*`` layout)."""
    M: np.ndarray
    """(4, n) mixer of the plant."""
    n: int
    """Rotor count."""
    dt: float
    """RK4 step [s]."""
    ah: float
    """Rotor-lag factor over half a step (``dynamics.lag_factors``)."""
    af: float
    """Rotor-lag factor over a full step."""
    work: np.ndarray
    """(5, N_BODY + n) RK4 work rows."""
    ds: np.ndarray
    """(N_BODY + n,) work: the state derivative."""
    dist: np.ndarray
    """(6,) disturbance: force F_e (3) [N], torque τ_b (3) [N·m]."""
    ground_z: float
    """Altitude of the ground [m]."""
    on_ground: np.ndarray
    """(1,) the contact flag, updated."""
    out: np.ndarray
    """(N_OUT,) the sensor truth and touchdown (``O_*`` layout)."""


@numba.njit(cache=True)
def nb_plant_step(s, cmd, plant):
    """One plant step in place: RK4 of the full model, disturbances, ground contact, and
    the sensor truth into ``out`` (layout ``O_*``). ``cmd`` (n,) rotor speed commands
    [rad/s] (≤ 0 stops a motor; clipped at ω_max); ``plant`` the fields of
    :class:`PlantArrays` as a tuple (``alive`` (n,) 0 for a failed rotor; ``dist`` = (F_e
    (3), τ_b (3)); ``on_ground`` (1,) is the contact flag, updated)."""
    alive, w_cmd, p, M, n, dt, ah, af, work, ds, dist, ground_z, on_ground, out = plant
    wmax = p[P_WMAX]
    for i in range(n):
        c = cmd[i]
        w_cmd[i] = 0.0 if (alive[i] == 0.0 or not c > 0.0) else min(c, wmax)
    q0w, q0x, q0y, q0z = s[6], s[7], s[8], s[9]
    rk4_step(FULL, s, w_cmd, p, M, n, dt, ah, af, work)
    m = p[P_MASS]
    out[O_TOUCHDOWN] = 0.0
    if on_ground[0] == 0.0:
        s[3] += dist[0] / m * dt
        s[4] += dist[1] / m * dt
        s[5] += dist[2] / m * dt
        s[10] += dist[3] / p[P_JX] * dt
        s[11] += dist[4] / p[P_JY] * dt
        s[12] += dist[5] / p[P_JZ] * dt
    if s[2] < ground_z:
        if on_ground[0] == 0.0:  # touchdown: record, then settle level at the present yaw
            out[O_TOUCHDOWN] = 1.0
            out[O_TD_VZ] = s[5]
            out[O_TD_VH] = math.sqrt(s[3] * s[3] + s[4] * s[4])
            b3z = 1.0 - 2.0 * (s[7] * s[7] + s[8] * s[8])
            out[O_TD_TILT] = math.acos(min(max(b3z, -1.0), 1.0))
            # yaw of b1's horizontal projection
            r11 = 1.0 - 2.0 * (s[8] * s[8] + s[9] * s[9])
            r21 = 2.0 * (s[7] * s[8] + s[6] * s[9])
            psi = math.atan2(r21, r11)
            s[6] = math.cos(0.5 * psi)
            s[7] = 0.0
            s[8] = 0.0
            s[9] = math.sin(0.5 * psi)
            on_ground[0] = 1.0
        else:  # resting: keep the attitude it had
            s[6], s[7], s[8], s[9] = q0w, q0x, q0y, q0z
        s[2] = ground_z
        for i in range(3, 6):
            s[i] = 0.0
        for i in range(10, 13):
            s[i] = 0.0
    else:
        on_ground[0] = 0.0
    R = nb_quat_to_matrix(s[6:10])
    g = p[P_G]
    if on_ground[0] != 0.0:
        ax = 0.0
        ay = 0.0
        az = 0.0
    else:
        derivative_full(s, w_cmd, p, M, n, ds)
        ax = ds[3] + dist[0] / m
        ay = ds[4] + dist[1] / m
        az = ds[5] + dist[2] / m
    az += g
    out[O_FX] = R[0, 0] * ax + R[1, 0] * ay + R[2, 0] * az
    out[O_FY] = R[0, 1] * ax + R[1, 1] * ay + R[2, 1] * az
    out[O_FZ] = R[0, 2] * ax + R[1, 2] * ay + R[2, 2] * az
    out[O_WX] = s[10]
    out[O_WY] = s[11]
    out[O_WZ] = s[12]


@dataclass(frozen=True)
class Touchdown:
    """A contact with the ground after flight.

    Attributes
    ----------
    time_s : float
        Simulation time [s].
    vertical_speed_m_s : float
        Vertical velocity at contact (negative: descending) [m/s].
    horizontal_speed_m_s : float
        Horizontal speed at contact [m/s].
    tilt_rad : float
        Angle of b3 from vertical at contact [rad].
    """

    time_s: float
    vertical_speed_m_s: float
    horizontal_speed_m_s: float
    tilt_rad: float


class Plant:
    """The flight simulator's full nonlinear plant on a flat ground, one fixed step at a time.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle flown (may differ from the controller's nominal one).
    position_e : 3 floats
        Start position [m], z up; the vehicle starts at rest on the ground below it when
        ``position_e[2]`` equals ``ground_z_m``.
    yaw_rad : float
        Start yaw ψ [rad].
    ground_z_m : float
        Altitude of the ground [m].
    dt_s : float
        Fixed RK4 step [s] (1 ms).
    """

    def __init__(self, vehicle, position_e=(0.0, 0.0, 0.0), yaw_rad: float = 0.0,
                 ground_z_m: float = 0.0, dt_s: float = 1e-3) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise CopterlabError(f"plant step must be > 0 s, got {dt_s!r}")
        self.vehicle = vehicle
        self.n = vehicle.n_rotors
        self.dt_s = float(dt_s)
        self.ground_z_m = float(ground_z_m)
        q = (math.cos(0.5 * yaw_rad), 0.0, 0.0, math.sin(0.5 * yaw_rad))
        pos = np.asarray(position_e, dtype=float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise CopterlabError(f"position_e must be 3 finite numbers, got {position_e!r}")
        self.s = initial_state(self.n, position_e=pos, quaternion=q)
        self._p = plant_parameters(vehicle)
        self._M = np.ascontiguousarray(vehicle.mixer.matrix)
        self._work = np.empty((5, self.s.shape[0]))
        self._ah, self._af = (float(v) for v in lag_factors(self._p, self.dt_s))
        self._ds = np.empty(self.s.shape[0])
        self._dist = np.zeros(6)
        self._on_ground = np.array([1.0 if pos[2] <= self.ground_z_m else 0.0])
        self._out = np.zeros(N_OUT)
        self._w = np.zeros(self.n)
        self._alive = np.ones(self.n)
        self.failed_rotors: set[int] = set()
        self.time_s = 0.0
        self.touchdowns: list[Touchdown] = []
        self.weight_n = vehicle.weight_n
        g = vehicle.gravity_m_s2
        self._truth = ((0.0, 0.0, g), (0.0, 0.0, 0.0))
        self._kernel = self._kernel_tuple()

    # -- inputs ----------------------------------------------------------------------
    def set_disturbance(self, force_e=(0.0, 0.0, 0.0), torque_b=(0.0, 0.0, 0.0)) -> None:
        """External force on the centre of mass (Earth frame) [N] and torque (body) [N·m],
        held until changed (zeros to remove)."""
        self._dist[0:3] = force_e
        self._dist[3:6] = torque_b

    def set_payload_mass_kg(self, payload_kg: float) -> None:
        """Carry ``payload_kg`` [kg] at the centre of mass on top of the vehicle it was
        built with (0: the parcel released); takes effect from the next step."""
        base = getattr(self, "_base_vehicle", self.vehicle)
        self._base_vehicle = base
        self.vehicle = base.with_payload(float(payload_kg))
        self.payload_kg = float(payload_kg)
        self._p = plant_parameters(self.vehicle)
        self.weight_n = self.vehicle.weight_n
        self._kernel = self._kernel_tuple()

    def fail_rotor(self, index: int) -> None:
        """Rotor ``index`` (0-based) stops: its speed command is 0 from now on."""
        if not 0 <= index < self.n:
            raise CopterlabError(f"rotor index {index} outside 0..{self.n - 1}")
        self.failed_rotors.add(int(index))
        self._alive[int(index)] = 0.0

    def step(self, rotor_command_rad_s) -> Touchdown | None:
        """Advance one step with the rotor speed commands held [rad/s], shape (n,).

        The commands go to the first-order rotor lag unclipped below (0 stops a motor) and
        clipped at the vehicle's maximum speed. Returns the touchdown of this step, if any.
        """
        nb_plant_step(self.s, rotor_command_rad_s, self._kernel)
        return self.steps_done(1)

    def kernel_arrays(self) -> tuple:
        """The third argument of :func:`nb_plant_step` (the fields of :class:`PlantArrays`
        as a plain tuple), for :meth:`step` and for a compiled loop that steps the plant
        itself (then report with :meth:`steps_done`)."""
        return self._kernel

    def _kernel_tuple(self) -> tuple:
        return tuple(PlantArrays(self._alive, self._w, self._p, self._M, self.n, self.dt_s,
                                 self._ah, self._af, self._work, self._ds, self._dist,
                                 self.ground_z_m, self._on_ground, self._out))

    def steps_done(self, n_steps: int) -> Touchdown | None:
        """Book-keeping after ``n_steps`` steps of :func:`nb_plant_step` (by :meth:`step`
        or a compiled loop): the time, the truth of the last step, and its touchdown (a
        compiled loop stops after a touchdown, so only the last step can have one)."""
        for _ in range(n_steps):
            self.time_s += self.dt_s
        o = self._out.tolist()
        self._truth = ((o[0], o[1], o[2]), (o[3], o[4], o[5]))
        if o[O_TOUCHDOWN]:
            td = Touchdown(self.time_s, o[O_TD_VZ], o[O_TD_VH], o[O_TD_TILT])
            self.touchdowns.append(td)
            return td
        return None

    # -- truth -----------------------------------------------------------------------
    @property
    def specific_force_b(self) -> tuple[float, float, float]:
        """f_b = R_ebᵀ·(a_e + g·e3) after the last step [m/s²] (what an ideal
        accelerometer at the centre of mass reads)."""
        return self._truth[0]

    @property
    def omega_b(self) -> tuple[float, float, float]:
        """Body rate after the last step [rad/s]."""
        return self._truth[1]

    @property
    def position_e(self) -> np.ndarray:
        """[m], Earth frame, z up (a copy)."""
        return self.s[0:3].copy()

    @property
    def velocity_e(self) -> np.ndarray:
        """[m/s], Earth frame (a copy)."""
        return self.s[3:6].copy()

    @property
    def quaternion(self) -> np.ndarray:
        """[w, x, y, z] of R_eb (a copy)."""
        return self.s[6:10].copy()

    @property
    def R_eb(self) -> np.ndarray:
        """Body → Earth rotation (3, 3)."""
        return quat_to_matrix(self.s[6:10])

    @property
    def euler_rad(self) -> np.ndarray:
        """ZXY roll, pitch, yaw [rad]."""
        return quat_to_euler_zxy(self.s[6:10])

    @property
    def tilt_rad(self) -> float:
        """Angle of b3 from the vertical [rad]."""
        q = self.s
        return math.acos(min(max(1.0 - 2.0 * (q[7] * q[7] + q[8] * q[8]), -1.0), 1.0))

    @property
    def rotor_speed_rad_s(self) -> np.ndarray:
        """Rotor speeds [rad/s] (a copy)."""
        return self.s[N_BODY:].copy()

    @property
    def thrust_n(self) -> float:
        """Total rotor thrust Σ c_T·ω_i² [N]."""
        w = self.s[N_BODY:]
        return float(self._M[0] @ (w * np.abs(w)))

    @property
    def on_ground(self) -> bool:
        """True while resting on the ground."""
        return bool(self._on_ground[0])

    def finite(self) -> bool:
        """True if the state has no NaN/inf."""
        total = sum(self.s.tolist())  # NaN or inf anywhere makes the sum non-finite
        return math.isfinite(total) or bool(np.all(np.isfinite(self.s)))
