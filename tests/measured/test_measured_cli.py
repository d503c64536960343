"""``copterlab bench``, ``copterlab validate propellers`` and ``copterlab calibrate`` through
typer's CliRunner, on real files. Numbers are checked against the library calls they
wrap (same inputs, same figures) and the physics closed form."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from copterlab.cli import app

EXAMPLE = "thrust_stand_KDE2814XF-775_10x3.3_3S.txt"
runner = CliRunner()


def test_bench_cli_json(tmp_path):
    from copterlab.catalog import load_catalog
    from copterlab.design.bench import bench_catalog

    out = tmp_path / "bench.json"
    r = runner.invoke(app, ["bench", "--motor", "37", "--propeller", "20", "--esc", "1",
                            "--voltage", "11.1", "--json", str(out)])
    assert r.exit_code == 0, r.output
    assert "speed" in r.output and "efficiency" in r.output
    doc = json.loads(out.read_text())
    assert [p["throttle"] for p in doc["points"]] == [0.5, 0.65, 0.75, 0.85, 1.0]
    assert set(doc["points"][0]) >= {"throttle", "speed_rpm", "thrust_n", "current_a",
                                     "power_w", "efficiency_g_per_w"}
    lib = bench_catalog(load_catalog(), 37, 20, 11.1, esc_id=1)
    assert np.allclose([p["speed_rpm"] for p in doc["points"]], lib.speed_rpm, rtol=1e-12)


def test_bench_cli_errors():
    r = runner.invoke(app, ["bench", "--motor", "37", "--propeller", "20", "--voltage", "11.1",
                            "--throttle", "0.5,abc"])
    assert r.exit_code == 2 and "not a comma-separated list of numbers" in r.output
    r = runner.invoke(app, ["bench", "--motor", "999", "--propeller", "20", "--voltage", "11"])
    assert r.exit_code == 2 and "no motor with id 999" in r.output
    r = runner.invoke(app, ["bench", "--motor", "37", "--propeller", "20", "--voltage", "11",
                            "--propeller-model", "measured"])
    assert r.exit_code == 2 and "has no measured coefficients" in r.output


def test_validate_needs_the_uiuc_path(monkeypatch):
    monkeypatch.delenv("COPTERLAB_UIUC", raising=False)
    r = runner.invoke(app, ["validate", "propellers"])
    assert r.exit_code == 2
    assert "--uiuc PATH" in r.output and "COPTERLAB_UIUC" in r.output


def test_validate_cli_with_env_var(shared_data_dir, tmp_path, monkeypatch):
    # every 4th propeller of the UIUC file (a real subset; the whole-file figures are
    # checked once in test_measured_propeller_fit.py, here only the command is tested)
    source = shared_data_dir / "measured" / "uiuc_static_propellers.csv"
    lines = source.read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    name_col, volume_col = header.index("PropName"), header.index("volume")
    keys = list(dict.fromkeys((c[volume_col], c[name_col])
                              for c in (line.split(",") for line in lines[1:])))
    chosen = set(keys[::4])
    rows = [line for line in lines[1:]
            if tuple(line.split(",")[i] for i in (volume_col, name_col)) in chosen]
    uiuc = tmp_path / "uiuc_subset.csv"
    uiuc.write_text("\n".join([lines[0], *rows]) + "\n", encoding="utf-8")
    monkeypatch.setenv("COPTERLAB_UIUC", str(uiuc))
    plot, out = tmp_path / "val.png", tmp_path / "val.json"
    r = runner.invoke(app, ["validate", "propellers", "--plot", str(plot), "--json", str(out),
                            "--folds", "3"])
    assert r.exit_code == 0, r.output
    assert f"{len(chosen)} propellers, {len(rows)} points" in " ".join(r.output.split())
    assert plot.stat().st_size > 10_000
    doc = json.loads(out.read_text())
    formula, cv = doc["models"][0], doc["models"][2]
    assert cv["thrust"]["median"] < formula["thrust"]["median"] / 3
    assert cv["torque"]["median"] < formula["torque"]["median"] / 3
    # the fitted model with and without series offsets, both printed and in the JSON
    assert "fitted-series" in r.output and "fitted, series known" in r.output
    loo = doc["leave_one_out"]
    assert {"fitted", "fitted-series", "fitted-series, series known"} <= set(loo)
    assert loo["fitted-series"]["summary"]["propellers"] == len(chosen)
    assert doc["series_offsets"] and all(v["propellers"] >= 2
                                         for v in doc["series_offsets"].values())
    # a file without Family codes: no series, fitted-series is the pooled model
    header = lines[0].split(",")
    fam = header.index("Family")
    bare = tmp_path / "no_family.csv"
    bare.write_text("\n".join(",".join(c for i, c in enumerate(line.split(",")) if i != fam)
                              for line in [lines[0], *rows]) + "\n", encoding="utf-8")
    out2 = tmp_path / "bare.json"
    r = runner.invoke(app, ["validate", "propellers", "--uiuc", str(bare), "--no-plot",
                            "--json", str(out2), "--folds", "3"])
    assert r.exit_code == 0, r.output
    assert "series offsets: none" in " ".join(r.output.split())
    loo = json.loads(out2.read_text())["leave_one_out"]
    assert "fitted-series, series known" not in loo
    assert loo["fitted-series"]["summary"] == {**loo["fitted"]["summary"],
                                               "label": "fitted-series (leave-one-out)"}


def test_calibrate_then_bench(shared_data_dir, tmp_path):
    sweep = shared_data_dir / "measured" / EXAMPLE
    cat = tmp_path / "cat"
    r = runner.invoke(app, ["calibrate", str(sweep), "--voltage", "11.1", "--out", str(cat),
                            "--plot", str(tmp_path / "cal.png"), "--json",
                            str(tmp_path / "cal.json")])
    assert r.exit_code == 0, r.output
    text = " ".join(r.output.split())
    assert "K_V under load" in text and "lines 1, 38" in text
    doc = json.loads((tmp_path / "cal.json").read_text())
    assert len(doc["points"]) == 38 and doc["excluded_lines"] == [1, 38]
    assert (tmp_path / "cal.png").stat().st_size > 10_000
    # ids of the appended rows: the next free id of each thesis table
    from copterlab.catalog import load_catalog

    thesis = load_catalog()
    motor = int(thesis.motors.index.max()) + 1
    prop = int(thesis.propellers.index.max()) + 1
    esc = int(thesis.escs.index.max()) + 1
    out = tmp_path / "b.json"
    r = runner.invoke(app, ["bench", "--motor", str(motor), "--propeller", str(prop), "--esc",
                            str(esc), "--voltage", "11.1", "--catalog", str(cat), "--json",
                            str(out), "--throttle", "1"])
    assert r.exit_code == 0, r.output
    top = json.loads(out.read_text())["points"][0]
    # full throttle reproduces the measured top of the sweep (8370-8376 rpm and 8.71-8.78 A
    # at 2000 µs) within the 5 % of the acceptance (speed: 1 %)
    assert top["speed_rpm"] == pytest.approx(8373, rel=0.01)
    assert top["current_a"] == pytest.approx(8.74, rel=0.05)


def test_calibrate_cli_bad_file(tmp_path):
    bad = tmp_path / "bad_10x4.5.txt"
    bad.write_text("1500 0.04 2.9 5500 2.8\n1600 0.05 3.6 6100 nan?\n")
    r = runner.invoke(app, ["calibrate", str(bad), "--voltage", "11.1", "--no-plot"])
    assert r.exit_code == 2
    assert "line 2, column current_a: 'nan?' is not a number" in r.output
    nosize = tmp_path / "sweep.txt"
    nosize.write_text("1500 0.04 2.9 5500 2.8\n")
    r = runner.invoke(app, ["calibrate", str(nosize), "--voltage", "11.1", "--no-plot"])
    assert r.exit_code == 2 and "--diameter-in" in r.output


def test_calibrate_without_stopped_lines_prints_no_empty_clause(shared_data_dir, tmp_path):
    # issue 11 item 4: not "excluded (motor stopped): lines none"
    lines = (shared_data_dir / "measured" / EXAMPLE).read_text().splitlines()
    sweep = tmp_path / EXAMPLE
    sweep.write_text("\n".join(lines[1:-1]) + "\n")  # without the two stopped-rotor lines
    r = runner.invoke(app, ["calibrate", str(sweep), "--voltage", "11.1"])
    assert r.exit_code == 0, r.output
    text = " ".join(r.output.split())
    assert "36 rows" in text and "36 with the rotor turning" in text
    assert "excluded" not in text and "none" not in text


def test_validate_without_doubtful_propellers_prints_no_empty_clause(shared_data_dir,
                                                                     tmp_path):
    # issue 11 item 4: not "0 with doubtful geometry ()"
    source = shared_data_dir / "measured" / "uiuc_static_propellers.csv"
    lines = source.read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    name = header.index("PropName")
    keep = {c.split(",")[name] for c in lines[1:]}
    keep = sorted(k for k in keep if k.startswith("apcsf"))[:12]  # plausible geometry
    rows = [line for line in lines[1:] if line.split(",")[name] in keep]
    uiuc = tmp_path / "uiuc_subset.csv"
    uiuc.write_text("\n".join([lines[0], *rows]) + "\n", encoding="utf-8")
    r = runner.invoke(app, ["validate", "propellers", "--uiuc", str(uiuc), "--no-plot",
                            "--folds", "2"])
    assert r.exit_code == 0, r.output
    text = " ".join(r.output.split())
    first = r.output.strip().splitlines()[0]
    assert first.endswith(" points"), first
    assert "with doubtful geometry" not in text and "()" not in text
