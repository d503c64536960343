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
from copterlab.numbers import is_integer, is_real
from copterlab.physics.coefficient_table import first_speed_root, table_coefficient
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


_PLAUSIBLE_MAX = {"mass_kg": 1e3, "arm_length_m": 10.0, "motor_time_constant_s": 10.0,
                  "gravity_m_s2": 100.0}
"""Upper ends of a vehicle's plausible ranges (SI): 1 t, 10 m arms, a 10 s motor lag (real
ones are 0.02-0.2 s), 100 m/s² gravity. Beyond them a flight is refused, not integrated
into NaN or a run that never ends."""


@dataclass(frozen=True)
class RotorCoefficientTable:
    """Rotor thrust and torque coefficients tabulated against the rotor speed (SI).

    f = k_T(ω)·ω², τ = k_M(ω)·ω² per rotor; between the points k_T and k_M are linear in ω,
    outside the table they keep the end values (:mod:`copterlab.physics.coefficient_table`).
    From a propeller's C_T(ω), C_M(ω) (eq 3.5, rev/s convention):
    k_T = C_T·ρ·D⁴/(2π)², k_M = C_M·ρ·D⁵/(2π)² (:meth:`from_propeller`).

    Attributes
    ----------
    speed_rad_s : tuple of floats
        Table speeds ω_j [rad/s], strictly increasing, > 0 (one point: constant).
    thrust_coefficient_n_s2 : tuple of floats
        k_T(ω_j) [N/(rad/s)²], > 0.
    torque_coefficient_nm_s2 : tuple of floats
        k_M(ω_j) [N·m/(rad/s)²], > 0.
    """

    speed_rad_s: tuple[float, ...]
    thrust_coefficient_n_s2: tuple[float, ...]
    torque_coefficient_nm_s2: tuple[float, ...]

    def __post_init__(self) -> None:
        cols = {}
        for name in ("speed_rad_s", "thrust_coefficient_n_s2", "torque_coefficient_nm_s2"):
            try:
                v = tuple(float(x) for x in np.asarray(getattr(self, name), float).reshape(-1))
            except (TypeError, ValueError):
                raise CopterlabError(f"RotorCoefficientTable: {name} must be numbers, got "
                                     f"{getattr(self, name)!r}") from None
            if not v or not all(math.isfinite(x) and x > 0 for x in v):
                raise CopterlabError(f"RotorCoefficientTable: {name} must be finite values "
                                     f"> 0 (at least one), got {getattr(self, name)!r}")
            cols[name] = v
            object.__setattr__(self, name, v)
        k = len(cols["speed_rad_s"])
        if len(cols["thrust_coefficient_n_s2"]) != k or len(cols["torque_coefficient_nm_s2"]) != k:
            raise CopterlabError("RotorCoefficientTable: speed_rad_s, thrust_coefficient_n_s2 "
                                 "and torque_coefficient_nm_s2 must have the same length")
        s = cols["speed_rad_s"]
        if any(b <= a for a, b in zip(s[:-1], s[1:], strict=True)):
            raise CopterlabError(f"RotorCoefficientTable: speed_rad_s must strictly "
                                 f"increase, got {s!r}")

    @classmethod
    def from_propeller(cls, speed_rad_s, thrust_coeff, torque_coeff, air_density_kg_m3: float,
                       diameter_m: float) -> RotorCoefficientTable:
        """From C_T(ω), C_M(ω) of eq 3.5 (rev/s convention) at air density ρ [kg/m³] and
        diameter D [m]: the propeller model's thrust and torque at ω = 1 rad/s per point
        (``physics.propeller.thrust/torque``), so k_T(ω)·ω² is the propeller's thrust."""
        from copterlab.physics import propeller as _propeller

        ct = np.asarray(thrust_coeff, float)
        cm = np.asarray(torque_coeff, float)
        return cls(tuple(np.asarray(speed_rad_s, float).reshape(-1)),
                   tuple(np.asarray(_propeller.thrust(ct, air_density_kg_m3, 1.0,
                                                      diameter_m)).reshape(-1)),
                   tuple(np.asarray(_propeller.torque(cm, air_density_kg_m3, 1.0,
                                                      diameter_m)).reshape(-1)))

    @property
    def count(self) -> int:
        """Number of points (1: constant coefficients)."""
        return len(self.speed_rad_s)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(speeds, k_T, k_M) as float arrays, shape (count,) each."""
        return (np.array(self.speed_rad_s), np.array(self.thrust_coefficient_n_s2),
                np.array(self.torque_coefficient_nm_s2))

    def thrust_coefficient_at(self, speed_rad_s: float) -> float:
        """k_T(|ω|) [N/(rad/s)²]."""
        s, kt, _ = self.arrays()
        return float(table_coefficient(abs(float(speed_rad_s)), s, kt, self.count))

    def torque_coefficient_at(self, speed_rad_s: float) -> float:
        """k_M(|ω|) [N·m/(rad/s)²]."""
        s, _, km = self.arrays()
        return float(table_coefficient(abs(float(speed_rad_s)), s, km, self.count))

    def speed_for_thrust(self, thrust_n: float) -> float:
        """ω ≥ 0 with k_T(ω)·ω² = T, the first root from rest [rad/s]
        (:func:`copterlab.physics.coefficient_table.first_speed_root` with a = 0, b = 1:
        the root of ``speed_for_thrust_table`` with k_T in place of C_T·ρ·D⁴/(2π)²)."""
        s, kt, _ = self.arrays()
        return float(first_speed_root(0.0, 1.0, float(thrust_n), s, kt, self.count))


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
        c_T in f_i = c_T·ω_i² [N/(rad/s)²]. With a ``rotor_table`` this is the *nominal*
        constant the controller is tuned with (its mixer), not the plant's.
    torque_coefficient_nm_s2 : float
        c_M in τ_i = s_i·c_M·ω_i² [N·m/(rad/s)²] (nominal with a ``rotor_table``).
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
    rotor_table : RotorCoefficientTable or None
        Measured k_T(ω), k_M(ω) of the plant's rotors: f_i = k_T(ω_i)·ω_i²,
        τ_i = s_i·k_M(ω_i)·ω_i². ``None`` (default): the constants above. A one-point
        table is a constant and must equal them. The controller
        never sees the table (:meth:`nominal`); :meth:`with_rotor_table` sets the nominal
        constants to the table's values at hover.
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
    rotor_table: RotorCoefficientTable | None = None

    def __post_init__(self) -> None:
        def bad(field: str, why: str) -> CopterlabError:
            return CopterlabError(f"Vehicle {self.name!r}: {field} {why}")

        for field in ("mass_kg", "arm_length_m", "thrust_coefficient_n_s2",
                      "torque_coefficient_nm_s2", "rotor_speed_max_rad_s",
                      "motor_time_constant_s", "gravity_m_s2"):
            v = getattr(self, field)
            if not (is_real(v) and math.isfinite(v) and v > 0):
                raise bad(field, f"must be a finite number > 0, got {v!r}")
            if field in _PLAUSIBLE_MAX and v > _PLAUSIBLE_MAX[field]:
                raise bad(field, f"{v:g} is beyond the plausible range (at most "
                                 f"{_PLAUSIBLE_MAX[field]:g})")
            object.__setattr__(self, field, float(v))  # numpy scalars: a plain float
        J = tuple(float(j) for j in self.inertia_kg_m2)
        if len(J) != 3 or not all(math.isfinite(j) and j > 0 for j in J):
            raise bad("inertia_kg_m2",
                      f"must be three finite values > 0, got {self.inertia_kg_m2!r}")
        object.__setattr__(self, "inertia_kg_m2", J)
        if self.layout not in ("x", "+"):
            raise bad("layout", f"must be 'x' or '+', got {self.layout!r}")
        if not is_integer(self.n_rotors) or self.n_rotors < 3 or self.n_rotors % 2:
            raise bad("n_rotors", f"must be an even integer ≥ 4, got {self.n_rotors!r}")
        object.__setattr__(self, "n_rotors", int(self.n_rotors))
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
        if self.rotor_table is not None and not isinstance(self.rotor_table,
                                                           RotorCoefficientTable):
            raise bad("rotor_table", f"must be a RotorCoefficientTable or None, got "
                                     f"{type(self.rotor_table).__name__}")
        if self.rotor_table is not None and self.rotor_table.count == 1 and (
                self.rotor_table.thrust_coefficient_n_s2[0] != self.thrust_coefficient_n_s2
                or self.rotor_table.torque_coefficient_nm_s2[0] != self.torque_coefficient_nm_s2):
            raise bad("rotor_table", "of one point is a constant: give its values as "
                                     "thrust_coefficient_n_s2 and torque_coefficient_nm_s2 "
                                     "(or use with_rotor_table)")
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
    def has_rotor_table(self) -> bool:
        """True if the plant's rotors follow a tabulated k_T(ω), k_M(ω) of two or more
        points (a one-point table acts as constants)."""
        return self.rotor_table is not None and self.rotor_table.count > 1

    def thrust_coefficient_at(self, speed_rad_s: float) -> float:
        """The plant's k_T at a rotor speed: the table's, else c_T [N/(rad/s)²]."""
        if self.rotor_table is None:
            return self.thrust_coefficient_n_s2
        return self.rotor_table.thrust_coefficient_at(speed_rad_s)

    def torque_coefficient_at(self, speed_rad_s: float) -> float:
        """The plant's k_M at a rotor speed: the table's, else c_M [N·m/(rad/s)²]."""
        if self.rotor_table is None:
            return self.torque_coefficient_nm_s2
        return self.rotor_table.torque_coefficient_at(speed_rad_s)

    @property
    def max_thrust_n(self) -> float:
        """Total thrust with every rotor at its maximum speed, n·k_T(ω_max)·ω_max² [N]."""
        w = self.rotor_speed_max_rad_s
        return self.n_rotors * self.thrust_coefficient_at(w) * w**2

    @property
    def min_thrust_n(self) -> float:
        """Total thrust with every rotor at its minimum speed [N]."""
        w = self.rotor_speed_min_rad_s
        return self.n_rotors * self.thrust_coefficient_at(w) * w**2

    @property
    def max_torque_xy_nm(self) -> float:
        """Roll/pitch torque bound f_max·d (Table 25's τ_max,xy = 68.9839 N × 0.1829 m) [N·m]."""
        return self.max_thrust_n * self.arm_length_m

    @property
    def max_torque_z_nm(self) -> float:
        """Yaw torque bound: half the rotors at full speed, (n/2)·k_M(ω_max)·ω_max²
        (Table 25's τ_max,z = 0.6787 N·m) [N·m]."""
        w = self.rotor_speed_max_rad_s
        return 0.5 * self.n_rotors * self.torque_coefficient_at(w) * w**2

    @property
    def hover_rotor_speed_rad_s(self) -> float:
        """Rotor speed at which the n rotors carry the weight [rad/s]: √(m·g/(n·c_T)), or
        with a table the first root of n·k_T(ω)·ω² = m·g
        (:meth:`RotorCoefficientTable.speed_for_thrust`)."""
        if not self.has_rotor_table:
            return math.sqrt(self.weight_n / (self.n_rotors * self.thrust_coefficient_n_s2))
        return self.rotor_table.speed_for_thrust(self.weight_n / self.n_rotors)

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

    def nominal(self) -> Vehicle:
        """The vehicle as its controller models it: the constant c_T, c_M, no table.

        A flight controller does not know a measured table: its allocation, thrust and
        torque limits and hover-thrust estimate use the nominal constants (set to the
        table's values at hover by :meth:`with_rotor_table`, what an engineer tunes
        against). Without a table this is the vehicle itself.
        """
        if self.rotor_table is None:
            return self
        try:
            return dataclasses.replace(self, rotor_table=None)
        except CopterlabError as exc:
            raise CopterlabError(f"{exc} (with the nominal constants c_T, c_M that the "
                                 f"controller uses instead of the rotor table)") from None

    def with_rotor_table(self, table: RotorCoefficientTable | None,
                         nominal_at_hover: bool = True) -> Vehicle:
        """A copy whose rotors follow ``table`` (``None``: constants again).

        With ``nominal_at_hover`` the nominal c_T, c_M (the controller's) become the table's
        k_T, k_M at the hover speed of this mass, n·k_T(ω_h)·ω_h² = m·g; otherwise they are
        kept.
        """
        if table is not None and table.count == 1 and nominal_at_hover:
            return dataclasses.replace(
                self, rotor_table=table, thrust_coefficient_n_s2=table.thrust_coefficient_n_s2[0],
                torque_coefficient_nm_s2=table.torque_coefficient_nm_s2[0])
        v = dataclasses.replace(self, rotor_table=table)
        if table is None or not nominal_at_hover:
            return v
        w_h = v.hover_rotor_speed_rad_s
        return dataclasses.replace(v, thrust_coefficient_n_s2=v.thrust_coefficient_at(w_h),
                                   torque_coefficient_nm_s2=v.torque_coefficient_at(w_h))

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
