"""The main job's simulations in a background thread, each started when its controller exists.

The compiled integrator releases the GIL while it integrates (``nogil``), so a simulation
runs on the second core while the main thread designs the controllers that are only
reported (the paper-weights design after the default one, ~2 s of
``benchmarks/results/manipulator.json``) and writes their files. The thread first waits
for the warm-up process that compiles the simulator (:class:`lmihinf.sim._warmup.Warmup`),
so on a first run the compilation overlaps the designs as before. The main thread draws
the progress line: :meth:`SimulationWorker.collect` shows the waiting and the simulation
progress the thread recorded, and re-raises any error of the thread.
"""

from __future__ import annotations

import queue
import threading
import time

__all__ = ["SimulationWorker"]

_POLL = 0.1  # seconds between two redraws of the progress line while collecting


class _Recorder:
    """The worker's progress: keeps the last ``update`` for the main thread to draw.

    ``enabled`` is False so that the integrator starts no progress thread of its own (its
    compile ticker); the main thread draws the line.
    """

    enabled = False

    def __init__(self):
        self.last = None

    def start(self, label):
        pass

    def update(self, done, total, unit=""):
        self.last = (done, total, unit)

    def elapsed(self):
        pass

    def done(self, message=""):
        pass

    def note(self, message):
        pass


class SimulationWorker:
    """One thread running ``fn(progress)`` jobs in submission order, after the warm-up.

    Parameters
    ----------
    warmup : Warmup
        The compile process to wait for before the first simulation.
    """

    def __init__(self, warmup):
        self._warmup = warmup
        self._jobs = queue.Queue()
        self._results = {}
        self._recorders = {}
        self._labels = {}
        self._fns = {}
        self.compile_wait = None    # the warm-up's result dict once waited for
        self.times = {}             # wall seconds of each simulation
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def submit(self, key, label, fn):
        """Run ``fn(progress)`` (a simulation) as ``key``; ``label`` names it on the progress line."""
        self._recorders[key] = _Recorder()
        self._labels[key] = label
        self._fns[key] = fn
        self._jobs.put(key)

    def _run(self):
        while True:
            key = self._jobs.get()
            if key is None:
                return
            try:
                if self.compile_wait is None:
                    self.compile_wait = self._warmup.wait()
                t0 = time.perf_counter()
                self._results[key] = ("ok", self._fns[key](self._recorders[key]))
                self.times[key] = time.perf_counter() - t0
            except BaseException as exc:  # re-raised in the main thread by collect()
                self._results[key] = ("error", exc)

    def collect(self, progress, message, compile_label="compiling the simulator (numba, first run only)"):
        """Wait for every submitted simulation; ``{key: result}`` in submission order.

        ``progress`` (a :class:`lmihinf.sim.Progress`) shows the compile wait, then each
        simulation's progress, ended by ``message(result)``.
        """
        self._jobs.put(None)
        out = {}
        for key in list(self._labels):
            label = self._labels[key]
            waiting = self.compile_wait is None
            progress.start(compile_label if waiting else label)
            while key not in self._results:
                if waiting and self.compile_wait is not None:
                    progress.done("")
                    progress.start(label)
                    waiting = False
                last = self._recorders[key].last
                if last is not None and not waiting:
                    progress.update(*last)
                else:
                    progress.elapsed()
                time.sleep(_POLL)
            if waiting:
                progress.done("")
                progress.start(label)
            status, value = self._results[key]
            if status == "error":
                raise value
            progress.done(message(value))
            out[key] = value
        self._thread.join()
        return out
