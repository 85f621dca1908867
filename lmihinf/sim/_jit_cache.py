"""Where numba keeps the compiled simulator (a user cache directory, never the install), and how it compiles it.

numba's default (``cache=True``) writes the compiled code next to the source file, i.e.
into ``site-packages``, and falls back to a per-user directory only when that is not
writable; a read-only or shared install would then recompile in every fresh location.
:func:`configure` points numba's ``NUMBA_CACHE_DIR`` to

* ``$LMIHINF_CACHE_DIR/numba`` when ``LMIHINF_CACHE_DIR`` is set (the directory of the
  derived model code, :func:`lmihinf.models.cache_dir`), else
* ``~/.cache/lmihinf/numba`` (``$XDG_CACHE_HOME/lmihinf/numba`` when that is set; on
  Windows ``%LOCALAPPDATA%\\lmihinf\\numba``),

unless the user has set ``NUMBA_CACHE_DIR`` (then that is used, as numba documents).
numba reads the variable when it is imported and its cache locator reads
``numba.config.CACHE_DIR`` when a cached function is defined, so :func:`configure` sets
both and must run before :mod:`lmihinf.sim._compiled` is imported; the environment
variable is inherited by the warm-up process (:mod:`lmihinf.sim._warmup`). Within the
directory numba keys its files by the source path and content, so several installs share
it without clashing. :func:`configure` also installs the kernels compiled when the wheel
was built (:mod:`lmihinf.sim._seed`), so that an installed lmihinf does not compile at
its first simulation.

:func:`compiling` is the scope in which the simulator's kernels are compiled: without
LLVM's loop vectorizer. Its loops run over a few to a few dozen entries, and the
vectorized copy of each (with its run-time alias checks and remainder loop) more than
doubled the code LLVM optimized and compiled: paired cold compiles on the loaded machine
gave 7.7 s of LLVM time for ``integrate`` instead of 19.8 s, and the simulation was no
slower (``benchmarks/results/sim_speed.json``, ``compile``).
"""

from __future__ import annotations

import os
import sys
import threading
from contextlib import contextmanager
from pathlib import Path

from . import _seed

__all__ = ["cache_dir", "configure", "compiling"]


def cache_dir():
    """The directory of numba's cache for this library (not created here)."""
    env = os.environ.get("LMIHINF_CACHE_DIR")
    if env:
        return Path(env) / "numba"
    if sys.platform == "win32" and os.environ.get("LOCALAPPDATA"):
        return Path(os.environ["LOCALAPPDATA"]) / "lmihinf" / "numba"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "lmihinf" / "numba"


def configure():
    """Point numba's cache to :func:`cache_dir` unless ``NUMBA_CACHE_DIR`` is set; return it.

    Returns
    -------
    str
        The cache directory numba will use.
    """
    path = os.environ.get("NUMBA_CACHE_DIR")
    if not path:
        path = str(cache_dir())
        os.environ["NUMBA_CACHE_DIR"] = path
    numba = sys.modules.get("numba")
    if numba is not None and getattr(numba, "config", None) is not None:
        numba.config.CACHE_DIR = path  # numba imported before us: its config read the old environment
    _seed.install_seed(path)  # the kernels compiled with the wheel, if it has them
    return path


# the scope below switches a process-wide numba setting: one thread in it at a time (the
# job's simulations run in threads, lmihinf.study._sim_worker)
_COMPILING = threading.RLock()


@contextmanager
def compiling():
    """numba compiles without LLVM's loop vectorizer inside this scope (imports numba).

    numba reads ``config.LOOP_VECTORIZE`` whenever it builds an LLVM pass pipeline, so the
    switch holds for what is compiled inside the scope only; the compiled code and numba's
    cache do not record it (a cached kernel loads the same either way). Threads enter the
    scope one at a time.
    """
    from numba.core import config

    with _COMPILING:
        old = config.LOOP_VECTORIZE
        config.LOOP_VECTORIZE = False
        try:
            yield
        finally:
            config.LOOP_VECTORIZE = old
