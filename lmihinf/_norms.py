"""The spectral norm of a small matrix without ``np.linalg.norm``'s generic overhead.

``np.linalg.norm(M, 2)`` moves axes and dispatches on ``ord`` before its SVD: 35 us for a
4 x 4 matrix against 14 us for the SVD itself, and the Riccati path takes some forty
spectral norms per call (assumption report, normalization, the feasibility test at each
gamma, the frequency responses of the verification). :func:`norm2` is the same number
(the largest of the same singular values).
"""

import numpy as np

__all__ = ["norm2"]


def norm2(M):
    """Largest singular value of the 2-D array ``M`` (0.0 when ``M`` is empty)."""
    return float(np.linalg.svd(M, compute_uv=False)[0]) if M.size else 0.0
