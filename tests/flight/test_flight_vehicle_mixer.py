"""Vehicle parameters (Table 25) and the mixer: geometry, round trips, saturation."""

import math

import numpy as np
import pytest

from copterlab.errors import CopterlabError
from copterlab.flight.mixer import Mixer, mixer_matrix
from copterlab.flight.vehicle import thesis_vehicle
from copterlab.units import RPM


def test_thesis_vehicle_matches_table_25():
    v = thesis_vehicle()
    # Table 25, printed to 4-5 significant figures: compare at 1e-4 relative.
    assert v.mass_kg == 1.3420
    assert v.inertia_kg_m2 == (0.0034, 0.0054, 0.0050)
    assert v.max_thrust_n == pytest.approx(68.9839, rel=1e-9)  # limits built from f_max
    assert v.min_thrust_n == pytest.approx(1.4554, rel=1e-9)
    assert v.max_torque_xy_nm == pytest.approx(12.6172, rel=1e-4)  # τ_max,xy = f_max·l
    assert v.max_torque_z_nm == pytest.approx(0.6787, rel=1e-4)  # τ_max,z = 2·c_M·ω_max²
    # eq 4.23: c_T = 1.4865e-7 N/rpm² → N/(rad/s)² through units.RPM
    assert v.thrust_coefficient_n_s2 * RPM**2 == pytest.approx(1.4865e-7, rel=1e-12)
    # hover speed closed form √(mg/(4 c_T))
    assert v.hover_rotor_speed_rad_s == pytest.approx(
        math.sqrt(1.342 * 9.81 / (4 * v.thrust_coefficient_n_s2)), rel=1e-12)


def test_payload_adds_mass_not_inertia():
    v = thesis_vehicle().with_payload(1.0)
    assert v.mass_kg == pytest.approx(2.342, rel=1e-12)
    assert v.inertia_kg_m2 == (0.0034, 0.0054, 0.0050)


@pytest.mark.parametrize("field,value", [("mass_kg", -1.0), ("arm_length_m", 0.0),
                                         ("layout", "h"), ("n_rotors", 5),
                                         ("motor_time_constant_s", float("nan"))])
def test_bad_vehicle_names_the_field(field, value):
    with pytest.raises(CopterlabError, match=field):
        thesis_vehicle().replace(**{field: value})


def test_vehicle_that_cannot_hover_is_rejected():
    with pytest.raises(CopterlabError, match="cannot hover"):
        thesis_vehicle().replace(mass_kg=10.0)


def test_x_quad_columns_closed_form():
    # eq 2.21: X quadrotor, moment arm d·√2/2 about x and y
    v = thesis_vehicle()
    M = v.mixer.matrix
    ct, cm, d = v.thrust_coefficient_n_s2, v.torque_coefficient_nm_s2, v.arm_length_m
    arm = ct * d * math.sqrt(2) / 2
    expected = np.array([[ct, ct, ct, ct],
                         [arm, arm, -arm, -arm],      # rotors 1, 2 on the left (+y)
                         [-arm, arm, arm, -arm],      # rotors 1, 4 at the front (+x)
                         [cm, -cm, cm, -cm]])         # 1, 3 clockwise (s = +1)
    np.testing.assert_allclose(M, expected, rtol=1e-12, atol=1e-20)


@pytest.mark.parametrize("n,layout", [(4, "x"), (4, "+"), (6, "x"), (6, "+"), (8, "x")])
def test_mixer_round_trip(n, layout):
    v = thesis_vehicle().replace(n_rotors=n, layout=layout, spin=None)
    mx = v.mixer
    w = np.array([v.weight_n, 0.3, -0.2, 0.05])
    u = mx.inverse @ w
    np.testing.assert_allclose(mx.matrix @ u, w, rtol=1e-12, atol=1e-12)
    r = mx.allocate_priority(w)
    assert not r.saturated
    np.testing.assert_allclose(r.wrench, w, rtol=1e-10, atol=1e-10)
    # forward then back: ω² → wrench → ω² for n = 4 (square, invertible)
    if n == 4:
        u0 = np.array([2.0e5, 2.5e5, 3.0e5, 2.2e5])
        np.testing.assert_allclose(mx.inverse @ (mx.matrix @ u0), u0, rtol=1e-12)


def test_plus_layout_rotor_on_nose():
    v = thesis_vehicle().replace(layout="+")
    np.testing.assert_allclose(v.rotor_positions_b[0], [v.arm_length_m, 0, 0], atol=1e-15)


def test_rank_deficient_mixer_rejected():
    M = mixer_matrix(np.zeros(4), 0.2, np.ones(4), 1e-5, 1e-7)
    with pytest.raises(CopterlabError, match="rank"):
        Mixer.from_matrix(M)


def test_plain_allocation_clips_per_rotor():
    # Closed form: a huge roll torque needs ω² beyond the limits on one side.
    v = thesis_vehicle()
    mx = v.mixer
    r = mx.allocate([v.weight_n, 5.0, 0.0, 0.0])
    assert r.saturated
    assert np.all(r.speed_squared >= mx.speed_squared_min - 1e-9)
    assert np.all(r.speed_squared <= mx.speed_squared_max + 1e-9)


def test_priority_allocation_keeps_roll_pitch_and_cuts_yaw_first():
    v = thesis_vehicle()
    mx = v.mixer
    lo, hi = mx.speed_squared_min, mx.speed_squared_max
    f = v.weight_n
    # Yaw alone beyond reach: roll/pitch zero and thrust kept exactly, yaw cut to the
    # largest feasible value. For the X quad with thrust f, every rotor carries f/4·1/c_T
    # and yaw moves rotors by ±τz/(4 c_M): feasible |τz| ≤ 4 c_M·min(u − lo, hi − u).
    ct, cm = v.thrust_coefficient_n_s2, v.torque_coefficient_nm_s2
    u = f / (4 * ct)
    tz_max = 4 * cm * min(u - lo, hi - u)
    r = mx.allocate_priority([f, 0.0, 0.0, 10.0])
    assert r.saturated
    np.testing.assert_allclose(r.wrench[:3], [f, 0, 0], atol=1e-9)
    assert r.wrench[3] == pytest.approx(tz_max, rel=1e-9)
    # Roll torque beyond the span: direction kept, scaled to the span, thrust gives way.
    r = mx.allocate_priority([f, 40.0, 20.0, 0.0])
    assert r.saturated
    assert r.wrench[2] / r.wrench[1] == pytest.approx(0.5, rel=1e-9)  # direction kept
    assert r.speed_squared.max() == pytest.approx(hi, rel=1e-12)
    assert r.speed_squared.min() == pytest.approx(lo, rel=1e-6)
    # Thrust above the maximum with some roll: roll kept exactly, thrust reduced.
    r = mx.allocate_priority([v.max_thrust_n, 0.5, 0.0, 0.0])
    assert r.wrench[1] == pytest.approx(0.5, rel=1e-9)
    assert r.wrench[0] < v.max_thrust_n
    assert r.speed_squared.max() == pytest.approx(hi, rel=1e-12)


def test_thesis_gains_from_non_dimensional_tuning():
    # eqs 4.32-4.35 with Table 25's J: attitude k_p = J·81, k_d = 2·J·9; Table 26 prints
    # roll/pitch values 0.6-0.9 % below that (0.273 vs 0.2754, 0.0607 vs 0.0612, …), so
    # compare at 1 %; yaw and the position gains agree exactly.
    from copterlab.flight.controllers import ThesisGains

    t26 = ThesisGains()
    tuned = ThesisGains.from_tuning(thesis_vehicle().inertia_kg_m2)
    np.testing.assert_allclose(tuned.kp_att, t26.kp_att, rtol=0.01)
    np.testing.assert_allclose(tuned.kd_att, t26.kd_att, rtol=0.01)
    assert tuned.kp_pos == (16.0, 16.0, 64.0)
    assert tuned.kd_pos == (8.0, 8.0, 160.0)
    assert tuned.ki_pos == (0.01, 0.01, 0.4)
