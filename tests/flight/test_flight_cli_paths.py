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


@pytest.mark.parametrize("option, name", [("--json", "x.json"), ("--plot", "h.png")])
def test_montecarlo_refuses_an_unwritable_output(blocker, option, name):
    target = blocker / name
    result = CliRunner().invoke(app, ["montecarlo", "--vehicles", "2", option, str(target)])
    _refused(result, target, blocker)
