"""``copterlab evaluate`` through typer's CliRunner: the table, the JSON file, the plots,
the options and the one-line errors with exit code 2. Reference numbers: the published
best quadrotor (propulsion spec) at the tolerances of test_evaluate_reference.py."""

import json
import shutil

import pytest
from typer.testing import CliRunner

from copterlab.catalog import thesis_catalog_dir
from copterlab.cli import app

runner = CliRunner()
README_COMMAND = ["evaluate", "--rotors", "4", "--battery", "32", "--esc", "1", "--motor",
                  "37", "--propeller", "20"]


def assert_clean_exit(result):
    # CliRunner captures exceptions: a crash shows as result.exception (an exception other
    # than SystemExit), never as a "Traceback" in the output
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        repr(result.exception))


def _run(args):
    return runner.invoke(app, args, catch_exceptions=False)


def test_readme_command_prints_the_table():
    # pinned to the thesis formula: the figures are the thesis quadrotor's
    result = _run([*README_COMMAND, "--propeller-model", "formula"])
    assert result.exit_code == 0, result.output
    out = result.output
    for text in ("battery", "ESC", "motor", "propeller", "3700 mAh", "hover", "endurance",
                 "21.52", "min", "rpm", "77.91", "%", "13.68", "N", "4.798", "kg", "rad",
                 "23.51", "m/s", "5,484.6", "199.64", "USD", "feasible"):
        assert text in out, text


def test_defaults_are_the_thesis_quadrotor():
    assert _run(["evaluate"]).output == _run(README_COMMAND).output


def test_json_output(tmp_path):
    path = tmp_path / "out" / "build.json"
    result = _run([*README_COMMAND, "--mode", "thesis", "--json", str(path)])
    assert result.exit_code == 0, result.output
    data = json.loads(path.read_text())
    assert data["set"] == {"rotors": 4, "battery": 32, "esc": 1, "motor": 37, "propeller": 20}
    assert data["feasible"] is True and data["failed_checks"] == []
    m = data["metrics"]
    for key in ("hover_endurance_min", "hover_speed_rpm", "hover_current_a", "hover_throttle",
                "efficiency", "max_thrust_per_rotor_n", "payload_kg", "max_pitch_rad",
                "max_speed_m_s", "max_distance_m", "mass_kg", "cost_usd"):
        assert key in m
    assert m["hover_endurance_min"] == pytest.approx(21.5, abs=0.05)
    assert m["efficiency"] == pytest.approx(0.7792, abs=0.0005)
    assert m["max_distance_m"] == pytest.approx(5484.84, abs=0.15)  # see test_evaluate_reference
    assert data["options"]["mode"] == "thesis"
    assert [p.name for p in path.parent.iterdir()] == ["build.json"]  # no temp files left


def test_json_of_an_infeasible_build(tmp_path):
    path = tmp_path / "bad.json"
    result = _run(["evaluate", "--battery", "1", "--esc", "4", "--motor", "3",
                   "--propeller", "30", "--json", str(path)])
    assert result.exit_code == 0
    assert "infeasible" in result.output and "cannot_hover" in result.output
    data = json.loads(path.read_text())
    assert data["feasible"] is False
    assert data["failed_checks"][0] == (
        "ESC max current 25.0 A < 1.2 × motor max current 25.3 A = 30.4 A")
    assert "cannot_hover" in data["failed_check_names"]


def test_options_reach_the_model(tmp_path):
    path = tmp_path / "o.json"
    _run([*README_COMMAND, "--mass-model", "eq3.19", "--altitude-m", "0", "--temperature-c",
          "0", "--bmcf", "0.3", "--other-current-a", "2", "--json", str(path)])
    o = json.loads(path.read_text())["options"]
    assert (o["mass_model"], o["altitude_m"], o["temperature_c"],
            o["min_charge_fraction"], o["other_current_a"]) == ("eq3.19", 0.0, 0.0, 0.3, 2.0)
    assert json.loads(path.read_text())["details"]["air_density_kg_m3"] == pytest.approx(
        1.293, rel=1e-14)


def test_plots(tmp_path):
    result = _run([*README_COMMAND, "--plots", str(tmp_path / "plots"), "--max-batteries", "4"])
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert names == ["endurance_vs_batteries.png", "endurance_vs_payload.png"]
    for name in names:
        assert (tmp_path / "plots" / name).read_bytes()[:4] == b"\x89PNG"


def test_other_catalog(tmp_path):
    folder = tmp_path / "cat"
    shutil.copytree(thesis_catalog_dir(), folder)
    result = _run([*README_COMMAND, "--catalog", str(folder), "--propeller-model", "formula"])
    assert result.exit_code == 0 and "21.52" in result.output


@pytest.mark.parametrize("args, message", [
    (["--battery", "99"], "battery id 99 is not in the batteries table"),
    (["--motor", "0"], "motor id 0 is not in the motors table"),
    (["--rotors", "2"], "number of rotors must be an integer from 3 to 32"),
    (["--mode", "strict"], "mode must be one of thesis, default"),
    (["--mass-model", "x"], "mass_model must be one of program, eq3.19"),
    (["--bmcf", "-0.2"], "min_charge_fraction (BMCF) must be in [0, 1)"),
    (["--other-current-a", "-1"], "other_current_a (I_other) must be a finite number >= 0"),
    (["--temperature-c", "-300"], "temperature must be above"),
    (["--altitude-m", "nan"], "altitude_m must be a finite number"),
    (["--max-batteries", "0", "--plots", "PLOTS"], "max_batteries must be an integer"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, message):
    args = [str(tmp_path / "p") if a == "PLOTS" else a for a in args]
    result = runner.invoke(app, ["evaluate", *args])
    assert result.exit_code == 2
    assert message in result.output
    assert_clean_exit(result)


def test_missing_catalog_folder(tmp_path):
    result = runner.invoke(app, ["evaluate", "--catalog", str(tmp_path / "nope")])
    assert result.exit_code == 2
    assert_clean_exit(result)


@pytest.mark.parametrize("option", ["--json", "--plots"])
def test_unwritable_output_path_is_a_one_line_error(tmp_path, option):
    # Review finding 3: a file where a folder is needed used to crash with
    # FileExistsError; it is refused before the evaluation, with exit code 2.
    blocker = tmp_path / "f"
    blocker.write_text("")
    result = runner.invoke(app, [*README_COMMAND, option, str(blocker / "x.json")])
    assert result.exit_code == 2, result.output
    assert_clean_exit(result)
    assert f"cannot write {blocker / 'x.json'}" in result.output
    assert len(result.output.strip().splitlines()) == 1
