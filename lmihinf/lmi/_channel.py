r"""The blocks of one performance channel, reduced to the directions that reach the loop.

A channel ``w[wi] -> z[zi]`` of the plant enters every closed loop only through
``G = [B1; D21; D11]`` (its inputs) and ``H = [C1, D12, D11]`` (its outputs):
``B_cl = [B1 + B2 D_K D21; B_K D21]``, ``C_cl = [C1 + D12 D_K C2, D12 C_K]``,
``D_cl = D11 + D12 D_K D21``. With ``V = [V1, V0]`` orthogonal, ``G V0 = 0``, and
``U = [U1, U0]`` orthogonal, ``U0^T H = 0``, every closed loop satisfies

.. math::

    U^T T_{zw} V = \begin{bmatrix} U_1^T T_{zw} V_1 & 0 \\ 0 & 0 \end{bmatrix},

so the channel ``w1 = V1^T w -> z1 = U1^T z`` has the same H-infinity and H2 norms as
the original for every controller, and its bounded-real and H2 inequalities are those of
the original up to an orthogonal congruence and a decoupled block (``-I`` or ``-g I``)
that holds by itself. The reduced channel has ``rank G`` inputs and ``rank H`` outputs
(at most ``n + ny + nz`` and ``n + nu + nw``): on the wide weighted plants, where
``nw, nz`` exceed the state dimension, the LMIs shrink, and the cost of Clarabel's KKT
factorization with them (its PSD cones' blocks are dense, of the square of the
triangle's size).
"""

from __future__ import annotations

import numpy as np

__all__ = ["channel_blocks"]


def _rank(s, rank_rtol):
    """The numerical rank, at least 1 (a channel without effect keeps one zero direction,
    so that no block of the LMIs is empty)."""
    return max(1, int(np.sum(s > rank_rtol * max(1.0, s[0] if s.size else 0.0))))


def channel_blocks(b, zi, wi, rank_rtol):
    """``B1, C1, D11, D12, D21`` of the channel ``w[wi] -> z[zi]``, reduced (module notes).

    Parameters
    ----------
    b : dict
        The (scaled) plant blocks.
    zi, wi : index arrays
    rank_rtol : float
        A singular value of ``G`` or ``H`` counts as zero below ``rank_rtol`` times the
        largest (times at least 1; the data are scaled to unit size).

    Returns
    -------
    dict
        Keys ``B1, C1, D11, D12, D21`` (``rank G`` columns of w, ``rank H`` rows of z).
    """
    B1, C1 = b["B1"][:, wi], b["C1"][zi]
    D11, D12, D21 = b["D11"][np.ix_(zi, wi)], b["D12"][zi], b["D21"][:, wi]
    if B1.shape[1]:
        _, s, vt = np.linalg.svd(np.vstack([B1, D21, D11]), full_matrices=False)
        V1 = vt[:_rank(s, rank_rtol)].T
        B1, D21, D11 = B1 @ V1, D21 @ V1, D11 @ V1
    if C1.shape[0]:
        u, s, _ = np.linalg.svd(np.hstack([C1, D12, D11]), full_matrices=False)
        U1 = u[:, :_rank(s, rank_rtol)]
        C1, D12, D11 = U1.T @ C1, U1.T @ D12, U1.T @ D11
    return dict(B1=B1, C1=C1, D11=D11, D12=D12, D21=D21)
