"""The parametric airframe: a battery tray (base) with a deck and a cover held by 8 M3
screws, and n arms bolted under the base, each ending in a motor pad (docs/airframe.md).

Everything is sized from the propeller diameter D and the rotor count n (as eq 3.6 sizes
the thesis's frame), so that the search, which knows D and n per propeller, and one build
get the same frame. Frame axes: x forward, y left, z up, origin at the centre of the base's
underside; the arms' top faces are at z = 0, the base stands on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from copterlab.airframe.materials import MATERIALS, Printer, PrintSettings, material
from copterlab.airframe.solids import OVERCUT_M, Solid, box, cylinder, rotation_z
from copterlab.errors import CopterlabError

M3_CLEARANCE_RADIUS_M = 1.6e-3
"""M3 clearance hole, 3.2 mm [m]."""
M3_PILOT_RADIUS_M = 1.25e-3
"""Pilot hole of an M3 screw cut into plastic, 2.5 mm [m]."""
SIZE_LIMITS_M = {
    "battery_length": (0.060, 0.400), "battery_width": (0.025, 0.200),
    "battery_height": (0.015, 0.080), "arm_width": (0.008, 0.040),
    "arm_height": (0.008, 0.036), "pad": (0.022, 0.080), "hole_circle": (0.012, 0.050),
    "electronics_height": (0.015, 0.040), "root_length": (0.024, 0.080),
}
"""Lower and upper bounds of the sizes given as ratios of D [m]: small propellers still
get a tray that holds a battery, two screw pillars per side and a pad for an M3 pattern;
large ones do not get arms, pads or electronics bays that grow without end (such a frame
fails its beam checks instead, and a tube arm or other ratios are the answer)."""


def _sized(ratio: float, D: float, name: str) -> float:
    lo, hi = SIZE_LIMITS_M[name]
    return min(max(ratio * D, lo), hi)


M3_LENGTHS_MM = (6, 8, 10, 12, 16, 20, 25, 30, 35, 40, 45, 50, 60, 70, 80)
"""Stock lengths of M3 socket-head screws [mm] (ISO 4762)."""


@dataclass(frozen=True)
class FrameSpec:
    """Choices of the parametric airframe; lengths given as ratios are × D [-].

    Attributes
    ----------
    layout : {"x", "+"}
        Rotor azimuths as in the flight vehicle: "x" starts at π/n, "+" at 0.
    tip_clearance_ratio : float
        Gap between neighbouring propeller tips, and between a tip and the body's outline
        seen from above, as a fraction of D (10 %) [-].
    arm_section : {"box", "tube"}
        "box": a printed hollow rectangular arm; "tube": a bought round tube
        (``tube_material``) between a printed root block and a printed motor pad.
    arm_width_ratio, arm_height_ratio : float
        Box arm width b and height h (0.10 D, 0.09 D) [-]; a tube's outer diameter is
        ``arm_height_ratio``·D.
    wall_m : float
        Wall of the arm, the tray, the deck and the cover (2.4 mm: two 1.2 mm shells, so the
        walls print solid) [m].
    tube_wall_m : float
        Wall of a tube arm (1.0 mm) [m].
    material : str
        Printed parts' material, a key of :data:`MATERIALS` ("petg", as the thesis).
    tube_material : str
        The tube arm's material ("carbon-tube").
    battery_space_ratio : tuple of 3 floats
        Free space for the battery in the tray, length × width × height (0.9, 0.3, 0.2)·D.
        This and every other ratio are kept within :data:`SIZE_LIMITS_M`.
    electronics_height_ratio : float
        Height of the second level, under the cover (0.12 D, kept within 15-40 mm: the
        electronics do not grow with the propeller) [-].
    pillar_m : float
        Side of the 8 square screw pillars (7 mm) [m].
    pad_ratio : float
        Side of the square motor pad (0.2 D) [-].
    motor_hole_circle_ratio : float
        Diameter of the circle of the 4 motor screws (0.115 D: 17.5 mm at 6 in, between the
        16 and 19 mm patterns of 22xx motors) [-].
    root_length_ratio : float
        Length of the arm's root under the base, which takes its 2 screws (0.16 D) [-].
    load_factor : float
        Arm load = load_factor × full-throttle thrust (2.0) [-].
    safety_factor : float
        Required strength / stress (1.5) [-].
    deflection_limit_ratio : float
        Largest tip deflection as a fraction of the arm's free length (2 %) [-].
    resonance_band : float
        The arm's first frequency must lie this fraction outside the 1P (rotor) and blade
        passage bands of the rotor's speed range (15 %) [-].
    printer : Printer
    print_settings : PrintSettings
    """

    layout: str = "x"
    tip_clearance_ratio: float = 0.10
    arm_section: str = "box"
    arm_width_ratio: float = 0.10
    arm_height_ratio: float = 0.09
    wall_m: float = 2.4e-3
    tube_wall_m: float = 1.0e-3
    material: str = "petg"
    tube_material: str = "carbon-tube"
    battery_space_ratio: tuple[float, float, float] = (0.9, 0.3, 0.2)
    electronics_height_ratio: float = 0.12
    pillar_m: float = 7e-3
    pad_ratio: float = 0.2
    motor_hole_circle_ratio: float = 0.115
    root_length_ratio: float = 0.16
    load_factor: float = 2.0
    safety_factor: float = 1.5
    deflection_limit_ratio: float = 0.02
    resonance_band: float = 0.15
    printer: Printer = field(default_factory=Printer)
    print_settings: PrintSettings = field(default_factory=PrintSettings)

    def __post_init__(self) -> None:
        if self.layout not in ("x", "+"):
            raise CopterlabError(f"frame layout must be 'x' or '+', got {self.layout!r}")
        if self.arm_section not in ("box", "tube"):
            raise CopterlabError(f"arm section must be 'box' or 'tube', got "
                                 f"{self.arm_section!r}")
        material(self.material)
        material(self.tube_material)
        if not MATERIALS[self.material].printed:
            raise CopterlabError(f"material {self.material!r} is not printable")
        for name in ("tip_clearance_ratio", "arm_width_ratio", "arm_height_ratio", "wall_m",
                     "tube_wall_m", "electronics_height_ratio", "pillar_m", "pad_ratio",
                     "motor_hole_circle_ratio", "root_length_ratio", "load_factor",
                     "safety_factor", "deflection_limit_ratio", "resonance_band"):
            value = getattr(self, name)
            high = 0.05 if name.endswith("_m") else 20.0
            if not (isinstance(value, int | float) and math.isfinite(value)
                    and 0 < value <= high):
                raise CopterlabError(f"frame option {name} must be a number in (0, {high:g}]"
                                     f", got {value!r}")
        if len(self.battery_space_ratio) != 3 or min(self.battery_space_ratio) <= 0:
            raise CopterlabError("frame option battery_space_ratio must be 3 numbers > 0")

    def with_changes(self, **changes) -> FrameSpec:
        return replace(self, **changes)


@dataclass(frozen=True)
class PartGeometry:
    """One part as built, in the assembled position (frame axes).

    Attributes
    ----------
    name : str
    role : {"base", "deck", "cover", "arm", "arm-tube", "splice"}
    solid : Solid
    material : str
    print_rotation : tuple of 9 floats
        Rotation of the assembled part to its orientation on the printer's bed.
    screws : tuple of (str, int)
        Fasteners this part brings to the BOM (name, count).
    explode_m : tuple of 3 floats
        Offset of the part in the exploded view [m].
    """

    name: str
    role: str
    solid: Solid
    material: str
    print_rotation: tuple = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    screws: tuple = ()
    explode_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class FrameGeometry:
    """The generated frame's parts and key dimensions (SI, frame axes).

    Attributes
    ----------
    spec : FrameSpec
    diameter_m : float
        Propeller diameter D [m].
    rotors : int
    arm_length_m : float
        Centre to rotor axis R [m] (eq 3.6 gives 0.6·D/sin(π/n)).
    azimuths_rad : ndarray (n,)
    body_outer_m : tuple of 3 floats
        Length, width, height of the body (tray + deck + cover) [m].
    battery_space_m : tuple of 3 floats
        Free space for the battery, length × width × height [m].
    battery_floor_z_m : float
        Height of the tray's floor top, where the battery rests [m].
    arm_root_m, arm_free_length_m : float
        Distance from the centre to the arm's inner end, and the arm's free (cantilever)
        length from the body's edge to the rotor axis [m].
    arm_section : dict
        "kind", "width_m", "height_m", "wall_m" of the arm's section.
    arm_material : str
    pad_side_m, motor_hole_circle_m : float
    parts : tuple of PartGeometry
    """

    spec: FrameSpec
    diameter_m: float
    rotors: int
    arm_length_m: float
    azimuths_rad: np.ndarray
    body_outer_m: tuple[float, float, float]
    battery_space_m: tuple[float, float, float]
    battery_floor_z_m: float
    arm_root_m: float
    arm_free_length_m: float
    arm_section: dict
    arm_material: str
    pad_side_m: float
    motor_hole_circle_m: float
    parts: tuple

    @property
    def rotor_positions_m(self) -> np.ndarray:
        """Rotor axes at the arm's top face (n, 3) [m]."""
        a = self.azimuths_rad
        R = self.arm_length_m
        return np.column_stack([R * np.cos(a), R * np.sin(a), np.zeros_like(a)])

    @property
    def body_plan_half_m(self) -> tuple[float, float]:
        return self.body_outer_m[0] / 2.0, self.body_outer_m[1] / 2.0


def azimuths(rotors: int, layout: str) -> np.ndarray:
    """Rotor azimuths [rad]: "x" from π/n, "+" from 0, counter-clockwise."""
    offset = math.pi / rotors if layout == "x" else 0.0
    return offset + 2.0 * np.pi * np.arange(rotors) / rotors


def _ray_exit(half_x: float, half_y: float, angle: float) -> float:
    """Distance from the centre along ``angle`` to the edge of a centred rectangle."""
    c, s = abs(math.cos(angle)), abs(math.sin(angle))
    return min(half_x / c if c > 1e-12 else math.inf, half_y / s if s > 1e-12 else math.inf)


def _distance_to_rectangle(x: float, y: float, half_x: float, half_y: float) -> float:
    dx = max(abs(x) - half_x, 0.0)
    dy = max(abs(y) - half_y, 0.0)
    return math.hypot(dx, dy)


def clearance_arm_length(diameter_m: float, rotors: int, layout: str, clearance_ratio: float,
                         half_x: float, half_y: float) -> float:
    """Smallest R at which neighbouring tips are ``clearance_ratio``·D apart and every tip
    keeps that gap from the body's outline seen from above [m].

    Tips: 2·R·sin(π/n) ≥ D·(1 + c). Body: the distance from each rotor axis to the
    rectangle ≥ D/2 + c·D; it grows with R along each arm, so bisection finds it.
    """
    D, c = diameter_m, clearance_ratio
    r_tips = D * (1.0 + c) / (2.0 * math.sin(math.pi / rotors))
    need = D / 2.0 + c * D
    r_body = 0.0
    for a in azimuths(rotors, layout):
        lo, hi = 0.0, _ray_exit(half_x, half_y, a) + half_x + half_y + 2.0 * need
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if _distance_to_rectangle(mid * math.cos(a), mid * math.sin(a), half_x,
                                      half_y) >= need:
                hi = mid
            else:
                lo = mid
        r_body = max(r_body, hi)
    return max(r_tips, r_body)


def screw_length_mm(grip_m: float, engagement_m: float = 6e-3) -> int:
    """Shortest stock M3 length ≥ grip + thread engagement [mm]."""
    need = (grip_m + engagement_m) * 1e3
    for length in M3_LENGTHS_MM:
        if length >= need - 1e-9:
            return length
    raise CopterlabError(f"no stock M3 screw is {need:.0f} mm long (at most "
                         f"{M3_LENGTHS_MM[-1]} mm)")


class _NoRoom(CopterlabError):
    """The arms' roots find no room under the tray (retried with a larger tray)."""


def generate(diameter_m: float, rotors: int, spec: FrameSpec | None = None) -> FrameGeometry:
    """The frame for propellers of diameter ``diameter_m`` on ``rotors`` arms.

    Where many arms meet under a small tray and their root screws find no room, the tray
    is enlarged in steps of 10 % (at most twice its size), so that the frame is still a
    function of D, n and the spec alone.

    Raises
    ------
    CopterlabError
        Bad sizes, or choices whose features would collide (named).
    """
    spec = FrameSpec() if spec is None else spec
    error = None
    for k in range(11):
        try:
            return _generate(diameter_m, rotors, spec, 1.0 + 0.1 * k)
        except _NoRoom as e:
            error = e
    raise CopterlabError(str(error))


@dataclass(frozen=True)
class _Body:
    """The body's sizes [m]: walls t, pillar side p, the battery space bl × bw × bh, the
    tray's inner li × wi and outer lo × wo, the tray's and the cover's heights."""

    t: float
    p: float
    bl: float
    bw: float
    bh: float
    li: float
    wi: float
    lo: float
    wo: float
    h_tray: float
    h_cover: float

    @property
    def pillar_xy(self) -> tuple[float, float]:
        """|x|, |y| of the corner pillars' centres [m]."""
        return self.li / 2.0 - self.p / 2.0, self.wi / 2.0 - self.p / 2.0


@dataclass(frozen=True)
class _ArmSection:
    """The arm's section [m]: kind, width b and height h (a tube: its diameter), the root
    block's and the pad's width and height, the pad's side, the motor hole circle and the
    pad's centre hole radius."""

    kind: str
    b: float
    h: float
    b_block: float
    h_block: float
    a_pad: float
    d_holes: float
    r_centre: float


@dataclass(frozen=True)
class _ArmPlace:
    """Where the arms run [m]: R to the rotor axis, r_edge where the nearest arm leaves the
    body, r_in the arms' inner end, hole_u the two root screws' distances."""

    R: float
    r_edge: float
    r_in: float
    hole_u: tuple[float, float]


def _checked_size(diameter_m: float, rotors: int) -> tuple[float, int]:
    D = float(diameter_m)
    if not (math.isfinite(D) and 0.01 <= D <= 2.0):
        raise CopterlabError(f"propeller diameter must be in [0.01, 2] m, got {diameter_m!r}")
    if isinstance(rotors, bool) or int(rotors) != rotors or not 3 <= int(rotors) <= 12:
        raise CopterlabError(f"rotor count must be an integer in [3, 12], got {rotors!r}")
    return D, int(rotors)


def _body(D: float, spec: FrameSpec, grow: float) -> _Body:
    """The tray sized around the battery space (× ``grow``) and the cover."""
    t = spec.wall_m
    p = spec.pillar_m
    bl, bw, bh = (_sized(r, D, k) for r, k in zip(
        spec.battery_space_ratio, ("battery_length", "battery_width", "battery_height"),
        strict=True))
    bl, bw = grow * bl, grow * bw
    # tray: inner length = battery length, inner width = battery width + the pillars
    li, wi = bl, bw + 2.0 * p
    lo, wo = li + 2.0 * t, wi + 2.0 * t
    h_tray = t + bh + 2e-3  # floor + battery + 2 mm
    h_cover = _sized(spec.electronics_height_ratio, D, "electronics_height") + t
    if p + 2 * M3_PILOT_RADIUS_M > li / 4.0 or wi <= 2 * p:
        raise CopterlabError(f"the tray ({li * 1e3:.0f} × {wi * 1e3:.0f} mm) is too small "
                             f"for its screw pillars: give larger battery_space_ratio")
    return _Body(t, p, bl, bw, bh, li, wi, lo, wo, h_tray, h_cover)


def _arm_section(D: float, spec: FrameSpec, t: float) -> _ArmSection:
    """The arm's section, its pad and the motor's hole pattern."""
    kind = spec.arm_section
    b = _sized(spec.arm_width_ratio, D, "arm_width")
    h = _sized(spec.arm_height_ratio, D, "arm_height")
    if kind == "tube":
        b = h  # the root block and pad are as wide as the tube is thick, plus walls
        b_block = h + 2.0 * t
    else:
        b_block = b
    h_block = h + (2.0 * t if kind == "tube" else 0.0)
    a_pad = max(_sized(spec.pad_ratio, D, "pad"), b_block)
    d_holes = _sized(spec.motor_hole_circle_ratio, D, "hole_circle")
    r_centre = min(0.2 * a_pad, d_holes / 2.0 - M3_CLEARANCE_RADIUS_M - 1e-3)
    if d_holes / 2.0 / math.sqrt(2.0) + M3_CLEARANCE_RADIUS_M + 1e-3 > a_pad / 2.0 \
            or r_centre < 2e-3:
        raise CopterlabError(f"motor hole circle {d_holes * 1e3:.1f} mm does not fit the "
                             f"{a_pad * 1e3:.1f} mm pad with its centre hole")
    return _ArmSection(kind, b, h, b_block, h_block, a_pad, d_holes, r_centre)


def _pillars(body: _Body, fraction: float) -> list[tuple[float, float]]:
    """The 8 screw pillars: 4 corners, and 2 on each long side at ±fraction·li (0: both
    side pillars of a side at x = 0)."""
    px, py = body.pillar_xy
    corners = [(sx * px, sy * py) for sx in (-1, 1) for sy in (-1, 1)]
    if fraction == 0.0:
        return corners + [(0.0, sy * py) for sy in (-1, 1)] * 2
    side_x = fraction * body.li
    return corners + [(sx * side_x, sy * py) for sx in (-1, 1) for sy in (-1, 1)]


def _place_arms(D: float, n: int, spec: FrameSpec, body: _Body, sec: _ArmSection,
                az: np.ndarray) -> tuple[_ArmPlace, list]:
    """The arms' length and root, and the pillars that leave room for the root screws.

    Raises
    ------
    _NoRoom
        The roots or their screws do not fit under the tray.
    """
    li, wi, lo, wo, p = body.li, body.wi, body.lo, body.wo, body.p
    R = clearance_arm_length(D, n, spec.layout, spec.tip_clearance_ratio, lo / 2.0, wo / 2.0)
    edge = [_ray_exit(lo / 2.0, wo / 2.0, a) for a in az]
    r_edge = min(edge)
    R = max(R, max(edge) + sec.a_pad / 2.0 + 0.03)  # tiny propellers: room for arm and pad
    root_len = _sized(spec.root_length_ratio, D, "root_length")
    # arms must not touch each other near the centre: half-width / sin(half the spacing)
    r_min = (sec.b_block / 2.0 + 1e-3) / math.sin(math.pi / n)
    r_in = max(r_edge - root_len, r_min)
    if r_edge - r_in < 4.0 * M3_CLEARANCE_RADIUS_M + 4e-3:
        raise _NoRoom("the arms' roots do not fit under the body: raise "
                      "battery_space_ratio or lower arm_width_ratio")
    margin = M3_CLEARANCE_RADIUS_M + 1e-3
    u_out = min(_ray_exit(li / 2.0 - margin, wi / 2.0 - margin, a) for a in az)

    def clear(u: float, pillars) -> bool:
        """A root screw at distance u on every arm misses the pillars and the walls."""
        for a in az:
            x, y = u * math.cos(a), u * math.sin(a)
            if _distance_to_rectangle(x, y, li / 2.0 - margin, wi / 2.0 - margin) > 0:
                return False
            for (qx, qy) in pillars:
                if abs(x - qx) < p / 2 + margin and abs(y - qy) < p / 2 + margin:
                    return False
        return True

    step = 0.25e-3
    u_lo0 = r_in + 2.5 * M3_CLEARANCE_RADIUS_M
    u_hi0 = u_out
    for fraction in (0.25, 0.0, 0.33, 0.15, 0.4, 0.1):
        pillars = _pillars(body, fraction)
        places = [u for u in np.arange(u_lo0, u_hi0 + step / 2, step) if clear(u, pillars)]
        if places and places[-1] - places[0] >= 3.0 * M3_CLEARANCE_RADIUS_M:
            break
    else:
        raise _NoRoom(
            f"the arms' root screws find no place under the tray (D = {D * 1e3:.0f} mm, "
            f"n = {n}): change root_length_ratio or battery_space_ratio")
    return _ArmPlace(R, r_edge, r_in, (places[0], places[-1])), pillars


def _base(body: _Body, pillars, root_holes) -> Solid:
    """The tray with floor slots (cooling, weight) and 8 pillars."""
    t, p, li, wi, h_tray = body.t, body.p, body.li, body.wi, body.h_tray
    eps = OVERCUT_M
    base = Solid()
    base.add(box((body.lo, body.wo, h_tray), (0, 0, h_tray / 2)))
    base.cut(box((li, wi, h_tray - t), (0, 0, t + (h_tray - t) / 2), overcut_m=(0, 0, eps),
                 open_end=(0, 0, 1)))
    for (x, y) in pillars:
        base.add(box((p, p, h_tray - t), (x, y, t + (h_tray - t) / 2)))
    for (x, y) in pillars:
        base.cut(cylinder(M3_PILOT_RADIUS_M, h_tray - t - 1e-3,
                          (x, y, t + 1e-3 + (h_tray - t - 1e-3) / 2), overcut_m=eps,
                          open_end=1))
    for (x, y) in root_holes:
        base.cut(cylinder(M3_CLEARANCE_RADIUS_M, t, (x, y, t / 2), overcut_m=eps))
    for sl in _floor_slots(li, wi, p, root_holes):
        base.cut(box((sl[2], sl[3], t), (sl[0], sl[1], t / 2), overcut_m=(0, 0, eps)))
    return base


def _deck(body: _Body, pillars) -> Solid:
    """The second level, with the 8 screw holes and 2 cable slots."""
    t, li = body.t, body.li
    eps = OVERCUT_M
    z_deck = body.h_tray
    deck = Solid()
    deck.add(box((body.lo, body.wo, t), (0, 0, z_deck + t / 2)))
    for (x, y) in pillars:
        deck.cut(cylinder(M3_CLEARANCE_RADIUS_M, t, (x, y, z_deck + t / 2), overcut_m=eps))
    slot_l, slot_w = 0.25 * li, 0.3 * body.bw
    for sx in (-1, 1):
        deck.cut(box((slot_l, slot_w, t), (sx * li / 4.0, 0, z_deck + t / 2),
                     overcut_m=(0, 0, eps)))
    return deck


def _cover(body: _Body, pillars) -> Solid:
    """The shell with pillars, 8 through holes and 2 vents."""
    t, p, li, bw, h_cover = body.t, body.p, body.li, body.bw, body.h_cover
    eps = OVERCUT_M
    z_cover = body.h_tray + t
    cover = Solid()
    cover.add(box((body.lo, body.wo, h_cover), (0, 0, z_cover + h_cover / 2)))
    inner_h = h_cover - t
    cover.cut(box((li, body.wi, inner_h), (0, 0, z_cover + inner_h / 2),
                  overcut_m=(0, 0, eps), open_end=(0, 0, -1)))
    for (x, y) in pillars:
        cover.add(box((p, p, inner_h), (x, y, z_cover + inner_h / 2)))
    for (x, y) in pillars:
        cover.cut(cylinder(M3_CLEARANCE_RADIUS_M, h_cover, (x, y, z_cover + h_cover / 2),
                           overcut_m=eps))
    vent_l, vent_w = 0.3 * li, 0.25 * bw
    for sy in (-1, 1):
        cover.cut(box((vent_l, vent_w, t), (0, sy * 0.3 * bw, z_cover + h_cover - t / 2),
                      overcut_m=(0, 0, eps)))
    return cover


def _socket_m(sec: _ArmSection, place: _ArmPlace) -> float:
    """Length of a tube's socket in the root block and in the pad's sleeve (up to 12 mm)
    [m]; 0 for a box arm."""
    u_pad = place.R - sec.a_pad / 2.0
    return min(12e-3, 0.25 * (u_pad - place.r_edge)) if sec.kind == "tube" else 0.0


def _arm(a: float, spec: FrameSpec, body: _Body, sec: _ArmSection,
         place: _ArmPlace) -> tuple[Solid, Solid | None]:
    """One arm at azimuth ``a`` and, for a tube arm, its tube."""
    t, eps = body.t, OVERCUT_M
    b, h, b_block, h_block, a_pad = sec.b, sec.h, sec.b_block, sec.h_block, sec.a_pad
    R, r_edge, r_in = place.R, place.r_edge, place.r_in
    Rz = rotation_z(a)
    u_hat = np.array([math.cos(a), math.sin(a), 0.0])

    def at(u, z):
        return tuple(u * u_hat + np.array([0.0, 0.0, z]))

    arm = Solid()
    u_pad = R - a_pad / 2.0
    sock = _socket_m(sec, place)
    u_root = r_edge + sock  # a tube's root block reaches beyond the body by its socket
    arm.add(box((u_root - r_in, b_block, h_block), at((r_in + u_root) / 2, -h_block / 2),
                Rz))
    tube = None
    if sec.kind == "box":
        arm.add(box((u_pad - r_edge, b, h), at((r_edge + u_pad) / 2, -h / 2), Rz))
        if min(u_pad - r_edge, b, h) - 2 * t > 1e-3:
            arm.cut(box((u_pad - r_edge - 2 * t, b - 2 * t, h - 2 * t),
                        at((r_edge + u_pad) / 2, -h / 2), Rz))
    else:
        # sockets: up to 12 mm of the tube sits in the root block, beyond the body's
        # edge, and in the pad's sleeve
        ry = Rz @ np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
        arm.cut(cylinder(h / 2, sock, at(r_edge + sock / 2, -h_block / 2), ry,
                         overcut_m=eps, open_end=1))
        arm.add(box((sock, b_block, h_block), at(u_pad - sock / 2, -h_block / 2), Rz))
        arm.cut(cylinder(h / 2, sock, at(u_pad - sock / 2, -h_block / 2), ry,
                         overcut_m=eps, open_end=-1))
        tube_len = u_pad - r_edge
        mid = at((r_edge + u_pad) / 2, -h_block / 2)
        tube = Solid()
        tube.add(cylinder(h / 2, tube_len, mid, ry))
        tube.cut(cylinder(h / 2 - spec.tube_wall_m, tube_len, mid, ry, overcut_m=eps))
    arm.add(box((a_pad, a_pad, h_block), at(R, -h_block / 2), Rz))
    for k in range(4):
        ang = a + math.pi / 4 + k * math.pi / 2
        x = R * math.cos(a) + sec.d_holes / 2 * math.cos(ang)
        y = R * math.sin(a) + sec.d_holes / 2 * math.sin(ang)
        arm.cut(cylinder(M3_CLEARANCE_RADIUS_M, h_block, (x, y, -h_block / 2),
                         overcut_m=eps))
    arm.cut(cylinder(sec.r_centre, h_block, at(R, -h_block / 2), overcut_m=eps))
    for u in place.hole_u:
        arm.cut(cylinder(M3_CLEARANCE_RADIUS_M, h_block, at(u, -h_block / 2),
                         overcut_m=eps))
    return arm, tube


def _generate(diameter_m: float, rotors: int, spec: FrameSpec, grow: float) -> FrameGeometry:
    D, n = _checked_size(diameter_m, rotors)
    body = _body(D, spec, grow)
    az = azimuths(n, spec.layout)
    sec = _arm_section(D, spec, body.t)
    place, pillars = _place_arms(D, n, spec, body, sec, az)
    root_holes = [(u * math.cos(a), u * math.sin(a)) for a in az for u in place.hole_u]
    t, kind = body.t, sec.kind
    cover_screw = screw_length_mm(body.h_cover + t)
    root_screw = screw_length_mm(t + sec.h_block, engagement_m=3e-3)  # through, with a nut
    motor_screw = screw_length_mm(sec.h_block if kind == "box" else t, engagement_m=4e-3)

    flip = (1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)  # upside down (x-axis turn)
    lift = body.h_cover + 2 * t + 0.05 * D
    parts = [
        PartGeometry("base", "base", _base(body, pillars, root_holes), spec.material,
                     screws=(("M3 nut", n * 2),), explode_m=(0, 0, 0)),
        PartGeometry("deck", "deck", _deck(body, pillars), spec.material,
                     explode_m=(0, 0, lift)),
        PartGeometry("cover", "cover", _cover(body, pillars), spec.material,
                     print_rotation=flip, screws=((f"M3x{cover_screw} socket head", 8),),
                     explode_m=(0, 0, 2 * lift)),
    ]
    u_pad, sock = place.R - sec.a_pad / 2.0, _socket_m(sec, place)
    if u_pad - (place.r_edge + sock) < 2 * sock + 2e-3:
        raise CopterlabError(f"the motor pads touch the body (D = {D * 1e3:.0f} mm, "
                             f"n = {n}): raise tip_clearance_ratio")
    for i, a in enumerate(az):
        arm, tube = _arm(a, spec, body, sec, place)
        out = 0.06 * D
        explode = (out * math.cos(a), out * math.sin(a), -0.05 * D)
        parts.append(PartGeometry(
            f"arm{i + 1}", "arm", arm, spec.material, print_rotation=flip,
            screws=((f"M3x{root_screw} socket head", 2), (f"M3x{motor_screw} socket head", 4)),
            explode_m=explode))
        if tube is not None:
            parts.append(PartGeometry(f"arm{i + 1}-tube", "arm-tube", tube,
                                      spec.tube_material, explode_m=explode))

    section = {"kind": kind, "width_m": sec.b, "height_m": sec.h,
               "wall_m": spec.tube_wall_m if kind == "tube" else t}
    return FrameGeometry(
        spec=spec, diameter_m=D, rotors=n, arm_length_m=place.R, azimuths_rad=az,
        body_outer_m=(body.lo, body.wo, body.h_tray + t + body.h_cover),
        battery_space_m=(body.bl, body.bw, body.bh), battery_floor_z_m=t,
        arm_root_m=place.r_in, arm_free_length_m=place.R - place.r_edge - _socket_m(sec, place),
        arm_section=section, arm_material=spec.tube_material if kind == "tube"
        else spec.material, pad_side_m=sec.a_pad, motor_hole_circle_m=sec.d_holes,
        parts=tuple(parts))


def _floor_slots(li: float, wi: float, p: float, holes) -> list[tuple[float, float, float,
                                                                         float]]:
    """Cooling slots through the tray's floor: (x, y, length, width) [m], across the floor
    between the pillars, leaving out any slot within 4 mm of an arm's root screw."""
    usable_w = wi - 2 * p - 4e-3
    slot_w = 0.6 * usable_w
    slot_l = 0.06 * li
    pitch = 2.0 * slot_l
    count = int((li - 2 * p) // pitch)
    slots = []
    for k in range(count):
        x = -((count - 1) * pitch) / 2 + k * pitch
        ok = all(not (abs(hx - x) < slot_l / 2 + M3_CLEARANCE_RADIUS_M + 4e-3
                      and abs(hy) < slot_w / 2 + M3_CLEARANCE_RADIUS_M + 4e-3)
                 for hx, hy in holes)
        if ok:
            slots.append((x, 0.0, slot_l, slot_w))
    return slots
