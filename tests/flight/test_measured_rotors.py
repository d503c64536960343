"""Measured rotor coefficients k_T(ω), k_M(ω) in the flight plant (``Vehicle.rotor_table``).

References: (a) the constant-coefficient plant itself (a table of equal values must fly the
same flight); (b) a UIUC-format table (tests/data/uiuc_synthetic.csv)
with the hover condition n·k_T(ω)·ω² = m·g and the yaw balance Σ s_i·k_M(ω_i)·ω_i² = 0;
(d) closed forms of a piecewise-constant table.
"""

import math

import numpy as np
import pytest

from copterlab.errors import CopterlabError
from copterlab.flight import trajectory as tr
from copterlab.flight.batch import monte_carlo, run_batch
from copterlab.flight.dynamics import (
    N_PLANT_PARAMS,
    derivative_full,
    initial_state,
    plant_parameters,
    state_derivative,
)
from copterlab.flight.simulate import SimulationOptions, ThesisQuirks, build_setup, simulate
from copterlab.flight.vehicle import RotorCoefficientTable, thesis_vehicle
from copterlab.measured.uiuc import read_uiuc
from copterlab.physics.constants import SEA_LEVEL_AIR_DENSITY
from copterlab.units import RPM


def _constant_table(v, speeds=(100.0, 500.0, 1200.0)):
    k = len(speeds)
    return RotorCoefficientTable(speeds, (v.thrust_coefficient_n_s2,) * k,
                                 (v.torque_coefficient_nm_s2,) * k)


# --- (a) a constant-valued table is the constant plant ------------------------------------

def test_one_point_table_is_bit_identical():
    # a one-point table is a constant: the plant vector and the flight are those of no table
    v = thesis_vehicle()
    vt = v.with_rotor_table(_constant_table(v, (500.0,)))
    assert not vt.has_rotor_table
    assert vt.thrust_coefficient_n_s2 == v.thrust_coefficient_n_s2
    assert plant_parameters(vt).shape == (N_PLANT_PARAMS,)
    r0 = simulate(v, tr.smooth_square())
    r1 = simulate(vt, tr.smooth_square())
    assert np.array_equal(r0.position_e, r1.position_e)
    assert np.array_equal(r0.rotor_speed, r1.rotor_speed)


def test_constant_valued_table_flies_the_constant_plant():
    # three equal points go through the table code path (ratios k_T/c_T = 1 exactly); the
    # only difference is the start speed, the table's hover root (Newton on a segment)
    # instead of √(mg/(n·c_T)): agreement 1e-12 relative on every sample
    v = thesis_vehicle()
    vt = v.with_rotor_table(_constant_table(v), nominal_at_hover=False)
    assert vt.has_rotor_table
    assert vt.hover_rotor_speed_rad_s == pytest.approx(v.hover_rotor_speed_rad_s, rel=1e-14)
    assert vt.max_thrust_n == v.max_thrust_n and vt.max_torque_z_nm == v.max_torque_z_nm
    for traj in (tr.smooth_square(), tr.hover((0.0, 0.0, -10.0), 0.0, 5.0)):
        r0 = simulate(v, traj)
        r1 = simulate(vt, traj)
        assert r0.exit_status == r1.exit_status
        np.testing.assert_allclose(r1.position_e, r0.position_e, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r1.euler_rad, r0.euler_rad, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r1.rotor_speed, r0.rotor_speed, rtol=1e-12)
    # the state derivative (the sensor truth of sitl) agrees to rounding
    s = initial_state(4, rotor_speed_rad_s=0.0)
    s[13:] = [480.0, 500.0, 520.0, 540.0]
    cmd = np.array([600.0, 400.0, 700.0, 300.0])
    np.testing.assert_allclose(state_derivative(vt, s, cmd), state_derivative(v, s, cmd),
                               rtol=1e-14, atol=1e-14)


# --- (b) hover with a real UIUC table -------------------------------------------------------

@pytest.fixture(scope="module")
def uiuc_vehicle(synthetic_uiuc_csv):
    """The thesis vehicle with the rotors of a UIUC-format table (synthetic 10x4.7 of
    tests/data: two blades, 10 in, C_T rising 22 % over 2,377-6,500 rpm), k_T and
    k_M from the measured C_T(ω), C_M(ω) at sea level; nominal constants = the table's
    first point (2,377 rpm: a controller tuned with a low-speed coefficient, so hover is
    not at its nominal speed)."""
    data = read_uiuc(synthetic_uiuc_csv)
    m = data.propeller("synthetic 10.0x4.7 - 2")
    table = RotorCoefficientTable.from_propeller(m.speed_rad_s, m.thrust_coeff, m.torque_coeff,
                                                 SEA_LEVEL_AIR_DENSITY, m.diameter_m)
    v = thesis_vehicle()
    kt = table.thrust_coefficient_n_s2[0]
    km = table.torque_coefficient_nm_s2[0]
    return v.replace(thrust_coefficient_n_s2=kt, torque_coefficient_nm_s2=km,
                     rotor_table=table, name="thesis vehicle, synthetic 10x4.7 table")


def test_uiuc_table_varies_over_the_hover_range(uiuc_vehicle):
    # the test is only meaningful if C_T changes between the nominal and the true hover
    t = uiuc_vehicle.rotor_table
    w_h = uiuc_vehicle.hover_rotor_speed_rad_s
    assert t.speed_rad_s[0] < w_h < t.speed_rad_s[-1]
    w_nom = math.sqrt(uiuc_vehicle.weight_n / (4 * uiuc_vehicle.thrust_coefficient_n_s2))
    assert abs(w_h / w_nom - 1) > 0.02


def test_hover_settles_where_the_table_carries_the_weight(uiuc_vehicle):
    v = uiuc_vehicle
    w_h = v.hover_rotor_speed_rad_s
    # closed-form check of the root: n·k_T(ω_h)·ω_h² = m·g (rel 1e-12)
    assert 4 * v.thrust_coefficient_at(w_h) * w_h**2 == pytest.approx(v.weight_n, rel=1e-12)
    # the measured package's root from (C_T, D) instead of k_T: checks the unit conversion
    # T = C_T·ρ·n²·D⁴ (the root itself is shared, physics.coefficient_table)
    from copterlab.measured.measured_propeller import MeasuredPropeller, speed_for_thrust

    t = v.rotor_table
    D = 0.254
    unit = SEA_LEVEL_AIR_DENSITY * D**4 / (2 * math.pi) ** 2
    prop = MeasuredPropeller("p", D, 0.12, 2, t.speed_rad_s,
                             np.array(t.thrust_coefficient_n_s2) / unit,
                             np.array(t.torque_coefficient_nm_s2) / unit / D)
    assert float(speed_for_thrust(v.weight_n / 4, prop, SEA_LEVEL_AIR_DENSITY)) == \
        pytest.approx(w_h, rel=1e-9)
    # a 30 s hover started at the nominal-constant hover speed (the controller's belief):
    # the rotors end at ω_h (rel 1e-6), not at the nominal speed
    w_nom = math.sqrt(v.weight_n / (4 * v.thrust_coefficient_n_s2))
    r = simulate(v, tr.hover((0.0, 0.0, -10.0), 0.0, 30.0),
                 options=SimulationOptions(initial_rotor_speed_rad_s=w_nom))
    assert r.completed
    w_end = r.rotor_speed[-1]
    np.testing.assert_allclose(w_end, w_h, rtol=1e-6)
    assert abs(w_end.mean() / w_nom - 1) > 0.02
    # yaw balance Σ s_i·k_M(ω_i)·ω_i² = 0 to 1e-6 of one rotor's torque; no yaw drift
    spin = v.spin_signs
    tau = sum(spin[i] * v.torque_coefficient_at(w_end[i]) * w_end[i]**2 for i in range(4))
    assert abs(tau) < 1e-6 * v.torque_coefficient_at(w_h) * w_h**2
    assert abs(r.euler_rad[-1, 2]) < 1e-6 and abs(r.omega_b[-1, 2]) < 1e-6
    # and the altitude is back on the reference to 0.1 mm (measured 66 µm: the slow mode of
    # the altitude integral still decaying from the sag of the wrong start speed)
    assert abs(r.position_e[-1, 2] + 10.0) < 1e-4


def test_plant_thrust_follows_the_table(uiuc_vehicle):
    # f = Σ k_T(ω_i)·ω_i² along b3 and τz = Σ s_i·k_M(ω_i)·ω_i² (level, at rest: ż̈ = f/m − g)
    v = uiuc_vehicle
    w = np.array([300.0, 420.0, 510.0, 640.0])
    s = initial_state(4)
    s[13:] = w
    ds = np.empty_like(s)
    derivative_full(s, w.copy(), plant_parameters(v), np.ascontiguousarray(v.mixer.matrix), 4,
                    ds)
    f = sum(v.thrust_coefficient_at(x) * x * x for x in w)
    tz = sum(v.spin_signs[i] * v.torque_coefficient_at(w[i]) * w[i] ** 2 for i in range(4))
    assert ds[5] == pytest.approx(f / v.mass_kg - v.gravity_m_s2, rel=1e-13)
    assert ds[12] * v.inertia_kg_m2[2] == pytest.approx(tz, rel=1e-12)


def test_batch_flies_a_tabulated_vehicle_like_the_single_run(uiuc_vehicle):
    # the batch runs a tabulated vehicle through the per-vehicle kernel: identical results
    setup = build_setup(uiuc_vehicle, tr.smooth_square())
    nv = 3
    PP = np.repeat(setup.plant_params[None, :], nv, axis=0)
    CP = np.repeat(setup.controller_params[None, :], nv, axis=0)
    b = run_batch(setup, PP, CP)
    r = simulate(uiuc_vehicle, tr.smooth_square(), record=False)
    assert r.completed and all(s.value == "completed" for s in b.exit_status)
    np.testing.assert_array_equal(b.max_abs_error_m, np.repeat(r.max_abs_error_m[None], nv, 0))
    mc = monte_carlo(8, vehicle=uiuc_vehicle)
    assert mc.batch.failure_rate == 0.0


# --- (d) sign and saturation ----------------------------------------------------------------

def test_table_rising_at_high_speed_raises_max_thrust():
    # k_T = c up to 800 rad/s, 1.2·c from 1000 rad/s: f_max = n·1.2·c·ω_max² exactly, 1.2×
    # the constant vehicle's; the yaw bound likewise with k_M; hover (492.8 rad/s) is in
    # the constant part, so its speed is √(mg/(n·c)) (closed form, rel 1e-12)
    v = thesis_vehicle()
    c, cm = v.thrust_coefficient_n_s2, v.torque_coefficient_nm_s2
    t = RotorCoefficientTable((100.0, 800.0, 1000.0), (c, c, 1.2 * c), (cm, cm, 1.3 * cm))
    vt = v.with_rotor_table(t)
    w = v.rotor_speed_max_rad_s
    assert vt.max_thrust_n == pytest.approx(4 * 1.2 * c * w**2, rel=1e-14)
    assert vt.max_thrust_n / v.max_thrust_n == pytest.approx(1.2, rel=1e-14)
    assert vt.max_torque_z_nm == pytest.approx(2 * 1.3 * cm * w**2, rel=1e-14)
    assert vt.hover_rotor_speed_rad_s == pytest.approx(v.hover_rotor_speed_rad_s, rel=1e-12)
    # nominal constants at hover: c and cm themselves
    assert vt.thrust_coefficient_n_s2 == pytest.approx(c, rel=1e-14)
    # the controller keeps the constants: its f_max is the nominal n·c·ω_max²
    assert vt.nominal().max_thrust_n == pytest.approx(v.max_thrust_n, rel=1e-14)
    # with 6 kg on board hover moves into the 1.2·c part: ω = √(mg/(n·1.2·c))
    heavy = vt.with_payload(6.0)
    assert heavy.hover_rotor_speed_rad_s > 1000.0
    assert heavy.hover_rotor_speed_rad_s == pytest.approx(
        math.sqrt(heavy.weight_n / (4 * 1.2 * c)), rel=1e-12)


def test_one_point_table_must_be_the_constants():
    v = thesis_vehicle()
    t = RotorCoefficientTable((500.0,), (2e-5,), (3e-7,))
    with pytest.raises(CopterlabError, match="one point is a constant"):
        v.replace(rotor_table=t)
    assert v.with_rotor_table(t).thrust_coefficient_n_s2 == 2e-5


def test_table_falling_below_weight_is_refused():
    # a table whose k_T at ω_max cannot lift the vehicle: the Vehicle says so
    v = thesis_vehicle()
    c = v.thrust_coefficient_n_s2
    t = RotorCoefficientTable((100.0, 1000.0), (c, 0.05 * c), (1e-7, 1e-7))
    with pytest.raises(CopterlabError, match="cannot hover"):
        v.with_rotor_table(t, nominal_at_hover=False)


@pytest.mark.parametrize("speeds, kt, km, what", [
    ((100.0, 100.0), (1e-5, 1e-5), (1e-7, 1e-7), "strictly increase"),
    ((100.0, 200.0), (1e-5, -1e-5), (1e-7, 1e-7), "thrust_coefficient_n_s2"),
    ((100.0, 200.0), (1e-5,), (1e-7, 1e-7), "same length"),
    ((100.0, math.nan), (1e-5, 1e-5), (1e-7, 1e-7), "speed_rad_s"),
])
def test_bad_tables_are_refused(speeds, kt, km, what):
    with pytest.raises(CopterlabError, match=what):
        RotorCoefficientTable(speeds, kt, km)


def test_program_allocation_refuses_a_table(uiuc_vehicle):
    with pytest.raises(CopterlabError, match="program_allocation"):
        simulate(uiuc_vehicle, tr.thesis_square(), mode="thesis", controller="thesis",
                 quirks=ThesisQuirks.all())


def test_rpm_units_of_the_uiuc_table(uiuc_vehicle):
    # the UIUC speeds are rpm in the file; the table holds rad/s (first point 2,000-3,000 rpm)
    first_rpm = uiuc_vehicle.rotor_table.speed_rad_s[0] / RPM
    assert 1000 < first_rpm < 4000
