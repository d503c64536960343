"""Vehicle from a build: mass, inertia estimate, c_T/c_M units, rotor speed limits."""


import numpy as np
import pytest

from copterlab.errors import CopterlabError
from copterlab.mission.vehicle_from_build import inertia_estimate, parse_build, vehicle_from_build
from copterlab.units import RPM


def test_mass_is_the_design_mass_and_the_split_adds_up(best_quad):
    # conservation: the point masses and the plate sum to the design take-off mass
    # (program model), 0.781 kg for (32, 1, 37, 20) (spec table: m = 0.781 kg)
    assert best_quad.vehicle.mass_kg == pytest.approx(best_quad.design.mass_kg, rel=1e-12)
    assert best_quad.inertia.total_mass_kg == pytest.approx(best_quad.design.mass_kg, rel=1e-12)
    assert best_quad.vehicle.mass_kg == pytest.approx(0.781, abs=5e-4)
    assert best_quad.vehicle.with_payload(1.0).mass_kg == pytest.approx(1.781, abs=5e-4)


@pytest.mark.parametrize("layout", ["x", "+"])
def test_inertia_closed_form_symmetric_quad(layout):
    # closed form (docs/mission.md): J_xx = J_yy = n·m_r·R²/2 + m_af·(R²/6 + l²/24 + d²/12),
    # J_zz = n·m_r·R² + m_af·(R²/3 + l²/12); exact to rounding for any symmetric layout
    n, R, w, d, m_af, m_r = 4, 0.1293, 0.01905, 0.010, 0.2135, 0.0475
    J = inertia_estimate(n, R, w, d, m_af, m_r, layout)
    jxy = n * m_r * R**2 / 2 + m_af * (R**2 / 6 + w**2 / 24 + d**2 / 12)
    jz = n * m_r * R**2 + m_af * (R**2 / 3 + w**2 / 12)
    assert J[0] == pytest.approx(jxy, rel=1e-12)
    assert J[1] == pytest.approx(jxy, rel=1e-12)
    assert J[2] == pytest.approx(jz, rel=1e-12)


def test_inertia_of_one_arm_matches_numerical_integration():
    # one rectangular plate arm along +x from 0 to R: integrate ρ·(y² + z²) etc. on a grid
    # (midpoint rule, 200³ cells: relative error ~ 1e-5) against the plate formulas
    R, w, d, m = 0.13, 0.02, 0.01, 0.05
    k = 200
    x = (np.arange(k) + 0.5) / k * R
    y = ((np.arange(k) + 0.5) / k - 0.5) * w
    z = ((np.arange(k) + 0.5) / k - 0.5) * d
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
    dm = m / X.size
    jxx = np.sum((Y**2 + Z**2) * dm)
    jyy = np.sum((X**2 + Z**2) * dm)
    jzz = np.sum((X**2 + Y**2) * dm)
    # inertia_estimate with one rotor massless and n arms: use n = 4 "+" (arms along ±x, ±y)
    J = inertia_estimate(4, R, w, d, 4 * m, 0.0, "+")
    # "+" layout: two arms along x (contribute jxx each about x), two along y (jyy each)
    assert J[0] == pytest.approx(2 * jxx + 2 * jyy, rel=1e-4)
    assert J[2] == pytest.approx(4 * jzz, rel=1e-4)


def test_build_inertia_positive_and_planar(best_quad):
    # a flat vehicle: J_zz ≈ J_xx + J_yy (perpendicular-axis theorem, exact for the point
    # masses, off by the plate thickness term m_af·d²/6 for the arms)
    J = best_quad.vehicle.inertia_kg_m2
    m_af, d = best_quad.inertia.airframe_mass_kg, best_quad.inertia.arm_thickness_m
    assert J[2] == pytest.approx(J[0] + J[1] - m_af * d**2 / 6, rel=1e-12)
    assert all(j > 0 for j in J)


def test_thrust_and_torque_coefficients_in_consistent_units(best_quad):
    # c_T·ω_h² at the design hover speed equals m·g/n, and c_M·ω_h² the design hover torque
    # (eq 3.5 with ω in rad/s; design model of docs/design-model.md), rel 1e-9
    v, d = best_quad.vehicle, best_quad.design
    w_h = d.hover_speed_rpm * RPM
    assert v.thrust_coefficient_n_s2 * w_h**2 == pytest.approx(
        v.mass_kg * v.gravity_m_s2 / v.n_rotors, rel=1e-9)
    assert v.torque_coefficient_nm_s2 * w_h**2 == pytest.approx(d.hover_torque_nm, rel=1e-9)
    assert v.hover_rotor_speed_rad_s == pytest.approx(w_h, rel=1e-9)
    # the thesis figure: hover at 7684 rpm (prototype value in the design semantics)
    assert d.hover_speed_rpm == pytest.approx(7684.4, abs=0.5)


def test_rotor_speed_limit_is_the_full_throttle_speed(best_quad):
    # ω_max = full-throttle speed at the nominal voltage (design model metric 2): thrust at
    # ω_max is the design's T_max = 13.68 N per rotor (spec table), rel 1e-9
    v, d = best_quad.vehicle, best_quad.design
    assert v.rotor_speed_max_rad_s == pytest.approx(d.full_throttle_speed_rpm * RPM, rel=1e-9)
    assert v.thrust_coefficient_n_s2 * v.rotor_speed_max_rad_s**2 == pytest.approx(
        d.max_thrust_per_rotor_n, rel=1e-9)
    assert d.max_thrust_per_rotor_n == pytest.approx(13.68, abs=0.01)
    assert v.rotor_speed_min_rad_s == 0.0


def test_motor_time_constant_is_a_parameter(catalog):
    b = vehicle_from_build(catalog, 32, 1, 37, 20, 4, motor_time_constant_s=0.05)
    assert b.vehicle.motor_time_constant_s == 0.05
    with pytest.raises(CopterlabError, match="motor_time_constant_s"):
        vehicle_from_build(catalog, 32, 1, 37, 20, 4, motor_time_constant_s=0.0)


def test_odd_rotor_count_is_refused(catalog):
    with pytest.raises(CopterlabError, match="even number of rotors"):
        vehicle_from_build(catalog, 32, 1, 37, 20, 3)


def test_unknown_id_names_the_table(catalog):
    with pytest.raises(CopterlabError, match="battery"):
        vehicle_from_build(catalog, 999, 1, 37, 20, 4)


def test_parse_build():
    assert parse_build("rotors=4,battery=32,esc=1,motor=37,propeller=20") == {
        "rotors": 4, "battery": 32, "esc": 1, "motor": 37, "propeller": 20}
    assert parse_build("battery=32, esc=1, motor=37, propeller=20")["rotors"] == 4
    with pytest.raises(CopterlabError, match="unknown key 'prop'"):
        parse_build("battery=32,esc=1,motor=37,prop=20")
    with pytest.raises(CopterlabError, match="missing propeller"):
        parse_build("battery=32,esc=1,motor=37")
    with pytest.raises(CopterlabError, match="motor must be an integer"):
        parse_build("battery=32,esc=1,motor=x,propeller=20")


def test_hexacopter_build(catalog):
    # the search's best hexacopter (32, 6, 41, 3): mass split adds up, symmetric closed form
    b = vehicle_from_build(catalog, 32, 6, 41, 3, 6)
    i = b.inertia
    assert i.total_mass_kg == pytest.approx(b.design.mass_kg, rel=1e-12)
    n, R, w, d = 6, i.arm_length_m, i.arm_width_m, i.arm_thickness_m
    jxy = n * i.rotor_point_mass_kg * R**2 / 2 + i.airframe_mass_kg * (
        R**2 / 6 + w**2 / 24 + d**2 / 12)
    assert b.vehicle.inertia_kg_m2[0] == pytest.approx(jxy, rel=1e-12)
    assert b.vehicle.inertia_kg_m2[1] == pytest.approx(jxy, rel=1e-12)
    assert b.vehicle.n_rotors == 6
    # R = 0.6·D/sin(π/6) = 1.2·D (eq 3.6)
    assert R == pytest.approx(1.2 * b.diameter_m, rel=1e-12)
