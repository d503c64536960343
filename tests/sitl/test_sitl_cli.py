"""``copterlab sitl`` through typer's CliRunner: the JSON summary and its keys with the
default start-up (2000 calibration samples, 3 s ESC hold, 1 s spool), a time-limited run
(the acceptance bounds on a complete hover are checked by tests/sitl/test_sitl_flight.py's
hover fixture, the same code path), and bad input (exit code 2, one-line message)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from copterlab.cli import app

runner = CliRunner()


def test_cli_hover_writes_the_json_summary(tmp_path):
    # 14.5 s: calibration 8 s + ESC 4 s + the climb to 1.5 m, then about 1 s of the hold
    # (enough for every key and the start-up timing; the whole hover is the fixture's)
    out = tmp_path / "sitl.json"
    res = runner.invoke(app, ["sitl", "--scenario", "hover", "--altitude-m", "1.5",
                              "--duration", "14.5", "--json", str(out)])
    assert res.exit_code == 0, res.output
    d = json.loads(out.read_text())
    assert {"exit_status", "attitude_rms_error_deg", "max_abs_error_m", "events"} <= set(d)
    assert d["exit_status"] == "duration_reached", d["exit_reason"]
    assert set(d["attitude_rms_error_deg"]) == {"roll", "pitch"}
    assert set(d["max_abs_error_m"]) == {"x", "y", "z"}
    # airborne and in the mission: real figures (the acceptance bounds as a sanity check)
    assert max(d["attitude_rms_error_deg"].values()) <= 1.0  # acceptance criterion
    assert max(d["max_abs_error_m"].values()) <= 0.1  # 5σ of the 2 cm position noise
    assert all(set(e) == {"time_s", "event"} for e in d["events"])
    texts = [e["event"] for e in d["events"]]
    assert "IMU calibrated (2000 samples)" in texts  # appendix H's 2000 samples
    assert "mission started" in texts
    t_arm = next(e["time_s"] for e in d["events"] if "-> ARMED" in e["event"])
    t_ready = next(e["time_s"] for e in d["events"] if e["event"].startswith("ESC armed"))
    # ESC_HOLD_S 3 + ESC_SPOOL_S 1; the hold starts at the first ESC update after the arm
    # command (one 4 ms tick) and READY is seen at the first tick after its end (one more)
    assert abs(t_ready - t_arm - 4.0) <= 2 * 0.004 + 1e-9
    assert "sitl hover: duration_reached" in res.output
    assert not list(tmp_path.glob(".sitl.json.*"))  # atomic write left no temp file


def test_cli_duration_limit_is_reported(tmp_path):
    out = tmp_path / "short.json"
    res = runner.invoke(app, ["sitl", "--scenario", "square", "--duration", "1",
                              "--json", str(out)])
    assert res.exit_code == 0, res.output
    assert "roll n/a" in res.output  # printed as "not measured", not as 0
    d = json.loads(out.read_text())
    assert d["exit_status"] == "duration_reached"
    assert d["sim_time_s"] == 1.0 or abs(d["sim_time_s"] - 1.0) <= 0.004
    # never airborne: no error figures at all (null), not a perfect 0.0
    assert d["attitude_rms_error_deg"] == {"roll": None, "pitch": None}
    assert d["max_abs_error_m"] == {"x": None, "y": None, "z": None}


def test_cli_bad_input_exits_2():
    res = runner.invoke(app, ["sitl", "--duration", "-1"])
    assert res.exit_code == 2 and "duration must be > 0 s" in res.output
    res = runner.invoke(app, ["sitl", "--scenario", "idle"])
    assert res.exit_code == 2 and "give --mavlink" in res.output
    res = runner.invoke(app, ["sitl", "--mavlink", "tcp:127.0.0.1:1", "--duration", "1"])
    assert res.exit_code == 2 and "udpin" in res.output
    # altitude: finite and within TKOFF_ALT's [0.5, 120] m (params.py), before any flight
    for alt in ("-5", "nan", "inf", "0", "121"):
        res = runner.invoke(app, ["sitl", "--altitude-m", alt])
        assert res.exit_code == 2, (alt, res.output)
        assert "take-off altitude must be finite and within [0.5, 120] m" in res.output
        assert "Traceback" not in res.output
    res = runner.invoke(app, ["sitl", "--seed", "-1"])
    assert res.exit_code == 2 and "seed must be an integer >= 0, got -1" in res.output
