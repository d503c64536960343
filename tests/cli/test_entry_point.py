"""The ``copterlab`` entry point (``copterlab.cli.main``) in a real process: it exits
without the interpreter's module teardown, so its exit status and its output must still
be exactly those of the command (typer's ``SystemExit`` codes, every line flushed)."""

import json
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"


def _run(*args, cwd):
    code = "from copterlab.cli import main; main()"
    env = {"PYTHONPATH": str(SRC), "COLUMNS": "200", "PATH": "/usr/bin:/bin"}
    import os

    for name in ("HOME", "NUMBA_CACHE_DIR"):
        if name in os.environ:
            env[name] = os.environ[name]
    return subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_success_keeps_all_output_and_files(tmp_path):
    out = tmp_path / "e.json"
    # pinned to the thesis formula: the published figures below are the formula's
    r = _run("evaluate", "--propeller-model", "formula", "--json", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    # the table and the last line are there (flushed before the fast exit)
    assert "feasible: every check passes" in r.stdout
    assert r.stdout.rstrip().endswith("e.json")
    doc = json.loads(out.read_text())
    # the thesis's chosen quadrotor (32, 1, 37, 20): published 199.48 USD, about 0.1-0.2 USD
    # below the catalog sum because appendix B rounds motor costs (spec/propulsion.md,
    # "Reference values"); 21.5 min hover endurance as published, to its rounding
    assert abs(doc["metrics"]["cost_usd"] - 199.48) < 0.2
    assert abs(doc["metrics"]["hover_endurance_min"] - 21.5) < 0.05


def test_error_exit_status_and_message(tmp_path):
    r = _run("evaluate", "--battery", "999", cwd=tmp_path)
    assert r.returncode == 2
    assert "battery id 999 is not in the batteries table" in r.stderr


def test_usage_error_status(tmp_path):
    r = _run("no-such-command", cwd=tmp_path)
    assert r.returncode == 2
    assert "No such command" in r.stderr


def test_command_line_imports_no_heavy_library_before_a_command_runs():
    # issue 11 item 5: --help must start fast, so building the command tree imports none of
    # numpy, pandas, numba, matplotlib or scipy (each command imports what it needs)
    code = ("import sys; from copterlab.cli import app; "
            "print(','.join(m for m in ('numpy', 'pandas', 'numba', 'matplotlib', 'scipy') "
            "if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60, check=True)
    assert r.stdout.strip() == ""
