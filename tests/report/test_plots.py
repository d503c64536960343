"""The plots a user sees first (issue 11 item 9), checked through the matplotlib objects:
each module's ``_save`` is wrapped so the test reads the Figure before it is closed."""

import numpy as np
import pytest

from copterlab.report import design_plots, flight_plots, mission_plots, search_plots


@pytest.fixture
def figures(monkeypatch):
    """name of the PNG → facts read off its Figure at save time."""
    seen = {}

    def capture(module):
        original = module._save

        def _save(fig, path):
            fig.canvas.draw()
            axes = []
            for ax in fig.axes:
                legend = ax.get_legend()
                axes.append({
                    "ax": ax, "xlim": ax.get_xlim(), "ylim": ax.get_ylim(),
                    "zlim": ax.get_zlim() if hasattr(ax, "get_zlim") else None,
                    "xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(),
                    "zlabel": ax.get_zlabel() if hasattr(ax, "get_zlabel") else None,
                    "title": ax.get_title(), "texts": [t.get_text() for t in ax.texts],
                    "legend_box": None if legend is None else
                    legend.get_window_extent().transformed(fig.transFigure.inverted()),
                    "box": ax.get_position(),
                    "legend": [] if legend is None else [t.get_text()
                                                         for t in legend.get_texts()]})
            seen[path.name if hasattr(path, "name") else str(path)] = {
                "suptitle": fig._suptitle.get_text() if fig._suptitle else "", "axes": axes}
            return original(fig, path)

        monkeypatch.setattr(module, "_save", _save)

    for m in (design_plots, flight_plots, mission_plots, search_plots):
        capture(m)
    return seen


def test_fly_hover_trajectory_is_not_stretched(tmp_path, figures):
    from copterlab.flight.simulate import simulate
    from copterlab.flight.trajectory import hover
    from copterlab.flight.vehicle import thesis_vehicle

    result = simulate(thesis_vehicle(), hover((0.0, 0.0, -10.0), 0.0, 3.0))
    result.plot(tmp_path, prefix="h", scenario="hover")
    traj = figures["h_trajectory.png"]
    assert traj["suptitle"].startswith("hover: ")
    ax3d = traj["axes"][0]
    spans = [lim[1] - lim[0] for lim in (ax3d["xlim"], ax3d["ylim"], ax3d["zlim"])]
    # the z wiggle of a steady hover is sub-millimetre: the axes keep ≥ 1 m, one scale
    assert min(spans) >= 1.0 and max(spans) == pytest.approx(min(spans), rel=1e-9)
    assert ax3d["zlim"][0] < -10.0 < ax3d["zlim"][1]
    assert "altitude" in ax3d["zlabel"] and "up" in ax3d["zlabel"]
    pos = figures["h_position.png"]
    assert pos["suptitle"].startswith("hover: ")
    z = pos["axes"][2]
    assert "altitude" in z["ylabel"] and "[m]" in z["ylabel"]
    assert z["ylim"][1] - z["ylim"][0] >= 1.0
    for a in pos["axes"]:
        assert a["ylabel"].endswith("[m]")


def test_mission_timeseries_labels_phases_and_keeps_the_legends_off(tmp_path, figures,
                                                                  best_quad):
    from copterlab.mission.plan import MissionSpec
    from copterlab.mission.simulate import simulate_mission

    r = simulate_mission(best_quad, MissionSpec(distance_m=150.0, payload_kg=0.5))
    r.plot(tmp_path)
    ts = figures["mission_timeseries.png"]
    top = ts["axes"][0]
    phases = [p.name.replace("_", " ") for p in r.plan.phases]
    assert set(phases) <= set(top["texts"]), (phases, top["texts"])
    assert "altitude" in top["ylabel"] and "[m]" in top["ylabel"]
    for a in ts["axes"]:
        if a["legend_box"] is not None:  # legends sit right of the plotting area
            assert a["legend_box"].x0 >= a["box"].x1 - 1e-6, a["ylabel"]
    volt = next(a for a in ts["axes"] if a["ylabel"] == "battery voltage [V]")
    assert any("U_t = U_oc − R_b·I_b" in s for s in volt["legend"])
    assert any("U_oc(SoC)" in s and "charge curve" in s for s in volt["legend"])
    assert not any("constant" in s for s in volt["legend"])
    assert r.open_circuit_voltage_v == pytest.approx(14.8)
    # both fall with the charge; the terminal voltage is the open-circuit one less the sag
    assert r.open_circuit_series_v[-1] < r.open_circuit_series_v[0] == pytest.approx(16.8)
    assert np.all(np.diff(r.open_circuit_series_v) <= 0.0)
    assert r.terminal_voltage_v[-1] < r.terminal_voltage_v[0]
    assert np.all(r.terminal_voltage_v < r.open_circuit_series_v)


def test_endurance_vs_batteries_says_why_it_stops(tmp_path, figures):
    from copterlab.catalog import load_catalog
    from copterlab.design.curves import endurance_vs_batteries
    from copterlab.design.evaluate import evaluate_build

    cat = load_catalog()
    from copterlab.design.options import DesignOptions

    # the thesis propeller formula (the reference count of 14 batteries is the formula's)
    perf = evaluate_build(cat, battery=32, esc=1, motor=37, propeller=20, rotors=4,
                          options=DesignOptions(propeller_coefficients="formula"))
    curve = endurance_vs_batteries(cat, perf, max_batteries=50)
    assert curve.stop_reason == "cannot_hover" and curve.batteries[-1] == 14
    curve.plot(tmp_path / "b.png")
    texts = figures["b.png"]["axes"][0]["texts"]
    assert any("ends at 14: with 15 batteries the build cannot hover" in t for t in texts)
    short = endurance_vs_batteries(cat, perf, max_batteries=5)
    short.plot(tmp_path / "c.png")
    assert any("largest number asked for" in t for t in figures["c.png"]["axes"][0]["texts"])


def test_pareto_front_stands_out_of_the_background(tmp_path, figures):
    from copterlab.catalog import load_catalog
    from copterlab.design.search import search

    cat = load_catalog()
    result = search(cat, rotors=(4,), pareto="payload_kg:max,cost_usd:min",
                    sample_rows=2000)
    search_plots.plot_pareto(result, tmp_path)
    ax = figures["pareto_front.png"]["axes"][0]["ax"]
    (scatter,) = ax.collections
    (front,) = ax.lines
    assert scatter.get_alpha() <= 0.2 and front.get_linewidth() >= 2
    assert front.get_zorder() > scatter.get_zorder()
    assert np.allclose(scatter.get_facecolor()[0][:3], scatter.get_facecolor()[0][0])  # grey
    assert "minimised" in ax.get_ylabel() and "maximised" in ax.get_xlabel()
