"""The main job's simulations in background threads, each started when its controller exists.

The compiled integrator releases the GIL while it integrates (``nogil``), so a simulation
runs on the second core while the main thread designs the controllers that are only
reported (the paper-weights design after the default one, ~2 s of
``benchmarks/results/manipulator.json``) and writes their files, and two simulations (the
continuous and the sampled controller's, ``--sample-time``) run on the two cores at once,
each in its own thread. The threads first wait for the warm-up process that compiles the
simulator (:class:`lmihinf.sim._warmup.Warmup`; the first one waits, the others find it
done), so on a first run the compilation overlaps the designs as before. The main thread
draws the progress line: :meth:`SimulationWorker.collect` shows the waiting and each
simulation's progress in submission order, and re-raises any error of a thread.
"""

from __future__ import annotations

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
    """``fn(progress)`` jobs, each in its own thread once the warm-up is done.

    Parameters
    ----------
    warmup : Warmup
        The compile process to wait for before the first simulation.
    """

    def __init__(self, warmup):
        self._warmup = warmup
        self._lock = threading.Lock()
        self._results = {}
        self._recorders = {}
        self._labels = {}
        self._threads = []
        self.compile_wait = None    # the warm-up's result dict once waited for
        self.times = {}             # wall seconds of each simulation

    def submit(self, key, label, fn):
        """Run ``fn(progress)`` (a simulation) as ``key``; ``label`` names it on the progress line."""
        self._recorders[key] = _Recorder()
        self._labels[key] = label
        thread = threading.Thread(target=self._run, args=(key, fn), daemon=True)
        self._threads.append(thread)
        thread.start()

    def _run(self, key, fn):
        try:
            with self._lock:  # one thread waits for the warm-up; the others find it done
                if self.compile_wait is None:
                    self.compile_wait = self._warmup.wait()
            t0 = time.perf_counter()
            self._results[key] = ("ok", fn(self._recorders[key]))
            self.times[key] = time.perf_counter() - t0
        except BaseException as exc:  # re-raised in the main thread by collect()
            self._results[key] = ("error", exc)

    def collect(self, progress, message, compile_label="compiling the simulator (numba, first run only)"):
        """Wait for every submitted simulation; ``{key: result}`` in submission order.

        ``progress`` (a :class:`lmihinf.sim.Progress`) shows the compile wait, then each
        simulation's progress, ended by ``message(result)``.
        """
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
        for thread in self._threads:
            thread.join()
        return out
