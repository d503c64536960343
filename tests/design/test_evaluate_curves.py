"""Curves of one build (propulsion spec, "Curves"): hover endurance against payload and
against the number of batteries carried in parallel. Asserted numbers are the build's own
evaluation (first point), closed forms of the hover chain, and the definitions of
docs/design-model.md."""

import numpy as np
import pytest

from copterlab.catalog import load_catalog
from copterlab.design.curves import endurance_vs_batteries, endurance_vs_payload
from copterlab.design.evaluate import evaluate_build
from copterlab.design.options import DesignOptions
from copterlab.errors import CopterlabError

SET = {"rotors": 4, "battery": 32, "esc": 1, "motor": 37, "propeller": 20}
THESIS = DesignOptions(mode="thesis")


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


@pytest.fixture(scope="module")
def build(catalog):
    return evaluate_build(catalog, **SET, options=THESIS)


def test_payload_curve_grid_and_ends(catalog, build):
    curve = endurance_vs_payload(catalog, build)
    # 0, 0.01, …, 4.79 kg ≤ m_load = 4.7976 kg: 480 points
    assert len(curve.payload_kg) == 480
    np.testing.assert_allclose(curve.payload_kg, np.arange(480) * 0.01, rtol=0, atol=0)
    assert curve.payload_kg[-1] <= build.payload_kg < curve.payload_kg[-1] + 0.01
    # first point is the build's hover (same chain)
    assert curve.hover_endurance_min[0] == pytest.approx(build.hover_endurance_min, rel=1e-14)
    assert curve.hover_throttle[0] == pytest.approx(build.hover_throttle, rel=1e-14)
    # sign: heavier, shorter; throttle stays ≤ 1 up to the maximum payload
    assert np.all(np.diff(curve.hover_endurance_min) < 0)
    assert np.all(curve.hover_throttle <= 1.0)
    assert curve.hover_throttle[-1] > 0.99
    assert curve.within_limits.all()
    np.testing.assert_allclose(curve.mass_kg, build.mass_kg + curve.payload_kg, rtol=1e-15)


def test_payload_curve_from_mapping_and_step(catalog, build):
    curve = endurance_vs_payload(catalog, SET, THESIS, step_kg=0.5)
    assert curve.payload_kg.tolist() == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5]
    fine = endurance_vs_payload(catalog, build)
    assert curve.hover_endurance_min[2] == pytest.approx(fine.hover_endurance_min[100],
                                                         rel=1e-12)
    frame = curve.to_dataframe()
    assert list(frame.columns)[:3] == ["payload_kg", "mass_kg", "hover_endurance_min"]


def test_battery_curve_definition(catalog, build):
    curve = endurance_vs_batteries(catalog, build, max_batteries=5)
    assert curve.batteries.tolist() == [1, 2, 3, 4, 5]
    assert curve.stop_reason == "max_batteries"
    assert curve.hover_endurance_min[0] == pytest.approx(build.hover_endurance_min, rel=1e-14)
    b = catalog.batteries.loc[32]
    # capacity ×k, cost ×k, mass: +1.25·m_b per extra battery (program mass model)
    np.testing.assert_allclose(curve.capacity_mah, b.capacity_mah * np.arange(1, 6))
    np.testing.assert_allclose(np.diff(curve.mass_kg), 1.25 * b.mass_kg, rtol=1e-12)
    np.testing.assert_allclose(np.diff(curve.cost_usd), b.cost_usd, rtol=1e-12)
    # a second battery more than doubles nothing: endurance rises but less than ×2
    assert curve.hover_endurance_min[0] < curve.hover_endurance_min[1] < (
        2 * curve.hover_endurance_min[0])
    assert curve.feasible.all() and curve.first_failed_check == [""] * 5


def test_battery_curve_eq319_mass(catalog):
    curve = endurance_vs_batteries(catalog, SET, DesignOptions(mass_model="eq3.19"),
                                   max_batteries=3)
    m_b = catalog.batteries.loc[32, "mass_kg"]
    np.testing.assert_allclose(np.diff(curve.mass_kg), m_b, rtol=1e-12)


def test_battery_curve_stops_when_it_cannot_hover(catalog, build):
    curve = endurance_vs_batteries(catalog, build, max_batteries=50)
    assert curve.stop_reason == "cannot_hover"
    k = len(curve.batteries)
    assert 1 < k < 50
    # the next battery would make n·T_max ≤ m·g: m(k+1) = m(k) + 1.25·m_b ≥ lift/g
    lift_kg = 4 * build.max_thrust_per_rotor_n / 9.81
    m_b = catalog.batteries.loc[32, "mass_kg"]
    assert curve.mass_kg[-1] < lift_kg <= curve.mass_kg[-1] + 1.25 * m_b
    assert np.all(curve.payload_kg > 0)


def test_curves_of_a_build_that_cannot_hover(catalog):
    # (1, 4, 3, 30): full-throttle lift is 5 % of the weight (test_evaluate_checks).
    build = evaluate_build(catalog, battery=1, esc=4, motor=3, propeller=30, rotors=4,
                           options=THESIS)
    payload = endurance_vs_payload(catalog, build)
    assert payload.payload_kg.tolist() == [0.0]
    batteries = endurance_vs_batteries(catalog, build)
    assert len(batteries.batteries) == 0 and batteries.stop_reason == "cannot_hover"


def test_plots_are_png_files(catalog, build, tmp_path):
    p = endurance_vs_payload(catalog, build).plot(tmp_path / "a" / "payload.png")
    b = endurance_vs_batteries(catalog, build).plot(tmp_path / "batteries.png")
    for path in (p, b):
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a", "batteries.png"]  # no temp
    empty = endurance_vs_batteries(
        catalog, dict(SET, battery=1, esc=4, motor=3, propeller=30), THESIS)
    assert empty.plot(tmp_path / "empty.png").exists()


def test_plot_axes_are_labelled(catalog, build, tmp_path, monkeypatch):
    # Capture the figure before it is closed to check the labels with units and the title.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    seen = []
    monkeypatch.setattr(plt, "close", lambda fig: seen.append(fig))
    endurance_vs_payload(catalog, build).plot(tmp_path / "p.png")
    endurance_vs_batteries(catalog, build).plot(tmp_path / "b.png")
    (ax1,), (ax2,) = seen[0].axes, seen[1].axes
    assert ax1.get_xlabel() == "payload [kg]" and ax1.get_ylabel() == "hover endurance [min]"
    assert ax2.get_xlabel() == "batteries carried in parallel [-]"
    for ax in (ax1, ax2):
        assert "battery 32, ESC 1, motor 37, propeller 20" in ax.get_title()
    monkeypatch.undo()
    for fig in seen:
        plt.close(fig)


@pytest.mark.parametrize("kwargs, match", [
    ({"step_kg": 0.0}, "payload step must be a finite number > 0 kg"),
    ({"step_kg": float("nan")}, "payload step"),
    ({"step_kg": 1e-9}, "use a larger step"),
])
def test_bad_payload_curve_input(catalog, build, kwargs, match):
    with pytest.raises(CopterlabError, match=match):
        endurance_vs_payload(catalog, build, **kwargs)


@pytest.mark.parametrize("value", [0, 1001, 2.5, True])
def test_bad_max_batteries(catalog, build, value):
    with pytest.raises(CopterlabError, match="max_batteries must be an integer in 1..1000"):
        endurance_vs_batteries(catalog, build, max_batteries=value)


def test_bad_build_argument(catalog):
    with pytest.raises(CopterlabError, match="build is missing rotors"):
        endurance_vs_payload(catalog, {"battery": 32, "esc": 1, "motor": 37, "propeller": 20})
    with pytest.raises(CopterlabError, match="a build is a BuildPerformance or a mapping"):
        endurance_vs_batteries(catalog, (4, 32, 1, 37, 20))
    with pytest.raises(CopterlabError, match="battery id 99 is not in the batteries table"):
        endurance_vs_batteries(catalog, dict(SET, battery=99))
