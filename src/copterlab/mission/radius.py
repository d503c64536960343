"""Delivery radius: the static estimate of the design model and the largest radius found by
repeated full mission simulation (docs/mission.md, "Radius").

Static estimate (design model, eqs 3.26-3.33 and step 4 of docs/design-model.md): for a
mass m, Z_max(m) is the best flight distance V(θ)·t(θ) over the pitch grid with the whole
usable charge. Two readings of a delivery radius with payload p:

* ``both_ways_m`` = Z_max(m + p)/2: the payload is carried out and back (the
  conservative figure; for the thesis's best quadrotor with p = 1 kg it is 1.34 km, the
  closest reading we found of the thesis's "about 1.4 km");
* ``delivery_m`` = 1/(1/Z_max(m + p) + 1/Z_max(m)): loaded out, empty back, each leg at
  its own range-optimal pitch, the two legs sharing the usable charge (each leg of length
  r uses the fraction r/Z of it).

Neither counts take-off, descent, the hold at the destination, acceleration or wind; the
simulation does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from copterlab.errors import CopterlabError


@dataclass(frozen=True)
class StaticLeg:
    """The design model's best cruise at one mass.

    Attributes
    ----------
    mass_kg : float
        Flying mass [kg].
    max_distance_m : float
        Z_max with the whole usable charge [m].
    pitch_rad : float
        θ_Z, the range-optimal pitch [rad].
    speed_m_s : float
        V(θ_Z) of eq 3.33 [m/s].
    battery_current_a : float
        I_b at θ_Z [A].
    max_pitch_rad : float
        θ_max at this mass [rad] (0 if it cannot lift it).
    """

    mass_kg: float
    max_distance_m: float
    pitch_rad: float
    speed_m_s: float
    battery_current_a: float
    max_pitch_rad: float


def static_leg(build, mass_kg: float) -> StaticLeg:
    """Range-optimal cruise of a build at a mass (design model, step 4)."""
    from copterlab.design import evaluate as ev
    from copterlab.physics.drag import forward_speed

    o = build.options
    p = ev.replace_parameters(build.powertrain, mass_kg=np.asarray(float(mass_kg)))
    full = ev.full_throttle(p, o)
    man = ev.manoeuvre(p, full.thrust_n, o)
    dist = ev.distance_search(p, man.max_pitch_rad, o)
    theta = float(dist.pitch_rad)
    dc = o.drag_constants
    v = float(forward_speed(theta, float(mass_kg), build.air_density_kg_m3,
                            build.frontal_area_m2, o.gravity_m_s2, dc.level, dc.tilted))
    return StaticLeg(mass_kg=float(mass_kg), max_distance_m=float(dist.max_distance_m),
                     pitch_rad=theta, speed_m_s=v,
                     battery_current_a=float(dist.battery_current_a),
                     max_pitch_rad=float(man.max_pitch_rad))


@dataclass(frozen=True)
class StaticRadius:
    """Static delivery-radius estimates for a payload (module docstring).

    Attributes
    ----------
    payload_kg : float
    loaded, empty : StaticLeg
        Range-optimal cruise with and without the payload.
    both_ways_m : float
        Z_max(m + p)/2 [m].
    delivery_m : float
        1/(1/Z_max(m + p) + 1/Z_max(m)) [m].
    """

    payload_kg: float
    loaded: StaticLeg
    empty: StaticLeg
    both_ways_m: float
    delivery_m: float

    def to_dict(self) -> dict:
        return {"payload_kg": self.payload_kg, "both_ways_m": self.both_ways_m,
                "delivery_m": self.delivery_m,
                "loaded_max_distance_m": self.loaded.max_distance_m,
                "loaded_speed_m_s": self.loaded.speed_m_s,
                "loaded_pitch_rad": self.loaded.pitch_rad,
                "empty_max_distance_m": self.empty.max_distance_m,
                "empty_speed_m_s": self.empty.speed_m_s,
                "empty_pitch_rad": self.empty.pitch_rad}


def static_radius(build, payload_kg: float) -> StaticRadius:
    """Static delivery radius of a build with a payload (module docstring)."""
    if not (math.isfinite(payload_kg) and payload_kg >= 0):
        raise CopterlabError(f"payload_kg must be >= 0, got {payload_kg!r}")
    loaded = static_leg(build, build.mass_kg + payload_kg)
    empty = static_leg(build, build.mass_kg)
    zl, ze = loaded.max_distance_m, empty.max_distance_m
    delivery = 1.0 / (1.0 / zl + 1.0 / ze) if zl > 0 and ze > 0 else 0.0
    return StaticRadius(payload_kg=float(payload_kg), loaded=loaded, empty=empty,
                        both_ways_m=0.5 * zl, delivery_m=delivery)


def steady_tilt(build, mass_kg: float, air_speed_m_s: float) -> float:
    """Tilt θ at which level flight at an air speed is steady (eq 3.33 solved for θ) [rad].

    m·g·tanθ = ½·ρ·S·C_D(θ)·V², solved by bisection on [0, 89°]; returns 89° if even that
    is not enough.
    """
    from copterlab.physics.drag import forward_speed

    o = build.options
    dc = o.drag_constants
    if air_speed_m_s <= 0:
        return 0.0

    def speed(theta):
        return float(forward_speed(theta, mass_kg, build.air_density_kg_m3,
                                   build.frontal_area_m2, o.gravity_m_s2, dc.level, dc.tilted))

    lo, hi = 0.0, math.radians(89.0)
    if speed(hi) < air_speed_m_s:
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if speed(mid) < air_speed_m_s:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
