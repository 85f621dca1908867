"""``lmihinf synth``: design a controller for a plant read from a file (the CLI's second command)."""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from pathlib import Path

from . import _stats
from ._errors import DimensionError, LmihinfError
from .study.design import discrete_poles_table as _discrete_poles_table
from .study.design import poles_table as _poles_table
from .study.design import result_summary as _result_dict
from .study.report import write_json as _write_json

__all__ = ["run_synth", "PROGRESS_DELAY"]

#: Seconds a design runs before ``lmihinf synth`` draws its progress line (the phase the
#: design is in and the time so far): the textbook plants take a fraction of a second and
#: print only their summary; an LMI design of 40 states takes minutes
#: (``benchmarks/results/lmi_vs_plain.json``, ``compleib.json``).
PROGRESS_DELAY = 2.0
_REDRAW = 0.5   # seconds between two redraws of the line


def _describe(what, info):
    """The progress line's detail for an announcement (:func:`lmihinf._stats.announce`)."""
    path = tuple(info.get("path", ()))
    names = path if path[-1:] == (what,) else path + ((what,) if what != "sdp" else ())
    text = " > ".join(n.replace("_", " ") for n in names)
    if what == "sdp":
        cones = ", ".join(str(c) for c in info.get("psd_cones", ()))
        text += f"{': ' if text else ''}SDP of {info.get('variables')} unknowns (PSD blocks {cones})"
    return text


@contextmanager
def _progress_line(progress, label):
    """While the body (a design) runs, redraw ``label: phase, time`` on ``progress`` every
    half second from :data:`PROGRESS_DELAY` s on, in a thread; the
    phase from the design's announcements (:func:`lmihinf._stats.observe`). A line drawn is
    ended with the design's time (and "stopped" when it raised, whose message follows);
    a design that ends sooner leaves no trace."""
    if progress is None or not progress.enabled:
        yield
        return
    state = dict(detail="starting", drawn=False)
    stop = threading.Event()
    t0 = time.perf_counter()

    def tick():
        if stop.wait(PROGRESS_DELAY):
            return
        progress.start(label, t0)
        state["drawn"] = True
        while True:
            progress.elapsed(state["detail"])
            if stop.wait(_REDRAW):
                return

    thread = threading.Thread(target=tick, daemon=True)
    with _stats.observe(lambda what, info: state.__setitem__("detail", _describe(what, info))):
        thread.start()
        ended = "stopped"
        try:
            yield
            ended = ""
        finally:
            stop.set()
            thread.join()
            if state["drawn"]:
                progress.done(ended)


def run_synth(plant_path, out_dir, *, nmeas=None, ncon=None, method="lmi", gamma=None, crosscheck=False,
              progress=None):
    """``lmihinf synth``: design a controller for a plant read from a file.

    Parameters
    ----------
    plant_path : path-like
        ``.npz``, ``.mat`` or ``.json`` (see :func:`lmihinf._io.read_plant`).
    out_dir : path-like
        Receives ``controller.npz`` (A, B, C, D, dt), ``report.json`` and ``report.md``.
    nmeas, ncon : int, optional
        Required for an (A, B, C, D) file.
    method : {"lmi", "riccati"}
    gamma : float, optional
        Suboptimal design at this gamma.
    crosscheck : bool
        Also run the other method (optimal) and report the gamma gap.
    progress : lmihinf._progress.Progress, optional
        Where a design that runs longer than :data:`PROGRESS_DELAY` shows its progress.

    Returns
    -------
    dict
        The report.

    Raises
    ------
    lmihinf._io.PlantFileError
        Unreadable file, missing arrays or wrong shapes.
    """
    import lmihinf

    from ._io import read_plant, write_controller

    if method not in ("lmi", "riccati"):
        raise DimensionError(f"method: expected 'lmi' or 'riccati', found {method!r}")
    t_all = time.perf_counter()
    P = read_plant(plant_path, nmeas=nmeas, ncon=ncon)
    out = Path(out_dir)
    t0 = time.perf_counter()
    what = f"designing ({method}, {P.nx} states)"
    with _progress_line(progress, what):
        res = lmihinf.hinfsyn(P, method=method, gamma=gamma)
    times = {f"synthesis_{method}": time.perf_counter() - t0}
    rep = dict(plant_file=str(plant_path), plant=dict(nx=P.nx, nw=P.nw, nu=P.nu, nz=P.nz, ny=P.ny, dt=P.dt),
               method=method, gamma_requested=gamma, design=_result_dict(res), gamma_opt=float(res.gamma_opt),
               gamma_achieved=float(res.gamma), verified=bool(res.verification.passed),
               closed_loop=_poles_table(res.closed_loop.A) if not P.dt else _discrete_poles_table(res.closed_loop.A, P.dt))
    if crosscheck:
        other = "riccati" if method == "lmi" else "lmi"
        t0 = time.perf_counter()
        try:
            with _progress_line(progress, f"crosscheck ({other}, {P.nx} states)"):
                r2 = lmihinf.hinfsyn(P, method=other)
            rep["crosscheck"] = dict(method=other, gamma_opt=float(r2.gamma_opt), gamma_achieved=float(r2.gamma),
                                     gap=abs(r2.gamma_opt - res.gamma_opt) / max(r2.gamma_opt, res.gamma_opt))
        except LmihinfError as exc:
            rep["crosscheck"] = dict(method=other, error=f"{type(exc).__name__}: {exc}")
        times[f"synthesis_{other}"] = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)  # only now: a failed design leaves no directory behind
    write_controller(out / "controller.npz", res.K)
    times["total"] = time.perf_counter() - t_all
    rep["times"] = times
    rep["summary"] = (f"{method}: gamma_opt = {res.gamma_opt:.10g}, achieved (verified) = {res.gamma:.10g}, "
                      f"controller order {res.K.nstates}; {res.verification.summary()}")
    cc = rep.get("crosscheck")
    if cc and "gap" in cc:
        rep["summary"] += f"\n{cc['method']}: gamma_opt = {cc['gamma_opt']:.10g}, relative gap {cc['gap']:.3e}"
    elif cc:
        rep["summary"] += f"\ncrosscheck FAILED: the {cc['method']} method gave no controller ({cc['error']})"
    _write_json(out / "report.json", rep)
    md = ["# lmihinf synth report", "", f"Plant `{plant_path}`: nx = {P.nx}, nw = {P.nw}, nu = {P.nu}, "
          f"nz = {P.nz}, ny = {P.ny}, dt = {P.dt:g}.", "", "```", rep["summary"], "```", "",
          f"Closed loop: stable = {rep['closed_loop']['stable']}, min damping = {rep['closed_loop']['min_damping']:.4g}.",
          "", "Times [s]: " + ", ".join(f"{k} {v:.3f}" for k, v in times.items()), ""]
    (out / "report.md").write_text("\n".join(md), encoding="utf-8")
    return rep
