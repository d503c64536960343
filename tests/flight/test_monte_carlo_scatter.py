"""The Monte-Carlo's drawn parameters reach each vehicle, in the direction physics says.

Each test scatters one group of parameters (the others held at their nominal values) and
checks every vehicle's outcome against a closed form or a monotone relation that would
not hold if the draw were not applied (flight/batch.py ``monte_carlo``):

* drawn mass and position gain: the steady hover offset of a PD altitude loop (no
  integral, no mass estimate) that is told the nominal mass m₀ and flies m,
  e_z = (m − m₀)·g / (m₀·k_p,z), in the kernel's own parameters; the hover rotor speed
  √(m·g / (n·c_T)) rises with the drawn mass;
* drawn inertia: the attitude loop computes its torques with the nominal J, so a larger
  J about the axis of a manoeuvre turns the vehicle more slowly and the position error
  along the manoeuvre grows, strictly, with the drawn J;
* every draw at once: each batch row equals a single flight of the vehicle built from its
  drawn values through the public API (``Vehicle.replace``, ``DefaultGains``), bit for bit;
* seeds: the same seed reproduces a study bit for bit, another seed changes every vehicle.
"""

import numpy as np
import pytest

from copterlab.flight.batch import MonteCarloRanges, monte_carlo
from copterlab.flight.controllers import DefaultGains
from copterlab.flight.simulate import FlightChecks, simulate
from copterlab.flight.trajectory import hover, smooth_square, waypoints
from copterlab.flight.vehicle import thesis_vehicle

# PD altitude loop: no integral, no hover-thrust (mass) adaptation, so the unknown weight
# shows as a steady offset instead of being trimmed away.
_PD_GAINS = DefaultGains(ki_pos=(0.0, 0.0, 0.0), mass_estimator_time_constant_s=0.0)
_FIXED = {"payload_kg": (0.0, 0.0), "mass_scale": (1.0, 1.0), "inertia_scale": (1.0, 1.0),
          "motor_time_constant_s": (0.09, 0.09), "gain_scale": (1.0, 1.0)}


def _ranges(**scatter) -> MonteCarloRanges:
    return MonteCarloRanges(**{**_FIXED, **scatter})


def _scaled_gains(gains: DefaultGains, s: np.ndarray) -> DefaultGains:
    """``gains`` with the Monte-Carlo's factors of one vehicle (its gain_scale row: position
    k_p, k_d, k_i per axis, attitude k_p, k_d per axis, rotor feedback K)."""
    def mul(values, f):
        return tuple(float(k * x) for k, x in zip(values, f, strict=True))

    return DefaultGains(
        kp_pos=mul(gains.kp_pos, s[0:3]), kd_pos=mul(gains.kd_pos, s[3:6]),
        ki_pos=mul(gains.ki_pos, s[6:9]), integral_limit_m_s2=gains.integral_limit_m_s2,
        tilt_max_rad=gains.tilt_max_rad, kp_att=mul(gains.kp_att, s[9:12]),
        kd_att=mul(gains.kd_att, s[12:15]), rotor_feedback_gain=float(
            gains.rotor_feedback_gain * s[15]),
        mass_estimator_time_constant_s=gains.mass_estimator_time_constant_s,
        mass_ratio_limits=gains.mass_ratio_limits)


def _plant(v, r, i):
    """The vehicle Monte-Carlo row ``i`` draws, built through the public API."""
    return v.replace(mass_kg=float(r.mass_kg[i] + r.payload_kg[i]),
                     inertia_kg_m2=tuple(float(j) for j in r.inertia_kg_m2[i]),
                     motor_time_constant_s=float(r.motor_time_constant_s[i]))


@pytest.fixture(scope="module")
def hover_study():
    # 12 vehicles hovering 10 s; own mass ×0.8-1.2 plus a payload of 0-0.5 kg (lighter and
    # heavier than the nominal 1.342 kg), every gain ×0.8-1.2, lag and inertia scattered.
    r = monte_carlo(12, _ranges(payload_kg=(0.0, 0.5), mass_scale=(0.8, 1.2),
                                gain_scale=(0.8, 1.2), inertia_scale=(0.8, 1.2),
                                motor_time_constant_s=(0.06, 0.12)),
                    seed=3, trajectory=hover(duration_s=10.0), gains=_PD_GAINS,
                    checks=FlightChecks(settle_time_s=6.0))
    return r


def test_drawn_mass_and_gain_give_the_closed_form_hover_offset(hover_study):
    # Steady state of the PD altitude loop: thrust m₀·(g + k_p,z·e_z) = m·g, so
    # e_z = (m − m₀)·g / (m₀·k_p,z) with m = drawn mass + payload and k_p,z = 16 × the
    # drawn factor (gain_scale column 2). The transient (poles near −4 s⁻¹, the rotor lag)
    # has decayed by 6 s (measured agreement 5e-8 relative): tolerance 1e-6 relative.
    # Inertia and lag draws do not enter a level hover; the horizontal errors stay 0.
    r = hover_study
    v = thesis_vehicle()
    m = r.mass_kg + r.payload_kg
    assert np.any(m < v.mass_kg) and np.any(m > v.mass_kg)
    kpz = _PD_GAINS.kp_pos[2] * r.gain_scale[:, 2]
    offset = (m - v.mass_kg) * v.gravity_m_s2 / (v.mass_kg * kpz)
    got = r.batch.max_abs_error_after_settle_m[:, 2]
    np.testing.assert_allclose(got, np.abs(offset), rtol=1e-6)
    # the offset times the drawn gain grows with the weight the controller was not told
    # about, |m − m₀|·g/m₀
    order = np.argsort(np.abs(m - v.mass_kg))
    assert np.all(np.diff((got * kpz)[order]) > 0)
    assert np.all(r.batch.max_abs_error_m[:, :2] < 1e-12)


def test_hover_rotor_speed_rises_with_the_drawn_mass(hover_study):
    # Each row is the single flight of its drawn vehicle (bit for bit), whose rotors end at
    # the hover speed of the drawn mass, ω = √(m·g/(4·c_T)) (1e-6 relative, the transient),
    # not at the nominal vehicle's.
    r = hover_study
    v = thesis_vehicle()
    m = r.mass_kg + r.payload_kg
    lightest, heaviest = int(np.argmin(m)), int(np.argmax(m))
    speeds = []
    for i in (lightest, heaviest):
        single = simulate(v, hover(duration_s=10.0), plant_vehicle=_plant(v, r, i),
                          gains=_scaled_gains(_PD_GAINS, r.gain_scale[i]),
                          checks=FlightChecks(settle_time_s=6.0))
        np.testing.assert_array_equal(r.batch.max_abs_error_m[i], single.max_abs_error_m)
        w = single.rotor_speed[-1]
        np.testing.assert_allclose(
            w, np.sqrt(m[i] * v.gravity_m_s2 / (4 * v.thrust_coefficient_n_s2)), rtol=1e-6)
        speeds.append(w.mean())
    assert speeds[0] < v.hover_rotor_speed_rad_s < speeds[1]


@pytest.mark.parametrize("axis", [0, 1])
def test_attitude_response_slows_with_the_drawn_inertia(axis):
    # A 5 m rest-to-rest move along x (pitch, J_yy) or y (roll, J_xx) in 4 s, inertia ×0.5-2
    # per axis, nothing else scattered. The controller's torques use the nominal J, so the
    # angular acceleration is J₀/J times the commanded one: the vehicle tilts later and the
    # error along the move grows strictly with the drawn J of the tilt axis (measured
    # 2.1-5.0 mm over J_yy ×0.5-2), while the other horizontal axis does not move.
    end = [0.0, 0.0, 10.0]
    end[axis] = 5.0
    traj = waypoints([(0.0, 0.0, 10.0), tuple(end)], durations_s=[4.0])
    r = monte_carlo(12, _ranges(inertia_scale=(0.5, 2.0)), seed=3, trajectory=traj)
    tilt_axis = 1 - axis  # x move: pitch about body y; y move: roll about body x
    order = np.argsort(r.inertia_kg_m2[:, tilt_axis])
    err = r.batch.max_abs_error_m[order, axis]
    assert np.all(np.diff(err) > 0), err
    assert err[-1] > 1.5 * err[0]
    assert np.all(r.batch.max_abs_error_m[:, 1 - axis] < 1e-12)


def test_every_row_is_the_flight_of_its_drawn_vehicle():
    # All draws at once (default ranges: payload, inertia, lag, every gain): each row equals
    # a single flight of the vehicle and gains built from that row's drawn values, bit for
    # bit, and no two vehicles fly alike.
    v = thesis_vehicle()
    traj = smooth_square()
    r = monte_carlo(5, MonteCarloRanges(), seed=11, trajectory=traj, duration_s=6.0)
    b = r.batch
    assert len(set(b.max_abs_error_m[:, 0])) == 5
    for i in range(5):
        single = simulate(v, traj, plant_vehicle=_plant(v, r, i),
                          gains=_scaled_gains(DefaultGains(), r.gain_scale[i]),
                          duration_s=6.0, record=False)
        assert b.exit_status[i] is single.exit_status
        for name in ("max_abs_error_m", "rms_error_m", "max_abs_error_after_settle_m",
                     "max_tilt_rad"):
            np.testing.assert_array_equal(getattr(b, name)[i], getattr(single, name), name)


def test_monte_carlo_seed_reproduces_and_changes_the_study():
    ranges = MonteCarloRanges()
    kw = {"trajectory": smooth_square(), "duration_s": 6.0}
    a = monte_carlo(6, ranges, seed=21, **kw)
    same = monte_carlo(6, ranges, seed=21, **kw)
    other = monte_carlo(6, ranges, seed=22, **kw)
    for name in ("max_abs_error_m", "rms_error_m", "max_tilt_rad"):
        np.testing.assert_array_equal(getattr(same.batch, name), getattr(a.batch, name))
    np.testing.assert_array_equal(same.gain_scale, a.gain_scale)
    # another seed: other draws and, vehicle by vehicle, another flight
    assert np.all(other.payload_kg != a.payload_kg)
    assert np.all(other.batch.max_abs_error_m != a.batch.max_abs_error_m)
    assert np.all(other.batch.rms_error_m != a.batch.rms_error_m)
