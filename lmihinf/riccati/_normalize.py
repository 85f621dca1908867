"""Normalization of a regular plant to D12 = [0; I], D21 = [0, I] (Glover-Doyle form).

Zhou, Doyle, Glover (1996), Robust and Optimal Control, Sec. 17.2 (loop shifting and the
scaling to the normalized form assumed by Theorem 17.1): with the singular value
decompositions

    D12 = U12 [S12; 0] V12^T,     D21 = U21 [S21, 0] V21^T

the input/output changes ``u = V12 S12^{-1} u~``, ``y~ = S21^{-1} U21^T y`` and the
orthogonal rotations ``z~ = Uz^T z``, ``w = Vw w~`` (which leave ||Tzw||_inf unchanged)
bring D12 to ``[0; I]`` and D21 to ``[0, I]``. The states are first brought to real Schur
coordinates of A between two diagonal scalings (LAPACK gebal, exact powers of 2):
``x = diag(s1) Q diag(s2) x~`` (:func:`_state_coordinates`), so that the Hamiltonians of
widely scaled plants are computed accurately and one transfer function gives the same
Riccati data in any realization.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import schur as real_schur

from .._balance import io_scaling

from .._errors import AssumptionError
from .._norms import norm2
from ._assumptions import LMI_HINT

__all__ = ["NormalizedPlant", "normalize"]

_TINY = np.finfo(float).tiny


@dataclass(frozen=True)
class NormalizedPlant:
    """Plant data in normalized coordinates and the maps back to the user's coordinates.

    Attributes
    ----------
    A, B1, B2, C1, C2, D11, D22 : ndarray
        Normalized blocks (D12 = [0; I], D21 = [0, I] implicitly).
    S, Si : (nx, nx) ndarray
        State transformation ``x = S x~`` (:func:`_state_coordinates`) and its inverse.
    Tu : (nu, nu) ndarray
        ``u = Tu u~``.
    Ty : (ny, ny) ndarray
        ``y~ = Ty y``.
    parrott : float
        The Parrott lower bound ``max(||[D1111, D1112]||, ||[D1111; D1121]||)`` on gamma
        (condition (i) of ZDG Theorem 17.1; Parrott's theorem, ZDG Sec. 2.11).
    stretch : tuple of float
        ``(||B2|| ||C1|| / ||A||, ||C2|| ||B1|| / ||A||)`` of the normalized data: how far
        the division by D12's (D21's) singular values has stretched the X_inf (Y_inf)
        Hamiltonian; above :data:`lmihinf.riccati._pencil.STRETCH_LIMIT` that solution
        comes from the extended pencil.
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D22: np.ndarray
    S: np.ndarray
    Si: np.ndarray
    Tu: np.ndarray
    Ty: np.ndarray
    parrott: float
    stretch: tuple = (1.0, 1.0)

    @property
    def nx(self):
        return self.A.shape[0]

    def user_X(self, Xn):
        """``X`` of the user's coordinates from ``X~`` (a form on x~): ``S^{-T} X~ S^{-1}``."""
        return self.Si.T @ Xn @ self.Si

    def user_Y(self, Yn):
        """``Y`` of the user's coordinates from ``Y~`` (a form on the dual): ``S Y~ S^T``."""
        return self.S @ Yn @ self.S.T

    def d11_blocks(self):
        """``D1111, D1112, D1121, D1122``: rows split (nz - nu, nu), columns (nw - ny, ny)."""
        r = self.C1.shape[0] - self.B2.shape[1]
        c = self.B1.shape[1] - self.C2.shape[0]
        D = self.D11
        return D[:r, :c], D[:r, c:], D[r:, :c], D[r:, c:]


def _rank_error(name, shape, smin, smax, scale, tol, kind, meaning):
    return AssumptionError(
        f"{name} has {kind} (shape {shape}; smallest singular value {smin:.3e}, largest {smax:.3e}, "
        f"D-data scale {scale:.3e}, rank tolerance {tol:.3e}): {meaning}. The Riccati (Glover-Doyle) "
        f"method requires it; {LMI_HINT}.")


def normalize(P, settings, schur=True):
    """Normalize a continuous-time GeneralizedPlant (or its bilinear image).

    Parameters
    ----------
    P : GeneralizedPlant
    settings : Settings
        ``rank_rtol`` decides the ranks of D12 and D21 relative to the largest D block
        (as :func:`lmihinf.check_assumptions` does).
    schur : bool
        The states in Schur coordinates (:func:`_state_coordinates`); False: the diagonal
        balancing alone (the controller's second coordinates, see
        :func:`lmihinf.riccati.synthesize`).

    Returns
    -------
    NormalizedPlant

    Raises
    ------
    AssumptionError
        D12 without full column rank or D21 without full row rank (naming the matrix).
    """
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (np.array(M, dtype=float) for M in P)
    nw, nu, nz, ny = P.nw, P.nu, P.nz, P.ny
    # the same scale as lmihinf.check_assumptions: the largest D block
    scale = max([norm2(M) for M in (D11, D12, D21, D22)] + [_TINY])
    tol = settings.rank_rtol * scale
    if nz < nu:
        raise _rank_error("D12", D12.shape, 0.0, 0.0, scale, tol, "fewer rows than columns (nz < nu)",
                          "some control directions do not appear in z at all, so the cost puts no "
                          "bound on them (singular control problem)")
    if nw < ny:
        raise _rank_error("D21", D21.shape, 0.0, 0.0, scale, tol, "fewer columns than rows (nw < ny)",
                          "some measurements are noise-free (singular filtering problem)")
    U12, S12, V12t = np.linalg.svd(D12)
    if S12[-1] <= tol:
        raise _rank_error("D12", D12.shape, S12[-1], S12[0], scale, tol, "no full column rank",
                          "some control directions are not penalized directly in z (singular "
                          "control problem)")
    U21, S21, V21t = np.linalg.svd(D21)
    if S21[-1] <= tol:
        raise _rank_error("D21", D21.shape, S21[-1], S21[0], scale, tol, "no full row rank",
                          "some measurements are not corrupted by noise directly (singular "
                          "filtering problem)")
    S, Si, A, (B1, B2), (C1, C2) = _state_coordinates(A, (B1, B2), (C1, C2), schur)
    # D12 = U12[:, :nu] S12 V12^T: u = V12 S12^{-1} u~, z~ = [U12[:, nu:], U12[:, :nu]]^T z
    Uz = np.hstack([U12[:, nu:], U12[:, :nu]])
    Tu = V12t.T / S12[None, :]
    # D21 = U21 S21 V21[:, :ny]^T: y~ = S21^{-1} U21^T y, w = [V21[:, ny:], V21[:, :ny]] w~
    Vw = np.hstack([V21t.T[:, ny:], V21t.T[:, :ny]])
    Ty = U21.T / S21[:, None]
    B1n, B2n = B1 @ Vw, B2 @ Tu
    C1n, C2n = Uz.T @ C1, Ty @ C2
    D11n = Uz.T @ D11 @ Vw
    D22n = Ty @ D22 @ Tu
    r, c = nz - nu, nw - ny
    parrott = 0.0
    if r > 0:
        parrott = max(parrott, norm2(D11n[:r, :]))
    if c > 0:
        parrott = max(parrott, norm2(D11n[:, :c]))
    a = max(norm2(A), _TINY)
    stretch = (norm2(B2n) * norm2(C1n) / a, norm2(C2n) * norm2(B1n) / a)
    return NormalizedPlant(A=A, B1=B1n, B2=B2n, C1=C1n, C2=C2n, D11=D11n, D22=D22n, S=S, Si=Si,
                           Tu=Tu, Ty=Ty, parrott=float(parrott), stretch=tuple(map(float, stretch)))


def _balanced(A, Bs, Cs):
    """Diagonal scaling ``x = diag(s) x'`` (exact powers of 2) balancing A together with
    the input and output maps: ``(s, A', Bs', Cs')``."""
    s = io_scaling(A, Bs, Cs)
    return (s, A * (1.0 / s)[:, None] * s[None, :], tuple(B / s[:, None] for B in Bs),
            tuple(C * s[None, :] for C in Cs))


def _state_coordinates(A, Bs, Cs, schur=True):
    """The Riccati method's state coordinates: ``x = S x~`` with ``S = diag(s1) Q diag(s2)``,
    Q the real Schur vectors of the balanced A (``schur=False``: ``S = diag(s1)``);
    returns ``(S, S^{-1}, A~, Bs~, Cs~)``.

    Why Schur coordinates: a similar realization of a plant with a defective weight pole
    (tests/stress_synthesis.py, lag3/A=1e-4/W1^2/SKS/similar: a double pole at -1e-3 that
    double precision splits into -1e-3 +- 7e-4j in those coordinates) gave a gamma_opt
    6.6e-6 below the 50-digit optimum of its data, against 5.5e-9 in Schur coordinates
    (the trace and determinant of the pole pair, which the transfer function depends on,
    are well conditioned; its split is not, and the dense rounding of the similar
    realization's Hamiltonians had moved it); tests/test_hp_optimum.py. The balancing
    before the Schur form keeps the small eigenvalues of a badly scaled A accurate, the
    one after it scales the triangular factor's off-diagonal part.
    """
    nx = A.shape[0]
    if nx == 0:
        return np.eye(0), np.eye(0), A, Bs, Cs
    s1, A, Bs, Cs = _balanced(A, Bs, Cs)
    if not schur:
        return np.diag(s1), np.diag(1.0 / s1), A, Bs, Cs
    T, Q = real_schur(A, output="real")
    Bs, Cs = tuple(Q.T @ B for B in Bs), tuple(C @ Q for C in Cs)
    s2, T, Bs, Cs = _balanced(T, Bs, Cs)
    # S^{-1} = diag(s2)^{-1} Q^T diag(s1)^{-1} (Q orthogonal to round-off)
    return s1[:, None] * Q * s2[None, :], (1.0 / s2)[:, None] * Q.T * (1.0 / s1)[None, :], T, Bs, Cs
