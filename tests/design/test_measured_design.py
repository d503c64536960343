"""Measured propeller tables C_T(ω), C_M(ω) in one-build evaluation and in the search
(issue 7).

References:
- (a) a table whose every value is the propeller's formula C_T, C_M is the formula: the
  table path (exact roots of ``physics.coefficient_table``, the linear θ scan) must give
  the closed forms' numbers. The roots stop at 1e-14 relative (Newton in its bracket), so
  every metric agrees to 1e-12 relative, except where the model itself cancels: payload
  = n·T_max/g − m is compared to 1e-12 of n·T_max/g, θ_max = acos(1/λ) through
  cos θ_max = 1/λ, and V_max where λ > 1.01 (near λ = 1 both are square-root-steep);
- (b) UIUC-format tables (synthetic, tests/data): the search equals ``evaluate_sets`` on
  the same sets (the contract of docs/design-model.md, metrics rel 1e-9, counts exact), and
  the hover and full-throttle speeds solve their equations with ``np.interp`` of the tables (an
  independent interpolation) to rel 1e-12;
- (c) the thrust-stand calibration's measured table drives ``copterlab evaluate``;
- (d) ``measured`` without a table is an error naming the propeller id.
"""

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from copterlab.catalog import Catalog, load_catalog, save_catalog
from copterlab.cli import app
from copterlab.design.evaluate import (
    CHECK_NAMES,
    METRIC_NAMES,
    build_parameters,
    evaluate_build,
    evaluate_sets,
)
from copterlab.design.options import DesignOptions, propeller_model_options
from copterlab.design.search import OBJECTIVES, search
from copterlab.errors import CopterlabError
from copterlab.measured.measured_propeller import MeasuredPropeller
from copterlab.measured.propeller_fit import UIUC_REFIT_CONSTANTS
from copterlab.measured.uiuc import read_uiuc
from copterlab.physics import motor as _motor
from copterlab.physics import propeller as _propeller
from copterlab.units import RPM

THESIS = load_catalog()
runner = CliRunner()

UIUC_NAMES = ("synthetic 7.0x6.0 - 2", "synthetic 4.5x3.0 - 2", "synthetic 5.0x3.0 - 2")
"""Three synthetic tables in the UIUC format (tests/data/uiuc_synthetic.csv; 16, 20 and 17
points up to 7,002, 10,837 and 9,477 rpm, like three real UIUC tests): the hover speeds
of the test sets (about 5,600-28,000 rpm) fall inside them, between their points and
above their last point (clamped)."""


def _subset(catalog, batteries, escs, motors, propellers) -> Catalog:
    """The rows of ``catalog`` with these ids (ids kept), and their measured tables."""
    return Catalog(propellers=catalog.propellers.loc[list(propellers)],
                   motors=catalog.motors.loc[list(motors)], escs=catalog.escs.loc[list(escs)],
                   batteries=catalog.batteries.loc[list(batteries)], source="test subset",
                   measured_propellers={pid: m for pid, m in catalog.measured_propellers.items()
                                        if pid in set(propellers)})


def _grid(catalog):
    ids = [np.asarray(getattr(catalog, t).index) for t in
           ("batteries", "escs", "motors", "propellers")]
    return np.meshgrid(*ids, indexing="ij")


# --- (a) a table of formula values is the formula --------------------------------------


FORMULA_SPEEDS_RPM = np.array([3000.0, 6000.0, 9000.0, 15000.0, 24000.0])
"""Speeds of the formula-valued tables: the test sets' hover and full-throttle speeds lie
below, between and above them, so every branch of the root finder runs."""


def _formula_tables(catalog, ids) -> Catalog:
    tables = {}
    for pid in ids:
        row = catalog.propellers.loc[pid]
        d, h, b = float(row.diameter_m), float(row.pitch_m), int(row.blades)
        ct = _propeller.thrust_coefficient(d, h, b)
        cm = _propeller.torque_coefficient(d, h, b)
        k = FORMULA_SPEEDS_RPM.size
        tables[pid] = MeasuredPropeller(f"formula {pid}", d, h, b, FORMULA_SPEEDS_RPM * RPM,
                                        np.full(k, ct), np.full(k, cm))
    return dataclasses.replace(catalog, measured_propellers=tables)


FORMULA_SUBSET = _subset(THESIS, batteries=[1, 9, 12, 32], escs=[1, 6, 37, 38],
                         motors=[1, 10, 17, 37, 41, 44], propellers=[3, 19, 20])
FORMULA_TABLES = _formula_tables(FORMULA_SUBSET, [3, 19, 20])
REL_A = 1e-12


def _assert_close_to_formula(got: dict, ref: dict, lift_ratio=None):
    """Metrics of the table path against the formula's (module docstring, (a))."""
    for name in METRIC_NAMES:
        a, b = np.asarray(got[name], float), np.asarray(ref[name], float)
        if name == "payload_kg":
            scale = np.asarray(ref["payload_kg"]) + np.asarray(ref["mass_kg"])  # n·T_max/g
            np.testing.assert_allclose(a, b, rtol=0, atol=REL_A * scale.max(), err_msg=name)
        elif name == "max_pitch_rad":
            np.testing.assert_allclose(np.cos(a), np.cos(b), rtol=REL_A, err_msg=name)
        elif name == "max_speed_m_s":
            away = (lift_ratio > 1.01) if lift_ratio is not None else (b > 0)
            np.testing.assert_allclose(a[away], b[away], rtol=REL_A, err_msg=name)
        else:
            np.testing.assert_allclose(a, b, rtol=REL_A, atol=0, err_msg=name)


@pytest.mark.parametrize("mode", ["thesis", "default"])
def test_formula_valued_tables_evaluate_as_the_formula(mode):
    grid = _grid(FORMULA_SUBSET)
    ref = evaluate_sets(FORMULA_SUBSET, *grid, 4,
                        DesignOptions(mode=mode, propeller_coefficients="formula"))
    got = evaluate_sets(FORMULA_TABLES, *grid, 4,
                        DesignOptions(mode=mode, propeller_coefficients="measured"))
    assert got.params.table_sets is not None and got.params.table_sets.all()  # table path
    assert ref.params.table_sets is None  # closed forms
    assert (got.feasible == ref.feasible).all()
    assert (got.first_failed_check() == ref.first_failed_check()).all()
    np.testing.assert_allclose(got.manoeuvre.lift_ratio, ref.manoeuvre.lift_ratio, rtol=REL_A)
    _assert_close_to_formula(got.metrics(), ref.metrics(), ref.manoeuvre.lift_ratio)
    assert ref.feasible.sum() > 50 and (~ref.feasible).sum() > 50


def test_formula_valued_tables_search_as_the_formula():
    options = DesignOptions.thesis()
    ref = search(FORMULA_SUBSET, rotors=[4, 6], options=options, pareto=None,
                 sample_rows=10**6)
    got = search(FORMULA_TABLES, rotors=[4, 6], options=dataclasses.replace(
        options, propeller_coefficients="auto"), pareto=None, sample_rows=10**6)
    assert got.coefficient_sources == {"measured": 3}
    assert ref.coefficient_sources == {"formula": 3}
    for n in (4, 6):
        a, b = got.rotors[n], ref.rotors[n]
        assert a.feasible_sets == b.feasible_sets > 100
        assert a.rejected_by_check == b.rejected_by_check
        for name in OBJECTIVES + ("best_criterion",):
            assert a.best[name].ids == b.best[name].ids, name
            _assert_close_to_formula(a.best[name].metrics, b.best[name].metrics)
        rows_a, rows_b = a.sample, b.sample
        pd.testing.assert_frame_equal(rows_a[["battery", "esc", "motor", "propeller"]],
                                      rows_b[["battery", "esc", "motor", "propeller"]])
        _assert_close_to_formula({m: rows_a[m].to_numpy() for m in METRIC_NAMES},
                                 {m: rows_b[m].to_numpy() for m in METRIC_NAMES})


# --- (b) real UIUC tables: the search equals evaluation --------------------------------


@pytest.fixture(scope="module")
def uiuc_folder(synthetic_uiuc_csv, tmp_path_factory):
    """Thesis components plus three UIUC propellers (ids 44-46, named as in the UIUC file,
    mass and cost of thesis propeller 20) with their measured tables, written by
    ``save_catalog`` (so ``measured_propellers.csv`` is written and linked back)."""
    data = read_uiuc(synthetic_uiuc_csv)
    by_name = {data.propeller(k).name: data.propeller(k) for k in data.keys()}
    props = THESIS.propellers.copy()
    props["name"] = pd.Series([None] * len(props), index=props.index, dtype=object)
    measured = {}
    for pid, name in enumerate(UIUC_NAMES, start=44):
        m = by_name[name]
        props.loc[pid] = {"diameter_m": m.diameter_m, "pitch_m": m.pitch_m,
                          "blades": m.blades, "mass_kg": 0.0049, "cost_usd": 0.4975,
                          "note": None, "name": name}
        measured[pid] = m
    props["blades"] = props["blades"].astype(np.int64)
    cat = Catalog(propellers=props, motors=THESIS.motors, escs=THESIS.escs,
                  batteries=THESIS.batteries, source="thesis + UIUC",
                  measured_propellers=measured)
    folder = tmp_path_factory.mktemp("uiuc_catalog")
    save_catalog(cat, folder)
    return folder, measured


def test_uiuc_tables_load_back(uiuc_folder):
    folder, measured = uiuc_folder
    cat = load_catalog(folder)
    assert sorted(cat.measured_propellers) == [44, 45, 46]
    for pid, m in measured.items():
        got = cat.measured_propellers[pid]
        # written as shortest round-trip text; only rpm/inch/C_P conversions round
        np.testing.assert_allclose(got.speed_rad_s, m.speed_rad_s, rtol=1e-15)
        np.testing.assert_allclose(got.thrust_coeff, m.thrust_coeff, rtol=0)
        np.testing.assert_allclose(got.torque_coeff, m.torque_coeff, rtol=1e-15)


UIUC_SETS = dict(batteries=[1, 9, 12, 32], escs=[1, 6, 37, 38],
                 motors=[1, 10, 17, 37, 41, 44, 48], propellers=[3, 20, 44, 45, 46])


@pytest.mark.parametrize("mode, n", [("thesis", 4), ("default", 6)])
def test_search_with_uiuc_tables_equals_evaluate(uiuc_folder, mode, n):
    folder, _ = uiuc_folder
    cat = _subset(load_catalog(folder), **UIUC_SETS)
    options = DesignOptions(mode=mode, propeller_coefficients="auto",
                            propeller_fallback="formula")
    grid = _grid(cat)
    ev = evaluate_sets(cat, *grid, n, options)
    metrics = {k: np.ravel(v) for k, v in ev.metrics().items()}
    feasible, first = np.ravel(ev.feasible), np.ravel(ev.first_failed_check())
    ids = np.stack([np.ravel(g) for g in grid], axis=1)
    measured = np.isin(ids[:, 3], [44, 45, 46])
    assert feasible[measured].sum() > 100  # the table path is exercised
    res = search(cat, rotors=[n], options=options, pareto=None, sample_rows=10**6)
    assert res.coefficient_sources == {"formula": 2, "measured": 3}
    r = res.rotors[n]
    assert r.feasible_sets == int(feasible.sum())
    for c, name in enumerate(CHECK_NAMES):
        assert r.rejected_by_check[name] == int((first == c).sum()), name
    # every written row is an evaluated feasible set with the same metrics
    rows = r.sample
    assert len(rows) == r.feasible_sets
    keys = {tuple(x): q for q, x in enumerate(ids)}
    where = np.array([keys[tuple(x)] for x in
                      rows[["battery", "esc", "motor", "propeller"]].to_numpy()])
    assert feasible[where].all()
    # rtol 1e-12: both sides take the table roots from the same compiled functions
    # (copterlab.jit via design._kernels); the rest of the chain is numpy arrays in
    # evaluation and scalar numba code in the search, which differ only in last-ulp
    # rounding (libm pow/sqrt, operation order). Measured: max rel 2.4e-15 (payload_kg),
    # max abs 3.6e-12 m on distances of ~1e4 m.
    for name in METRIC_NAMES:
        np.testing.assert_allclose(rows[name].to_numpy(), metrics[name][where], rtol=1e-12,
                                   atol=1e-12, err_msg=name)
    # each pick is the first best admissible set of evaluation (ties: loop order)
    for name in OBJECTIVES:
        metric, per_cost, sign = {o: d for o, d in _objectives().items()}[name]
        value = sign * metrics[metric] / (metrics["cost_usd"] if per_cost else 1.0)
        k = int(np.argmax(np.where(feasible, value, -np.inf)))
        assert r.best[name].ids == tuple(int(x) for x in ids[k]), name
        for m in METRIC_NAMES:
            # same bound as the rows (measured: max rel 2.4e-16)
            assert r.best[name].metrics[m] == pytest.approx(metrics[m][k], rel=1e-12,
                                                            abs=1e-12), (name, m)


def _objectives():
    from copterlab.design.search import _OBJECTIVE_DEF

    return _OBJECTIVE_DEF


def test_hover_and_full_throttle_solve_their_equations_with_the_tables(uiuc_folder):
    folder, measured = uiuc_folder
    cat = _subset(load_catalog(folder), **UIUC_SETS)
    options = DesignOptions(propeller_coefficients="measured")
    grid = _grid(_subset(cat, UIUC_SETS["batteries"], UIUC_SETS["escs"], UIUC_SETS["motors"],
                         [44, 45, 46]))
    ev = evaluate_sets(cat, *grid, 4, options)
    p, g, rho = ev.params, options.gravity_m_s2, options.air_density_kg_m3
    w_h, w_f = ev.hover.speed_rad_s, ev.full.speed_rad_s
    inside = 0
    for pid, m in measured.items():
        sel = grid[3] == pid
        d = m.diameter_m
        # hover: C_T(ω)·ρ·(ω/2π)²·D⁴ = m·g/n with np.interp of the table (eq 3.5)
        ct = np.interp(w_h[sel], m.speed_rad_s, m.thrust_coeff)
        np.testing.assert_allclose(_propeller.thrust(ct, rho, w_h[sel], d),
                                   p.mass_kg[sel] * g / 4, rtol=1e-12)
        np.testing.assert_allclose(ev.hover.thrust_coeff[sel], ct, rtol=1e-15)
        # full throttle: U_b = K_E·ω + (R_m + R_e)·(M(ω)/K_T + I_m0), M with C_M(ω)
        cm = np.interp(w_f[sel], m.speed_rad_s, m.torque_coeff)
        current = _motor.motor_current(_propeller.torque(cm, rho, w_f[sel], d),
                                       p.torque_constant_nm_a[sel], p.no_load_current_a[sel])
        supply = (p.back_emf_constant_v_s_rad[sel] * w_f[sel]
                  + (p.motor_resistance_ohm[sel] + p.esc_resistance_ohm[sel]) * current)
        np.testing.assert_allclose(supply, p.battery_voltage_v[sel], rtol=1e-12)
        ctf = np.interp(w_f[sel], m.speed_rad_s, m.thrust_coeff)
        np.testing.assert_allclose(ev.full.thrust_n[sel],
                                   _propeller.thrust(ctf, rho, w_f[sel], d), rtol=1e-12)
        inside += int(((w_h[sel] > m.speed_rad_s[0]) & (w_h[sel] < m.speed_rad_s[-1])).sum())
    assert inside > 50  # many hover speeds between table points (69 of 336), not only clamped


def test_build_reports_its_coefficient_source(uiuc_folder):
    folder, measured = uiuc_folder
    cat = load_catalog(folder)
    options = DesignOptions(propeller_coefficients="auto", propeller_fallback="formula")
    perf = evaluate_build(cat, 32, 1, 37, 45, 4, options)
    m = measured[45]
    w = perf.hover_speed_rpm * RPM
    assert perf.propeller_coefficients == "measured"
    assert perf.hover_thrust_coeff == pytest.approx(np.interp(w, m.speed_rad_s,
                                                              m.thrust_coeff), rel=1e-15)
    assert perf.hover_torque_coeff == pytest.approx(np.interp(w, m.speed_rad_s,
                                                              m.torque_coeff), rel=1e-15)
    doc = perf.to_dict()
    assert doc["details"]["propeller_coefficients"] == "measured"
    assert doc["options"]["propeller_coefficients"] == "auto"
    formula = evaluate_build(cat, 32, 1, 37, 20, 4, options)  # no table: the formula
    assert formula.propeller_coefficients == "formula"
    assert formula.hover_thrust_coeff == _propeller.thrust_coefficient(
        *(float(cat.propellers.loc[20, c]) for c in ("diameter_m", "pitch_m", "blades")))
    # parameters of one build carry the table; its means are only a summary
    params = build_parameters(cat, 32, 1, 37, 45, 4, options)
    assert bool(params.table_sets) and float(params.thrust_coeff) == pytest.approx(
        m.mean_thrust_coeff, rel=1e-15)


def test_auto_with_refit_fallback(uiuc_folder):
    folder, _ = uiuc_folder
    cat = _subset(load_catalog(folder), [32], [1], [37], [20, 45])
    options = DesignOptions(**propeller_model_options("auto", "refit"))
    assert options.propeller_constants == UIUC_REFIT_CONSTANTS
    res = search(cat, rotors=[4], options=options, pareto=None)
    assert res.coefficient_sources == {"measured": 1, "refit": 1}
    refit = evaluate_build(cat, 32, 1, 37, 20, 4, DesignOptions(
        propeller_constants=UIUC_REFIT_CONSTANTS))
    assert refit.propeller_coefficients == "refit"
    with pytest.raises(CopterlabError, match="applies to the propeller model auto only"):
        propeller_model_options("measured", "refit")
    with pytest.raises(CopterlabError, match="fallback propeller model must be one of"):
        propeller_model_options("auto", "measured")


# --- (c) calibrate, then evaluate with the calibrated table -----------------------------


def test_calibrate_then_evaluate_uses_the_measured_table(synthetic_sweep_txt, tmp_path):
    sweep = synthetic_sweep_txt
    folder = tmp_path / "cat"
    r = runner.invoke(app, ["calibrate", str(sweep), "--voltage", "11.1", "--out", str(folder),
                            "--no-plot"])
    assert r.exit_code == 0, r.output
    motor = int(THESIS.motors.index.max()) + 1  # next free ids: 51, 39, 44
    esc = int(THESIS.escs.index.max()) + 1
    prop = int(THESIS.propellers.index.max()) + 1
    table = load_catalog(folder).measured_propellers[prop]
    out = tmp_path / "eval.json"
    args = ["evaluate", "--catalog", str(folder), "--rotors", "4", "--battery", "32",
            "--esc", str(esc), "--motor", str(motor), "--propeller", str(prop)]
    r = runner.invoke(app, args + ["--propeller-model", "auto", "--fallback", "formula",
                                   "--json", str(out)])
    assert r.exit_code == 0, r.output
    text = " ".join(r.output.split())
    assert "propeller model auto (fallback formula): measured tables for 1 of 1 propeller" \
        in text
    assert f"propeller {prop} uses the measured coefficients" in text
    doc = json.loads(out.read_text())
    assert doc["details"]["propeller_coefficients"] == "measured"
    w = doc["metrics"]["hover_speed_rpm"] * RPM
    assert doc["details"]["hover_thrust_coeff"] == pytest.approx(
        np.interp(w, table.speed_rad_s, table.thrust_coeff), rel=1e-12)
    # the formula (no table) gives other numbers for the same build
    r = runner.invoke(app, args + ["--propeller-model", "formula", "--json", str(out)])
    assert r.exit_code == 0, r.output
    assert json.loads(out.read_text())["details"]["propeller_coefficients"] == "formula"
    assert json.loads(out.read_text())["metrics"]["hover_speed_rpm"] != pytest.approx(
        w / RPM, rel=1e-3)


# --- (d) measured without a table -------------------------------------------------------


def test_measured_without_a_table_names_the_propeller():
    options = DesignOptions(propeller_coefficients="measured")
    with pytest.raises(CopterlabError, match="propeller id 20 has no measured coefficients"):
        evaluate_build(THESIS, 32, 1, 37, 20, 4, options)
    # the search names every propeller without a table in one error: all 43 of appendix B
    every = ", ".join(str(i) for i in range(1, 44))
    with pytest.raises(CopterlabError, match=f"propeller ids {every} have no measured "
                                             f"coefficients \\(43 of 43;"):
        search(THESIS, rotors=[4], options=options)
    r = runner.invoke(app, ["evaluate", "--propeller-model", "measured"])
    assert r.exit_code == 2
    assert "propeller id 20 has no measured coefficients" in " ".join(r.output.split())
    r = runner.invoke(app, ["design", "--propeller-model", "measured", "--rotors", "4"])
    assert r.exit_code == 2
    assert f"propeller ids {every} have no measured coefficients" in " ".join(r.output.split())
    r = runner.invoke(app, ["evaluate", "--propeller-model", "formula", "--fallback", "refit"])
    assert r.exit_code == 2 and "applies to the propeller model auto only" in r.output


def test_design_cli_states_the_model(uiuc_folder):
    folder, _ = uiuc_folder
    r = runner.invoke(app, ["design", "--catalog", str(folder), "--rotors", "4",
                            "--propeller-model", "auto", "--fallback", "formula",
                            "--pareto", ""])
    assert r.exit_code == 0, r.output
    assert "propeller model auto (fallback formula): measured tables for 3 of 46 propellers" \
        in " ".join(r.output.split())


def test_table_coefficient_must_be_positive():
    row = THESIS.propellers.loc[20]
    bad = MeasuredPropeller("bad", float(row.diameter_m), float(row.pitch_m), 2,
                            np.array([1000.0, 2000.0]) * RPM, np.array([0.1, -0.1]),
                            np.array([0.01, 0.01]), source="bench.csv, lines 2-3")
    cat = dataclasses.replace(THESIS, measured_propellers={20: bad})
    # the message names the propeller, the table's source and the speed of the bad point
    with pytest.raises(CopterlabError, match=r"propeller id 20 .*its measured table "
                                             r"\(bench\.csv, lines 2-3\) gives C_T = "
                                             r"-0\.1 at 2,000 rpm; it must be > 0"):
        evaluate_build(cat, 32, 1, 37, 20, 4, DesignOptions(propeller_coefficients="auto"))


def test_curves_use_the_table(uiuc_folder):
    # the payload curve's first point and the battery curve's first point are the build
    # itself (the same hover chain, with the table): equal to evaluate_build exactly
    from copterlab.design.curves import endurance_vs_batteries, endurance_vs_payload

    folder, measured = uiuc_folder
    cat = load_catalog(folder)
    perf = evaluate_build(cat, 32, 1, 37, 45, 4, DesignOptions(propeller_coefficients="auto"))
    payload = endurance_vs_payload(cat, perf)
    assert payload.hover_endurance_min[0] == perf.hover_endurance_min
    assert payload.hover_speed_rpm[0] == perf.hover_speed_rpm
    # its last point carries m_load minus less than a step: T(ω) = (m + p)·g/n with C_T(ω)
    m, rho = measured[45], DesignOptions().air_density_kg_m3
    w = payload.hover_speed_rpm[-1] * RPM
    ct = np.interp(w, m.speed_rad_s, m.thrust_coeff)
    assert _propeller.thrust(ct, rho, w, m.diameter_m) == pytest.approx(
        payload.mass_kg[-1] * DesignOptions().gravity_m_s2 / 4, rel=1e-12)
    batteries = endurance_vs_batteries(cat, perf, max_batteries=3)
    assert batteries.hover_endurance_min[0] == perf.hover_endurance_min
