"""The job's simulation worker (lmihinf.study._sim_worker): one thread per simulation,
after one wait for the warm-up, results and errors handed back in submission order."""

import threading

import pytest

from lmihinf.sim import Progress
from lmihinf.study._sim_worker import SimulationWorker


class _Warmup:
    def __init__(self):
        self.calls = 0

    def wait(self):
        self.calls += 1
        return dict(status="ok", seconds=0.0)


def test_two_simulations_run_at_once_after_one_warmup_wait():
    # each job waits for the other at a barrier: one thread running them in turn would
    # time out there
    barrier = threading.Barrier(2, timeout=30)

    def job(value):
        def fn(progress):
            progress.update(1.0, 2.0, " s")
            barrier.wait()
            return value
        return fn

    warmup = _Warmup()
    worker = SimulationWorker(warmup)
    worker.submit("simulation", "first", job(1))
    worker.submit("simulation_sampled", "second", job(2))
    out = worker.collect(Progress(enabled=False), str)
    assert out == {"simulation": 1, "simulation_sampled": 2} and list(out) == ["simulation", "simulation_sampled"]
    assert warmup.calls == 1 and worker.compile_wait["status"] == "ok"
    assert set(worker.times) == {"simulation", "simulation_sampled"}


def test_an_error_in_a_simulation_thread_is_raised_by_collect():
    def fails(progress):
        raise RuntimeError("integrator failed")

    worker = SimulationWorker(_Warmup())
    worker.submit("simulation", "only", fails)
    with pytest.raises(RuntimeError, match="integrator failed"):
        worker.collect(Progress(enabled=False), str)
