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

__all__ = ["matrix_balance", "balance_exact", "balance_io", "exact_scaling", "io_scaling", "scaled", "state_scaling"]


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
    does not always fix a scaling of the states (a triangular or diagonal A is balanced
    in many); the input and output maps decide between them.

    ``canonical``: xGEBAL stops within a factor of 2 of balance, where it stops depends
    on where it started, so two realizations that differ by an exact scaling of the
    states were balanced into different data (and an SDP solver succeeded on one and
    not the other). With ``canonical`` the scaling is the minimizer of
    ``||diag(d)^{-1} M diag(d)||_F`` itself (:func:`_osborne_newton`), rounded to powers
    of 2: the bordered matrix of a rescaled realization is an exact diagonal similarity
    of the original's, so exact rescalings of the states give bit-identical balanced data
    wherever the minimizer is unique (M irreducible).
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
        y = _osborne_newton(M * sc[None, :] / sc[:, None])
        x = x + (y if y is not None else 0.0)
    return 2.0 ** np.round(x[:n] - x[n])


def state_scaling(A, Bs=(), Cs=()):
    """Powers of 2 ``s`` balancing A alone, canonically, the common factor fixed by the
    maps (:func:`_common_factor`); :func:`io_scaling` (canonical) when A is reducible.

    For norms of the data as given (:mod:`lmihinf._h2`): the input and output maps do
    not pull the states apart -- in :func:`io_scaling` a B of 1e150 had stretched a
    2-state A to entries of 1e50 and 1e-50 and the Gramian to 0 (review, 2026-12-18).
    """
    n = A.shape[0]
    if n:
        _, (sa, _) = matrix_balance(np.abs(A), permute=False, separate=True)
        y = _osborne_newton(np.abs(A) * sa[None, :] / sa[:, None], fixed=False)
        if y is not None:
            return 2.0 ** np.round(_common_factor(np.log2(sa) + y, Bs, Cs))
    return io_scaling(A, Bs, Cs, canonical=True)


def _common_factor(x, Bs, Cs):
    """``x`` (log2 of a state scaling of A alone, fixed up to a common factor) shifted so
    that the scaled B and C have equal norms (or the one that is nonzero unit norm): the
    same shift in every realization, so the scaling is canonical with the maps too."""
    d = 2.0 ** x
    nb = np.linalg.norm(np.hstack(Bs) / d[:, None]) if len(Bs) else 0.0
    nc = np.linalg.norm(np.vstack(Cs) * d[None, :]) if len(Cs) else 0.0
    if nb > 0 and nc > 0:
        return x + 0.5 * np.log2(nb / nc)
    if nb > 0:
        return x + np.log2(nb)
    if nc > 0:
        return x - np.log2(nc)
    return x - x.max()


def _osborne_newton(M, tol=1e-12, max_iter=60, fixed=True):
    """``y`` (log2) minimizing ``sum_ij (M_ij 2^(y_j - y_i))^2`` over the off-diagonal
    entries, ``y[-1] = 0``: Newton's method on this convex function of ``y`` (its Hessian
    a weighted graph Laplacian), from ``y = 0`` (M already balanced by xGEBAL, so the
    exponentials stay moderate). At the minimizer every node is balanced, its row and
    column sums of squares equal; a step is taken (halved as needed) when it reduces the
    largest imbalance ``|col_i - row_i| / (col_i + row_i)``, and the iteration stops
    below ``tol``. Neither the objective nor its gradient decides: both are dominated by
    the large entries, and a weakly coupled state (a back edge of 1e-8) had stopped two
    rescalings 0.7 apart in log2 (review of 2026-12-18).

    None (xGEBAL's scaling kept) when the minimizer does not exist or is not unique --
    the graph of M is not strongly connected (a state no input reaches or no output
    sees) -- or Newton does not converge within ``max_iter``: canonical where it can be,
    never worse than xGEBAL. ``fixed``: ``y[-1] = 0`` (the bordered matrix's border);
    else ``y`` is normalized to ``max(y) = 0`` (M alone, defined up to a common factor)."""
    from scipy.sparse.csgraph import connected_components

    W = np.square(M)
    np.fill_diagonal(W, 0.0)
    m = W.shape[0]
    y = np.zeros(m)
    if m < 2 or connected_components(W > 0, directed=True, connection="strong")[0] != 1:
        return None
    ln2 = np.log(2.0)

    def state(y):
        E = W * np.exp(2 * ln2 * (y[None, :] - y[:, None]))
        c, r = E.sum(axis=0), E.sum(axis=1)
        return E, c, r, float(np.max(np.abs(c - r) / (c + r)))

    E, c, r, imb = state(y)
    for _ in range(max_iter):
        if imb <= tol:
            break
        g = 2 * ln2 * (c - r)
        S = E + E.T
        H = 4 * ln2 * ln2 * (np.diag(S.sum(axis=1)) - S)
        step = np.zeros(m)
        step[:-1] = np.linalg.lstsq(H[:-1, :-1], -g[:-1], rcond=None)[0]
        if not np.all(np.isfinite(step)):
            return None
        t = 1.0
        while t > 1e-6:
            new = state(y + t * step)
            if new[3] < imb:
                break
            t *= 0.5
        else:
            break
        y = y + t * step
        E, c, r, imb = new
    if imb > 1e-6:
        return None
    return y if fixed else y - y.max()


def balance_io(A, B, C):
    """``(A, B, C)`` under the exact diagonal similarity of :func:`state_scaling`."""
    return scaled(state_scaling(A, (B,), (C,)), A, B, C)
