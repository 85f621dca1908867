"""The spectral norm of a small matrix without ``np.linalg.norm``'s generic overhead.

``np.linalg.norm(M, 2)`` moves axes and dispatches on ``ord`` before its SVD: 35 us for a
4 x 4 matrix against 14 us for the SVD itself, and the Riccati path takes some forty
spectral norms per call (assumption report, normalization, the feasibility test at each
gamma, the frequency responses of the verification). :func:`norm2` is the same number
(the largest of the same singular values), for a float64 matrix from LAPACK xGESDD
itself, the driver ``np.linalg.svd`` calls (7 us instead of 10 us on 4 x 4).
"""

import numpy as np
import scipy.linalg as sla

__all__ = ["norm1", "norm2"]

_gesdd = sla.lapack.dgesdd


def norm2(M):
    """Largest singular value of the 2-D array ``M`` (0.0 when ``M`` is empty)."""
    if not M.size:
        return 0.0
    if M.dtype == np.float64:
        _, s, _, info = _gesdd(M, compute_uv=0)
        if info == 0:
            return float(s[0])
    # other types, and the failures (a NaN entry), as numpy reports them
    return float(np.linalg.svd(M, compute_uv=False)[0])


def norm1(M):
    """``np.linalg.norm(M, 1)``, the largest column sum (0.0 when ``M`` is empty), without
    its dispatch."""
    return float(np.abs(M).sum(axis=0).max()) if M.size else 0.0
