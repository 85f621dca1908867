"""Small dense linear-algebra helpers of the LMI method."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["null_basis", "sym", "min_eig"]


def null_basis(M, rank_rtol, sparse=False):
    """A basis of the null space of M (columns): orthonormal, or with an identity block.

    The rank comes from the SVD: a singular value counts as zero when it is below
    ``rank_rtol * max(1, sigma_max)`` (the data are scaled to unit size before this is
    called, so ``max(1, .)`` only guards an all-zero M, whose null space is everything).

    ``sparse=False``: the right singular vectors (orthonormal). ``sparse=True``:
    ``N[perm] = [-E; I]`` from a column-pivoted QR of the row space's orthonormal basis
    ``V1^T P = Q [R11, R12]``, ``E = R11^{-1} R12`` (pivoting keeps ``|E|`` at most 1 in
    practice). All rows but ``rank`` of that ``N`` are unit vectors, so a congruence
    ``N^T M(R) N`` keeps the sparsity of the affine map ``R -> M(R)``: each entry of R then
    reaches O(n) entries of the projected LMI instead of all of them, which is what the
    KKT factorization of the SDP solver pays for.
    """
    M = np.atleast_2d(np.asarray(M, float))
    rows, cols = M.shape
    if rows == 0 or cols == 0:
        return np.eye(cols)
    _, s, vt = np.linalg.svd(M)
    r = int(np.sum(s > rank_rtol * max(1.0, s[0] if s.size else 0.0)))
    if not sparse:
        return vt[r:].T.copy()
    if r == 0:
        return np.eye(cols)
    _, R, piv = sla.qr(vt[:r], mode="economic", pivoting=True)
    E = sla.solve_triangular(R[:, :r], R[:, r:])
    N = np.zeros((cols, cols - r))
    N[piv[:r]] = -E
    N[piv[r:], np.arange(cols - r)] = 1.0
    return N


def sym(M):
    return 0.5 * (M + M.T)


def min_eig(M):
    """Smallest eigenvalue of the symmetric part of M (inf for an empty matrix)."""
    if M.size == 0:
        return float("inf")
    return float(np.linalg.eigvalsh(sym(M))[0])
