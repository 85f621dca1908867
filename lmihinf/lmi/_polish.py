r"""Polishing the elimination SDP's gamma_opt on regular plants through its Riccati boundary.

Why
---
At the optimum ``gamma*`` of a regular problem the Gahinet-Apkarian LMIs (4.18), (4.19)
are feasible only at the extremal points ``R = gamma X^{-1}``, ``S = gamma Y^{-1}``
built from the stabilizing solutions of the Riccati equations the LMIs become on their
boundary: each projected LMI loses rank in all its state directions while the coupling
(4.20) loses rank one. Strict complementarity fails, so the interior-point iterate's
gamma is only accurate to about the square root of the solver tolerance (measured
2e-5 .. 5e-2 relative), and no tolerance fixes that in double precision. The polish
solves the optimality condition directly, by a bracketed bisection in gamma whose test
is the Riccati characterization of feasibility -- well conditioned, and cheap (two
ordered real Schur forms of ``2n x 2n`` Hamiltonians per test).

Equations (continuous time, ``D22 = 0``; ``B = [B1, B2]``, ``D1. = [D11, D12]``,
``C = [C1; C2]``, ``D.1 = [D11; D21]``). Eliminating the controller from (4.18) by a
Schur complement (the null-space basis of ``[B2^T, D12^T]`` is the complement of the
range of ``D12``) gives the Riccati inequality whose boundary is the X-equation of
Glover and Doyle (1988), eq. (3.1), for the un-normalized plant:

.. math::

    A^T X + X A + C_1^T C_1 - (X B + C_1^T D_{1\cdot}) R_X^{-1}
    (B^T X + D_{1\cdot}^T C_1) = 0, \qquad
    R_X = D_{1\cdot}^T D_{1\cdot} - \begin{bmatrix}\gamma^2 I & 0\\ 0 & 0\end{bmatrix},

and dually from (4.19) the Y-equation with ``(A^T, C^T, B_1^T, D_{\cdot 1}^T)``,
``R_Y = D_{\cdot 1} D_{\cdot 1}^T - diag(gamma^2 I, 0)``. A controller with
``||Tzw||_inf < gamma`` exists iff (Glover-Doyle 1988, Thm. 3.1)

1. ``gamma`` exceeds the Parrott bound ``max(||(I - P_12) D11||, ||D11 (I - P_21)||)``
   (``P_12``, ``P_21`` the orthogonal projectors on range ``D12`` and range ``D21^T``),
   i.e. ``R_X``, ``R_Y`` are nonsingular with ``nw`` resp. ``nz`` negative eigenvalues;
2. the Hamiltonians of both equations have no imaginary-axis eigenvalues and their
   stable invariant subspaces are graphs: stabilizing ``X``, ``Y`` exist;
3. ``X >= 0``, ``Y >= 0`` (these are the extremal points ``gamma R^{-1}``,
   ``gamma S^{-1}`` of (4.18), (4.19));
4. ``rho(X Y) < gamma^2`` (the coupling (4.20) at the extremal points).

The feasible set is ``(gamma*, inf)``, so bisection on this test is safe; whichever of
2-4 binds at ``gamma*`` is located by the same test. The stabilizing solutions are
computed from ordered real Schur forms (scipy), ``X = U21 U11^{-1}`` by a linear
solve: this module shares no code with :mod:`lmihinf.riccati`.

Discrete time: the bilinear map ``z = (1 + s) / (1 - s)`` preserves H-infinity norms and
commutes with the lower LFT, so ``gamma*`` of the discrete plant is ``gamma*`` of its
continuous image (``Ac = (A + I)^{-1} (A - I)``, ``Bc = sqrt(2) (A + I)^{-1} B``,
``Cc = sqrt(2) C (A + I)^{-1}``, ``Dc = D - C (A + I)^{-1} B``; ``D22`` of the image is
dropped since ``gamma*`` does not depend on it). Regularity is decided on the image
(a discrete plant with ``D12 = 0`` may have a regular image).

References
----------
P. Gahinet and P. Apkarian, "A linear matrix inequality approach to H-infinity
control", Int. J. Robust Nonlinear Control 4(4):421-448, 1994. doi:10.1002/rnc.4590040403

K. Glover and J. C. Doyle, "State-space formulae for all stabilizing controllers that
satisfy an H-infinity-norm bound and relations to risk sensitivity", Systems & Control
Letters 11(3):167-172, 1988. doi:10.1016/0167-6911(88)90055-2

D. L. Kleinman, "On an iterative technique for Riccati equation computations", IEEE
Trans. Automatic Control 13(1):114-115, 1968. doi:10.1109/TAC.1968.1098829 (the
stabilizing solution as the limit of Lyapunov iterations; not needed here: the ordered
Schur solution is accurate to round-off at the sizes the SDP can handle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .._balance import matrix_balance  # scipy's, minus a spurious cast warning

__all__ = ["PolishResult", "polish_gamma", "polishable"]

# The Riccati test is first tried at gamma_sdp (1 + _WINDOW_ABOVE): the SDP iterate is
# (nearly) feasible at gamma_sdp, so gamma* can exceed it only by the solver tolerance.
# Below, the bracket is widened by halving from gamma_sdp (1 - _WINDOW_BELOW) until the
# test fails: the SDP may overestimate gamma* by orders of magnitude on stiff plants
# (measured: the scaled S/KS plant of Skogestad-Postlethwaite Ex. 2.11 ends "optimal"
# at 110 times its optimum), while a Riccati-feasible gamma is itself a certificate
# (Glover-Doyle 1988, Thm. 3.1).
_WINDOW_ABOVE = 1e-3
_WINDOW_BELOW = 5e-2
_RTOL = 1e-10          # relative width of the final bracket
_MAX_BISECT = 80       # log2(5e-2 / 1e-10) < 30: a generous bound, never a hang
_MAX_WIDEN = 60        # halvings of the lower end: 2^-60, then the Parrott bound


@dataclass(frozen=True)
class PolishResult:
    """Outcome of :func:`polish_gamma` (gamma in the units of the blocks passed in).

    Attributes
    ----------
    status : str
        ``"converged"``, ``"skipped"`` (singular plant, pole at z = -1, gamma* ~ 0) or
        ``"failed"`` (no bracket: the Riccati test disagrees with the SDP).
    gamma : float or None
        The upper end of the final bracket (a Riccati-feasible level) when converged.
    reason : str
    tests : int
        Number of Riccati feasibility tests.
    lower : float or None
        The lower end of the final bracket (a level the Riccati test finds infeasible).
    """

    status: str
    gamma: float | None
    reason: str
    tests: int = 0
    lower: float | None = None


def _bilinear(b):
    """Continuous image of a discrete plant (None when A has an eigenvalue near -1)."""
    A = b["A"]
    n = A.shape[0]
    Ap = A + np.eye(n)
    if n and 1.0 / np.linalg.cond(Ap) < 1e-10:
        return None
    B = np.hstack([b["B1"], b["B2"]])
    C = np.vstack([b["C1"], b["C2"]])
    D = np.block([[b["D11"], b["D12"]], [b["D21"], np.zeros_like(b["D22"])]])
    ApiB = np.linalg.solve(Ap, B)
    CApi = np.linalg.solve(Ap.T, C.T).T
    Ac = np.linalg.solve(Ap, A - np.eye(n))
    Bc, Cc, Dc = np.sqrt(2.0) * ApiB, np.sqrt(2.0) * CApi, D - C @ ApiB
    nw, nz = b["B1"].shape[1], b["C1"].shape[0]
    return dict(A=Ac, B1=Bc[:, :nw], B2=Bc[:, nw:], C1=Cc[:nz], C2=Cc[nz:],
                D11=Dc[:nz, :nw], D12=Dc[:nz, nw:], D21=Dc[nz:, :nw])


def _stabilizing_solution(A, B, C1, D1, nw, gamma, tol):
    """Stabilizing solution of the X-equation above, or (None, reason)."""
    n = A.shape[0]
    Rx = D1.T @ D1
    Rx[:nw, :nw] -= gamma ** 2 * np.eye(nw)
    # R_X^{-1} [D1^T C1, B^T] by one linear solve (R_X is indefinite but nonsingular
    # above the Parrott bound, checked by the caller)
    F = np.linalg.solve(Rx, np.hstack([D1.T @ C1, B.T]))
    Ah = A - B @ F[:, :n]
    G = B @ F[:, n:]
    Q = C1.T @ C1 - C1.T @ D1 @ F[:, :n]
    H = np.block([[Ah, -G], [-0.5 * (Q + Q.T), -Ah.T]])
    # Symplectic diagonal balancing diag(d, 1/d): the plant's own scaling can make
    # ||H|| 1e11 (stiff weights) and X = U21 U11^{-1} look singular. In the balanced
    # coordinates X_b = d X d.
    _, (t, _) = matrix_balance(H, permute=False, separate=True)
    d = np.sqrt(t[:n] / t[n:]) if n else t[:0]
    Hb = H * (np.concatenate([d, 1.0 / d])[None, :] / np.concatenate([d, 1.0 / d])[:, None])
    scale = max(1.0, np.linalg.norm(Hb, 1))
    T, Z, sdim = sla.schur(Hb, output="real", sort="lhp")
    ev = np.linalg.eigvals(T)
    if n and np.min(np.abs(ev.real)) <= tol * scale:
        return None, "Hamiltonian eigenvalue on the imaginary axis"
    if sdim != n:
        return None, "stable subspace of wrong dimension"
    U11, U21 = Z[:n, :n], Z[n:, :n]
    sv = np.linalg.svd(U11, compute_uv=False)
    # only numerical invertibility: near gamma* X may legitimately be huge (when the
    # existence of X is the binding condition), and rho(X Y) < gamma^2 then decides
    if n and not sv[-1] > 10.0 * n * np.finfo(float).eps * sv[0]:
        return None, "no stabilizing solution (U11 singular)"
    Xb = np.linalg.solve(U11.T, U21.T).T
    X = Xb / d[:, None] / d[None, :]
    return 0.5 * (X + X.T), ""


def _parrott(b, rtol):
    """max(||(I - P_12) D11||, ||D11 (I - P_21)||) (the D11 lower bound on gamma*)."""
    def perp(M):  # orthonormal basis of range(M)^perp
        if M.size == 0:
            return np.eye(M.shape[0])
        u, s, _ = np.linalg.svd(M)
        r = int(np.sum(s > rtol * max(1.0, s[0])))
        return u[:, r:]
    D11 = b["D11"]
    a = perp(b["D12"]).T @ D11
    c = D11 @ perp(b["D21"].T)
    return max(np.linalg.norm(a, 2) if a.size else 0.0, np.linalg.norm(c, 2) if c.size else 0.0)


def _regular(b, rtol):
    """D12 full column rank and D21 full row rank, with margin ``rtol`` relative to the
    largest D block (the scale lmihinf.check_assumptions decides ranks on).

    Not relative to ``[B2; D12]`` (``[C2, D21]``): B2 and C2 change with the state
    coordinates, so a diagonal scaling of sp211's S/KS plant (W1^2) made ``||[C2, D21]||``
    8e4 instead of 80, D21 = 1 "nearly rank deficient", and skipped the polish: gamma_opt
    11.94 for 2.044 (review of 2026-12-18; tests/test_lmi_realizations.py)."""
    scale = max([np.linalg.norm(b[k], 2) for k in ("D11", "D12", "D21", "D22") if k in b and b[k].size]
                + [np.finfo(float).tiny])
    for k, need in (("D12", b["D12"].shape[1]), ("D21", b["D21"].shape[0])):
        M = b[k]
        s = np.linalg.svd(M, compute_uv=False) if M.size else np.zeros(0)
        if s.size < need or not s[need - 1] > rtol * scale:
            return False, f"{k} is (nearly) rank deficient"
    return True, ""


def riccati_test(b, gamma, tol):
    """Glover-Doyle feasibility of level ``gamma`` for continuous blocks ``b``.

    Returns
    -------
    feasible : bool
    reason : str
        Which condition failed ("" when feasible).
    """
    A, B1, B2, C1, C2 = b["A"], b["B1"], b["B2"], b["C1"], b["C2"]
    D11, D12, D21 = b["D11"], b["D12"], b["D21"]
    nw, nz = B1.shape[1], C1.shape[0]
    X, why = _stabilizing_solution(A, np.hstack([B1, B2]), C1, np.hstack([D11, D12]), nw, gamma, tol)
    if X is None:
        return False, "X: " + why
    Y, why = _stabilizing_solution(A.T, np.hstack([C1.T, C2.T]), B1.T, np.hstack([D11.T, D21.T]),
                                   nz, gamma, tol)
    if Y is None:
        return False, "Y: " + why
    for name, M in (("X", X), ("Y", Y)):
        ev = np.linalg.eigvalsh(M)
        if ev.size and ev[0] < -tol * max(1.0, abs(ev[-1])):
            return False, f"{name} not positive semidefinite"
    rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) if X.size else 0.0
    if not rho < gamma ** 2:
        return False, "rho(X Y) >= gamma^2"
    return True, ""


def polishable(b, dt, settings):
    """Whether :func:`polish_gamma` can apply to blocks ``b`` (a regular problem with a
    bilinear image in discrete time); decided from the data alone, before any SDP."""
    c = _bilinear(b) if dt > 0 else b
    return c is not None and _regular(c, np.sqrt(settings.rank_rtol))[0]


def _safe_test(c, gamma, tol):
    """:func:`riccati_test`, with a failed Schur reordering (LAPACK) counted infeasible."""
    try:
        return riccati_test(c, gamma, tol)
    except np.linalg.LinAlgError as exc:
        return False, f"Schur reordering failed ({exc})"


def polish_gamma(b, dt, gamma_sdp, settings):
    """Refine the SDP's ``gamma_opt`` by bisection on the Riccati feasibility test.

    Parameters
    ----------
    b : dict
        The (scaled) plant blocks the SDP was solved on (``D22`` ignored).
    dt : float
        0 continuous, > 0 discrete (polished through the bilinear image).
    gamma_sdp : float
        The SDP's optimal value, in the units of ``b``.
    settings : lmihinf.Settings
        ``rank_rtol`` (regularity margin: ``sqrt(rank_rtol)`` relative to the data, since
        the Hamiltonian's conditioning degrades like 1/sigma_min(D12)^2) and
        ``axis_rtol`` (imaginary-axis eigenvalues, invertibility of ``U11``, and the
        semidefiniteness of X, Y) are used.

    Returns
    -------
    PolishResult
    """
    c = _bilinear(b) if dt > 0 else b
    if c is None:
        return PolishResult("skipped", None, "A has an eigenvalue near z = -1 (no bilinear image)")
    ok, why = _regular(c, np.sqrt(settings.rank_rtol))
    if not ok:
        return PolishResult("skipped", None, f"singular problem ({why}): the SDP value is reported")
    if not gamma_sdp > np.sqrt(settings.lmi_eps):
        return PolishResult("skipped", None, "gamma_opt is zero to the solver tolerance")
    tol = settings.axis_rtol

    g_par = _parrott(c, settings.rank_rtol)
    floor = g_par * (1.0 + _RTOL)
    hi = gamma_sdp * (1.0 + _WINDOW_ABOVE)
    tests = 1
    ok_hi, why_hi = _safe_test(c, hi, tol) if hi > g_par else (False, "below the Parrott bound")
    if not ok_hi:
        return PolishResult("failed", None, f"Riccati test infeasible at gamma_sdp*(1+{_WINDOW_ABOVE:g}) "
                            f"({why_hi})", tests)
    lo = max(gamma_sdp * (1.0 - _WINDOW_BELOW), floor)
    for _ in range(_MAX_WIDEN):
        if not lo < hi:
            break
        tests += 1
        if not _safe_test(c, lo, tol)[0]:
            break
        hi = lo
        lo = max(0.5 * lo, floor)
        if lo == floor and _safe_test(c, lo, tol)[0]:
            return PolishResult("converged", lo, "at the Parrott bound", tests + 1, None)
    for _ in range(_MAX_BISECT):
        if hi - lo <= _RTOL * hi:
            return PolishResult("converged", hi, "", tests, lo)
        mid = 0.5 * (lo + hi)
        tests += 1
        if _safe_test(c, mid, tol)[0]:
            hi = mid
        else:
            lo = mid
    return PolishResult("failed", None, f"bisection did not converge in {_MAX_BISECT} steps", tests)
