"""``copterlab sitl`` through typer's CliRunner: the JSON summary and its keys, the
acceptance bounds on a complete hover with the default start-up (2000 calibration samples,
3 s ESC hold, 1 s spool), and bad input (exit code 2, one-line message)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from copterlab.cli import app

runner = CliRunner()


def test_cli_hover_writes_the_json_summary(tmp_path):
    out = tmp_path / "sitl.json"
    res = runner.invoke(app, ["sitl", "--scenario", "hover", "--altitude-m", "1.5",
                              "--json", str(out)])
    assert res.exit_code == 0, res.output
    d = json.loads(out.read_text())
    assert {"exit_status", "attitude_rms_error_deg", "max_abs_error_m", "events"} <= set(d)
    assert d["exit_status"] == "completed", d["exit_reason"]
    assert set(d["attitude_rms_error_deg"]) == {"roll", "pitch"}
    assert set(d["max_abs_error_m"]) == {"x", "y", "z"}
    assert max(d["attitude_rms_error_deg"].values()) <= 1.0  # acceptance criterion
    assert max(d["max_abs_error_m"].values()) <= 0.1  # 5σ of the 2 cm position noise
    assert all(set(e) == {"time_s", "event"} for e in d["events"])
    texts = [e["event"] for e in d["events"]]
    assert "IMU calibrated (2000 samples)" in texts  # appendix H's 2000 samples
    t_arm = next(e["time_s"] for e in d["events"] if "-> ARMED" in e["event"])
    t_ready = next(e["time_s"] for e in d["events"] if e["event"].startswith("ESC armed"))
    # ESC_HOLD_S 3 + ESC_SPOOL_S 1; the hold starts at the first ESC update after the arm
    # command (one 4 ms tick) and READY is seen at the first tick after its end (one more)
    assert abs(t_ready - t_arm - 4.0) <= 2 * 0.004 + 1e-9
    assert "sitl hover: completed" in res.output
    assert not list(tmp_path.glob(".sitl.json.*"))  # atomic write left no temp file


def test_cli_duration_limit_is_reported(tmp_path):
    out = tmp_path / "short.json"
    res = runner.invoke(app, ["sitl", "--scenario", "square", "--duration", "1",
                              "--json", str(out)])
    assert res.exit_code == 0, res.output
    d = json.loads(out.read_text())
    assert d["exit_status"] == "duration_reached"
    assert d["sim_time_s"] == 1.0 or abs(d["sim_time_s"] - 1.0) <= 0.004


def test_cli_bad_input_exits_2():
    res = runner.invoke(app, ["sitl", "--duration", "-1"])
    assert res.exit_code == 2 and "duration must be > 0 s" in res.output
    res = runner.invoke(app, ["sitl", "--scenario", "idle"])
    assert res.exit_code == 2 and "give --mavlink" in res.output
    res = runner.invoke(app, ["sitl", "--mavlink", "tcp:127.0.0.1:1", "--duration", "1"])
    assert res.exit_code == 2 and "udpin" in res.output
