"""numba's cache location (a user directory, never the install) and the warm-up process
that fills it while the job designs."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from lmihinf.sim import Progress, _jit_cache
from lmihinf.sim._warmup import Warmup


def test_cache_dir_follows_lmihinf_cache_dir_then_the_platform_cache(monkeypatch, tmp_path):
    monkeypatch.setenv("LMIHINF_CACHE_DIR", str(tmp_path / "c"))
    assert _jit_cache.cache_dir() == tmp_path / "c" / "numba"
    monkeypatch.delenv("LMIHINF_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    if sys.platform != "win32":
        assert _jit_cache.cache_dir() == tmp_path / "xdg" / "lmihinf" / "numba"
    monkeypatch.delenv("XDG_CACHE_HOME")
    if sys.platform != "win32":
        assert _jit_cache.cache_dir() == Path.home() / ".cache" / "lmihinf" / "numba"


def test_configure_respects_a_user_numba_cache_dir(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert _jit_cache.configure() == str(tmp_path / "mine")
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("LMIHINF_CACHE_DIR", str(tmp_path / "c"))
    assert _jit_cache.configure() == str(tmp_path / "c" / "numba")
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "c" / "numba")
    numba = sys.modules.get("numba")
    if numba is not None:  # already imported: its config follows too
        assert numba.config.CACHE_DIR == str(tmp_path / "c" / "numba")


def test_warmup_fills_the_cache_the_simulation_then_loads(tmp_path):
    """After the warm-up child (which compiles with a stand-in chain), a fresh process
    simulating the manipulator finds every kernel in the cache (no compilation: numba's
    cache_misses stay empty) -- so the job's simulation does not compile on the critical
    path. With the CI's warm cache this takes a few seconds."""
    pytest.importorskip("numba")
    from lmihinf.models import MacroMicroManipulator

    MacroMicroManipulator(n_modes=2)  # the fresh process builds the model from the model cache
    w = Warmup()
    buf = __import__("io").StringIO()
    out = w.wait(Progress(stream=buf))
    assert out["status"] == "ok", out
    code = ("import numpy as np\n"
            "from lmihinf.models import MacroMicroManipulator\n"
            "from lmihinf.sim import simulate\n"
            "K = (-np.eye(1), np.zeros((1, 3)), np.zeros((3, 1)), 10.0 * np.eye(3))\n"
            "sim = simulate(MacroMicroManipulator(n_modes=2), K, t_final=0.05, method='compiled')\n"
            "from lmihinf.sim import _compiled\n"
            "kernels = (_compiled.integrate, _compiled._rhs)\n"
            "print(sum(sum(k.stats.cache_misses.values()) for k in kernels),"
            " sum(sum(k.stats.cache_hits.values()) for k in kernels))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=dict(os.environ),
                         timeout=600)
    assert res.returncode == 0, res.stderr
    misses, hits = map(int, res.stdout.split())
    assert misses == 0 and hits >= 2


def test_warmup_without_numba_is_skipped(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "numba" else real(name, *a))
    w = Warmup()
    assert w.proc is None
    out = w.wait()
    assert out["status"] == "skipped" and "numba" in out["reason"]


def test_compile_ticker_redraws_until_stopped():
    """While the kernels compile the progress line keeps moving; stop() joins the thread,
    so nothing is written after it (the integration then owns the line)."""
    import time

    from lmihinf.sim._integrators import _CompileTicker

    class Recorder:
        enabled = True

        def __init__(self):
            self.calls = []

        def update(self, done, total, unit=""):
            self.calls.append(unit)

    rec = Recorder()
    ticker = _CompileTicker(rec, 5.0, delay=0.0)
    time.sleep(0.2)
    ticker.stop()
    n = len(rec.calls)
    assert n >= 1 and "compiling the simulator" in rec.calls[0]
    time.sleep(0.6)
    assert len(rec.calls) == n
    silent = Recorder()
    silent.enabled = False
    _CompileTicker(silent, 5.0, delay=0.0).stop()
    assert silent.calls == []


def test_warmup_child_imports_this_lmihinf_not_one_in_the_cwd(tmp_path, monkeypatch):
    """README command 1 runs in the clone while the console script imports the installed
    package; numba's cache is keyed by the source path, so a child importing the clone's
    copy would fill the wrong cache entries. A decoy package in the cwd must not be used."""
    pytest.importorskip("numba")
    from lmihinf.models import MacroMicroManipulator

    MacroMicroManipulator(n_modes=2)
    decoy = tmp_path / "lmihinf"
    decoy.mkdir()
    (decoy / "__init__.py").write_text("raise ImportError('the decoy lmihinf of the current directory')\n")
    monkeypatch.chdir(tmp_path)
    out = Warmup().wait()
    assert out["status"] == "ok", out
