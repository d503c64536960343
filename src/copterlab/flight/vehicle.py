"""Vehicle parameters of a multicopter (thesis Table 25) as a frozen dataclass.

Frames and numbering (docs/flight.md, docs/frames.md): body x forward, y left, z up (b3
along the thrust). Rotor ``i`` (0-based in code, printed 1-based in the docs) sits at
azimuth α_i, measured from body +x towards body +y, at distance ``arm_length_m`` from the
centre of mass:

* ``"x"`` layout: α_i = π/n + 2π·i/n (quadrotor: 45°, 135°, 225°, 315°),
* ``"+"`` layout: α_i = 2π·i/n (quadrotor: 0°, 90°, 180°, 270°).

Spin sign ``s_i`` is the sign of the rotor's reaction (drag) torque on the body about b3:
``s_i = +1`` for a rotor that turns clockwise seen from above. The default alternates
``+1, −1, +1, …`` so that neighbours turn opposite ways (rotors 1 and 3 of a quadrotor
clockwise, 2 and 4 counter-clockwise).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from copterlab.errors import CopterlabError
from copterlab.physics.constants import GRAVITY
from copterlab.units import RPM

THESIS_THRUST_COEFFICIENT_N_RPM2 = 1.4865e-7
"""c_T of eq 4.23 [N/rpm²]."""
THESIS_TORQUE_COEFFICIENT_NM_RPM2 = 2.925e-9
"""c_M of eq 4.23 [N·m/rpm²]."""
THESIS_MAX_THRUST_N = 68.9839
"""f_max of Table 25, total over the four rotors [N]."""
THESIS_MIN_THRUST_N = 1.4554
"""f_min of Table 25, total over the four rotors [N]."""
THESIS_MAX_TORQUE_XY_NM = 12.6172
"""τ_max,xy of Table 25 [N·m]."""
THESIS_MAX_TORQUE_Z_NM = 0.6787
"""τ_max,z of Table 25 [N·m]."""
THESIS_MAX_TILT_RAD = 1.4299
"""θ_max of Table 25 [rad] (a propulsion figure, not a control limit)."""


@dataclass(frozen=True)
class Vehicle:
    """Rigid-body and rotor parameters of an n-rotor multicopter, SI.

    Attributes
    ----------
    mass_kg : float
        Total mass m [kg] (eq 2.13).
    inertia_kg_m2 : tuple of 3 floats
        Diagonal of the inertia J = diag(J_xx, J_yy, J_zz) about the body axes [kg·m²].
    arm_length_m : float
        Distance d from the centre of mass to each rotor axis [m].
    layout : str
        ``"x"`` or ``"+"`` (rotor azimuths, module docstring).
    n_rotors : int
        Number of rotors, an even n ≥ 4 (4 quadrotor, 6 hexacopter, 8 octocopter). Fixed
        rotors of alternating spin can control yaw only when n is even; a tricopter needs a
        tilting tail rotor, which this model does not have (its 4×3 mixer cannot reach
        every thrust and torque), so n = 3 is refused.
    spin : tuple of n ints or None
        s_i = ±1, sign of rotor i's reaction torque about b3 (+1: rotor turns clockwise
        seen from above). ``None`` gives the alternating default +1, −1, …
    thrust_coefficient_n_s2 : float
        c_T in f_i = c_T·ω_i² [N/(rad/s)²].
    torque_coefficient_nm_s2 : float
        c_M in τ_i = s_i·c_M·ω_i² [N·m/(rad/s)²].
    rotor_speed_min_rad_s, rotor_speed_max_rad_s : float
        Limits of each rotor's speed [rad/s].
    motor_time_constant_s : float
        T_m of the first-order rotor lag dω/dt = (ω_d − ω)/T_m [s].
    gravity_m_s2 : float
        g [m/s²].
    drag_coefficient_n_s_m : float
        Optional linear body drag, force −c·v_e [N/(m/s)]; 0 = none (the thesis has none).
    name : str
        Label used in reports.
    """

    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    arm_length_m: float
    layout: str = "x"
    n_rotors: int = 4
    spin: tuple[int, ...] | None = None
    thrust_coefficient_n_s2: float = THESIS_THRUST_COEFFICIENT_N_RPM2 / RPM**2
    torque_coefficient_nm_s2: float = THESIS_TORQUE_COEFFICIENT_NM_RPM2 / RPM**2
    rotor_speed_min_rad_s: float = 0.0
    rotor_speed_max_rad_s: float = 1200.0
    motor_time_constant_s: float = 0.09
    gravity_m_s2: float = GRAVITY
    drag_coefficient_n_s_m: float = 0.0
    name: str = "vehicle"

    def __post_init__(self) -> None:
        def bad(field: str, why: str) -> CopterlabError:
            return CopterlabError(f"Vehicle {self.name!r}: {field} {why}")

        for field in ("mass_kg", "arm_length_m", "thrust_coefficient_n_s2",
                      "torque_coefficient_nm_s2", "rotor_speed_max_rad_s",
                      "motor_time_constant_s", "gravity_m_s2"):
            v = getattr(self, field)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise bad(field, f"must be a finite number > 0, got {v!r}")
        J = tuple(float(j) for j in self.inertia_kg_m2)
        if len(J) != 3 or not all(math.isfinite(j) and j > 0 for j in J):
            raise bad("inertia_kg_m2",
                      f"must be three finite values > 0, got {self.inertia_kg_m2!r}")
        object.__setattr__(self, "inertia_kg_m2", J)
        if self.layout not in ("x", "+"):
            raise bad("layout", f"must be 'x' or '+', got {self.layout!r}")
        if not isinstance(self.n_rotors, int) or self.n_rotors < 3 or self.n_rotors % 2:
            raise bad("n_rotors", f"must be an even integer ≥ 4, got {self.n_rotors!r}")
        spin = self.spin
        if spin is None:
            spin = tuple(1 if i % 2 == 0 else -1 for i in range(self.n_rotors))
        spin = tuple(int(s) for s in spin)
        if len(spin) != self.n_rotors or any(s not in (1, -1) for s in spin):
            raise bad("spin", f"must be {self.n_rotors} values of +1 or -1, got {self.spin!r}")
        object.__setattr__(self, "spin", spin)
        if not (math.isfinite(self.rotor_speed_min_rad_s) and
                0 <= self.rotor_speed_min_rad_s < self.rotor_speed_max_rad_s):
            raise bad("rotor_speed_min_rad_s",
                      f"must be in [0, rotor_speed_max_rad_s), got {self.rotor_speed_min_rad_s!r}")
        if not (math.isfinite(self.drag_coefficient_n_s_m) and self.drag_coefficient_n_s_m >= 0):
            raise bad("drag_coefficient_n_s_m", f"must be ≥ 0, got {self.drag_coefficient_n_s_m!r}")
        if self.max_thrust_n <= self.mass_kg * self.gravity_m_s2:
            raise bad("rotor_speed_max_rad_s",
                      f"gives a maximum thrust of {self.max_thrust_n:.3f} N, not above the "
                      f"weight {self.mass_kg * self.gravity_m_s2:.3f} N: the vehicle cannot hover")

    # ------------------------------------------------------------------ derived
    @property
    def rotor_azimuths_rad(self) -> np.ndarray:
        """α_i [rad], shape (n,), from body +x towards +y (module docstring)."""
        n = self.n_rotors
        offset = math.pi / n if self.layout == "x" else 0.0
        return offset + 2.0 * math.pi * np.arange(n) / n

    @property
    def rotor_positions_b(self) -> np.ndarray:
        """Rotor hub positions in the body frame [m], shape (n, 3)."""
        a = self.rotor_azimuths_rad
        d = self.arm_length_m
        return np.stack([d * np.cos(a), d * np.sin(a), np.zeros_like(a)], axis=1)

    @property
    def spin_signs(self) -> np.ndarray:
        """s_i as float array, shape (n,)."""
        return np.asarray(self.spin, dtype=np.float64)

    @property
    def weight_n(self) -> float:
        """m·g [N]."""
        return self.mass_kg * self.gravity_m_s2

    @property
    def max_thrust_n(self) -> float:
        """Total thrust with every rotor at its maximum speed [N]."""
        return self.n_rotors * self.thrust_coefficient_n_s2 * self.rotor_speed_max_rad_s**2

    @property
    def min_thrust_n(self) -> float:
        """Total thrust with every rotor at its minimum speed [N]."""
        return self.n_rotors * self.thrust_coefficient_n_s2 * self.rotor_speed_min_rad_s**2

    @property
    def max_torque_xy_nm(self) -> float:
        """Roll/pitch torque bound f_max·d (Table 25's τ_max,xy = 68.9839 N × 0.1829 m) [N·m]."""
        return self.max_thrust_n * self.arm_length_m

    @property
    def max_torque_z_nm(self) -> float:
        """Yaw torque bound: half the rotors at full speed, (n/2)·c_M·ω_max²
        (Table 25's τ_max,z = 0.6787 N·m) [N·m]."""
        return 0.5 * self.n_rotors * self.torque_coefficient_nm_s2 * self.rotor_speed_max_rad_s**2

    @property
    def hover_rotor_speed_rad_s(self) -> float:
        """Rotor speed at which the n rotors carry the weight, √(m·g/(n·c_T)) [rad/s]."""
        return math.sqrt(self.weight_n / (self.n_rotors * self.thrust_coefficient_n_s2))

    @property
    def mixer(self):
        """The :class:`~copterlab.flight.mixer.Mixer` of this geometry."""
        from copterlab.flight.mixer import Mixer

        return Mixer.from_vehicle(self)

    # ------------------------------------------------------------------ variants
    def with_payload(self, payload_kg: float) -> Vehicle:
        """The vehicle carrying a point-mass payload at its centre of mass.

        The mass grows by ``payload_kg``; the inertia is unchanged (a point mass at the
        centre adds no moment of inertia) and so is the geometry.
        """
        if not (math.isfinite(payload_kg) and payload_kg >= 0):
            raise CopterlabError(f"payload_kg must be ≥ 0, got {payload_kg!r}")
        return dataclasses.replace(self, mass_kg=self.mass_kg + float(payload_kg))

    def replace(self, **changes) -> Vehicle:
        """A copy with some fields changed (validated again). Changing ``n_rotors``
        without giving ``spin`` resets the spin directions to the alternating default."""
        if "n_rotors" in changes and "spin" not in changes:
            changes["spin"] = None
        return dataclasses.replace(self, **changes)


def thesis_vehicle() -> Vehicle:
    """The thesis quadrotor of Table 25 (eqs 4.23, 4.36).

    m = 1.3420 kg, J = diag(0.0034, 0.0054, 0.0050) kg·m², arm l = 182.9 mm, X layout,
    c_T = 1.4865e-7 N/rpm², c_M = 2.925e-9 N·m/rpm² converted to rad/s, T_m = 0.09 s.
    The rotor speed limits are those at which the four rotors give Table 25's f_max =
    68.9839 N and f_min = 1.4554 N: ω = √(f/(4·c_T)), i.e. 10 772 rpm and 1 565 rpm.
    """
    c_t = THESIS_THRUST_COEFFICIENT_N_RPM2 / RPM**2
    return Vehicle(
        mass_kg=1.3420,
        inertia_kg_m2=(0.0034, 0.0054, 0.0050),
        arm_length_m=0.1829,
        layout="x",
        n_rotors=4,
        thrust_coefficient_n_s2=c_t,
        torque_coefficient_nm_s2=THESIS_TORQUE_COEFFICIENT_NM_RPM2 / RPM**2,
        rotor_speed_min_rad_s=math.sqrt(THESIS_MIN_THRUST_N / (4 * c_t)),
        rotor_speed_max_rad_s=math.sqrt(THESIS_MAX_THRUST_N / (4 * c_t)),
        motor_time_constant_s=0.09,
        gravity_m_s2=GRAVITY,
        name="thesis quadrotor (Table 25)",
    )
