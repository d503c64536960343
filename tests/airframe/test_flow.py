"""The generated frame's mass and inertia flow on: evaluation, the search, the vehicle of a
build and its flight (docs/airframe.md, "Mass and inertia flow on")."""

import numpy as np
import pytest

pytest.importorskip("manifold3d", reason="the generated frame needs the 'frame' extra")
pytest.importorskip("trimesh", reason="the generated frame needs the 'frame' extra")

from catalog_subset import thesis_subset  # noqa: E402
from copterlab.airframe.mass import frame_mass_kg  # noqa: E402
from copterlab.catalog import load_catalog  # noqa: E402
from copterlab.design.evaluate import evaluate_build  # noqa: E402
from copterlab.design.options import DesignOptions  # noqa: E402
from copterlab.errors import CopterlabError  # noqa: E402

THESIS = load_catalog()
GENERATED = DesignOptions(frame="generated")


def test_thesis_mode_keeps_the_formula():
    with pytest.raises(CopterlabError, match="thesis mode"):
        DesignOptions(mode="thesis", frame="generated")
    with pytest.raises(CopterlabError, match="frame must be one of"):
        DesignOptions(frame="printed")
    assert DesignOptions.thesis().frame == "formula"


def test_evaluation_takes_the_generated_mass():
    formula = evaluate_build(THESIS, 32, 1, 37, 20, 4, DesignOptions())
    gen = evaluate_build(THESIS, 32, 1, 37, 20, 4, GENERATED)
    assert formula.airframe_mass_kg == pytest.approx(0.2135, abs=5e-5)  # eqs 3.7-3.9
    assert gen.airframe_mass_kg == pytest.approx(frame_mass_kg(0.1524, 4), rel=1e-12)
    # only m_af changes in the total mass (the 1.25 factor stays on the components)
    assert gen.mass_kg - formula.mass_kg == pytest.approx(
        gen.airframe_mass_kg - formula.airframe_mass_kg, rel=1e-12)
    assert gen.frontal_area_m2 == formula.frontal_area_m2  # eqs 3.10-3.11 either way


def test_search_and_evaluation_agree_with_the_generated_frame():
    from copterlab.design.search import CRITERION, search

    cat = thesis_subset([30, 32], [1], [36, 37], [18, 20, 30])
    result = search(cat, rotors=[4], options=GENERATED, pareto=None)
    pick = result.rotors[4].best[CRITERION]
    ref = evaluate_build(cat, pick.battery, pick.esc, pick.motor, pick.propeller, 4,
                         GENERATED)
    assert pick.metrics["mass_kg"] == pytest.approx(ref.mass_kg, rel=1e-9)
    assert pick.metrics["payload_kg"] == pytest.approx(ref.payload_kg, rel=1e-9)
    formula = search(cat, rotors=[4], options=DesignOptions(), pareto=None)
    assert formula.rotors[4].feasible_sets >= 1


def test_the_vehicle_of_a_build_flies_the_smooth_square_as_well_as_before():
    from copterlab.flight.simulate import simulate
    from copterlab.flight.trajectory import smooth_square
    from copterlab.mission.vehicle_from_build import vehicle_from_build

    before = vehicle_from_build(THESIS, 32, 1, 37, 20, 4, DesignOptions())
    after = vehicle_from_build(THESIS, 32, 1, 37, 20, 4, GENERATED)
    assert before.inertia.source == "formula" and after.inertia.source == "generated"
    assert "generated frame" in after.inertia.label
    assert after.mass_kg == pytest.approx(
        evaluate_build(THESIS, 32, 1, 37, 20, 4, GENERATED).mass_kg, rel=1e-9)
    assert after.vehicle.arm_length_m > before.vehicle.arm_length_m
    assert min(after.inertia.inertia_kg_m2) > min(before.inertia.inertia_kg_m2)
    rb = simulate(before.vehicle, smooth_square()).to_dict()
    ra = simulate(after.vehicle, smooth_square()).to_dict()
    assert ra["exit_status"] == rb["exit_status"] == "completed"
    for axis in "xyz":
        # as well as before: within 10 % (and 1 mm) of the formula vehicle's errors
        assert ra["max_abs_error_m"][axis] <= 1.1 * rb["max_abs_error_m"][axis] + 1e-3
        assert ra["rms_error_m"][axis] <= 1.1 * rb["rms_error_m"][axis] + 1e-3
    assert np.isfinite(list(after.inertia.inertia_kg_m2)).all()
