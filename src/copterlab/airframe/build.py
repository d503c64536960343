"""The generated frame of one build: geometry, printable pieces, masses, the assembly's
mass properties, the checks and the print estimates (docs/airframe.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from copterlab.airframe import checks as _checks
from copterlab.airframe.geometry import FrameGeometry, FrameSpec, generate
from copterlab.airframe.mass import (
    Assembly,
    Body,
    ComponentSizes,
    assemble,
    body_from_properties,
    component_bodies,
    estimate_sizes,
    fastener_mass_kg,
    piece_mass,
)
from copterlab.airframe.materials import FILAMENT_DIAMETER_M, material
from copterlab.airframe.pieces import Piece, printable_pieces
from copterlab.airframe.solids import mesh_arrays, mesh_mass_properties


@dataclass(frozen=True)
class PieceResult:
    """One piece with its mass model and print estimate.

    Attributes
    ----------
    piece : Piece
    volume_m3, area_m2, shell_volume_m3, fill_fraction, mass_kg : float
        The infill model (:func:`copterlab.airframe.mass.printed_mass`).
    print_time_s : float
        Estimated print time: plastic volume / (line width × layer height × speed ×
        motion efficiency) [s]; 0 for a bought piece.
    filament_length_m : float
        Plastic volume / filament cross-section [m].
    bounds_m : tuple of two 3-tuples
        Bounding box in frame axes, assembled [m].
    """

    piece: Piece
    volume_m3: float
    area_m2: float
    shell_volume_m3: float
    fill_fraction: float
    mass_kg: float
    print_time_s: float
    filament_length_m: float
    bounds_m: tuple

    @property
    def name(self) -> str:
        return self.piece.name


@dataclass(frozen=True)
class FrameComponents:
    """The components the frame carries, for its assembly and checks.

    Attributes
    ----------
    battery_mass_kg, motor_mass_kg, propeller_mass_kg, esc_mass_kg : float
        The components' catalog masses [kg].
    battery_scale, rotor_scale : float
        Factors on the component masses in the vehicle assembly (the design's 1.25 factor
        of the program mass model; battery 1 for eq 3.19) [-].
    battery_m : tuple of 3 floats or None
        Battery length, width, height where known [m]; else estimated
        (:func:`copterlab.airframe.mass.estimate_sizes`).
    motor_can_diameter_m : float or None
        The motor's can diameter where known [m]; else estimated.
    """

    battery_mass_kg: float
    motor_mass_kg: float
    propeller_mass_kg: float
    esc_mass_kg: float
    battery_scale: float = 1.25
    rotor_scale: float = 1.25
    battery_m: tuple | None = None
    motor_can_diameter_m: float | None = None


@dataclass(frozen=True)
class RotorLoads:
    """What one rotor puts on its arm.

    Attributes
    ----------
    max_thrust_n : float
        Full-throttle thrust per rotor T_max [N] (the arm load is load_factor × T_max).
    hover_speed_rad_s, max_speed_rad_s : float
        The rotor's speed range for the resonance check [rad/s].
    blades : int
        Propeller blades (the blade-passage band of the resonance check) [-].
    """

    max_thrust_n: float
    hover_speed_rad_s: float
    max_speed_rad_s: float
    blades: int = 2

    def to_dict(self, load_factor: float) -> dict:
        """The summary's ``loads``: these values and the arm load [N]."""
        return {"max_thrust_per_rotor_n": float(self.max_thrust_n),
                "arm_load_n": float(load_factor * self.max_thrust_n),
                "hover_speed_rad_s": float(self.hover_speed_rad_s),
                "max_speed_rad_s": float(self.max_speed_rad_s), "blades": int(self.blades)}


@dataclass(frozen=True)
class FrameBuild:
    """The frame of a build and everything computed from it.

    Attributes
    ----------
    geometry : FrameGeometry
    pieces : tuple of PieceResult
    fasteners : dict
        Fastener name → count (all pieces).
    sizes : ComponentSizes
    frame : Assembly
        The frame alone (pieces from their meshes, fasteners as point masses) [kg, m].
    frame_closed_form : Assembly
        The frame from the closed-form solids (the check of the mesh integration).
    vehicle : Assembly
        Frame and components at their positions, components × the design's mass factor.
    checks : tuple of Check
    build : dict
        rotors, battery, esc, motor, propeller ids (empty without a build).
    loads : dict
        full-throttle thrust [N], hover and full-throttle speeds [rad/s] used.
    """

    geometry: FrameGeometry
    pieces: tuple
    fasteners: dict
    sizes: ComponentSizes
    frame: Assembly
    frame_closed_form: Assembly
    vehicle: Assembly
    checks: tuple
    build: dict = field(default_factory=dict)
    loads: dict = field(default_factory=dict)

    @property
    def frame_mass_kg(self) -> float:
        """Printed pieces + bought tubes + fasteners [kg]; equal to
        :func:`copterlab.airframe.mass.frame_mass_kg` of (D, n, spec)."""
        return float(sum(p.mass_kg for p in self.pieces) + _fasteners_kg(self.fasteners))

    @property
    def formula_mass_kg(self) -> float:
        """m_af of eqs 3.7, 3.8, 3.9 for the same D and n [kg]."""
        from copterlab.physics.airframe import airframe_mass

        return float(airframe_mass(self.geometry.diameter_m, self.geometry.rotors))

    @property
    def formula_arm_length_m(self) -> float:
        """R of eq 3.6 for the same D and n [m]."""
        from copterlab.physics.airframe import arm_length

        return float(arm_length(self.geometry.diameter_m, self.geometry.rotors))

    @property
    def passed(self) -> bool:
        """Every error-severity check passed and every piece fits the printer."""
        return all(c.passed for c in self.checks if c.severity == "error")

    def summary(self) -> dict:
        """The JSON summary (mass_kg, inertia_kg_m2, checks with margins, parts with
        bounding boxes)."""
        g = self.geometry
        printer = g.spec.printer
        return {
            "build": self.build,
            "propeller_diameter_m": g.diameter_m,
            "rotors": g.rotors,
            "layout": g.spec.layout,
            "material": g.spec.material,
            "arm_section": g.arm_section,
            "arm_material": g.arm_material,
            "arm_length_m": g.arm_length_m,
            "formula_arm_length_m": self.formula_arm_length_m,
            "body_outer_m": list(g.body_outer_m),
            "mass_kg": self.frame_mass_kg,
            "formula_mass_kg": self.formula_mass_kg,
            "centre_of_mass_m": self.frame.centre_m.tolist(),
            "inertia_kg_m2": self.frame.inertia_kg_m2.tolist(),
            "vehicle": {
                "mass_kg": self.vehicle.mass_kg,
                "centre_of_mass_m": self.vehicle.centre_m.tolist(),
                "inertia_kg_m2": self.vehicle.inertia_kg_m2.tolist(),
                "note": "frame plus components at their positions; component masses x the "
                        "design's mass factor (wiring, avionics), as the design mass counts "
                        "them",
            },
            "component_sizes": {
                "battery_m": list(self.sizes.battery_m),
                "battery_estimated": self.sizes.battery_estimated,
                "motor_can_diameter_m": self.sizes.motor_can_diameter_m,
                "motor_height_m": self.sizes.motor_height_m,
                "motor_estimated": self.sizes.motor_estimated,
            },
            "loads": self.loads,
            "checks": [c.to_dict() for c in self.checks],
            "passed": self.passed,
            "printer": {"name": printer.name, "build_volume_m": list(printer.build_volume_m)},
            "print_settings": {
                "layer_height_m": g.spec.print_settings.layer_height_m,
                "infill": g.spec.print_settings.infill,
                "infill_pattern": g.spec.print_settings.infill_pattern,
                "shell_thickness_m": g.spec.print_settings.shell_thickness_m,
            },
            "parts": [{
                "name": p.name, "role": p.piece.role, "material": p.piece.material,
                "printed": p.piece.printed, "volume_m3": p.volume_m3, "area_m2": p.area_m2,
                "fill_fraction": p.fill_fraction, "mass_kg": p.mass_kg,
                "bounding_box_m": [list(p.bounds_m[0]), list(p.bounds_m[1])],
                "bed_size_m": list(p.piece.bed_size_m), "fits_printer": p.piece.fits,
                "print_time_h_estimate": p.print_time_s / 3600.0,
                "filament_m_estimate": p.filament_length_m,
                "filament_kg_estimate": p.mass_kg if p.piece.printed else 0.0,
            } for p in self.pieces],
            "fasteners": self.fasteners,
            "estimate_note": "print time and filament are estimates from the volume and the "
                             "slicing settings, not a slicer's figures",
        }


def _fasteners_kg(fasteners: dict) -> float:
    """The fasteners' mass [kg] from name → count."""
    return sum(count * fastener_mass_kg(name) for name, count in fasteners.items())


def _piece_result(piece: Piece, spec: FrameSpec) -> PieceResult:
    pm = piece_mass(piece, spec.print_settings)
    ps = spec.print_settings
    plastic = pm.mass_kg / material(piece.material).density_kg_m3
    t = (plastic / (ps.line_width_m * ps.layer_height_m * ps.print_speed_m_s
                    * ps.motion_efficiency)) if piece.printed else 0.0
    length = plastic / (math.pi * FILAMENT_DIAMETER_M ** 2 / 4.0) if piece.printed else 0.0
    lo, hi = piece.manifold.bounding_box()[:3], piece.manifold.bounding_box()[3:]
    return PieceResult(piece, pm.volume_m3, pm.area_m2, pm.shell_volume_m3,
                       pm.fill_fraction, pm.mass_kg, t, length,
                       (tuple(float(x) for x in lo), tuple(float(x) for x in hi)))


def frame_build(diameter_m: float, rotors: int, spec: FrameSpec | None = None, *,
                components: FrameComponents, loads: RotorLoads,
                build: dict | None = None) -> FrameBuild:
    """Generate the frame and compute its masses, mass properties and checks.

    Parameters
    ----------
    diameter_m, rotors, spec
        As :func:`copterlab.airframe.geometry.generate`.
    components : FrameComponents
        Masses and sizes of the components the frame carries.
    loads : RotorLoads
        Thrust and speed range of each rotor.
    build : dict, optional
        rotors, battery, esc, motor, propeller ids, recorded in the summary.
    """
    spec = FrameSpec() if spec is None else spec
    c = components
    g = generate(diameter_m, rotors, spec)
    pieces = tuple(_piece_result(p, spec) for p in printable_pieces(g))
    fasteners: dict[str, int] = {}
    for p in pieces:
        for name, count in p.piece.screws:
            fasteners[name] = fasteners.get(name, 0) + count
    fastener_kg = _fasteners_kg(fasteners)

    # mass properties: pieces from their meshes; fasteners spread over the base (small)
    bodies: list[Body] = []
    for p in pieces:
        v, f = mesh_arrays(p.piece.manifold)
        bodies.append(body_from_properties(p.name, mesh_mass_properties(v, f), p.mass_kg))
    closed: list[Body] = []
    for part in g.parts:
        props = part.solid.mass_properties()
        mass = sum(p.mass_kg for p in pieces if p.piece.parent_name == part.name)
        closed.append(body_from_properties(part.name, props, mass))
    centre_z = g.body_outer_m[2] / 2.0
    screws = Body("fasteners", fastener_kg, np.array([0.0, 0.0, centre_z]), np.zeros((3, 3)))
    sizes = estimate_sizes(c.battery_mass_kg, c.motor_mass_kg, c.battery_m,
                           c.motor_can_diameter_m)
    comps = component_bodies(g, sizes, c.battery_mass_kg, c.motor_mass_kg,
                             c.propeller_mass_kg, c.esc_mass_kg, c.battery_scale,
                             c.rotor_scale)
    checks = structural_checks(g, sizes, pieces, c.motor_mass_kg + c.propeller_mass_kg, loads)
    return FrameBuild(
        geometry=g, pieces=pieces, fasteners=fasteners, sizes=sizes,
        frame=assemble([*bodies, screws]), frame_closed_form=assemble([*closed, screws]),
        vehicle=assemble([*bodies, screws, *comps]), checks=tuple(checks),
        build=dict(build or {}), loads=loads.to_dict(spec.load_factor))


def arm_section(geometry: FrameGeometry) -> _checks.Section:
    """The arm's beam section."""
    s = geometry.arm_section
    if s["kind"] == "tube":
        return _checks.tube_section(s["height_m"], s["wall_m"])
    return _checks.box_section(s["width_m"], s["height_m"], s["wall_m"])


def structural_checks(g: FrameGeometry, sizes: ComponentSizes, pieces, tip_mass_kg: float,
                      loads: RotorLoads) -> list:
    """The checks of docs/airframe.md, "Checks"; ``tip_mass_kg`` is the motor's and the
    propeller's mass at the arm's tip [kg]."""
    max_thrust_n = loads.max_thrust_n
    spec = g.spec
    mat = material(g.arm_material)
    sec = arm_section(g)
    L = g.arm_free_length_m
    F = spec.load_factor * max_thrust_n
    out = []
    sigma = _checks.bending_stress(F, L, sec)
    out.append(_checks.upper(
        "arm_root_stress", sigma / 1e6, mat.strength_pa / spec.safety_factor / 1e6, "MPa",
        f"F = {spec.load_factor:g} × {max_thrust_n:.2f} N at L = {L * 1e3:.1f} mm, "
        f"{mat.name} strength {mat.strength_pa / 1e6:.0f} MPa / safety factor "
        f"{spec.safety_factor:g}"))
    delta = _checks.tip_deflection(F, L, mat.elastic_modulus_pa, sec)
    out.append(_checks.upper("arm_tip_deflection", delta * 1e3,
                             spec.deflection_limit_ratio * L * 1e3, "mm",
                             f"F L³/(3 E I), limit {spec.deflection_limit_ratio:.0%} of L"))
    f1 = _checks.first_frequency(L, mat.elastic_modulus_pa, mat.density_kg_m3, sec,
                                 tip_mass_kg)
    out.append(_checks.resonance(f1, loads.hover_speed_rad_s, loads.max_speed_rad_s,
                                 loads.blades, spec.resonance_band))
    # propeller clearance: tips to tips, tips to the body's outline
    D = g.diameter_m
    n = g.rotors
    gap = 2.0 * g.arm_length_m * math.sin(math.pi / n) - D
    out.append(_checks.lower("propeller_tip_gap", gap * 1e3,
                             spec.tip_clearance_ratio * D * 1e3 * (1 - 1e-9), "mm",
                             "between neighbouring tips"))
    hx, hy = g.body_plan_half_m
    body_gap = min(math.hypot(max(abs(p[0]) - hx, 0.0), max(abs(p[1]) - hy, 0.0))
                   for p in g.rotor_positions_m) - D / 2.0
    out.append(_checks.lower("propeller_body_gap", body_gap * 1e3,
                             spec.tip_clearance_ratio * D * 1e3 * (1 - 1e-9), "mm",
                             "tip to the body's outline, seen from above"))
    # battery and motor fit
    bl, bw, bh = g.battery_space_m
    b = sizes.battery_m
    fill = max(b[0] / bl, b[1] / bw, b[2] / bh)
    out.append(_checks.upper("battery_fits", fill, 1.0, "-",
                             f"battery {b[0] * 1e3:.0f} × {b[1] * 1e3:.0f} × {b[2] * 1e3:.0f} mm"
                             f"{' (estimated)' if sizes.battery_estimated else ''} in "
                             f"{bl * 1e3:.0f} × {bw * 1e3:.0f} × {bh * 1e3:.0f} mm"))
    out.append(_checks.upper("motor_on_pad", sizes.motor_can_diameter_m * 1e3,
                             g.pad_side_m * 1.5 * 1e3, "mm",
                             f"can Ø{sizes.motor_can_diameter_m * 1e3:.1f} mm"
                             f"{' (estimated)' if sizes.motor_estimated else ''} on a "
                             f"{g.pad_side_m * 1e3:.1f} mm pad, hole circle "
                             f"{g.motor_hole_circle_m * 1e3:.1f} mm (set it from the "
                             f"motor's datasheet)"))
    printed = [p for p in pieces if p.piece.printed]
    worst = max(printed, key=lambda p: max(s / v for s, v in zip(
        p.piece.bed_size_m, np.asarray(g.spec.printer.build_volume_m), strict=True)))
    ratio = max(s / v for s, v in zip(worst.piece.bed_size_m, g.spec.printer.build_volume_m,
                                      strict=True))
    out.append(_checks.upper("fits_printer", ratio, 1.0, "-",
                             f"largest piece {worst.name} "
                             f"{' × '.join(f'{x * 1e3:.0f}' for x in worst.piece.bed_size_m)}"
                             f" mm on {g.spec.printer.name}", severity="error"))
    return out


def frame_for_build(catalog, battery: int, esc: int, motor: int, propeller: int,
                    rotors: int = 4, options=None, spec: FrameSpec | None = None) -> FrameBuild:
    """The frame of a catalog build, loads from the design model
    (:func:`copterlab.design.evaluate.evaluate_build`)."""
    from copterlab.design.evaluate import evaluate_build
    from copterlab.design.options import DesignOptions
    from copterlab.units import RPM

    options = DesignOptions() if options is None else options
    perf = evaluate_build(catalog, battery, esc, motor, propeller, rotors, options)
    prop = catalog.propellers.loc[int(propeller)]
    mf = options.airframe_constants.mass_factor

    def optional(table, row, names):
        if all(n in table.columns for n in names):
            vals = [table.loc[int(row), n] for n in names]
            if all(np.isfinite(float(v)) for v in vals):
                return tuple(float(v) for v in vals)
        return None

    bat_dims = optional(catalog.batteries, battery, ("length_m", "width_m", "height_m"))
    can = optional(catalog.motors, motor, ("can_diameter_m",))
    components = FrameComponents(
        battery_mass_kg=float(catalog.batteries.loc[int(battery), "mass_kg"]),
        motor_mass_kg=float(catalog.motors.loc[int(motor), "mass_kg"]),
        propeller_mass_kg=float(prop["mass_kg"]),
        esc_mass_kg=float(catalog.escs.loc[int(esc), "mass_kg"]),
        battery_scale=mf if options.battery_in_factor else 1.0, rotor_scale=mf,
        battery_m=bat_dims, motor_can_diameter_m=can[0] if can else None)
    loads = RotorLoads(max_thrust_n=perf.max_thrust_per_rotor_n,
                       hover_speed_rad_s=perf.hover_speed_rpm * RPM,
                       max_speed_rad_s=perf.full_throttle_speed_rpm * RPM,
                       blades=int(prop["blades"]))
    return frame_build(
        float(prop["diameter_m"]), rotors, spec, components=components, loads=loads,
        build={"rotors": int(rotors), "battery": int(battery), "esc": int(esc),
               "motor": int(motor), "propeller": int(propeller)})
