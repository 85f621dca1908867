"""The Glover-Doyle feasibility test at one gamma: two Hamiltonians, two Riccati solutions.

For the normalized plant (D12 = [0; I], D21 = [0, I]) and ``B = [B1, B2]``,
``C = [C1; C2]``, ``D1. = [D11, D12]``, ``D.1 = [D11; D21]`` (Zhou-Doyle-Glover 1996,
Theorem 17.1; Glover-Doyle 1988)::

    R  = D1.^T D1. - diag(gamma^2 I_nw, 0)
    Rt = D.1 D.1^T - diag(gamma^2 I_nz, 0)
    H  = [A, 0; -C1^T C1, -A^T] - [B; -C1^T D1.] R^{-1} [D1.^T C1, B^T]
    J  = [A^T, 0; -B1 B1^T, -A] - [C^T; -B1 D.1^T] Rt^{-1} [D.1 B1^T, C]

A controller with ||Tzw||_inf < gamma exists if and only if

    (i)   gamma > max(||[D1111, D1112]||, ||[D1111; D1121]||)   (Parrott bound)
    (ii)  H in dom(Ric) and X_inf = Ric(H) >= 0
    (iii) J in dom(Ric) and Y_inf = Ric(J) >= 0
    (iv)  rho(X_inf Y_inf) < gamma^2.

``Ric(H)`` is computed from the ordered real Schur form ``H U = U T`` with the n stable
eigenvalues first: ``X = U21 U11^{-1}`` (Laub 1979, doi:10.1109/TAC.1979.1102178); where
the normalization has stretched the data (cheap control or sensing), from the stable
deflating subspace of the extended pencil instead (:mod:`._pencil`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .._balance import matrix_balance  # scipy's, minus a spurious cast warning
from .._norms import norm1, norm2
from .._small import eigh, eigvalsh
from ._hamiltonian import j_hamiltonian
from ._newton import newton_stabilizing
from ._pencil import STRETCH_LIMIT, x_pencil

__all__ = ["Feasibility", "feasibility", "gains", "solve_ham", "reexamine"]

_EPS = np.finfo(float).eps
_TINY = np.finfo(float).tiny


@dataclass
class Feasibility:
    """Outcome of the test at one gamma.

    ``reason`` is ``"feasible"`` or names the failed condition; ``margins`` holds the
    numbers that were compared (minimum |Re| of the Hamiltonian eigenvalues, minimum
    eigenvalues of X and Y relative to their norms, rho(XY)/gamma^2).
    """

    gamma: float
    feasible: bool
    reason: str
    X: np.ndarray | None = None
    Y: np.ndarray | None = None
    margins: dict | None = None


def solve_ham(Ham, settings, Habs=None):
    """Stabilizing solution of the Riccati equation of a Hamiltonian matrix.

    Returns ``(X, reason, info)``; ``X`` is None when Ham is not in dom(Ric) and
    ``reason`` says why. ``Habs`` (optional, the shape of Ham, or a function returning
    it) bounds the magnitudes of the terms Ham was formed from, entry by entry;
    :func:`reexamine` and the Newton refinement use it.
    """
    n = Ham.shape[0] // 2
    if n == 0:
        return np.zeros((0, 0)), "ok", {"roundoff": 0.0}
    if not Ham[n:, :n].any():
        out = _zero_solution(Ham, settings)
        if out is not None:
            return out
    X, why, info = _solve_schur(Ham, settings, Habs)
    if X is not None and info["roundoff"] > settings.riccati_psd_rtol * norm1(X):
        X, info = _refine(Ham, Habs, X, info, settings)
    return X, why, info


def _zero_solution(Ham, settings):
    """``(0, "ok", info)`` when the Hamiltonian ``[[A0, G], [0, -A0^T]]`` has a clearly
    stable A0, else None (the Schur path decides, and names a failure).

    Its stable invariant subspace is then ``range [I; 0]`` exactly, so ``Ric(H) = 0``.
    The block is exactly zero whenever D12 (for H_inf) or D21 (for J_inf) is square
    (:mod:`._hamiltonian`: no ``w1`` columns), e.g. Y_inf of every S/KS design, where the
    Schur solution is noise that Newton's method refined to 0 at every gamma tested
    (sp211: a third of the test's time). "Clearly": every eigenvalue of A0 ten times
    farther from the axis than the Schur path's own axis tolerance.
    """
    n = Ham.shape[0] // 2
    A0 = np.ascontiguousarray(Ham[:n, :n])
    lam = _eigvals_of(A0.shape, A0.tobytes())
    absl = np.abs(lam)
    hnorm = norm1(Ham)
    if not np.all(-lam.real > 10 * (settings.axis_rtol * absl + 100 * _EPS * hnorm)):
        return None
    info = {"min_abs_re_rel": float((-lam.real / np.maximum(absl, _EPS * hnorm)).min()),
            "inertia": (0.0, np.inf), "rcond_U11": 1.0, "asymmetry": 0.0, "roundoff": 0.0,
            "block_triangular": True}
    return np.zeros((n, n)), "ok", info


@functools.lru_cache(maxsize=32)
def _eigvals_of(shape, data):
    """Eigenvalues of the matrix with these bytes: A0 of a block-triangular Hamiltonian
    is ``A - B1b C2`` (no ``w1`` columns), the same at every gamma of a search, so a
    plant whose A0 is not stable (sgc97_ex7) pays for its eigenvalues once, not once per
    gamma."""
    lam = np.linalg.eigvals(np.frombuffer(data).reshape(shape))
    lam.setflags(write=False)
    return lam


def _refine(Ham, Habs, X, info, settings):
    """Newton refinement of a Schur solution known only to worse than ``riccati_psd_rtol``.

    ``X = U21 U11^{-1}`` loses ``1/rcond(U11)`` digits: Y_inf of an S/KS design is 0, but
    with U11 of reciprocal condition 1e-12 (a W1^2 weight at s = -1e-7 beside plant poles
    at -1e2) the Schur solution is noise of order 0.1, its sign undecided and the central
    controller built from it fails verification. Newton's method on the Riccati equation
    (:mod:`._newton`) removes that noise; its own error level replaces the Schur one. The
    Schur solution is kept when Newton does not converge to a stabilizing solution.
    """
    out = newton_stabilizing(Ham, _terms(Habs), X, settings)
    if out is None:
        return X, info
    X, ninfo = out
    info = {k: v for k, v in info.items() if k != "_schur"}
    info.update(ninfo, refined=True)
    return X, info


def _solve_schur(Ham, settings, Habs):
    """:func:`solve_ham` by the ordered Schur form alone (Laub 1979)."""
    n = Ham.shape[0] // 2
    # diagonal balancing (exact powers of 2): the blocks of a Hamiltonian differ in scale by
    # 1/gamma^2 for small gamma; the stable subspace basis U becomes diag(d)^{-1} U
    Ham, (d, _) = matrix_balance(Ham, permute=False, separate=True)
    T, U, sdim, info = _schur_lhp(Ham)
    if info:
        # LAPACK's reordering moved eigenvalues across the axis: they sit (numerically) on it
        return None, "eigenvalues on the imaginary axis (Schur reordering failed)", {}
    # LAPACK's standardized quasi-triangular form: diag(T) holds the real parts
    re = T.diagonal()
    hnorm = norm1(Ham)
    mod = np.abs(re)
    # |lambda|: 2x2 blocks [[a, b], [c, a]] have eigenvalues a +- i sqrt(-b c)
    im = np.zeros(2 * n)
    k = T.diagonal(-1).nonzero()[0]
    im[k] = im[k + 1] = np.sqrt(np.abs(T[k, k + 1] * T[k + 1, k]))
    absl = np.hypot(re, im)
    axis_tol = settings.axis_rtol * absl + 100 * _EPS * hnorm
    min_re = float((mod / np.maximum(absl, _EPS * hnorm)).min()) if n else 1.0
    info = {"min_abs_re_rel": min_re}
    if (mod <= axis_tol).any():
        return None, "eigenvalues on the imaginary axis", info
    if sdim != n:
        return None, f"{sdim} stable eigenvalues instead of {n}", info
    info["_schur"] = (T, U, d, Habs)   # kept for reexamine(); not part of the reported margins
    info["inertia"] = _subspace_inertia(U, d)
    U = U * d[:, None]
    U11, U21 = U[:n, :n], U[n:, :n]
    # LAPACK directly (scipy's lu_factor / lu_solve wrappers cost more than the 4 x 4 LU)
    lu, piv, _ = sla.lapack.dgetrf(U11)
    rc = float(sla.lapack.dgecon(lu, norm1(U11), norm="1")[0])
    info["rcond_U11"] = rc
    if not rc > 10 * _EPS:
        return None, "U11 singular (not in dom(Ric))", info
    X = sla.lapack.dgetrs(lu, piv, U21.T, trans=1)[0].T   # U11^T X^T = U21^T
    # round-off level of X itself (X = 0 is common, e.g. Y_inf = 0 when D21 is square):
    # X = diag(d2) X~ diag(d1)^{-1} with X~ of unit scale, computed with error ~ eps / rcond
    # (the conditioning of the Riccati equation itself is added by reexamine() when a
    # test fails at this level)
    dratio = float(d[n:].max() / d[:n].min())
    floor = 1e3 * _EPS * dratio / rc
    xn = norm1(X)
    asym = norm1(X - X.T)
    info["asymmetry"] = float(asym / max(xn, floor))
    info["roundoff"] = floor
    if asym > settings.riccati_psd_rtol ** 0.5 * xn + floor:
        # re-examined at the subspace's own error level before it counts as a failure
        info["roundoff"] = reexamine(info["_schur"], floor)
        info["reexamined"] = True
        if asym > settings.riccati_psd_rtol ** 0.5 * xn + info["roundoff"]:
            return None, "solution not symmetric (stable subspace not Lagrangian)", info
    return (X + X.T) / 2, "ok", info


def _terms(Habs):
    """The entry-by-entry bound ``Habs`` of :func:`solve_ham` as an array (or None)."""
    return Habs() if callable(Habs) else Habs


def _schur_lhp(Ham):
    """``(T, U, sdim, info)``: the real Schur form ``Ham = U T U^T`` with the ``sdim``
    eigenvalues of negative real part first, by LAPACK xGEES itself; ``info != 0`` when
    the QR iteration or the reordering failed.

    What ``scipy.linalg.schur(Ham, output="real", sort="lhp")`` computes (the same
    workspace, from the same query), without its per-call checks and query: 40 us instead
    of 70 us for an 8 x 8 Hamiltonian, two per gamma tested."""
    T, sdim, _, _, U, _, info = sla.lapack.dgees(_lhp, Ham, sort_t=1, lwork=_gees_lwork(Ham.shape[0]))
    return T, U, sdim, info


def _lhp(re, im):
    return re < 0.0


@functools.lru_cache(maxsize=None)
def _gees_lwork(n):
    """xGEES's optimal workspace for order n (the query scipy.linalg.schur makes each call)."""
    work = sla.lapack.dgees(lambda re, im: None, np.eye(n), lwork=-1)[-2]
    return int(work[0])


def reexamine(schur, floor):
    """The error level of ``X = Ric(H)`` from the conditioning of its invariant subspace.

    Called only when X fails a symmetry or sign test at its round-off level ``floor`` (so that the
    common case costs nothing). The stable subspace ``range [U11; U21]`` of the balanced
    Hamiltonian ``T = [[T11, T12], [0, T22]]`` is computed with an error of about
    ``eps ||H|| / sep(T11, T22)`` (Stewart 1973, doi:10.1137/1015095), where ``sep`` is
    the smallest singular value of the Sylvester operator ``Z -> T11 Z - Z T22``; it is
    estimated as ``1 / ||Z||`` from one solve with a right-hand side of ones (LAPACK
    trsyl). The perturbation is not ``eps ||T||``: forming H from the plant data costs an
    error of ``eps |H|_terms`` entry by entry (``Habs``), which the balancing scales by
    ``d_j / d_i`` -- up to 1e9 on plants whose weight states are scaled far from the
    plant's. ``X = U21 U11^{-1}`` then moves by up to ``err (1 + ||X~||) / sigma_min(U11)``.
    A stiff plant (weight poles at -1e-3, doubled by a squared weight, opposite their
    mirror images at +1e-3) has ``sep`` ~ 1e-9 ||H||: its X is known only to ~1e-5, and an
    eigenvalue of X at that level is zero as far as the data tell, not a sign of
    infeasibility. Near the true boundary, where X escapes to infinity because U11 becomes
    singular, ``sep`` stays of the order of ``||H||`` and the sign of X is resolved.

    Returns the larger of ``floor`` and that level (in the units of X).
    """
    T, U, d, Habs = schur
    Habs = _terms(Habs)
    n = T.shape[0] // 2
    T11, T22 = T[:n, :n], T[n:, n:]
    try:
        Z = sla.solve_sylvester(T11, -T22, np.ones((n, n)))
    except (np.linalg.LinAlgError, ValueError):
        return floor
    zn = np.linalg.norm(Z, 2)
    if not np.isfinite(zn):
        return float("inf")
    sep = np.linalg.norm(np.ones((n, n)), 2) / max(zn, _EPS)
    E = np.linalg.norm(T, 1) if Habs is None else np.linalg.norm(Habs * d[None, :] / d[:, None], 1)
    E = max(E, np.linalg.norm(T, 1))
    err = 10 * _EPS * E / max(sep, _EPS * np.linalg.norm(T, 1))
    U11, U21 = U[:n, :n], U[n:, :n]
    smin = np.linalg.svd(U11, compute_uv=False)[-1]
    Xt = np.linalg.solve(U11.T, U21.T).T
    dratio = float(np.max(d[n:]) / np.min(d[:n]))
    level = err * (1.0 + np.linalg.norm(Xt, 2)) / max(smin, _EPS) * dratio
    return max(floor, float(level))


def _subspace_inertia(U, d):
    """``(min eig(M), error level)`` of ``M = U11^T U21`` (unbalanced basis), both relative to
    ``|| |U11|^T |U21| ||``.

    ``U11^T X U11 = U11^T U21`` for ``X = U21 U11^{-1}``: by Sylvester's law of inertia X >= 0
    if and only if the symmetric M >= 0 (U11 invertible), and M is formed from the orthonormal
    Schur basis without inverting U11 -- the symmetric form of the sign test. Near the
    boundary where X escapes to infinity (U11 singular), X's eigenvalue jumps from +inf to
    -inf while M's passes smoothly through 0. The error level is that of the subspace: the
    asymmetry of M (an exact stable subspace is Lagrangian, M symmetric) plus round-off of
    the product. Measured on tests/stress_synthesis.py's lag3/A=1e-4/W1^2/S/KS in its
    similar realization: at gamma = 2.04385 X had min eig -1.7e8 but an error level of 3e8
    (so the X test passed it; the central controller there destabilizes the loop), while
    M's min eig -6.9e-9 is resolved against its error level 6e-10; both realizations put
    the sign change of M between 2.04400 and 2.04401 (verified reference level 2.0440211).
    """
    n = U.shape[0] // 2
    Ub = U * d[:, None]
    M = Ub[:n, :n].T @ Ub[n:, :n]
    ev = eigvalsh((M + M.T) / 2)
    # relative to the size of the product's terms, not to M itself (X = 0: M is noise)
    scale = norm2(np.abs(Ub[:n, :n].T) @ np.abs(Ub[n:, :n])) if n else 0.0
    if not scale > 0:
        return 0.0, np.inf
    tol = 10 * norm2(M - M.T) + 100 * n * _EPS * scale
    return float(ev[0] / scale), float(tol / scale)


def _sign_resolved(info):
    """True / False when the subspace inertia decides X >= 0 at its error level, else None."""
    m, tol = info.get("inertia", (0.0, np.inf))
    if m > tol:
        return True
    if m < -tol:
        return False
    return None


def _psd_fails(X, floor, settings):
    """True when X has an eigenvalue below -(riccati_psd_rtol ||X|| + round-off level)."""
    ev = eigvalsh(X)
    if not ev.size:
        return False, 0.0
    nrm = float(max(-ev[0], ev[-1]))   # the largest |eigenvalue| (ev ascending)
    rel = float(ev[0] / max(nrm, floor, _TINY))
    return bool(ev[0] < -(settings.riccati_psd_rtol * nrm + floor)), rel


def _sign_test(X, info, schur, settings):
    """``(X fails X >= 0, min eig(X) / ||X||)``: decided by the subspace inertia
    (:func:`_subspace_inertia`) when it is resolved; else by the eigenvalues of X at its
    round-off level (Newton's, for a refined X), a failure re-examined at the data's
    precision (:func:`reexamine`)."""
    bad, rel = _psd_fails(X, info["roundoff"], settings)
    if info.get("refined"):
        return bad, rel              # X from Newton's method, at its own error level
    resolved = _sign_resolved(info)
    if resolved is not None:
        info["sign_by_inertia"] = True
        return not resolved, rel
    if not bad or schur is None:
        return bad, rel
    info["roundoff"] = reexamine(schur, info["roundoff"])
    info["reexamined"] = True
    return _psd_fails(X, info["roundoff"], settings)


def feasibility(N, gamma, settings):
    """Test conditions (i)-(iv) at ``gamma`` for a NormalizedPlant ``N``.

    Returns
    -------
    Feasibility
        With X and Y when feasible (the gains F, L of the central controller only when it
        is built: :func:`gains`; a gamma-iteration tests some fifteen levels for one).
    """
    A, B1, B2, C1, C2, D11 = N.A, N.B1, N.B2, N.C1, N.C2, N.D11
    n = A.shape[0]
    margins = {}
    if not gamma > N.parrott * (1 + settings.riccati_psd_rtol):
        return Feasibility(gamma, False, "gamma <= Parrott lower bound from D11", margins=margins)
    g2 = gamma * gamma
    # X Riccati: H_inf is J_inf of the dual data, both formed without cancellation (._hamiltonian)
    X, why, info = _solve(N.stretch[0], (A.T, C1.T, B1.T, B2.T, D11.T), (A, B1, B2, C1, D11), g2, settings)
    schur = info.pop("_schur", None)
    margins["H"] = info
    if X is None:
        return Feasibility(gamma, False, f"X_inf {_source(info, 'H_inf')}: {why}", margins=margins)
    bad, margins["X_min_eig_rel"] = _sign_test(X, info, schur, settings)
    if bad:
        return Feasibility(gamma, False, "X_inf not positive semidefinite", X=X, margins=margins)
    # Y Riccati (dual)
    Y, why, info = _solve(N.stretch[1], (A, B1, C1, C2, D11), (A.T, C1.T, C2.T, B1.T, D11.T), g2, settings)
    schur = info.pop("_schur", None)
    margins["J"] = info
    if Y is None:
        return Feasibility(gamma, False, f"Y_inf {_source(info, 'J_inf')}: {why}", X=X, margins=margins)
    bad, margins["Y_min_eig_rel"] = _sign_test(Y, info, schur, settings)
    if bad:
        return Feasibility(gamma, False, "Y_inf not positive semidefinite", X=X, Y=Y, margins=margins)
    # rho(X Y) from the symmetric product Y^{1/2} X Y^{1/2} (X, Y >= 0)
    ev, V = eigh(Y)
    Rh = V * np.sqrt(np.clip(ev, 0.0, None))[None, :]
    rho = float(eigvalsh(Rh.T @ X @ Rh)[-1]) if n else 0.0
    margins["rho_XY_over_gamma2"] = rho / g2
    if not rho < g2:
        return Feasibility(gamma, False, "rho(X_inf Y_inf) >= gamma^2", X=X, Y=Y, margins=margins)
    return Feasibility(gamma, True, "feasible", X=X, Y=Y, margins=margins)


def _solve(stretch, ham_data, pencil_data, g2, settings):
    """X_inf (``ham_data`` for :func:`j_hamiltonian`) or Y_inf: from the Hamiltonian, or
    from the extended pencil (:mod:`._pencil`, ``pencil_data``) when the normalization
    stretched the data beyond ``STRETCH_LIMIT`` -- except where the Hamiltonian is block
    triangular and its solution exactly 0 (:func:`_zero_solution`), which the pencil
    would return as round-off of undecided sign (sp211's Y_inf through the pencil:
    gamma_opt 7e-4 high, tests/test_riccati_pencil.py)."""
    Ham, Habs = j_hamiltonian(*ham_data, g2)
    if stretch <= STRETCH_LIMIT:
        return solve_ham(Ham, settings, Habs)
    n = Ham.shape[0] // 2
    if n and not Ham[n:, :n].any():
        out = _zero_solution(Ham, settings)
        if out is not None:
            return out
    return x_pencil(*pencil_data, g2, settings)


def _source(info, name):
    """What the solution came from, for the failure messages."""
    return "extended pencil" if info.get("pencil") else f"Hamiltonian {name}"


def gains(N, feas):
    """``(F, L)`` of a feasible test result: ``F = -R^{-1}(D1.^T C1 + B^T X)``,
    ``L = -(B1 D.1^T + Y C^T) Rt^{-1}`` at ``feas.gamma`` (ZDG 1996 Thm 17.1)."""
    g2, X, Y = feas.gamma * feas.gamma, feas.X, feas.Y
    B1, B2, C1, C2, D11 = N.B1, N.B2, N.C1, N.C2, N.D11
    nw, nu, nz, ny = B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]
    D12 = np.vstack([np.zeros((nz - nu, nu)), np.eye(nu)])
    D21 = np.hstack([np.zeros((ny, nw - ny)), np.eye(ny)])
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D1 = np.hstack([D11, D12])
    Dd1 = np.vstack([D11, D21])
    R = D1.T @ D1
    R[:nw, :nw] -= g2 * np.eye(nw)
    Rt = Dd1 @ Dd1.T
    Rt[:nz, :nz] -= g2 * np.eye(nz)
    F = -np.linalg.solve(R, D1.T @ C1 + B.T @ X)
    L = -np.linalg.solve(Rt, Dd1 @ B1.T + C @ Y).T
    return F, L

