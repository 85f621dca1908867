r"""High-precision reference for the H-infinity norm, independent of lmihinf.

The float matrices ``(A, B, C, D)`` are converted *exactly* to mpmath numbers (a binary
double is representable at any precision of at least 53 bits), so the reference is the
norm of the system *as given*, not of a nearby one. Everything after the conversion is
done at ``dps`` decimal digits (default 30) with plain textbook algorithms and no code of
lmihinf:

1. ``A`` is reduced to upper Hessenberg form ``H = Q^T A Q`` by Householder reflections
   (backward stable: the computed ``H`` is exactly similar to ``A + E`` with
   ``||E|| ~ 10^-dps ||A||``, far below the float data's own resolution);
2. ``G(p) = (C Q) (p I - H)^{-1} (Q^T B) + D`` is evaluated at ``p = j omega`` (or
   ``e^{j theta}``) by Gaussian elimination with partial pivoting on the Hessenberg
   matrix (O(n^2) per right-hand side), and ``sigma_max`` as the square root of the
   largest eigenvalue of ``G^H G`` (closed form for one input or output, mpmath's Hermitian
   eigensolver otherwise);
3. the frequency axis is sampled by a dense logarithmic grid (``per_decade`` points per
   decade from ``10^-3 min |lambda|`` to ``10^3 max |lambda|``) plus, for every pole
   ``lambda`` of the mp eigenvalues of ``A``, the window ``|Im lambda| + k |Re lambda|``,
   ``k`` in ``+-{0, 1/4, 1/2, 1, 2, 4, 8}`` (discrete time: the angle of the pole and
   ``+- k (1 - |lambda|)``), plus 0 and infinity (``theta = pi``);
4. every local maximum of the sampled values above half the largest is refined by
   golden-section search in high precision inside its two neighbouring grid points,
   down to a frequency bracket of ``1e-13`` relative (the relative error of the peak
   value is then about ``(1e-13 / zeta)^2``, below 1e-14 for ``zeta >= 1e-6``). A
   resonance is sampled within a quarter of its half-width by its pole window, i.e. at
   more than 0.9 of its peak, so no peak that could exceed the largest sample is left
   unrefined.

A lightly damped peak of half-width ``zeta omega`` is sampled at its centre by its pole
window, so the grid cannot miss it; a peak made by the interaction of several poles is
bracketed by the dense grid and the windows of its poles. The result is a reference for
tests and benchmarks, not a proof: its limits are the grid's (documented above) and the
golden search's (a local maximum of a bracket).

Two arithmetic backends evaluate steps 2 and the poles; the sampling and refinement
(steps 3 and 4) are the same code for both:

* ``backend="mpmath"`` (default): the Hessenberg elimination above, pure Python mpmath;
* ``backend="arb"``: ball arithmetic of Arb (FLINT, through python-flint): ``G(p)`` by
  Arb's LU solve of ``(p I - A) X = B``, ``sigma_max`` by Arb's eigenvalue enclosures of
  the Gram matrix, the poles by ``acb_mat.eig`` (see :func:`_arb_poles`). Every value of
  ``sigma_max`` comes with a rigorous error radius; a value whose radius exceeds ``10^-dps`` relative is recomputed at twice the
  working precision (up to 8 times it), else ``ValueError``. It is a hundred times faster
  than the mpmath backend on 50 to 100-state closed loops (one point of a 96-state,
  28-input loop: 0.1 s), which is what makes a 30-digit reference of the large COMPleib
  closed loops affordable. The two backends agree on the test systems
  (tests/test_hp_reference.py).

Public functions
----------------
hp_hinfnorm(A, B, C, D, dt=0.0, dps=30, backend="mpmath") -> (norm, omega)
hp_sigma_max(A, B, C, D, dt, omega, dps=30, backend="mpmath") -> sigma_max(G) at omega
hp_poles(A, dps=30, backend="mpmath") -> eigenvalues of A at dps digits

References
----------
G. H. Golub and C. F. Van Loan, Matrix Computations, 4th ed., Johns Hopkins, 2013,
sec. 7.4.3 (Householder reduction to Hessenberg form), sec. 3.4 (partial pivoting).
ISBN 978-1-4214-0794-4.

J. Kiefer, "Sequential minimax search for a maximum", Proc. AMS 4(3), 502-506, 1953
(golden-section search). doi:10.1090/S0002-9939-1953-0055639-3

F. Johansson, "Arb: efficient arbitrary-precision midpoint-radius interval arithmetic",
IEEE Trans. Computers 66(8), 1281-1292, 2017. doi:10.1109/TC.2017.2690633
"""

from __future__ import annotations

import math

import mpmath
import numpy as np

__all__ = ["hp_hinfnorm", "hp_sigma_max", "hp_poles"]

_WINDOW = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)


def _to_mp(M):
    """Exact conversion of a float array to a list of lists of mpf."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    return [[mpmath.mpf(float(x)) for x in row] for row in M]


class _HPSystem:
    """The system at the current mpmath precision, in Hessenberg coordinates."""

    def __init__(self, A, B, C, D, dt):
        A = np.asarray(A, float)
        B = np.asarray(B, float)
        C = np.asarray(C, float)
        D = np.asarray(D, float)
        self.n, self.m, self.p = A.shape[0], D.shape[1], D.shape[0]
        if B.shape != (self.n, self.m) or C.shape != (self.p, self.n):
            raise ValueError(f"inconsistent shapes A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}")
        self.dt = float(dt or 0.0)
        self.D = _to_mp(D) if D.size else [[] for _ in range(self.p)]
        H, Bt, Ct = _to_mp(A) if self.n else [], _to_mp(B) if B.size else [], _to_mp(C) if C.size else []
        self.H, self.B, self.C = _hessenberg(H, Bt, Ct, self.n)

    def response(self, p):
        """``G(p)`` as a p x m list of mpc (``p = None`` means infinity: ``D``)."""
        n, m = self.n, self.m
        G = [[mpmath.mpc(x) for x in row] for row in self.D]
        if p is None or n == 0:
            return G
        # (p I - H) X = B by elimination on the Hessenberg matrix with partial pivoting
        M = [[(p if i == j else 0) - self.H[i][j] for j in range(n)] for i in range(n)]
        X = [list(map(mpmath.mpc, row)) for row in self.B]
        for k in range(n - 1):
            if abs(M[k + 1][k]) > abs(M[k][k]):
                M[k], M[k + 1] = M[k + 1], M[k]
                X[k], X[k + 1] = X[k + 1], X[k]
            if M[k + 1][k] == 0:
                continue
            f = M[k + 1][k] / M[k][k]
            rk, rk1 = M[k], M[k + 1]
            for j in range(k, n):
                rk1[j] -= f * rk[j]
            xk, xk1 = X[k], X[k + 1]
            for j in range(m):
                xk1[j] -= f * xk[j]
        for k in range(n - 1, -1, -1):
            row = M[k]
            for j in range(m):
                s = X[k][j]
                for i in range(k + 1, n):
                    s -= row[i] * X[i][j]
                X[k][j] = s / row[k]
        for i in range(self.p):
            Ci = self.C[i]
            for j in range(m):
                s = G[i][j]
                for k in range(n):
                    s += Ci[k] * X[k][j]
                G[i][j] = s
        return G

    def point(self, w):
        """Evaluation point of frequency ``w`` (rad/s; rad/sample for discrete time)."""
        if self.dt > 0:
            return mpmath.expj(w)
        return None if w == mpmath.inf else mpmath.mpc(0, w)

    def sigma(self, w):
        return _sigma_max(self.response(self.point(w)))


def _hessenberg(A, B, C, n):
    """Householder reduction ``H = Q^T A Q``; returns ``(H, Q^T B, C Q)`` (lists of mpf)."""
    for k in range(n - 2):
        x = [A[i][k] for i in range(k + 1, n)]
        alpha = mpmath.sqrt(mpmath.fsum(v * v for v in x))
        if alpha == 0:
            continue
        if x[0] > 0:
            alpha = -alpha
        v = list(x)
        v[0] -= alpha
        vv = mpmath.fsum(t * t for t in v)
        if vv == 0:
            continue
        beta = 2 / vv
        idx = range(k + 1, n)
        # A <- P A P, B <- P B, C <- C P with P = I - beta v v^T on rows/cols k+1..n-1
        for j in range(n):
            s = beta * mpmath.fsum(v[t] * A[i][j] for t, i in enumerate(idx))
            for t, i in enumerate(idx):
                A[i][j] -= s * v[t]
        for j in range(len(B[0]) if B else 0):
            s = beta * mpmath.fsum(v[t] * B[i][j] for t, i in enumerate(idx))
            for t, i in enumerate(idx):
                B[i][j] -= s * v[t]
        for row in list(A) + list(C):
            s = beta * mpmath.fsum(v[t] * row[i] for t, i in enumerate(idx))
            for t, i in enumerate(idx):
                row[i] -= s * v[t]
        for i in range(k + 2, n):
            A[i][k] = mpmath.mpf(0)
    return A, B, C


def _sigma_max(G):
    p = len(G)
    m = len(G[0]) if p else 0
    if p == 0 or m == 0:
        return mpmath.mpf(0)
    if m == 1 or p == 1:
        return mpmath.sqrt(mpmath.fsum(abs(x) ** 2 for row in G for x in row))
    # the smaller Gram matrix, Hermitian positive semidefinite
    if m <= p:
        W = [[mpmath.fsum(mpmath.conj(G[k][i]) * G[k][j] for k in range(p)) for j in range(m)]
             for i in range(m)]
    else:
        W = [[mpmath.fsum(G[i][k] * mpmath.conj(G[j][k]) for k in range(m)) for j in range(p)]
             for i in range(p)]
    if len(W) == 2:
        a, d, b = mpmath.re(W[0][0]), mpmath.re(W[1][1]), W[0][1]
        lam = (a + d) / 2 + mpmath.sqrt(((a - d) / 2) ** 2 + abs(b) ** 2)
    else:
        lam = max(mpmath.re(e) for e in mpmath.eighe(mpmath.matrix(W), eigvals_only=True))
    return mpmath.sqrt(max(lam, mpmath.mpf(0)))


# -- the arb backend (python-flint) -------------------------------------------------------
_ARB_MAX_DOUBLINGS = 3  # 2**3 = 8 times the working precision at most


def _arb_prec():
    """Working precision in bits: mpmath's current one plus guard bits."""
    return int(mpmath.mp.prec) + 32


def _to_arb(x):
    """Exact conversion of an mpf (or float) to an arb ball of radius 0."""
    import flint

    sign, man, exp, _ = mpmath.mpf(x)._mpf_
    if not man:
        return flint.arb(0)
    v = flint.arb(int(man)) * flint.arb(2) ** int(exp)
    return -v if sign else v


def _to_mpf(x):
    """The midpoint of an arb ball, exactly, as an mpf."""
    man, exp = x.mid().man_exp()
    return mpmath.mpf((int(man), int(exp)))


def _arb_mat(M):
    import flint

    M = np.atleast_2d(np.asarray(M, dtype=float))
    return flint.acb_mat([[flint.acb(float(x)) for x in row] for row in M]) if M.size else None


def _accurate(s, fro, dps):
    """True if the ball ``s`` of ``sigma_max(G)`` is within ``10^-dps`` of ``||G||_F``.

    ``||G||_F / sqrt(min(p, m)) <= sigma_max <= ||G||_F``: this is a relative accuracy of
    ``sigma_max`` up to that factor, and also holds where ``G`` is zero (``s`` exact).
    """
    return s.is_finite() and fro.is_finite() and s.rad() <= fro.upper() * mpmath.mpf(10) ** (-dps)


def _frobenius(G):
    # x * x, not x ** 2: Arb's power of a ball that contains 0 is NaN
    return sum((g.real * g.real + g.imag * g.imag for g in (G[i, j] for i in range(G.nrows())
                                                              for j in range(G.ncols()))),
               G[0, 0].real * 0).sqrt()


class _ArbSystem:
    """The system as Arb balls; ``sigma`` returns a midpoint verified to ``dps`` digits."""

    def __init__(self, A, B, C, D, dt):
        A, B, C, D = (np.asarray(M, float) for M in (A, B, C, D))
        self.n, self.m, self.p = A.shape[0], D.shape[1], D.shape[0]
        if B.shape != (self.n, self.m) or C.shape != (self.p, self.n):
            raise ValueError(f"inconsistent shapes A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}")
        self.dt = float(dt or 0.0)
        self.dps = int(mpmath.mp.dps)
        self.A, self.B, self.C, self.D = (_arb_mat(M) for M in (A, B, C, D))

    def response(self, p, algorithm="lu"):
        """``G(p)`` as an acb_mat (``p = None``: ``D``) at the current flint precision."""
        import flint

        if p is None or self.n == 0:
            return self.D
        pa = flint.acb(_to_arb(mpmath.re(p)), _to_arb(mpmath.im(p)))
        M = -self.A
        for i in range(self.n):
            M[i, i] += pa
        return self.C * M.solve(self.B, algorithm=algorithm) + self.D

    point = _HPSystem.point

    def sigma(self, w):
        import flint

        if self.m == 0 or self.p == 0:
            return mpmath.mpf(0)
        # Gaussian elimination in balls first (3x faster than Arb's preconditioned solve on
        # a 40-state system; its radii grow with the conditioning), then the preconditioned
        # solve, then twice the precision
        for prec, algorithm in _arb_attempts():
            with flint.ctx.workprec(prec):
                try:
                    G = self.response(self.point(w), algorithm)
                    s = _arb_sigma_max(G)
                except (ZeroDivisionError, ValueError):  # singular or eigenvalues not isolated
                    continue
                if _accurate(s, _frobenius(G), self.dps):
                    return _to_mpf(s)
        raise ValueError(f"arb: sigma_max at w = {mpmath.nstr(w, 17)} not determined to "
                         f"{self.dps} digits at {_arb_prec() << _ARB_MAX_DOUBLINGS} bits")


def _arb_attempts():
    for k in range(_ARB_MAX_DOUBLINGS + 1):
        yield _arb_prec() << k, "lu"
        yield _arb_prec() << k, "precond"


def _arb_sigma_max(G):
    """Enclosure of ``sigma_max`` of an acb_mat, from the smaller Gram matrix."""
    if all(G[i, j] == 0 for i in range(G.nrows()) for j in range(G.ncols())):
        return G[0, 0].real  # exactly zero
    H = G.conjugate().transpose()
    W = H * G if G.ncols() <= G.nrows() else G * H
    if W.nrows() == 1:
        return W[0, 0].real.sqrt()
    return _lambda_max(W).nonnegative_part().sqrt()


def _lambda_max(W):
    """Enclosure of the largest eigenvalue of the Hermitian acb_mat ``W``."""
    import flint

    try:
        lams = [e.real for e in W.eig(multiple=True)]
    except ValueError:
        # exactly repeated eigenvalues that Arb does not isolate (a D with two equal
        # singular values): Arb's QR iteration on the midpoint matrix at the working
        # precision, widened by Weyl's bound |lambda_i(W) - lambda_i(mid W)| <=
        # ||W - mid W||_F and by the iteration's backward error, taken as n ulps of
        # ||W||_F (a backward-stable QR's, not a certified bound)
        Wm = W.mid()
        top = max((e.real.mid() for e in Wm.eig(algorithm="approx")), key=_to_mpf)  # exact order
        err = (_frobenius(W - Wm).upper()
               + W.nrows() * flint.arb(2) ** (-flint.ctx.prec) * _frobenius(Wm).upper())
        return flint.arb(top, err)
    hi = max(lams, key=lambda x: x.mid())
    top = hi
    for x in lams:  # every ball that may be the largest widens the enclosure
        if x.upper() > hi.lower() or x.overlaps(hi):
            top = top.union(x)
    return top


def _arb_poles(A, dps):
    """Eigenvalues (mpc midpoints) of the float ``A`` at the working precision.

    Arb's certified enclosures where it isolates every eigenvalue; where it cannot
    (multiple or defective eigenvalues: a weight's four poles at exactly -101 in
    COMPleib NN11's closed loop), Arb's QR iteration at the working precision without
    error bounds -- the same kind of answer as the mpmath backend's ``mpmath.eig``. The
    poles only place the pole windows and decide stability by the sign of their real
    parts; the norm's values are each certified (:meth:`_ArbSystem.sigma`).
    """
    import flint

    M = _arb_mat(A)
    with flint.ctx.workprec(_arb_prec()):
        try:
            E = M.eig()
        except ValueError:
            E = M.eig(algorithm="approx")
        return [mpmath.mpc(_to_mpf(e.real), _to_mpf(e.imag)) for e in E]


_SYSTEMS = {"mpmath": _HPSystem, "arb": _ArbSystem}


def hp_poles(A, dps=30, backend="mpmath"):
    """Eigenvalues of ``A`` (float matrix, converted exactly) at ``dps`` digits (mpc list)."""
    A = np.asarray(A, float)
    if A.shape[0] == 0:
        return []
    if backend == "arb":
        with mpmath.workdps(dps):
            return _arb_poles(A, dps)
    if A.shape[0] == 1:  # mpmath.eig returns vectors too for a 1 x 1 matrix
        return [mpmath.mpf(float(A[0, 0]))]
    with mpmath.workdps(dps):
        return list(mpmath.eig(mpmath.matrix(_to_mp(A)), left=False, right=False))


def _stable(poles, dt):
    if dt > 0:
        return all(abs(z) < 1 for z in poles)
    return all(mpmath.re(z) < 0 for z in poles)


def _grid(poles, dt, per_decade):
    """Frequencies (rad/s, or rad/sample for discrete) to sample, as mpf, sorted, unique."""
    pts = set()
    if dt > 0:
        pts.update([mpmath.mpf(0), +mpmath.pi])
        for z in poles:
            th = abs(mpmath.arg(z)) if z != 0 else mpmath.mpf(0)
            width = max(1 - abs(z), mpmath.mpf(10) ** (-mpmath.mp.dps + 5))
            for k in _WINDOW:
                for sgn in (-1, 1):
                    w = th + sgn * k * width
                    if 0 <= w <= mpmath.pi:
                        pts.add(w)
        lo, hi = 1e-8, math.pi
        mags = [float(abs(mpmath.arg(z))) for z in poles if z != 0]
        mags += [float(1 - abs(z)) for z in poles]
        mags = [x for x in mags if x > 0]
        if mags:
            lo = max(min(mags) * 1e-3, 1e-12)
    else:
        pts.update([mpmath.mpf(0)])
        for lam in poles:
            wi, wr = abs(mpmath.im(lam)), abs(mpmath.re(lam))
            pts.add(abs(lam))
            for k in _WINDOW:
                for sgn in (-1, 1):
                    w = wi + sgn * k * wr
                    if w >= 0:
                        pts.add(w)
        mags = [float(abs(lam)) for lam in poles if lam != 0] or [1.0]
        lo, hi = min(mags) * 1e-3, max(mags) * 1e3
    nlog = max(2, int(math.ceil(per_decade * math.log10(hi / lo))) + 1)
    for t in np.linspace(math.log10(lo), math.log10(hi), nlog):
        w = mpmath.mpf(10) ** mpmath.mpf(float(t))
        if dt <= 0 or w <= mpmath.pi:
            pts.add(w)
    # conjugate poles give values equal up to round-off: merge them, so that every local
    # maximum of the samples is bracketed by two distinct neighbours
    out = []
    tol = mpmath.mpf(10) ** (-mpmath.mp.dps + 5)
    for w in sorted(pts):
        if not out or w - out[-1] > tol * max(abs(w), 1):
            out.append(w)
    return out


def _golden(sys, a, b, fa_best, w_best, rel=1e-13):
    """Golden-section search for a local maximum of sigma_max on [a, b] (mpf)."""
    g = (mpmath.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = sys.sigma(c), sys.sigma(d)
    best_f, best_w = fa_best, w_best
    while b - a > rel * max(abs(a), abs(b)) and b - a > mpmath.mpf(10) ** (-mpmath.mp.dps + 3):
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = sys.sigma(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = sys.sigma(d)
        for w, f in ((c, fc), (d, fd)):
            if f > best_f:
                best_f, best_w = f, w
    return best_f, best_w


def hp_hinfnorm(A, B, C, D, dt=0.0, dps=30, per_decade=20, backend="mpmath"):
    """H-infinity norm of the float system ``(A, B, C, D, dt)`` evaluated at ``dps`` digits.

    Parameters
    ----------
    A, B, C, D : array_like, shapes (n, n), (n, m), (p, n), (p, m)
        The system as given (float entries, converted exactly).
    dt : float
        0 for continuous time, the sampling time otherwise.
    dps : int
        Decimal digits of the computation (>= 30 for a reference).
    per_decade : int
        Log-grid density before refinement (the pole windows are added to it).
    backend : {"mpmath", "arb"}
        The arithmetic of the evaluations and the poles (see the module docstring).

    Returns
    -------
    norm : float
        ``max sigma_max(G)`` over the sampled and refined frequencies; ``inf`` if a pole
        (at ``dps`` digits) is on or beyond the stability boundary.
    omega : float
        Its frequency in rad/s (discrete: angle / dt; ``inf`` for a continuous-time peak
        at infinity).
    """
    with mpmath.workdps(dps):
        sys = _SYSTEMS[backend](A, B, C, D, dt)
        poles = hp_poles(A, dps, backend)
        if not _stable(poles, sys.dt):
            return math.inf, math.nan
        grid = _grid(poles, sys.dt, per_decade)
        vals = [sys.sigma(w) for w in grid]
        best_f, best_w = max(zip(vals, grid))
        if sys.dt <= 0:
            f_inf = sys.sigma(mpmath.inf)
            if f_inf >= best_f:
                best_f, best_w = f_inf, mpmath.inf
        top = max(vals)
        N = len(grid)
        for i in range(N):
            left = vals[i - 1] if i > 0 else -1
            right = vals[i + 1] if i < N - 1 else -1
            if vals[i] >= left and vals[i] >= right and vals[i] >= top / 2:
                a = grid[i - 1] if i > 0 else grid[i]
                b = grid[i + 1] if i < N - 1 else grid[i] * 2
                if sys.dt > 0:
                    b = min(b, +mpmath.pi)
                if b > a:
                    f, w = _golden(sys, a, b, vals[i], grid[i])
                    if f > best_f:
                        best_f, best_w = f, w
        omega = float(best_w) / sys.dt if sys.dt > 0 else float(best_w)
        return float(best_f), omega


def hp_sigma_max(A, B, C, D, dt, omega, dps=30, backend="mpmath"):
    """``sigma_max(G(j omega))`` (discrete: ``G(e^{j omega dt})``) at ``dps`` digits.

    ``omega`` in rad/s; ``inf`` (continuous time) evaluates ``D``. The float ``omega`` is
    converted exactly, so this checks a value a float code claims at its own frequency.
    """
    with mpmath.workdps(dps):
        sys = _SYSTEMS[backend](A, B, C, D, dt)
        if sys.dt <= 0 and math.isinf(omega):
            return float(sys.sigma(mpmath.inf))
        w = mpmath.mpf(float(omega))
        if sys.dt > 0:
            w = w * mpmath.mpf(sys.dt)
        return float(sys.sigma(w))
