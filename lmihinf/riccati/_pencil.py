r"""X_inf (and Y_inf, by duality) from the extended pencil, for cheap control or sensing.

The normalization (:mod:`._normalize`) divides the control inputs by the singular values
of D12 and the measurements by those of D21. When one of them is small against the rest
of the data (a nearly free control, a nearly noise-free measurement), the normalized
``B2`` (``C2``) is large, and the Hamiltonian of :mod:`._hamiltonian` carries a term
``B2 B2^T`` whose size sets the round-off of every eigenvalue: with ``D12 = [0; 1e-7]``
its entries reach 1e14 and an eigenvalue of modulus 0.3 came out on the wrong side of
the imaginary axis (README, limitations). The Hamiltonian is the Schur complement of an
extended pencil (Van Dooren 1981; Safonov, Limebeer and Chiang 1989) that needs no
inverse::

        [ A        0      B       ]         [ I  0  0 ]
    M = [ -C1^T C1 -A^T   -C1^T D ],    N = [ 0  I  0 ],
        [ D^T C1   B^T    R       ]         [ 0  0  0 ]

    B = [B1, B2 s],  D = [D11, D12 s],  R = D^T D - diag(gamma^2 I, 0)

with the control inputs rescaled by ``s`` (powers of 2) so that ``B2 s`` is of the size of
``A``: the large eigenvalues of the cheap problem then come from the small block
``s^2`` of R, and the ones near the axis keep their accuracy (the pencil's entries are
of the data's own size). ``H = M11 - M12 R^{-1} M21`` for every ``s``, so the test is the
same one. The m columns of the input block are compressed away by an orthogonal
transformation from the left (as scipy's ``solve_continuous_are`` does), and the ordered
QZ form of the remaining ``2n x 2n`` pencil gives the stable deflating subspace
``[U1; U2]`` in the original ``[x; lambda]`` coordinates: ``X = U2 U1^{-1}``.

Used by :func:`lmihinf.riccati._ric.feasibility` only when the normalization stretched
the data (:attr:`NormalizedPlant.stretch` above :data:`STRETCH_LIMIT`); the Hamiltonian
path, with its Newton refinement and re-examination, stays the default.

References
----------
P. Van Dooren, "A generalized eigenvalue approach for solving Riccati equations", SIAM J.
Sci. Stat. Comput. 2(2):121-135, 1981. doi:10.1137/0902010

M. G. Safonov, D. J. N. Limebeer and R. Y. Chiang, "Simplifying the H-infinity theory via
loop-shifting, matrix-pencil and descriptor concepts", Int. J. Control 50(6):2467-2488,
1989. doi:10.1080/00207178908953510
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .._norms import norm1, norm2

__all__ = ["STRETCH_LIMIT", "x_pencil"]

_EPS = np.finfo(float).eps

#: Above this stretch (``||B2|| ||C1|| / ||A||`` of the normalized data, or its dual) the
#: Riccati solutions come from the extended pencil. The literature plants and the 320
#: continuous members of the synthesis stress family have at most 85
#: (tests/test_riccati_pencil.py); the README's cheap plant with D12 = 1e-5 has 1e5, where
#: the Hamiltonian's gamma_opt was 3.6e-6 high.
STRETCH_LIMIT = 1e4


def _pow2(x):
    return 2.0 ** np.round(np.log2(x))


def x_pencil(A, B1, B2, C1, D11, g2, settings):
    """Stabilizing solution of the H_inf Riccati equation from the extended pencil.

    Parameters
    ----------
    A, B1, B2, C1, D11 : ndarray, shapes (n, n), (n, nw), (n, nu), (nz, n), (nz, nw)
        Normalized data, ``D12 = [0; I]`` implicitly (Y_inf: the dual data,
        ``(A^T, C1^T, C2^T, B1^T, D11^T)``, ``D21^T = [0; I]``).
    g2 : float
        gamma squared.
    settings : Settings

    Returns
    -------
    X : (n, n) ndarray or None
    reason : str
        ``"ok"`` or why the pencil is not in the domain of the Riccati map.
    info : dict
        The fields of :func:`lmihinf.riccati._ric.solve_ham` (``min_abs_re_rel``,
        ``rcond_U11``, ``inertia``, ``asymmetry``, ``roundoff``) and ``pencil: True``.
    """
    from ._ric import _subspace_inertia   # the same symmetric sign test as the Schur path

    n, nw, nu, nz = A.shape[0], B1.shape[1], B2.shape[1], C1.shape[0]
    info = {"pencil": True}
    if n == 0:
        return np.zeros((0, 0)), "ok", dict(info, roundoff=0.0)
    ref = max(norm2(A), norm2(B1), _EPS)
    s = _pow2(ref / np.maximum(np.linalg.norm(B2, axis=0), _EPS * ref))
    D12 = np.zeros((nz, nu))
    D12[nz - nu:, :] = np.diag(s)
    B = np.hstack([B1, B2 * s[None, :]])
    D = np.hstack([D11, D12])
    R = D.T @ D
    R[:nw, :nw] -= g2 * np.eye(nw)
    m = nw + nu
    M = np.zeros((2 * n + m, 2 * n + m))
    M[:n, :n], M[:n, 2 * n:] = A, B
    M[n:2 * n, :n], M[n:2 * n, n:2 * n], M[n:2 * n, 2 * n:] = -C1.T @ C1, -A.T, -C1.T @ D
    M[2 * n:, :n], M[2 * n:, n:2 * n], M[2 * n:, 2 * n:] = D.T @ C1, B.T, R
    q, _ = np.linalg.qr(M[:, 2 * n:], mode="complete")
    Qc = q[:, m:].T
    M2 = Qc @ M[:, :2 * n]
    N2 = Qc[:, :2 * n]
    try:
        _, _, alpha, beta, _, Z = sla.ordqz(M2, N2, sort="lhp", output="real")
    except (ValueError, np.linalg.LinAlgError):
        return None, "QZ iteration failed on the extended pencil", info
    scale = norm1(M2) / max(norm1(N2), _EPS)
    fin = np.abs(beta) > 100 * _EPS * np.abs(alpha)
    if not fin.all():
        return None, "infinite eigenvalues of the extended pencil (R singular at this gamma)", info
    lam = alpha / beta
    absl = np.abs(lam)
    mod = np.abs(lam.real)
    info["min_abs_re_rel"] = float((mod / np.maximum(absl, _EPS * scale)).min())
    if (mod <= settings.axis_rtol * absl + 100 * _EPS * scale).any():
        return None, "eigenvalues on the imaginary axis", info
    sdim = int((lam.real < 0).sum())
    if sdim != n:
        return None, f"{sdim} stable eigenvalues instead of {n}", info
    U = Z[:, :n]
    info["inertia"] = _subspace_inertia(U, np.ones(2 * n))
    U11, U21 = U[:n], U[n:]
    lu, piv, _ = sla.lapack.dgetrf(U11)
    rc = float(sla.lapack.dgecon(lu, norm1(U11), norm="1")[0])
    info["rcond_U11"] = rc
    if not rc > 10 * _EPS:
        return None, "U11 singular (not in dom(Ric))", info
    X = sla.lapack.dgetrs(lu, piv, U21.T, trans=1)[0].T
    floor = 1e3 * _EPS / rc
    xn, asym = norm1(X), norm1(X - X.T)
    info["asymmetry"] = float(asym / max(xn, floor))
    info["roundoff"] = floor
    if asym > settings.riccati_psd_rtol ** 0.5 * xn + floor:
        return None, "solution not symmetric (stable subspace not Lagrangian)", info
    return (X + X.T) / 2, "ok", info
