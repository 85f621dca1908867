r"""The continuous-time controller LMI with ``A_hat`` eliminated: two small blocks, not one large one.

The change-of-variables LMI of Scherer, Gahinet and Chilali (1997, Sec. IV-A; see
:mod:`lmihinf.lmi._change_of_variables`) has a ``(2n + nw + nz)``-square block and
``2 n^2`` more unknowns than the elimination SDP; Clarabel's cost per iteration grows like
the sixth power of the size of its blocks (the dense factorization of their
``d (d + 1) / 2`` entries; ``benchmarks/results/lmi_controller_step.json``: 49 s for the
full LMI against 9.7 s for this one on a random 36-state plant, in one run). With
``D_hat = 0`` it splits exactly. A Schur complement on its last two block rows, with
``Q = [[-gamma I, D11^T], [D11, -gamma I]]``, shows that ``A_hat`` only enters the (2,1)
block of the complement, which vanishes for

.. math::

    \hat A = -A^T + [X B_1 + \hat B D_{21},\ C_1^T]\, Q^{-1}
             \begin{bmatrix} B_1^T \\ C_1 Y + D_{12} \hat C \end{bmatrix};

what is left is block diagonal, so the LMI holds for some ``A_hat`` (and then for this
one) if and only if ``[[Y, I], [I, X]] > 0`` and

.. math::

    \begin{bmatrix} \mathrm{He}(A Y + B_2 \hat C) & B_1 & (C_1 Y + D_{12} \hat C)^T \\
    B_1^T & -\gamma I & D_{11}^T \\ C_1 Y + D_{12} \hat C & D_{11} & -\gamma I
    \end{bmatrix} < 0, \qquad
    \begin{bmatrix} \mathrm{He}(X A + \hat B C_2) & X B_1 + \hat B D_{21} & C_1^T \\
    (X B_1 + \hat B D_{21})^T & -\gamma I & D_{11}^T \\ C_1 & D_{11} & -\gamma I
    \end{bmatrix} < 0,

a state-feedback LMI in ``(Y, C_hat)`` and a filter LMI in ``(X, B_hat)``, each
``(n + nw + nz)``-square. By the projection lemma (Gahinet and Apkarian 1994,
Lemma 3.1) they are feasible for given ``Y``, ``X`` exactly when ``Y = R``, ``X = S``
satisfy the elimination LMIs (4.18), (4.19): this problem is feasible at every level
above ``gamma_opt`` and yields a strictly proper controller (``D_K = 0``).

It is solved for its most interior point in unknowns normalized by the elimination
certificates, ``Y = Lr Yt Lr^T``, ``X = Ls Xt Ls^T`` (``R = Lr Lr^T``, ``S = Ls Ls^T``),
in the state coordinates where that normalization is a congruence (``x = Lr xt`` for
the state-feedback block, ``x = Ls^{-T} xt`` for the filter block), so the margin is
relative, as in :func:`lmihinf.lmi._change_of_variables.solve_change_of_variables`.
:func:`solve_sequential` solves the same LMI in two SDPs without the ``2n``-square
coupling block (one certificate fixed at a time), :func:`solve_decoupled` jointly.
"""

from __future__ import annotations

import dataclasses
import time

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ._change_of_variables import cov_lmis
from ._linalg import min_eig
from ._solve import solve

__all__ = ["solve_decoupled", "solve_sequential", "coordinates"]


def coordinates(b, L, side):
    """Plant blocks in the state coordinates where a certificate is ``L^{-1} R L^{-T}``.

    ``side="R"``: ``x = L xt`` (the congruence of (4.18) and of the state-feedback block
    by ``diag(L^{-1}, I, I)``); ``side="S"``: ``x = L^{-T} xt`` (likewise for (4.19) and
    the filter block).
    """
    out = dict(b)
    inv = lambda W: sla.solve_triangular(L, W, lower=True)  # noqa: E731 - L^{-1} W
    if side == "R":
        out.update(A=inv(b["A"] @ L), B1=inv(b["B1"]), B2=inv(b["B2"]), C1=b["C1"] @ L, C2=b["C2"] @ L)
    else:
        invT = lambda W: inv(W.T).T  # noqa: E731 - W L^{-T}
        out.update(A=invT(L.T @ b["A"]), B1=L.T @ b["B1"], B2=L.T @ b["B2"], C1=invT(b["C1"]),
                   C2=invT(b["C2"]))
    return out


def _state_feedback_block(A, B1, B2, C1, D11, D12, Y, K, gamma):
    """The state-feedback LMI ``[[He(A Y + B2 K), B1, (C1 Y + D12 K)^T], ...]`` (< 0)."""
    nw, nz = B1.shape[1], C1.shape[0]
    AY = A @ Y + B2 @ K
    CY = C1 @ Y + D12 @ K
    L = cp.bmat([[AY + AY.T, B1, CY.T],
                 [B1.T, -gamma * np.eye(nw), D11.T],
                 [CY, D11, -gamma * np.eye(nz)]])
    return 0.5 * (L + L.T)


def solve_decoupled(b, gamma, settings, weights, rho, rho_k):
    """Maximize the margin of the two blocks and the coupling at level ``gamma``.

    Parameters
    ----------
    b : dict
        Scaled plant blocks (continuous time; D22 ignored: the loop shift comes after).
    gamma : float
        Design level (scaled units).
    settings : lmihinf.Settings
    weights : (Lr, Ls) of (n, n) ndarrays
        Lower-triangular factors of the elimination certificates, ``R = Lr Lr^T``,
        ``S = Ls Ls^T``.
    rho : float
        Bound on ``trace(Xt + Yt)``.
    rho_k : float
        Bound on the Frobenius norm of the normalized ``(C_hat Lr^{-T}, Ls^{-1} B_hat)``.

    Returns
    -------
    vals : dict or None
        ``X, Y, Ahat, Bhat, Chat, Dhat`` (zero) and the margin ``t``, in the coordinates
        of ``b``; None when the solver returned no point.
    info : SolveInfo
    margins : dict
        ``cov_main`` (smallest eigenvalue of minus the full change-of-variables LMI at the
        result) and ``cov_coupling``.
    """
    t0 = time.perf_counter()
    D11, D12, D21 = b["D11"], b["D12"], b["D21"]
    n, nu, ny = b["A"].shape[0], b["B2"].shape[1], b["C2"].shape[0]
    nw, nz = b["B1"].shape[1], b["C1"].shape[0]
    Lr, Ls = weights
    bR, bS = coordinates(b, Lr, "R"), coordinates(b, Ls, "S")
    Yt = cp.Variable((n, n), symmetric=True)
    Xt = cp.Variable((n, n), symmetric=True)
    Ct = cp.Variable((nu, n))   # C_hat Lr^{-T}
    Bt = cp.Variable((ny, n))   # (Ls^{-1} B_hat)^T
    t = cp.Variable()
    sf = _state_feedback_block(bR["A"], bR["B1"], bR["B2"], bR["C1"], D11, D12, Yt, Ct, gamma)
    # the filter block is the state-feedback block of the transposed data
    fl = _state_feedback_block(bS["A"].T, bS["C1"].T, bS["C2"].T, bS["B1"].T, D11.T, D21.T, Xt, Bt, gamma)
    K = sla.solve_triangular(Lr, sla.solve_triangular(Ls, np.eye(n), lower=True).T, lower=True)
    coupling = cp.bmat([[Yt, K], [K.T, Xt]])
    d = n + nw + nz
    cons = [sf << -t * np.eye(d), fl << -t * np.eye(d), 0.5 * (coupling + coupling.T) >> t * np.eye(2 * n),
            cp.trace(Xt) + cp.trace(Yt) <= rho,
            cp.norm(cp.hstack([cp.vec(Ct, order="F"), cp.vec(Bt, order="F")]), 2) <= rho_k]
    prob = cp.Problem(cp.Maximize(t), cons)
    info = solve(prob, settings, build_time=time.perf_counter() - t0)
    if Yt.value is None or t.value is None:
        return None, info, {}
    vals, margins = _finish(b, gamma, Ls @ Xt.value @ Ls.T, Lr @ Yt.value @ Lr.T, Ls @ Bt.value.T,
                            Ct.value @ Lr.T, float(t.value))
    return vals, info, margins


def _explicit_Ahat(b, gamma, X, Y, Bhat, Chat):
    """The ``A_hat`` that zeroes the (2,1) block of the Schur complement (module docstring)."""
    A, B1, C1, D11, D12, D21 = (b[k] for k in ("A", "B1", "C1", "D11", "D12", "D21"))
    nw, nz = B1.shape[1], C1.shape[0]
    Q = np.block([[-gamma * np.eye(nw), D11.T], [D11, -gamma * np.eye(nz)]])
    left = np.hstack([X @ B1 + Bhat @ D21, C1.T])
    right = np.vstack([B1.T, C1 @ Y + D12 @ Chat])
    return -A.T + left @ np.linalg.solve(Q, right)


def _finish(b, gamma, X, Y, Bhat, Chat, t):
    """The decoupled solution completed (``A_hat``, ``D_hat = 0``) and its full-LMI margins."""
    Y, X = 0.5 * (Y + Y.T), 0.5 * (X + X.T)
    Ahat = _explicit_Ahat(b, gamma, X, Y, Bhat, Chat)
    vals = dict(X=X, Y=Y, Ahat=Ahat, Bhat=Bhat, Chat=Chat, Dhat=np.zeros((Chat.shape[0], Bhat.shape[1])), t=t)
    main, cpl = cov_lmis(b, 0.0, gamma, X, Y, Ahat, Bhat, Chat, vals["Dhat"], np.block, np.eye, np.zeros)
    return vals, dict(cov_main=min_eig(-main), cov_coupling=min_eig(cpl))


def _half(bW, D11, DW, gamma, partner, rho, rho_k, settings, transposed, fixed=None):
    """One half of the sequential step: the most interior ``(Zt, Kt)`` of one block.

    ``Zt`` (normalized ``Y`` or ``X``) must also exceed ``partner`` (the Schur complement
    of the coupling with the other, fixed, certificate) by the same margin. With
    ``fixed``, ``Zt`` is that matrix and only ``Kt`` is sought (``partner`` unused).
    """
    t0 = time.perf_counter()
    n = bW["A"].shape[0]
    if transposed:   # the filter block is the state-feedback block of the transposed data
        A, B1, B2, C1, D11, D12 = bW["A"].T, bW["C1"].T, bW["C2"].T, bW["B1"].T, D11.T, DW.T
    else:
        A, B1, B2, C1, D12 = bW["A"], bW["B1"], bW["B2"], bW["C1"], DW
    Zt = cp.Variable((n, n), symmetric=True) if fixed is None else fixed
    Kt = cp.Variable((B2.shape[1], n))
    t = cp.Variable()
    blk = _state_feedback_block(A, B1, B2, C1, D11, D12, Zt, Kt, gamma)
    d = blk.shape[0]
    cons = [blk << -t * np.eye(d), cp.norm(cp.vec(Kt, order="F"), 2) <= rho_k]
    if fixed is None:
        cons += [Zt - partner >> t * np.eye(n), cp.trace(Zt) <= rho]
    prob = cp.Problem(cp.Maximize(t), cons)
    info = solve(prob, settings, build_time=time.perf_counter() - t0)
    if Kt.value is None or t.value is None:
        return None, None, None, info
    Z = fixed if fixed is not None else 0.5 * (Zt.value + Zt.value.T)
    return Z, Kt.value, float(t.value), info


def solve_sequential(b, gamma, settings, weights, rho, rho_k, inflate=None):
    r"""The decoupled LMI solved in sequence, without its ``2n``-square coupling block.

    The cost of the decoupled step (and of the elimination SDP) is dominated by the
    ``[[Y, I], [I, X]]`` block: ``2n (2n + 1) / 2`` entries, factored densely by Clarabel
    at every iteration. Fixing one certificate turns the coupling into an ``n``-square
    LMI by a Schur complement, so the step becomes two small SDPs:

    1. ``X = S`` (the elimination certificate): the most interior ``(Y, C_hat)`` of the
       state-feedback block with ``Y - S^{-1} > t I`` (normalized);
    2. that ``Y`` fixed: the most interior ``(X, B_hat)`` of the filter block with
       ``X - Y^{-1} > t I``.

    Step 1 is feasible when ``gamma`` exceeds the level at which ``S`` satisfies (4.19)
    and an ``R > S^{-1}`` satisfies (4.18) -- at the backed-off level of a
    ``gamma``-optimal ``(R, S)`` this holds unless (4.18) is active in a pure state
    direction; step 2 is then feasible (``X = S`` satisfies the coupling strictly). The
    result is checked on the full change-of-variables LMI like :func:`solve_decoupled`'s;
    a failure falls back to it.

    With ``inflate`` (the "certificates" step) neither certificate is sought: both are
    fixed at the elimination's, inflated, ``Y = (1 + inflate) R``, ``X = (1 + inflate) S``
    (normalized: ``(1 + inflate) I``), which makes the coupling strict, and only
    ``C_hat`` and ``B_hat`` are sought -- two SDPs with ``nu n`` and ``n ny`` unknowns.
    The projected LMIs (4.18), (4.19) hold at the inflated certificates only if
    ``inflate`` is below the gap between ``gamma`` and the elimination's own level.

    Parameters
    ----------
    b, gamma, settings, weights, rho, rho_k
        As in :func:`solve_decoupled`; ``weights = (Lr, Ls)`` also define the fixed
        ``S = Ls Ls^T`` of step 1.
    inflate : float, optional
        Fix both certificates, inflated by this fraction (see above).

    Returns
    -------
    vals : dict or None
        As in :func:`solve_decoupled`, ``t`` the smaller of the two margins; None when a
        step returned no point or no positive margin.
    info : SolveInfo
        Of the last solve made (status, iterations and times summed over both).
    margins : dict
        As in :func:`solve_decoupled`.
    """
    D11, D12, D21 = b["D11"], b["D12"], b["D21"]
    n = b["A"].shape[0]
    Lr, Ls = weights
    bR, bS = coordinates(b, Lr, "R"), coordinates(b, Ls, "S")
    # coupling [[Yt, K], [K^T, Xt]] in the normalized unknowns, K = Lr^{-1} Ls^{-T}
    K = sla.solve_triangular(Lr, sla.solve_triangular(Ls, np.eye(n), lower=True).T, lower=True)
    fix = None if inflate is None else (1.0 + inflate) * np.eye(n)
    # step 1: Xt = I (X = S), so the coupling is Yt > K K^T
    Yt, Ct, tY, info1 = _half(bR, D11, D12, gamma, K @ K.T, rho / 2, rho_k, settings, False, fix)
    if Yt is None or not info1.ok or tY <= 0:
        return None, info1, {}
    # step 2: Yt fixed, the coupling is Xt > K^T Yt^{-1} K
    KYK = K.T @ np.linalg.solve(Yt, K)
    Xt, Bt, tX, info2 = _half(bS, D11, D21, gamma, 0.5 * (KYK + KYK.T), rho / 2, rho_k, settings, True, fix)
    info = dataclasses.replace(info2, iterations=info1.iterations + info2.iterations,
                               build_time=info1.build_time + info2.build_time,
                               solve_time=info1.solve_time + info2.solve_time)
    if Xt is None or not info2.ok or tX <= 0:
        return None, info, {}
    Y, X = Lr @ Yt @ Lr.T, Ls @ Xt @ Ls.T
    vals, margins = _finish(b, gamma, X, Y, Ls @ Bt.T, Ct @ Lr.T, min(tY, tX))
    return vals, info, margins
