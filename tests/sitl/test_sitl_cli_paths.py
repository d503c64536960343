"""``copterlab sitl`` refuses an unwritable --json before it flies: one line "cannot write
PATH: reason" on stderr, exit code 2, no traceback (code review; the writer is
:mod:`copterlab.io`). Real files in tmp_path."""

from typer.testing import CliRunner

from copterlab.cli import app


def test_sitl_refuses_an_unwritable_json(tmp_path):
    blocker = tmp_path / "f"
    blocker.write_text("")
    target = blocker / "x.json"
    result = CliRunner().invoke(app, ["sitl", "--scenario", "hover", "--json", str(target)])
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit)
    assert result.stderr.splitlines() == [
        f"cannot write {target}: {blocker} is a file, not a folder"]
    assert result.stdout == ""  # refused before the simulator starts
    assert "Traceback" not in result.output
