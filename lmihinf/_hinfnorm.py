r"""H-infinity norm by the quadratically convergent level-set iteration.

The iteration of Bruinsma and Steinbuch (1990) and Boyd and Balakrishnan (1990): for a
level ``gamma`` above a known lower bound, the frequencies where some singular value of
``G(j omega)`` equals ``gamma`` are the imaginary-axis eigenvalues of a Hamiltonian
pencil; the norm exceeds ``gamma`` exactly on intervals between consecutive such
frequencies, so evaluating ``sigma_max`` at their midpoints gives a new, larger lower
bound. Discrete time uses the symplectic pencil, whose unit-circle eigenvalues play the
same role.

Both pencils are written in the extended form that keeps the input ``u`` as a variable
(no inverse of ``D^T D - gamma^2 I`` is formed, so ``D != 0`` and a peak at infinity are
harmless). With ``v = [x; q; u]``:

continuous time, ``M v = s N v``::

    M = [[A,      0,     B         ],      N = [[I,  0, 0],
         [C^T C,  A^T,   C^T D     ],           [0, -I, 0],
         [D^T C,  B^T,   D^T D - gamma^2 I]]    [0,  0, 0]]

(the first block row is ``s x = A x + B u``; the second ``-s q = A^T q + C^T y`` is the
adjoint system driven by ``y = C x + D u``; the third says ``G(s)^~ G(s) u = gamma^2 u``).
While ``D^T D - gamma^2 I`` is well conditioned, ``u`` is eliminated and the 2n x 2n
Hamiltonian's eigenvalues are computed instead (a standard eigenproblem, several times
faster than the QZ of the pencil); near a peak at infinity the pencil is used.

discrete time, ``M v = z N v``::

    M = [[A,      0,   B         ],        N = [[I,     0,   0    ],
         [0,      I,   0         ],             [C^T C, A^T, C^T D],
         [D^T C,  B^T, D^T D - gamma^2 I]]      [0,     0,   0    ]]

Robustness measures (issue 13: a missed crossing on an ill-conditioned closed loop made
the old iteration stop 1.6 % low on COMPleib TF1):

- two realizations, two jobs. The crossings are computed on a well-conditioned one: ``A``
  balanced by an exact diagonal scaling (powers of 2), then reduced to real Schur form
  by an orthogonal similarity, the system normalized to a norm near 1 and its input and
  output couplings equalized (both exact). The values of ``sigma_max`` are always those
  of the data as given (:class:`lmihinf._freqresp.Response`: LU on ``A``'s own
  entries with iterative refinement in twice the precision), so that a lightly damped
  peak in a badly conditioned basis is evaluated to a few ulps, not to ``cond(T) eps``;
- the initial lower bound evaluates ``sigma_max`` at 0, at infinity (or ``z = -1``) and at
  the frequency of every pole (lightly damped peaks are in the start set);
- the early level-set steps, whose gains are far above the plain solve's error bound,
  take the plain value minus that bound (a lower bound: an ill-conditioned closed loop,
  whose every exact value needs the twice-precision refinement, then pays for it only
  where the gain is at round-off level); an exact value, once known at a frequency, is
  not computed again;
- the candidate test for imaginary-axis (unit-circle) eigenvalues is loose and
  scale-aware (relative to the eigenvalue's modulus and to the backward error
  ``eps ||H||`` of the eigensolver): a spurious candidate only costs one frequency
  evaluation, while a missed crossing would stop the iteration early; before the
  iteration stops, every midpoint whose screened value is near the level is evaluated
  exactly;
- an independent safety pass at every pole's window (``|Im lambda| + k |Re lambda|``,
  ``|k| <= 4``; discrete time the angle ``+- k (1 - |z|)``): if it finds a value above
  the bound, refined by Brent's method to a local maximum, the level-set iteration is
  re-entered at that level;
- the final value is polished by Brent's bounded search inside the last interval where
  ``sigma_max`` exceeded the level; the returned value is ``sigma_max`` at the returned
  frequency, evaluated on the data.

Accuracy against a 30-digit evaluation of the same floats on the norm stress family
(``tests/stress_norm.py``) and speed against the previous code and SLICOT AB13DD:
``benchmarks/results/hinfnorm_speed.json``.

References
----------
N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the H-infinity-norm of a
transfer function matrix", Systems & Control Letters 14(4), 287-293, 1990.
doi:10.1016/0167-6911(90)90049-Z

S. Boyd and V. Balakrishnan, "A regularity result for the singular values of a transfer
matrix and a quadratically convergent algorithm for computing its L-infinity-norm",
Systems & Control Letters 15(1), 1-7, 1990. doi:10.1016/0167-6911(90)90037-U

K. Zhou, J. C. Doyle and K. Glover, Robust and Optimal Control, Prentice Hall, 1996,
ch. 4 (the Hamiltonian test of ||G||_inf < gamma). ISBN 0-13-456567-3.

P. Benner, R. Byers, V. Mehrmann and H. Xu, "Numerical computation of deflating
subspaces of embedded Hamiltonian pencils", Tech. Rep. SFB393/99-15, TU Chemnitz, 1999
(the structure-preserving eigensolver of SLICOT's AB13DD; not used here: the
crossings are located on an orthogonally reduced realization and every candidate is
checked by an exact evaluation, and the safety pass catches a missed one).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ._balance import balance_exact
from ._freqresp import Response, circle_lo
from ._norms import norm2
from ._small import eigvalsh, solve

__all__ = ["hinfnorm_data", "is_stable_data"]

_EPS = np.finfo(float).eps
# samples of a polish bracket before the golden section (Search.local_max)
_BRACKET_SAMPLES = 7
# a window value this close below the bound is refined by the safety pass too
_TIE_RTOL = 1e-6
# Loose on purpose (see module docstring): an eigenvalue is a crossing candidate when its
# distance from the imaginary axis (unit circle) is below this fraction of its modulus.
_CANDIDATE_RTOL = 1e-3
_CANDIDATE_ATOL = 1e3
_MAX_ITER = 200


def is_stable_data(A, dt):
    """Whether ``A`` is strictly stable, with a round-off margin relative to ``||A_b||``.

    ``A_b`` is ``A`` balanced by an exact power-of-2 similarity (:func:`balance_exact`),
    so that a diagonal change of state units cannot change the verdict. Returns
    ``(stable, worst_eigenvalue)``.
    """
    if A.shape[0] == 0:
        return True, None
    Ab = balance_exact(A)[0]
    return _is_stable_eigs(np.linalg.eigvals(Ab), Ab, dt)


def _is_stable_eigs(lam, A, dt):
    scale = max(1.0, np.linalg.norm(A, 1))
    margin = 100 * _EPS * scale
    if dt > 0:
        k = int(np.argmax(np.abs(lam)))
        return bool(np.abs(lam[k]) < 1.0 - margin), lam[k]
    k = int(np.argmax(lam.real))
    return bool(lam[k].real < -margin), lam[k]


def _pencil(A, B, C, D, gamma, dt):
    n, m = B.shape
    I, Z = np.eye(n), np.zeros((n, n))
    Znm, Zmn, Zm = np.zeros((n, m)), np.zeros((m, n)), np.zeros((m, m))
    CtC, CtD = C.T @ C, C.T @ D
    R = D.T @ D - gamma ** 2 * np.eye(m)
    if dt > 0:
        M = np.block([[A, Z, B], [Z, I, Znm], [D.T @ C, B.T, R]])
        N = np.block([[I, Z, Znm], [CtC, A.T, CtD], [Zmn, Zmn, Zm]])
    else:
        M = np.block([[A, Z, B], [CtC, A.T, CtD], [D.T @ C, B.T, R]])
        N = np.block([[I, Z, Znm], [Z, -I, Znm], [Zmn, Zmn, Zm]])
    return M, N


def _hamiltonian(A, B, C, D, gamma):
    """The 2n x 2n Hamiltonian of the continuous pencil with ``u`` eliminated, or None.

    ``u = -R^{-1} (D^T C x + B^T q)``, ``R = D^T D - gamma^2 I``, gives
    ``H = [[F, -B R^{-1} B^T], [-(C^T C - C^T D R^{-1} D^T C), -F^T]]`` with
    ``F = A - B R^{-1} D^T C`` (Zhou, Doyle and Glover 1996, ch. 4); a standard eigenvalue
    problem of size 2n instead of a QZ of size 2n + m, several times faster. Used only
    while ``R`` is well conditioned (cond <= 1e4), i.e. away from a peak at infinity.
    """
    m = B.shape[1]
    R = D.T @ D - gamma ** 2 * np.eye(m)
    ev = eigvalsh(R)
    if ev.size and np.abs(ev).max() > 1e4 * np.abs(ev).min():
        return None
    X = solve(R, np.hstack([D.T @ C, B.T]))  # R^{-1} [D^T C, B^T]
    n = A.shape[0]
    RDC, RB = X[:, :n], X[:, n:]
    F = A - B @ RDC
    H = np.empty((2 * n, 2 * n))
    H[:n, :n], H[:n, n:], H[n:, :n], H[n:, n:] = F, -B @ RB, -(C.T @ C - C.T @ D @ RDC), -F.T
    return H


def _crossings(A, B, C, D, gamma, dt):
    """Frequencies (rad/sample for discrete) where some singular value may equal gamma.

    Scale-aware candidate test: an eigenvalue counts as on the axis (circle) when its
    distance is below ``_CANDIDATE_RTOL`` of its modulus or below ``_CANDIDATE_ATOL``
    times ``eps`` times the norm of the matrix (pencil) it came from, the size of the
    backward error of the unstructured eigensolver; loose on purpose (module doc).
    """
    H = None if dt > 0 else _hamiltonian(A, B, C, D, gamma)
    if H is not None:
        lam = np.linalg.eigvals(H)
        scale = np.linalg.norm(H, 1)
    else:
        M, N = _pencil(A, B, C, D, gamma, dt)
        alpha, beta = sla.eig(M, N, right=False, homogeneous_eigvals=True)
        finite = np.abs(beta) > 1e3 * _EPS * np.abs(alpha)
        lam = alpha[finite] / beta[finite]
        scale = np.linalg.norm(M, 1) / max(np.linalg.norm(N, 1), _EPS)
    atol = _CANDIDATE_ATOL * _EPS * scale
    if dt > 0:
        mod = np.abs(lam)
        ok = np.abs(mod - 1.0) <= np.maximum(_CANDIDATE_RTOL * np.maximum(mod, 1.0), atol)
        w = np.abs(np.angle(lam[ok]))
    else:
        ok = np.abs(lam.real) <= np.maximum(_CANDIDATE_RTOL * np.abs(lam), atol)
        w = np.abs(lam[ok].imag)
    return np.unique(w)


def _points(w, dt):
    """Map frequencies (rad/s, or rad/sample for discrete) to evaluation points s or z."""
    w = np.asarray(w, float)
    if dt > 0:
        return np.exp(1j * w)
    p = np.empty(w.shape, complex)
    p.real, p.imag = 0.0, w
    p[np.isinf(w)] = np.inf   # s = infinity itself, not 0 + inf j
    return p


def _parabola_gain(pts, even=(), lo=-np.inf, hi=np.inf):
    """Predicted gain and vertex of the parabola through the best point and its two
    neighbours, on the bracket ``[lo, hi]``: ``(gain, vertex)``.

    ``pts`` maps frequency -> value. A best point at the end of ``pts`` has its two
    nearest points as neighbours, and the parabola's maximum over the bracket may be at
    the bracket's end (a peak outside the bracket: the best point next to that end is the
    bracket's maximum, and a golden section would only creep towards it -- measured: 39
    sequential exact evaluations on the sp211 Riccati closed loop, from a window at the
    end of its bracket). ``even``: frequencies about which the function is symmetric
    (``sigma_max`` of a real system is even in omega, and in the angle about pi); a best
    point at one of them at the end of ``pts`` has its neighbour's mirror image as the
    other neighbour -- the parabola's vertex is then the point itself, and a lower
    neighbour means no gain. Returns ``(inf, None)`` when the three points are not
    concave (no prediction: keep searching).
    """
    ws = sorted(pts)
    j = max(range(len(ws)), key=lambda i: pts[ws[i]])
    last = len(ws) - 1
    if len(ws) > 1 and ws[j] in even and j in (0, last):
        w1, w2 = ws[j], ws[1] if j == 0 else ws[-2]
        return (0.0, w1) if pts[w2] < pts[w1] else (np.inf, None)
    if len(ws) < 3:
        return np.inf, None
    k = min(max(j - 1, 0), last - 2)   # the best point and its two nearest neighbours
    x0, x1, x2 = ws[k:k + 3]
    y0, y1, y2 = pts[x0], pts[x1], pts[x2]
    d1, d2 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
    curv = (d2 - d1) / (x2 - x0)  # half the second derivative
    if not curv < 0:
        return np.inf, None
    if 0 < j < last:
        # vertex of y1 + s (x - x1) + curv (x - x1)^2 with s the slope at x1
        slope = d1 + curv * (x1 - x0)
        return -slope * slope / (4 * curv), x1 - slope / (2 * curv)
    xb = ws[j]
    slope = d1 + curv * (2 * xb - x0 - x1)   # at the best point (Newton form)
    v = min(max(xb - slope / (2 * curv), lo), hi)
    return slope * (v - xb) + curv * (v - xb) ** 2, v


def _flat(pts, a, b, floor):
    """True when the values sampled in ``[a, b]`` (at least four) agree to round-off.

    ``floor`` is the absolute round-off level of the values (a closed loop that is zero
    to the data's precision has values that are pure noise below it).

    Near an H-infinity optimum the closed loop is nearly all-pass: sigma_max is constant
    to the last digits over a wide band, where the parabola's curvature is noise and the
    golden section would otherwise run to its bracket limit (160 exact evaluations on
    python-control's hinfsyn test plant, for no gain).
    """
    vals = [v for w, v in pts.items() if a <= w <= b]
    if len(vals) < 4:
        return False
    hi = max(vals)
    return hi - min(vals) <= 8 * np.finfo(float).eps * hi + floor


def _polish(f, w0, wl, wr, f0, floor=0.0, even=()):
    """Local maximum of ``f`` on ``[wl, wr]`` by golden-section search with parabolic
    trial points; never returns a value below ``f0`` (attained at ``w0``).

    Stops when the parabola through the best point and its neighbours predicts a gain
    below 1e-14 relative on the bracket (:func:`_parabola_gain`: the peak is resolved to
    round-off, or lies beyond the end of the bracket next to the best point; a kink,
    where the largest singular value changes branch, gives no such prediction and the
    search goes on), or
    when the bracket is 1e-11 relative (the value is then within ``(1e-11 / zeta)^2`` of
    the local maximum of a mode of damping ``zeta``: 1e-12 at ``zeta = 1e-5``). ``even``:
    the symmetry points of ``f`` (:func:`_parabola_gain`); a maximum at one of them is
    resolved as soon as its neighbour is lower (measured: the sb10fd Riccati closed loop,
    peak at DC, took 23 sequential exact evaluations creeping towards 0 without them).
    """
    if not wr > wl:
        return w0, f0
    pts = {w0: f0} if wl <= w0 <= wr else {}
    g = (np.sqrt(5) - 1) / 2
    a, b = wl, wr
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f([c, d])
    pts[c], pts[d] = fc, fd
    xatol = 1e-11 * max(abs(wl), abs(wr), 1e-300)
    for _ in range(80):
        if b - a <= xatol or _flat(pts, a, b, floor):
            break
        gain, vertex = _parabola_gain(pts, even, wl, wr)
        if gain <= 1e-14 * max(pts.values()):
            break
        # the golden step's new point and a parabolic trial point in one batch (the trial
        # is kept only as a sample: the golden bracket is what guarantees progress), then
        # the stopping test again
        left = fc > fd
        if left:
            b, d, fd = d, c, fc
            c = new = b - g * (b - a)
        else:
            a, c, fc = c, d, fd
            d = new = a + g * (b - a)
        trial = [vertex] if vertex is not None and a < vertex < b and vertex not in pts else []
        vals = f([new] + trial)
        pts[new] = vals[0]
        if left:
            fc = vals[0]
        else:
            fd = vals[0]
        if trial:
            pts[vertex] = vals[1]
            gain, _ = _parabola_gain(pts, even, wl, wr)
            if gain <= 1e-14 * max(pts.values()):
                break
    w_best = max(pts, key=pts.get)
    if pts[w_best] > f0:
        return float(w_best), float(pts[w_best])
    return w0, f0


def _schur_realization(A, B, C):
    """Exact diagonal balancing of ``A``, then its real Schur form: ``(T, Q^T B, C Q)``.

    Used only to locate crossings (the Hamiltonian built on it is well conditioned:
    an orthogonal similarity does not amplify round-off, whereas the data's own basis
    may be arbitrarily ill conditioned); all values are evaluated on the data as given.
    """
    Ab, Bb, Cb = balance_exact(A, B, C)
    T, Q = sla.schur(Ab, output="real")
    return T, Q.T @ Bb, Cb @ Q


def _windows(lam, dt):
    """Frequencies (rad/s; rad/sample for discrete) of every pole's window."""
    k = np.array([0.0, -0.5, 0.5, -1.0, 1.0, -2.0, 2.0, -4.0, 4.0])
    if dt > 0:
        th = np.abs(np.angle(lam))
        width = np.maximum(1.0 - np.abs(lam), 0.0)
        w = (th[:, None] + k[None, :] * width[:, None]).ravel()
        return np.unique(np.clip(w, 0.0, np.pi))
    wi, wr = np.abs(lam.imag), np.abs(lam.real)
    w = np.concatenate([(wi[:, None] + k[None, :] * wr[:, None]).ravel(), np.abs(lam)])
    return np.unique(w[w >= 0])


class _Search:
    """Exact ``sigma_max`` on the data (``Response.exact_many``) with screening, by frequency."""

    def __init__(self, resp, dt):
        self.resp, self.dt = resp, dt
        self.known = {}   # frequency -> exact value
        # the stationary points of sigma_max (even in omega; in the angle about pi too)
        self.even = (0.0, np.pi) if dt > 0 else (0.0,)
        # round-off level of the exact values (twice the working precision) on the
        # data's scale: below it a value is indistinguishable from zero
        A, B, C, D = resp.A, resp.B, resp.C, resp.D
        na = np.linalg.norm(A, 1) if A.size else 0.0
        bc = np.linalg.norm(B, 1) * np.linalg.norm(C, 1) / na if na > 0 else 0.0
        self.floor = 64 * _EPS ** 2 * (bc + (np.linalg.norm(D, 1) if D.size else 0.0))

    def exact_many(self, w, below=None, every=False):
        """:meth:`Response.exact_many` at the frequencies ``w``; a frequency whose exact
        value is known from an earlier call is not evaluated again (the level-set bound's
        point is among the windows of the safety pass and the samples of the polish), and
        its value serves as the level below which the others need no exact value."""
        w = np.asarray(w, float).ravel()
        known = np.array([x in self.known for x in w], bool)
        out = np.array([self.known.get(x, np.nan) for x in w])
        new = np.flatnonzero(~known)
        if new.size:
            if known.any() and not every:
                below = max(-np.inf if below is None else below, float(out[known].max()))
            pts = _points(w[new], self.dt)
            vals = self.resp.exact_many(pts, below, every, circle_lo(pts) if self.dt > 0 else None)
            out[new] = vals
            # exact: every value of an `every` batch, else the largest of the batch
            keep = new if every else new[[int(np.argmax(vals))]]
            if every or vals.max() > (-np.inf if below is None else below):
                self.known.update(zip(w[keep].tolist(), out[keep].tolist()))
        return out

    def lower(self, w):
        """Lower bounds on ``sigma_max`` at the frequencies ``w`` from one plain solve each,
        and where they are exact: ``(bounds, exact)``. The plain value where its error
        bound makes it exact for :meth:`Response.exact_many` (and ``sigma_max(D)`` at
        infinite frequency), else the plain value minus its error bound (``-inf`` where
        the solve failed).

        A tenth of the cost of :meth:`exact_many` where the plain bound is too wide for
        an exact value (an ill-conditioned closed loop, where each refined evaluation is
        one more batched twice-precision solve); enough for the level-set iteration's
        early steps, whose gains are far larger than the bound.
        """
        pts = _points(np.asarray(w, float), self.dt)
        out = np.full(pts.size, -np.inf)
        exact = ~np.isfinite(pts)
        out[exact] = norm2(self.resp.D)
        fin = np.flatnonzero(~exact)
        if fin.size:
            _, ok, g, e = self.resp.plain_many(pts[fin], circle_lo(pts[fin]) if self.dt > 0 else None)
            out[fin] = np.where(ok, g, np.where(np.isfinite(g) & np.isfinite(e), g - e, -np.inf))
            exact[fin] = ok
        return out, exact

    def promising(self, w, keep):
        """Indices of the ``keep`` most promising of the frequencies ``w`` by the screen,
        and of both ends of the range."""
        w = np.asarray(w, float)
        if w.size <= keep:
            return np.arange(w.size)
        approx = self.resp.screen(_points(w, self.dt))
        idx = np.argsort(approx)[::-1][:keep]
        # The two ends of the frequency range (0 and infinity, or pi) are stationary
        # points, always evaluated exactly: near-cancelled slow poles make the screen
        # wrong by 1e-3 at DC (a squared near-integrator weight of the synthesis stress
        # family, tests/test_hinfnorm_stress.py), where the peak can be.
        ends = [int(np.argmin(w)), int(np.argmax(w))]
        return np.concatenate([idx, [i for i in ends if i not in idx]]).astype(int)

    def local_max(self, w0, f0, wl, wr):
        """The largest local maximum near ``w0`` in ``[wl, wr]`` (never below ``f0``).

        The bracket is first sampled at ``_BRACKET_SAMPLES`` points (one batched
        evaluation): near an H-infinity optimum sigma_max is flat to 1e-8 over the
        bracket and may have several maxima in it, and a golden section started at
        ``w0`` converged to the lower one (a Riccati closed loop of the synthesis stress
        family: 2.14439887 at |lambda| of a pole against 2.14439892 between its windows,
        tests/test_hinfnorm_stress.py). The golden section then refines the best sample
        between its neighbours.
        """
        if wr > wl:
            if wl > 0 and wr > 10 * wl:
                grid = np.geomspace(wl, wr, _BRACKET_SAMPLES + 2)[1:-1]
            else:
                grid = np.linspace(wl, wr, _BRACKET_SAMPLES + 2)[1:-1]
            vals = self.exact_many(grid, below=f0)   # a sample certified below f0 cannot win
            k = int(np.argmax(vals))
            if vals[k] > f0:
                edges = np.concatenate([[wl], grid, [wr]])
                w0, f0, wl, wr = float(grid[k]), float(vals[k]), float(edges[k]), float(edges[k + 2])
        return _polish(lambda ws: self.exact_many(ws, every=True), w0, wl, wr, f0, self.floor, self.even)


def _level_set(S, g_lb, w_pk, H, r, dt, attained=True, plain=True):
    """Level-set iteration from the bound ``g_lb`` at ``w_pk``.

    ``H = (T, B, C, D)`` is the Schur realization used for the crossings. ``attained``:
    ``g_lb`` is the exact value at ``w_pk`` (else a lower bound on it). A step whose
    plain lower bound (:meth:`_Search.lower`) already beats the level takes that bound
    (``plain``; no exact evaluation for the early steps, whose gains are far above the
    plain error); the stopping test, where the gain is at round-off level, always
    uses exact values. Returns ``(g_lb, w_pk, bracket)``; the returned value is exact
    on the data.
    """
    T, Bs, Cs, D = H
    bracket = None
    for _ in range(_MAX_ITER):
        gamma = (1.0 + 2.0 * r) * g_lb
        w = _crossings(T, Bs, Cs, D, gamma, dt)
        if w.size == 0:
            break
        top = np.pi if dt > 0 else (2.0 * w.max() if w.max() > 0 else 1.0)
        grid = np.unique(np.concatenate([[0.0], w, [top]]))
        mids = 0.5 * (grid[:-1] + grid[1:])
        idx = S.promising(mids, keep=4)
        exact = None
        if plain:
            low, exact = S.lower(mids[idx])
            k = int(np.argmax(low))
            if low[k] > (1.0 + r) * g_lb:   # the exact value is larger still
                j = int(idx[k])
                g_lb, w_pk, bracket, attained = float(low[k]), float(mids[j]), (grid[j], grid[j + 1]), bool(exact[k])
                continue
            # the gains are now at the level of the plain error: exact values from here on
            plain = False
        if attained and exact is not None and exact.all():
            vals = low   # the plain values are the exact ones (Response.exact_many's test)
        else:
            vals = S.exact_many(mids[idx] if attained else np.append(mids[idx], w_pk))
        if not attained:
            # the bound's own point, evaluated in the same batch: the largest value of a
            # batch is exact, and then it replaces the bound
            vals, v_pk = vals[:-1], float(vals[-1])
            if v_pk >= vals.max():
                if v_pk < g_lb:   # the plain error bound was not one: exact values only
                    return _level_set(S, v_pk, w_pk, H, r, dt, plain=False)
                g_lb, attained = v_pk, True
        if vals.max() <= (1.0 + r) * g_lb and idx.size < mids.size:
            # the screening only orders the midpoints: before stopping, evaluate exactly
            # every midpoint whose screened value is near or above the level
            approx = S.resp.screen_bound(_points(mids, dt))
            near = np.flatnonzero(approx >= (1.0 - 1e-6) * g_lb)
            near = np.setdiff1d(near, idx)
            if near.size:
                vals = np.concatenate([vals, S.exact_many(mids[near])])
                idx = np.concatenate([idx, near])
        k = int(np.argmax(vals))
        if vals[k] <= (1.0 + r) * g_lb:
            break
        j = int(idx[k])
        g_lb, w_pk, bracket, attained = float(vals[k]), float(mids[j]), (grid[j], grid[j + 1]), True
    if not attained:
        v = float(S.exact_many([w_pk], every=True)[0])
        if v < g_lb:
            return _level_set(S, v, w_pk, H, r, dt, plain=False)
        g_lb = v
    return g_lb, w_pk, bracket


def _safety_pass(S, lam, g_lb, dt):
    """Independent check at every pole's window; returns a better ``(g, w, bracket)``.

    The windows ``|Im lambda| + k |Re lambda|`` (discrete: angle ``+- k (1 - |z|)``) are
    screened, those within 1e-2 of the bound evaluated exactly, and the best refined
    between its neighbouring window points (:meth:`_Search.local_max`) when it is above
    the bound or within ``_TIE_RTOL`` of it: near an optimum sigma_max is flat, and a
    higher peak between two window points is found only by that refinement (a Riccati
    closed loop of the synthesis stress family: 2.14439892 at 3.057 rad/s, between the
    windows 2.74 and 3.334 whose values 2.14439887 tie with the level-set bound).
    """
    w = _windows(lam, dt)
    if w.size == 0:
        return None
    # the screen with its error estimate (Response.screen_bound): a window is left out
    # only where even that is more than 1e-2 below the bound
    approx = S.resp.screen_bound(_points(w, dt))
    cand = np.flatnonzero(approx >= (1.0 - 1e-2) * g_lb)
    # every window within 1e-2, not the best few by the screen: next to a double pole at
    # z = 1 - 1e-7 the screen ranked the peak's window below the eighth (1.7e-6 missed)
    top = cand[np.argsort(approx[cand])[::-1]]
    if top.size == 0:
        return None
    level = (1.0 - _TIE_RTOL) * g_lb
    vals = S.exact_many(w[top], below=level)   # exact where a window may reach the level
    k = int(np.argmax(vals))
    if not vals[k] >= level:
        return None
    f, wj, j = float(vals[k]), float(w[top[k]]), int(top[k])
    wl = w[j - 1] if j > 0 else 0.0
    wr = w[j + 1] if j + 1 < w.size else 2.0 * max(wj, 1e-300)
    if dt > 0:
        wr = min(wr, np.pi)
    wj, f = S.local_max(wj, f, wl, wr)
    return (f, wj, (wl, wr)) if f > g_lb else None


def _start(S, w):
    """The initial bound from the start frequencies ``w``: ``(g, w_g, attained)``.

    The largest plain lower bound (:meth:`_Search.lower`) at the most promising of them
    when it is positive (the level-set iteration makes it exact), else the largest
    exact value (a closed loop that is zero to the plain solve's precision).
    """
    idx = S.promising(w, keep=6)
    low, exact = S.lower(w[idx])
    k = int(np.argmax(low))
    if low[k] > 0:
        return float(low[k]), float(w[idx[k]]), bool(exact[k])
    vals = S.exact_many(w[idx])
    k = int(np.argmax(vals))
    return float(vals[k]), float(w[idx[k]]), True


def hinfnorm_data(A, B, C, D, dt=0.0, rtol=1e-10):
    """H-infinity norm of ``(A, B, C, D)`` with sampling time ``dt`` (0 = continuous).

    Returns ``(norm, omega_peak)``: ``omega_peak`` in rad/s (for discrete time the angle
    of the peak divided by ``dt``); ``(inf, omega)`` of the worst pole for an unstable
    ``A`` (including poles on the stability boundary). ``norm`` is
    ``sigma_max(G)`` at ``omega_peak`` evaluated on the data as given.
    """
    A, B, C, D = (np.asarray(M, float) for M in (A, B, C, D))
    n = A.shape[0]
    if n == 0:
        return (float(np.linalg.norm(D, 2)) if D.size else 0.0), 0.0
    T, Bs, Cs = _schur_realization(A, B, C)
    lam = _schur_eigs(T)
    stable, worst = _is_stable_eigs(lam, T, dt)  # margin relative to the balanced norm
    if not stable:
        # inf whether or not the mode reaches the ports -- also with no input or output
        w = abs(np.angle(worst)) / dt if dt > 0 else abs(worst.imag)
        return np.inf, float(w)
    if D.size == 0:
        return 0.0, 0.0
    S = _Search(Response(A, B, C, D, lam=lam), dt)
    # Start set: 0, infinity (z = -1), and the frequency of every pole.
    if dt > 0:
        w_start = np.concatenate([[0.0, np.pi], np.abs(np.angle(lam))])
    else:
        w_start = np.concatenate([[0.0, np.inf], np.abs(lam.imag), np.abs(lam)])
    w_start = np.unique(w_start)
    g_lb, w_pk, attained = _start(S, w_start)
    if g_lb == 0.0:
        return 0.0, 0.0
    # Normalize the crossing realization to a norm near 1 (a power of 2: exact) and
    # equalize its input and output couplings; the values stay those of the data.
    f = 2.0 ** np.round(np.log2(g_lb))
    Bs, Ds = Bs / f, D / f
    nb, nc = np.linalg.norm(Bs), np.linalg.norm(Cs)
    if nb > 0 and nc > 0:
        beta = 2.0 ** np.round(0.5 * np.log2(nb / nc))
        Bs, Cs = Bs / beta, Cs * beta
    Hs = (T, Bs, Cs, Ds)
    r = rtol / 4.0
    bracket = None
    polished = False   # w_pk is already the local maximum of its bracket
    for _ in range(n + 2):
        g_new, w_new, br = _level_set(_Scaled(S, f), g_lb / f, w_pk, Hs, r, dt, attained)
        attained = True
        if br is not None:
            bracket = br
        g_lb, w_pk = g_new * f, w_new
        found = _safety_pass(S, lam, g_lb, dt)
        if found is None or found[0] <= (1.0 + r) * g_lb:
            if found is not None and found[0] > g_lb:
                # the safety pass's own polish (_Search.local_max) on this bracket
                g_lb, w_pk, bracket = found
                polished = True
            break
        # a crossing the eigenvalue test missed: re-enter the iteration at the new level
        g_lb, w_pk, bracket = found
    top = np.pi if dt > 0 else np.inf
    # sigma_max is even in omega (symmetric about z = -1 too): 0 and pi are stationary
    # points and need no polish
    if 0.0 < w_pk < top and not polished:
        if bracket is None:
            span = 1e-6 * max(abs(w_pk), 1e-3)
            bracket = (max(0.0, w_pk - span), w_pk + span)
        wl, wr = bracket
        if dt > 0:
            wr = min(wr, np.pi)
        w_pk, g_lb = S.local_max(w_pk, g_lb, wl, wr)
    omega = w_pk / dt if dt > 0 else w_pk
    return float(g_lb), float(omega)


class _Scaled:
    """``_Search`` of ``G / f`` (values divided by ``f``, a power of 2: exact)."""

    def __init__(self, S, f):
        self.S, self.f = S, f
        self.resp = self
        self.dt = S.dt

    def screen(self, points):
        return self.S.resp.screen(points) / self.f

    def screen_bound(self, points):
        return self.S.resp.screen_bound(points) / self.f

    def exact_many(self, w, below=None, every=False):
        return self.S.exact_many(w, None if below is None else below * self.f, every) / self.f

    def promising(self, w, keep):
        return self.S.promising(w, keep)

    def lower(self, w):
        return self.S.lower(w) / self.f


def _schur_eigs(T):
    """Eigenvalues of a real quasi-triangular Schur form."""
    n = T.shape[0]
    lam = np.empty(n, complex)
    i = 0
    while i < n:
        if i + 1 < n and T[i + 1, i] != 0.0:
            lam[i:i + 2] = np.linalg.eigvals(T[i:i + 2, i:i + 2])
            i += 2
        else:
            lam[i] = T[i, i]
            i += 1
    return lam
