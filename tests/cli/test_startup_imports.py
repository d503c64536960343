"""What a command imports (issue 11 item 5: ``copterlab design`` and ``--help`` start fast).

``copterlab design`` reads the catalog through its numpy core and never needs pandas or
matplotlib (only ``--out`` writes plots and CSV tables); ``--help`` needs none of numpy,
pandas, numba, matplotlib or rich's Markdown renderer. Checked in a real process: the
modules loaded by the time the command has finished (an ``atexit`` hook, which the entry
point runs before its fast exit). A behaviour test: it does not time anything.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"

WATCHED = ("pandas", "matplotlib", "numpy", "numba", "scipy", "rich.markdown", "pyarrow")

_HOOK = """
import atexit, json, sys
_out = sys.argv.pop(1)
def _dump():
    with open(_out, "w") as f:
        json.dump(sorted(m for m in sys.modules if m in {watched!r}), f)
atexit.register(_dump)
from copterlab.cli import main
main()
"""


def _loaded_modules(tmp_path: Path, *args: str) -> tuple[set[str], subprocess.CompletedProcess]:
    out = tmp_path / "modules.json"
    env = {**os.environ, "PYTHONPATH": str(SRC), "COLUMNS": "100"}
    code = _HOOK.format(watched=set(WATCHED))
    r = subprocess.run([sys.executable, "-c", code, str(out), *args], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return set(json.loads(out.read_text())), r


@pytest.fixture(scope="module")
def warm_kernels():
    """The search kernels compiled (or loaded from numba's cache) in this process first, so
    that the process under test loads them from the cache instead of compiling."""
    from copterlab.catalog import load_catalog
    from copterlab.design.search import search

    search(load_catalog(), rotors=(4,))


@pytest.mark.parametrize("catalog", ["thesis", "market"])
def test_design_imports_neither_pandas_nor_matplotlib(tmp_path, warm_kernels, catalog):
    loaded, r = _loaded_modules(tmp_path, "design", "--catalog", catalog, "--rotors", "4",
                                "--json", "d.json")
    assert "best by P" in r.stdout and (tmp_path / "d.json").is_file()
    assert {"numpy", "numba"} <= loaded  # the hook sees what the search loaded
    assert "pandas" not in loaded
    assert "matplotlib" not in loaded
    assert "pyarrow" not in loaded


def test_help_imports_no_numeric_library(tmp_path):
    loaded, r = _loaded_modules(tmp_path, "--help")
    assert "design" in r.stdout and "Commands" in r.stdout
    assert loaded == set(), loaded


@pytest.mark.parametrize("args", [[], ["validate"]])
def test_no_arguments_print_the_plain_help(args):
    # the plain layout (no rich renderer): a group without a command prints its help on
    # stdout, exit code 2 as before, not the help squeezed into a one-line error
    from typer.testing import CliRunner

    from copterlab.cli import app

    r = CliRunner().invoke(app, args)
    assert r.exit_code == 2
    assert r.stdout.startswith("Usage: copterlab")
    assert "\nCommands:\n" in r.stdout and "(see copterlab" not in r.output
