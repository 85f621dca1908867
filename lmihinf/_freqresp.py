r"""``sigma_max`` of a transfer matrix at a point, accurate for the data as given.

:class:`Response` evaluates ``G(p) = C (p I - A)^{-1} B + D`` two ways:

- :meth:`Response.exact_many`: a plain double-precision solve with a rigorous error
  bound, kept where the bound is below ``_PLAIN_RTOL`` (or certifies the point below the
  largest value or a given level); elsewhere LU factorization of ``p I - A`` on ``A``'s
  own entries (no
  similarity: a Schur or Hessenberg form is exact only up to ``eps ||A||``, which moves a
  lightly damped pole by more than its damping on an ill-conditioned realization), then
  iterative refinement with residuals ``B - (p I - A) x`` computed in twice the working
  precision (products split error-free into a few BLAS matrix products, Ozaki et al.
  2012, and error-free sums, Ogita, Rump and Oishi 2005), the solution
  kept as an unevaluated sum ``x_hi + x_lo``, and ``C x + D`` summed the same way. The
  refinement contracts the error by ``cond(p I - A) eps`` per step, so the value is
  accurate to a few ulps while ``cond(p I - A) < 1e14``: on a badly conditioned
  realization, where a plain double-precision solve loses ``cond(T)`` digits, it still
  agrees with a 30-digit evaluation of the same floats (``benchmarks/results/
  hinfnorm_speed.json``, column ``err_sigma``).
- :meth:`Response.screen`: cheap values at many points, only to choose which points get
  the exact evaluation; modal form ``C V (p - lambda)^{-1} V^{-1} B + D`` (vectorized) when
  ``V`` is well conditioned, else triangular solves with the complex Schur form.

Both are batched over the points (one LAPACK call per step for all of them): for the
small systems of a verification, the cost of a call is its Python overhead.

References
----------
T. Ogita, S. M. Rump and S. Oishi, "Accurate sum and dot product", SIAM J. Sci. Comput.
26(6), 1955-1988, 2005. doi:10.1137/030601818

K. Ozaki, T. Ogita, S. Oishi and S. M. Rump, "Error-free transformations of matrix
multiplication by using fast routines of matrix multiplication and its applications",
Numer. Algorithms 59(1), 95-118, 2012. doi:10.1007/s11075-011-9478-1

N. J. Higham, Accuracy and Stability of Numerical Algorithms, 2nd ed., SIAM, 2002,
ch. 12 (iterative refinement with residuals in extra precision).
doi:10.1137/1.9780898718027
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ._balance import balance_exact
from ._norms import norm2

__all__ = ["Response", "circle_lo"]

_EPS = np.finfo(float).eps
_SPLIT = 134217729.0  # 2^27 + 1 (Dekker's splitting constant for binary64)
_MAX_REFINE = 6
# The refined solve of a batch factors (points, n, n) complex matrices; a batch is split
# so that its temporaries stay below this many elements a batch (the residual products
# are matrix products, see _dot2: no (points, n, 2 m, n) temporaries any more)
_BATCH_ELEMENTS = 2 ** 20
# the screen's triangular solves are batched (as LU factorizations, O(n^3) a point) up to
# this order, and done point by point (O(n^2)) beyond: at n = 128 the batched LU took 3x
# the time of the triangular solves, at n = 8 the loop 5x that of the batch
_SCREEN_BATCH_N = 32
# the modal screen is used at a point only where its estimated relative error is below
# this (the level-set iteration's last screening compares against 1e-6 of the level)
_SCREEN_RTOL = 1e-7
# a plain solve is kept when its estimated relative error is below this (far below
# hinfnorm's rtol; the twice-precision path is ~10x the cost)
_PLAIN_RTOL = 1e-13


def _two_sum(a, b):
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _split(a):
    c = _SPLIT * a
    hi = c - (c - a)
    return hi, a - hi


def _two_prod(a, b):
    p = a * b
    ah, al = _split(a)
    bh, bl = _split(b)
    return p, al * bl - (((p - ah * bh) - al * bh) - ah * bl)


def _sum2(T, err):
    """Sum of the terms ``T`` along axis 0 in twice the precision, plus ``err``.

    Pairwise error-free additions; the rounding errors (and ``err``, small terms) are
    summed in plain double, which gives a result as accurate as if computed in twice the
    precision.
    """
    while T.shape[0] > 1:
        if T.shape[0] % 2:
            T = np.concatenate([T, np.zeros_like(T[:1])])
        T, e = _two_sum(T[0::2], T[1::2])
        err = err + e.sum(axis=0)
    return T[0] + err


def _slices(M, axis, n_sum, count):
    """Ozaki's error-free splitting of ``M`` along ``axis``: ``count`` slices and a remainder.

    Each slice holds ``53 - rho`` leading bits of what is left of ``M``, relative to the
    largest magnitude along ``axis`` (a row of a left factor, a column of a right one), with
    ``rho = ceil((53 + log2 n_sum) / 2)``: a product of two slices summed over ``n_sum``
    terms is then exact in double precision, whatever the order of the sum (BLAS). The
    slices and the remainder add up to ``M`` exactly. Returns the stack
    ``[M_1, ..., M_count, rem]`` (shape ``(count + 1,) + M.shape``).
    """
    rho = int(np.ceil((53 + np.log2(max(n_sum, 1))) / 2))
    out = np.empty((count + 1,) + M.shape)
    R = M
    for i in range(count):
        _, e = np.frexp(np.max(np.abs(R), axis=axis, keepdims=True))  # 2^e > max |R|
        sigma = np.ldexp(1.0, np.minimum(e + rho, 1023))
        out[i] = (R + sigma) - sigma
        R = R - out[i]
    out[count] = R
    return out


_SLICES = 3  # slices of each factor before the remainders (below 2^-69 of the scale)


def _dot2(M, X, terms=(), errs=(), Mslices=None):
    """``M X + sum(terms) + sum(errs)`` in twice the precision, one rounding at the end.

    ``M`` (r, n) real, ``X`` (k, n, c) real (k right-hand sides batched); ``terms`` and
    ``errs`` are (k, r, c) arrays added exactly (``errs`` are the small rounding errors of
    error-free products); ``Mslices`` is ``_slices(M, 1, n, _SLICES)`` if precomputed.
    Returns (k, r, c).

    The product is split error-free (Ozaki, Ogita, Oishi and Rump 2012): ``M`` by rows and
    ``X`` by columns into slices whose pairwise products are exact in double; all the
    products of slices and remainders come from one BLAS matrix product for all ``k``
    points. The exact ones are summed error-free -- summing the smaller ones in plain
    double would lose ``2^-2beta`` of ``max|row| max|column|``, not of the componentwise
    scale ``|M| |X|`` that matters when the entries span decades (tests/test_freqresp.py)
    -- and those with a remainder (below ``2^-69`` of the scale) in plain double. The
    result's error is within a few units of ``eps^2 |M| |X|``, componentwise. The
    elementwise products it replaces formed ``(k, r, c, n)`` temporaries
    (benchmarks/results/hinfnorm_speed.json, the large closed loops).
    """
    r, n = M.shape
    k, _, c = X.shape
    s = _SLICES
    Ms = _slices(M, 1, n, s) if Mslices is None else Mslices
    Xs = _slices(X, 1, n, s)                                   # (s + 1, k, n, c)
    P = Ms.reshape((s + 1) * r, n) @ Xs.transpose(2, 0, 1, 3).reshape(n, (s + 1) * k * c)
    P = P.reshape(s + 1, r, s + 1, k, c).transpose(0, 2, 3, 1, 4)  # (i, j, k, r, c)
    big = np.concatenate([P[:s, :s].reshape(s * s, k, r, c), np.stack(terms)]) if terms else \
        P[:s, :s].reshape(s * s, k, r, c)
    small = P[s].sum(axis=0) + P[:s, s].sum(axis=0)
    for E in errs:
        small = small + E
    return _sum2(big, small)


def _sigma_max(G):
    """Largest singular value of each matrix of the stack ``G`` (k, q, m); inf where ``G``
    is not finite."""
    out = np.full(G.shape[0], np.inf)
    fin = np.all(np.isfinite(G), axis=(1, 2))
    if np.any(fin):
        out[fin] = np.linalg.svd(G[fin], compute_uv=False)[:, 0]
    return out


def circle_lo(z):
    """The low-order parts ``z_lo`` that put ``z + z_lo`` on the unit circle to twice the
    working precision: ``exp(1j w)`` in double is off the circle by up to an ulp, which
    next to a pole at ``1 - 1e-10`` moves ``G`` by 1e-6 relative (a rotation block:
    ``hinfnorm`` 2.9e-7 high, independent review 2026-12-18; tests/test_hinfnorm_discrete_circle.py).
    ``|z|^2`` is formed error-free, ``delta = 1 - |z|^2`` and ``z_lo = z delta / 2``."""
    z = np.asarray(z, complex)
    p1, e1 = _two_prod(z.real, z.real)
    p2, e2 = _two_prod(z.imag, z.imag)
    s, e3 = _two_sum(p1, p2)
    delta = (1.0 - s) - (e1 + e2 + e3)
    return z * (0.5 * delta)


class Response:
    """Frequency response of ``(A, B, C, D)`` at complex points ``p``.

    Parameters
    ----------
    A, B, C, D : ndarray, shapes (n, n), (n, m), (q, n), (q, m)
        The data as given (float); balanced here by an exact diagonal similarity.
    lam : ndarray, shape (n,), optional
        Eigenvalues of ``A`` if already known.
    """

    def __init__(self, A, B, C, D, lam=None):
        n = A.shape[0]
        if n:
            # An exact similarity (powers of 2, no round-off): the same data up to the
            # choice of state units, which the LU's pivoting is not invariant to (a
            # realization scaled by 2**0 .. 2**140 gave sigma_max 74 % high without it).
            A, B, C = balance_exact(A, B, C)
        self.A, self.B, self.C, self.D = A, B, C, D
        self.n = n
        self._modal = None
        self._schur = None
        self._Aslices = _slices(A, 1, n, _SLICES) if n else None
        self._Cslices = _slices(C, 1, n, _SLICES) if n else None
        if n == 0:
            self.poles = np.zeros(0, complex)
            return
        self.poles = np.linalg.eigvals(A) if lam is None else lam
        try:
            lam_e, V = np.linalg.eig(A)
            kv = np.linalg.cond(V)
            if kv < 1e6:
                self._modal = (lam_e, C @ V, np.linalg.solve(V, B), kv ** 2 * _EPS * norm2(A))
        except np.linalg.LinAlgError:
            self._modal = None

    # -- exact ------------------------------------------------------------------------
    def _solve_many(self, P, lo=None):
        """``x_hi + x_lo = (p I - A)^{-1} B`` at each point ``p = P + lo`` (``lo``: an
        optional low-order part of the points, see :func:`circle_lo`), refined with
        twice-precision residuals; shapes (k, n, m). All points in one batched solve per
        refinement step; each point stops on its own test (the same as for a single point).

        Raises LinAlgError when ``p I - A`` is singular in floating point at some point."""
        A, B, n = self.A, self.B, self.n
        k, m = P.size, B.shape[1]
        M = P[:, None, None] * np.eye(n)[None] - A[None]
        x_hi = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (k, n, m)))
        x_lo = np.zeros_like(x_hi)
        pr, pi = P.real[:, None, None], P.imag[:, None, None]
        B0 = np.broadcast_to(np.hstack([B, np.zeros_like(B)]), (k, n, 2 * m))  # [Re B, Im B]
        last = np.full(k, np.inf)
        act = np.arange(k)   # points still refining
        for _ in range(_MAX_REFINE):
            xh, xl, Ma = x_hi[act], x_lo[act], M[act]
            X = np.concatenate([xh.real, xh.imag], axis=2)
            # residual B - p x_hi + A x_hi in twice the precision, real and imaginary parts
            # side by side: p x = pr [xr, xi] + pi [-xi, xr]; the products are error-free
            P1, E1 = _two_prod(-pr[act], X)
            P2, E2 = _two_prod(-pi[act], np.concatenate([-xh.imag, xh.real], axis=2))
            R = _dot2(A, X, (B0[act], P1, P2), (E1, E2), self._Aslices)
            r = R[:, :, :m] + 1j * R[:, :, m:] - Ma @ xl
            if lo is not None:   # the points' low parts: - lo x, its rounding of order eps^2
                r = r - lo[act][:, None, None] * xh
            d = np.linalg.solve(Ma, r)
            xl = xl + d
            hr, lr = _two_sum(xh.real, xl.real)
            hi_, li = _two_sum(xh.imag, xl.imag)
            x_hi[act], x_lo[act] = hr + 1j * hi_, lr + 1j * li
            # componentwise: on a badly scaled realization the small components of x
            # meet columns of C that are large, so a normwise test stops too early
            rel = np.abs(d) / np.maximum(np.abs(x_hi[act]), 1e-300)
            rel = rel.reshape(act.size, -1).max(axis=1, initial=0.0)
            go = ~((rel <= _EPS ** 1.25) | (rel >= last[act]))
            last[act] = rel
            act = act[go]
            if not act.size:
                break
        return x_hi, x_lo

    def _refined_many(self, P, lo=None):
        """``G(p)`` at the points ``P`` (k, finite) from the refined solve
        (:meth:`_solve_many`), ``C x + D`` in twice the precision: (k, q, m) complex.

        A point where ``p I - A`` is singular in floating point (on a pole) gets ``inf``."""
        C, D = self.C, self.D
        per = max(1, _BATCH_ELEMENTS // max(1, self.n * (self.n + 2 * D.shape[1])))
        if P.size > per:   # in chunks whose temporaries stay small
            return np.concatenate([self._refined_many(P[i:i + per], None if lo is None else lo[i:i + per])
                                   for i in range(0, P.size, per)])
        try:
            x_hi, x_lo = self._solve_many(P, lo)
        except np.linalg.LinAlgError:
            if P.size == 1:
                return np.full((1,) + D.shape, np.inf, complex)
            return np.concatenate([self._refined_many(P[i:i + 1], None if lo is None else lo[i:i + 1])
                                   for i in range(P.size)])
        k, m = P.size, D.shape[1]
        X = np.concatenate([x_hi.real, x_hi.imag], axis=2)
        lo = C[None] @ np.concatenate([x_lo.real, x_lo.imag], axis=2)
        D0 = np.broadcast_to(np.hstack([D, np.zeros_like(D)]), (k,) + lo.shape[1:])
        Y = _dot2(C, X, (D0, lo), (), self._Cslices)
        return Y[:, :, :m] + 1j * Y[:, :, m:]

    def exact_many(self, points, below=None, every=False, lo=None):
        """The largest ``sigma_max`` over several points, exact, and where it is attained:
        values of which the largest is :meth:`exact`'s.

        The plain solves are batched (one LAPACK call for all) and the refined solve
        (batched too) is used only where a plain one is not accurate enough and the point
        may attain the largest value: a point whose plain value plus its error bound is
        below another point's plain value minus its bound keeps its plain value -- not
        exact, but certified below the largest (the callers look for the peak).
        ``below``: a level; a point whose plain value plus its error bound is under it
        keeps its plain value too, so that a search that only asks which points reach a
        level refines those that might. ``every``: exact values at every point (a
        search that interpolates them). ``lo``: low-order parts of the points
        (:func:`circle_lo`), taken into the error bounds and the refined solves."""
        points = np.asarray(points, complex).ravel()
        out = np.empty(points.size)
        if self.D.size == 0:
            out[:] = 0.0
            return out
        fin = np.isfinite(points)
        out[~fin] = norm2(self.D)
        idx = np.flatnonzero(fin)
        if self.n == 0:
            out[idx] = norm2(self.D)
            return out
        if idx.size:
            lo = None if lo is None else np.asarray(lo, complex).ravel()
            G, ok, g, e = self.plain_many(points[idx], None if lo is None else lo[idx])
            out[idx] = g
            bounded = np.isfinite(g) & np.isfinite(e)
            # the largest value is at least every bounded point's plain value minus its bound
            floor = -np.inf if below is None else below
            if not every:
                floor = max(floor, np.max(g - e, where=bounded, initial=-np.inf),
                            np.max(out[~fin], initial=-np.inf))
            low = ~ok & bounded & (g + e < floor)
            bad = idx[~(ok | low)]
            if bad.size:
                out[bad] = _sigma_max(self._refined_many(points[bad], None if lo is None else lo[bad]))
        return out

    def plain_many(self, P, lo=None):
        """``G(p)`` by one double-precision solve at each point of ``P`` (one batched call):
        ``(G, ok, sigma, bound)`` with ``G`` (k, q, m), ``sigma`` its largest singular
        values, ``bound`` their error bounds and ``ok`` where that is below
        ``_PLAIN_RTOL sigma``.

        The correction ``d = (p I - A)^{-1} r`` from the residual ``r`` computed in double
        estimates the solve's forward error (within the residual's own rounding,
        ``eps |p I - A| |x|``, which it also bounds); with the rounding of ``C x`` itself
        this bounds the error of ``G``."""
        A, B, C, D, n = self.A, self.B, self.C, self.D, self.n
        k = P.size
        M = P[:, None, None] * np.eye(n)[None] - A[None]
        Bk = np.broadcast_to(B.astype(complex), (k,) + B.shape)
        try:
            x = np.linalg.solve(M, Bk)
        except np.linalg.LinAlgError:
            return np.zeros((k,) + D.shape, complex), np.zeros(k, bool), np.full(k, np.nan), np.full(k, np.inf)
        r = Bk - M @ x
        noise = _EPS * (np.abs(M) @ np.abs(x) + np.abs(B)[None])
        if lo is not None:   # the points' low parts (circle_lo): p x is off by lo x
            noise = noise + np.abs(lo)[:, None, None] * np.abs(x)
        d = np.linalg.solve(M, (np.abs(r) + noise).astype(complex))
        G = C[None] @ x + D[None]
        err = np.abs(C)[None] @ np.abs(d) + _EPS * (np.abs(C)[None] @ np.abs(x) + np.abs(D)[None])
        g = np.linalg.svd(G, compute_uv=False)[:, 0]
        e = np.linalg.svd(err, compute_uv=False)[:, 0]
        ok = np.all(np.isfinite(G), axis=(1, 2)) & (e <= _PLAIN_RTOL * g)
        return G, ok, g, e

    # -- screening --------------------------------------------------------------------
    def screen(self, points):
        """Approximate ``sigma_max`` at many points (backward error ``~ eps ||A||``)."""
        return self._screen(points, False)

    def screen_bound(self, points):
        """:meth:`screen` plus an estimate of its error: a value the exact ``sigma_max``
        is not expected to exceed, for excluding points from exact evaluation.

        The screen is exact for a perturbed ``A + E``, ``||E|| ~ eps ||A||``; to first
        order ``G`` then moves by ``||C (pI - A)^{-1}|| ||E|| ||(pI - A)^{-1} B||``, which
        next to a nearly defective slow pole is far above ``sigma_max`` itself (a squared
        near-integrator weight under a fast controller: the screen 3.5 % low at the
        peak, tests/test_hinfnorm_stress.py)."""
        return self._screen(points, True)

    def _screen(self, points, bound):
        points = np.asarray(points, complex)
        out = np.empty(points.size)
        fin = np.isfinite(points)
        d = norm2(self.D)
        out[~fin] = d
        if self.n == 0:
            out[fin] = d
            return out
        P = points[fin]
        idx = np.flatnonzero(fin)
        if self._modal is not None:
            lam, CV, VB, err = self._modal
            # The eigendecomposition is exact for A + E, ||E|| ~ cond(V) eps ||A||, so the
            # modal sum errs by about cond(V)^2 eps ||A|| / min |p - lambda| relative (the
            # argument of screen_bound, with ||(pI - A)^{-1}|| <= cond(V) / min |p - lambda|);
            # points where that exceeds _SCREEN_RTOL go through the Schur form, whose
            # error screen_bound estimates point by point.
            dist = np.min(np.abs(P[:, None] - lam[None, :]), axis=1)
            good = err < _SCREEN_RTOL * dist
            W = 1.0 / (P[good, None] - lam[None, :])
            G = np.einsum("qn,kn,nm->kqm", CV, W, VB) + self.D[None, :, :]
            sig = np.linalg.svd(G, compute_uv=False)[:, 0] if G.size else np.zeros(int(good.sum()))
            out[idx[good]] = sig * (1.0 + _SCREEN_RTOL) if bound else sig
            if good.all():
                return out
            P, idx = P[~good], idx[~good]
        if self._schur is None:  # computed on first need only
            Ts, Zs = sla.schur(self.A.astype(complex), output="complex")
            self._schur = (Ts, Zs.conj().T @ self.B, self.C @ Zs)
        Ts, ZB, CZ = self._schur
        n = self.n
        if n <= _SCREEN_BATCH_N:
            # p I - Ts is triangular: its LU (one batched call for all points) pivots
            # nowhere and is the back substitution itself
            X = np.linalg.solve(P[:, None, None] * np.eye(n)[None] - Ts[None],
                                np.broadcast_to(ZB, (P.size,) + ZB.shape))
        else:
            X = np.stack([sla.solve_triangular(p * np.eye(n) - Ts, ZB, check_finite=False) for p in P])
        out[idx] = _sigma_max(CZ[None] @ X + self.D[None])
        if bound:
            out[idx] += self._screen_error(Ts, CZ, P, X)
        return out

    def _screen_error(self, Ts, CZ, P, X):
        """First-order error of the Schur screen at the points ``P`` (``X`` its solves):
        ``8 n eps ||Ts|| ||CZ (pI - Ts)^{-1}|| ||X||`` plus the rounding of ``C x``."""
        n = self.n
        # (pI - Ts)^T Y = CZ^T, batched or by triangular solves as the screen's own X
        if n <= _SCREEN_BATCH_N:
            M = P[:, None, None] * np.eye(n)[None] - Ts[None]
            Y = np.linalg.solve(np.swapaxes(M, 1, 2), np.broadcast_to(CZ.T, (P.size,) + CZ.T.shape))
        else:
            Y = np.stack([sla.solve_triangular(p * np.eye(n) - Ts, CZ.T, trans="T", check_finite=False)
                          for p in P])
        ny = np.linalg.norm(Y, axis=(1, 2))
        nx = np.linalg.norm(X, axis=(1, 2))
        nt = np.linalg.norm(Ts, 1)
        return 8 * n * _EPS * (nt * ny * nx + np.linalg.norm(CZ) * nx)
