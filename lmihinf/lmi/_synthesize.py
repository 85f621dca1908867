"""Output-feedback H-infinity synthesis by LMIs: the pipeline of named stages.

prepare (:mod:`._prepare`) -> gamma-optimal SDP (:mod:`._gamma_opt`) -> controller
(:mod:`._controller`, attempts chosen by the pure policy :mod:`._policy`) -> verify
(:func:`lmihinf._result.verify_controller`) -> result. The stats follow
:mod:`lmihinf._stats`.
"""

from __future__ import annotations

import functools
import warnings

from .. import _stats
from .._errors import DimensionError, InfeasibleError, NumericalWarning, SolverError, VerificationError
from .._result import HinfResult, verify_controller
from .._settings import DEFAULT_SETTINGS
from . import _policy, _tuning
from ._controller import ControllerFailure, design_controller, explicit_controller, riccati_controller
from ._discrete import via_bilinear_image
from ._gamma_opt import gamma_optimal
from ._prepare import prepare

__all__ = ["synthesize"]


def _design_level(gamma, gopt, attempt, prep, settings):
    """``gamma_design``: the requested gamma (at most ``_tuning.REQUEST_CAP`` times
    gamma_opt), or gamma_opt backed off (Notes 2)."""
    if gamma is not None:
        ref = max(gopt.gamma_opt, _tuning.ZERO_GAMMA * prep.unit)
        # no cap without a positive reference (gamma* = 0 on a plant whose w reaches
        # nothing: B1 = 0, unit 0 -- a cap of 0 made the design fail; review 2026-12-18)
        return float(min(gamma, _tuning.REQUEST_CAP * ref)) if ref > 0 else float(gamma)
    b = settings.lmi_backoff * _tuning.BACKOFF_FACTORS[attempt.level]
    # gamma* may be 0 (and is then not attained): an additive part, relative to the
    # data's unit level, only where gamma_opt is zero to the solver's accuracy
    # (measured on SB10FD's plant with nmeas = ncon = 3, gamma* ~ 0: the change of
    # variables has no margin below b * lmi_backoff in the scaled plant's units)
    tiny = gopt.gamma_opt <= _tuning.ZERO_GAMMA * prep.unit
    extra = b * settings.lmi_backoff / prep.scaling.gamma_factor if tiny else 0.0
    return (1.0 + b) * gopt.gamma_opt + extra


_BUILDERS = dict(explicit=explicit_controller, cov=design_controller, riccati=riccati_controller)


def _raise_no_gamma(stats):
    last = stats["solves"][-1]["status"] if stats["solves"] else "none"
    if last in ("infeasible", "infeasible_inaccurate"):
        raise InfeasibleError("the elimination LMIs (Gahinet-Apkarian 1994, (4.18)-(4.20)) are infeasible "
                              f"although (A, B2) is stabilizable and (C2, A) detectable (status {last!r})")
    raise SolverError(f"the gamma-optimal elimination SDP returned no solution; last status {last!r}",
                      status=last)


def synthesize(P, gamma=None, settings=DEFAULT_SETTINGS, **options):
    r"""H-infinity output-feedback synthesis by LMIs (continuous or discrete time).

    Parameters
    ----------
    P : GeneralizedPlant
        Continuous (``P.dt == 0``) or discrete (``P.dt > 0``); validated by
        :func:`lmihinf.hinfsyn`. No rank or imaginary-axis-zero assumption is needed.
        A discrete plant is designed on its bilinear image (Notes 4).
    gamma : float, optional
        None: optimal design, the controller is built at ``(1 + lmi_backoff) gamma_opt``.
        A number: a controller with ``||Tzw||_inf < gamma`` or :class:`InfeasibleError`.
    settings : Settings

    Returns
    -------
    HinfResult
        ``gamma`` (= ``gamma_upper``) the verified closed-loop norm of ``K``;
        ``gamma_lower`` a certified lower bound on gamma* from the SDP's dual (None when
        no dual point passed its check); ``gamma_opt`` the best estimate of gamma*, in
        ``[gamma_lower, gamma_upper]``; ``certificate`` holds ``R, S`` (elimination) and
        ``X, Y`` (change of variables), in the plant's coordinates; ``stats`` the common
        schema (:mod:`lmihinf._stats`) plus ``gamma_opt_sdp``, ``gamma_opt_source``,
        ``gamma_opt_status``, ``polish``.

    Raises
    ------
    InfeasibleError
        No stabilizing controller exists, or ``gamma`` is not above ``gamma_opt``.
    SolverError
        No elimination solve gave an iterate, or no controller LMI a strictly feasible point.
    VerificationError
        No controller passed the independent verification.

    Notes
    -----
    1. gamma_opt: the elimination SDP of Gahinet and Apkarian (1994), eqs. (4.18)-(4.20)
       (Thm. 5.3 for dt > 0), solved plain, and scaled when neither its dual bound nor the
       polish settles it; never above the plain value; polished on the Riccati boundary on
       regular plants (:mod:`lmihinf.lmi._gamma_opt`).
    2. The controller at ``gamma_design``: in continuous time the most interior (R, S) of
       (4.18)-(4.20) and the explicit formulas (:mod:`lmihinf.lmi._explicit`, after
       Gahinet 1996) -- one SDP of the elimination's size; otherwise, or on failure, the
       change of variables of Scherer, Gahinet and Chilali (1997), eqs. (29)-(32); on
       its failure the policy (:func:`lmihinf.lmi._policy.after`) takes, on regular plants, the Glover-Doyle
       central controller at the same ``gamma_design`` (``stats["controller_source"]``
       says which construction was returned), then drops the R/S normalization, then
       backs off by ``_tuning.BACKOFF_FACTORS`` times ``lmi_backoff``.
    3. Every controller is verified by :func:`lmihinf._result.verify_controller`.
    4. Discrete time: the pipeline runs on the continuous bilinear image of the plant and
       the controller is mapped back and verified on the discrete plant
       (:mod:`lmihinf.lmi._discrete`, ``stats["bilinear"]``); the discrete LMIs (Thm. 5.3)
       are solved only when there is no image (poles at both z = 1 and z = -1) or the
       image's design failed (a NumericalWarning says so).

    References
    ----------
    P. Gahinet and P. Apkarian, "A linear matrix inequality approach to H-infinity
    control", Int. J. Robust Nonlinear Control 4(4):421-448, 1994. doi:10.1002/rnc.4590040403

    C. Scherer, P. Gahinet and M. Chilali, "Multiobjective output-feedback control via
    LMI optimization", IEEE Trans. Automatic Control 42(7):896-911, 1997.
    doi:10.1109/9.599969
    """
    if options:
        raise DimensionError(f"options: method 'lmi' takes no options {sorted(options)} "
                             "(tolerances and limits are Settings fields)")
    notes = []
    if P.dt > 0:
        try:
            res = via_bilinear_image(P, gamma, settings, functools.partial(_pipeline, origin=P))
            if res is not None:
                return res
            notes.append("no bilinear image (poles at z = 1 and z = -1): the discrete LMIs were solved")
        except (SolverError, VerificationError) as exc:
            notes.append(f"the bilinear image's design failed ({type(exc).__name__}: {exc}); "
                         "the discrete LMIs were solved")
    return _pipeline(P, gamma, settings, notes)


def _pipeline(P, gamma, settings, notes=None, origin=None):
    """The stages for one plant, continuous or discrete (the LMIs of its own time domain);
    ``origin`` the discrete plant when P is its bilinear image."""
    notes = list(notes or ())
    stats = _stats.new_stats("lmi")
    with _stats.phase(stats, "prepare"):
        prep = prepare(P, settings, origin)
    with _stats.phase(stats, "gamma_opt"):
        gopt = gamma_optimal(prep, settings, stats)
    if gopt is None:
        _raise_no_gamma(stats)
    # the SDP's distance from the polished value is information, not a recovery: in the
    # stats only (the polished value is what is reported, and it is certified)
    stats["gamma_opt_notes"] = list(gopt.notes)
    if not gopt.certified:
        notes.append("gamma_opt is an estimate: no elimination solve ended 'optimal'")
    if gamma is not None and not gamma > gopt.gamma_opt:
        raise InfeasibleError(f"gamma={gamma:.10g} is not above the optimum gamma_opt={gopt.gamma_opt:.10g} "
                              "of the elimination LMIs: no controller achieves ||Tzw||_inf < gamma")
    queue, error = [_policy.first_attempt(prep.dt)], None
    # the Riccati alternative of the policy: the central controller, or on a singular plant
    # that of a regularized plant whose optimum the Riccati method found (._regularized)
    riccati_ok = prep.regular or bool(gopt.regularized)
    while queue:
        attempt = queue.pop(0)
        gamma_design = _design_level(gamma, gopt, attempt, prep, settings)
        try:
            with _stats.phase(stats, "controller"):
                build = _BUILDERS[attempt.source]
                ctrl = build(prep, gopt, gamma_design, attempt, settings, stats)
        except ControllerFailure as exc:
            error = SolverError(str(exc), status=exc.status)
            queue = list(_policy.after(attempt, exc.kind, gamma is not None, riccati_ok)) + queue
            if not _policy.is_shortcut(attempt):   # a shortcut's failure is no recovery
                notes.append(f"{exc} ({attempt})")
            continue
        with _stats.phase(stats, "verify"):
            CL, ver, _ = verify_controller(P, ctrl.K, gamma_design, settings, lmi_margins=ctrl.margins,
                                           notes=tuple(notes))
        if ver.passed:
            return _result(P, ctrl, CL, ver, gopt, gamma_design, notes, stats)
        error = VerificationError(f"the LMI controller failed verification: {ver.summary()}", ver)
        notes.append(f"verification failed at gamma_design {gamma_design:.10g}: {ver.summary()}")
        queue = list(_policy.after(attempt, "verification", gamma is not None, riccati_ok)) + queue
    raise error


def _result(P, ctrl, CL, ver, gopt, gamma_design, notes, stats):
    """Stage 5: the bracket, the stats, the warning for recoveries; the HinfResult."""
    upper = float(ver.hinf_norm)
    lower = gopt.gamma_lower
    if lower is not None and lower > upper:
        # a verified norm below a certified lower bound: one of the two is wrong
        raise VerificationError(f"the verified norm {upper:.10g} is below the certified lower bound "
                                f"{lower:.10g} of gamma*", ver)
    # a verified controller below the SDP's estimate (singular plants, where the SDP's
    # value is only accurate to its tolerance): the estimate is clipped to the bracket
    gamma_opt = min(gopt.gamma_opt, upper)
    stats["gamma_opt_clipped"] = bool(gamma_opt < gopt.gamma_opt)
    stats["backoff"] = gamma_design / gamma_opt - 1.0 if gamma_opt > 0 else float("nan")
    if len([s for s in stats["solves"] if s["phase"] == "controller"]) > 1 or notes:
        stats["recoveries"] = list(notes)
    if notes:
        warnings.warn("LMI synthesis recovered: " + "; ".join(notes), NumericalWarning, stacklevel=4)
    stats["controller_source"] = ctrl.source
    certificate = dict(R=gopt.R, S=gopt.S, X=ctrl.X, Y=ctrl.Y)
    return HinfResult(K=ctrl.K, gamma=upper, gamma_opt=float(gamma_opt), closed_loop=CL, method="lmi",
                      certificate=certificate, verification=ver, stats=_stats.finish(stats), plant=P,
                      gamma_design=float(gamma_design), gamma_lower=lower)
