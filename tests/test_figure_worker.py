"""The figure worker of the main job (lmihinf.study._figure_worker) and the console entry.

The worker must give the files this process would draw, byte for byte, and never cost a
figure: not ready, dead or failing, the figure is drawn here.
"""

import gc
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from lmihinf import plots  # noqa: E402
from lmihinf.sim import SimulationResult  # noqa: E402
from lmihinf.study import _figure_worker  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def sim():
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 10.0, 501)
    wave = lambda k: np.sin((k + 1) * t)[:, None] * np.ones((1, k))  # noqa: E731
    return SimulationResult(t=t, theta=wave(3), dtheta=wave(3), q=1e-3 * wave(2), dq=wave(2),
                            theta_ref=wave(3) + 0.01, noise=rng.normal(0, 0.01, (t.size, 3)),
                            tau=rng.normal(0, 1.0, (t.size, 3)))


@pytest.fixture
def worker():
    w = _figure_worker.FigureWorker()
    yield w
    w.close()


def _ready(w):
    if w.proc is None:
        pytest.skip(f"no worker here: {w.error or 'one core'}")
    assert w._ready.wait(60), "the worker did not warm up in 60 s"


def test_the_worker_draws_the_files_this_process_draws(worker, sim, tmp_path):
    _ready(worker)
    (tmp_path / "w").mkdir()
    (tmp_path / "here").mkdir()
    names = worker.save(tmp_path / "w", sim, t_zoom=5.0)
    assert worker.used and worker.error is None
    assert names == plots.save_figures(tmp_path / "here", sim, None, t_zoom=5.0)
    assert names == [n for n, _, _ in plots.simulation_figures(5.0)]
    for name in names:
        assert (tmp_path / "w" / name).read_bytes() == (tmp_path / "here" / name).read_bytes(), name


def test_a_worker_not_ready_costs_nothing(worker, sim, tmp_path):
    worker._ready.clear()   # as if it were still warming up
    names = worker.save(tmp_path, sim, t_zoom=5.0)
    assert not worker.used
    assert all((tmp_path / n).is_file() for n in names) and len(names) == 3
    worker.close()
    assert worker.proc is None   # killed, not waited for


def test_a_dead_worker_falls_back_to_this_process(worker, sim, tmp_path):
    _ready(worker)
    worker.proc.kill()
    worker.proc.wait()
    names = worker.save(tmp_path, sim, t_zoom=5.0)
    assert not worker.used and worker.error
    assert all((tmp_path / n).is_file() for n in names) and len(names) == 3


def test_a_worker_that_answers_nothing_falls_back(worker, sim, tmp_path, monkeypatch):
    _ready(worker)
    # the request is sent, then the worker dies before answering
    real_dump = _figure_worker.pickle.dump

    def dump_then_kill(obj, f, *args):
        real_dump(obj, f, *args)
        worker.proc.kill()
        worker.proc.wait()

    monkeypatch.setattr(_figure_worker.pickle, "dump", dump_then_kill)
    names = worker.save(tmp_path, sim, t_zoom=5.0)
    assert not worker.used and "no answer" in worker.error
    assert all((tmp_path / n).is_file() for n in names) and len(names) == 3


def test_console_main_freezes_the_collector_after_main(monkeypatch):
    from lmihinf import cli

    calls = []
    monkeypatch.setattr(cli, "main", lambda: calls.append("main") or 7)
    monkeypatch.setattr(gc, "freeze", lambda: calls.append("freeze"))
    assert cli.console_main() == 7
    assert calls == ["main", "freeze"]


def test_the_console_script_is_console_main():
    tomllib = pytest.importorskip("tomllib")   # Python >= 3.11
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["lmihinf"] == "lmihinf.cli:console_main"
    assert "console_main()" in (ROOT / "lmihinf" / "__main__.py").read_text()
