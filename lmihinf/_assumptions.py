r"""The standard H-infinity assumptions, tested one by one with scale-aware tolerances.

For ``P = [[A, B1, B2], [C1, D11, D12], [C2, D21, D22]]`` the general Riccati solution
(Glover and Doyle 1988; Zhou, Doyle and Glover 1996, chapter on the general H-infinity
problem, assumptions (A1)-(A4), and the discrete-time chapter) requires

(A1) ``(A, B2)`` stabilizable and ``(C2, A)`` detectable — also necessary and
     sufficient for *any* stabilizing controller to exist;
(A2) ``D12`` full column rank and ``D21`` full row rank;
(A3) ``[[A - s I, B2], [C1, D12]]`` full column rank for every ``s`` on the stability
     boundary (imaginary axis, or unit circle for discrete time);
(A4) ``[[A - s I, B1], [C2, D21]]`` full row rank on the boundary.

Methods used (all orthogonal, no controllability matrices):

- for each test the state coordinates are first balanced (LAPACK gebal, an exact
  diagonal similarity, kept only when it does not enlarge the data) so that relative
  rank decisions are not dominated by a few large entries of ``A``;
- stabilizability / detectability: the controllability staircase (Van Dooren 1981)
  isolates the uncontrollable part of ``(A, B2)``; its eigenvalues are the
  uncontrollable modes, exact also for repeated eigenvalues, and those on or beyond the
  boundary are named. The PBH test ``rank [A - lam I, B2]`` at each unstable or
  marginal eigenvalue is applied too (the staircase loses accuracy when the
  controllable part is itself weakly controllable); a mode failing either test fails;
- ranks: singular values against ``Settings.rank_rtol`` times the largest singular value
  of the plant's D-data (so a tiny but well-scaled ``D12`` is not called zero);
- invariant zeros: the finite generalized eigenvalues of the Rosenbrock pencil. A
  non-square (tall) pencil is compressed to a square one by a random orthonormal row
  compression of ``[C, D]``; its eigenvalues contain the zeros plus spurious ones, and
  only those where the tall pencil itself loses rank are kept. A pencil whose *normal*
  rank is deficient (tested on the transfer matrix at generic points) has every ``s``
  as a zero and fails the test outright.

References
----------
K. Glover and J. C. Doyle, "State-space formulae for all stabilizing controllers that
satisfy an H-infinity-norm bound and relations to risk sensitivity", Systems & Control
Letters 11(3):167-172, 1988. doi:10.1016/0167-6911(88)90055-2

P. M. Van Dooren, "The generalized eigenstructure problem in linear system theory",
IEEE Trans. Automatic Control 26(1):111-129, 1981.

K. Zhou, J. C. Doyle and K. Glover, Robust and Optimal Control, Prentice Hall, 1996.
ISBN 0-13-456567-3.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ._balance import exact_scaling, scaled
from ._norms import norm1, norm2

from ._settings import DEFAULT_SETTINGS

__all__ = ["AssumptionItem", "AssumptionReport", "check_assumptions",
           "uncontrollable_modes", "invariant_zeros"]

_EPS = np.finfo(float).eps


def _scale(*mats):
    return max([norm2(M) for M in mats] + [0.0])


# Data precision: a pencil (or A - lam I) whose smallest singular value is below this many
# units of round-off times its largest is singular for a relative perturbation of the data
# at round-off level, i.e. singular *as far as the float data can tell*. The factor covers
# the backward error of the SVD (a small multiple of eps times sqrt(dimension)).
_DATA_PRECISION = 64 * _EPS


def _data_tol(dim):
    return _DATA_PRECISION * np.sqrt(max(dim, 1))


def _on_or_beyond_boundary(lam, dt, scale, settings):
    """True where an eigenvalue is unstable or within the boundary tolerance of it.

    "Within the tolerance" is relative to the eigenvalue itself (a pole at -2e-7 is as far
    from the axis as its own magnitude: a damping of 1), plus the round-off level of the
    computed eigenvalue, ``_DATA_PRECISION * scale`` (a mode at exactly 0 is computed to
    that accuracy). A data scale times ``axis_rtol`` would call every slow stable mode of
    a stiff plant (weights with poles at 1e-8 ... 1e-5 beside plant poles at 1e2)
    marginal.
    """
    lam = np.asarray(lam, complex)
    if dt > 0:
        return 1.0 - np.abs(lam) ** 2 <= settings.axis_rtol * _circle_scale(lam) + 2 * _DATA_PRECISION
    return lam.real >= -(settings.axis_rtol * np.abs(lam) + _DATA_PRECISION * scale)


def _circle_scale(z):
    """``|z - 1| |z + 1|``: the unit circle's analogue of ``|s|`` in the tests above.

    Under the bilinear map ``s = (z - 1)/(z + 1)`` (which maps the unit circle onto the
    imaginary axis and preserves stability), ``Re(s) / |s| = (|z|^2 - 1) / (|z - 1| |z + 1|)``
    (also under ``z -> -z``). So ``1 - |z|^2 <= axis_rtol |z - 1| |z + 1|`` is the continuous
    test ``-Re(s) <= axis_rtol |s|`` of the same mode: a weight pole at ``s = -1e-5``
    sampled at 1 ms (z = 1 - 1e-8) is as far from the boundary as the continuous pole (a
    damping of 1), not ``1e-8`` -- a relative distance ``1 - |z|`` below ``axis_rtol``
    refused every ZOH-sampled near-integrator of tests/stress_synthesis.py.
    """
    return np.abs(z - 1.0) * np.abs(z + 1.0)


def _on_boundary(z, dt, settings):
    """Zeros whose distance from the boundary is below ``axis_rtol`` times their magnitude
    (for the unit circle: that of their bilinear image, see :func:`_circle_scale`)."""
    z = np.asarray(z, complex)
    if dt > 0:
        return np.abs(1.0 - np.abs(z) ** 2) <= settings.axis_rtol * _circle_scale(z)
    return np.abs(z.real) <= settings.axis_rtol * np.abs(z)


def uncontrollable_modes(A, B, rtol):
    """Eigenvalues of the uncontrollable part of ``(A, B)`` by the orthogonal staircase.

    Rank decisions: a singular value counts as zero below ``rtol * ||[A, B]||``.
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    tol = rtol * max(_scale(A, B), np.finfo(float).tiny)
    Acur, Bcur = A, B
    while Acur.shape[0] > 0:
        if Bcur.size == 0:
            break
        U, s, _ = np.linalg.svd(Bcur, full_matrices=False)
        r = int(np.sum(s > tol))
        if r == 0:
            break
        if r == Acur.shape[0]:
            return np.zeros(0, complex)
        # Q = Householder basis whose first r columns span range(B) (those of U[:, :r]),
        # applied as r reflectors (LAPACK ormqr): O(n^2 r) per step, O(n^3) in all --
        # not a dense n x n similarity per step (O(n^4) for few inputs)
        qr, tau = _geqrf(U[:, :r])
        QtA = _ormqr(qr, tau, Acur, "L", "T")
        T = _ormqr(qr, tau, QtA, "R", "N")
        Acur, Bcur = T[r:, r:], T[r:, :r]
    return np.linalg.eigvals(Acur) if Acur.shape[0] else np.zeros(0, complex)


def _geqrf(M):
    """Householder QR of ``M`` as reflectors ``(qr, tau)`` (LAPACK dgeqrf, what
    ``scipy.linalg.qr(M, mode="raw")`` returns, without its checks and workspace query)."""
    qr, tau, _, info = sla.lapack.dgeqrf(M, lwork=max(1, 64 * M.shape[1]))
    if info != 0:  # pragma: no cover - argument errors only
        raise np.linalg.LinAlgError(f"dgeqrf failed (info {info})")
    return qr, tau


def _ormqr(qr, tau, C, side, trans):
    """``Q^T C`` / ``C Q`` for Q given as Householder reflectors (LAPACK dormqr)."""
    lwork = max(1, C.shape[0] * 64 if side == "R" else C.shape[1] * 64)
    cq, _, info = sla.lapack.dormqr(side, trans, qr, tau, np.asfortranarray(C), lwork)
    if info != 0:  # pragma: no cover - argument errors only
        raise np.linalg.LinAlgError(f"dormqr failed (info {info})")
    return cq


def _balanced(A, B, C, s=None):
    """Diagonal state scaling (gebal on A, powers of 2: exact) of ``(A, B, C)``, if it helps.

    Controllability, observability and invariant zeros are invariant under a state
    similarity; the scaling makes the relative rank decisions meaningful for badly scaled
    data (e.g. COMPleib's PAS or AC10, where ||A|| ~ 1e5 comes from a few entries). It is
    kept only if it does not enlarge ``[[A, B], [C, 0]]``: without permutation, gebal can
    blow up a reducible A or push the scale into B and C (COMPleib's TF2). ``s``: A's
    scaling (:func:`lmihinf._balance.exact_scaling`) when already known.
    """
    if A.shape[0] == 0:
        return A, B, C
    Ab, Bb, Cb = scaled(exact_scaling(A) if s is None else s, A, B, C)

    def size(a, b, c):
        return max(norm1(a), norm1(b), norm1(c))

    if size(Ab, Bb, Cb) > size(A, B, C):
        return A, B, C
    return Ab, Bb, Cb


def _square_pencil_zeros(M, N, scale):
    alpha, beta = sla.eig(M, N, right=False, homogeneous_eigvals=True, check_finite=False)
    # Generalized eigenvalues beyond 1e8 times the data scale are the pencil's infinite
    # eigenvalues as QZ returns them (|beta| at round-off level).
    finite = np.abs(beta) * 1e8 * max(scale, np.finfo(float).tiny) > np.abs(alpha)
    return alpha[finite] / beta[finite]


def _pencil_rel_smin(A, B, C, D, s):
    """Smallest over largest singular value of ``[[A - s I, B], [C, D]]``."""
    Pm = np.block([[A - s * np.eye(A.shape[0]), B], [C, D]])
    sv = np.linalg.svd(Pm, compute_uv=False)
    return sv[-1] / max(sv[0], np.finfo(float).tiny) if sv.size else 1.0


def _block_scaled(A, B, C, D):
    """``(A, B / beta, C / c, D / (beta c))`` with powers of 2 that give B and C the norm
    of A: the same zeros. Unscaled, a C of norm 1e3 beside an A of norm 10 (a random
    similarity of a sampled weight, tests/stress_synthesis.py) makes the whole pencil's
    round-off level 1e2 times A's, and a zero 1e-9 inside the unit circle, resolved by
    the data to 1e-13, looked as if it were on the circle (see :func:`_rank_margin`)."""
    na = norm2(A)
    if not na > 0:
        return A, B, C, D

    def power(M):
        nm = norm2(M)
        return 2.0 ** np.round(np.log2(nm / na)) if nm > 0 else 1.0

    beta, c = power(B), power(C)
    return A, B / beta, C / c, D / (beta * c)


def _rank_margin(pencils, b):
    """The largest relative smallest singular value at ``b`` over equivalent scalings of
    the pencil. Each is a backward error in its own norm: a pencil that is nonsingular
    to round-off in *some* scaling has no zero at ``b`` within the data's blockwise
    round-off, so a boundary zero is decided only when every scaling calls the pencil
    singular. (The block-scaled one alone called a zero at -5e-6 beside a pole at -100
    singular, tests/stress_synthesis.py's lag1/A=1e-06/W1/lead members; the given one
    alone a zero 1e-9 inside the unit circle, lag2/A=1e-08/W1/lead/dt=0.01/similar.)"""
    return max(_pencil_rel_smin(*p, b) for p in pencils)


class _Pencils:
    """The given and the block-scaled pencil of a zero test, the latter formed on first
    need (most plants have no zero near the boundary, and then no rank margin is taken)."""

    def __init__(self, A, B, C, D):
        self.given = (A, B, C, D)
        self._both = None

    def margin(self, b):
        """:func:`_rank_margin` of both pencils at ``b``."""
        if self._both is None:
            self._both = (self.given, _block_scaled(*self.given))
        return _rank_margin(self._both, b)


def _nearest(z, i, b):
    """Whether ``z[i]`` is (within a factor 10) the zero nearest to the boundary point
    ``b``: the pencil's rank at ``b`` then speaks of it, not of a neighbour that is much
    closer (a stable zero at 0.999 beside one at 1 - 1e-9)."""
    d = np.abs(np.asarray(z) - b)
    return bool(d[i] <= 10.0 * np.min(d))


def _project_to_boundary(z, dt):
    z = complex(z)
    if dt > 0:
        return z / abs(z) if z != 0 else 1.0 + 0j
    return 1j * z.imag


def _normal_rank_deficient(A, B, C, D, rank_rtol):
    """Whether ``G(s) = C (s I - A)^{-1} B + D`` (tall) has deficient column rank for all s.

    Tested at three generic points spread over the magnitude of A's spectrum: the
    pencil's own singular values at a single point mix the scales of ``A - s I`` and of
    ``B``, ``C`` (strictly proper channels look rank deficient at large ``|s|``), the
    transfer matrix's relative singular values do not.
    """
    n = A.shape[0]
    lam = np.linalg.eigvals(A) if n else np.zeros(0)
    rho = float(np.mean(np.abs(lam))) if n and np.any(lam) else 1.0
    for r, phase in ((0.37, 0.6180 + 0.7861j), (1.0, -0.4142 + 0.9102j), (2.9, 0.2588 + 0.9659j)):
        s0 = r * rho * phase
        try:
            G = C @ np.linalg.solve(s0 * np.eye(n) - A, B) + D if n else D
        except np.linalg.LinAlgError:  # pragma: no cover - s0 is generic
            continue
        sv = np.linalg.svd(G, compute_uv=False)
        if sv.size and sv[0] > 0 and sv[-1] > rank_rtol * sv[0]:
            return False
    return True


def invariant_zeros(A, B, C, D, rank_rtol=1e-9, scale=None):
    """Invariant zeros of ``(A, B, C, D)``: where ``[[A - s I, B], [C, D]]`` loses rank.

    Square pencils: the finite generalized eigenvalues. Tall (or, transposed, wide)
    pencils: the eigenvalues of a square pencil obtained by a (fixed, random) orthonormal
    compression of the rows ``[C, D]``, which contain all zeros plus spurious ones; a
    candidate is kept where its eigenvector also annihilates the dropped rows (relative
    residual below sqrt(eps), which also admits double zeros split by round-off). One QZ
    with eigenvectors: O((n + m)^3) for any number of zeros.

    ``scale``: the spectral norm of ``[[A, B], [C, D]]`` when the caller has it.

    Returns
    -------
    zeros : ndarray of complex
    normal_rank_deficient : bool
        True when the pencil is rank deficient for every ``s`` (then ``zeros`` is empty
        and every point is a zero).
    """
    A, B, C, D = (np.asarray(M, float) for M in (A, B, C, D))
    n, m = B.shape
    p = C.shape[0]
    if p < m:  # work with the tall (or square) pencil: transpose
        A, B, C, D = A.T, C.T, B.T, D.T
        m, p = p, m
    if _normal_rank_deficient(A, B, C, D, rank_rtol):
        return np.zeros(0, complex), True
    if scale is None:
        scale = max(_scale(np.block([[A, B], [C, D]])), np.finfo(float).tiny)
    N = np.zeros((n + m, n + m))
    N[:n, :n] = np.eye(n)
    if p == m:
        return _square_pencil_zeros(np.block([[A, B], [C, D]]), N, scale), False
    Q = _compression(p)
    Qm, Qp = Q[:, :m], Q[:, m:]
    Cm, Dm = Qm.T @ C, Qm.T @ D
    if np.linalg.cond(Dm) < 1e6:
        # D of the compressed system well conditioned (D12 / D21 of full rank, the common
        # case): its zeros are the eigenvalues of A - B Dm^{-1} Cm, a standard eigenproblem
        # (Hessenberg QR, several times cheaper than QZ on the (n + m) pencil)
        G = np.linalg.solve(Dm, Cm)
        cand, Vx = sla.eig(A - B @ G, check_finite=False)
        V = np.vstack([Vx, -G @ Vx])
    else:
        M = np.block([[A, B], [Cm, Dm]])
        (alpha, beta), V = sla.eig(M, N, right=True, homogeneous_eigvals=True, check_finite=False)
        finite = np.abs(beta) * 1e8 * scale > np.abs(alpha)
        cand, V = alpha[finite] / beta[finite], V[:, finite]
    # A candidate is a zero of the tall pencil when its eigenvector v of the compressed
    # pencil also annihilates the rows that the compression dropped: ||Qp^T [C, D] v||
    # relative to ||[C, D]|| ||v|| (one matrix product for all candidates, O(n^2 p) --
    # not an SVD of the tall pencil per candidate, which made the test O(n^4)). At a simple
    # true zero v is the pencil's null vector (residual at round-off level); a spurious
    # eigenvalue of the compression has a residual of the order of the data. sqrt(eps)
    # admits the eigenvectors of multiple zeros, which round-off perturbs by ~sqrt(eps).
    CD = np.hstack([C, D])
    res = np.linalg.norm(Qp.T @ (CD @ V), axis=0)
    ref = max(norm2(CD), np.finfo(float).tiny) * np.linalg.norm(V, axis=0)
    return cand[res <= np.sqrt(_EPS) * ref], False


@functools.lru_cache(maxsize=64)
def _compression(p):
    """The fixed random orthonormal p x p matrix of the row compression (reports must be
    reproducible; built once per size)."""
    rng = np.random.default_rng(20240613)
    Q, _ = np.linalg.qr(rng.standard_normal((p, p)))
    Q.setflags(write=False)
    return Q


@dataclass(frozen=True)
class AssumptionItem:
    """One assumption: its key, whether it holds, what it means, and the evidence.

    Attributes
    ----------
    key : str
        Stable identifier (``"stabilizable"``, ``"detectable"``, ``"d12_rank"``,
        ``"d21_rank"``, ``"zeros_12"``, ``"zeros_21"``).
    name : str
        Human-readable statement, e.g. ``"(A, B2) stabilizable"``.
    passed : bool
    meaning : str
        One sentence on what the assumption means for the design.
    details : str
        What was found (failing modes, ranks, zeros).
    data : dict
        The numbers behind ``details``.
    """

    key: str
    name: str
    passed: bool
    meaning: str
    details: str
    data: dict = field(default_factory=dict)


def _fmt(z):
    z = complex(z)
    if abs(z.imag) <= 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:.6g}"
    return f"{z.real:.6g}{'+' if z.imag >= 0 else '-'}{abs(z.imag):.6g}j"


def _fmt_list(zs, limit=8):
    zs = list(zs)
    # one of each conjugate pair is enough to name a mode
    shown = [z for z in zs if complex(z).imag >= -1e-14 * max(1.0, abs(z))]
    text = ", ".join(_fmt(z) for z in shown[:limit])
    if len(shown) > limit:
        text += f", ... ({len(shown) - limit} more)"
    return text


class AssumptionReport:
    """The standard H-infinity assumptions of a plant, item by item.

    Attributes
    ----------
    items : tuple of AssumptionItem
        In the order (A1) stabilizable, detectable; (A2) D12, D21 rank; (A3), (A4) zeros.
    dt : float
        The plant's sampling time (0 for continuous time).
    regular : bool
        All items hold: the standard (Glover--Doyle) Riccati formulas apply.
    stabilizable_detectable : bool
        ``(A, B2)`` stabilizable and ``(C2, A)`` detectable: some stabilizing controller
        exists (necessary and sufficient).
    """

    def __init__(self, items, dt=0.0, sizes=None):
        self.items = tuple(items)
        self.dt = float(dt)
        self.sizes = dict(sizes or {})

    @property
    def regular(self):
        return all(it.passed for it in self.items)

    @property
    def stabilizable_detectable(self):
        return self["stabilizable"].passed and self["detectable"].passed

    def failures(self):
        """The items that do not hold (a list, possibly empty)."""
        return [it for it in self.items if not it.passed]

    def __getitem__(self, key):
        for it in self.items:
            if it.key == key:
                return it
        raise KeyError(f"no assumption item {key!r}; keys: {[it.key for it in self.items]}")

    def __iter__(self):
        return iter(self.items)

    def __len__(self):
        return len(self.items)

    def __repr__(self):
        kind = "continuous" if self.dt == 0 else f"discrete, dt={self.dt:g}"
        head = (f"AssumptionReport({kind}; regular={self.regular}, "
                f"stabilizable_detectable={self.stabilizable_detectable})")
        lines = [head]
        for it in self.items:
            lines.append(f"  [{'ok' if it.passed else 'FAIL'}] {it.name}: {it.details}")
        return "\n".join(lines)

    def to_markdown(self):
        """A Markdown table: assumption, holds, meaning, details."""
        rows = ["| assumption | holds | meaning | details |", "| --- | --- | --- | --- |"]
        for it in self.items:
            cells = [it.name, "yes" if it.passed else "**no**", it.meaning, it.details]
            rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        rows.append("")
        rows.append(f"regular (standard Riccati assumptions hold): {'yes' if self.regular else 'no'}; "
                    f"a stabilizing controller exists: {'yes' if self.stabilizable_detectable else 'no'}")
        return "\n".join(rows)


def _pbh_failures(A, B, lam, W, dt, scale, settings):
    """Unstable or marginal eigenvalues of A where ``[A - lam I, B]`` loses rank (PBH);
    ``lam, W`` the eigenvalues and left eigenvectors of A.

    The staircase's decision rests on a chain of couplings and loses accuracy when the
    controllable part itself is weakly controllable; the PBH test at a simple eigenvalue
    is then the sharper one, so both are used. With the left eigenvector ``w`` of ``lam``
    (``w^H (A - lam I) = 0``), ``||w^H B|| / ||w||`` bounds the smallest singular value of
    ``[A - lam I, B]`` from above: all eigenvalues from one eigendecomposition, O(n^3),
    instead of one SVD of the n x (n + m) matrix per eigenvalue (O(n^4)).
    """
    if not lam.size:
        return np.zeros(0, complex)
    sel = _on_or_beyond_boundary(lam, dt, scale, settings)
    if not np.any(sel):
        return np.zeros(0, complex)
    ref = max(_scale(np.hstack([A, B])), np.finfo(float).tiny)
    W = W[:, sel]
    wb = np.linalg.norm(W.conj().T @ B, axis=1) if B.size else np.zeros(W.shape[1])
    bad = wb <= settings.rank_rtol * ref * np.linalg.norm(W, axis=0)
    return np.asarray(lam[sel][bad], complex)


def _snapped(modes, lam, scale):
    """Each staircase mode replaced by the nearest eigenvalue ``lam`` of A when within 1e-5 of
    it (relative to ``|mode| + scale``): the staircase decides *which* modes are
    uncontrollable, but its reduced block carries the round-off of every rank decision
    before it (a hidden mode 1.5 reported as 1.5000049 behind a similarity of condition
    7e3, tests/test_analysis.py), while eig(A) is backward stable for the data."""
    if not modes.size or not lam.size:
        return modes
    out = modes.astype(complex)
    for i, m in enumerate(out):
        j = int(np.argmin(np.abs(lam - m)))
        if abs(lam[j] - m) <= 1e-5 * (abs(m) + scale):
            out[i] = lam[j]
    return out


def _mode_item(key, name, meaning, A, B, dt, scale, settings, what, good):
    # one eigendecomposition for the PBH test and the reported values
    lam, W = sla.eig(A, left=True, right=False, check_finite=False) if A.shape[0] else (np.zeros(0, complex), None)
    modes_unc = _snapped(uncontrollable_modes(A, B, settings.rank_rtol), lam, scale)
    bad = modes_unc[_on_or_beyond_boundary(modes_unc, dt, scale, settings)] if modes_unc.size else modes_unc
    extra = [x for x in _pbh_failures(A, B, lam, W, dt, scale, settings)
             if not bad.size or np.min(np.abs(bad - x)) > 1e-6 * (scale + abs(x))]
    if extra:
        bad = np.concatenate([bad, np.array(extra, complex)])
        modes_unc = np.concatenate([modes_unc, np.array(extra, complex)])
    region = "|z| >= 1" if dt > 0 else "Re(s) >= 0"
    if bad.size:
        details = f"{what} mode(s) with {region}: lambda = {_fmt_list(bad)}"
    elif modes_unc.size:
        details = f"every mode with {region} is {good}; {what} (stable) modes: {_fmt_list(modes_unc)}"
    else:
        details = f"no {what} modes"
    return AssumptionItem(key, name, not bad.size, meaning, details,
                          {"failing_modes": bad, "modes": modes_unc})


def check_assumptions(P, settings=None):
    """The assumption report of a :class:`GeneralizedPlant` (``settings`` None: the defaults).

    The public entry point, documented there, is :func:`lmihinf.check_assumptions`, which
    also accepts state-space models; this module holds the algorithms and tolerances.
    """
    from .plant import GeneralizedPlant

    if not isinstance(P, GeneralizedPlant):
        from ._errors import DimensionError
        raise DimensionError(f"P: expected a GeneralizedPlant, found {type(P).__name__}")
    settings = DEFAULT_SETTINGS if settings is None else settings
    A, B1, B2, C1, C2 = P.A, P.B1, P.B2, P.C1, P.C2
    D12, D21 = P.D12, P.D21
    dt = P.dt
    boundary = "unit circle" if dt > 0 else "imaginary axis"
    scale_A = max(_scale(A), np.finfo(float).tiny)
    s_A = exact_scaling(A) if A.shape[0] else None   # one balancing of A for every item
    items = []

    items.append(_mode_item(
        "stabilizable", "(A, B2) stabilizable",
        "every unstable or marginal mode of the plant can be moved by the control input u",
        *_balanced(A, B2, np.zeros((0, A.shape[0])), s_A)[:2], dt, scale_A, settings,
        "uncontrollable", "controllable"))
    items.append(_mode_item(
        "detectable", "(C2, A) detectable",
        "every unstable or marginal mode of the plant shows in the measurement y",
        *(M.T for M in _balanced(A, np.zeros((A.shape[0], 0)), C2, s_A)[::2]), dt, scale_A, settings,
        "unobservable", "observable"))

    dscale = max(_scale(P.D11, D12, D21, P.D22), np.finfo(float).tiny)
    for key, name, M, need, meaning in (
        ("d12_rank", "D12 full column rank", D12, P.nu,
         "every control input acts directly on the regulated output z (no control is free "
         "at high frequency)"),
        ("d21_rank", "D21 full row rank", D21, P.ny,
         "every measurement is corrupted directly by the exogenous input w (no measurement "
         "is noise-free)"),
    ):
        sv = np.linalg.svd(M, compute_uv=False)
        r = int(np.sum(sv > settings.rank_rtol * dscale))
        shape = f"{M.shape[0]}x{M.shape[1]}"
        details = (f"rank {r} of {need} needed ({name.split()[0]} is {shape}; singular values "
                   f"{', '.join(f'{v:.3g}' for v in sv) if sv.size else 'none'})")
        items.append(AssumptionItem(key, name, r == need, meaning, details,
                                    {"rank": r, "required": need, "singular_values": sv}))

    for key, name, (Aa, Bb, Cc, Dd), meaning in (
        ("zeros_12", f"(A, B2, C1, D12) no invariant zeros on the {boundary}",
         (A, B2, C1, D12),
         "the control-to-regulated-output channel has no zero on the stability boundary, "
         "where the controller could not shape z"),
        ("zeros_21", f"(A, B1, C2, D21) no invariant zeros on the {boundary}",
         (A, B1, C2, D21),
         "the disturbance-to-measurement channel has no zero on the stability boundary, "
         "where w would be invisible to y"),
    ):
        Aa, Bb, Cc = _balanced(Aa, Bb, Cc, s_A)
        pscale = max(_scale(np.block([[Aa, Bb], [Cc, Dd]])), np.finfo(float).tiny)
        z, deficient = invariant_zeros(Aa, Bb, Cc, Dd, settings.rank_rtol, scale=pscale)
        if deficient:
            items.append(AssumptionItem(
                key, name, False, meaning,
                "the pencil [[A - s I, B], [C, D]] is rank deficient for every s (normal rank "
                "deficient): every boundary point is a zero",
                {"zeros": z, "boundary_zeros": z, "normal_rank_deficient": True}))
            continue
        # On the boundary: relatively close to it (axis_rtol), or the pencil is singular at
        # the nearest boundary point at the data's precision. The latter decides zeros at
        # (or computed near) s = 0 / z = 1 and multiple zeros, which round-off splits by
        # ~sqrt(eps) off the boundary; a zero at -2e-7 in data of scale 1e2 leaves the
        # pencil at s = 0 a relative singular value ~1e-9, far above round-off: not a
        # boundary zero (a stiff but regular problem).
        near = _on_boundary(z, dt, settings) if z.size else np.zeros(0, bool)
        dtol = _data_tol(Aa.shape[0] + Bb.shape[1] + Cc.shape[0])
        pencils = _Pencils(Aa, Bb, Cc, Dd)
        for i, zi in enumerate(z):
            b = _project_to_boundary(zi, dt)
            if not near[i] and abs(zi - b) <= 1e-6 * (pscale + abs(zi)) and _nearest(z, i, b):
                near[i] = pencils.margin(b) <= dtol
        on = z[near] if z.size else z
        if on.size:
            # how marginal the decision is: the pencil's relative rank margin on the boundary
            margin = min(pencils.margin(_project_to_boundary(zi, dt)) for zi in on)
            details = (f"zero(s) on the {boundary}: {_fmt_list(on)} (smallest relative singular "
                       f"value of the pencil there: {margin:.1e})")
        elif z.size:
            details = f"none on the {boundary}; invariant zeros: {_fmt_list(z)}"
        else:
            details = "no finite invariant zeros"
        items.append(AssumptionItem(key, name, not on.size, meaning, details,
                                    {"zeros": z, "boundary_zeros": on,
                                     "normal_rank_deficient": False}))
    sizes = dict(nx=P.nx, nw=P.nw, nu=P.nu, nz=P.nz, ny=P.ny)
    return AssumptionReport(items, dt=dt, sizes=sizes)
