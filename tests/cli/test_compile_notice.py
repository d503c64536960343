"""The one-line "compiling kernels (once, ~N s)" notice of a cold numba cache (issue 11
item 5), detected from the cache folder of copterlab._numba_cache without numba."""

import pytest
from typer.testing import CliRunner

from copterlab import _numba_cache
from copterlab.cli import app


def test_cold_and_warm_cache_folders(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert _numba_cache.cold_kernels("fly")
    assert _numba_cache.compile_notice("fly") == "compiling kernels (once, ~25 s)"
    sub = tmp_path / "flight_0123abcd"
    sub.mkdir()
    (sub / "simulate.run_kernel-259.py311.nbi").write_bytes(b"")
    assert not _numba_cache.cold_kernels("fly")
    assert _numba_cache.compile_notice("fly") is None
    # montecarlo needs both of its kernels
    (sub / "batch._tiled_kernel-752.py311.nbi").write_bytes(b"")
    assert _numba_cache.cold_kernels("montecarlo")
    (sub / "batch._batch_kernel-99.py311.nbi").write_bytes(b"")
    assert not _numba_cache.cold_kernels("montecarlo")
    assert not _numba_cache.cold_kernels("catalog")  # no kernel: never a notice


def test_no_notice_without_copterlab_cache(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    assert _numba_cache.compile_notice("fly") is None


@pytest.mark.parametrize("cold, terminal", [(True, True), (False, True), (True, False)])
def test_fly_prints_the_notice_on_a_terminal_only_when_cold(monkeypatch, cold, terminal):
    from copterlab.cli import _help

    monkeypatch.setattr(_numba_cache, "cold_kernels", lambda command: cold)
    monkeypatch.setattr(_help, "_stderr_is_terminal", lambda: terminal)
    r = CliRunner().invoke(app, ["fly", "--scenario", "hover"])
    assert r.exit_code == 0, r.output
    assert ("compiling kernels (once, ~25 s)" in r.stderr) is (cold and terminal)
    assert "compiling" not in r.stdout


@pytest.mark.parametrize("cold", [True, False])
def test_design_prints_the_notice_when_cold(monkeypatch, cold):
    # the README's first command: a cold cache compiles the search kernel (33 s measured)
    from copterlab.cli import _help

    monkeypatch.setattr(_numba_cache, "cold_kernels", lambda command: cold)
    monkeypatch.setattr(_help, "_stderr_is_terminal", lambda: True)
    r = CliRunner().invoke(app, ["design", "--rotors", "4"])
    assert r.exit_code == 0, r.output
    assert ("compiling kernels (once, ~30 s)" in r.stderr) is cold
    assert "compiling" not in r.stdout


def test_design_with_a_bad_catalog_prints_one_line_and_no_notice(monkeypatch, tmp_path):
    from copterlab.cli import _help

    monkeypatch.setattr(_numba_cache, "cold_kernels", lambda command: True)
    monkeypatch.setattr(_help, "_stderr_is_terminal", lambda: True)
    r = CliRunner().invoke(app, ["design", "--catalog", str(tmp_path / "missing")])
    assert r.exit_code != 0
    assert "compiling" not in r.stderr
