"""The simulation's figures drawn on two cores: Fig. 6 in a worker process, the others here.

Why: the figures are drawn after the simulation, on the job's critical path, and
matplotlib's Agg rendering holds the GIL (two threads drew them no faster than one). A
worker process is started while the simulation runs, when the main thread only redraws
the progress line; it imports matplotlib and :mod:`lmihinf.plots` and draws a small
figure with mathtext (fonts and the mathtext parser) before it is needed. At the
figures phase Fig. 6 (``plot_modes``: two columns of axes, the slowest of the three) is
sent to it and the others are drawn here (the job's ``figures`` phase in
``benchmarks/results/quickstart.json``). A worker that is not ready yet (a short
simulation), cannot be started or fails costs nothing: that figure is drawn here. The
files are the same either way (the same functions on the same data).

The worker is a plain ``python -c`` child that reads one pickled request on its stdin and
answers on its stdout, not a ``multiprocessing`` (spawn) process: spawn re-runs the main
script of the parent in the child, which a user's script without a ``__main__`` guard
does not survive (the same reason as :mod:`lmihinf.sim._warmup`'s child).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import threading
from dataclasses import fields
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .. import plots

__all__ = ["FigureWorker", "serve"]

#: the plotting function sent to the worker (the others are drawn in this process)
REMOTE = "plot_modes"
_READY = b"ready\n"
# the child imports the lmihinf of its parent (not a checkout in its working directory)
_PROGRAM = ("import sys; sys.path.insert(0, {root!r}); "
            "from lmihinf.study._figure_worker import serve; sys.exit(serve())")


def serve():
    """The worker's program: warm up, say so, draw the one requested figure, answer."""
    # the imports, the fonts and the glyphs of the real figure's labels: the figure itself
    # drawn once on stand-in data (the first figure of a process costs several times the next)
    t = np.linspace(0.0, 2.0, 201)
    stand_in = SimpleNamespace(t=t, q=np.outer(np.sin(t), np.ones(4)))
    plots.plot_modes(stand_in, t_zoom=1.0).canvas.draw()
    out = sys.stdout.buffer
    out.write(_READY)
    out.flush()
    try:
        request = pickle.load(sys.stdin.buffer)
    except EOFError:   # the parent drew everything itself
        return 0
    try:
        answer = ("ok", plots.draw_figure(*request))
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which draws it itself
        answer = ("error", f"{type(exc).__name__}: {exc}")
    pickle.dump(answer, out)
    out.flush()
    return 0


class FigureWorker:
    """One worker process for one figure of :func:`lmihinf.plots.simulation_figures`.

    ``FigureWorker()`` starts it (it warms up in the background); :meth:`save` draws the
    figures; :meth:`close` ends it. ``used`` says whether the worker drew a figure,
    ``error`` why it did not when it failed.
    """

    def __init__(self):
        self.proc, self.used, self.error = None, False, None
        self._ready = threading.Event()
        if (os.cpu_count() or 1) < 2:
            return
        root = str(Path(__file__).resolve().parents[2])
        try:
            self.proc = subprocess.Popen([sys.executable, "-c", _PROGRAM.format(root=root)],
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        except OSError as exc:
            self.error = f"could not start the figure worker: {exc}"
            return
        threading.Thread(target=self._wait_ready, daemon=True).start()

    def _wait_ready(self):
        if self.proc.stdout.readline() == _READY:
            self._ready.set()

    def save(self, out_dir, sim, t_zoom=None):
        """The simulation figures of ``sim`` in ``out_dir``; their file names, in the order of
        :func:`lmihinf.plots.simulation_figures`."""
        jobs = plots.simulation_figures(t_zoom)
        remote = next((i for i, job in enumerate(jobs) if job[1] == REMOTE), None) if self._ready.is_set() else None
        if remote is not None:
            name, function, kw = jobs[remote]
            try:
                # the arrays only: unpickling the result's class would import lmihinf.sim in the
                # worker first, while this process waits on the pipe (0.23 s measured)
                data = SimpleNamespace(**{f.name: getattr(sim, f.name) for f in fields(sim)})
                pickle.dump((str(out_dir), name, function, data, kw), self.proc.stdin, pickle.HIGHEST_PROTOCOL)
                self.proc.stdin.close()
            except (OSError, TypeError, pickle.PicklingError) as exc:
                self.error, remote = f"could not send the figure to the worker: {exc}", None
        names = [None if i == remote else plots.draw_figure(out_dir, name, function, sim, kw)
                 for i, (name, function, kw) in enumerate(jobs)]
        if remote is not None:
            name, function, kw = jobs[remote]
            names[remote] = self._answer() or plots.draw_figure(out_dir, name, function, sim, kw)
        return names

    def _answer(self):
        """The worker's file name, or None (``error`` says why) when it failed."""
        try:
            status, value = pickle.load(self.proc.stdout)
        except (OSError, EOFError, pickle.UnpicklingError) as exc:
            self.error = f"the figure worker gave no answer: {exc!r}"
            return None
        if status != "ok":
            self.error = value
            return None
        self.used = True
        return value

    def close(self):
        """End the worker (at once: a warm-up that has not finished is not waited for)."""
        if self.proc is None:
            return
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout):
            try:
                stream.close()
            except OSError:
                pass
        self.proc = None
