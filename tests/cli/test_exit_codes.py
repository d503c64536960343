"""Exit codes a script can use (issue 11, item 3; README "Exit codes"): 0 done, 1 a mission
that ran but did not complete, 2 bad input or usage with exactly one line on stderr (Typer's
own usage errors included, which used to print a multi-line box), ``--version`` and
``python -m copterlab``. Real processes: the entry point ``main`` is what is tested."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from copterlab import __version__
from copterlab.cli import app

SRC = Path(__file__).resolve().parents[2] / "src"


def _env():
    env = {"PYTHONPATH": str(SRC), "COLUMNS": "80", "PATH": "/usr/bin:/bin"}
    for name in ("HOME", "NUMBA_CACHE_DIR"):
        if name in os.environ:
            env[name] = os.environ[name]
    return env


def _run(*args, module=False, cwd=None):
    head = ["-m", "copterlab"] if module else ["-c", "from copterlab.cli import main; main()"]
    return subprocess.run([sys.executable, *head, *args], env=_env(), cwd=cwd,
                          capture_output=True, text=True, timeout=300)


USAGE_ERRORS = [
    (["no-such-command"], "copterlab: No such command 'no-such-command'."),
    (["design", "--rotorz", "4"], "copterlab design: No such option: --rotorz"),
    (["design", "--rotors"], "Option '--rotors' requires an argument."),
    (["evaluate", "--battery", "x"], "copterlab evaluate: Invalid value for '--battery'"),
    (["fly", "--scenario", "nope"], "'nope' is not one of"),
    (["catalog", "a", "b"], "copterlab catalog: Got unexpected extra argument(s) (b)"),
]


@pytest.mark.parametrize("args, start", USAGE_ERRORS, ids=[" ".join(a) for a, _ in USAGE_ERRORS])
def test_usage_errors_are_one_line_with_status_2(args, start):
    r = _run(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert start in lines[0]
    assert "╭" not in r.stderr and "Traceback" not in r.stderr


def test_usage_error_under_the_test_runner_is_one_line_too():
    r = CliRunner().invoke(app, ["design", "--rotorz", "4"])
    assert r.exit_code == 2
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and "No such option: --rotorz" in lines[0], r.output


def test_version_and_python_dash_m():
    for module in (False, True):
        r = _run("--version", module=module)
        assert r.returncode == 0, r.stderr
        assert r.stdout == f"copterlab {__version__}\n"
    r = _run("evaluate", "--battery", "999", module=True)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "battery id 999 is not in" in r.stderr


def test_mission_that_does_not_complete_exits_1(tmp_path):
    out = tmp_path / "m.json"
    r = CliRunner().invoke(app, ["mission", "--build", "best", "--payload-kg", "1",
                                 "--distance-m", "20000", "--json", str(out)])
    assert r.exit_code == 1, r.output
    assert "NOT completed" in r.output
    assert out.is_file()  # the result is still written


def test_runtime_warnings_do_not_reach_stderr(tmp_path):
    code = ("import sys, numpy as np\n"
            "from copterlab.cli import app, main\n"
            "@app.command('warn')\n"
            "def _warn():\n"
            "    print(float(np.log(np.zeros(1))[0]))\n"
            "sys.argv = ['copterlab', 'warn']\n"
            "main()\n")
    r = subprocess.run([sys.executable, "-c", code], env=_env(), cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "-inf\n" and r.stderr == ""
