"""``copterlab imu`` refuses an unwritable --csv or --plot before it runs the sensor chain:
one line "cannot write PATH: reason" on stderr, exit code 2, no traceback (code review; the
writer is :mod:`copterlab.io`). ``imu`` has no --json; its outputs are --csv and --plot.
Real files in tmp_path."""

import os
import stat

import pytest
from typer.testing import CliRunner

from copterlab.cli import app


@pytest.fixture
def blocker(tmp_path):
    """A regular file, so that any path under it cannot be written."""
    path = tmp_path / "f"
    path.write_text("")
    return path


@pytest.mark.parametrize("args, name", [
    (("--estimator", "ekf", "--csv"), "x.csv"),
    (("--estimator", "both", "--csv"), "x.csv"),  # refused as x_complementary.csv
    (("--plot",), "x.png"),
])
def test_imu_refuses_an_unwritable_output(blocker, args, name):
    target = blocker / name
    result = CliRunner().invoke(app, ["imu", "--duration", "1", *args, str(target)])
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit)
    shown = target if "both" not in args else blocker / "x_complementary.csv"
    assert result.stderr.splitlines() == [
        f"cannot write {shown}: {blocker} is a file, not a folder"]
    assert result.stdout == ""  # refused before the run
    assert "Traceback" not in result.output


def test_imu_csv_files_have_the_usual_mode(tmp_path):
    umask = os.umask(0)
    os.umask(umask)
    csv = tmp_path / "chain.csv"
    result = CliRunner().invoke(app, ["imu", "--truth", "hover", "--duration", "1",
                                      "--estimator", "both", "--csv", str(csv)])
    assert result.exit_code == 0, result.output
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["chain_complementary.csv", "chain_ekf.csv"]  # no temporary files left
    for name in files:  # 0o666 & ~umask, as open() would make them (mkstemp makes 0600)
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o666 & ~umask
