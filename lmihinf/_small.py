"""LAPACK drivers called directly for the tiny real matrices of one synthesis call.

The numpy wrappers cost several times the LAPACK work on a 4 x 4 matrix: on the
Riccati path ``np.linalg.eigvalsh`` took 12.6 us against 4.5 us for xSYEVD itself,
``np.linalg.eigh`` 16 us against 9 us and ``np.linalg.solve`` of a 2 x 2 system 10 us
against 3 us (the type dispatch, the error-state context and the gufunc set-up), and a
gamma-iteration calls them some hundred times. The drivers are the ones numpy calls
(xSYEVD, xGESV), so the results are the same up to the round-off of a different BLAS
build; failures raise ``np.linalg.LinAlgError`` as numpy does.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["eigvalsh", "eigh", "solve"]

_syevd = sla.lapack.dsyevd
_gesv = sla.lapack.dgesv


def _real(M):
    M = np.asarray(M)
    if M.dtype != np.float64:
        raise TypeError(f"expected a float64 matrix, found {M.dtype}")
    return M


def eigvalsh(M):
    """Ascending eigenvalues of the symmetric float64 matrix ``M`` (its lower triangle)."""
    M = _real(M)
    if not M.size:
        return np.zeros(0)
    w, _, info = _syevd(M, compute_v=0, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"xSYEVD failed (info {info})")
    return w


def eigh(M):
    """``(w, V)``: ascending eigenvalues and orthonormal eigenvectors of the symmetric
    float64 matrix ``M`` (its lower triangle)."""
    M = _real(M)
    if not M.size:
        return np.zeros(0), np.zeros(M.shape)
    w, V, info = _syevd(M, compute_v=1, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"xSYEVD failed (info {info})")
    return w, V


def solve(M, B):
    """``M^{-1} B`` for a square float64 ``M`` by LU with partial pivoting (xGESV)."""
    M, B = _real(M), _real(B)
    if not M.size or not B.size:
        return np.zeros((M.shape[1],) + B.shape[1:])
    _, _, X, info = _gesv(M, B)
    if info != 0:
        raise np.linalg.LinAlgError(f"xGESV: singular matrix (info {info})")
    return X
