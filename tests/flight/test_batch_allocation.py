"""The priority allocation as the batch calls it (mixer.priority_allocation: M⁺ as a flat
tuple of rows, ω² into a strided buffer, the fast pass) against the simulator's call
(mixer.nb_allocate_priority: M⁺ an array), for n = 4 and 6.

Reference: ``nb_allocate_priority`` itself, tolerance 0. The full pass must give its ω² and
cut flag to the last bit; the fast pass must give them wherever it does not flag the
rotor set as slow (then nothing is cut), and must flag every wrench that the full pass
cuts. Wrenches range from hover to strongly saturating (roll/pitch scale, collective and
yaw bounds), so both outcomes occur.
"""

import math

import numpy as np
import pytest

from copterlab.flight.mixer import nb_allocate_priority, priority_allocation
from copterlab.flight.vehicle import thesis_vehicle

STRIDE = 3  # as a tile: the n outputs ``stride`` apart, after an offset


def _vehicle(n):
    v = thesis_vehicle()
    if n == 4:
        return v
    k = math.sqrt(4 / n)
    return v.replace(n_rotors=n, layout="x", spin=None,
                     rotor_speed_max_rad_s=v.rotor_speed_max_rad_s * k,
                     rotor_speed_min_rad_s=v.rotor_speed_min_rad_s * k)


@pytest.mark.parametrize("n", [4, 6])
def test_tuple_strided_and_fast_pass_equal_the_simulator_allocation(n):
    v = _vehicle(n)
    inv = v.mixer.inverse
    flat = tuple(float(x) for x in inv.ravel())
    lo, hi = v.rotor_speed_min_rad_s ** 2, v.rotor_speed_max_rad_s ** 2
    hover = v.mass_kg * v.gravity_m_s2
    rng = np.random.default_rng(n)
    fast_ok = flagged = cut_seen = 0
    for _ in range(800):
        s = rng.choice([0.01, 0.3, 3.0], p=[0.4, 0.2, 0.4])  # near hover … far beyond the limits
        f = hover * rng.uniform(1.0 - s, 1.0 + s) if s < 3.0 else hover * rng.uniform(0, 6)
        tx, ty = rng.normal(0.0, 0.2 * s, 2)
        tz = rng.normal(0.0, 0.02 * s)
        ref = np.empty(n)
        ref_cut = nb_allocate_priority(inv, f, tx, ty, tz, lo, hi, ref)
        cut_seen += ref_cut
        out = np.full(2 + STRIDE * n, np.nan)
        cut, slow = priority_allocation(flat, (f, tx, ty, tz), lo, hi, out, 2, STRIDE, False)
        assert (cut, slow) == (ref_cut, 0)
        np.testing.assert_array_equal(out[2::STRIDE], ref)
        out[:] = np.nan
        cut, slow = priority_allocation(flat, (f, tx, ty, tz), lo, hi, out, 2, STRIDE, True)
        assert slow or not ref_cut  # whatever the full pass cuts, the fast pass flags
        if slow:
            flagged += 1
        else:
            fast_ok += 1
            assert (cut, ref_cut) == (0, 0)
            np.testing.assert_array_equal(out[2::STRIDE], ref)
    assert fast_ok > 150 and flagged > 80 and cut_seen > 80, (fast_ok, flagged, cut_seen)
