"""Refinement of a Riccati solution: Newton's method on the Riccati equation itself.

A Hamiltonian ``H = [[Ac0, G], [-Q, -Ac0^T]]`` (``G``, ``Q`` symmetric) is in dom(Ric)
with ``X = Ric(H)`` if and only if X solves the algebraic Riccati equation

    Res(X) = Ac0^T X + X Ac0 + X G X + Q = 0

and ``Ac0 + G X`` is stable (Zhou-Doyle-Glover 1996, Theorem 13.5 and Sec. 13.2). The
Schur solution ``X = U21 U11^{-1}`` loses ``1/rcond(U11)`` digits; Newton's method
(Kleinman 1968, doi:10.1109/TAC.1968.1098829; for an indefinite G, Benner and Byers 1998,
doi:10.1109/9.661075) started from it restores X to the accuracy the equation's data allow,
and the result counts only when the residual is at the round-off of its own evaluation and
``Ac0 + G X``, formed from the data, is stable with a margin beyond round-off. Measured on
tests/stress_synthesis.py: Y_inf of the S/KS designs is 0 (J_inf's constant term vanishes,
see :mod:`._hamiltonian`), but with U11 of reciprocal condition 1e-12 (a W1^2 weight at
-1e-7) the Schur Y_inf is noise of order 0.1 (relative to its error level); refined, it is
0 to 1e-28. (Starting Newton from the n leftmost eigenvalues after a Hamiltonian spectrum
failure was tried too: 38 attempts over 235 members, none converged, so that path is not
kept.)
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["newton_stabilizing"]

_EPS = np.finfo(float).eps
_MAX_STEPS = 30


def newton_stabilizing(Ham, Habs, X0, settings):
    """The stabilizing solution refined by Newton's method from ``X0``, or None.

    Parameters
    ----------
    Ham : (2n, 2n) ndarray
        The Hamiltonian as formed from the data (not balanced); its blocks are the
        equation's ``Ac0 = Ham11``, ``G = Ham12``, ``Q = -Ham21``.
    Habs : (2n, 2n) ndarray or None
        Entry-by-entry bound of the terms Ham was formed from (its round-off level).
    X0 : (n, n) ndarray

    Returns
    -------
    (X, info) or None
        ``info`` holds the Newton steps, the closed loop's spectral abscissa relative to
        its eigenvalue magnitudes, and ``roundoff``: the error level of X from the round-off
        of the residual, propagated through the Lyapunov operator ``Z -> Ac^T Z + Z Ac``
        (the Frechet derivative of Res at X; Byers 1985, "Numerical condition of the
        algebraic Riccati equation", Contemp. Math. 47).
    """
    n = Ham.shape[0] // 2
    A0, G, Q = Ham[:n, :n], _sym(Ham[:n, n:]), _sym(-Ham[n:, :n])
    Eabs = np.abs(Ham) if Habs is None else np.maximum(Habs, np.abs(Ham))
    Aa, Ga, Qa = Eabs[:n, :n], Eabs[:n, n:], Eabs[n:, :n]
    X = _sym(X0)
    prev = np.inf
    scale = np.linalg.norm(X, 1)   # the iterates' size: X -> 0 converges only relative to it
    for step in range(1, _MAX_STEPS + 1):
        Ac = A0 + G @ X
        try:
            D = _lyapunov(Ac, -_residual(A0, G, Q, X))
        except (np.linalg.LinAlgError, ValueError):
            return None
        if not np.all(np.isfinite(D)):
            return None
        X = _sym(X + D)
        dn = np.linalg.norm(D, 1)
        scale = max(scale, np.linalg.norm(X, 1))
        if dn <= 4 * _EPS * scale or (step > 3 and dn >= 0.5 * prev):
            break
        prev = dn
    Ac = A0 + G @ X
    ax = np.abs(X)
    # the round-off of evaluating Res(X) from data known to Eabs: entry by entry for the
    # error level of X below, normwise for the acceptance (a Lyapunov solve is backward
    # stable normwise, not entry by entry: Y_inf -> 0 has entries of any magnitude)
    bound = _EPS * (ax @ Aa + Aa.T @ ax + ax @ Ga @ ax + Qa) * 4 * (n + 1)
    res = _residual(A0, G, Q, X)
    # the last step's own Lyapunov solve leaves eps ||Ac|| ||D|| (backward stability)
    solve = _EPS * (np.linalg.norm(Aa, 1) + np.linalg.norm(Ga, 1) * np.linalg.norm(X, 1)) * dn
    if not np.linalg.norm(res, 1) <= 25 * (n + 1) * (np.linalg.norm(bound, 1) + solve):
        return None
    ev = np.linalg.eigvals(Ac)
    margin = -ev.real - (settings.axis_rtol * np.abs(ev) + 100 * _EPS * np.linalg.norm(Ac, 1))
    if not np.all(margin > 0):
        return None
    try:
        err = _lyapunov(Ac, -bound)
    except (np.linalg.LinAlgError, ValueError):
        return None
    # X is not known better than the last correction, nor than the rounding of the updates
    # X + D at the iterates' largest size (Y_inf -> 0 from a Schur noise of 1e-15: the
    # iterates shrink to noise of either sign around 0)
    level = (max(float(np.linalg.norm(err, 1)), dn, 4 * _EPS * scale)
             if np.all(np.isfinite(err)) else np.inf)
    rel = float(np.min(-ev.real / np.maximum(np.abs(ev), _EPS * np.linalg.norm(Ac, 1))))
    return X, {"newton_steps": step, "closed_loop_re_rel": rel, "roundoff": level}


def _lyapunov(Ac, F):
    """``Z`` with ``Ac^T Z + Z Ac = F``; exactly 0 for ``F = 0`` without a solve.

    A zero right-hand side is common, not a corner case: Y_inf of an S/KS design is 0 and
    so is J_inf's constant term (:mod:`._hamiltonian`), so the residual, the Newton step
    and the round-off bound all vanish, and the two Lyapunov solves cost more than the
    rest of the test at that gamma (measured: sp211, 8 of its 11 gammas)."""
    if not F.any():
        return np.zeros_like(F)
    return sla.solve_continuous_lyapunov(Ac.T, F)


def _residual(A0, G, Q, X):
    XA = X @ A0
    return _sym(XA + XA.T + X @ G @ X + Q)


def _sym(M):
    return (M + M.T) / 2
