"""The Hamiltonian J_inf of the Glover-Doyle test in closed form, free of cancellation.

ZDG 1996 Theorem 17.1 writes ``J = [A^T, 0; -B1 B1^T, -A] - [C^T; -B1 D.1^T] Rt^{-1}
[D.1 B1^T, C]`` with ``Rt = D.1 D.1^T - diag(gamma^2 I, 0)``. Formed as written, its
blocks are differences of large terms that cancel exactly: with ``D21 = [0, I]`` and
``w = [w1; w2]`` (``w2`` the measured noise), ``Rt [0; I] = D.1[:, w2]``, so the
constant term ``Q = B1 (I - D.1^T Rt^{-1} D.1) B1^T`` has no ``w2`` part at all. For
S/KS designs (one reference input, measured: ``w = w2``) Q is exactly zero, while the
formula above returns ``eps |B1|^2``. That round-off is amplified by the Lyapunov operator
of ``A - B1 C2`` -- whose eigenvalues include every weight pole (a zero of P21), at
``-1e-7`` for a near-integrator or a ZOH-sampled weight through the bilinear image, doubled
by W1^2 -- into Y_inf ~ 1e-4 and eigenvalues of J on the imaginary axis at some levels and
not at others (measured on tests/stress_synthesis.py's lag1/A=1e-4/W1^2/SKS/dt=1e-3: an
error of 4e-19 in Q made Y_inf of order 4e-4 where it is 0).

With ``D11 = [D11a, D11b]`` (columns w1, w2), ``B1 = [B1a, B1b]``, the block inversion of
Rt (Schur complement ``D11a D11a^T - gamma^2 I``) gives, exactly::

    M  = gamma^2 I - D11a^T D11a,       N = gamma^2 I - D11a D11a^T    (both > 0 above Parrott)
    Ct = C1 - D11b C2
    Ay = A - B1b C2 + B1a M^{-1} D11a^T Ct
    Q  = gamma^2 B1a M^{-1} B1a^T
    G  = Ct^T N^{-1} Ct - C2^T C2
    J  = [[Ay^T, G], [-Q, -Ay]]

(for D11 = 0 the familiar ``[[(A - B1b C2)^T, gamma^-2 C1^T C1 - C2^T C2], [-B1a B1a^T,
-(A - B1b C2)]]``). H_inf is the same matrix for the dual data
``(A^T, C1^T, B1^T, B2^T, D11^T)`` (D12 = [0; I] is the dual of D21 = [0, I]).
"""

from __future__ import annotations

import numpy as np

from .._small import solve

__all__ = ["j_hamiltonian", "l2_offset"]


def j_hamiltonian(A, B1, C1, C2, D11, g2):
    """``(J, Jabs)``: J_inf of the normalized data at ``gamma^2 = g2`` and a function that
    returns the entry-by-entry magnitude of the terms it is formed from (its round-off
    level, for :mod:`._ric`; formed only on the rare paths that need it: a third of this
    function's cost, twice per gamma tested).

    Shapes: A (n, n), B1 (n, nw), C1 (nz, n), C2 (ny, n), D11 (nz, nw), ``D21 = [0, I]``.
    """
    ny, nw = C2.shape[0], B1.shape[1]
    c = nw - ny
    D11a, D11b = D11[:, :c], D11[:, c:]
    B1a, B1b = B1[:, :c], B1[:, c:]
    M = g2 * np.eye(c) - D11a.T @ D11a
    Nm = g2 * np.eye(D11.shape[0]) - D11a @ D11a.T
    Ct = C1 - D11b @ C2
    MD = solve(M, D11a.T) if c else np.zeros((0, C1.shape[0]))
    MB = solve(M, B1a.T) if c else np.zeros((0, A.shape[0]))
    NC = solve(Nm, Ct)
    Ay = A - B1b @ C2 + B1a @ (MD @ Ct)
    Q = g2 * (B1a @ MB)
    G = Ct.T @ NC - C2.T @ C2
    Q, G = (Q + Q.T) / 2, (G + G.T) / 2
    J = _blocks(Ay.T, G, -Q, -Ay)

    def terms():
        a = np.abs
        Ayabs = a(A) + a(B1b) @ a(C2) + a(B1a) @ a(MD) @ a(Ct)
        Gabs = a(Ct.T) @ a(NC) + a(C2.T) @ a(C2)
        Qabs = g2 * a(B1a) @ a(MB)
        return _blocks(Ayabs.T, Gabs, Qabs, Ayabs)

    return J, terms


def _blocks(M11, M12, M21, M22):
    """``np.block([[M11, M12], [M21, M22]])`` of four n x n blocks (a tenth of its cost)."""
    n = M11.shape[0]
    out = np.empty((2 * n, 2 * n))
    out[:n, :n], out[:n, n:], out[n:, :n], out[n:, n:] = M11, M12, M21, M22
    return out


def l2_offset(B1, C1, C2, D11, Y, g2):
    """``B1b + L2`` in closed form: L2, the y-columns of ``L = -(B1 D.1^T + Y C^T) Rt^{-1}``.

    By the block inversion above, ``(B1 D.1^T Rt^{-1})_y = B1b + B1a M^{-1} D11a^T D11b`` and
    ``(C^T Rt^{-1})_y = C2^T + Ct^T N^{-1} D11b``, so::

        B1b + L2 = -(B1a M^{-1} D11a^T D11b + Y (C2^T + Ct^T N^{-1} D11b))

    -- exactly 0 for an S/KS design with Y_inf = 0, where the generic solve leaves
    ``eps |B1|``. The central controller needs this difference, not L2 (:mod:`._central`).
    """
    ny, nw = C2.shape[0], B1.shape[1]
    c = nw - ny
    D11a, D11b = D11[:, :c], D11[:, c:]
    B1a = B1[:, :c]
    Ct = C1 - D11b @ C2
    Nm = g2 * np.eye(D11.shape[0]) - D11a @ D11a.T
    out = Y @ (C2.T + Ct.T @ np.linalg.solve(Nm, D11b))
    if c:
        M = g2 * np.eye(c) - D11a.T @ D11a
        out = out + B1a @ np.linalg.solve(M, D11a.T @ D11b)
    return -out
