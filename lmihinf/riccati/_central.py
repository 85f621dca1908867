"""The central H-infinity controller of the general (D11 != 0, D22 != 0) problem.

Zhou, Doyle, Glover (1996), Robust and Optimal Control, Theorem 17.1 part (b) (the general
formulas of Glover-Doyle 1988), for the normalized plant with D22 = 0 and a feasible
gamma::

    D^11 = -D1121 D1111^T (gamma^2 I - D1111 D1111^T)^{-1} D1112 - D1122
    D^12 D^12^T = I - D1121 (gamma^2 I - D1111^T D1111)^{-1} D1121^T
    D^21^T D^21 = I - D1112^T (gamma^2 I - D1111 D1111^T)^{-1} D1112
    Z  = (I - gamma^{-2} Y_inf X_inf)^{-1}
    B^2 = Z (B2 + L12) D^12,        C^2 = -D^21 (C2 + F12)
    B^1 = -Z L2 + B^2 D^12^{-1} D^11,  C^1 = F2 + D^11 D^21^{-1} C^2
    A^  = A + B F + B^1 D^21^{-1} C^2

and the central controller is ``K0 = (A^, B^1, C^1, D^11)`` (the parameter Q = 0).
``F = [F11; F12; F2]`` and ``L = [L11, L12, L2]`` are partitioned like ``[w1; w2; u]`` and
``[z1, z2, y]``. A nonzero D22 is put back by the loop shift ``K = K0 (I + D22 K0)^{-1}``
(ZDG Sec. 17.2, loop shifting), and the input/output normalization is undone. D^21 enters
only through ``D^21^{-1} C^2 = -(C2 + F12)``, which is used as such, and A^ is formed
without its cancelling terms (:func:`_controller_a`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .._errors import AssumptionError
from ._hamiltonian import l2_offset
from ._ric import gains

__all__ = ["central_controller"]


def _chol_factor(M, lower):
    """Cholesky factor of a symmetric positive definite M (empty-safe)."""
    if M.size == 0:
        return M
    return sla.cholesky((M + M.T) / 2, lower=lower)


def _controller_a(A, B1a, B2, C2, F11, F12, F2, B1h, dB):
    """``A^ = A + B F + B^1 D^21^{-1} C^2`` without its cancelling terms.

    With ``D^21^{-1} C^2 = -(C2 + F12)``: ``A^ = A + B1a F11 + B2 F2 - B^1 C2 + (B1b - B^1)
    F12``. As written in ZDG 1996 Thm 17.1, ``B1b F12`` and ``B^1 F12`` cancel (exactly, for
    an S/KS design: Y_inf = 0, ``B^1 = B1b``) and leave ``eps |B1| |F12|`` in every row that
    B1 drives -- the weight states, whose block holds a W1^2 double pole at -1e-7 in
    entries of 1e-15 (tests/stress_synthesis.py's lag2/A=1e-8/W1^2/S/KS: the controller's
    copy of it moved to -1e-7 +- 2.2e-7 j and no backoff gave a verified controller).
    ``dB = B1b - B^1`` is formed in closed form, so the weight block of A^ is that of A.
    """
    return A + B1a @ F11 + B2 @ F2 - B1h @ C2 + dB @ F12


def central_controller(N, feas, settings):
    """Controller ``(Ak, Bk, Ck, Dk)`` in the user's u/y coordinates (state of K arbitrary).

    Parameters
    ----------
    N : NormalizedPlant
    feas : Feasibility
        A feasible test result (carries X, Y at ``feas.gamma``; F, L from :func:`._ric.gains`).

    Raises
    ------
    AssumptionError
        The D22 loop shift is ill posed (``I + D^11 D22`` singular).
    """
    g2 = feas.gamma ** 2
    X, Y = feas.X, feas.Y
    F, L = gains(N, feas)
    A, B1, B2, C2 = N.A, N.B1, N.B2, N.C2
    n, nw, nu, ny = A.shape[0], B1.shape[1], B2.shape[1], C2.shape[0]
    nz = N.C1.shape[0]
    D1111, D1112, D1121, D1122 = N.d11_blocks()
    r, c = nz - nu, nw - ny
    if r > 0:
        G1 = g2 * np.eye(r) - D1111 @ D1111.T                     # gamma^2 I - D1111 D1111^T
        D11h = -D1121 @ D1111.T @ np.linalg.solve(G1, D1112) - D1122
    else:
        D11h = -D1122
    if c > 0:
        G2 = g2 * np.eye(c) - D1111.T @ D1111
        D12h = _chol_factor(np.eye(nu) - D1121 @ np.linalg.solve(G2, D1121.T), lower=True)
    else:
        D12h = np.eye(nu)
    F11, F12, F2 = F[:c], F[c:nw], F[nw:]
    L12 = L[:, nz - nu:nz]
    Zinv = np.eye(n) - (Y @ X) / g2
    B2h = np.linalg.solve(Zinv, (B2 + L12) @ D12h)
    # B1b - B^1 = Z (B1b + L2 - gamma^-2 Y X B1b) - B^2 D^12^{-1} D^11, with B1b + L2 in
    # closed form (._hamiltonian.l2_offset): see _controller_a
    B1b = B1[:, c:]
    dB = (np.linalg.solve(Zinv, l2_offset(B1, N.C1, C2, N.D11, Y, g2) - Y @ (X @ B1b) / g2)
          - B2h @ np.linalg.solve(D12h, D11h))
    B1h = B1b - dB
    C1h = F2 - D11h @ (C2 + F12)           # D^21^{-1} C^2 = -(C2 + F12)
    Ah = _controller_a(A, B1[:, :c], B2, C2, F11, F12, F2, B1h, dB)
    Ak, Bk, Ck, Dk = Ah, B1h, C1h, D11h
    D22 = N.D22
    if np.any(D22):
        # u~ = K0 (y~ - D22 u~)  =>  K = K0 (I + D22 K0)^{-1}
        M = np.eye(nu) + Dk @ D22
        rc = 1.0 / np.linalg.cond(M)
        if rc < settings.rank_rtol:
            raise AssumptionError(
                f"the D22 loop shift is ill posed: I + Dk D22 is singular (reciprocal condition "
                f"number {rc:.2e}) for the central controller's Dk at gamma = {feas.gamma:.6g}")
        MCk = np.linalg.solve(M, Ck)
        Ak = Ak - Bk @ D22 @ MCk
        Bk = np.linalg.solve((np.eye(ny) + D22 @ Dk).T, Bk.T).T
        Ck = MCk
        Dk = np.linalg.solve(M, Dk)
    # back to the user's coordinates: u = Tu u~, y~ = Ty y
    return Ak, Bk @ N.Ty, N.Tu @ Ck, N.Tu @ Dk @ N.Ty
