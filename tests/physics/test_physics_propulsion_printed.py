"""The shared propulsion physics against what the thesis printed.

Sources: Table 1 (air at 200 m, 40 °C), appendix A (C_T, C_M, C_d of every propeller and
the quadrotor airframe mass and area), appendix B (K_E, K_T of every motor), as stored in
``catalog/data/*_printed_*.csv``. Tolerance: half a unit of the last printed digit (the
number of decimals is read from each printed value), except where stated.
"""

import math

import pandas as pd
import pytest

from copterlab.catalog import load_catalog, thesis_catalog_dir
from copterlab.physics import airframe, atmosphere, motor, propeller
from copterlab.units import RPM


def _printed(name: str) -> pd.DataFrame:
    """A printed table with its values kept as the strings they were printed as."""
    table = pd.read_csv(thesis_catalog_dir() / name, dtype=str)
    table.index = table.pop("id").astype(int)
    return table


def _decimals(text: str) -> int:
    """Decimals of a printed number ("0.0464" → 4, "8.89e-05" → 7)."""
    text = text.strip().lower()
    if "e" in text:
        mantissa, exponent = text.split("e")
        digits = len(mantissa.split(".")[1]) if "." in mantissa else 0
        return digits - int(exponent)
    return len(text.split(".")[1]) if "." in text else 0


def _half_ulp(column: pd.Series) -> pd.Series:
    return 0.5 * 10.0 ** -column.map(_decimals).astype(float)


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


def test_decimals_helper():
    assert _decimals("0.0464") == 4
    assert _decimals("8.89e-05") == 7
    assert _decimals("12") == 0


# --- Table 1 -------------------------------------------------------------------------

def test_table1_pressure():
    # Table 1: P_a = 99132.49 Pa at h = 200 m, T_t = 40 °C (printed to 0.01 Pa).
    assert atmosphere.air_pressure(200.0, 40.0) == pytest.approx(99132.49, abs=0.005)


def test_table1_density():
    # Table 1 / propulsion spec: ρ = 1.10336 kg/m³ (printed to 5 decimals).
    assert atmosphere.air_density(200.0, 40.0) == pytest.approx(1.10336, abs=0.5e-5)


def test_density_at_sea_level_zero_celsius_is_rho0():
    # Closed form of eq 3.2: h = 0, T = 0 °C gives ρ0 = 1.293 kg/m³ exactly.
    assert atmosphere.air_density(0.0, 0.0) == pytest.approx(1.293, rel=1e-15)


def test_density_falls_with_altitude_and_temperature():
    # Sign: thinner air higher up and in warmer air (eqs 3.1-3.2).
    assert atmosphere.air_density(1000.0, 40.0) < atmosphere.air_density(200.0, 40.0)
    assert atmosphere.air_density(200.0, 45.0) < atmosphere.air_density(200.0, 40.0)


# --- appendix A: propeller coefficients ----------------------------------------------

PROPELLER_COLUMNS = [
    ("thrust_coefficient_ct", "thrust"),
    ("torque_coefficient_cm", "torque"),
    ("blade_drag_coefficient_cd", "drag"),
]


@pytest.mark.parametrize("column, kind", PROPELLER_COLUMNS)
def test_printed_propeller_coefficients(catalog, column, kind):
    # Appendix A prints C_T, C_M, C_d to 4 decimals; the catalog README states that the
    # formulas reproduce them for 42 of 43 propellers (not propeller 7).
    printed = _printed("propellers_printed_coefficients.csv")
    p = catalog.propellers
    computed = {
        "thrust": propeller.thrust_coefficient(p.diameter_m, p.pitch_m, p.blades),
        "torque": propeller.torque_coefficient(p.diameter_m, p.pitch_m, p.blades),
        "drag": propeller.blade_drag_coefficient(p.diameter_m, p.pitch_m),
    }[kind]
    values = printed[column].astype(float)
    error = (computed - values).abs()
    bad = sorted(error[error > _half_ulp(printed[column]) + 1e-12].index)
    assert bad == [7]


@pytest.mark.parametrize("column", ["airframe_mass_kg_quad", "airframe_area_m2_quad"])
def test_printed_quadrotor_airframe(catalog, column):
    # Appendix A prints the quadrotor airframe mass [kg] (4 decimals) and frontal area
    # [m²] (7 decimals) per propeller diameter (eqs 3.6-3.11); all 43 rows reproduce.
    printed = _printed("propellers_printed_coefficients.csv")
    d = catalog.propellers.diameter_m
    computed = (airframe.airframe_mass(d, 4) if column.startswith("airframe_mass")
                else airframe.frontal_area(d, 4))
    error = (computed - printed[column].astype(float)).abs()
    assert (error <= _half_ulp(printed[column]) + 1e-12).all(), error.idxmax()


def test_spec_quadrotor_airframe_d_6in():
    # Propulsion spec: D = 0.1524 m quadrotor gives m_af = 0.2135 kg and S = 0.1122 m².
    assert airframe.airframe_mass(0.1524, 4) == pytest.approx(0.2135, abs=0.5e-4)
    assert airframe.frontal_area(0.1524, 4) == pytest.approx(0.1122, abs=0.5e-4)


# --- appendix B: motor constants -----------------------------------------------------

def _back_emf_v_per_rpm(motors):
    si = motor.back_emf_constant(motors.kv_rpm_per_v, motors.no_load_current_a,
                                 motors.no_load_voltage_v, motors.resistance_ohm)
    return si * RPM


def test_printed_back_emf_constant(catalog):
    # Appendix B prints K_E [V/rpm] (eq 3.12) for all 50 motors at its printed precision.
    printed = _printed("motors_printed_constants.csv")
    column = printed["back_emf_constant_v_per_rpm"]
    error = (_back_emf_v_per_rpm(catalog.motors) - column.astype(float)).abs()
    assert (error <= _half_ulp(column) + 1e-15).all(), error.idxmax()


def test_printed_torque_constant_thesis_factor(catalog):
    # Appendix B prints the program's K_T = 9.55·K_E[V/rpm] [N·m/A]: the thesis-mode
    # torque constant (torque_constant with THESIS_TORQUE_CONSTANT_FACTOR) reproduces all
    # 50 at printed precision.
    printed = _printed("motors_printed_constants.csv")
    column = printed["torque_constant_nm_per_a"]
    m = catalog.motors
    ke = motor.back_emf_constant(m.kv_rpm_per_v, m.no_load_current_a, m.no_load_voltage_v,
                                 m.resistance_ohm)
    kt = motor.torque_constant(ke, motor.THESIS_TORQUE_CONSTANT_FACTOR)
    error = (kt - column.astype(float)).abs()
    assert (error <= _half_ulp(column) + 1e-15).all(), error.idxmax()


def test_si_torque_constant_is_below_the_printed_one(catalog):
    # Default mode: K_T = K_E exactly in SI (eq 3.12, power balance K_E·ω·I = K_T·I·ω), so
    # every printed K_T (9.55 instead of 60/2π = 9.5493) exceeds it by 9.55·2π/60 − 1 =
    # 7.37e-5 relative; the printed 4-5 digits cannot resolve that, so only the sign and
    # the size of the gap against the printed column are checked (within print precision).
    printed = _printed("motors_printed_constants.csv")
    column = printed["torque_constant_nm_per_a"].astype(float)
    m = catalog.motors
    kt = motor.torque_constant(motor.back_emf_constant(
        m.kv_rpm_per_v, m.no_load_current_a, m.no_load_voltage_v, m.resistance_ohm))
    gap = 9.55 * 2.0 * math.pi / 60.0 - 1.0
    assert gap == pytest.approx(7.37e-5, rel=1e-3)
    error = (column - kt * (1.0 + gap)).abs()
    assert (error <= _half_ulp(printed["torque_constant_nm_per_a"]) + 1e-15).all()
