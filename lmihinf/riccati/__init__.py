"""Riccati (Glover-Doyle) H-infinity synthesis, the independent second method of lmihinf.

Public: :func:`synthesize` (called by ``lmihinf.hinfsyn(P, method="riccati")``). This
package never imports :mod:`lmihinf.lmi`, so that :func:`lmihinf.crosscheck` compares two
independent computations.
"""

from __future__ import annotations

import time
import warnings

import control
import numpy as np

from .. import _stats
from .._balance import balance_exact
from .._errors import (AssumptionError, DimensionError, InfeasibleError, NumericalWarning,
                       VerificationError)
from .._result import HinfResult, verify_controller
from .._settings import DEFAULT_SETTINGS
from ..plant import GeneralizedPlant
from . import _bilinear
from ._assumptions import require_regular
from ._central import central_controller
from ._normalize import normalize
from ._ric import feasibility
from ._search import gamma_search

__all__ = ["synthesize", "optimum", "optimum_certificates"]

# the backoff is multiplied by these factors when a controller fails verification
_RECOVERY_FACTORS = (1.0, 10.0, 100.0)


def synthesize(P, gamma=None, settings=DEFAULT_SETTINGS, **options):
    r"""H-infinity synthesis by the Glover-Doyle Riccati formulas with a gamma-iteration.

    Parameters
    ----------
    P : GeneralizedPlant
        Continuous (``P.dt == 0``) or discrete (``P.dt > 0``) plant satisfying the standard
        assumptions: (A, B2) stabilizable, (C2, A) detectable, D12 of full column rank,
        D21 of full row rank, no invariant zeros of (A, B2, C1, D12) or (A, B1, C2, D21)
        on the imaginary axis (unit circle).
    gamma : float, optional
        None: optimal design; the controller is built at
        ``gamma_design = (1 + settings.riccati_backoff) * gamma_opt``. A number: the
        central controller at that gamma (``||Tzw||_inf < gamma``) or InfeasibleError.
    settings : Settings
        ``riccati_gamma_rtol`` (bracket width), ``riccati_gamma_atol`` (zero floor),
        ``riccati_backoff``, ``riccati_max_iter``, ``riccati_psd_rtol``, ``rank_rtol``,
        ``axis_rtol`` and the verification tolerances.
    **options
        None are accepted (an unknown option is a DimensionError naming it).

    Returns
    -------
    HinfResult
        ``gamma`` is the verified closed-loop norm, ``gamma_opt`` the upper end of the
        final bisection bracket (a feasible gamma within ``riccati_gamma_rtol`` of the
        infimum), ``certificate`` holds ``X`` = X_inf, ``Y`` = Y_inf at ``gamma_design`` in
        the user's state coordinates (for discrete plants: those of the bilinear image),
        ``stats`` the bracket, every evaluated gamma with the failed condition, and times.

    Raises
    ------
    AssumptionError
        A rank condition or an imaginary-axis (unit-circle) zero condition fails; the
        message names the matrix and points to ``method="lmi"``.
    InfeasibleError
        No stabilizing controller exists, or the requested ``gamma`` is below the optimum.
    SolverError
        The gamma-iteration exceeded ``riccati_max_iter``.
    VerificationError
        The controller failed verification at every recovery backoff.

    Notes
    -----
    Continuous time: normalize D12 -> [0; I], D21 -> [0, I] (Zhou-Doyle-Glover 1996,
    Sec. 17.2); at each gamma test (i) gamma above the Parrott bound of D11, (ii)-(iii)
    stabilizing X_inf, Y_inf >= 0 of the Hamiltonians H_inf, J_inf (ordered Schur forms),
    (iv) rho(X_inf Y_inf) < gamma^2 -- conditions (i)-(iv) of ZDG Theorem 17.1 (part a;
    Glover-Doyle 1988); the central controller is Q = 0 in part (b); D22 != 0 by the loop
    shift ``K = K0 (I + D22 K0)^{-1}`` (Safonov-Limebeer-Chiang 1989).

    Discrete time: the bilinear map ``z = (1 + s)/(1 - s)`` (composed with ``z -> -z``
    when the plant has poles at ``z = -1``) turns P into a continuous plant with the same
    H-infinity norm for every controller and the same stability; the continuous central
    controller is mapped back.

    Backoff: ``I - gamma^{-2} Y_inf X_inf``, whose inverse enters the controller, becomes
    singular as gamma -> gamma_opt, and the central controller's gain grows. Measured on 30
    seeded random plants (n = 2..12, a quarter discrete, half with D11 != 0): backoff 1e-5,
    1e-4, 1e-3, 1e-2 gave a controller verified at the first try on 20/27, 24/30, 27/30,
    30/30 plants with median ||[Ak, Bk; Ck, Dk]|| 2.2e5, 3.4e4, 1.2e4, 2.1e3. The default
    1e-3 costs 0.1 % of performance; a controller failing verification is rebuilt at 10x
    and 100x the backoff before VerificationError is raised.

    References
    ----------
    K. Glover, J. C. Doyle, "State-space formulae for all stabilizing controllers that
    satisfy an H-infinity-norm bound and relations to risk sensitivity", Systems & Control
    Letters 11 (1988) 167-172, doi:10.1016/0167-6911(88)90055-2; and Int. J. Control 47
    (1988), doi:10.1080/00207178808906169.
    K. Zhou, J. C. Doyle, K. Glover, Robust and Optimal Control, Prentice Hall, 1996,
    Ch. 17.
    M. G. Safonov, D. J. N. Limebeer, R. Y. Chiang, "Simplifying the H-infinity theory via
    loop-shifting, matrix-pencil and descriptor concepts", Int. J. Control 50 (1989)
    2467-2488, doi:10.1080/00207178908953472.
    """
    if options:
        raise DimensionError(f"options: the Riccati method takes no options, found {sorted(options)}")
    if not isinstance(P, GeneralizedPlant):
        raise DimensionError(f"P: expected a GeneralizedPlant, found {type(P).__name__}")
    if settings is None:
        settings = DEFAULT_SETTINGS
    t_start = time.perf_counter()
    times = {}
    N, bilinear, scale, Pc = _prepared(P, settings, times)
    if gamma is not None:
        from ..synthesis import check_gamma

        check_gamma(gamma, scale)

    given = None
    with _stats.timed(times, "gamma_search"):
        if gamma is not None:
            given = feasibility(N, float(gamma), settings)
        lo, best, evals = gamma_search(N, settings, scale=scale,
                                       hi=float(gamma) if given is not None and given.feasible else None,
                                       hi_result=given if given is not None and given.feasible else None)
    gamma_opt = best.gamma
    if given is not None and not given.feasible:
        raise InfeasibleError(
            f"gamma = {gamma:.10g} is not achievable ({given.reason}); the optimum is "
            f"gamma_opt = {gamma_opt:.10g} (Riccati gamma-iteration)")
    atol = settings.riccati_gamma_atol * scale

    ctx = dict(P=P, N=N, bilinear=bilinear, lo=lo, evals=evals, times=times, notes=[], t_start=t_start,
               gamma_opt=gamma_opt, last_ver=None, last_exc=None)
    for factor in (_RECOVERY_FACTORS[:1] if given is not None else _RECOVERY_FACTORS):
        backoff = settings.riccati_backoff * factor
        # gamma_opt = 0 (within atol): back off relative to the plant's scale instead
        g_design = float(gamma) if given is not None else \
            ((1.0 + backoff) * gamma_opt if gamma_opt > atol else backoff * scale)
        for k, Nc in enumerate(_coordinates(N, Pc, settings)):
            feas = given if given is not None and k == 0 else _design_feasibility(Nc, g_design, settings, ctx)
            if feas is not None:
                result = _verified_design(Nc, feas, g_design, backoff, k, settings, ctx)
                if result is not None:
                    return result
    if ctx["last_ver"] is None and ctx["last_exc"] is not None:
        raise ctx["last_exc"]
    raise VerificationError(
        "Riccati central controller failed verification at every backoff tried: " + "; ".join(ctx["notes"]),
        verification=ctx["last_ver"])


_COORDINATES = ("Schur", "balanced")


def _design_feasibility(Nc, g_design, settings, ctx):
    """The Glover-Doyle test at ``g_design`` in the coordinates ``Nc``; None (and a note)
    when it fails."""
    with _stats.timed(ctx["times"], "controller"):
        feas = feasibility(Nc, g_design, settings)
    ctx["evals"].append((float(g_design), bool(feas.feasible), feas.reason))
    if feas.feasible:
        return feas
    ctx["notes"].append(f"design gamma {g_design:.10g} infeasible ({feas.reason})")
    return None


def _verified_design(Nc, feas, g_design, backoff, k, settings, ctx):
    """The central controller from ``feas`` in the coordinates ``Nc`` (``k``: their index
    in :data:`_COORDINATES`), verified on the plant: the HinfResult, or None (and a
    note) when it cannot be built or fails verification."""
    P, times, notes, evals, lo = ctx["P"], ctx["times"], ctx["notes"], ctx["evals"], ctx["lo"]
    try:
        with _stats.timed(times, "controller"):
            K, X, Y = _controller(Nc, feas, ctx["bilinear"], P.dt, settings)
    except AssumptionError as exc:
        ctx["last_exc"] = exc
        notes.append(f"backoff {backoff:g}: {exc}")
        return None
    checks = dict(reason=feas.reason, margins=feas.margins, gamma_lower=lo,
                  parrott_bound=ctx["N"].parrott, backoff=backoff)
    with _stats.timed(times, "verify"):
        CL, ver, _ = verify_controller(P, K, g_design, settings, riccati_checks=checks, notes=tuple(notes))
    ctx["last_ver"] = ver
    if not ver.passed:
        notes.append(f"backoff {backoff:g} ({_COORDINATES[k]} coordinates): {ver.summary()}")
        return None
    gamma_opt = _consistent_optimum(ctx["gamma_opt"], ver.hinf_norm, lo, evals, notes)
    times["total"] = time.perf_counter() - ctx["t_start"]
    stats = dict(method="riccati", status="verified", solves=[  # the common schema (lmihinf._stats)
                     dict(phase="gamma_search", status="feasible" if f else "infeasible", gamma=g, reason=r)
                     for g, f, r in evals], gamma_iterations=len(evals), evaluations=evals,
                 gamma_lower=lo, gamma_upper=gamma_opt, parrott_bound=ctx["N"].parrott,
                 backoff=backoff, bilinear=ctx["bilinear"]["kind"], times=times,
                 coordinates=_COORDINATES[k].lower(), design_margins=_design_margins(feas), notes=list(notes))
    return HinfResult(K=K, gamma=ver.hinf_norm, gamma_opt=gamma_opt, closed_loop=CL, method="riccati",
                      certificate=dict(X=X, Y=Y), verification=ver, stats=stats, plant=P, gamma_design=g_design)


def _coordinates(N, Pc, settings):
    """The normalized plants a controller is built from, in order: ``N`` (Schur
    coordinates, where the gamma-iteration ran), then the plant in its balanced
    coordinates alone, built only if asked for.

    Why the second: on the squared near-integrator weights of the synthesis stress family
    (a double weight pole at -1e-8, lag2 and lag3/A=1e-8/W1^2, continuous), the central
    controller from the Schur coordinates' X_inf, Y_inf failed verification at every
    backoff (norm 1.83 for a bound of 1.474), the one from the balanced coordinates
    passes at the first (tests/test_stress_synthesis.py); the Schur coordinates' optimum
    is the accurate one (tests/test_hp_optimum.py), and the controller is verified either way.
    """
    yield N
    yield normalize(Pc, settings, schur=False)


def _prepared(P, settings, times):
    """The assumptions checked, the continuous image, the normalized plant:
    ``(N, bilinear, scale, Pc)``; the phases' seconds into ``times``."""
    with _stats.timed(times, "assumptions"):
        require_regular(P, settings)
    with _stats.timed(times, "normalize"):
        Pc, bilinear = _continuous_image(P, settings)
        N = normalize(Pc, settings)
    return N, bilinear, max(Pc.scale(), np.finfo(float).tiny), Pc


def optimum(P, settings=DEFAULT_SETTINGS):
    """The Riccati gamma-iteration alone: ``(gamma_opt, gamma_lo, evaluations)``.

    The optimum :func:`synthesize` starts from (the same assumption checks, bilinear
    image, normalization and safeguarded search, whose failed numerical tests are
    re-examined before "infeasible"), without building or verifying a controller; for
    the LMI method's polish of its SDP value on regular plants. ``gamma_lo`` is the
    bracket's lower end (not a proof). Raises as :func:`synthesize` does on the
    assumptions.
    """
    times = {}
    N, _, scale, _ = _prepared(P, settings, times)
    with _stats.timed(times, "gamma_search"):
        lo, best, evals = gamma_search(N, settings, scale=scale)
    return float(best.gamma), float(lo), evals


def optimum_certificates(P, settings=DEFAULT_SETTINGS):
    """The gamma-iteration's best feasible level and its Riccati solutions: ``(gamma, X, Y)``.

    ``X``, ``Y`` are the stabilizing solutions ``X_inf``, ``Y_inf`` at ``gamma`` (the
    upper end of :func:`optimum`'s closed bracket) in the plant's state coordinates; for
    the LMI method's multi-objective stage, whose unknowns they normalize (continuous
    plants only: for a discrete plant they would be those of its bilinear image). Raises
    as :func:`optimum` does, and :class:`lmihinf.DimensionError` for a discrete plant.
    """
    if P.dt != 0:
        raise DimensionError("optimum_certificates: a continuous-time plant is required")
    times = {}
    N, _, scale, _ = _prepared(P, settings, times)
    with _stats.timed(times, "gamma_search"):
        _, best, _ = gamma_search(N, settings, scale=scale)
    return float(best.gamma), N.user_X(best.X), N.user_Y(best.Y)


def _consistent_optimum(gamma_opt, achieved, lo, evals, notes):
    """An optimum never above the verified norm of the method's own controller.

    The gamma-iteration's "infeasible" verdicts are numerical tests; a verified controller
    of norm ``achieved < gamma_opt`` contradicts every such verdict in between (feasibility
    is monotone in gamma). Then the verified norm is the honest upper bound on the
    optimum; the contradiction is reported (NumericalWarning, ``stats["notes"]``) rather
    than a gamma_opt that the method's own controller disproves.
    """
    bad = sorted({why for g, ok, why in evals if not ok and achieved < g < gamma_opt})
    if not (achieved < gamma_opt and bad):
        return gamma_opt
    msg = (f"the Riccati gamma-iteration found gamma_opt = {gamma_opt:.10g}, but its own verified "
           f"controller achieves {achieved:.10g}: the infeasible verdicts between ({'; '.join(bad)}) "
           "were numerical failures; gamma_opt is reported as the verified norm (an upper bound on "
           f"the optimum; the bracket's lower end {lo:.10g} is not a proof)")
    warnings.warn(msg, NumericalWarning, stacklevel=3)
    notes.append(msg)
    return float(achieved)


def _design_margins(feas):
    m = feas.margins or {}
    return {k: m.get(k) for k in ("X_min_eig_rel", "Y_min_eig_rel", "rho_XY_over_gamma2")}


# A + I (or I - A) better conditioned than this needs no static pre-feedback
_WELL_CONDITIONED = 1e-6


def _continuous_image(P, settings):
    """The plant itself (continuous) or its bilinear image, and how it was obtained.

    Candidates, best conditioned first: the map z = (1 + s)/(1 - s) ("standard", needs
    A + I invertible), the same after z -> -z ("flipped", needs I - A invertible), and,
    only when both are ill conditioned (poles at z = 1 and z = -1), both again after a
    static pre-feedback ``u = F0 y + v`` that moves those poles.
    """
    if P.dt == 0:
        return P, {"kind": "none", "F0": None}

    def candidates(Q, F0):
        n = Q.nx
        # conditioned on A balanced by an exact diagonal similarity: invertibility of
        # A -+ I does not depend on the state units, and cond() of the user's realization
        # did (diag(1, 1e3, 1e-3, 1) refused a plant with no pole within 0.17 of -+1)
        Ab = balance_exact(Q.A)[0] if n else Q.A
        out = []
        for kind, M in (("standard", Ab + np.eye(n)), ("flipped", np.eye(n) - Ab)):
            out.append((1.0 / np.linalg.cond(M) if n else 1.0, kind, Q, F0))
        return sorted(out, key=lambda c: -c[0])

    cands = candidates(P, None)
    if cands[0][0] < _WELL_CONDITIONED:
        # a fixed generic direction (reproducible), scaled to move eigenvalues by ~0.1 ||A||
        G = np.random.default_rng(20240613).standard_normal((P.nu, P.ny))
        nb = np.linalg.norm(P.B2, 2) * np.linalg.norm(P.C2, 2) * np.linalg.norm(G, 2)
        F0 = G * (0.1 * max(np.linalg.norm(P.A, 2), 1.0) / max(nb, np.finfo(float).tiny))
        cands = candidates(_bilinear.static_feedback(P, F0), F0) + cands
    errors = []
    for rc, kind, Q, F0 in cands:
        what = f"{kind} map{' after static pre-feedback' if F0 is not None else ''}"
        if rc < settings.rank_rtol:
            errors.append(f"{what}: A {'+' if kind == 'standard' else '-'} I singular "
                          f"(reciprocal condition {rc:.2e}, poles at z = {'-1' if kind == 'standard' else '+1'})")
            continue
        Pc = GeneralizedPlant.from_statespace(_bilinear.plant_image(Q, kind), P.ny, P.nu)
        try:
            normalize(Pc, settings)
        except AssumptionError as exc:
            errors.append(f"{what}: {exc}")
            continue
        return Pc, {"kind": kind if F0 is None else f"{kind}+prefeedback", "F0": F0}
    raise AssumptionError(
        "discrete plant: no bilinear image satisfies the Riccati assumptions (D12, D21 of the image "
        "are P12(z), P21(z) at z = -1, or z = +1 for the flipped map): " + " | ".join(errors))


def _controller(N, feas, bilinear, dt, settings):
    """Central controller as a control.StateSpace with the plant's dt, and X, Y unscaled."""
    Ak, Bk, Ck, Dk = central_controller(N, feas, settings)
    X, Y = N.user_X(feas.X), N.user_Y(feas.Y)   # x = S x~ (_normalize)
    if bilinear["kind"] != "none":
        nk = Ak.shape[0]
        rc = 1.0 / np.linalg.cond(np.eye(nk) - Ak) if nk else 1.0
        if rc < settings.rank_rtol:
            raise AssumptionError(
                f"the continuous central controller has a pole at s = 1 (I - Ak reciprocal condition "
                f"{rc:.2e}): its bilinear image is improper")
        Ak, Bk, Ck, Dk = _bilinear.controller_preimage(Ak, Bk, Ck, Dk, bilinear["kind"])
        if bilinear["F0"] is not None:
            Dk = Dk + bilinear["F0"]
    return control.ss(Ak, Bk, Ck, Dk, dt), X, Y
