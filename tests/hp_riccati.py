r"""High-precision reference for the optimal H-infinity level, independent of lmihinf.

The float blocks of the plant are converted exactly to mpmath numbers and the
Glover-Doyle existence conditions are decided at ``dps`` digits (default 50) in their
general, normalization-free form (Glover and Doyle 1988, Thm. 3; Safonov, Limebeer and
Chiang 1989): with ``D1. = [D11, D12]``, ``D.1 = [D11; D21]``, ``B = [B1, B2]``,
``C = [C1; C2]``,

    R  = D1.^T D1. - diag(gamma^2 I_w, 0),   Rt = D.1 D.1^T - diag(gamma^2 I_z, 0),
    H  = [[A, 0], [-C1^T C1, -A^T]] - [[B], [-C1^T D1.]] R^-1 [D1.^T C1, B^T],
    J  = [[A^T, 0], [-B1 B1^T, -A]] - [[C^T], [-B1 D.1^T]] Rt^-1 [D.1 B1^T, C],

a stabilizing controller with ``||F_l(P, K)||_inf < gamma`` exists iff

(i)   ``gamma > ||(I - D12 D12^+) D11||`` and ``gamma > ||D11 (I - D21^+ D21)||`` (the
      parts of D11 no controller can reach),
(ii)  H has no eigenvalue on the imaginary axis and its stable invariant subspace
      ``[U1; U2]`` has ``U1`` invertible, ``X = U2 U1^-1 >= 0``,
(iii) the same for J, ``Y >= 0``,
(iv)  ``rho(X Y) < gamma^2``.

The blocks enter unnormalized: R and Rt carry D12 and D21 of any full rank, and every
quantity is invariant under the unitary / invertible changes of z, w, u, y that a
normalization would make. Discrete plants are mapped by the bilinear transform
``z = (1 + s)/(1 - s)`` (exact, at ``dps`` digits), which preserves the norm and
stability of every closed loop. :func:`hp_gamma_opt` bisects on gamma over these tests.

This is a textbook formulation in high precision, not a proof: the eigenvector basis of
the stable subspace assumes simple (or at least non-defective) eigenvalues, and the
on-axis / semidefiniteness decisions use thresholds far below the float data's own
resolution (``10^(-dps/2)`` relative).

D22 does not enter (a loop shift, Glover and Doyle 1988, Sec. 5).

References
----------
K. Glover and J. C. Doyle, "State-space formulae for all stabilizing controllers that
satisfy an H-infinity norm bound and relations to risk sensitivity", Systems & Control
Letters 11(3):167-172, 1988. doi:10.1016/0167-6911(88)90055-2

M. G. Safonov, D. J. N. Limebeer and R. Y. Chiang, "Simplifying the H-infinity theory via
loop-shifting, matrix-pencil and descriptor concepts", Int. J. Control 50(6):2467-2488,
1989. doi:10.1080/00207178908953510
"""

from __future__ import annotations

import mpmath as mp
import numpy as np

__all__ = ["hp_feasible", "hp_gamma_opt"]


def _mp(M):
    M = np.atleast_2d(np.asarray(M, float))
    return mp.matrix([[mp.mpf(float(x)) for x in row] for row in M]) if M.size else mp.zeros(*M.shape)


def _blocks(A, B1, B2, C1, C2, D11, D12, D21, dt):
    A, B1, B2, C1, C2, D11, D12, D21 = (_mp(M) for M in (A, B1, B2, C1, C2, D11, D12, D21))
    if dt > 0:  # the bilinear image, at dps digits
        n = A.rows
        M = A + mp.eye(n)
        Mi = M ** -1
        s2 = mp.sqrt(2)
        Ac = Mi * (A - mp.eye(n))
        B1c, B2c = s2 * Mi * B1, s2 * Mi * B2
        C1c, C2c = s2 * C1 * Mi, s2 * C2 * Mi
        D11c = D11 - C1 * Mi * B1
        D12c = D12 - C1 * Mi * B2
        D21c = D21 - C2 * Mi * B1
        return Ac, B1c, B2c, C1c, C2c, D11c, D12c, D21c
    return A, B1, B2, C1, C2, D11, D12, D21


def _hstack(*Ms):
    rows = Ms[0].rows
    out = mp.zeros(rows, sum(M.cols for M in Ms))
    c = 0
    for M in Ms:
        for i in range(rows):
            for j in range(M.cols):
                out[i, c + j] = M[i, j]
        c += M.cols
    return out


def _vstack(*Ms):
    return _hstack(*(M.T for M in Ms)).T


def _norm2(M):
    if M.rows == 0 or M.cols == 0:
        return mp.mpf(0)
    ev = mp.eigsy(M.T * M, eigvals_only=True)
    return mp.sqrt(max(max(ev), 0))


def _perp(D, side):
    """``I - D D^+`` (side "left", D tall) or ``I - D^+ D`` (side "right", D wide)."""
    if side == "left":
        return mp.eye(D.rows) - D * (D.T * D) ** -1 * D.T
    return mp.eye(D.cols) - D.T * (D * D.T) ** -1 * D


def _ric(H, n, tol):
    """``X`` of the stable invariant subspace of the 2n x 2n Hamiltonian H, or None."""
    E, V = mp.eig(H)
    scale = mp.mnorm(H, 1)
    stable = [i for i in range(2 * n) if mp.re(E[i]) < -tol * scale]
    if len(stable) != n or any(abs(mp.re(E[i])) <= tol * scale for i in range(2 * n)):
        return None
    U = mp.matrix(2 * n, n)
    for k, i in enumerate(stable):
        for r in range(2 * n):
            U[r, k] = V[r, i]
    U1 = U[0:n, 0:n]
    U2 = U[n:2 * n, 0:n]
    try:
        X = U2 * U1 ** -1
    except ZeroDivisionError:
        return None
    Xr = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            Xr[i, j] = mp.re(X[i, j] + X[j, i]) / 2
    return Xr


def hp_feasible(plant, gamma, dps=50):
    """Whether the Glover-Doyle conditions (i)-(iv) hold at ``gamma`` (see the module
    docstring). ``plant``: a dict of the float blocks ``A, B1, B2, C1, C2, D11, D12,
    D21`` and ``dt``."""
    with mp.workdps(dps):
        A, B1, B2, C1, C2, D11, D12, D21 = _blocks(*(plant[k] for k in (
            "A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")), plant.get("dt", 0.0))
        g = mp.mpf(gamma)
        n, nw, nz = A.rows, B1.cols, C1.rows
        tol = mp.mpf(10) ** (-dps // 2)
        if not (g > _norm2(_perp(D12, "left") * D11) and g > _norm2(D11 * _perp(D21, "right"))):
            return False
        D1 = _hstack(D11, D12)
        Dc1 = _vstack(D11, D21)
        B = _hstack(B1, B2)
        C = _vstack(C1, C2)
        R = D1.T * D1
        for i in range(nw):
            R[i, i] -= g ** 2
        Rt = Dc1 * Dc1.T
        for i in range(nz):
            Rt[i, i] -= g ** 2
        H = _vstack(_hstack(A, mp.zeros(n, n)), _hstack(-C1.T * C1, -A.T)) \
            - _vstack(B, -C1.T * D1) * R ** -1 * _hstack(D1.T * C1, B.T)
        J = _vstack(_hstack(A.T, mp.zeros(n, n)), _hstack(-B1 * B1.T, -A)) \
            - _vstack(C.T, -B1 * Dc1.T) * Rt ** -1 * _hstack(Dc1 * B1.T, C)
        X, Y = _ric(H, n, tol), _ric(J, n, tol)
        if X is None or Y is None:
            return False
        for M in (X, Y):
            ev = mp.eigsy(M, eigvals_only=True)
            if min(ev) < -tol * max(mp.mnorm(M, 1), 1):
                return False
        E = mp.eig(X * Y, left=False, right=False)
        rho = max(abs(e) for e in (E[0] if isinstance(E, tuple) else E))
        return bool(rho < g ** 2)


def hp_gamma_opt(plant, lo, hi, rtol=1e-11, dps=50):
    """The optimal level by bisection on :func:`hp_feasible`, from a bracket.

    ``lo`` must be infeasible and ``hi`` feasible (both are checked: ValueError
    otherwise). Returns ``(lo, hi)`` with ``hi - lo <= rtol * hi``.
    """
    if hp_feasible(plant, lo, dps) or not hp_feasible(plant, hi, dps):
        raise ValueError(f"not a bracket: [{lo!r}, {hi!r}]")
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if hp_feasible(plant, mid, dps):
            hi = mid
        else:
            lo = mid
    return lo, hi
