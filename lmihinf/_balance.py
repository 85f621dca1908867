"""Diagonal balancing (LAPACK xGEBAL) without scipy's spurious cast warning and overhead.

``scipy.linalg.matrix_balance`` with ``permute=False`` converts xGEBAL's scale factors
(powers of two) to integers as if they were permutation indices (``ps.astype(int)`` in
``scipy/linalg/_basic.py``, scipy 1.17). A badly scaled realization -- the plants this
library is for -- needs factors beyond 2**63, so the cast overflows and numpy warns
``RuntimeWarning: invalid value encountered in cast``; the scaling itself is correct.
Without permutation the permutation is the identity, so :func:`matrix_balance` calls
xGEBAL directly for ``permute=False``: no cast, and a tenth of the call's cost (3 us
against 40 us for an 8 x 8 Hamiltonian, which the Riccati gamma-iteration balances twice
per gamma).
"""

import numpy as np
import scipy.linalg as sla

__all__ = ["matrix_balance", "balance_exact", "balance_io", "exact_scaling", "io_scaling", "scaled"]


def matrix_balance(A, permute=False, separate=True, **kwargs):
    """``scipy.linalg.matrix_balance(A, permute, separate=separate, ...)``; for
    ``permute=False, separate=True`` xGEBAL itself: ``(B, (scaling, identity))``."""
    if permute or not separate or kwargs:
        with np.errstate(invalid="ignore"):
            return sla.matrix_balance(A, permute=permute, separate=separate, **kwargs)
    A = np.asarray(A)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError("The data matrix for balancing should be square.")
    if not np.all(np.isfinite(A)):
        raise ValueError("array must not contain infs or NaNs")
    n = A.shape[0]
    if n == 0:
        return A.astype(float), (np.ones(0), np.arange(0))
    # the float64 driver without get_lapack_funcs' type dispatch (a third of the call)
    gebal = sla.lapack.dgebal if A.dtype == np.float64 else sla.get_lapack_funcs(("gebal",), (A,))[0]
    B, lo, hi, ps, info = gebal(A, scale=1, permute=0)
    if info < 0:
        raise ValueError(f"xGEBAL: illegal value in argument number {-info}")
    scaling = np.ones(n)
    scaling[lo:hi + 1] = ps[lo:hi + 1]
    return B, (scaling, np.arange(n))


def balance_exact(A, B=None, C=None):
    """``(A_b, B_b, C_b)``: ``(A, B, C)`` under the diagonal similarity that balances ``A``.

    The scaling is by exact powers of 2 (LAPACK xGEBAL without permutation), so there is
    no round-off: ``A_b`` has the eigenvalues of ``A``, ``(A_b, B_b, C_b)`` the same
    transfer function, and norms that do not depend on the data's choice of state units.
    ``B`` and ``C`` may be None (returned as None).
    """
    return scaled(exact_scaling(A), A, B, C)


def exact_scaling(A):
    """The powers of 2 ``s`` of :func:`balance_exact` (``A_b = diag(s)^{-1} A diag(s)``)."""
    _, (s, _) = matrix_balance(A, permute=False, separate=True)
    return 2.0 ** np.round(np.log2(s))


def scaled(s, A, B=None, C=None):
    """``(A, B, C)`` under the diagonal similarity ``diag(s)`` (:func:`balance_exact`)."""
    return ((A * s[None, :]) / s[:, None], None if B is None else B / s[:, None],
            None if C is None else C * s[None, :])


def io_scaling(A, Bs=(), Cs=(), canonical=False):
    """Powers of 2 ``s`` balancing A together with its input and output maps.

    xGEBAL on ``[[|A|, |B| 1], [1^T |C|, 0]]`` (``B``, ``C`` the horizontal and vertical
    stacks of ``Bs`` and ``Cs``), the border's factor divided out: ``diag(s)^{-1} A diag(s)``
    and ``diag(s)^{-1} B``, ``C diag(s)`` have rows and columns of comparable size. A alone
    does not always undo a scaling of the states (a companion-form A is balanced in many
    scalings; the input and output maps decide between them).

    ``canonical``: xGEBAL stops within a factor of 2 of balance, where it stops depends
    on where it started, so two realizations that differ by an exact scaling of the
    states were balanced into different data (and an SDP solver succeeded on one and
    not the other). With ``canonical`` the scaling is the minimizer of
    ``||diag(d)^{-1} M diag(d)||_F`` itself (:func:`_osborne_newton`, unique up to a
    common factor when the bordered matrix is irreducible), rounded to powers of 2:
    exact rescalings of the states then give bit-identical balanced data.
    """
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = np.abs(A)
    if len(Bs):
        M[:n, n] = np.abs(np.hstack(Bs)).sum(axis=1)
    if len(Cs):
        M[n, :n] = np.abs(np.vstack(Cs)).sum(axis=0)
    _, (sc, _) = matrix_balance(M, permute=False, separate=True)
    x = np.log2(sc)
    if canonical and n:
        x = x + _osborne_newton(M * sc[None, :] / sc[:, None])
    return 2.0 ** np.round(x[:n] - x[n])


def _osborne_newton(M, tol=1e-12, max_iter=50):
    """``y`` (log2) minimizing ``sum_ij (M_ij 2^(y_j - y_i))^2`` over the off-diagonal
    entries, ``y[-1] = 0``: Newton's method on this convex function of ``y`` (its Hessian
    a weighted graph Laplacian), from ``y = 0`` (M already balanced by xGEBAL, so the
    exponentials stay moderate) with a backtracking line search."""
    W = np.square(M)
    np.fill_diagonal(W, 0.0)
    m = W.shape[0]
    ln2 = np.log(2.0)
    y = np.zeros(m)

    def terms(y):
        return W * np.exp(2 * ln2 * (y[None, :] - y[:, None]))

    E = terms(y)
    f = E.sum()
    if not f > 0:
        return y
    for _ in range(max_iter):
        g = 2 * ln2 * (E.sum(axis=0) - E.sum(axis=1))
        if np.abs(g).max() <= tol * f:
            break
        S = E + E.T
        H = 4 * ln2 * ln2 * (np.diag(S.sum(axis=1)) - S)
        step = np.zeros(m)
        step[:-1] = np.linalg.lstsq(H[:-1, :-1], -g[:-1], rcond=None)[0]
        t = 1.0
        while t > 1e-8:
            E_new = terms(y + t * step)
            if E_new.sum() <= f:
                break
            t *= 0.5
        else:
            break
        y, E, f = y + t * step, E_new, E_new.sum()
    return y


def balance_io(A, B, C):
    """``(A, B, C)`` under the exact diagonal similarity of :func:`io_scaling`."""
    return scaled(io_scaling(A, (B,), (C,)), A, B, C)
