"""ESC switching loss (issue 10 item 4) in the mission loop: the same model as the design.

References: with σ = U_e0/U_b (no sag) the loop's battery current at the design hover speed
equals the design model's hover current with the same k_sw (rel 1e-12, as
test_mission_energy); the closed form ΔI_b = n·k_sw·I_m; thesis mode ignores the column.
"""

import dataclasses

import pytest

from copterlab.catalog import Catalog
from copterlab.design.options import DesignOptions
from copterlab.mission.energy import EnergyParameters, battery_state
from copterlab.mission.vehicle_from_build import vehicle_from_build
from copterlab.units import RPM

K_SW = 0.06


@pytest.fixture(scope="module")
def lossy_catalog(catalog):
    escs = catalog.escs.copy()
    escs["switching_loss_coeff"] = K_SW
    return Catalog(propellers=catalog.propellers, motors=catalog.motors, escs=escs,
                   batteries=catalog.batteries, source="k_sw")


def test_loop_current_is_the_design_current_with_switching(best_quad, lossy_catalog):
    # the same design options as best_quad (default mode, the thesis propeller formula)
    lossy = vehicle_from_build(lossy_catalog, 32, 1, 37, 20, 4,
                               DesignOptions(propeller_coefficients="formula"))
    assert lossy.esc_switching_coeff == K_SW
    # the design's battery: σ = U_e0/U_b and constant U_b (no charge curve)
    e = dataclasses.replace(EnergyParameters.from_build(lossy), esc_at_terminal_voltage=False,
                            voltage_curve=False)
    assert e.esc_switching_coeff == K_SW
    w = lossy.design.hover_speed_rpm * RPM
    assert w == pytest.approx(best_quad.design.hover_speed_rpm * RPM, rel=1e-15)
    st = battery_state(e, [w] * 4)
    assert st["battery_current_a"] == pytest.approx(lossy.hover_current_a, rel=1e-12)
    # I_b(k_sw) − I_b(0) = n·k_sw·I_m at the same hover point
    # (I_m from the lossless design: I_b = n·σ·I_m + I_other)
    i_m = (best_quad.hover_current_a - e.other_current_a) / 4 / float(
        best_quad.design.hover_throttle)
    assert lossy.hover_current_a - best_quad.hover_current_a == pytest.approx(4 * K_SW * i_m,
                                                                              rel=1e-9)


def test_thesis_mode_mission_ignores_the_column(catalog, lossy_catalog):
    options = DesignOptions(mode="thesis")
    a = vehicle_from_build(catalog, 32, 1, 37, 20, 4, options=options)
    b = vehicle_from_build(lossy_catalog, 32, 1, 37, 20, 4, options=options)
    assert b.esc_switching_coeff == 0.0
    assert a.hover_current_a == b.hover_current_a
    w = a.design.hover_speed_rpm * RPM
    assert (battery_state(EnergyParameters.from_build(a), [w] * 4)
            == battery_state(EnergyParameters.from_build(b), [w] * 4))
