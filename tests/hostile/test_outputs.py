"""Writing outputs (issue 11, item 15): a FIFO or device given as --json is written, never
replaced by a regular file; an interrupted ``design --out`` keeps the last complete outputs
and writes the partial ones under names that say so; temporary files a killed run left are
cleaned on the next write."""

import json
import os
import socket
import stat
import threading

import pytest
from typer.testing import CliRunner

from copterlab.cli import app
from copterlab.errors import CopterlabError
from copterlab.io import write_json, write_text

runner = CliRunner()


def _fifo_reader(path, got):
    with open(path, encoding="utf-8") as f:
        got.append(f.read())


@pytest.mark.parametrize("how", ["api", "cli"])
def test_fifo_is_written_not_replaced(tmp_path, how):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[str] = []
    reader = threading.Thread(target=_fifo_reader, args=(fifo, got), daemon=True)
    reader.start()
    if how == "api":
        write_json(fifo, {"a": 1})
    else:
        r = runner.invoke(app, ["catalog", "--json", str(fifo)])
        assert r.exit_code == 0, r.output
    reader.join(timeout=60)
    assert stat.S_ISFIFO(fifo.stat().st_mode)  # still the pipe
    doc = json.loads(got[0])
    assert doc == {"a": 1} if how == "api" else doc["ok"] is True
    assert [p.name for p in tmp_path.iterdir()] == ["pipe"]  # no temporary left


def test_socket_is_refused(tmp_path):
    path = tmp_path / "s"
    s = socket.socket(socket.AF_UNIX)
    try:
        s.bind(str(path))
        with pytest.raises(CopterlabError, match="not a regular file, FIFO or character"):
            write_text(path, "x")
        assert stat.S_ISSOCK(path.stat().st_mode)
    finally:
        s.close()


def test_stale_temporaries_are_cleaned(tmp_path):
    target = tmp_path / "d.json"
    dead = tmp_path / ".d.json.999999999.k2j4.tmp"  # no such pid (above pid_max)
    old = tmp_path / ".d.json.ab12cd.tmp"  # an older release's name, from before this run
    live = tmp_path / f".d.json.{os.getppid()}.zz99.tmp"  # a live writer's: kept
    fresh = tmp_path / ".d.json.qq77.tmp"  # no pid, but newer than this process: kept
    other = tmp_path / ".e.json.999999999.k2j4.tmp"  # another target's: not ours to touch
    for p in (dead, old, live, fresh, other):
        p.write_text("partial")
    os.utime(old, (1_000_000_000, 1_000_000_000))  # 2001
    write_json(target, {"x": 1})
    assert json.loads(target.read_text()) == {"x": 1}
    assert not dead.exists() and not old.exists()
    assert live.exists() and fresh.exists() and other.exists()


def test_interrupted_design_keeps_the_complete_outputs(tmp_path, monkeypatch):
    out, js = tmp_path / "out", tmp_path / "d.json"
    r = runner.invoke(app, ["design", "--rotors", "3", "--out", str(out), "--json", str(js)])
    assert r.exit_code == 0, r.output
    complete_json = js.read_bytes()
    complete_files = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}

    from copterlab.cli import design as design_cli

    class Interrupting:
        def __init__(self, *a, **k):
            self.calls = 0

        def __call__(self, done, total):
            self.calls += 1
            if self.calls >= 2:
                raise KeyboardInterrupt

        def close(self):
            pass

    monkeypatch.setattr(design_cli, "_Progress", Interrupting)
    r = runner.invoke(app, ["design", "--rotors", "3,4,6", "--out", str(out), "--json",
                            str(js)])
    assert r.exit_code == 130, r.output
    assert "partial outputs" in " ".join(r.output.split())
    assert js.read_bytes() == complete_json  # the last complete result, untouched
    partial = json.loads((tmp_path / "d.partial.json").read_text())
    assert partial["complete"] is False
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == complete_files
    assert any((out / "partial").iterdir())
