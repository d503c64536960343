"""The built-in market catalog (data/market) and its converter (scripts/build_market_catalog.py).

References: ../shared/data/market-sources/README.md (known bad rows: the ESC_debugging stub,
``t_motor_ALPHA_60A`` CONT_AMPS 40) and the KDE spec sheet of the KDE2814XF-775 (Kv 775,
Io 0.5 A at 10 V, Rm 0.069 ohm, 36 A, 125 g with wires, 3S-5S, up to 15.5 in).
"""

import csv
import importlib.util
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from copterlab.catalog import (
    CatalogValidationError,
    catalog_from_tables,
    inspect_catalog,
    load_catalog,
    market_catalog_dir,
    save_catalog,
    thesis_catalog_dir,
    validate_catalog,
)
from copterlab.units import INCH

REPO = Path(__file__).resolve().parents[2]


def _converter():
    spec = importlib.util.spec_from_file_location(
        "build_market_catalog", REPO / "scripts" / "build_market_catalog.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # the script's dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def market():
    return load_catalog("market")


def _excluded():
    with (market_catalog_dir() / "excluded.csv").open(encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_market_loads_clean_with_names(market):
    assert inspect_catalog("market").problems == ()
    assert market.source == str(market_catalog_dir())
    assert market.counts == {"propellers": 377, "motors": 122, "escs": 22, "batteries": 29}
    for name in ("propellers", "motors", "escs", "batteries"):
        table = market.table(name)
        assert table["name"].notna().all() and table["name"].is_unique, name
        assert table["source"].isin(["symbench-athens-client", "cwru-vtol-motordatabase",
                                     "turbeye"]).all()


def test_built_in_names_resolve_everywhere_load_catalog_is():
    assert load_catalog("thesis").counts == load_catalog().counts
    assert load_catalog(Path("market")).counts == load_catalog("market").counts
    assert validate_catalog("market") == []


def test_kde_spec_sheet_row(market):
    row = market.motors[market.motors["name"] == "KDE Direct KDE2814XF-775"].iloc[0]
    assert row["kv_rpm_per_v"] == 775 and row["no_load_current_a"] == 0.5
    assert row["no_load_voltage_v"] == 10 and row["resistance_ohm"] == pytest.approx(0.069)
    assert row["max_current_a"] == 36 and row["mass_kg"] == pytest.approx(0.125)
    assert (row["min_cells"], row["max_cells"]) == (3, 5)
    assert row["max_propeller_diameter_m"] == pytest.approx(15.5 * INCH)
    assert row["cost_usd"] == 95.0  # gridData.csv, 2024-12-31
    # N_max assumption: KV x max cells x 4.2 V (SOURCE.md)
    assert row["max_speed_rpm"] == pytest.approx(775 * 5 * 4.2)
    assert row["source"] == "cwru-vtol-motordatabase"


def test_known_bad_rows_are_fixed_or_excluded_with_reasons(market):
    excluded = _excluded()
    assert all(r["reason"].strip() for r in excluded)
    keys = {r["source_key"]: r for r in excluded}
    assert "debugging stub" in keys["ESC_debugging"]["reason"]
    for receiver in ("TurnigyReceiver1500mAh4_8V", "TurnigyReceiver1500mAh6_0V"):
        assert "receiver pack" in keys[receiver]["reason"]
    assert "duplicate of" in keys["kde_direct_KDE2814XF_775"]["reason"]
    alpha = market.escs[market.escs["source_key"] == "t_motor_ALPHA_60A"].iloc[0]
    assert alpha["max_current_a"] == 60 and "CONT_AMPS 40 A" in alpha["note"]
    # every ESC has the assumed resistance, stated in its note
    assert (market.escs["resistance_ohm"] == 0.01).all()
    assert market.escs["note"].str.contains("resistance_ohm assumed").all()


def test_every_upstream_row_is_kept_or_excluded(market, shared_data_dir):
    # Nothing is dropped silently: SwRI motors, batteries, ESCs and propellers, the KDE
    # sheets and the TurbEye lists all appear in a table or in excluded.csv.
    sources = shared_data_dir / "market-sources"
    swri = json.loads((sources / "symbench-athens-client" / "all_uav_components.json")
                      .read_text())
    upstream = {("symbench-athens-client", k) for k, v in swri.items()
                if v.get("Classification") in ("Motor", "Battery", "ESC", "Propeller")}
    upstream |= {("cwru-vtol-motordatabase", p.name) for p in
                 (sources / "cwru-vtol-motordatabase" / "motor_specs").glob("*.csv")}
    for file in ("motor.json", "propeller.json", "esc.json"):
        upstream |= {("turbeye", k) for k in json.loads((sources / "turbeye" / file)
                                                        .read_text())}
    kept = {(s, k) for name in ("propellers", "motors", "escs", "batteries")
            for s, k in zip(market.table(name)["source"], market.table(name)["source_key"],
                            strict=True)}
    dropped = {(r["source"], r["source_key"]) for r in _excluded()}
    assert kept.isdisjoint(dropped)
    assert kept | dropped == upstream
    assert len(upstream) == 83 + 34 + 20 + 416 + 21 + 29 + 29 + 6


def test_converter_is_reproducible(shared_data_dir):
    files, _, _ = _converter().build(shared_data_dir / "market-sources")
    for name, text in files.items():
        assert (market_catalog_dir() / name).read_text(encoding="utf-8") == text, name


def test_converter_reports_a_planted_bad_row(tmp_path, shared_data_dir):
    sources = tmp_path / "sources"
    shutil.copytree(shared_data_dir / "market-sources", sources)
    path = sources / "symbench-athens-client" / "all_uav_components.json"
    data = json.loads(path.read_text())
    data["t_motor_AT2312KV1150"]["INTERNAL_RESISTANCE"] = "abc"
    data["t_motor_MN3110KV700"]["MAX_CURRENT"] = "0.2"  # below its no-load current 0.3 A
    path.write_text(json.dumps(data))
    out = tmp_path / "out"
    converter = _converter()
    assert converter.main(["--sources", str(sources), "--out", str(out)]) == 0
    reasons = {r["source_key"]: r["reason"] for r in
               csv.DictReader((out / "excluded.csv").open(encoding="utf-8"))}
    assert reasons["t_motor_AT2312KV1150"] == "INTERNAL_RESISTANCE: 'abc' is not a number"
    assert reasons["t_motor_MN3110KV700"].startswith("fails catalog validation: "
                                                     "no_load_current_a: value 0.3 A must "
                                                     "be below max_current_a = 0.2 A")
    motors = pd.read_csv(out / "motors.csv")
    assert not motors["source_key"].isin(["t_motor_AT2312KV1150", "t_motor_MN3110KV700"]).any()
    assert len(load_catalog(out).motors) == 120


def test_unknown_cost_needs_the_setting(tmp_path):
    save_catalog(load_catalog(), tmp_path, "csv")
    escs = pd.read_csv(tmp_path / "escs.csv")
    escs.loc[escs["id"] == 5, "cost_usd"] = np.nan
    escs.to_csv(tmp_path / "escs.csv", index=False)
    problems = validate_catalog(tmp_path)
    assert [str(p) for p in problems] == [
        "escs.csv, row id=5 (line 6), column cost_usd: empty cell"]
    (tmp_path / "catalog.toml").write_text("allow_unknown_cost = true\n")
    catalog = load_catalog(tmp_path)
    assert math.isnan(catalog.escs.loc[5, "cost_usd"])
    # saving keeps the setting beside the data
    save_catalog(catalog, tmp_path / "copy", "csv")
    assert math.isnan(load_catalog(tmp_path / "copy").escs.loc[5, "cost_usd"])
    (tmp_path / "catalog.toml").write_text("allow_unknown_cost = 1\n")
    assert [p.message for p in validate_catalog(tmp_path)][0] == (
        "allow_unknown_cost must be true or false")


def test_limit_columns_rules():
    thesis = load_catalog()
    motors = thesis.motors.copy()
    motors["min_cells"] = np.nan
    motors["max_cells"] = np.nan
    motors.loc[2, ["min_cells", "max_cells"]] = [5, 3]
    motors.loc[3, "max_cells"] = -1
    tables = {"propellers": thesis.propellers, "motors": motors, "escs": thesis.escs,
              "batteries": thesis.batteries}
    with pytest.raises(CatalogValidationError) as info:
        catalog_from_tables(tables)
    assert [str(p) for p in info.value.problems] == [
        "motors, row id=2 (record 2), column min_cells: value 5 must not exceed max_cells = 3",
        "motors, row id=3 (record 3), column max_cells: value -1.0 must be > 0"]
    motors.loc[2, "min_cells"] = 3
    motors.loc[3, "max_cells"] = 6
    catalog = catalog_from_tables(dict(tables, motors=motors))
    assert catalog.motors["min_cells"].isna().sum() == 49  # empty = no limit
    assert "min_cells" not in thesis.motors.columns  # absent columns are not added


def test_thesis_catalog_has_no_settings_file():
    assert not (thesis_catalog_dir() / "catalog.toml").exists()
    assert (market_catalog_dir() / "catalog.toml").exists()
    for licence in ("LICENSE-symbench-Apache-2.0", "LICENSE-cwru-vtol-MIT",
                    "LICENSE-turbeye-MIT", "SOURCE.md"):
        assert (market_catalog_dir() / licence).is_file()


def test_cli_catalog_market_and_design_names(tmp_path):
    from typer.testing import CliRunner

    from copterlab.cli import app

    runner = CliRunner()
    listed = runner.invoke(app, ["catalog", "market", "--json", str(tmp_path / "c.json")])
    assert listed.exit_code == 0, listed.output
    assert "motors: 122 components" in listed.stdout and "no problems" in listed.stdout
    assert json.loads((tmp_path / "c.json").read_text())["problem_count"] == 0
    # a small market catalog (the design CLI on the full one is the benchmark's job)
    market = load_catalog("market")
    small = tmp_path / "small"
    from copterlab.catalog import Catalog

    save_catalog(Catalog(propellers=market.propellers.iloc[150:200],
                         motors=market.motors.iloc[40:60], escs=market.escs,
                         batteries=market.batteries.iloc[10:20], source="small"), small)
    report = tmp_path / "d.json"
    result = runner.invoke(app, ["design", "--catalog", str(small), "--rotors", "4",
                                 "--json", str(report)])
    assert result.exit_code == 0, result.output
    text = " ".join(result.stdout.split())
    assert "parts of the sets above" in text and "Turnigy Graphene" in text
    assert "T-Motor" in text and "APC" in text
    assert "have an unknown cost (a part without a price): the per-cost objectives" in text
    assert "no set has a known price, so P ranks by its other five terms" in text
    document = json.loads(report.read_text())
    assert document["cost_term_dropped"] is True and document["weights"][1] == 0
    r = document["rotors"]["4"]
    assert r["best"]["best_criterion"] is not None
    assert r["unknown_cost_sets"] == r["admissible_sets"] > 0
    assert r["best"]["max_payload"]["metrics"]["cost_usd"] is None
    assert r["best"]["min_cost"] is None
