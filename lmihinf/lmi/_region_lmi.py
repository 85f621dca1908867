r"""The LMI-region constraints in the change-of-variables unknowns.

With ``Pi_1 = [[Y, I], [M^T, 0]]`` (Scherer, Gahinet and Chilali 1997, eq. (28)) the
closed-loop quantities become affine in ``v = (X, Y, Ahat, Bhat, Chat, Dhat)`` (ibid.,
eq. (30)):

.. math::

    \Pi_1^T \mathcal{X} \Pi_1 = \begin{bmatrix} Y & I \\ I & X \end{bmatrix}, \qquad
    \Pi_1^T \mathcal{X} \mathcal{A} \Pi_1 = \begin{bmatrix} A Y + B_2 \hat C &
      A + B_2 \hat D C_2 \\ \hat A & X A + \hat B C_2 \end{bmatrix},

``Pi_1^T X_cl B_cl = [B1 + B2 Dhat D21; X B1 + Bhat D21]``,
``C_cl Pi_1 = [C1 Y + D12 Chat, C1 + D12 Dhat C2]``. Chilali and Gahinet's condition
(1996, Theorem 2.2) for ``A_cl`` with ``P = X_cl^{-1}``, congruence-transformed by
``I_k (x) X_cl Pi_1``, is then the LMI (SGC97, eq. (35))

.. math::

    L \otimes \begin{bmatrix} Y & I \\ I & X \end{bmatrix}
    + M \otimes \mathcal{A}_v + M^T \otimes \mathcal{A}_v^T < 0 .

The same expressions serve continuous and discrete time (a discrete region is a set of
the z-plane).
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

__all__ = ["closed_loop_terms", "region_lmis"]


def closed_loop_terms(b, X, Y, Ah, Bh, Ch, Dh, channel, bmat):
    """``(XY, AA, BB, CC, DD)`` of SGC97 eq. (30) for one performance channel.

    ``b`` are the (scaled) plant blocks; ``channel`` the channel's ``B1, C1, D11, D12,
    D21`` (:func:`lmihinf.lmi._channel.channel_blocks`), or None for the affine pair
    ``(XY, AA)`` only (then BB, CC, DD are None).
    """
    A, B2, C2 = b["A"], b["B2"], b["C2"]
    n = A.shape[0]
    eye = np.eye(n)
    XY = bmat([[Y, eye], [eye, X]])
    AA = bmat([[A @ Y + B2 @ Ch, A + B2 @ Dh @ C2], [Ah, X @ A + Bh @ C2]])
    if channel is None:
        return XY, AA, None, None, None
    B1, C1, D11, D12, D21 = (channel[k] for k in ("B1", "C1", "D11", "D12", "D21"))
    BB = bmat([[B1 + B2 @ Dh @ D21], [X @ B1 + Bh @ D21]])
    CC = bmat([[C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2]])
    DD = D11 + D12 @ Dh @ D21
    return XY, AA, BB, CC, DD


def region_lmis(blocks, XY, AA):
    """One expression per characteristic block, each required ``< 0`` (SGC97 eq. (35)).

    Parameters
    ----------
    blocks : sequence of ((k, k) ndarray, (k, k) ndarray)
        ``(L, M)`` of the region, already in the scaled frequency units.
    XY, AA : cvxpy expressions or ndarrays, (2n, 2n), or stacks (N, 2n, 2n) of them
    """
    out = []
    for L, M in blocks:
        if isinstance(AA, np.ndarray):
            # also for stacks of matrices (kron of a matrix with a stack is the stack of krons)
            out.append(np.kron(L, XY) + np.kron(M, AA) + np.kron(M.T, np.swapaxes(AA, -1, -2)))
        else:
            out.append(cp.kron(L, XY) + cp.kron(M, AA) + cp.kron(M.T, AA.T))
    return out
