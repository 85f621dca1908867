r"""The H2 norm from the controllability Gramian, accurate for the data as given.

``||G||_2^2 = trace(C P C^T)`` (continuous, ``A P + P A^T + B B^T = 0``) or
``trace(C P C^T + D D^T)`` (discrete, ``A P A^T - P + B B^T = 0``). Solved plainly
(Bartels-Stewart, scipy), the trace lost every digit on realizations whose states are
scaled far apart: 1/(s^2 + 0.2 s + 1) with its states scaled by diag(1, 2^20) gave 0
instead of 1.5811 (the computed trace was -0.0039), and a similarity of condition 1e6
moved the value by 3e-3 (an independent review, 2026-12-18; tests/test_h2norm.py).
Two remedies, as for :mod:`lmihinf._freqresp`:

* an exact diagonal similarity (powers of 2) that balances A (canonically: exact
  rescalings give the same data; the common factor set by B and C) first
  (:func:`lmihinf._balance.balance_io`): the same data in other state units;
* iterative refinement of ``P`` kept as an unevaluated sum ``P_hi + P_lo``, with the
  Lyapunov residual -- ``A P + P A^T + B B^T = [A, P, B] [P; A^T; B^T]`` for the data's
  P, one matrix product -- and the trace computed in twice the working precision
  (error-free products split by :func:`lmihinf._freqresp._dot2`). Each step contracts
  the error by the Lyapunov operator's condition times eps; the trace is then that of
  the float data to a few ulps while that condition is below ~1e14. The discrete
  Gramian comes from the complex Schur form of A (:func:`_stein`), not from scipy's
  Kronecker or bilinear forms, whose errors on that realization the refinement could not
  remove.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ._balance import balance_io
from ._freqresp import _dot2, _two_sum

__all__ = ["h2norm_data"]

_EPS = np.finfo(float).eps
_MAX_REFINE = 6


def _prod2(M, X, terms=()):
    """``M X + sum(terms)`` in twice the precision as ``(hi, lo)``: M (r, n), X (n, c)."""
    hi = _dot2(M, X[None], tuple(t[None] for t in terms))[0]
    lo = _dot2(M, X[None], tuple(t[None] for t in terms) + (-hi[None],))[0]
    return hi, lo


def _residual(A, B, Ph, Pl, discrete):
    """The Lyapunov residual at ``P = Ph + Pl`` in twice the precision, rounded once."""
    if not discrete:
        # A P + P A^T + B B^T as one product (P symmetric): [A, Ph, A, Pl, B] [Ph; A^T; Pl; A^T; B^T]
        M = np.hstack([A, Ph, A, Pl, B])
        X = np.vstack([Ph, A.T, Pl, A.T, B.T])
        return _dot2(M, X[None])[0]
    # A P A^T - P + B B^T: G = A Ph in twice the precision first, then [G_hi, G_lo + A Pl, B] [A^T; A^T; B^T]
    Gh, Gl = _prod2(A, Ph)
    M = np.hstack([Gh, Gl + A @ Pl, B])
    X = np.vstack([A.T, A.T, B.T])
    return _dot2(M, X[None], (-Ph[None], -Pl[None]))[0]


def _solver(A, discrete):
    """``Q -> X`` solving ``A X + X A^T + Q = 0`` or ``A X A^T - X + Q = 0``."""
    if discrete:
        return _stein(A)
    return lambda Q: sla.solve_continuous_lyapunov(A, -Q)


def _stein(A):
    """``A X A^T - X + Q = 0`` by the complex Schur form of A and back substitution
    (Barraud 1977, doi:10.1109/TAC.1977.1101604).

    Not scipy's ``solve_discrete_lyapunov``: its Kronecker form (n <= 10) had reciprocal
    condition 1e-19 on a similarity of condition 1e6, and its bilinear form inverts
    ``A + I``; on that realization both gave a Gramian whose refinement diverged (trace
    25.8 and 54 against 44.6), while the orthogonal reduction keeps the continuous
    solver's accuracy. With ``A = U T U^H`` and ``X = U Y U^H``, column ``j`` of ``Y``
    (from the last) solves the triangular system
    ``(conj(T_jj) T - I) y_j = -Qt_j - T sum_{l > j} conj(T_jl) y_l``. Returns the
    solver ``Q -> X`` (the Schur form computed once for the refinement's solves).
    """
    T, U = sla.schur(A.astype(complex), output="complex")
    n = A.shape[0]
    I = np.eye(n)

    def solve(Q):
        Qt = U.conj().T @ Q @ U
        Y = np.zeros((n, n), complex)
        for j in range(n - 1, -1, -1):
            rhs = -Qt[:, j]
            if j + 1 < n:
                rhs = rhs - T @ (Y[:, j + 1:] @ T[j, j + 1:].conj())
            Y[:, j] = sla.solve_triangular(np.conj(T[j, j]) * T - I, rhs)
        return (U @ Y @ U.conj().T).real

    return solve


def h2norm_data(A, B, C, D, dt):
    """H2 norm of a stable ``(A, B, C, D)`` (the caller has checked stability, and ``D = 0``
    for continuous time); see the module docstring."""
    discrete = dt > 0
    dd = float(np.sum(D * D)) if discrete else 0.0
    n = A.shape[0]
    if n == 0 or B.shape[1] == 0 or C.shape[0] == 0:
        return float(np.sqrt(dd))
    A, B, C = balance_io(A, B, C)
    # B and C to unit size by powers of 2 (exact): trace(C P C^T) scales as their squares
    # and underflowed for B of 1e-160 (review, 2026-12-18)
    fb, fc = (2.0 ** np.round(np.log2(max(np.abs(M).max(), np.finfo(float).tiny))) for M in (B, C))
    B, C = B / fb, C / fc
    solve = _solver(A, discrete)
    Ph = solve(B @ B.T)
    Ph = (Ph + Ph.T) / 2
    Pl = np.zeros_like(Ph)
    last = np.inf
    for _ in range(_MAX_REFINE):
        R = _residual(A, B, Ph, Pl, discrete)
        Dp = solve((R + R.T) / 2)
        Ph, Pl = _two_sum(Ph, Pl + (Dp + Dp.T) / 2)
        rel = np.linalg.norm(Dp, 1) / max(np.linalg.norm(Ph, 1), np.finfo(float).tiny)
        if rel <= _EPS ** 1.5 or rel >= last:
            break
        last = rel
    # trace(C P C^T) = sum(C P * C): C P in twice the precision, then one dot product
    Yh, Yl = _prod2(np.hstack([C, C]), np.vstack([Ph, Pl]))
    y = np.concatenate([Yh.ravel(), Yl.ravel()])[None, :]
    c = np.concatenate([C.ravel(), C.ravel()])[:, None]
    val = float(_dot2(y, c[None])[0, 0, 0])
    return float(np.hypot(np.sqrt(max(val, 0.0)) * fb * fc, np.sqrt(dd)))
