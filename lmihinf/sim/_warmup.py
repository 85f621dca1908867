"""Compile the simulator's kernels in a background process, into numba's disk cache.

The first run after an install would otherwise spend its first seconds compiling
(``benchmarks/results/sim_speed.json``, ``compile_time``) before the simulation starts.
The main job starts :class:`Warmup` before its designs; the child process compiles
:mod:`lmihinf.sim._compiled` (:func:`lmihinf.sim._compiled_setup.compile_kernels`) on
the other core and writes the code to the cache of :mod:`lmihinf.sim._jit_cache`; the
simulation then loads it in a fraction of a second. The kernels' types do not depend on
the robot, so the child compiles with a stand-in chain and neither derives nor loads a
model, and it does not run the package's ``__init__`` modules either:
they import scipy and the whole library, a second or more before the compilation could
start (``python -X importtime``; the program is :func:`lmihinf.sim._seed.child_command`). With a
warm cache, or the kernels compiled with the wheel (:mod:`lmihinf.sim._seed`), the child
only loads them and exits. A child that fails costs nothing but its time: the simulation
compiles in the main process then (with a progress line).

The child runs :func:`main` (``python -m lmihinf.sim._warmup`` does the same by hand).
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path

from . import _jit_cache, _seed

__all__ = ["Warmup"]

class Warmup:
    """A background process compiling the simulator's kernels into numba's disk cache."""

    def __init__(self):
        self._t0 = time.perf_counter()
        self.proc = None
        self.reason = None
        if importlib.util.find_spec("numba") is None:
            self.reason = "numba is not importable"
            return
        env = dict(os.environ, NUMBA_CACHE_DIR=_jit_cache.configure())
        # the child must import this very lmihinf: numba keys its cache by the source
        # file's path, and ``python -m`` would prefer a checkout in the current directory
        # (README command 1 runs in the clone, the console script uses site-packages)
        try:
            self.proc = subprocess.Popen(_seed.child_command(Path(__file__).resolve().parent), env=env,
                                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        except OSError as exc:
            self.reason = f"could not start the warm-up process: {exc}"

    def wait(self, progress=None, label="compiling the simulator (numba, first run only)"):
        """Wait for the child; returns a dict ``status`` ('ok', 'failed', 'skipped'), ``seconds``.

        ``seconds`` is the wait of the caller (0 when the child was done already);
        ``progress`` (a :class:`Progress`) shows the elapsed time while it waits.
        """
        if self.proc is None:
            return dict(status="skipped", seconds=0.0, reason=self.reason)
        t0 = time.perf_counter()
        shown = False
        while self.proc.poll() is None:
            if progress is not None and time.perf_counter() - t0 > 0.5:
                if not shown:
                    progress.start(label)
                    shown = True
                progress.elapsed()
            time.sleep(0.1)
        err = self.proc.stderr.read().decode(errors="replace").strip() if self.proc.stderr else ""
        self.proc.stderr.close()
        ok = self.proc.returncode == 0
        if shown:
            progress.done("" if ok else "failed; compiling in this process")
        out = dict(status="ok" if ok else "failed", seconds=time.perf_counter() - t0,
                   total=time.perf_counter() - self._t0)
        if not ok:
            out["reason"] = err.splitlines()[-1] if err else f"exit code {self.proc.returncode}"
        return out


def main():
    from ._compiled_setup import compile_kernels

    seconds = compile_kernels()
    print(f"{seconds:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
