r"""Scaling of the plant data before an LMI is built, and the way back.

The LMI solver works on a scaled plant ``Ps`` related to the user's plant ``P`` by

* a state transformation ``x = T xs`` (``T`` diagonal from balancing A first; after a
  first solve, the diagonal that equalizes the diagonals of the certificates R and S);
* input/output scalings ``u = du * us``, ``y = dy * ys`` (diagonal, powers of 2);
* exogenous scalings ``w = cw * ws``, ``z = cz * zs`` (scalars), so that
  ``||Tzs ws|| = (cw / cz) ||Tzw||``: they bring the optimal level near 1;
* for continuous time a frequency scaling ``s = alpha * ss`` (``alpha`` a power of 2
  near ``||A||``), which leaves every H-infinity norm unchanged.

None of these changes the problem: the controller and the certificates are mapped back
exactly (:meth:`Scaling.controller_back`, :meth:`Scaling.certificate_back`). Their only
purpose is to give the SDP data of unit size and the certificates (R, S) a spread of
eigenvalues the interior-point solver can resolve; the stiff mixed-sensitivity plants
(weights with poles at 1e-3 next to poles at 1e2) are not solvable without them.

Certificate mapping (derived by congruence of the LMIs of Gahinet-Apkarian 1994, eqs.
(4.18)-(4.20)): ``R = T Rs T^T / (cw cz)``, ``S = cw cz T^{-T} Ss T^{-1}``; the
change-of-variables matrices map as ``Y`` like R and ``X`` like S. ``alpha`` cancels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._balance import io_scaling

__all__ = ["Scaling", "balance_state", "initial_scaling", "certificate_scaling", "modal_scaling", "pow2"]


def pow2(v):
    """Round positive numbers to the nearest power of two (exact in floating point)."""
    v = np.asarray(v, float)
    return np.exp2(np.round(np.log2(v)))


@dataclass(frozen=True)
class Scaling:
    """``x = T xs``, ``u = du us``, ``y = dy ys``, ``w = cw ws``, ``z = cz zs``, ``s = alpha ss``.

    Attributes
    ----------
    T : (nx, nx) ndarray
    du : (nu,) ndarray
    dy : (ny,) ndarray
    cw, cz, alpha : float
    """

    T: np.ndarray
    du: np.ndarray
    dy: np.ndarray
    cw: float
    cz: float
    alpha: float

    @property
    def gamma_factor(self):
        """``gamma_scaled = gamma_factor * gamma``."""
        return self.cw / self.cz

    def apply(self, blocks):
        """The scaled plant blocks (a dict keyed by A, B1, ..., D22)."""
        T, a = self.T, self.alpha
        ra = np.sqrt(a)
        Ti = lambda M: np.linalg.solve(T, M)  # noqa: E731 - T^{-1} M, never an inverse
        b = blocks
        return dict(
            A=Ti(b["A"] @ T) / a,
            B1=Ti(b["B1"]) * (self.cw / ra),
            B2=Ti(b["B2"] * self.du[None, :]) / ra,
            C1=(b["C1"] @ T) / (self.cz * ra),
            C2=(b["C2"] @ T) / (self.dy[:, None] * ra),
            D11=b["D11"] * (self.cw / self.cz),
            D12=b["D12"] * self.du[None, :] / self.cz,
            D21=b["D21"] * self.cw / self.dy[:, None],
            D22=b["D22"] * self.du[None, :] / self.dy[:, None],
        )

    def then(self, other):
        """The composition: first ``self``, then ``other`` on the already scaled plant."""
        return Scaling(T=self.T @ other.T, du=self.du * other.du, dy=self.dy * other.dy,
                       cw=self.cw * other.cw, cz=self.cz * other.cz, alpha=self.alpha * other.alpha)

    def controller_back(self, Ak, Bk, Ck, Dk):
        """Controller of the scaled plant -> controller of the user's plant (u = K y)."""
        a, ra = self.alpha, np.sqrt(self.alpha)
        return (Ak * a, Bk * ra / self.dy[None, :], Ck * ra * self.du[:, None],
                Dk * self.du[:, None] / self.dy[None, :])

    def certificate_back(self, M, kind):
        """Map a scaled certificate back: ``kind="R"`` for R and Y, ``"S"`` for S and X."""
        T = self.T
        c = self.cw * self.cz
        if kind == "R":
            return T @ M @ T.T / c
        Ti = np.linalg.inv(T) if T.size else T  # diagonal or well-conditioned by construction
        return c * Ti.T @ M @ Ti


    def certificate_to(self, M, kind):
        """The inverse of :meth:`certificate_back`: user coordinates -> scaled ones."""
        T = self.T
        c = self.cw * self.cz
        if kind == "R":
            return c * np.linalg.solve(T, np.linalg.solve(T, M).T).T
        return T.T @ M @ T / c


def balance_state(blocks, io=True):
    """Diagonal ``t`` (powers of 2) balancing A together with ``[B1, B2]`` and ``[C1; C2]``
    (:func:`lmihinf._balance.io_scaling`), or A alone (``io=False``). A alone did not
    undo an exact rescaling of the states of SGC97's example 7 (a factor 2^30 left: the
    mixed and H-infinity designs failed from there; tests/test_mixed.py), the input and
    output maps decide it."""
    if io:
        return io_scaling(blocks["A"], (blocks["B1"], blocks["B2"]), (blocks["C1"], blocks["C2"]), canonical=True)
    return io_scaling(blocks["A"])


def initial_scaling(blocks, dt, io=True):
    """Balancing, input/output and exogenous normalization before the first solve.

    Parameters
    ----------
    blocks : dict
        Plant blocks A, B1, ..., D22.
    dt : float
        0 for continuous time (frequency scaling allowed), > 0 for discrete time.
    io : bool
        The states balanced with the input and output maps (default), or by A alone.
    """
    A = blocks["A"]
    n = A.shape[0]
    t = balance_state(blocks, io) if n else np.ones(0)
    T = np.diag(t)
    A1 = A * (t[None, :] / t[:, None])
    alpha = 1.0
    if dt == 0 and n:
        nrm = np.linalg.norm(A1, 2)
        alpha = float(pow2(nrm)) if nrm > 0 else 1.0
    ra = np.sqrt(alpha)
    B2 = blocks["B2"] / t[:, None] / ra
    C2 = blocks["C2"] * t[None, :] / ra

    def unit(v):
        v = np.asarray(v, float)
        return np.where(v > 0, pow2(np.where(v > 0, v, 1.0)), 1.0)

    du = 1.0 / unit(np.linalg.norm(np.vstack([B2, blocks["D12"]]), axis=0))
    dy = unit(np.linalg.norm(np.hstack([C2, blocks["D21"]]), axis=1))
    B1 = blocks["B1"] / t[:, None] / ra
    C1 = blocks["C1"] * t[None, :] / ra
    nb = np.linalg.norm(np.vstack([B1, blocks["D11"], blocks["D21"] / dy[:, None]]), 2)
    nc = np.linalg.norm(np.hstack([C1, blocks["D11"], blocks["D12"] * du[None, :]]), 2)
    cw = 1.0 / float(unit(nb))
    cz = float(unit(nc))
    return Scaling(T=T, du=du, dy=dy, cw=cw, cz=cz, alpha=alpha)


def certificate_scaling(R, S, gamma_scaled, nu, ny):
    """A further diagonal state scaling and gamma normalization from a first solve.

    ``t_i = (R_ii / S_ii)^(1/4)`` (rounded to a power of 2) makes the diagonals of the
    re-scaled certificates equal (``R -> T^{-1} R T^{-1}``, ``S -> T S T``), and the
    exogenous scaling (a power of 4, split evenly between w and z) brings the optimal
    level to about 1.
    """
    r = np.clip(np.diag(R), 1e-300, None)
    s = np.clip(np.diag(S), 1e-300, None)
    t = pow2((r / s) ** 0.25)
    half = float(pow2(np.sqrt(max(gamma_scaled, 1e-150))))
    return Scaling(T=np.diag(t), du=np.ones(nu), dy=np.ones(ny), cw=1.0 / half, cz=half, alpha=1.0)



def modal_scaling(blocks, max_cond=1e8):
    """A real modal (eigenvector) state basis ``x = V xm`` as a Scaling, or None.

    ``x = V xm`` with V the real eigenvector basis of A (``[Re v, Im v]`` for a complex
    pair), columns of unit norm: the same transfer function in any realization gives the
    same modal data up to a diagonal scaling, which balancing then removes -- a
    realization-independent starting point for plants whose given realization is badly
    conditioned. None when A is (nearly) defective (``cond(V) > max_cond``).
    """
    A = blocks["A"]
    n = A.shape[0]
    if n == 0:
        return None
    w, V = np.linalg.eig(A)
    cols, i = [], 0
    order = np.argsort(w.real)
    w, V = w[order], V[:, order]
    while i < n:
        if abs(w[i].imag) > 0 and i + 1 < n:
            cols += [V[:, i].real, V[:, i].imag]
            i += 2
        else:
            cols.append(V[:, i].real)
            i += 1
    T = np.column_stack(cols)[:, :n]
    T = T / np.linalg.norm(T, axis=0)[None, :]
    if not np.linalg.cond(T) < max_cond:
        return None
    return Scaling(T=T, du=np.ones(blocks["B2"].shape[1]), dy=np.ones(blocks["C2"].shape[0]),
                   cw=1.0, cz=1.0, alpha=1.0)
