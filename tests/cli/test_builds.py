"""One build notation for every command (issue 11 item 2): design's table notation
``32,6,3,19`` and key=value, duplicate keys refused, ``--design FILE`` takes design's pick."""

import json

import pytest
from typer.testing import CliRunner

from copterlab.cli import app
from copterlab.design.builds import build_from_design, parse_build, resolve_build
from copterlab.errors import CopterlabError

IDS = {"rotors": 4, "battery": 32, "esc": 6, "motor": 3, "propeller": 19}


def test_table_notation_and_key_value_agree():
    assert parse_build("32,6,3,19") == IDS
    assert parse_build(" 32, 6 ,3,19, ") == IDS
    assert parse_build("32,6,3,19", rotors=6)["rotors"] == 6
    assert parse_build("propeller=19,motor=3,esc=6,battery=32") == IDS
    assert parse_build("rotors=6,battery=32,esc=6,motor=3,propeller=19", rotors=6)[
        "rotors"] == 6


@pytest.mark.parametrize("text, message", [
    ("32,6,3", "expected 4 ids battery,ESC,motor,propeller, got 3"),
    ("32,6,3,19,7", "got 5"),
    ("32,6,3,propeller=19", "expected key=value, got '32'"),
    ("battery=32,esc=6,motor=3,propeller=19,propeller=20", "propeller is given twice"),
    ("battery=32,battery=32,esc=6,motor=3,propeller=19", "battery is given twice"),
    # the number grammar (any wording): the part is named, nothing is read as a number
    ("32,6,3.5,19", "--build: the motor id .*3.5"),
    ("32,6,-3,19", "--build: the motor id .*-3"),
    ("32,6,\u0663,19", "--build: the motor id"),   # Arabic-Indic three
    ("32,6,1_0,19", "--build: the motor id .*1_0"),
    ("32,,3,19", "empty part"),
    ("", "empty part"),
])
def test_bad_builds_name_the_part(text, message):
    with pytest.raises(CopterlabError, match=message):
        parse_build(text)


def test_rotors_key_must_agree_with_the_option():
    with pytest.raises(CopterlabError, match="rotors=6 but --rotors is 4"):
        parse_build("rotors=6,battery=32,esc=6,motor=3,propeller=19", rotors=4)


def _design_file(tmp_path, per_n, **extra):
    doc = {"complete": True, "requirements": ["cost_usd<=100"], "rotors": {}}
    for n, (b, e, m, p) in per_n.items():
        doc["rotors"][str(n)] = {"best": {
            "best_criterion": {"set": {"rotors": n, "battery": b, "esc": e, "motor": m,
                                       "propeller": p}, "metrics": {}, "criterion": 0.8},
            "max_distance": {"set": {"rotors": n, "battery": b + 1, "esc": e, "motor": m,
                                     "propeller": p}, "metrics": {}},
            "min_cost": None}}
    doc.update(extra)
    path = tmp_path / "d.json"
    path.write_text(json.dumps(doc))
    return path


def test_build_from_design_file(tmp_path):
    path = _design_file(tmp_path, {3: (1, 2, 3, 4), 4: (32, 6, 3, 19), 6: (5, 6, 7, 8)})
    ids, note = build_from_design(path)
    assert ids == IDS
    assert "best by P of n = 4" in note and "cost_usd<=100" in note
    assert build_from_design(path, rotors=6)[0] == {"rotors": 6, "battery": 5, "esc": 6,
                                                     "motor": 7, "propeller": 8}
    ids, note = build_from_design(path, by="max_distance")
    assert ids["battery"] == 33 and "max_distance" in note
    with pytest.raises(CopterlabError, match="no set of n = 4 meets the requirements"):
        build_from_design(path, by="min_cost")
    with pytest.raises(CopterlabError, match="unknown objective 'max_fun'"):
        build_from_design(path, by="max_fun")
    with pytest.raises(CopterlabError, match="no results for 8 rotors .it has 3, 4, 6."):
        build_from_design(path, rotors=8)


def test_build_from_design_file_without_n4_needs_rotors(tmp_path):
    path = _design_file(tmp_path, {3: (1, 2, 3, 4), 6: (5, 6, 7, 8)})
    with pytest.raises(CopterlabError, match="has rotor counts 3, 6: choose one with --rotors"):
        build_from_design(path)
    path = _design_file(tmp_path, {6: (5, 6, 7, 8)}, complete=False)
    ids, note = build_from_design(path)
    assert ids["rotors"] == 6 and "interrupted" in note


@pytest.mark.parametrize("text, message", [
    ("{", "not JSON"), ("[1, 2]", "not a 'copterlab design --json' file"),
    ('{"rotors": {"4": {"best": {"best_criterion": {"set": {"rotors": 4, "battery": 1.5, '
     '"esc": 1, "motor": 1, "propeller": 1}}}}}}', "battery .*1.5"),
])
def test_foreign_design_files_are_refused(tmp_path, text, message):
    path = tmp_path / "d.json"
    path.write_text(text)
    with pytest.raises(CopterlabError, match=message):
        build_from_design(path)


def test_resolve_build_refuses_both(tmp_path):
    with pytest.raises(CopterlabError, match="either --build or --design"):
        resolve_build("32,6,3,19", tmp_path / "d.json", None, None)
    with pytest.raises(CopterlabError, match="give --design"):
        resolve_build("32,6,3,19", None, "min_cost", None)
    assert resolve_build(None, None, None, None) is None


def test_design_then_mission_flies_the_same_build(tmp_path):
    # the steps: design --require "cost_usd<=100" picked 32,6,3,19 by P for n = 4;
    # mission --design flies that build, not the default search's 32,1,37,20
    d = tmp_path / "d.json"
    # the example used the thesis propeller formula (the default model then)
    r = CliRunner().invoke(app, ["design", "--rotors", "3,4", "--require", "cost_usd<=100",
                                 "--propeller-model", "formula", "--json", str(d)])
    assert r.exit_code == 0, r.output
    chosen = json.loads(d.read_text())["rotors"]["4"]["best"]["best_criterion"]["set"]
    assert chosen == IDS
    m = tmp_path / "m.json"
    r = CliRunner().invoke(app, ["mission", "--design", str(d), "--distance-m", "100",
                                 "--payload-kg", "0.5", "--propeller-model", "formula",
                                 "--json", str(m)])
    assert r.exit_code == 0, r.output
    assert json.loads(m.read_text())["build"] == ("rotors=4,battery=32,esc=6,motor=3,"
                                                  "propeller=19")
    assert "best by P of n = 4" in r.output
    # the table notation flies the same build
    r2 = CliRunner().invoke(app, ["mission", "--rotors", "4", "--build", "32,6,3,19",
                                  "--distance-m", "100", "--payload-kg", "0.5", "--json",
                                  str(m)])
    assert r2.exit_code == 0, r2.output
    assert json.loads(m.read_text())["build"].endswith("battery=32,esc=6,motor=3,propeller=19")


def test_mission_refuses_duplicate_keys():
    r = CliRunner().invoke(app, ["mission", "--build", "battery=32,esc=1,motor=37,"
                                                       "propeller=20,propeller=21"])
    assert r.exit_code == 2
    assert "propeller is given twice" in r.output


def test_evaluate_takes_the_build_notation(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    r = CliRunner().invoke(app, ["evaluate", "--rotors", "6", "--battery", "32", "--esc", "6",
                                 "--motor", "3", "--propeller", "19", "--json", str(a)])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(app, ["evaluate", "--rotors", "6", "--build", "32,6,3,19",
                                 "--json", str(b)])
    assert r.exit_code == 0, r.output
    assert json.loads(a.read_text()) == json.loads(b.read_text())
    r = CliRunner().invoke(app, ["evaluate", "--build", "32,6,3,19", "--esc", "1"])
    assert r.exit_code == 2 and "--esc and --build/--design" in r.output


def test_evaluate_and_bench_take_a_design_file(tmp_path):
    path = _design_file(tmp_path, {4: (32, 6, 3, 19)})
    r = CliRunner().invoke(app, ["evaluate", "--design", str(path), "--json",
                                 str(tmp_path / "e.json")])
    assert r.exit_code == 0, r.output
    e = json.loads((tmp_path / "e.json").read_text())["set"]
    assert e == IDS or e == {**IDS, "rotors": 4}, e
    r = CliRunner().invoke(app, ["bench", "--design", str(path), "--by", "max_distance",
                                 "--json", str(tmp_path / "b.json")])
    assert r.exit_code == 0, r.output
    # max_distance's pick is battery 33 (the helper's): its nominal voltage is the supply
    assert "battery 33 gives" in r.output


def test_bench_takes_the_build_notation(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    r = CliRunner().invoke(app, ["bench", "--motor", "3", "--propeller", "19", "--esc", "6",
                                 "--voltage", "14.8", "--json", str(a)])
    assert r.exit_code == 0, r.output
    # battery 32 is 14.8 V (4S): the same stand
    r = CliRunner().invoke(app, ["bench", "--build", "32,6,3,19", "--json", str(b)])
    assert r.exit_code == 0, r.output
    assert "battery 32 gives 14.8 V" in r.output
    assert json.loads(a.read_text()) == json.loads(b.read_text())
    r = CliRunner().invoke(app, ["bench", "--motor", "3"])
    assert r.exit_code == 2 and "bench needs --propeller, --voltage" in r.output


def test_fly_and_sitl_take_a_build(tmp_path):
    r = CliRunner().invoke(app, ["fly", "--scenario", "hover", "--build", "32,6,3,19"])
    assert r.exit_code == 0, r.output
    assert "build rotors=4,battery=32,esc=6,motor=3,propeller=19 (as given): m = 0.579 kg" \
        in r.output
    r = CliRunner().invoke(app, ["sitl", "--build", "battery=32,esc=6,motor=3,propeller=19,"
                                 "esc=6"])
    assert r.exit_code == 2 and "esc is given twice" in r.output
