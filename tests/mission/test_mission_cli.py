"""``copterlab mission``: JSON keys, plots, the radius search and bad input."""

import json

import pytest
from typer.testing import CliRunner

from copterlab.cli import app

BUILD = "rotors=4,battery=32,esc=1,motor=37,propeller=20"
KEYS = {"completed", "reason", "flight_time_s", "energy_wh", "charge_used_mah",
        "reserve_fraction", "min_voltage_v", "max_tracking_error_m"}


def test_mission_json_and_plots(tmp_path):
    out = tmp_path / "m.json"
    plots = tmp_path / "plots"
    r = CliRunner().invoke(app, ["mission", "--build", BUILD, "--payload-kg", "1",
                                 "--distance-m", "300", "--wind-m-s", "2", "--plots",
                                 str(plots), "--json", str(out)])
    assert r.exit_code == 0, r.output
    d = json.loads(out.read_text())
    assert KEYS <= set(d)
    assert d["completed"] is True
    assert 0.0 < d["reserve_fraction"] < 1.0
    # the wind blows from the destination (north): towards −y
    assert d["wind_e_m_s"][1] < 0.0
    for name in ("mission_path.png", "mission_timeseries.png"):
        assert (plots / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "completed" in r.output


def test_mission_beyond_range_reports_the_reason(tmp_path):
    out = tmp_path / "m.json"
    r = CliRunner().invoke(app, ["mission", "--build", BUILD, "--payload-kg", "1",
                                 "--distance-m", "2500", "--json", str(out)])
    assert r.exit_code == 1, r.output  # ran, but did not complete (README: exit codes)
    d = json.loads(out.read_text())
    assert d["completed"] is False
    assert d["reason"].startswith("battery reached minimum charge at")
    assert "m from home" in d["reason"]


def test_mission_max_radius(tmp_path):
    out = tmp_path / "r.json"
    r = CliRunner().invoke(app, ["mission", "--build", BUILD, "--max-radius", "--payload-kg",
                                 "1", "--tolerance-m", "200", "--json", str(out)])
    assert r.exit_code == 0, r.output
    d = json.loads(out.read_text())
    assert d["radius_m"] > 0 and d["failed_radius_m"] - d["radius_m"] <= 200
    assert d["static"]["delivery_m"] > d["radius_m"]
    assert "static estimate" in r.output


def test_mission_bad_build_exits_2():
    r = CliRunner().invoke(app, ["mission", "--build", "battery=32,esc=1,motor=37"])
    assert r.exit_code == 2
    assert "missing propeller" in r.output
    r = CliRunner().invoke(app, ["mission", "--build", "rotors=3,battery=32,esc=1,motor=37,"
                                                       "propeller=20"])
    assert r.exit_code == 2
    assert "even number of rotors" in r.output


def test_mission_range_check(tmp_path):
    out = tmp_path / "r.json"
    r = CliRunner().invoke(app, ["mission", "--build", BUILD, "--range-check", "--payload-kg",
                                 "0", "--propeller-model", "formula", "--json", str(out)])
    assert r.exit_code == 0, r.output
    d = json.loads(out.read_text())
    assert KEYS <= set(d)
    # (pinned to the thesis formula) design Z_max 5484.6 m (spec table 5484.84 m), flown
    # within 3 % (sag)
    assert d["design_max_distance_m"] == pytest.approx(5484.61, abs=0.01)
    assert 0.97 < d["range_ratio"] < 1.0


def test_mission_build_best_from_a_small_catalog(tmp_path):
    # a 2 × 2 × 2 × 2 subset of the thesis catalog (real CSV files, ids kept): --build best
    # runs the search and flies its pick by the criterion P
    import shutil
    from pathlib import Path

    import pandas as pd

    from copterlab.catalog import loader

    src = Path(loader.__file__).parent / "data"
    keep = {"batteries": [31, 32], "escs": [1, 6], "motors": [37, 41], "propellers": [3, 20]}
    for f in src.iterdir():
        if f.suffix == ".csv" and f.stem in keep:
            df = pd.read_csv(f)
            df[df["id"].isin(keep[f.stem])].to_csv(tmp_path / f.name, index=False)
        elif f.is_file():
            shutil.copy(f, tmp_path / f.name)
    out = tmp_path / "m.json"
    r = CliRunner().invoke(app, ["mission", "--build", "best", "--catalog", str(tmp_path),
                                 "--payload-kg", "0.5", "--distance-m", "200", "--json",
                                 str(out)])
    assert r.exit_code == 0, r.output
    assert "best by the criterion P" in r.output
    d = json.loads(out.read_text())
    ids = dict(kv.split("=") for kv in d["build"].split(","))
    assert int(ids["battery"]) in keep["batteries"] and int(ids["motor"]) in keep["motors"]
    assert KEYS <= set(d)


@pytest.mark.parametrize("option, name", [("--json", "x.json"), ("--plots", "plots")])
def test_mission_refuses_an_unwritable_output_before_flying(tmp_path, option, name):
    # code review: one line "cannot write PATH: reason", exit code 2, no traceback
    blocker = tmp_path / "f"
    blocker.write_text("")
    target = blocker / name
    r = CliRunner().invoke(app, ["mission", "--build", BUILD, option, str(target)])
    assert r.exit_code == 2, r.output
    assert isinstance(r.exception, SystemExit)
    assert r.stderr.splitlines() == [
        f"cannot write {target}: {blocker} is a file, not a folder"]
    assert r.stdout == ""  # refused before the catalog, the vehicle and the flight
    assert "Traceback" not in r.output


@pytest.mark.parametrize("extra", [[], ["--max-radius"], ["--range-check"]])
def test_mission_too_heavy_a_payload_is_said_in_kg(extra):
    # issue 11 item 4: not "cruise speeds must be > 0, got 0.0, 6.477211041897502"; the
    # build 32,1,37,20 lifts 4.798 kg at full thrust (design model), 3.738 kg with sag
    # (with the thesis propeller formula, whose 4.798 kg is the thesis's published payload)
    r = CliRunner().invoke(app, ["mission", "--build", BUILD, "--payload-kg", "10",
                                 "--propeller-model", "formula", *extra])
    assert r.exit_code == 2, r.output
    assert r.stderr.splitlines() == [
        "this build cannot carry 10 kg; it can carry at most 4.798 kg (full thrust at the "
        "battery's nominal voltage), 3.738 kg with the battery's sag at full throttle"]
