r"""Stage 2 of the LMI pipeline: gamma_opt, never worse than the plain formulation.

Candidates (each one SDP, ``min gamma`` s.t. the elimination LMIs of Gahinet and
Apkarian 1994, eqs. (4.18)-(4.20); Thm. 5.3 in discrete time):

1. ``plain``: the user's blocks, orthonormal null-space bases, Clarabel at its default
   tolerances -- the plain formulation itself;
2. ``scaled``: the initially scaled blocks (:mod:`lmihinf.lmi._scaling`) at
   ``Settings.lmi_eps``, unless the plain solve is certified within
   ``_tuning.DUAL_GAP_RTOL`` by its own dual bound; its certificates also normalize the
   controller stage's unknowns (they are balanced; the plain ones, in the user's
   coordinates, are not);
3. ``modal``: only when neither ended ``optimal``: a real modal state basis, then the
   initial scaling (:func:`lmihinf.lmi._scaling.modal_scaling`), the same data for any
   realization of the transfer function;
4. ``rescaled``: only when no scaled solve is within ``_tuning.NEAR_RTOL`` of the best
   value and the best is not certified by its dual bound: the coordinates that equalize the diagonals of the best R, S (their
   certificates normalize the controller stage).

Only a solve with status ``optimal`` is a certificate. The SDP value reported is the
lowest ``optimal`` one; a scaled solve replaces the plain one only when it is lower
(:data:`_tuning.TAKE_SCALED_RTOL`), so the result is never above the plain SDP.
On regular plants the value is then polished on the Riccati boundary: the Riccati
method's gamma-iteration (:func:`lmihinf.riccati.optimum`, whose failed tests are
re-examined), or, where that method refuses the plant, the bisection of
:mod:`lmihinf.lmi._polish`; taken only when not above the SDP value
(:data:`_tuning.POLISH_ABOVE_RTOL`). The LMI's and the Riccati method's gamma_opt then
coincide by construction: the SDP's own value (``stats["gamma_opt_sdp"]``) is what the
cross-check compares. ``gamma_lower`` is the largest certified dual
bound of all solves (:mod:`lmihinf.lmi._dual_bound`), valid whatever their status; when
no dual point passes its check, the frequency-wise Parrott bound
(:mod:`lmihinf._lower_bound`; ``stats["gamma_lower_source"]`` says which).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from .._lower_bound import parrott_lower_bound
from . import _tuning
from ._dual_bound import dual_lower_bound
from ._elimination import solve_elimination
from ._polish import polish_gamma
from ._regularized import upper_bound
from ._scaling import certificate_scaling, initial_scaling, modal_scaling

__all__ = ["GammaOpt", "gamma_optimal"]


@dataclass(frozen=True)
class GammaOpt:
    """Outcome of stage 2 (every gamma in the user's units).

    Attributes
    ----------
    gamma_opt : float
        Best estimate of gamma*: the polished value or the lowest optimal SDP value.
    gamma_sdp : float
        The lowest SDP value with status ``optimal`` (an estimate if none is).
    certified : bool
        Some solve ended ``optimal`` (or the polish converged).
    gamma_lower : float or None
        Largest certified dual lower bound, None when no dual point passed its check.
    R, S : (n, n) ndarray
        The certificates of the solve giving ``gamma_sdp``, in the user's coordinates.
    Rw, Sw : (n, n) ndarray
        The certificates that normalize the controller stage (of a scaled solve), in the
        coordinates of ``scaling``.
    scaling : Scaling
        The scaling of that solve; the controller stage works on its ``blocks``.
    blocks : dict
    notes : tuple of str
        Remarks for the result's warning (an SDP value far from the polished one).
    source : str
        ``"plain"``, ``"scaled"`` or ``"rescaled"``; ``"+polish"`` appended when polished,
        ``"+regularized"`` when a regularized Riccati optimum was below the SDP's value.
    regularized : tuple of (eps, achieved, K)
        Singular plants: the regularized plants' Riccati controllers and their verified
        norms on the plant, each an upper bound on gamma* (:mod:`lmihinf.lmi._regularized`);
        empty for regular plants.
    """

    gamma_opt: float
    gamma_sdp: float
    certified: bool
    gamma_lower: float | None
    R: np.ndarray
    S: np.ndarray
    source: str
    Rw: np.ndarray
    Sw: np.ndarray
    scaling: object
    blocks: dict
    notes: tuple = ()
    regularized: tuple = ()


def _candidate(name, b, sc, dt, settings, stats, defaults):
    """One elimination solve on ``b`` (``sc`` its scaling, None for the user's blocks)."""
    factor = 1.0 if sc is None else sc.gamma_factor
    e = solve_elimination(b, dt, settings, sparse=not defaults, defaults=defaults)
    if e.gamma is None and not defaults:
        # no iterate with the sparse bases: the same problem with orthonormal ones
        # (measured on COMPleib: NN7 fails with the sparse bases, NN5 with the others)
        e = solve_elimination(b, dt, settings, sparse=False)
    lb, why = dual_lower_bound(b, dt, e.TR, e.TS, e.ZR, e.ZS)
    g = None if e.gamma is None else e.gamma / factor
    stats["solves"].append(dict(phase="gamma_opt", candidate=name, status=e.info.status,
                                iterations=e.info.iterations, build=e.info.build_time,
                                solve=e.info.solve_time, gamma=g,
                                gamma_lower=None if lb is None else lb / factor, dual=why or "certified"))
    if g is None:
        return None
    back = (lambda M, k: M) if sc is None else sc.certificate_back
    return dict(name=name, gamma=g, ok=e.ok, lower=None if lb is None else lb / factor,
                R=back(e.R, "R"), S=back(e.S, "S"), Rs=e.R, Ss=e.S, gs=e.gamma, sc=sc, b=b)


def _gap_closed(c):
    """An 'optimal' solve whose certified dual bound is within DUAL_GAP_RTOL of its value."""
    return bool(c and c["ok"] and c["lower"] is not None
                and c["lower"] >= c["gamma"] * (1.0 - _tuning.DUAL_GAP_RTOL))


def _near(cands, best, unit):
    """Scaled candidates with an iterate within NEAR_RTOL of the best value (or within
    ZERO_GAMMA of the data's unit level ``unit``, when gamma* ~ 0), best first."""
    top = best["gamma"] * (1.0 + _tuning.NEAR_RTOL) + _tuning.ZERO_GAMMA * unit
    out = [c for c in cands if c["sc"] is not None and c["gamma"] <= top]
    return sorted(out, key=lambda c: (not c["ok"], c["gamma"]))


def _best(cands):
    ok = [c for c in cands if c["ok"]]
    pool = ok or cands
    best = pool[0]
    for c in pool[1:]:
        if c["gamma"] < best["gamma"] * (1.0 - _tuning.TAKE_SCALED_RTOL):
            best = c
    return best, bool(ok)


def _polish(prep, cands, best, certified, modal, settings, stats, notes, memo):
    """gamma* on its Riccati boundary (regular plants): ``(gamma, lower_riccati)`` or None.

    First the Riccati method's gamma-iteration (:func:`lmihinf.riccati.optimum`, whose
    failed numerical tests are re-examined before "infeasible"); when it refuses the
    plant, the bisection of :mod:`lmihinf.lmi._polish` on the user's blocks, then in the
    modal basis. Taken only when not above the best ``optimal`` SDP value
    (POLISH_ABOVE_RTOL). ``memo`` keeps what was already run (a second call, after more
    candidates, repeats none of it).

    Why the Riccati method first: the polish's single tests decide X, Y >= 0 by their
    eigenvalues, which flip near gamma* on stiff plants -- measured against the 50-digit
    optimum of tests/hp_riccati.py, the polish converged 7.6e-6 above it on the DC-motor
    plant and at 604.6 for 2.0440 on tests/stress_synthesis.py's lag3/W1^2 S/KS plant (a
    double weight pole at -1e-3), where the Riccati method is within 1e-10.
    """
    if "riccati" not in memo:
        memo["riccati"] = _riccati_gamma(prep, settings, stats)
    got = memo["riccati"]
    if got is None:
        got = _bisection_polish(prep, cands, best, modal, settings, stats, memo)
    if got is None or (certified and got[0] > best["gamma"] * (1.0 + _tuning.POLISH_ABOVE_RTOL)):
        return None
    gap = abs(best["gamma"] / got[0] - 1.0)
    if gap > _tuning.POLISH_WARN:
        notes.append(f"the elimination SDP's best value {best['gamma']:.10g} is {gap:.2e} "
                     f"(relative) from the Riccati-boundary polish {got[0]:.10g}, which is reported")
    return got


def _bisection_polish(prep, cands, best, modal, settings, stats, memo):
    """:func:`lmihinf.lmi._polish.polish_gamma` from the SDP values, on the user's blocks
    and in the modal basis: the first converged ``(gamma, lower)``, or None."""
    bases = [prep.b0] + ([modal.apply(prep.b0)] if modal is not None else [])
    starts = sorted({min(c["gamma"] for c in cands), best["gamma"]})
    for key, bb, start in [(i, bb, g) for i, bb in enumerate(bases) for g in starts]:
        if (key, start) not in memo:
            memo[key, start] = pol = polish_gamma(bb, prep.dt, start, settings)
            stats["solves"].append(dict(phase="polish", status=pol.status, tests=pol.tests, start=start,
                                        gamma=pol.gamma, reason=pol.reason))
        pol = memo[key, start]
        if pol.status == "converged":
            return pol.gamma, pol.lower
    return None


def riccati_call(name, prep, settings, stats, phase):
    """``riccati.<name>(prep.origin, settings)`` with its warnings silenced, or None when the
    Riccati method refuses the plant (an assumption, or no convergence; the refusal is
    recorded in ``stats`` under ``phase``)."""
    from .. import riccati  # independent of this package
    from .._errors import LmihinfError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return getattr(riccati, name)(prep.origin, settings)
    except LmihinfError as exc:
        stats["solves"].append(dict(phase=phase, source="riccati_method", status=type(exc).__name__))
        return None


def _riccati_gamma(prep, settings, stats):
    """``(gamma_opt, lower)`` of the Riccati method's gamma-iteration, or None when it
    refuses the plant (an assumption, or no convergence)."""
    got = riccati_call("optimum", prep, settings, stats, "polish")
    if got is None:
        return None
    g, lo, evals = got
    stats["solves"].append(dict(phase="polish", source="riccati_method", status="converged", gamma=g,
                                tests=len(evals)))
    return g, lo


def _lower_bound(prep, cands, stats):
    """``(gamma_lower, source)``: the largest certified dual bound of the solves
    (:mod:`lmihinf.lmi._dual_bound`), else the frequency-wise Parrott bound
    (:func:`lmihinf._lower_bound.parrott_lower_bound`, valid for any plant; the dual
    point's floating-point check fails on most, benchmarks/results/lmi_vs_plain.json).
    ``(None, None)`` when neither gives a positive number."""
    duals = [c["lower"] for c in cands if c["lower"] is not None]
    if duals:   # the dual bound of a solve at the optimum: near gamma* (no need for more)
        return max(duals), "dual"
    t0 = time.perf_counter()
    pb, w = parrott_lower_bound(prep.P)
    stats["parrott_bound"] = dict(value=pb, omega=w, seconds=time.perf_counter() - t0)
    return (pb, "parrott") if pb > 0 else (None, None)


def _more_candidates(prep, cands, settings, stats):
    """The scaled, modal and rescaled solves (module notes 2-4); returns ``modal``."""
    dt, modal = prep.dt, None
    c = _candidate("scaled", prep.bs, prep.scaling, dt, settings, stats, False)
    cands += [c] if c else []
    if not any(c["ok"] for c in cands):
        # neither is a certificate: a realization-independent basis
        modal = modal_scaling(prep.b0)
        if modal is not None:
            msc = modal.then(initial_scaling(modal.apply(prep.b0), dt))
            c = _candidate("modal", msc.apply(prep.b0), msc, dt, settings, stats, False)
            cands += [c] if c else []
    if not cands:
        return modal
    best, _ = _best(cands)
    if not _near(cands, best, prep.unit) and not _gap_closed(best):
        # no scaled solve at the best level (the scaled one can end "optimal" 50 % above
        # the plain one, measured on the job's default plant): re-scale from the best
        # certificates, for the controller stage's normalization and a third estimate
        base_sc = best["sc"] or prep.scaling
        Rs, Ss = (best["Rs"], best["Ss"]) if best["sc"] else \
            (base_sc.certificate_to(best["R"], "R"), base_sc.certificate_to(best["S"], "S"))
        more = certificate_scaling(Rs, Ss, best["gamma"] * base_sc.gamma_factor, prep.b0["B2"].shape[1],
                                   prep.b0["C2"].shape[0])
        b = more.apply(best["b"] if best["sc"] else prep.bs)
        c = _candidate("rescaled", b, base_sc.then(more), dt, settings, stats, False)
        cands += [c] if c else []
    return modal


def gamma_optimal(prep, settings, stats):
    """Stage 2: the candidates' SDPs, the polish, the dual bound (see the module notes).

    The plain solve first; on a regular plant its polish next. The other candidates
    are solved only when neither the plain solve's dual bound nor the polish settles
    gamma_opt (measured: on random plants of 24 states the scaled solve costs as much as
    the plain one, benchmarks/results/lmi_vs_plain.json).
    """
    notes, modal, pol, memo = [], None, None, {}
    plain = _candidate("plain", prep.b0, None, prep.dt, settings, stats, True)
    cands = [plain] if plain else []
    if plain and prep.regular:
        best, certified = _best(cands)
        pol = _polish(prep, cands, best, certified, None, settings, stats, notes, memo)
    if pol is None and not _gap_closed(plain):
        modal = _more_candidates(prep, cands, settings, stats)
        if cands and prep.regular:
            best, certified = _best(cands)
            pol = _polish(prep, cands, best, certified, modal, settings, stats, notes, memo)
    if not cands:
        return None
    best, certified = _best(cands)
    gamma_lower, lower_source = _lower_bound(prep, cands, stats)
    # an SDP value below 0 is round-off of gamma* = 0 (-1.5e-9 on a plant with B1 = 0)
    gamma_opt, source = max(best["gamma"], 0.0), best["name"]
    stats["polish"] = "skipped" if not prep.regular else "converged" if pol else "failed"
    if pol is not None:
        gamma_opt, source, certified = pol[0], source + "+polish", True
        stats["gamma_lower_riccati"] = pol[1]
    # singular plants: verified regularized designs cap the SDP's value -- not when that is
    # zero to the solver's accuracy (gamma* ~ 0: nothing to gain, four designs to pay)
    zero = gamma_opt <= _tuning.ZERO_GAMMA * prep.unit
    regularized = () if prep.regular or zero else upper_bound(prep.P, settings, stats)
    if regularized:
        g_reg = min(a for _, a, _ in regularized)
        if g_reg < gamma_opt * (1.0 - _tuning.TAKE_SCALED_RTOL):
            # a verified controller below the SDP's value: that value is not the optimum
            notes.append(f"the elimination SDP's value {gamma_opt:.10g} is above the verified norm "
                         f"{g_reg:.10g} of a regularized Riccati controller, which is reported")
            gamma_opt, source = g_reg, source + "+regularized"
    if gamma_lower is not None and gamma_lower > gamma_opt:
        # a certified bound above the estimate: the estimate is wrong, the bound is not
        gamma_opt = gamma_lower
    stats.update(gamma_opt_sdp=best["gamma"], gamma_opt_source=source, gamma_opt_status=(
        "optimal" if certified else "estimate"), gamma_lower=gamma_lower, gamma_lower_source=lower_source)
    # normalizers of the change-of-variables stage: the best scaled candidate's certificates
    near = _near(cands, best, prep.unit)
    w = near[0] if near else [c for c in cands if c["sc"] is not None][-1] if len(cands) > 1 else None
    if w is None:
        w = dict(best, sc=prep.scaling, b=prep.bs, Rs=prep.scaling.certificate_to(best["R"], "R"),
                 Ss=prep.scaling.certificate_to(best["S"], "S"))
    return GammaOpt(gamma_opt=float(gamma_opt), gamma_sdp=float(best["gamma"]), certified=certified,
                    gamma_lower=gamma_lower, R=best["R"], S=best["S"], source=source, Rw=w["Rs"], Sw=w["Ss"],
                    scaling=w["sc"] or prep.scaling, blocks=w["b"] if w["sc"] else prep.bs,
                    notes=tuple(notes), regularized=regularized)
