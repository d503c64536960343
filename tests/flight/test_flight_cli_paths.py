"""``copterlab fly`` and ``copterlab montecarlo`` refuse an unwritable output path before
they simulate: one line "cannot write PATH: reason" on stderr, exit code 2, no traceback
(code review; the writer is :mod:`copterlab.io`). Real files in tmp_path."""

import pytest
from typer.testing import CliRunner

from copterlab.cli import app


@pytest.fixture
def blocker(tmp_path):
    """A regular file, so that any path under it cannot be written."""
    path = tmp_path / "f"
    path.write_text("")
    return path


def _refused(result, target, blocker):
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit)
    assert result.stderr.splitlines() == [
        f"cannot write {target}: {blocker} is a file, not a folder"]
    assert result.stdout == ""  # refused before the flight: nothing reported
    assert "Traceback" not in result.output


@pytest.mark.parametrize("option, name", [("--json", "x.json"), ("--plots", "plots")])
def test_fly_refuses_an_unwritable_output(blocker, option, name):
    target = blocker / name
    result = CliRunner().invoke(app, ["fly", "--scenario", "hover", option, str(target)])
    _refused(result, target, blocker)


@pytest.mark.parametrize("option, name", [("--json", "x.json"), ("--plots", "plots"),
                                          ("--plot", "h.png")])
def test_montecarlo_refuses_an_unwritable_output(blocker, option, name):
    target = blocker / name
    result = CliRunner().invoke(app, ["montecarlo", "--vehicles", "2", option, str(target)])
    _refused(result, target, blocker)


def test_montecarlo_plots_folder_and_rounded_figures(tmp_path):
    # issue 11 items 4 and 7: --plots DIR as elsewhere (--plot FILE a deprecated alias),
    # "wrote …json", p50/p95 rounded (not "p50 0.01903393521852742 m"), exits as a list
    plots, out = tmp_path / "plots", tmp_path / "mc.json"
    r = CliRunner().invoke(app, ["montecarlo", "--vehicles", "4", "--plots", str(plots),
                                 "--json", str(out)])
    assert r.exit_code == 0, r.output
    assert (plots / "montecarlo_errors.png").read_bytes()[:4] == b"\x89PNG"
    assert f"wrote {out}" in r.output
    import json
    import re

    h = json.loads(out.read_text())["max_horizontal_error_m"]
    line = next(s for s in r.stdout.splitlines() if "p50" in s)
    p50 = re.search(r"p50 (\S+) m", line).group(1)
    assert len(p50.replace("0.", "").lstrip("0")) <= 4 and float(p50) == \
        float(f"{h['p50']:.4g}")
    assert "exits: completed 4" in r.stdout and "{" not in r.stdout
    r = CliRunner().invoke(app, ["montecarlo", "--vehicles", "2", "--plot",
                                 str(tmp_path / "h.png")])
    assert r.exit_code == 0, r.output
    assert "deprecated: use --plots DIR" in r.stderr
    assert (tmp_path / "h.png").is_file()


def test_montecarlo_interrupt_is_one_line_and_exit_130(monkeypatch):
    # issue 11 item 5: the progress bar is interruptible (Ctrl-C between chunks)
    import copterlab.flight.batch as batch

    def interrupted(vehicles, ranges, seed, progress=None, **kwargs):
        progress(1, vehicles)
        raise KeyboardInterrupt

    monkeypatch.setattr(batch, "monte_carlo", interrupted)
    r = CliRunner().invoke(app, ["montecarlo", "--vehicles", "3"])
    assert r.exit_code == 130, r.output
    assert r.stderr.splitlines() == ["interrupted: no results (the Monte-Carlo summarises "
                                     "complete runs only)"]
