r"""Stage 3 of the LMI pipeline: the controller at ``gamma_design``, one construction per attempt.

How it is built is an :class:`lmihinf.lmi._policy.Attempt`:

* ``explicit`` (continuous time, the first attempt): the most interior (R, S) of the
  elimination LMIs at ``gamma_design`` (:func:`lmihinf.lmi._elimination.solve_center`)
  and the explicit formulas of :mod:`lmihinf.lmi._explicit` -- one SDP of the
  elimination's size, no controller SDP;
* ``cov``: the Scherer-Gahinet-Chilali (1997) change-of-variables LMI
  (:mod:`lmihinf.lmi._change_of_variables`) solved for its most interior point, on the
  plant scaled as the elimination solve whose certificates normalize it
  (:class:`lmihinf.lmi._gamma_opt.GammaOpt`), its unknowns normalized by R, S and bounded
  (``trace(Xt + Yt) <= rho``, controller variables ``<= CONTROLLER_BOUND rho``, which
  bounds ``||D_K||`` and the controller's scale, the role of MATLAB's LimitGain);
* ``riccati`` (regular plants): the Glover-Doyle central controller at the same level.

The first two end in the balanced-SVD reconstruction (:mod:`lmihinf.lmi._reconstruct`)
and the loop shift of ``D22``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import control
import numpy as np

from .._errors import NumericalWarning
from . import _tuning
from ._change_of_variables import cov_lmis, solve_change_of_variables
from ._elimination import scaled_optimum, solve_center
from ._explicit import explicit_variables
from ._linalg import min_eig
from ._reconstruct import IllPosedLoopError, loop_shift, reconstruct
from ._regularized import design as regularized_design
from ._scaling import Scaling

__all__ = ["ControllerFailure", "Controller", "design_controller", "explicit_controller", "riccati_controller"]


class ControllerFailure(Exception):
    """An attempt gave no controller: ``kind`` is a :data:`lmihinf.lmi._policy.FAILURES` entry."""

    def __init__(self, kind, message, status=None):
        super().__init__(message)
        self.kind = kind
        self.status = status


@dataclass(frozen=True)
class Controller:
    """A reconstructed controller and what certifies it.

    Attributes
    ----------
    K : control.StateSpace
        For the user's plant (D22 loop-shifted), ``u = K y``.
    X, Y : (n, n) ndarray
        The change-of-variables solution, in the user's coordinates.
    margins : dict
        Smallest eigenvalue margins of the solved LMI, ``cov_t`` (the margin reached) and
        ``cond_I_minus_XY``; for the Riccati construction its design margins.
    source : {"explicit", "change_of_variables", "riccati_central"}
    """

    K: object
    X: np.ndarray
    Y: np.ndarray
    margins: dict
    source: str = "change_of_variables"


def _weights(R, S):
    """Cholesky factors of R, S (eigenvalues clipped to WEIGHT_FLOOR of the largest)."""
    out = []
    for M in (R, S):
        w, V = np.linalg.eigh(0.5 * (M + M.T))
        if w.size:
            w = np.clip(w, _tuning.WEIGHT_FLOOR * max(w[-1], np.finfo(float).tiny), None)
            out.append(np.linalg.cholesky((V * w) @ V.T))
        else:
            out.append(V)
    return tuple(out)


def design_controller(prep, gopt, gamma_design, attempt, settings, stats):
    """Stage 3: the controller at ``gamma_design`` posed as ``attempt``, or ControllerFailure."""
    sc, bs = gopt.scaling, gopt.blocks
    n = bs["A"].shape[0]
    weights = _weights(gopt.Rw, gopt.Sw) if attempt.weights else None
    rho = _tuning.TRACE_BOUND * max(2 * n, 1)
    vals, info, cov_margins = solve_change_of_variables(
        bs, prep.dt, gamma_design * sc.gamma_factor, settings, rho, _tuning.CONTROLLER_BOUND * rho,
        attempt.strictly_proper, weights)
    stats["solves"].append(dict(phase="controller", status=info.status, iterations=info.iterations,
                                build=info.build_time, solve=info.solve_time, gamma=gamma_design,
                                weights=attempt.weights, strictly_proper=attempt.strictly_proper,
                                margin=None if vals is None else vals["t"]))
    # the iterate is a construction aid, not a certificate (the controller is verified
    # independently): it is taken when its LMIs hold strictly in floating point, whatever
    # Clarabel's status (an 'optimal_inaccurate' point with margin 1e-3 is as good as any)
    strict = vals is not None and min(cov_margins.values()) > 0
    if not strict:
        raise ControllerFailure("solver", f"the change-of-variables LMI at gamma={gamma_design:.10g} gave "
                                f"status {info.status!r}" + ("" if vals is None else f", margin {vals['t']:.3e} (in floating "
                                f"point {min(cov_margins.values()):.3e})"),
                                info.status)
    try:
        Ak, Bk, Ck, Dk, cond = reconstruct(bs, vals["X"], vals["Y"], vals["Ahat"], vals["Bhat"],
                                           vals["Chat"], vals["Dhat"])
    except Exception as exc:  # I - X Y singular: a boundary point
        raise ControllerFailure("solver", str(exc)) from exc
    Ak, Bk, Ck, Dk = sc.controller_back(Ak, Bk, Ck, Dk)
    try:
        Ak, Bk, Ck, Dk = loop_shift(prep.P.D22, Ak, Bk, Ck, Dk, settings.rank_rtol)
    except IllPosedLoopError as exc:
        raise ControllerFailure("ill_posed", str(exc)) from exc
    margins = dict(cov_margins, cov_t=vals["t"], cond_I_minus_XY=cond)
    return Controller(K=control.ss(Ak, Bk, Ck, Dk, prep.dt), X=sc.certificate_back(vals["X"], "S"),
                      Y=sc.certificate_back(vals["Y"], "R"), margins=margins)


def riccati_controller(prep, gopt, gamma_design, attempt, settings, stats):
    """The Glover-Doyle central controller at ``gamma_design`` (regular plants; singular
    ones: of the largest regularization whose optimum is below it,
    :func:`lmihinf.lmi._regularized.design`), or ControllerFailure: the policy's
    alternative to a failed change of variables.

    ``X``, ``Y`` of the result are the Riccati solutions ``X_inf``, ``Y_inf`` (not the
    change-of-variables matrices); the controller is verified by the driver like any.
    """
    from .. import riccati  # the Riccati method is independent of this package
    from .._errors import LmihinfError

    if not prep.regular:   # singular: the regularized plant's central controller
        try:
            K, eps = regularized_design(gopt.regularized, gamma_design)
        except LmihinfError as exc:
            stats["solves"].append(dict(phase="controller", source="riccati_regularized",
                                        status=type(exc).__name__, gamma=gamma_design))
            raise ControllerFailure("solver", f"the regularized Riccati controller at gamma={gamma_design:.10g}: "
                                    f"{exc}") from exc
        stats["solves"].append(dict(phase="controller", source="riccati_regularized", status="optimal",
                                    gamma=gamma_design, eps=eps))
        return Controller(K=K, X=None, Y=None, margins={}, source="riccati_regularized")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NumericalWarning)
            r = riccati.synthesize(prep.P, gamma=gamma_design, settings=settings)
    except LmihinfError as exc:
        stats["solves"].append(dict(phase="controller", source="riccati", status=type(exc).__name__,
                                    gamma=gamma_design))
        raise ControllerFailure("solver", f"the Riccati central controller at gamma={gamma_design:.10g}: "
                                f"{exc}") from exc
    stats["solves"].append(dict(phase="controller", source="riccati", status="optimal", gamma=gamma_design))
    return Controller(K=r.K, X=r.certificate.get("X"), Y=r.certificate.get("Y"),
                      margins=dict(r.stats.get("design_margins") or {}), source="riccati_central")


def _balancing(R, S):
    """``T`` with ``T^{-1} R T^{-T} = T^T S T`` diagonal (the certificates balanced,
    eigenvalues floored at WEIGHT_FLOOR as in :func:`_weights`)."""
    Lr, Ls = _weights(R, S)
    _, sig, Vt = np.linalg.svd(Ls.T @ Lr)
    return Lr @ Vt.T / np.sqrt(sig)[None, :]


def _center(b, dt, gopt, gamma_design, settings, rec, keep):
    """:func:`lmihinf.lmi._elimination.solve_center` at ``gamma_design`` (both
    certificates, or the one ``keep`` does not fix); the solve recorded in ``rec``."""
    cap = max(gamma_design - gopt.gamma_opt, settings.lmi_backoff * gamma_design)
    # a construction aid: MARGIN_EPS and the sparse null-space bases (a development
    # comparison on 12 plants, not kept as a result file: the same strict margins as at
    # lmi_eps with fewer iterations; the time is in benchmarks/results/lmi_vs_plain.json)
    R, S, cm, info = solve_center(b, dt, gamma_design, cap, settings.replace(lmi_eps=_tuning.MARGIN_EPS),
                                  sparse=True, keep=keep)
    rec.update(status=info.status, iterations=info.iterations, build=info.build_time, solve=info.solve_time,
               margin=None if cm is None else min(cm.values()))
    if keep is not None:
        rec["recentered"] = "S" if keep[0] == "R" else "R"
    return R, S, cm


def explicit_controller(prep, gopt, gamma_design, attempt, settings, stats):
    """Stage 3 without a controller SDP (continuous time): a strictly feasible (R, S) at
    ``gamma_design`` in the state coordinates that balance gamma_opt's certificates, then
    the explicit formulas of :mod:`lmihinf.lmi._explicit` and the reconstruction;
    ControllerFailure otherwise.

    The (R, S): with ``attempt.center`` False the gamma-optimal certificates scaled to
    the design level (:func:`lmihinf.lmi._elimination.scaled_optimum`, no SDP), and when
    only one of them is not strictly feasible there, that one centered with the other
    fixed (a half-size SDP); else the most interior point
    (:func:`lmihinf.lmi._elimination.solve_center`). The
    coordinates: in a development comparison on 16 of the plants of
    benchmarks/lmi_vs_plain.py (not kept as a result file), the center was strictly
    feasible far more often in these coordinates than in the user's or the initially
    scaled ones; the policy retries in the user's coordinates.
    """
    n, nu, ny = prep.b0["A"].shape[0], prep.b0["B2"].shape[1], prep.b0["C2"].shape[0]
    sc = Scaling(T=_balancing(gopt.R, gopt.S) if attempt.weights else np.eye(n), du=np.ones(nu), dy=np.ones(ny),
                 cw=1.0, cz=1.0, alpha=1.0)  # a state transformation only: K is unchanged by it
    b = sc.apply(prep.b0)
    if not attempt.center:
        if not gamma_design > gopt.gamma_sdp:
            raise ControllerFailure("solver", f"gamma_design {gamma_design:.10g} is not above the SDP's level "
                                    f"{gopt.gamma_sdp:.10g}: its certificates do not scale to it")
        R, S, cm = scaled_optimum(b, prep.dt, sc.certificate_to(gopt.R, "R"), sc.certificate_to(gopt.S, "S"),
                                  gopt.gamma_sdp, gamma_design, settings)
        rec = dict(phase="controller", source="explicit", center=False, weights=attempt.weights, status="optimal",
                   iterations=0, build=0.0, solve=0.0, gamma=gamma_design, margin=min(cm.values()))
        what = "the scaled gamma-optimal certificates"
        bad = [k for k in ("R", "S") if not cm[f"center_{k}"] > 0]
        if len(bad) == 1 and prep.regular:
            # One scaled certificate strictly feasible, the other not (the solver's
            # inaccuracy on its LMI): center only the other -- the half-size SDP of
            # solve_center(keep=...) -- rather than both in the next attempt. Regular
            # plants only: on singular ones the verified norm is the reported optimum,
            # and the full center gave the better controller (COMPleib TF1: 0.2464919
            # against 0.2465266, benchmarks/results/lmi_vs_plain.json before and after).
            keep = ("S", S) if bad == ["R"] else ("R", R)
            R, S, cm = _center(b, prep.dt, gopt, gamma_design, settings, rec, keep)
            what = f"the scaled gamma-optimal {keep[0]} with the center of {bad[0]}"
    else:
        rec = dict(phase="controller", source="explicit", center=True, weights=attempt.weights, gamma=gamma_design)
        R, S, cm = _center(b, prep.dt, gopt, gamma_design, settings, rec, None)
        what = "the center of the elimination LMIs"
    stats["solves"].append(rec)
    if cm is None:
        raise ControllerFailure("solver", f"{what} at gamma={gamma_design:.10g}: no iterate (status "
                                f"{rec['status']!r})", rec["status"])
    if not min(cm.values()) > 0:
        raise ControllerFailure("solver", f"{what} at gamma={gamma_design:.10g} are not strictly feasible "
                                f"(margin {min(cm.values()):.3e})", rec["status"])
    v = explicit_variables(b, R, S, gamma_design)
    if v is None:
        raise ControllerFailure("solver", f"the explicit formulas found no gain at gamma={gamma_design:.10g}")
    main, coupling = cov_lmis(b, 0.0, gamma_design, S, R, *v, np.block, np.eye, np.zeros)
    margins = dict(cm, cov_main=min_eig(-main), cov_coupling=min_eig(coupling))
    rec["cov_margin"] = margins["cov_main"]
    if not margins["cov_main"] > 0:
        raise ControllerFailure("solver", f"the explicit controller variables at gamma={gamma_design:.10g} leave "
                                f"the change-of-variables LMI at margin {margins['cov_main']:.3e}")
    try:
        Ak, Bk, Ck, Dk, cond = reconstruct(b, S, R, *v)
        Ak, Bk, Ck, Dk = loop_shift(prep.P.D22, Ak, Bk, Ck, Dk, settings.rank_rtol)
    except IllPosedLoopError as exc:
        raise ControllerFailure("ill_posed", str(exc)) from exc
    except Exception as exc:  # I - X Y singular
        raise ControllerFailure("solver", str(exc)) from exc
    return Controller(K=control.ss(Ak, Bk, Ck, Dk, prep.dt), X=sc.certificate_back(S, "S"),
                      Y=sc.certificate_back(R, "R"), margins=dict(margins, cond_I_minus_XY=cond), source="explicit")
