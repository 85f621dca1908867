r"""A certified lower bound on the optimal H-infinity level: Parrott's bound frequency by frequency.

For any controller K that stabilizes the plant, the closed loop at a point ``p`` of the
stability boundary (``p = j omega``, or ``e^{j omega dt}``) is

.. math::

    T_{zw}(p) = P_{11}(p) + P_{12}(p)\, Q\, P_{21}(p), \qquad Q = K (I - P_{22} K)^{-1}(p),

a finite matrix, so ``||T_zw||_inf >= min_Q ||P11 + P12 Q P21||``, which Parrott's theorem
gives in closed form (Davis, Kahan and Weinberger 1982; Zhou, Doyle and Glover 1996,
Thm. 2.22):

.. math::

    \gamma^* \ge \max\big(\|(I - \Pi_{12}) P_{11}\|, \|P_{11} (I - \Pi_{21})\|\big)(p),

with ``Pi_12`` the orthogonal projector on the range of ``P12(p)`` and ``Pi_21`` on the
range of ``P21(p)^H``. Every boundary point gives a valid bound; the largest over a grid
(the plant's pole frequencies and a logarithmic sweep across them, then a finer
grid around the best point) is reported. It ignores what stability costs (the interpolation
constraints), so it can be far below gamma*; it is tight where the unreachable part of
P11 binds (measured: 0.9996 gamma* on SLICOT SB10FD's example, 0.997 on the paper's
unit-weight plant, 0.04 on SGC97 Ex. 7).

Floating point: the transfer matrices come from one batched LU solve of ``p I - A``
over all points; each point's bound is reduced by ``64 eps cond(p I - A)`` times the
size of its terms (including the projectors' sensitivity ``||P11|| / sigma_min``), and
points with ``cond(p I - A) eps > 1e-6`` are skipped, so the reported number is below
the exact bound of the float data.

References
----------
C. Davis, W. M. Kahan and H. F. Weinberger, "Norm-preserving dilations and their
applications to optimal error bounds", SIAM J. Numer. Anal. 19(3):445-469, 1982.
doi:10.1137/0719029
"""

from __future__ import annotations

import numpy as np

__all__ = ["parrott_lower_bound"]

_EPS = np.finfo(float).eps
_GRID = 30             # logarithmic points across the poles' frequency range
_REFINE = 16           # points of the finer grid around the best one


def _norm2(M):
    """Spectral norms of a stack of matrices (0 for empty ones)."""
    if M.shape[-1] == 0 or M.shape[-2] == 0:
        return np.zeros(M.shape[:-2])
    return np.linalg.norm(M, 2, axis=(-2, -1))


def _unreachable(P11, P12):
    """``(||(I - Pi) P11||, sigma_min)`` per point, Pi the projector on range(P12) (its
    numerical rank, 1e-10 relative, from the stack's SVDs)."""
    U, s, _ = np.linalg.svd(P12, full_matrices=False)
    r = np.sum(s > 1e-10 * s[..., :1], axis=-1) if s.shape[-1] else np.zeros(P12.shape[0], int)
    out, smin = np.empty(P12.shape[0]), np.full(P12.shape[0], np.inf)
    for k in np.unique(r):
        idx = np.nonzero(r == k)[0]
        Uk = U[idx][:, :, :k]
        R = P11[idx] - Uk @ (np.conj(np.swapaxes(Uk, -1, -2)) @ P11[idx]) if k else P11[idx]
        out[idx] = _norm2(R)
        if k:
            smin[idx] = s[idx, k - 1]
    return out, smin


def _bounds(P, pts):
    """The certified Parrott bounds at the boundary points ``pts`` (0 where unevaluable),
    all points in one batched solve."""
    n, nw = P.nx, P.nw
    m = pts.size
    if n:
        M = pts[:, None, None] * np.eye(n) - np.asarray(P.A, float)
        c = np.linalg.cond(M)
        ok = np.isfinite(c) & (c * _EPS <= 1e-6)
        M = np.where(ok[:, None, None], M, np.eye(n))
        X = np.linalg.solve(M, np.broadcast_to(np.hstack([P.B1, P.B2]), (m, n, nw + P.nu)))
        P11 = P.C1 @ X[:, :, :nw] + P.D11
        P12 = P.C1 @ X[:, :, nw:] + P.D12
        P21 = P.C2 @ X[:, :, :nw] + P.D21
        size = _norm2(P11) + np.linalg.norm(P.C1, 2) * _norm2(X) if P.C1.size else _norm2(P11)
    else:
        c, ok = np.ones(m), np.ones(m, bool)
        P11, P12, P21 = (np.broadcast_to(D, (m,) + D.shape).astype(complex) for D in (P.D11, P.D12, P.D21))
        size = _norm2(P11)
    a, s12 = _unreachable(P11, P12)
    b, s21 = _unreachable(np.conj(np.swapaxes(P11, -1, -2)), np.conj(np.swapaxes(P21, -1, -2)))
    # round-off: the solve's relative error (condition times eps) times the terms, and the
    # projectors' first-order sensitivity ||dPi|| <= ||dP12|| / sigma_min(P12)
    err = 64 * _EPS * c * size * (1.0 + size / np.minimum(s12, s21))
    return np.where(ok, np.maximum(a, b) - err, 0.0)


def _points(P, w):
    return 1j * w if P.dt == 0 else np.exp(1j * w * P.dt)


def parrott_lower_bound(P):
    """``(bound, omega)``: the largest certified frequency-wise Parrott bound of P.

    Parameters
    ----------
    P : GeneralizedPlant
        Continuous or discrete; D22 does not enter.

    Returns
    -------
    bound : float
        A lower bound on the optimal level gamma* (0.0 when no point was evaluable).
    omega : float
        The frequency (rad/s) where it was found.
    """
    lam = np.linalg.eigvals(P.A) if P.nx else np.zeros(0)
    if P.dt > 0:
        lam = np.log(lam[np.abs(lam) > 0].astype(complex)) / P.dt
        top = np.pi / P.dt
    else:
        top = np.inf
    mag = np.abs(lam[np.abs(lam) > 0])
    lo, hi = (mag.min() * 1e-3, mag.max() * 1e3) if mag.size else (1e-3, 1e3)
    grid = np.concatenate([np.logspace(np.log10(lo), np.log10(min(hi, top)), _GRID), np.abs(lam.imag)])
    grid = np.unique(grid[(grid > 0) & (grid <= top)])
    vals = _bounds(P, _points(P, grid))
    k = int(np.argmax(vals))
    # a finer grid between the neighbours of the best point (each point only raises it)
    fine = np.exp(np.linspace(np.log(grid[max(k - 1, 0)]), np.log(grid[min(k + 1, grid.size - 1)]), _REFINE))
    fvals = _bounds(P, _points(P, fine))
    j = int(np.argmax(fvals))
    best, w_best = (float(fvals[j]), float(fine[j])) if fvals[j] > vals[k] else (float(vals[k]), float(grid[k]))
    return max(best, 0.0), w_best
