"""The bilinear (Tustin, alpha = 1) map between discrete and continuous time.

``z = (1 + s) / (1 - s)`` maps the open left half plane onto the open unit disk and the
imaginary axis onto the unit circle, so ``||G||_inf`` and stability are preserved exactly
(Green and Limebeer 1995, Linear Robust Control, Sec. 8.1; Safonov, Limebeer, Chiang
1989, Sec. 5). With ``G(z) = D + C (zI - A)^{-1} B`` and ``(A + I)`` invertible::

    Gc(s) = G((1 + s)/(1 - s)):
      Ac = (A + I)^{-1} (A - I),   Bc = sqrt(2) (A + I)^{-1} B,
      Cc = sqrt(2) C (A + I)^{-1}, Dc = D - C (A + I)^{-1} B

and back, for ``(I - Ac)`` invertible::

      A = (I - Ac)^{-1} (I + Ac),  B = sqrt(2) (I - Ac)^{-1} Bc,
      C = sqrt(2) Cc (I - Ac)^{-1}, D = Dc + Cc (I - Ac)^{-1} Bc.

A pole at ``z = -1`` would go to ``s = infinity`` (an improper Gc). Because ``G(-z)`` has
the same H-infinity norm and stability as ``G(z)`` (the unit disk is symmetric), the map
is composed with ``z -> -z`` (realization ``(-A, B, -C, D)``) whenever ``A - I`` is better
conditioned than ``A + I``. Poles at *both* ``z = 1`` and ``z = -1`` (controllable and
observable, or no stabilizing controller would exist) are first moved by a static output
feedback ``u = F0 y + v`` (:func:`static_feedback`); the controller for ``v`` is then
``K - F0``, so the final controller is ``K = F0 + K_v`` with the same closed loop.
"""

from __future__ import annotations

import numpy as np

__all__ = ["to_continuous", "to_discrete", "flip", "static_feedback", "plant_image", "controller_preimage"]

_SQRT2 = np.sqrt(2.0)


def to_continuous(A, B, C, D):
    """``(Ac, Bc, Cc, Dc)`` of ``G((1 + s)/(1 - s))``."""
    n = A.shape[0]
    Mi = np.eye(n) + A
    AB = np.linalg.solve(Mi, np.hstack([A - np.eye(n), B]))
    Ac, MiB = AB[:, :n], AB[:, n:]
    Cc = _SQRT2 * np.linalg.solve(Mi.T, C.T).T
    return Ac, _SQRT2 * MiB, Cc, D - C @ MiB


def to_discrete(Ac, Bc, Cc, Dc):
    """``(A, B, C, D)`` of ``Gc((z - 1)/(z + 1))``."""
    n = Ac.shape[0]
    Mi = np.eye(n) - Ac
    AB = np.linalg.solve(Mi, np.hstack([np.eye(n) + Ac, Bc]))
    A, MiB = AB[:, :n], AB[:, n:]
    C = _SQRT2 * np.linalg.solve(Mi.T, Cc.T).T
    return A, _SQRT2 * MiB, C, Dc + Cc @ MiB


def plant_image(P, kind):
    """The continuous image of the discrete GeneralizedPlant P: ``(Ac, Bc, Cc, Dc)`` of
    ``G((1 + s)/(1 - s))``, composed with ``z -> -z`` first when ``kind`` starts with
    ``"flipped"``."""
    A = np.asarray(P.A, float)
    B = np.hstack([P.B1, P.B2])
    C = np.vstack([P.C1, P.C2])
    D = np.block([[P.D11, P.D12], [P.D21, P.D22]])
    return to_continuous(*(flip(A, B, C, D) if kind.startswith("flipped") else (A, B, C, D)))


def controller_preimage(Ak, Bk, Ck, Dk, kind):
    """The discrete controller of an image's controller (the inverse of :func:`plant_image`)."""
    data = to_discrete(Ak, Bk, Ck, Dk)
    return flip(*data) if kind.startswith("flipped") else data


def flip(A, B, C, D):
    """Realization of ``G(-z)``: ``(-A, B, -C, D)``."""
    return -A, B, -C, D


def static_feedback(P, F0):
    """The plant seen by ``v`` when ``u = F0 y + v`` is applied to P (a GeneralizedPlant).

    With ``M = (I - D22 F0)^{-1}``: ``y = M (C2 x + D21 w + D22 v)`` and every block follows
    by substitution; ``F_l(P, F0 + K_v) = F_l(P_F0, K_v)`` for every ``K_v``.
    """
    M = np.linalg.inv(np.eye(P.ny) - P.D22 @ F0)
    FM = F0 @ M
    return P.replace(A=P.A + P.B2 @ FM @ P.C2, B1=P.B1 + P.B2 @ FM @ P.D21,
                     B2=P.B2 + P.B2 @ FM @ P.D22, C1=P.C1 + P.D12 @ FM @ P.C2,
                     D11=P.D11 + P.D12 @ FM @ P.D21, D12=P.D12 + P.D12 @ FM @ P.D22,
                     C2=M @ P.C2, D21=M @ P.D21, D22=M @ P.D22)
