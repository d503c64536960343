"""The generated frame: watertight meshes, closed-form vs mesh mass properties, the infill
mass model against the written STL files, propeller clearance, the thesis best-by-P build
on the Ender-3 (thesis Table 28), and splitting of a frame too large for it."""

import math

import numpy as np
import pytest

pytest.importorskip("manifold3d", reason="the generated frame needs the 'frame' extra")
trimesh = pytest.importorskip("trimesh", reason="the generated frame needs the 'frame' extra")

from copterlab.airframe.build import (  # noqa: E402
    FrameComponents,
    RotorLoads,
    frame_build,
    frame_for_build,
)
from copterlab.airframe.geometry import FrameSpec, generate  # noqa: E402
from copterlab.airframe.mass import frame_mass_kg  # noqa: E402
from copterlab.airframe.materials import MATERIALS, PrintSettings  # noqa: E402
from copterlab.airframe.solids import mesh_arrays, mesh_mass_properties  # noqa: E402
from copterlab.catalog import load_catalog  # noqa: E402
from copterlab.errors import CopterlabError  # noqa: E402

THESIS_D = 0.1524  # propeller 20 of the thesis catalog, 6 in


@pytest.fixture(scope="module")
def thesis_frame():
    return frame_for_build(load_catalog(), 32, 1, 37, 20, 4)


@pytest.fixture(scope="module")
def written(thesis_frame, tmp_path_factory):
    from copterlab.airframe.writers import write_all

    out = tmp_path_factory.mktemp("frame")
    return out, write_all(thesis_frame, out)


@pytest.mark.parametrize("rotors, layout, section", [(4, "x", "box"), (6, "+", "tube"),
                                                     (3, "x", "box")])
def test_meshes_are_watertight_and_match_the_closed_form(rotors, layout, section):
    g = generate(THESIS_D, rotors, FrameSpec(layout=layout, arm_section=section))
    cf_parts, mesh_parts = [], []
    for part in g.parts:
        v, f = mesh_arrays(part.solid.manifold())
        mesh = trimesh.Trimesh(v, f)
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume, part.name
        cf = part.solid.mass_properties()
        mine = mesh_mass_properties(v, f)
        # our integration against trimesh's (independent code), unit density
        assert mine.volume_m3 == pytest.approx(mesh.volume, rel=1e-9)
        np.testing.assert_allclose(mine.centre_m, mesh.center_mass, atol=1e-9)
        np.testing.assert_allclose(mine.inertia_about(mine.centre_m, 1.0),
                                   mesh.moment_inertia, rtol=1e-7, atol=1e-15)
        # closed form of the boxes and cylinders vs the polygon mesh: within 1 %
        assert cf.volume_m3 == pytest.approx(mesh.volume, rel=0.01), part.name
        cf_parts.append(cf)
        mesh_parts.append(mine)
    # the whole frame (every part at a uniform density) about its centre: within 1 %
    def total(props):
        v = sum(p.volume_m3 for p in props)
        c = sum(p.volume_m3 * p.centre_m for p in props) / v
        return sum(p.inertia_about(c, 1.0) for p in props)
    J_cf, J_mesh = total(cf_parts), total(mesh_parts)
    np.testing.assert_allclose(np.diag(J_cf), np.diag(J_mesh), rtol=0.01)
    assert abs(J_cf - J_mesh).max() <= 0.01 * np.diag(J_mesh).max()


@pytest.mark.parametrize("diameter_m, rotors, layout", [
    (0.1524, 4, "x"), (0.1524, 6, "+"), (0.254, 3, "x"), (0.0762, 8, "x"), (0.381, 4, "+")])
def test_propeller_tips_keep_the_clearance(diameter_m, rotors, layout):
    c = 0.10
    g = generate(diameter_m, rotors, FrameSpec(layout=layout, tip_clearance_ratio=c))
    pos = g.rotor_positions_m[:, :2]
    gaps = [np.linalg.norm(pos[i] - pos[j]) - diameter_m
            for i in range(rotors) for j in range(i + 1, rotors)]
    assert min(gaps) >= c * diameter_m * (1 - 1e-9)
    # every tip against the body's outline seen from above (all parts' z-extents overlap
    # the propeller plane's reach, so the plan view is the test)
    hx, hy = g.body_outer_m[0] / 2, g.body_outer_m[1] / 2
    for x, y in pos:
        d = math.hypot(max(abs(x) - hx, 0.0), max(abs(y) - hy, 0.0))
        assert d - diameter_m / 2 >= c * diameter_m * (1 - 1e-9)


def test_volume_density_infill_model_equals_the_reported_mass(thesis_frame, written):
    out, _ = written
    ps = PrintSettings()
    total = 0.0
    for p in thesis_frame.pieces:
        mesh = trimesh.load_mesh(out / "parts" / f"{p.name}.stl")
        assert mesh.is_watertight and mesh.is_volume
        V, A = mesh.volume * 1e-9, mesh.area * 1e-6  # the files are in mm
        shell = min(V, A * ps.shell_thickness_m)
        rho = MATERIALS[p.piece.material].density_kg_m3
        expected = rho * (shell + ps.infill * (V - shell))
        assert p.mass_kg == pytest.approx(expected, rel=1e-4), p.name  # float32 STL
        total += p.mass_kg
        three = trimesh.load_mesh(out / "parts" / f"{p.name}.3mf")
        assert three.volume == pytest.approx(mesh.volume, rel=1e-4)
    from copterlab.airframe.mass import fastener_mass_kg

    screws = sum(k * fastener_mass_kg(n) for n, k in thesis_frame.fasteners.items())
    assert thesis_frame.frame_mass_kg == pytest.approx(total + screws, rel=1e-12)
    # the search's and the evaluation's figure is the same model
    assert frame_mass_kg(THESIS_D, 4) == pytest.approx(thesis_frame.frame_mass_kg, rel=1e-9)


def test_thesis_best_by_p_fits_the_ender3_and_passes_its_checks(thesis_frame):
    fb = thesis_frame
    assert fb.passed, [c for c in fb.checks if not c.passed]
    assert all(p.piece.fits for p in fb.pieces)
    for p in fb.pieces:
        assert all(s <= v for s, v in zip(p.piece.bed_size_m, (0.220, 0.220, 0.250),
                                          strict=True))
    names = {c.name for c in fb.checks}
    assert {"arm_root_stress", "arm_tip_deflection", "arm_resonance", "propeller_tip_gap",
            "propeller_body_gap", "battery_fits", "fits_printer"} <= names
    # the formula's airframe (eqs 3.7-3.9, the spec's reference value) for comparison
    assert fb.formula_mass_kg == pytest.approx(0.2135, abs=5e-5)
    # closed-form inertia of the frame vs the mesh integration within 1 %
    np.testing.assert_allclose(np.diag(fb.frame_closed_form.inertia_kg_m2),
                               np.diag(fb.frame.inertia_kg_m2), rtol=0.01)
    # symmetric X frame: products of inertia vanish, centre of mass on the axis
    J = fb.vehicle.inertia_kg_m2
    assert abs(J - np.diag(np.diag(J))).max() < 1e-6 * J.max()
    assert np.abs(fb.vehicle.centre_m[:2]).max() < 1e-9


def test_summary_and_files(thesis_frame, written):
    import json

    out, files = written
    doc = json.loads((out / "frame.json").read_text())
    assert doc["mass_kg"] == pytest.approx(thesis_frame.frame_mass_kg)
    assert len(doc["inertia_kg_m2"]) == 3 and doc["passed"] is True
    assert all("margin" in c for c in doc["checks"])
    assert all(len(p["bounding_box_m"]) == 2 for p in doc["parts"])
    assert "estimate" in doc["estimate_note"]
    bom = (out / "bom.csv").read_text()
    assert "M3x" in bom and "M3 nut" in bom and "battery 32" in bom
    for name in ("assembly.png", "exploded.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(files["meshes"]) == 2 * len(thesis_frame.pieces)


def test_a_frame_larger_than_the_printer_is_split_into_pieces_that_fit():
    fb = frame_build(0.508, 4, components=FrameComponents(
        battery_mass_kg=2.0, motor_mass_kg=0.3, propeller_mass_kg=0.05, esc_mass_kg=0.05),
        loads=RotorLoads(max_thrust_n=60.0, hover_speed_rad_s=400.0, max_speed_rad_s=800.0))
    printed = [p for p in fb.pieces if p.piece.printed]
    assert len(printed) > len(fb.geometry.parts)
    assert all(p.piece.fits for p in printed)
    assert any(p.piece.role == "splice" for p in printed)
    assert fb.fasteners.get("M3x16 socket head", 0) >= 4
    check = next(c for c in fb.checks if c.name == "fits_printer")
    assert check.passed
    assert frame_mass_kg(0.508, 4) == pytest.approx(fb.frame_mass_kg, rel=1e-9)


def test_bad_choices_are_one_line_errors():
    with pytest.raises(CopterlabError, match="layout"):
        FrameSpec(layout="h")
    with pytest.raises(CopterlabError, match="material"):
        FrameSpec(material="wood")
    with pytest.raises(CopterlabError, match="not printable"):
        FrameSpec(material="carbon-tube")
    with pytest.raises(CopterlabError, match="rotor count"):
        generate(0.15, 2)
