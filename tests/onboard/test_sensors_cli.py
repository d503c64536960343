"""``copterlab imu``: the sensor chain from the command line (real files in tmp_path)."""

import pandas as pd
from typer.testing import CliRunner

from copterlab.cli import app

runner = CliRunner()


def test_imu_command_reports_errors_and_writes_files(tmp_path):
    csv = tmp_path / "out" / "hover.csv"
    png = tmp_path / "out" / "hover.png"
    result = runner.invoke(app, ["imu", "--truth", "hover", "--duration", "2",
                                 "--estimator", "ekf", "--csv", str(csv), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert "ekf" in result.output and "roll RMS" in result.output
    df = pd.read_csv(csv)
    # 2 s at 500 Hz after the rest: 1000 estimator updates
    assert len(df) == 1000 and "pitch_error_deg" in df.columns
    assert png.stat().st_size > 0
    assert not list((tmp_path / "out").glob(".*"))  # no temporary files left


def test_imu_command_rejects_bad_options():
    result = runner.invoke(app, ["imu", "--truth", "loop"])
    assert result.exit_code == 2 and "--truth must be one of" in result.output
    result = runner.invoke(app, ["imu", "--estimator", "kalman"])
    assert result.exit_code == 2 and "--estimator" in result.output
