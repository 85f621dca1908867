r"""The gamma-optimal problem: Gahinet-Apkarian elimination LMIs in (R, S), gamma linear.

Continuous time (Gahinet and Apkarian 1994, Theorem 4.3, LMIs (4.18)-(4.20)), for a
plant with ``D22 = 0``: a stabilizing controller with ``||Tzw||_inf < gamma`` exists iff
there are symmetric R, S with

.. math::

    \begin{bmatrix} N_R & 0 \\ 0 & I \end{bmatrix}^T
    \begin{bmatrix} A R + R A^T & R C_1^T & B_1 \\ C_1 R & -\gamma I & D_{11} \\
                    B_1^T & D_{11}^T & -\gamma I \end{bmatrix}
    \begin{bmatrix} N_R & 0 \\ 0 & I \end{bmatrix} < 0,      \qquad (4.18)

    \begin{bmatrix} N_S & 0 \\ 0 & I \end{bmatrix}^T
    \begin{bmatrix} A^T S + S A & S B_1 & C_1^T \\ B_1^T S & -\gamma I & D_{11}^T \\
                    C_1 & D_{11} & -\gamma I \end{bmatrix}
    \begin{bmatrix} N_S & 0 \\ 0 & I \end{bmatrix} < 0,      \qquad (4.19)

    \begin{bmatrix} R & I \\ I & S \end{bmatrix} \ge 0,      \qquad (4.20)

with ``N_R`` a basis of the null space of ``[B2^T, D12^T]`` and ``N_S`` one of
``[C2, D21]``. Discrete time (ibid., Theorem 5.3) replaces the (1,1) and middle blocks:
``A R A^T - R``, ``A R C1^T``, ``-gamma I + C1 R C1^T`` in (4.18) and ``A^T S A - S``,
``A^T S B1``, ``-gamma I + B1^T S B1`` in (4.19).

gamma enters linearly, so ``min gamma`` over these LMIs is one SDP. The strict
inequalities are posed non-strictly: the infimum is the same (the strict set is dense in
the non-strict one when non-empty), and the infimum is what we want -- for singular
problems it is not attained.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ._linalg import min_eig, null_basis
from ._solve import SolveInfo, solve

__all__ = ["Elimination", "elimination_lmis", "solve_elimination", "solve_center"]


def _projections(b, rank_rtol, sparse=True):
    # any basis of the null spaces will do (a congruence); the sparse one keeps the
    # affine maps R -> LR, S -> LS sparse for the solver's KKT factorization
    NR = null_basis(np.hstack([b["B2"].T, b["D12"].T]), rank_rtol, sparse)
    NS = null_basis(np.hstack([b["C2"], b["D21"]]), rank_rtol, sparse)
    TR = sla.block_diag(NR, np.eye(b["B1"].shape[1]))
    TS = sla.block_diag(NS, np.eye(b["C1"].shape[0]))
    return TR, TS


def _lmi_R(b, dt, R, g, TR, bmat, eye):
    """The projected LMI (4.18) (its discrete analogue for dt > 0), ``<= 0`` when feasible."""
    A, B1, C1, D11 = b["A"], b["B1"], b["C1"], b["D11"]
    nw, nz = B1.shape[1], C1.shape[0]
    if dt > 0:
        MR = bmat([[A @ R @ A.T - R, A @ R @ C1.T, B1],
                   [C1 @ R @ A.T, C1 @ R @ C1.T - g * eye(nz), D11],
                   [B1.T, D11.T, -g * eye(nw)]])
    else:
        MR = bmat([[A @ R + R @ A.T, R @ C1.T, B1],
                   [C1 @ R, -g * eye(nz), D11],
                   [B1.T, D11.T, -g * eye(nw)]])
    return TR.T @ MR @ TR


def _lmi_S(b, dt, S, g, TS, bmat, eye):
    """The projected LMI (4.19) (its discrete analogue for dt > 0), ``<= 0`` when feasible."""
    A, B1, C1, D11 = b["A"], b["B1"], b["C1"], b["D11"]
    nw, nz = B1.shape[1], C1.shape[0]
    if dt > 0:
        MS = bmat([[A.T @ S @ A - S, A.T @ S @ B1, C1.T],
                   [B1.T @ S @ A, B1.T @ S @ B1 - g * eye(nw), D11.T],
                   [C1, D11, -g * eye(nz)]])
    else:
        MS = bmat([[A.T @ S + S @ A, S @ B1, C1.T],
                   [B1.T @ S, -g * eye(nw), D11.T],
                   [C1, D11, -g * eye(nz)]])
    return TS.T @ MS @ TS


def elimination_lmis(b, dt, R, S, g, TR, TS, bmat, eye):
    """The three matrices of (4.18)-(4.20) (their discrete analogues for dt > 0).

    Works on numbers (``bmat=np.block``) and on cvxpy expressions (``bmat=cp.bmat``).
    Returns ``(LR, LS, coupling)``; feasibility is ``LR <= 0, LS <= 0, coupling >= 0``.
    """
    n = b["A"].shape[0]
    coupling = bmat([[R, eye(n)], [eye(n), S]])
    return _lmi_R(b, dt, R, g, TR, bmat, eye), _lmi_S(b, dt, S, g, TS, bmat, eye), coupling


@dataclass(frozen=True)
class Elimination:
    """One solve of the gamma-optimal elimination SDP, in the units of the blocks solved.

    Attributes
    ----------
    gamma : float or None
        The primal value (None without an iterate).
    R, S : (n, n) ndarray or None
        The primal certificates.
    info : SolveInfo
    margins : dict
        Smallest eigenvalues of ``-LR``, ``-LS`` and of the coupling at the iterate.
    ZR, ZS : ndarray or None
        The solver's dual matrices of the projected LMIs (4.18), (4.19).
    TR, TS : ndarray
        The projections used (``diag(N_R, I)``, ``diag(N_S, I)``).
    """

    gamma: float | None
    R: np.ndarray | None
    S: np.ndarray | None
    info: SolveInfo
    margins: dict
    ZR: np.ndarray | None
    ZS: np.ndarray | None
    TR: np.ndarray
    TS: np.ndarray

    @property
    def ok(self):
        """True only for an iterate with status ``optimal``."""
        return self.info.ok and self.gamma is not None


def solve_elimination(b, dt, settings, sparse=True, defaults=False):
    """min gamma subject to (4.18)-(4.20) on plant blocks ``b`` (D22 ignored).

    Parameters
    ----------
    b : dict
        Plant blocks (scaled or not).
    dt : float
    settings : lmihinf.Settings
    sparse : bool
        Null-space bases with an identity block (faster) or orthonormal ones (see
        :func:`lmihinf.lmi._linalg.null_basis`).
    defaults : bool
        Clarabel at its default tolerances (the plain formulation) instead of
        ``settings.lmi_eps``.

    Returns
    -------
    Elimination
    """
    t0 = time.perf_counter()
    g = cp.Variable()
    R, S, LR, LS, Cp, TR, TS = _posed(b, dt, g, settings, sparse)
    # No bound on R, S (measured: a bound of 1e8 per state, large enough not to bias
    # gamma, makes Clarabel start far from the solution and stop with NumericalError on
    # random plants; a tighter one biases gamma upward on stiff plants).
    cons = [_sym(LR) << 0, _sym(LS) << 0, Cp >> 0]
    prob = cp.Problem(cp.Minimize(g), cons)
    info = solve(prob, settings, build_time=time.perf_counter() - t0, defaults=defaults)
    if R.value is None or g.value is None:
        return Elimination(None, None, None, info, {}, None, None, TR, TS)
    gv = float(g.value)
    Rv, Sv, (mR, mS, mC) = _evaluated(b, dt, R, S, gv, TR, TS)
    margins = dict(elimination_R=mR, elimination_S=mS, coupling_RS=mC)
    duals = [None if c.dual_value is None else np.asarray(c.dual_value, float) for c in cons[:2]]
    return Elimination(gv, Rv, Sv, info, margins, duals[0], duals[1], TR, TS)


def solve_center(b, dt, gamma, cap, settings, sparse=False, keep=None):
    """The most interior (R, S) of (4.18)-(4.20) at the fixed level ``gamma``.

    ``max t`` subject to ``LR <= -t I``, ``LS <= -t I``, ``[[R, I], [I, S]] >= t I`` and
    ``t <= cap`` (the cap keeps the problem bounded without a bound on R, S, which would
    bias the point on stiff plants). With ``keep=("R", R0)`` (or ``("S", S0)``) that
    certificate is fixed and only the other one is centered: half the unknowns, and one
    projected LMI instead of two (the fixed one's margin is evaluated, not optimized).
    The iterate is a construction aid, never a certificate: the caller checks its
    margins in floating point.

    Returns
    -------
    (R, S, margins, info)
        ``margins`` the smallest eigenvalues of ``-LR``, ``-LS`` and of the coupling at
        the returned point, evaluated in floating point (None without an iterate).
    """
    t0 = time.perf_counter()
    t = cp.Variable()
    R, S, LR, LS, Cp, TR, TS = _posed(b, dt, gamma, settings, sparse, keep)
    cons = [Cp >> t * np.eye(Cp.shape[0]), t <= cap]
    for name, L in (("R", LR), ("S", LS)):
        if keep is None or keep[0] != name:
            cons.append(_sym(L) << -t * np.eye(L.shape[0]))
    info = solve(cp.Problem(cp.Maximize(t), cons), settings, build_time=time.perf_counter() - t0)
    if R.value is None or S.value is None:
        return None, None, None, info
    Rv, Sv, (mR, mS, mC) = _evaluated(b, dt, R, S, gamma, TR, TS)
    return Rv, Sv, dict(center_R=mR, center_S=mS, center_coupling=mC), info


def scaled_optimum(b, dt, R, S, gamma_cert, gamma, settings, sparse=True):
    """``(c R, c S)`` with ``c = gamma / gamma_cert`` and its margins at ``gamma``.

    Continuous time: if ``(R, S)`` satisfies (4.18)-(4.20) at ``gamma_cert``, the
    congruence ``diag(sqrt(c) I, sqrt(c) I, I / sqrt(c))`` (it commutes with the
    projections) maps (4.18) to (4.18) at ``(c R, c gamma)`` minus ``(c - 1/c) gamma`` on
    the ``w`` block (likewise (4.19)), and ``[[c R, I], [I, c S]] > 0`` for ``c > 1``: the
    gamma-optimal certificates, scaled, are feasible at the design level, with no SDP.
    Whether strictly is decided by their margins, evaluated in floating point (as for
    :func:`solve_center`). Returns ``(R, S, margins)``.
    """
    c = gamma / gamma_cert
    TR, TS = _projections(b, settings.rank_rtol, sparse)
    Rc, Sc = c * _sym(R), c * _sym(S)
    LRv, LSv, Cv = elimination_lmis(b, dt, Rc, Sc, gamma, TR, TS, np.block, np.eye)
    return Rc, Sc, dict(center_R=min_eig(-LRv), center_S=min_eig(-LSv), center_coupling=min_eig(Cv))


def _sym(M):
    return 0.5 * (M + M.T)  # exact symmetry of the cone arguments


def _posed(b, dt, gamma, settings, sparse, keep=None):
    """The variables R, S and the expressions (4.18)-(4.20) at ``gamma`` (a number or a
    cvxpy variable), with the projections used; ``keep=(name, value)`` makes R or S a
    constant (a cvxpy Constant, whose ``.value`` reads like a variable's)."""
    n = b["A"].shape[0]
    TR, TS = _projections(b, settings.rank_rtol, sparse)
    fixed = {} if keep is None else {keep[0]: cp.Constant(_sym(keep[1]))}
    R = fixed.get("R", cp.Variable((n, n), symmetric=True))
    S = fixed.get("S", cp.Variable((n, n), symmetric=True))
    LR, LS, Cp = elimination_lmis(b, dt, R, S, gamma, TR, TS, cp.bmat, np.eye)
    return R, S, LR, LS, Cp, TR, TS


def _evaluated(b, dt, R, S, gamma, TR, TS):
    """The solved R, S (symmetrized) and the smallest eigenvalues of ``-LR``, ``-LS`` and
    of the coupling there, in floating point."""
    Rv, Sv = _sym(R.value), _sym(S.value)
    LRv, LSv, Cv = elimination_lmis(b, dt, Rv, Sv, gamma, TR, TS, np.block, np.eye)
    return Rv, Sv, (min_eig(-LRv), min_eig(-LSv), min_eig(Cv))
