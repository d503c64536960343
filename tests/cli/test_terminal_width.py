"""Output that fits the terminal (issue 11 item 6): at 80 columns no option name, example
or table cell is cut ("…"), and ``design`` no longer forces 150 columns."""

import re

import pytest
from typer.testing import CliRunner

from copterlab.cli import app

COMMANDS = ("design", "evaluate", "bench", "fly", "montecarlo", "mission", "sitl", "catalog",
            "imu", "calibrate", "validate")


def _options(command: str) -> list[str]:
    import typer.main

    click_cmd = typer.main.get_command(app).commands[command]
    return [o for p in click_cmd.params if not getattr(p, "hidden", False)
            for o in p.opts if o.startswith("--")]


@pytest.mark.parametrize("columns", ["80", "200"])
@pytest.mark.parametrize("command", COMMANDS)
def test_help_cuts_nothing(monkeypatch, command, columns):
    monkeypatch.setenv("COLUMNS", columns)
    r = CliRunner().invoke(app, [command, "--help"])
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert max(map(len, lines)) <= int(columns)
    assert "…" not in r.output
    names = set(re.findall(r"--[a-z][a-z0-9-]*", r.output))
    for option in _options(command):
        assert option in names, option


def test_mission_help_shows_its_example_whole(monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    r = CliRunner().invoke(app, ["mission", "--help"])
    words = " ".join(re.sub(r"[│╭╮╰╯─]", " ", r.output).split())
    assert "(e.g. 32,1,37,20, with --rotors)" in words
    assert "'rotors=4, battery=32, esc=1, motor=37, propeller=20'" in words


@pytest.fixture(scope="module")
def small_catalog(tmp_path_factory):

    from copterlab.catalog import load_catalog

    thesis = load_catalog()
    folder = tmp_path_factory.mktemp("catalog")
    picks = {"batteries": [32, 12, 28], "escs": [1, 6, 37], "motors": [37, 41, 3, 14],
             "propellers": [20, 3, 19, 27]}
    for name, ids in picks.items():
        df = getattr(thesis, name).loc[ids]
        df.to_csv(folder / f"{name}.csv")
    return folder


@pytest.mark.parametrize("columns", [80, 200])
def test_design_fits_the_terminal(monkeypatch, small_catalog, columns):
    monkeypatch.setenv("COLUMNS", str(columns))
    r = CliRunner().invoke(app, ["design", "--catalog", str(small_catalog), "--rotors",
                                 "4,6"])
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert max(map(len, lines)) <= columns
    assert "…" not in r.output
    for label in ("max hover endurance", "max efficiency/cost", "best by P"):
        assert sum(label in s for s in lines) >= 2  # both rotor counts
    for header in ("t_hover", "Z_max", "cost", "θ_max"):
        assert header in r.output
    # 200 columns: one table per rotor count; 80: the compact layout splits the columns
    assert ("continued" in r.output) == (columns == 80)
    # the Pareto table prints for every rotor count (issue 11 item 7)
    assert "of n = 4:" in r.output and "of n = 6:" in r.output
