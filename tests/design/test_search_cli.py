"""``copterlab design`` end to end on a small catalog written to disk (real files).

References: the library search (:func:`copterlab.design.search.search`) on the same catalog,
whose picks the brute-force tests of test_search_small.py check.
"""

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from copterlab.catalog import load_catalog
from copterlab.cli import app
from copterlab.design.options import DesignOptions
from copterlab.design.search import CRITERION, OBJECTIVES, search

THESIS = load_catalog()


@pytest.fixture(scope="module")
def small_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("catalog")
    picks = {"batteries": [32, 12, 28], "escs": [1, 6, 37], "motors": [37, 41, 3, 14],
             "propellers": [20, 3, 19, 27]}
    for name, ids in picks.items():
        df = getattr(THESIS, name).loc[ids].reset_index(drop=True)
        df.index = pd.RangeIndex(1, len(df) + 1, name="id")
        df.to_csv(folder / f"{name}.csv")
    return folder


def _run(*args):
    result = CliRunner().invoke(app, ["design", *map(str, args)])
    return result.exit_code, result.output


def test_json_matches_the_library_and_prints_the_mode(small_dir, tmp_path):
    path = tmp_path / "r.json"
    code, out = _run("--catalog", small_dir, "--rotors", "3,4", "--json", path)
    assert code == 0, out
    assert "mode: default" in out and "max distance" in out and "best by P" in out
    doc = json.loads(path.read_text())
    assert doc["mode"] == "default" and set(doc["rotors"]) == {"3", "4"}
    lib = search(load_catalog(small_dir), rotors=[3, 4], options=DesignOptions())
    for n in (3, 4):
        r = doc["rotors"][str(n)]
        assert r["feasible_sets"] == lib.rotors[n].feasible_sets
        assert set(r["best"]) == set(OBJECTIVES) | {CRITERION}
        for name, pick in r["best"].items():
            expect = lib.rotors[n].best[name]
            assert (pick is None) == (expect is None)
            if pick is not None:
                assert pick["set"] == expect.to_dict()["set"]
        assert len(r["pareto"]) == len(lib.rotors[n].pareto)


def test_thesis_mode_requirements_top_and_outputs(small_dir, tmp_path):
    out_dir = tmp_path / "out"
    code, out = _run("--catalog", small_dir, "--mode", "thesis", "--rotors", "4",
                     "--require", "payload_kg>=1", "--require", "cost_usd<=250", "--top", "3",
                     "--by", "max_distance", "--out", out_dir, "--parquet",
                     "--json", out_dir / "r.json")
    assert code == 0, out
    assert "mode: thesis" in out and "requirements: payload_kg>=1, cost_usd<=250" in out
    doc = json.loads((out_dir / "r.json").read_text())
    r = doc["rotors"]["4"]
    assert len(r["top"]) == 3
    for pick in list(r["best"].values()) + r["top"] + r["pareto"]:
        assert pick["metrics"]["payload_kg"] >= 1 and pick["metrics"]["cost_usd"] <= 250
    d = [s["metrics"]["max_distance_m"] for s in r["top"]]
    assert d == sorted(d, reverse=True)
    for name in ("best_n4.csv", "counts.csv", "pareto_n4.csv", "top_n4.csv",
                 "metrics_vs_cost_n4.png", "pareto_front.png", "endurance_vs_payload.png",
                 "feasible_sets.parquet"):
        assert (out_dir / name).stat().st_size > 0, name
    table = pd.read_parquet(out_dir / "feasible_sets.parquet")
    assert len(table) == r["admissible_sets"]


@pytest.mark.parametrize("args, message", [
    (("--require", "speed>=3"), "unknown metric 'speed'"),
    (("--require", "payload_kg=1"), "cannot parse requirement"),
    (("--pareto", "payload_kg:up"), "sense must be max or min"),
    (("--rotors", "2"), "rotor count must be an integer from 3 to 32"),
    (("--rotors", "four"), "--rotors must be integers"),
    (("--weights", "1,2"), "weights need 6 values"),
    (("--mode", "fast"), "mode must be one of"),
    (("--top", "2", "--by", "max_fun"), "unknown objective 'max_fun'"),
    (("--parquet",), "--parquet needs --out"),
])
def test_bad_input_is_one_line_and_exit_code_2(small_dir, args, message):
    code, out = _run("--catalog", small_dir, *args)
    assert code == 2
    assert message in out
    assert "Traceback" not in out


# Unwritable outputs (code review): refused before the search with one line and exit code 2.

def _refused(result, message):
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit)  # no traceback, a clean exit
    assert result.stderr.splitlines() == [message]
    assert "Traceback" not in result.output


def test_unwritable_json_is_refused_before_the_search(tmp_path):
    blocker = tmp_path / "f"
    blocker.write_text("")
    out_dir = tmp_path / "out"
    # the thesis catalog: the search would take a while; it must not start
    result = CliRunner().invoke(app, ["design", "--json", str(blocker / "x.json"),
                                      "--out", str(out_dir)])
    _refused(result, f"cannot write {blocker / 'x.json'}: {blocker} is a file, not a folder")
    assert result.stdout == ""  # not even the catalog line, printed after the search
    assert not out_dir.exists()  # no table or plot written


def test_unwritable_out_folder_is_refused(small_dir, tmp_path):
    blocker = tmp_path / "f"
    blocker.write_text("")
    result = CliRunner().invoke(app, ["design", "--catalog", str(small_dir), "--out",
                                      str(blocker / "out")])
    _refused(result, f"cannot write {blocker / 'out'}: {blocker} is a file, not a folder")


def test_parquet_target_that_is_a_folder_is_refused(small_dir, tmp_path):
    out_dir = tmp_path / "out"
    (out_dir / "feasible_sets.parquet").mkdir(parents=True)
    result = CliRunner().invoke(app, ["design", "--catalog", str(small_dir), "--out",
                                      str(out_dir), "--parquet"])
    _refused(result, f"cannot write {out_dir / 'feasible_sets.parquet'}: it is a folder")
    assert sorted(p.name for p in out_dir.iterdir()) == ["feasible_sets.parquet"]


def test_written_files_have_the_usual_mode(small_dir, tmp_path):
    import os
    import stat

    umask = os.umask(0)
    os.umask(umask)
    out_dir = tmp_path / "out"
    code, out = _run("--catalog", small_dir, "--rotors", "4", "--out", out_dir, "--parquet",
                     "--json", out_dir / "r.json")
    assert code == 0, out
    files = sorted(out_dir.iterdir())
    assert {p.suffix for p in files} == {".json", ".csv", ".png", ".parquet"}
    for p in files:  # 0o666 & ~umask, as open() would make them (mkstemp makes 0600)
        assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask, p.name


def test_set_tables_have_no_unnamed_index_column(small_dir, tmp_path):
    # issue 11 item 7: pareto_n*.csv (and top_n*.csv) start with the set, not a row number
    out_dir = tmp_path / "out"
    code, out = _run("--catalog", small_dir, "--rotors", "4", "--top", "2", "--out", out_dir)
    assert code == 0, out
    for name in ("pareto_n4.csv", "top_n4.csv"):
        header = (out_dir / name).read_text().splitlines()[0].split(",")
        assert header[:5] == ["rotors", "battery", "esc", "motor", "propeller"], name
    assert (out_dir / "best_n4.csv").read_text().startswith("objective,")
    assert (out_dir / "counts.csv").read_text().startswith("rotors,")
