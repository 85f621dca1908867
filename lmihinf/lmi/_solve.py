"""The one place that calls ``cvxpy.Problem.solve`` and interprets Clarabel's status.

Only status ``optimal`` (Clarabel ``Solved``) is accepted as a certificate. Everything
else -- ``optimal_inaccurate`` (``AlmostSolved``), infeasibility, an iteration or time
limit (cvxpy ``user_limit``), a numerical error -- is returned to the caller as a
:class:`SolveInfo` with ``ok = False`` so that it can rescale and retry, or raise
:class:`lmihinf.SolverError` carrying the status.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import cvxpy as cp

from .. import _stats

__all__ = ["SolveInfo", "solve", "clarabel_options"]

INFEASIBLE_STATUSES = ("infeasible", "infeasible_inaccurate")


@dataclass(frozen=True)
class SolveInfo:
    """What one SDP solve did.

    Attributes
    ----------
    status : str
        cvxpy's status string (``"optimal"``, ``"optimal_inaccurate"``, ``"infeasible"``,
        ``"user_limit"``, ``"solver_error"``, ...).
    iterations : int
        Clarabel's interior-point iterations (0 if it failed before iterating).
    build_time : float
        Seconds spent building the cvxpy problem and compiling it to Clarabel's form.
    solve_time : float
        Seconds inside Clarabel.
    size : dict
        Number of scalar variables and the PSD cone sizes.
    """

    status: str
    iterations: int
    build_time: float
    solve_time: float
    size: dict

    @property
    def ok(self):
        """True only for status ``optimal``."""
        return self.status == "optimal"

    @property
    def infeasible(self):
        return self.status in INFEASIBLE_STATUSES


def clarabel_options(settings, chordal=True):
    """Clarabel settings from :class:`lmihinf.Settings`: tight tolerances, bounded work.

    ``tol_gap_abs`` equals ``tol_gap_rel`` because the LMI data are scaled to unit size
    before the problem is built (see :mod:`lmihinf.lmi._scaling`), so absolute and
    relative gaps are of the same order.
    """
    eps = float(settings.lmi_eps)
    return dict(tol_gap_rel=eps, tol_gap_abs=eps, tol_feas=eps, tol_ktratio=eps,
                max_iter=int(settings.lmi_max_iter), time_limit=float(settings.lmi_time_limit),
                # Chordal decomposition on (Clarabel's default): the LMIs of wide plants
                # are sparse outside their state block (measured on the paper's plant,
                # nw = nz = 16: the elimination SDP 0.74 s with it, 10 s without, same
                # iterations). Clarabel 0.11's decomposition panics on some LMIs (index
                # out of bounds): :func:`solve` then retries without it.
                chordal_decomposition_enable=bool(chordal),
                # without the decomposition the KKT system is dense: faer's supernodal
                # factorization (measured: the multi-objective SDPs of lmi/_mixed.py lose
                # two to three digits of their optimum with the decomposition, see
                # tests/test_mixed.py)
                **({} if chordal else dict(direct_solve_method="faer")),
                # keep Clarabel's last iterate on InsufficientProgress (status becomes
                # optimal_inaccurate): it is never accepted as a certificate, only used to
                # re-scale the next solve
                accept_unknown=True)


def solve(problem, settings, build_time=0.0, defaults=False, chordal=True):
    """Solve ``problem`` with Clarabel under the settings' tolerances and limits.

    Parameters
    ----------
    problem : cvxpy.Problem
    settings : lmihinf.Settings
    build_time : float
        Seconds already spent building the expressions (added to the compile time).
    defaults : bool
        Clarabel's own default tolerances and options (the plain formulation), only the
        iteration and time limits from ``settings``.
    chordal : bool
        Clarabel's chordal decomposition (fast on the sparse elimination LMIs of wide
        plants; off for the multi-objective LMIs, whose accuracy it costs).

    Returns
    -------
    SolveInfo
        Never raises for a solver failure: the status says what happened.
    """
    size = dict(variables=int(sum(v.size for v in problem.variables())),
                psd_cones=[int(c.shape[0]) for c in problem.constraints
                           if isinstance(c, cp.constraints.PSD)])
    _stats.announce("sdp", **size)
    opts = dict(max_iter=int(settings.lmi_max_iter), time_limit=float(settings.lmi_time_limit)) \
        if defaults else clarabel_options(settings, chordal)
    info = _solve_once(problem, settings, build_time, size, opts)
    if info.status == "solver_error" and not _has_solution(problem):
        # a panic or NumericalError of the chordal decomposition: without it
        retry = _solve_once(problem, settings, 0.0, size, dict(opts, chordal_decomposition_enable=False))
        info = SolveInfo(retry.status, info.iterations + retry.iterations, info.build_time + retry.build_time,
                         info.solve_time + retry.solve_time, size)
    if defaults:
        return info
    if info.status == "solver_error" and not _has_solution(problem):
        # Clarabel stopped with NumericalError and no iterate. Re-solve once at 1e3 times
        # looser tolerances only to obtain an iterate the caller can re-scale from; its
        # status is demoted, so it is never taken as a certificate at lmi_eps.
        loose = settings.replace(lmi_eps=min(1e3 * settings.lmi_eps, 1e-4))
        retry = _solve_once(problem, settings, 0.0, size, clarabel_options(loose, chordal=False))
        status = "optimal_inaccurate" if retry.status == "optimal" else retry.status
        info = SolveInfo(status, info.iterations + retry.iterations,
                         info.build_time + retry.build_time, info.solve_time + retry.solve_time, size)
    return info


def _has_solution(problem):
    return all(v.value is not None for v in problem.variables())


def _solve_once(problem, settings, build_time, size, options):
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        # cvxpy warns "Solution may be inaccurate" -- the status says it, and we act on it.
        warnings.simplefilter("ignore", UserWarning)
        try:
            # cvxpy's C++ canonicalization: the same problem data as its SCIPY backend
            # (compared entry by entry on the elimination and the mixed SDPs of the paper
            # plant), compiled about 5x faster (benchmarks/results/mixed.json, "build")
            problem.solve(solver=cp.CLARABEL, canon_backend="CPP", **options)
            status = problem.status
        except cp.error.SolverError:
            # Clarabel's NumericalError / InsufficientProgress without a usable iterate
            status = "solver_error"
        except BaseException as exc:  # a Rust panic (pyo3 PanicException is a BaseException)
            if type(exc).__name__ != "PanicException":
                raise
            status = "solver_error"
    total = time.perf_counter() - t0
    stats = problem.solver_stats
    solve_time = float(getattr(stats, "solve_time", None) or 0.0) if stats is not None else 0.0
    iters = int(getattr(stats, "num_iters", None) or 0) if stats is not None else 0
    return SolveInfo(str(status), iters, build_time + max(total - solve_time, 0.0), solve_time, size)
