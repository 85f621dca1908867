r"""Explicit controller formulas from a strictly feasible (R, S) (continuous time).

Given ``Y = R``, ``X = S`` with the elimination LMIs (4.18)-(4.20) of Gahinet and
Apkarian (1994) strict at ``gamma``, the change-of-variables LMI of Scherer, Gahinet
and Chilali (1997) (:func:`lmihinf.lmi._change_of_variables.cov_lmis`, rows ``x1, x2,
w, z``) is made negative definite without another SDP, in the spirit of Gahinet (1996):

1. ``Dhat``: zero when ``||D11|| < gamma``, else the least-squares
   ``-D12^+ D11 D21^+``; ``DD = D11 + D12 Dhat D21`` must satisfy ``||DD|| < gamma``, so
   that ``Gamma = [[-gamma I, DD^T], [DD, -gamma I]] < 0``; ``G = -Gamma^{-1} > 0``.
2. With the Schur complement on the ``(w, z)`` block the LMI is negative iff

   .. math::

      \begin{bmatrix} M_1 + H_1 G H_1^T & K_{21}^T + H_1 G H_2^T \\
                      K_{21} + H_2 G H_1^T & M_2 + H_2 G H_2^T \end{bmatrix} < 0,

   ``M1 = He(A Y + B2 Chat)``, ``H1 = [B1 + B2 Dhat D21, (C1 Y + D12 Chat)^T]``,
   ``M2 = He(X A + Bhat C2)``, ``H2 = [X B1 + Bhat D21, (C1 + D12 Dhat C2)^T]``,
   ``K21 = Ahat + (A + B2 Dhat C2)^T``. ``Ahat`` is free: ``K21 = -H2 G H1^T`` cancels
   the off-diagonal block, leaving two independent quadratic matrix inequalities.
3. ``Chat`` from the first, ``Q0 + He(Chat^T J) + Chat^T H Chat < 0`` with
   ``H = D12^T G_zz D12 >= 0``: the minimizer ``-H^+ J`` on the range of H and a high
   gain ``-rho P_0 J`` on its null space (``P_0`` the projector; singular D12), with
   ``rho`` twice the smallest that works (:func:`quadratic_gain`). By the projection
   lemma a solution exists iff (4.18) holds strictly; ``Bhat^T`` likewise from the
   second, iff (4.19) holds.

The controller then follows from :func:`lmihinf.lmi._reconstruct.reconstruct`. Every
step is a dense O(n^3) computation; the caller checks the change-of-variables LMI at the
result in floating point and verifies the closed loop independently.

References
----------
P. Gahinet, "Explicit controller formulas for LMI-based H-infinity synthesis",
Automatica 32(7):1007-1014, 1996 (the DOI is not cited: we could not check it here).

C. Scherer, P. Gahinet and M. Chilali, "Multiobjective output-feedback control via
LMI optimization", IEEE Trans. Automatic Control 42(7):896-911, 1997.
doi:10.1109/9.599969
"""

from __future__ import annotations

import numpy as np

__all__ = ["quadratic_gain", "explicit_variables"]

# relative eigenvalue level below which H (and the high-gain form) counts as singular
_RANK_RTOL = 1e-10
# rho is this multiple of the smallest high gain that makes the inequality strict
_GAIN_FACTOR = 2.0


def _sym(M):
    return 0.5 * (M + M.T)


def _split(M):
    w, V = np.linalg.eigh(_sym(M))
    keep = w > _RANK_RTOL * max(w[-1] if w.size else 0.0, np.finfo(float).tiny)
    return w[keep], V[:, keep], V[:, ~keep]


def _least_gain(Q1, K):
    """Smallest rho >= 0 with ``Q1 - rho K < 0`` (``K >= 0``), or None if none exists."""
    w, Vr, Vn = _split(K)
    Qnn = Vn.T @ Q1 @ Vn
    if Vn.shape[1] and not np.linalg.eigvalsh(_sym(Qnn))[-1] < 0:
        return None  # Q1 not negative on the null space of K: no gain helps
    if not Vr.shape[1]:
        return 0.0
    Qrr, Qrn = Vr.T @ Q1 @ Vr, Vr.T @ Q1 @ Vn
    schur = Qrr - Qrn @ np.linalg.solve(Qnn, Qrn.T) if Vn.shape[1] else Qrr
    d = 1.0 / np.sqrt(w)
    return max(float(np.linalg.eigvalsh(_sym(d[:, None] * schur * d[None, :]))[-1]), 0.0)


def quadratic_gain(Q0, J, H):
    """``Z`` with ``Q0 + He(Z^T J) + Z^T H Z < 0`` (``H >= 0``), or None.

    Parameters
    ----------
    Q0 : (n, n) ndarray, symmetric
    J : (m, n) ndarray
    H : (m, m) ndarray, symmetric positive semidefinite

    Returns
    -------
    Z : (m, n) ndarray or None
        ``-H^+ J`` (the minimizer in the Loewner order on the range of H) minus a high
        gain ``rho P_0 J`` on the null space of H; None when no Z exists.
    """
    w, Vr, Vn = _split(H)
    Hp = (Vr / w[None, :]) @ Vr.T
    Z = -Hp @ J
    Q1 = Q0 - J.T @ Hp @ J
    if Vn.shape[1]:
        P0J = Vn @ (Vn.T @ J)
        rho = _least_gain(Q1, 2.0 * J.T @ P0J)
        if rho is None:
            return None
        Z = Z - (_GAIN_FACTOR * rho if rho > 0 else 1.0) * P0J
    return Z


def explicit_variables(b, R, S, gamma):
    """``(Ahat, Bhat, Chat, Dhat)`` of the change of variables at ``X = S``, ``Y = R``.

    Parameters
    ----------
    b : dict
        Continuous-time plant blocks (D22 ignored; loop-shifted afterwards).
    R, S : (n, n) ndarray
        Strictly feasible for (4.18)-(4.20) at ``gamma``.
    gamma : float

    Returns
    -------
    tuple of ndarray or None
        None when a step has no solution (``||DD|| >= gamma``, or (R, S) not strictly
        feasible to working precision).
    """
    A, B1, B2, C1, C2 = b["A"], b["B1"], b["B2"], b["C1"], b["C2"]
    D11, D12, D21 = b["D11"], b["D12"], b["D21"]
    nu, ny, nw, nz = B2.shape[1], C2.shape[0], B1.shape[1], C1.shape[0]
    X, Y = S, R
    Dh = np.zeros((nu, ny))                                             # step 1
    if D11.size and not np.linalg.norm(D11, 2) < gamma:
        Dh = -np.linalg.pinv(D12) @ D11 @ np.linalg.pinv(D21)
    DD = D11 + D12 @ Dh @ D21
    if DD.size and not np.linalg.norm(DD, 2) < gamma:
        return None
    Gam = np.block([[-gamma * np.eye(nw), DD.T], [DD, -gamma * np.eye(nz)]])
    G = -np.linalg.inv(Gam)
    Gww, Gwz, Gzw, Gzz = G[:nw, :nw], G[:nw, nw:], G[nw:, :nw], G[nw:, nw:]
    Bw, CD = B1 + B2 @ Dh @ D21, C1 + D12 @ Dh @ C2
    H1 = np.hstack([Bw, Y @ C1.T])                                      # step 3, Chat
    Ch = quadratic_gain(A @ Y + Y @ A.T + H1 @ G @ H1.T,
                        B2.T + D12.T @ (Gzw @ Bw.T + Gzz @ C1 @ Y), D12.T @ Gzz @ D12)
    H2 = np.hstack([X @ B1, CD.T])                                      # step 3, Bhat
    Zb = quadratic_gain(X @ A + A.T @ X + H2 @ G @ H2.T,
                        C2 + D21 @ (Gww @ B1.T @ X + Gwz @ CD), D21 @ Gww @ D21.T)
    if Ch is None or Zb is None:
        return None
    Bh = Zb.T
    H1 = np.hstack([Bw, (C1 @ Y + D12 @ Ch).T])                         # step 2, Ahat
    H2 = np.hstack([X @ B1 + Bh @ D21, CD.T])
    Ah = -H2 @ G @ H1.T - (A + B2 @ Dh @ C2).T
    return Ah, Bh, Ch, Dh
