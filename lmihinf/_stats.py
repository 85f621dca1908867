"""The one ``stats`` schema of every synthesis method (``HinfResult.stats``).

Core keys, filled the same way by the LMI and the Riccati method and read by the job and
the benchmarks without adapters:

``method`` : str
    ``"lmi"`` or ``"riccati"``.
``status`` : str
    ``"verified"`` when a controller passed its independent verification (the only
    status a returned result carries; failures raise).
``times`` : dict of str -> float
    Seconds per phase (``prepare``/``assumptions``, ``gamma_opt``/``gamma_search``,
    ``controller``, ``verify``, ...) and ``total``, the wall time of the call.
``solves`` : list of dict
    One record per numerical solve: ``phase`` (str), ``status`` (str) and whatever the
    method adds (``iterations``, ``seconds``, ``gamma``, ...).

Methods may add their own keys next to these (documented in their ``synthesize``).

Progress: every phase timed here (:func:`timed`, :func:`phase`) and every SDP solve
(``lmihinf.lmi._solve``) is announced to the callback installed by :func:`observe`, if
any (``lmihinf synth`` draws its progress line from them): ``callback(what, info)`` with
``what`` the phase name (or ``"sdp"``) and ``info`` a dict: ``path``, the names of the
phases it is in, outermost first (the LMI method's gamma_opt phase runs the Riccati
method's phases inside it), and for an SDP its ``variables`` and ``psd_cones``. Without an
observer an announcement costs one context-variable lookup.
"""

from __future__ import annotations

import contextvars
import time
from contextlib import contextmanager

__all__ = ["new_stats", "phase", "timed", "record_solve", "finish", "observe", "announce", "CORE_KEYS"]

_observer = contextvars.ContextVar("lmihinf_progress_observer", default=None)
_path = contextvars.ContextVar("lmihinf_phase_path", default=())

CORE_KEYS = ("method", "status", "times", "solves")


def new_stats(method):
    """A fresh stats dict of ``method`` (status ``"running"`` until :func:`finish`)."""
    return dict(method=str(method), status="running", times={}, solves=[], _t0=time.perf_counter())


@contextmanager
def observe(callback):
    """Within the ``with`` body, call ``callback(what, info)`` at every announcement
    (:func:`announce`) made in this thread (or context); nested observers replace the
    outer one until they exit."""
    token = _observer.set(callback)
    try:
        yield callback
    finally:
        _observer.reset(token)


def announce(what, **info):
    """Tell the observer (if any) that ``what`` starts, with ``info``."""
    callback = _observer.get()
    if callback is not None:
        callback(str(what), dict(info, path=_path.get()))


@contextmanager
def timed(times, name):
    """Announce phase ``name`` and add the wall time of the ``with`` body to ``times[name]``."""
    token = _path.set(_path.get() + (str(name),))
    t0 = time.perf_counter()
    try:
        announce(name)
        yield
    finally:
        times[name] = times.get(name, 0.0) + time.perf_counter() - t0
        _path.reset(token)


def phase(stats, name):
    """:func:`timed` into ``stats["times"]``."""
    return timed(stats["times"], name)


def record_solve(stats, phase_name, status, **fields):
    """Append one solve record ``dict(phase=..., status=..., **fields)``; return it."""
    rec = dict(phase=str(phase_name), status=str(status), **fields)
    stats["solves"].append(rec)
    return rec


def finish(stats, status="verified"):
    """Set the final status and ``times["total"]``; return ``stats``."""
    t0 = stats.pop("_t0", None)
    if t0 is not None:
        stats["times"]["total"] = time.perf_counter() - t0
    stats["status"] = status
    return stats
