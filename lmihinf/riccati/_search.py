"""The gamma-iteration: bracket, then a safeguarded search on the Glover-Doyle test.

Feasibility is monotone in gamma (a controller achieving gamma achieves every larger
gamma), so the infimum gamma_opt is bracketed by ``lo`` (infeasible, or the Parrott
bound) and ``hi`` (feasible), and the bracket is shrunk until

    hi - lo <= riccati_gamma_rtol * hi      or      hi <= riccati_gamma_atol * scale

(the second: gamma* is zero to the data's resolution). The absolute part is a floor on
``hi``, not on the bracket's width: as a width it had let COMPleib LAH's iteration stop at
a relative width of 7.5e-5 (gamma* = 5.4e-5 is 7e-9 of that plant's scale), 2.1e-5 above
the verified norm of its own controller (``benchmarks/results/trust.json``).

The next gamma is a regula falsi step (Illinois variant, Dowell and Jarratt 1971,
doi:10.1007/BF01934364) on ``f(gamma) = rho(X_inf Y_inf) / gamma^2 - 1`` when both ends of
the bracket have X_inf, Y_inf >= 0 (so f is known: negative at ``hi``, >= 0 at ``lo``);
when ``lo`` failed by another condition, an estimate of the boundary of a condition from
a scalar that vanishes there (see :func:`_boundary_root`: for X_inf or Y_inf escaping
to infinity a regula falsi through both ends, Illinois-weighted like f, else an
extrapolation from the feasible side); the test then goes just across the estimate
(:func:`_place`), so that an accurate estimate closes the bracket; otherwise, or when
two steps did not halve the bracket, a bisection step (geometric, ``sqrt(lo hi)``, which
halves the *relative* width). The bracket itself is only ever updated by the
feasibility test, so the answer does not depend on the interpolation; measured on 40
random plants (2-12 states) the search takes 11-38 evaluations (median 15.5) for a
relative bracket of 1e-10, against 11-56 (median 17) with the regula falsi on the
bracket's ends alone and 36-45 for plain bisection. The two-sided estimate of the
escape boundary cut the evaluations on 1012 plants (the textbook examples, 35 random
plants and the synthesis stress family, whose optima are mostly on that boundary) from
26487 to 18009 (sp211: 16 to 11), with the same gamma_opt to 4e-10 (the bracket's
width) on every member in its well-conditioned realization but one that the assumption
check refuses (an invariant zero at the data's precision on the axis), while the similar
realizations, whose sign tests are unresolved near the optimum, moved within their known
scatter of 1e-4.

When the lower end is 0 (no Parrott bound), ``hi`` is divided by 10, 100, 1e4, ... (each
factor the square of the last) until infeasible or below the absolute tolerance:
gamma_opt = 0 is a legitimate answer (python-control's own hinfsyn test plant has it,
reached in 5 tests from the plant's scale instead of 14 with a fixed factor 10), and an
optimum far below the scale is bracketed within a factor of its square root. Every loop is bounded by ``riccati_max_iter``; there is never a
fixed-step scan.
"""

from __future__ import annotations

from .._errors import SolverError
from ._ric import feasibility

__all__ = ["gamma_search"]

# the upward bracketing stops this many times above the plant's scale
_GAMMA_MAX = 1e15
# an estimate within this many tolerances of an end of the bracket is tested 0.9
# tolerances from that end (at least 0.15 tolerances across the estimate), so that the
# expected answer closes the bracket at once (0.5 took one more test on sgc97_ex7,
# whose estimate was 0.503 tolerances from hi)
_REACH = 0.75


def gamma_search(N, settings, *, scale, hi=None, hi_result=None):
    """Return ``(lo, hi_result, evaluations)`` with hi_result feasible and the bracket closed.

    Parameters
    ----------
    N : NormalizedPlant
    scale : float
        The plant's scale (for the absolute tolerance and the first guess).
    hi, hi_result : float, Feasibility, optional
        A known feasible gamma and its test result (used when the caller asked for a gamma).

    Raises
    ------
    SolverError
        No feasible gamma up to ``1e15`` times the plant's scale (status "unbounded"), or
        ``riccati_max_iter`` evaluations exceeded (status "max_iter").
    """
    evals = []
    budget = [int(settings.riccati_max_iter)]

    def test(g):
        if budget[0] <= 0:
            raise SolverError(
                f"Riccati gamma-iteration: riccati_max_iter = {settings.riccati_max_iter} evaluations "
                f"exhausted (bracket [{lo:.17g}, {hi if hi is not None else float('inf'):.17g}])",
                status="max_iter")
        budget[0] -= 1
        r = feasibility(N, g, settings)
        evals.append((float(g), bool(r.feasible), r.reason))
        return r

    atol = settings.riccati_gamma_atol * scale
    lo = N.parrott
    g_max = _GAMMA_MAX * max(scale, lo, 1.0)
    if hi is None:
        g = max(2.0 * lo, scale, atol * 10)
        while True:
            r = test(g)
            if r.feasible:
                hi, hi_result = g, r
                break
            lo = max(lo, g)
            g *= 10.0
            if g > g_max:
                raise SolverError(
                    f"Riccati gamma-iteration: no feasible gamma up to {g / 10:.3e} (last failure: "
                    f"{r.reason}); the standard assumptions probably fail numerically "
                    "(see lmihinf.check_assumptions)", status="unbounded")
    f_hi = _f(hi_result)
    f_lo = None
    lo_result = None
    feasible_pts = [(hi, hi_result)]
    widths = []   # after each tested gamma: the initial bracket's ends were not both tested
    side = 0  # +1: lo was kept by the last step, -1: hi was kept
    drop = 10.0  # the next division of hi while lo is the untested bound 0
    w_lo = 1.0  # Illinois weight of lo's rcond(U11) in the boundary estimate
    while True:
        tol = settings.riccati_gamma_rtol * hi
        if hi - lo <= tol or hi <= atol:
            break
        stalled = len(widths) >= 3 and widths[-1] > 0.5 * widths[-3]
        root = None
        if not stalled and f_lo is not None and f_hi is not None:
            root = _coupling_root(lo, hi, f_lo, f_hi, feasible_pts)
        elif not stalled and lo_result is not None:
            root = _boundary_root(lo_result, feasible_pts, lo, w_lo)
        g = _place(root, lo, hi, tol)
        if g is None and lo > 0:
            g = (lo * hi) ** 0.5
        elif g is None:
            g, drop = max(hi / drop, 0.1 * atol), drop * drop
        if not lo < g < hi:      # bracket at floating-point resolution
            break
        r = test(g)
        if r.feasible:
            hi, hi_result, f_hi = g, r, _f(r)
            feasible_pts.append((g, r))
            if side == +1:       # Illinois: lo kept twice
                w_lo *= 0.5
                if f_lo is not None:
                    f_lo *= 0.5
            side = +1
        else:
            lo, lo_result, f_lo, w_lo = g, r, _f(r), 1.0
            if side == -1 and f_hi is not None and f_lo is not None:
                f_hi *= 0.5
            side = -1
        widths.append(hi - lo)
    return lo, hi_result, evals


def _place(root, lo, hi, tol):
    """The gamma to test for an estimate ``root`` of gamma_opt in the bracket ``(lo, hi)``.

    An accurate estimate next to one end would move that end by less than the tolerance
    and leave the bracket open (measured on a random 4-state plant: 40 evaluations, the
    regula falsi landing within 1e-11 of ``hi`` again and again while ``lo`` stayed put).
    So the test goes just across the estimate, to the side of the far end: just below it
    when it is within ``_REACH`` tolerances of ``hi`` (an infeasible answer closes the
    bracket), just above it when that close to ``lo``; otherwise a quarter tolerance
    above it (a feasible answer then lands ``hi`` within reach of the next step). When
    ``root`` is at or below ``lo`` (the estimate is from below the boundary), 1 % of the
    bracket above ``lo``. Returns None when there is no estimate.
    """
    if root is None or not root < hi:
        return None
    if root <= lo:
        return lo + max(0.01 * (hi - lo), 0.5 * tol)
    if hi - root <= _REACH * tol:
        return max(hi - 0.9 * tol, 0.5 * (lo + hi))
    if root - lo <= _REACH * tol:
        return min(lo + 0.9 * tol, 0.5 * (lo + hi))
    return root + 0.25 * tol


def _coupling_root(lo, hi, f_lo, f_hi, feasible_pts):
    """Estimate of the zero of ``f`` when both ends of the bracket have it.

    The secant through the two smallest feasible gammas when it falls in the bracket
    (superlinear once both are near the zero: f is smooth there, its values accurate),
    else the regula falsi on the bracket's ends (linear: on a random 4-state plant it
    landed within 1e-7 of the zero and then crept, the far end pinning the line).
    """
    root = _secant_root([(g, _f(r)) for g, r in feasible_pts])
    if root is not None and lo < root < hi:
        return root
    return hi - f_hi * (hi - lo) / (f_hi - f_lo)


def _secant_root(pts):
    """Zero of the line through the two smallest-gamma points ``(gamma, value)``, or None."""
    pts = sorted((g, v) for g, v in pts if v is not None)[:2]
    if len(pts) < 2:
        return None
    (g1, v1), (g2, v2) = pts
    if not v2 != v1:
        return None
    return g1 - v1 * (g2 - g1) / (v2 - v1)


def _boundary_root(lo_result, feasible_pts, lo, w_lo):
    """Estimate of gamma_opt when ``lo`` failed by a condition other than rho(XY) < gamma^2.

    gamma_opt is the largest gamma at which one of the conditions fails. Two of them are
    estimated from the two smallest feasible gammas, where they are smooth:

    - the condition ``lo`` failed, through a scalar that vanishes at its boundary and is
      nearly linear in gamma there: Hamiltonian eigenvalues meeting on the imaginary axis
      (their real parts go like sqrt(gamma - gamma_c): psi = (min |Re lambda| /
      |lambda|)^2 of that Hamiltonian, extrapolated from the feasible side); X_inf (Y_inf)
      escaping to infinity (U11 singular, then indefinite; X ~ 1/(gamma - gamma_c): psi =
      rcond(U11), known on both sides: the zero of the line through ``(lo, -w_lo
      rcond(U11))`` and the nearest feasible point, ``w_lo`` the Illinois weight that
      halves when ``lo`` is kept twice, as well as the extrapolation);
    - the coupling condition, through ``rho(X Y)/gamma^2 - 1`` (the sb10fd example fails
      on a Hamiltonian below gamma_opt but has its optimum on this one).

    The coupling estimate counts only inside the bracket (rho(XY) is far from linear
    where the optimum is on another condition: sb10fd's extrapolates to a negative
    gamma); the failing condition's may be at or below ``lo`` (:func:`_place` then
    probes just above ``lo``). Returns the larger estimate, or None when neither applies.
    """
    why = lo_result.reason
    key = "H" if "X_inf" in why else "J" if "Y_inf" in why else None
    field = power = None
    if key is not None and "imaginary axis" in why:
        field, power = "min_abs_re_rel", 2
    elif key is not None and ("positive semidefinite" in why or "U11 singular" in why):
        field, power = "rcond_U11", 1
    g_min = min(g for g, _ in feasible_pts)
    roots = []
    coupling = _secant_root([(g, _f(r)) for g, r in feasible_pts])
    if coupling is not None and lo < coupling < g_min:
        roots.append(coupling)
    rc_lo = (lo_result.margins or {}).get(key, {}).get("rcond_U11") if field == "rcond_U11" else None
    if field is not None:
        psi = [(g, (r.margins or {}).get(key, {}).get(field)) for g, r in feasible_pts]
        pts = sorted((g, v ** power) for g, v in psi if v is not None)[:2]
        if rc_lo is not None and pts:
            # U11 passes through singularity at the boundary (X_inf decreases with gamma, so
            # it loses X >= 0 only by escaping to infinity): rcond(U11) ~ c |gamma - gamma_c|
            # on both sides, and the line through (lo, -rcond) and the nearest feasible point
            # crosses zero in the bracket (from the feasible side alone, the secant fell
            # short by 1e-5 relative again and again on sp211: rcond is convex there)
            (g1, v1), v0 = pts[0], -w_lo * rc_lo
            if v1 > v0:
                roots.append(lo + (g1 - lo) * (-v0) / (v1 - v0))
        if len(pts) == 2 and pts[1][1] > pts[0][1]:   # psi grows away from the boundary
            roots.append(_secant_root(pts))
    return max(roots) if roots else None


def _f(r):
    """rho(X Y)/gamma^2 - 1 when the test got as far as condition (iv), else None."""
    m = r.margins or {}
    v = m.get("rho_XY_over_gamma2")
    return None if v is None else float(v) - 1.0
