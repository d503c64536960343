"""A flyable vehicle from a design build (battery, ESC, motor, propeller, n rotors).

Everything comes from the design model (:mod:`copterlab.design.evaluate`) so that flight
and design describe the same machine (docs/mission.md, "Vehicle from a build"):

* mass: the design take-off mass m (program mass model by default) plus the payload;
* inertia: the design's mass split into point masses and the airframe plate
  (:func:`inertia_estimate`);
* c_T, c_M [N/(rad/s)², N·m/(rad/s)²]: the propeller model's thrust and torque at
  ω = 1 rad/s, T = C_T·ρ·(ω/2π)²·D⁴ (eq 3.5), so c_T·ω² is exactly the design thrust;
* rotor speed limits: 0 and the full-throttle speed at the nominal battery voltage
  (:func:`copterlab.physics.powertrain.full_throttle_speed`), capped at the motor's
  N_max; in the mission loop the upper limit falls with the terminal voltage;
* a measured propeller (``DesignOptions.propeller_coefficients`` "measured" or "auto" and a
  catalog table, :func:`copterlab.measured.measured_propeller.design_coefficients`): the
  plant's rotors follow k_T(ω) = C_T(ω)·ρ·D⁴/(2π)², k_M(ω) = C_M(ω)·ρ·D⁵/(2π)²
  (``Vehicle.rotor_table``), the nominal c_T, c_M (the controller's) are the table's
  values at the design hover speed, and the full-throttle speed is the root with C_M(ω)
  (:func:`copterlab.physics.coefficient_table.full_throttle_speed_table`);
* the frontal area S of eqs 3.10, 3.11 for body drag, and the motor lag T_m (a parameter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from copterlab.design.options import DesignOptions
from copterlab.errors import CopterlabError
from copterlab.mission.flight_adapter import RotorCoefficientTable, Vehicle
from copterlab.physics import propeller as _propeller
from copterlab.physics.coefficient_table import full_throttle_speed_table, table_coefficient
from copterlab.physics.powertrain import full_throttle_speed
from copterlab.units import MINUTE, RPM

THESIS_BEST_QUAD = (32, 1, 37, 20)
"""The thesis's best quadrotor by the criterion P (battery, ESC, motor, propeller)."""


@dataclass(frozen=True)
class InertiaEstimate:
    """Diagonal inertia of a build and the masses it was built from.

    Attributes
    ----------
    inertia_kg_m2 : tuple of 3 floats
        J_xx, J_yy, J_zz about the body axes through the centre [kg·m²].
    rotor_point_mass_kg : float
        Mass at each rotor position, mass_factor·(m_motor + m_propeller) [kg].
    centre_mass_kg : float
        Point mass at the centre, mass_factor·(m_battery + n·m_esc) + payload [kg].
    airframe_mass_kg : float
        m_af of the plate arms (eqs 3.7, 3.8, 3.9) [kg].
    arm_length_m, arm_width_m, arm_thickness_m : float
        R (eq 3.6), l = D/8, d [m].
    rotors : int
        n.
    source : str
        ``"formula"``: point masses and plate arms (:func:`inertia_estimate`);
        ``"generated"``: the parametric frame's pieces and the components at their
        positions, about the centre of mass (:mod:`copterlab.airframe`); the diagonal of
        that tensor (its products of inertia vanish by the frame's symmetry).
    """

    inertia_kg_m2: tuple[float, float, float]
    rotor_point_mass_kg: float
    centre_mass_kg: float
    airframe_mass_kg: float
    arm_length_m: float
    arm_width_m: float
    arm_thickness_m: float
    rotors: int
    source: str = "formula"

    @property
    def label(self) -> str:
        """``J = (0.00362, 0.00440, 0.00769) kg·m² (generated frame)``."""
        j = ", ".join(f"{x:.5f}" for x in self.inertia_kg_m2)
        what = "generated frame" if self.source == "generated" else "formula: point masses " \
            "and plate arms"
        return f"J = ({j}) kg·m² ({what})"

    @property
    def total_mass_kg(self) -> float:
        """m_af + n·m_r + m_centre, equal to the design mass (plus payload) [kg]."""
        return self.airframe_mass_kg + self.rotors * self.rotor_point_mass_kg + self.centre_mass_kg


def inertia_estimate(rotors: int, arm_length_m: float, arm_width_m: float,
                     arm_thickness_m: float, airframe_mass_kg: float,
                     rotor_point_mass_kg: float, layout: str = "x") -> tuple[float, float, float]:
    """Diagonal inertia of an n-rotor build [kg·m²] (docs/mission.md).

    Rotor i (motor and propeller) is a point mass m_r at r_i = R·(cos α_i, sin α_i, 0);
    battery, ESCs and payload are a point mass at the centre (no inertia); the frame is
    n rectangular plate arms of length R, width l and thickness d (the volume of eq 3.8
    without its small l² overlap term), each of mass m_af/n, from the centre to a rotor:

    * rotor masses: J_xx = Σ m_r·R²·sin²α_i, J_yy = Σ m_r·R²·cos²α_i, J_zz = n·m_r·R²;
    * arm i about the centre: in its own axes (along, across, normal) a plate from 0 to R
      has J_along = m_a·(l² + d²)/12, J_across = m_a·(R²/3 + d²/12),
      J_normal = m_a·(R²/3 + l²/12); rotated by α_i about z.

    For a symmetric layout (n ≥ 3 equally spaced) Σ sin²α_i = Σ cos²α_i = n/2, so
    J_xx = J_yy = n·m_r·R²/2 + m_af·(R²/6 + l²/24 + d²/12) and
    J_zz = n·m_r·R² + m_af·(R²/3 + l²/12).

    Parameters
    ----------
    rotors : int
        n.
    arm_length_m, arm_width_m, arm_thickness_m : float
        R, l, d [m].
    airframe_mass_kg : float
        m_af [kg].
    rotor_point_mass_kg : float
        m_r per rotor [kg].
    layout : {"x", "+"}
        Rotor azimuths as in :class:`copterlab.flight.vehicle.Vehicle`.
    """
    n = int(rotors)
    offset = math.pi / n if layout == "x" else 0.0
    alpha = offset + 2.0 * np.pi * np.arange(n) / n
    s2, c2 = np.sin(alpha) ** 2, np.cos(alpha) ** 2
    R, w, d = arm_length_m, arm_width_m, arm_thickness_m
    ma = airframe_mass_kg / n
    j_along = ma * (w * w + d * d) / 12.0
    j_across = ma * (R * R / 3.0 + d * d / 12.0)
    j_normal = ma * (R * R / 3.0 + w * w / 12.0)
    # arm along (cos α, sin α): about body x the along-axis weight is cos²α, across sin²α
    jxx = float(np.sum(rotor_point_mass_kg * R * R * s2 + j_along * c2 + j_across * s2))
    jyy = float(np.sum(rotor_point_mass_kg * R * R * c2 + j_along * s2 + j_across * c2))
    jzz = float(n * (rotor_point_mass_kg * R * R + j_normal))
    return (jxx, jyy, jzz)


@dataclass(frozen=True)
class BuildVehicle:
    """A build turned into a vehicle, with the powertrain the mission loop drains.

    Attributes
    ----------
    vehicle : Vehicle
        The flyable vehicle *without* payload (mass = design mass m).
    rotors, battery, esc, motor, propeller : int
        The build (1-based catalog ids).
    options : DesignOptions
        Design options (atmosphere, BMCF, I_other, mass model).
    air_density_kg_m3 : float
        ρ of the design atmosphere (eq 3.2), also used in flight [kg/m³].
    diameter_m : float
        Propeller diameter D [m].
    thrust_coeff, torque_coeff : float
        C_T, C_M of eqs 3.3, 3.4, 3.5 (rev/s convention) [-]; with a measured table their values
        at the design hover speed (the nominal ones).
    coefficient_table : tuple of three tuples, or None
        The measured propeller (speeds [rad/s], C_T(ω), C_M(ω)) the plant and the energy
        chain follow; None for constant coefficients.
    propeller_source : str
        Where C_T, C_M come from: ``"formula"`` (the formula with
        ``options.propeller_constants``), ``"refit"``, ``"fitted"`` or ``"measured"``.
    back_emf_constant_v_s_rad, torque_constant_nm_a : float
        K_E [V·s/rad], K_T [N·m/A] (eq 3.12).
    no_load_current_a, motor_resistance_ohm, motor_max_speed_rad_s : float
        I_m0 [A], R_m [Ω], N_max [rad/s].
    esc_resistance_ohm : float
        R_e [Ω].
    battery_voltage_v, battery_resistance_ohm, capacity_mah : float
        U_b (open-circuit, constant) [V], R_b [Ω], C_b [mAh].
    frontal_area_m2 : float
        S of eqs 3.10, 3.11 [m²].
    full_throttle_speed_rad_s : float
        ω_f at U_b (eq of metric 2) [rad/s].
    inertia : InertiaEstimate
    hover_current_a, hover_endurance_s : float
        The design model's battery current and endurance at hover without payload
        [A], [s] (:func:`copterlab.design.evaluate.evaluate_build`).
    design : object
        The :class:`~copterlab.design.evaluate.BuildPerformance` of the build.
    powertrain : object
        Its :class:`~copterlab.design.evaluate.PowertrainParameters` (0-d arrays), for the
        static estimates of :mod:`copterlab.mission.radius`.
    """

    vehicle: Vehicle
    rotors: int
    battery: int
    esc: int
    motor: int
    propeller: int
    options: DesignOptions
    air_density_kg_m3: float
    diameter_m: float
    thrust_coeff: float
    torque_coeff: float
    coefficient_table: tuple | None
    propeller_source: str
    back_emf_constant_v_s_rad: float
    torque_constant_nm_a: float
    no_load_current_a: float
    motor_resistance_ohm: float
    motor_max_speed_rad_s: float
    esc_resistance_ohm: float
    battery_voltage_v: float
    battery_resistance_ohm: float
    capacity_mah: float
    frontal_area_m2: float
    full_throttle_speed_rad_s: float
    inertia: InertiaEstimate
    hover_current_a: float
    hover_endurance_s: float
    design: object
    powertrain: object
    esc_switching_coeff: float = 0.0

    @property
    def mass_kg(self) -> float:
        """Take-off mass without payload [kg]."""
        return self.vehicle.mass_kg

    @property
    def label(self) -> str:
        """``rotors=4,battery=32,esc=1,motor=37,propeller=20``."""
        return (f"rotors={self.rotors},battery={self.battery},esc={self.esc},"
                f"motor={self.motor},propeller={self.propeller}")

    def summary_lines(self, payload_kg: float) -> list[str]:
        """The vehicle, its design figures and its battery, as ``copterlab mission`` prints
        them under the build's line (each line indented by two spaces)."""
        from copterlab.mission.energy import EnergyParameters, sagged_full_throttle
        from copterlab.units import RPM

        v, d = self.vehicle, self.design
        table = (f" (nominal: the measured table at hover, {v.rotor_table.count} points)"
                 if v.has_rotor_table else "")
        lines = [
            f"  vehicle: m = {v.mass_kg:.4f} kg + payload {payload_kg:g} kg, "
            f"J = ({v.inertia_kg_m2[0]:.5f}, {v.inertia_kg_m2[1]:.5f}, "
            f"{v.inertia_kg_m2[2]:.5f}) kg·m², arm {v.arm_length_m * 1e3:.1f} mm, "
            f"c_T = {v.thrust_coefficient_n_s2:.4e} N/(rad/s)², "
            f"c_M = {v.torque_coefficient_nm_s2:.4e} N·m/(rad/s)²" + table,
            f"  design: hover {d.hover_endurance_min:.2f} min at {self.hover_current_a:.2f} A, "
            f"full throttle {self.full_throttle_speed_rad_s / RPM:,.0f} rpm, payload "
            f"{d.payload_kg:.3f} kg, Z_max {d.max_distance_m:,.0f} m"]
        energy = EnergyParameters.from_build(self)
        sag = sagged_full_throttle(energy, self.rotors)
        lines.append(f"  with battery sag at full throttle ({sag.battery_current_a:.0f} A, "
                     f"{sag.terminal_voltage_v:.2f} V): payload "
                     f"{sag.payload_kg(self.rotors, self.mass_kg, self.options.gravity_m_s2):.3f}"
                     f" kg")
        if energy.voltage_curve:
            cells, _ = energy.curve_constants
            u_full = energy.open_circuit_voltage_at(0.0)
            u_low = energy.open_circuit_voltage_at(energy.usable_charge_c)
            lines.append(f"  battery: LiPo charge curve, {cells} cells, U_oc {u_full:.2f} V "
                         f"full to {u_low:.2f} V at the minimum charge (mean "
                         f"{self.battery_voltage_v:g} V)")
        else:
            why = ("thesis mode" if self.options.mode == "thesis" else
                   "no LiPo charge curve has this nominal voltage per cell")
            lines.append(f"  battery: constant open-circuit voltage "
                         f"{self.battery_voltage_v:g} V ({why})")
        return lines


def _f(x) -> float:
    return float(np.asarray(x).reshape(-1)[0])


def _build_inertia(catalog, build, rotors, layout, options, airframe_mass_kg, diameter_m,
                   mass_kg):
    """The inertia of a build (:class:`InertiaEstimate`): the generated frame's
    (``options.frame == "generated"``) or the estimate from the arm length and the mass split
    of the design's total mass (program model or eq 3.19); ``build`` is (battery, ESC,
    motor, propeller)."""
    battery, esc, motor, propeller = build
    mf = options.airframe_constants.mass_factor
    m_p = float(catalog.propellers.loc[int(propeller), "mass_kg"])
    m_m = float(catalog.motors.loc[int(motor), "mass_kg"])
    m_e = float(catalog.escs.loc[int(esc), "mass_kg"])
    m_b = float(catalog.batteries.loc[int(battery), "mass_kg"])
    m_rotor = mf * (m_m + m_p)
    m_centre = (mf if options.battery_in_factor else 1.0) * m_b + mf * rotors * m_e
    from copterlab.physics.airframe import arm_length

    ac = options.airframe_constants
    if options.frame == "generated":  # the parametric frame's geometry (docs/airframe.md)
        from copterlab.airframe.build import frame_for_build
        from copterlab.airframe.geometry import FrameSpec

        fb = frame_for_build(catalog, battery, esc, motor, propeller, rotors, options,
                             FrameSpec(layout=layout))
        R = fb.geometry.arm_length_m
        width = fb.geometry.arm_section["width_m"]
        J = tuple(float(x) for x in np.diag(fb.vehicle.inertia_kg_m2))
        inertia = InertiaEstimate(J, m_rotor, m_centre, airframe_mass_kg, R, width,
                                  fb.geometry.arm_section["height_m"], int(rotors),
                                  "generated")
        if not math.isclose(fb.vehicle.mass_kg, mass_kg, rel_tol=1e-6):
            raise CopterlabError("internal: the generated frame's assembly does not add up "
                                 "to the design mass")  # pragma: no cover
    else:
        R = _f(arm_length(diameter_m, rotors, ac))
        width = ac.arm_width_ratio * diameter_m
        J = inertia_estimate(rotors, R, width, ac.arm_thickness_m, airframe_mass_kg, m_rotor,
                             layout)
        inertia = InertiaEstimate(J, m_rotor, m_centre, airframe_mass_kg, R, width,
                                  ac.arm_thickness_m, int(rotors))
    if not math.isclose(inertia.total_mass_kg, mass_kg, rel_tol=1e-9):
        raise CopterlabError("internal: the inertia mass split does not add up to the design "
                             "mass")  # pragma: no cover
    return inertia


def vehicle_from_build(catalog, battery: int, esc: int, motor: int, propeller: int,
                       rotors: int = 4, options: DesignOptions | None = None, *,
                       motor_time_constant_s: float = 0.09, layout: str = "x") -> BuildVehicle:
    """Turn a build into a :class:`BuildVehicle` (module docstring).

    Parameters
    ----------
    catalog : Catalog
        Component tables (:func:`copterlab.catalog.load_catalog`).
    battery, esc, motor, propeller : int
        Catalog ids.
    rotors : int
        n (even, ≥ 4: the flight simulator's mixer needs a symmetric layout).
    options : DesignOptions, optional
        Design options (default ``DesignOptions()``: measured table where the catalog has
        one, else the fitted model). ``propeller_coefficients`` picks the propeller's
        coefficients ("formula", "fitted", "measured", "auto": the catalog's measured
        table where it has one, else ``propeller_fallback``), ``propeller_constants`` the
        formula's constants.
    motor_time_constant_s : float
        Rotor lag T_m [s] (0.09 s, the thesis value).
    layout : {"x", "+"}

    Raises
    ------
    CopterlabError
        Unknown ids, an odd rotor count, or a build that cannot hover at full throttle.
    """
    from copterlab.design.evaluate import build_parameters, evaluate_build

    options = DesignOptions() if options is None else options
    if isinstance(rotors, bool) or int(rotors) != rotors or rotors < 4 or rotors % 2:
        raise CopterlabError(f"a flyable build needs an even number of rotors >= 4 (the "
                             f"flight mixer), got {rotors!r}")
    if not (math.isfinite(motor_time_constant_s) and motor_time_constant_s > 0):
        raise CopterlabError(f"motor_time_constant_s must be > 0, got {motor_time_constant_s!r}")
    design = evaluate_build(catalog, battery, esc, motor, propeller, rotors, options)
    p = build_parameters(catalog, battery, esc, motor, propeller, rotors, options)
    rho = float(p.air_density_kg_m3)
    D = _f(p.diameter_m)
    ct, cm = _f(p.thrust_coeff), _f(p.torque_coeff)
    from copterlab.measured.measured_propeller import design_coefficients

    packed = design_coefficients(catalog, options, [int(propeller)])
    count = int(packed.count[0])
    table = None
    if count > 1:  # measured C_T(ω), C_M(ω)
        table = (tuple(float(x) for x in packed.speed_rad_s[0, :count]),
                 tuple(float(x) for x in packed.thrust_coeff[0, :count]),
                 tuple(float(x) for x in packed.torque_coeff[0, :count]))
    elif packed.trend is not None and (packed.trend[0, 0] != 0.0 or packed.trend[0, 1] != 0.0):
        # the fitted model's speed trend, as a dense C(ω) table (measured_propeller.
        # trend_table: the power law within 4e-6) for the plant, SITL and the mission
        from copterlab.measured.measured_propeller import trend_table

        table = trend_table(D, float(packed.thrust_coeff[0, 0]),
                            float(packed.torque_coeff[0, 0]), tuple(packed.trend[0]),
                            through_speeds_rad_s=(design.hover_speed_rpm * RPM,))
        count = len(table[0])
    motor_args = (_f(p.back_emf_constant_v_s_rad), _f(p.torque_constant_nm_a),
                  _f(p.no_load_current_a), _f(p.motor_resistance_ohm), _f(p.esc_resistance_ohm))
    if table is None:
        # c_T, c_M in SI per (rad/s)²: the propeller model's thrust and torque at 1 rad/s
        c_t = _f(_propeller.thrust(ct, rho, 1.0, D))
        c_m = _f(_propeller.torque(cm, rho, 1.0, D))
        w_full = _f(full_throttle_speed(_f(p.battery_voltage_v), cm, rho, D, *motor_args))
        rotor_table = None
    else:
        rotor_table = RotorCoefficientTable.from_propeller(*table, rho, D)
        w_full = float(full_throttle_speed_table(_f(p.battery_voltage_v), rho, D, *motor_args,
                                                 np.asarray(table[0]), np.asarray(table[2]),
                                                 count))
    w_max = min(w_full, _f(p.motor_max_speed_rad_s))
    mass = _f(p.mass_kg)
    inertia = _build_inertia(catalog, (battery, esc, motor, propeller), rotors, layout, options,
                             _f(p.airframe_mass_kg), D, mass)
    R, J = inertia.arm_length_m, inertia.inertia_kg_m2
    weight = mass * options.gravity_m_s2
    if rotor_table is not None:
        # nominal (controller) constants: the table at the design hover speed
        w_hover = rotor_table.speed_for_thrust(weight / rotors)
        c_t = rotor_table.thrust_coefficient_at(w_hover)
        c_m = rotor_table.torque_coefficient_at(w_hover)
        speeds = np.asarray(table[0])
        ct = float(table_coefficient(w_hover, speeds, np.asarray(table[1]), count))
        cm = float(table_coefficient(w_hover, speeds, np.asarray(table[2]), count))
    f_full = rotors * (c_t if rotor_table is None
                       else rotor_table.thrust_coefficient_at(w_max)) * w_max**2
    if f_full <= weight:
        raise CopterlabError(
            f"build {battery},{esc},{motor},{propeller} (n={rotors}) cannot hover: "
            f"full-throttle thrust {f_full:.2f} N <= weight {weight:.2f} N")
    vehicle = Vehicle(
        mass_kg=mass, inertia_kg_m2=J, arm_length_m=R, layout=layout, n_rotors=int(rotors),
        thrust_coefficient_n_s2=c_t, torque_coefficient_nm_s2=c_m,
        rotor_speed_min_rad_s=0.0, rotor_speed_max_rad_s=w_max,
        motor_time_constant_s=float(motor_time_constant_s), gravity_m_s2=options.gravity_m_s2,
        drag_coefficient_n_s_m=0.0,
        name=f"build {battery},{esc},{motor},{propeller} n={rotors}", rotor_table=rotor_table)
    return BuildVehicle(
        vehicle=vehicle, rotors=int(rotors), battery=int(battery), esc=int(esc),
        motor=int(motor), propeller=int(propeller), options=options, air_density_kg_m3=rho,
        diameter_m=D, thrust_coeff=ct, torque_coeff=cm, coefficient_table=table,
        propeller_source=str(packed.source[0]),
        back_emf_constant_v_s_rad=_f(p.back_emf_constant_v_s_rad),
        torque_constant_nm_a=_f(p.torque_constant_nm_a),
        no_load_current_a=_f(p.no_load_current_a),
        motor_resistance_ohm=_f(p.motor_resistance_ohm),
        motor_max_speed_rad_s=_f(p.motor_max_speed_rad_s),
        esc_resistance_ohm=_f(p.esc_resistance_ohm),
        battery_voltage_v=_f(p.battery_voltage_v),
        battery_resistance_ohm=_f(p.battery_resistance_ohm),
        capacity_mah=_f(p.capacity_mah), frontal_area_m2=_f(p.frontal_area_m2),
        full_throttle_speed_rad_s=w_full, inertia=inertia,
        hover_current_a=float(design.hover_current_a),
        hover_endurance_s=float(design.hover_endurance_min) * MINUTE, design=design,
        powertrain=p, esc_switching_coeff=_f(p.esc_switching_coeff))


def parse_build(text: str) -> dict:
    """Parse ``--build`` (``"rotors=4,battery=32,esc=1,motor=37,propeller=20"`` or
    ``"32,1,37,20"``) into a dict of ints: :func:`copterlab.design.builds.parse_build`.

    ``rotors`` may be omitted (4). Raises :class:`CopterlabError` naming the bad part.
    """
    from copterlab.design.builds import parse_build as parse

    return parse(text)
