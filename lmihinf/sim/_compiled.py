r"""Compiled (numba) closed-loop simulation: chain dynamics and a Rosenbrock-W integrator.

This module needs numba (a dependency of lmihinf); :mod:`lmihinf.sim._compiled_setup`
imports it only when the compiled path is chosen, so the package also works without numba
(``simulate`` then falls back to LSODA). The kernels are ``njit(cache=True,
fastmath=_FAST)``: the first call in a fresh environment compiles (``compile_cold`` of
``benchmarks/results/manipulator.json``), later processes load the compiled code from
numba's cache in the user cache directory (:mod:`lmihinf.sim._jit_cache`;
``compile_warm``); ``simulate`` reports this as ``stats["compile_time"]``, inside
``stats["wall_time"]``. An installed wheel carries the kernels compiled at its build
(:mod:`lmihinf.sim._seed`), so an install compiles nothing at run time on the machine that
built it; from a source tree (or a wheel built elsewhere) the main job compiles in a
background process while it designs (:mod:`lmihinf.sim._warmup`).

Compile time (issue 17; numba's per-pass timers, ``NUMBA_LLVM_PASS_TIMINGS`` and its
compile events on cold compiles): it went into numba's handling of the arguments and
into LLVM compiling the same code many times over. What cut it, in paired cold compiles
on the loaded machine (the current figures: ``benchmarks/results/sim_speed.json``,
``compile``):

* flat arguments: the chain, reference and controller are two arrays ``fp``, ``ip``
  (offsets in a header, :data:`HEADER_SLOTS`) and all scratch one array ``w``, instead of
  tuples of up to 13 arrays, each of which numba passed, typed and lowered field by field
  at every call (CPU seconds of a cold compile 34 -> 16 at the same load);
* explicit signatures for the called kernels: numba had compiled one specialization per
  literal argument (two copies of the chain);
* no slice assignment (``a[:] = b`` compiles numba's shape-mismatch error path, string
  formatting included: 2.7 s);
* two compiled units only, the right-hand side :func:`_rhs` and :func:`integrate`, every
  other kernel inlined into its single caller (``inline="always"``): numba optimizes and
  compiles each compiled function's LLVM module, its callees' code linked in, to machine
  code, so a kernel called from a kernel was compiled again at every level above it;
* no loop vectorization (:func:`lmihinf.sim._jit_cache.compiling`): the loops are a few
  to a few dozen entries long, and their vectorized copies more than doubled the code
  (LLVM time of ``integrate`` 19.8 -> 7.7 s), the simulation no slower.

What did not pay: ``NUMBA_OPT`` 1 or 2 changed the cold compile by less than the
machine's noise, and 0 makes the kernels uncacheable (numba: "dynamic globals") and the
simulation 15 times slower; the SLP vectorizer off changed nothing measurable; a Jacobian
every 15, 60 or 120 accepted steps instead of 30 took more right-hand sides (10 s
simulated: 336 929, 336 167, 364 217 against 324 148). Neither did (default job, 5 and 10 s
simulated, paired runs; the commit that gave the rates their own tolerance) keeping the LU
while the proposed step grows by less than 1.2 or 1.5 times -- a third fewer LUs, a few
per cent more steps, the same CPU time: the right-hand sides dominate a step -- nor ending
steps at the edges of a predicted friction reversal (the tanh layer) and resuming with the
step size from before it: 3 % fewer steps once the rates had their own absolute tolerance.

Dynamics
--------
The kernels evaluate the data-driven chain model of :mod:`lmihinf.models._chain` from its
arrays (:meth:`SerialChain.dynamics_data`), so one compiled kernel serves every chain and
the compile time does not depend on the model. With the configuration ``c = [theta; q]``,
the rates ``r``, the generators ``g = [cos b; sin b; q]`` (``b = L_ang c``) and their
monomials ``basis(g)``::

    vec(M) = Cm basis,   dM/dt = Cm basisd,   basisd = d basis / dt along r
    h      = dM/dt r - 1/2 grad_c(r^T M r)                  (Coriolis vector, = C(c, r) r)
    M acc  = [tau; -K_q q] - h - [K_theta dtheta + F_c tanh(dtheta / eps); D_q dq]

One pass over the nonzeros of ``Cm``'s lower triangle (215 for 4 modes), compressed by
monomial, gives ``M``, ``dM/dt`` and the quadratic forms ``s_j = r^T (Cm)_j r``; the
gradient ``grad_c(r^T M r) = sum_j s_j grad basis_j`` is taken by reverse-mode
differentiation through the monomials (products of at most three generators) and the
generators. This is the chain's own formula (``_chain.forward_dynamics`` uses
``vec(dM) = Cd basis`` with the symbolically differentiated ``Cd``, 1623 nonzeros); the
two agree to 1e-13 relative (tests). ``M`` is factored by Cholesky. One evaluation of
the chain costs 1.5 us (the Python ``forward_dynamics`` 26 us); the first version, which
accumulated the Coriolis vector from the ``Cd`` triplets, 8 us, and 2.2 us with the
merged Christoffel sums of ``Cd`` (1080 nonzeros against 215 here).

The closed loop (state ``z = [x; xk]`` for a continuous controller, ``z = x`` for a
discrete one whose torque is held between its samples)::

    e = theta_d(t) - theta - n,   tau = Ck xk + Dk e,   dxk/dt = Ak xk + Bk e

with ``n`` the noise value held on the current segment and ``theta_d`` a sum of
sinusoids (the only reference the compiled path represents exactly; see
:class:`lmihinf.sim.SinusoidalReference`).

Integrator
----------
ROS34PW2 (Rang and Angermann 2005): a 4-stage Rosenbrock-W method of order 3 with an
embedded order-2 solution, L-stable and stiffly accurate, whose order conditions hold for
an arbitrary matrix ``W = I / (h gamma) - J`` -- so the Jacobian may be approximate and
kept over several steps. In the transformed variables ``u_i`` of Hairer and Wanner
(IV.7, eq. 7.25) a step is::

    (I / (h gamma) - J) u_i = F(t + alpha_i h, z0 + sum_j a_ij u_j) + sum_j (c_ij / h) u_j
                              + gamma_i h dF/dt
    z1 = z0 + sum_i m_i u_i,   err = sum_i (m_i - mhat_i) u_i

The coefficients ``a, c, m, mhat`` are derived at import from the published
``alpha, Gamma, b, bhat`` (no transformed numbers typed in). ``dF/dt`` is exact (the
reference derivative through ``Dk`` and ``Bk``). ``J`` is exact in the controller
(``Ak, Bk, Ck, Dk`` and ``dtau/dtheta = -Dk``) and in ``d acc / d tau = M^-1 [I; 0]``
(from the Cholesky factor), and takes ``d acc / dx`` by forward differences of the
compiled chain (``2 ndof`` evaluations of the right-hand side at the base torque). It is recomputed at every segment start (the
right-hand side jumps there), after ``jac_age`` accepted steps and from the second
consecutive rejection of a step on. Because ``dc/dt = r`` exactly, the position block of
``W`` is eliminated and only a system of order ``n - ndof`` (13 for the default loop
instead of 20) is LU-factored, at every step.

The error norm is that of ``scipy.integrate.solve_ivp``, so rtol and atol mean the same
as for "LSODA": the RMS over all components of ``err / (atol_i + rtol max(|z0|, |z1|))``,
with ``atol_i`` the absolute tolerance of component ``i`` (``simulate``'s ``atol`` on the
positions and controller states, its ``rate_atol`` on the rates ``z[ndof:2 ndof]``; why the job sets them:
:data:`lmihinf.job.SIM_TOLERANCES`).
Step sizes: ``h_new = h min(5, max(0.2, 0.9 err^(-1/3)))``, capped by Gustafsson's
predictive controller (as in Hairer's RODAS) after consecutive accepted steps and not
increased right after a rejection. Every step ends exactly on the output grid and on the
segment ends (noise and controller samples, and every 0.1 s); at a segment start the
integration restarts from the state reached, with the last proposed step size and a fresh
Jacobian. The run stops with the divergence flag when the robot state leaves
``max |x| <= max_state`` or becomes non-finite after an accepted step (output points
before it are kept), and with an error code when the step size underflows.

Why this method (measured on the default job: 4-mode robot, the default controller of
order 6 with poles up to 2e4 rad/s, friction, noise seed 0, rtol 1e-5, atol 1e-7, 5 s
simulated, errors against a rtol-1e-10 solution, in one run on the shared machine):

* Stiffness bites: accepted steps reach 0.3 ms while the friction layer has eigenvalues
  to -3.6e4 and the controller a pole at -2e4 rad/s (``h lambda`` to -10), so an explicit
  method would be step-limited by stability; ROS34PW2 is L-stable.
* The step size is set by accuracy, not by the friction law: the component that limits
  the step is the velocity of micro joint 2 (in 23 082 of 41 199 accepted steps; a modal
  velocity in 8 724), an oscillation of amplitude ~90 rad/s whose error scale falls to
  atol at every zero crossing. Without friction the loop needs more steps (65 789).
* ROS34PW2 with the Jacobian every 30 steps: 0.58 s, 41 199 steps, 5 097 rejected,
  201 669 right-hand-side evaluations, errors 9.1e-6 rad (theta) and 6.4e-7 (q); LSODA
  (``solve_ivp``) at the same tolerances: 4.4 s, errors 6.6e-6 and 4.6e-7.
* RODAS4 (Hairer and Wanner, order 4(3), a Rosenbrock method needing the exact Jacobian
  every step) in the same kernel: 17 267 steps but 368 405 evaluations (14 per Jacobian),
  0.95 s, errors 1.5e-6 and 1.1e-7. With its configuration columns kept for 3 steps:
  0.69 s but errors 3.5e-6 and 1.3e-6 that its error estimate does not see (not a
  W-method). ROS34PW2 keeps its order with any ``W``.
* Jacobian reuse: a fresh Jacobian at every step cost 0.42 s per simulated second against
  0.19 s with one every 10 steps, for 2 % more steps; refreshing it after every rejection
  (rather than from the second in a row) took 247 363 instead of 201 669 evaluations.
  The predictive controller cut the rejections from 5 097 to 2 802 (2.4 % fewer
  evaluations, errors 8.3e-6 and 5.8e-7).

References
----------
J. Rang, L. Angermann, "New Rosenbrock W-methods of order 3 for partial differential
algebraic equations of index 1", BIT Numer. Math. 45:761-787, 2005,
doi:10.1007/s10543-005-0035-y.

E. Hairer, G. Wanner, "Solving Ordinary Differential Equations II: Stiff and
Differential-Algebraic Problems", 2nd ed., Springer, 1996, Sec. IV.7,
doi:10.1007/978-3-642-05221-7.

K. Gustafsson, "Control theoretic techniques for stepsize selection in implicit
Runge-Kutta methods", ACM Trans. Math. Softw. 20(4):496-517, 1994,
doi:10.1145/198429.198437.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.types import Array, boolean, float64, int64

from . import _jit_cache

# LLVM may contract to FMAs and reassociate (measured 8 % less wall time on the default
# job); not "nnan"/"ninf": the divergence test needs math.isfinite to see NaN and inf
_FAST = {"contract", "reassoc", "nsz", "arcp"}

__all__ = ["integrate", "ROS34PW2", "HEADER_SLOTS"]


# Two compiled units: the closed-loop right-hand side (called from five places) and
# integrate() with everything else inlined into it. numba optimizes and compiles every
# compiled function's LLVM module to machine code, with its callees' code linked in, so a
# kernel called from a kernel is optimized and compiled once more at every level above it
# (the chain's code went through LLVM eight times when each kernel was its own
# function); numba-level inlining (``inline="always"``) costs a kernel's typing and
# lowering at each call site only -- the chain and the Jacobian have one each.
_inline = njit(cache=True, fastmath=_FAST, inline="always")

# the right-hand side: no Python or C entry point (numba would otherwise generate,
# optimize and compile both), and one explicit signature (no specialization per literal
# argument); with it numba compiles when the decorator is applied, so that happens in
# the compile scope (below, wherever this module is imported); integrate() compiles at
# its first call, which lmihinf.sim._compiled_setup makes in the same scope
_V, _M, _I = Array(float64, 1, "C"), Array(float64, 2, "C"), Array(int64, 1, "C")


def _rhs_kernel(fn):
    with _jit_cache.compiling():
        return njit(boolean(float64, _V, _V, _I, _V, boolean, boolean, int64, _V), cache=True, fastmath=_FAST,
                    no_cpython_wrapper=True, no_cfunc_wrapper=True)(fn)

# -- the packed arguments ----------------------------------------------------------------
# The kernels take the chain, the reference and the controller as two flat arrays, ``fp``
# (floats) and ``ip`` (integers), and all their scratch vectors as one float array ``w``.
# ``ip`` begins with a header: the sizes, then the offset of each part in ``ip``, ``fp``
# or ``w`` (:func:`lmihinf.sim._compiled_setup.pack` lays them out). Why flat: numba
# passes a tuple of arrays between its functions as every field of every array (13
# arrays for the chain alone) and types and lowers each one (see the module docstring).
HEADER_SLOTS = (
    # sizes: degrees of freedom, joints, relative angles, modal generators, monomials,
    # monomial degree, lower-triangle nonzeros of M, reference terms, controller order
    "ND", "NJ", "NA", "NQ", "NB", "DEG", "NLOW", "NREF", "NK",
    # offsets in ip: qgen, picks (DEG x NB), Cm column pointers (NB + 1) and rows, the
    # (i, j) of each lower-triangle entry, the joint of each reference term
    "I_QGEN", "I_PICKS", "I_MPTR", "I_MROW", "I_LOWI", "I_LOWJ", "I_RJ",
    # offsets in fp: L_ang (NA x ND), Cm values, K_q, K_theta, F_c, D_q, eps, reference
    # offset, amplitudes, omegas, phases, controller Ak, Bk, Ck, Dk (row-major)
    "F_LANG", "F_MVAL", "F_KQ", "F_KT", "F_FC", "F_DQ", "F_EPS", "F_ROFF", "F_RAMP", "F_ROM", "F_RPH",
    "F_AK", "F_BK", "F_CK", "F_DK",
    # offsets in w: generators and their rates, monomials and their rates, [M; dM/dt]
    # lower triangles, r^T E_ij r, s_j, reverse-mode gradient, Cholesky factor (ND x ND),
    # torque, base torque of the Jacobian, held torque, noise, error, reference rate,
    # reference; and the length of w
    "W_G", "W_GD", "W_BAS", "W_BASD", "W_MD", "W_WQ", "W_SQ", "W_GG", "W_L", "W_TAU", "W_TAU0", "W_TAUH",
    "W_NOISE", "W_E", "W_DE", "W_THD", "W_SIZE")
(ND, NJ, NA, NQ, NB, DEG, NLOW, NREF, NK,
 I_QGEN, I_PICKS, I_MPTR, I_MROW, I_LOWI, I_LOWJ, I_RJ,
 F_LANG, F_MVAL, F_KQ, F_KT, F_FC, F_DQ, F_EPS, F_ROFF, F_RAMP, F_ROM, F_RPH, F_AK, F_BK, F_CK, F_DK,
 W_G, W_GD, W_BAS, W_BASD, W_MD, W_WQ, W_SQ, W_GG, W_L, W_TAU, W_TAU0, W_TAUH, W_NOISE, W_E, W_DE, W_THD,
 W_SIZE) = range(len(HEADER_SLOTS))


def _ros34pw2():
    """Transformed ROS34PW2 coefficients (a, c, m, mhat, alpha_i, gamma_i, gamma)."""
    gamma = 4.3586652150845900e-01
    alpha = np.array([[0.0, 0.0, 0.0, 0.0],
                      [8.7173304301691801e-01, 0.0, 0.0, 0.0],
                      [8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0],
                      [0.0, 0.0, 1.0, 0.0]])
    Gam = np.array([[gamma, 0.0, 0.0, 0.0],
                    [-8.7173304301691801e-01, gamma, 0.0, 0.0],
                    [-9.0338057013044082e-01, 5.4180672388095326e-02, gamma, 0.0],
                    [2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01, gamma]])
    b = np.array([2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00, 4.3586652150845900e-01])
    bhat = np.array([3.7810903145819369e-01, -9.6042292212423178e-02, 5.0e-01, 2.1793326075422950e-01])
    Ginv = np.linalg.inv(Gam)
    a = alpha @ Ginv
    c = np.diag(np.full(4, 1.0 / gamma)) - Ginv
    np.fill_diagonal(c, 0.0)
    m = b @ Ginv
    mhat = bhat @ Ginv
    return (np.ascontiguousarray(a), np.ascontiguousarray(c), m, mhat, alpha.sum(axis=1), Gam.sum(axis=1),
            gamma, 1.0 / 3.0)


#: (a, c, m, mhat, alpha_i, gamma_i, gamma, error exponent) of ROS34PW2 in transformed variables.
ROS34PW2 = _ros34pw2()

# a rejected step refreshes a Jacobian not taken at its start point only from this many
# consecutive rejections on (measured, see the module docstring)
_REFRESH_AFTER = 2

# step-size proposal after an accepted step: also apply the predictive controller
_PREDICTIVE = True

# status codes of integrate()
OK, DIVERGED, STEP_UNDERFLOW = 0, 1, 2


# -- chain dynamics ---------------------------------------------------------------------
@_inline
def _monomials(x, fp, ip, w):
    """Monomials of the generators at c = x[:ND], their time derivatives along r = x[ND:2 ND].

    ``g = [cos b; sin b; q; 1]`` with ``b = L_ang c``; ``gd = dg/dt = [-sin b bd; cos b bd;
    dq; 0]`` with ``bd = L_ang r``; ``basis_j = prod_d g[picks[d, j]]`` and ``basisd_j`` its
    derivative by the product rule.
    """
    nd, na, nq, nb, deg = ip[ND], ip[NA], ip[NQ], ip[NB], ip[DEG]
    ol, oq, op = ip[F_LANG], ip[I_QGEN], ip[I_PICKS]
    og, ogd, ob, obd = ip[W_G], ip[W_GD], ip[W_BAS], ip[W_BASD]
    for a in range(na):
        s = 0.0
        sd = 0.0
        for k in range(nd):
            s += fp[ol + a * nd + k] * x[k]
            sd += fp[ol + a * nd + k] * x[nd + k]
        cs = math.cos(s)
        sn = math.sin(s)
        w[og + a] = cs
        w[og + na + a] = sn
        w[ogd + a] = -sn * sd
        w[ogd + na + a] = cs * sd
    for i in range(nq):
        w[og + 2 * na + i] = x[ip[oq + i]]
        w[ogd + 2 * na + i] = x[nd + ip[oq + i]]
    w[og + 2 * na + nq] = 1.0
    w[ogd + 2 * na + nq] = 0.0
    for j in range(nb):
        p = 1.0
        pd = 0.0
        for d in range(deg):
            k = ip[op + d * nb + j]
            gj = w[og + k]
            pd = pd * gj + p * w[ogd + k]
            p *= gj
        w[ob + j] = p
        w[obd + j] = pd


@_inline
def _cholesky_solve(w, oL, nd, b, ob):
    """Solve L L^T x = b[ob:ob + nd] in place, L the (nd, nd) factor at w[oL:] (row-major)."""
    for i in range(nd):
        s = b[ob + i]
        for k in range(i):
            s -= w[oL + i * nd + k] * b[ob + k]
        b[ob + i] = s / w[oL + i * nd + i]
    for i in range(nd - 1, -1, -1):
        s = b[ob + i]
        for k in range(i + 1, nd):
            s -= w[oL + k * nd + i] * b[ob + k]
        b[ob + i] = s / w[oL + i * nd + i]


@_inline
def _cholesky(w, oL, nd):
    """Cholesky factor of the symmetric matrix whose lower triangle is at w[oL:], in place."""
    for j in range(nd):
        s = w[oL + j * nd + j]
        for k in range(j):
            s -= w[oL + j * nd + k] * w[oL + j * nd + k]
        if not s > 0.0:
            return False
        w[oL + j * nd + j] = math.sqrt(s)
        for i in range(j + 1, nd):
            s = w[oL + i * nd + j]
            for k in range(j):
                s -= w[oL + i * nd + k] * w[oL + j * nd + k]
            w[oL + i * nd + j] = s / w[oL + j * nd + j]
    return True


@_inline
def _chain_accel(x, fp, ip, w, ot, friction, out, oo):
    """Accelerations of the chain at state x[:2 ND], torques w[ot:ot + NJ], into out[oo:oo + ND].

    One pass over the nonzeros of ``Cm`` (lower triangle, compressed by monomial) gives
    ``M``, ``dM/dt = Cm basisd`` and ``s_j = r^T (Cm)_j r`` (the quadratic form of each
    monomial's coefficient matrix); the Coriolis vector is then
    ``h = dM/dt r - 1/2 grad_c(r^T M r)`` with the gradient ``sum_j s_j grad basis_j``
    taken by reverse-mode differentiation through the monomials and generators. Leaves
    the Cholesky factor of M at ``w[ip[W_L]:]``; returns False when M is not numerically
    positive definite.
    """
    nd, nj, na, nq, nb, deg, n_low = ip[ND], ip[NJ], ip[NA], ip[NQ], ip[NB], ip[DEG], ip[NLOW]
    oli, olj, omp, omr, op, oq = ip[I_LOWI], ip[I_LOWJ], ip[I_MPTR], ip[I_MROW], ip[I_PICKS], ip[I_QGEN]
    omv, ol = ip[F_MVAL], ip[F_LANG]
    og, ob, obd, omd, owq, osq, ogg, oL = ip[W_G], ip[W_BAS], ip[W_BASD], ip[W_MD], ip[W_WQ], ip[W_SQ], ip[W_GG], \
        ip[W_L]
    _monomials(x, fp, ip, w)
    for q in range(n_low):
        i = ip[oli + q]
        j = ip[olj + q]
        w[owq + q] = x[nd + i] * x[nd + j] * (1.0 if i == j else 2.0)  # r^T E_ij r of the symmetric pair
        w[omd + q] = 0.0
        w[omd + n_low + q] = 0.0
    for col in range(nb):
        b = w[ob + col]
        bd = w[obd + col]
        s = 0.0
        for e in range(ip[omp + col], ip[omp + col + 1]):
            q = ip[omr + e]
            v = fp[omv + e]
            w[omd + q] += v * b
            w[omd + n_low + q] += v * bd
            s += v * w[owq + q]
        w[osq + col] = s
    # reverse mode: gg[m] = sum_j s_j d basis_j / d g_m
    for m in range(2 * na + nq + 1):
        w[ogg + m] = 0.0
    for j in range(nb):
        sj = w[osq + j]
        if sj == 0.0:
            continue
        for d in range(deg):
            p = sj
            for e2 in range(deg):
                if e2 != d:
                    p *= w[og + ip[op + e2 * nb + j]]
            w[ogg + ip[op + d * nb + j]] += p
    for i in range(nd):
        for j in range(nd):
            w[oL + i * nd + j] = 0.0
        out[oo + i] = 0.0
    for q in range(n_low):
        i = ip[oli + q]
        j = ip[olj + q]
        w[oL + i * nd + j] = w[omd + q]
        mdq = w[omd + n_low + q]
        out[oo + i] -= mdq * x[nd + j]          # -(dM/dt r), symmetric dM/dt from its lower triangle
        if i != j:
            out[oo + j] -= mdq * x[nd + i]
    # + 1/2 grad_c(r^T M r) through g = [cos b; sin b; q]
    for a in range(na):
        coef = 0.5 * (-w[og + na + a] * w[ogg + a] + w[og + a] * w[ogg + na + a])
        for k in range(nd):
            out[oo + k] += coef * fp[ol + a * nd + k]
    for i in range(nq):
        out[oo + ip[oq + i]] += 0.5 * w[ogg + 2 * na + i]
    for i in range(nj):
        out[oo + i] += w[ot + i]
    nm = nd - nj
    okq = ip[F_KQ]
    for i in range(nm):
        s = 0.0
        for k in range(nm):
            s += fp[okq + i * nm + k] * x[nj + k]
        out[oo + nj + i] -= s
    if friction:
        okt, ofc, odq, eps = ip[F_KT], ip[F_FC], ip[F_DQ], fp[ip[F_EPS]]
        for i in range(nj):
            out[oo + i] -= fp[okt + i] * x[nd + i] + fp[ofc + i] * math.tanh(x[nd + i] / eps)
        for i in range(nm):
            out[oo + nj + i] -= fp[odq + i] * x[nd + nj + i]
    ok = _cholesky(w, oL, nd)
    if ok:
        _cholesky_solve(w, oL, nd, out, oo)
    return ok


# -- closed loop ----------------------------------------------------------------------
@_inline
def _reference(t, fp, ip, w, derivative):
    """theta_d(t) into w[W_THD:] (and its derivative into w[W_DE:] if asked)."""
    nj, nref = ip[NJ], ip[NREF]
    oth, ode, oof, orj, oam, oom, oph = ip[W_THD], ip[W_DE], ip[F_ROFF], ip[I_RJ], ip[F_RAMP], ip[F_ROM], ip[F_RPH]
    for i in range(nj):
        w[oth + i] = fp[oof + i]
        w[ode + i] = 0.0
    for k in range(nref):
        arg = fp[oom + k] * t + fp[oph + k]
        ch = ip[orj + k]
        w[oth + ch] += fp[oam + k] * math.sin(arg)
        if derivative:
            w[ode + ch] += fp[oam + k] * fp[oom + k] * math.cos(arg)


@_inline
def _affine(fp, om, on, x, ox, nx, e, oe, ne, out, oo, n_out):
    """``out = M x + N e`` (M, N row-major at fp[om:], fp[on:]): the controller's equations."""
    for i in range(n_out):
        s = 0.0
        for k in range(nx):
            s += fp[om + i * nx + k] * x[ox + k]
        for k in range(ne):
            s += fp[on + i * ne + k] * e[oe + k]
        out[oo + i] = s


@_inline
def _record(X_out, tau_out, i_out, z, w, ot):
    """Write the robot state and the torque w[ot:] as output row ``i_out``."""
    for i in range(X_out.shape[1]):
        X_out[i_out, i] = z[i]
    for i in range(tau_out.shape[1]):
        tau_out[i_out, i] = w[ot + i]


@_inline
def _torque(t, z, fp, ip, w, continuous, derivative, oh):
    """w[W_TAU:] = Ck xk + Dk e for a continuous controller (e from z), else the torque held at w[oh:]."""
    nj, nd, nk = ip[NJ], ip[ND], ip[NK]
    otau = ip[W_TAU]
    if not continuous:
        for i in range(nj):
            w[otau + i] = w[oh + i]
        return
    _reference(t, fp, ip, w, derivative)
    oe, oth, on = ip[W_E], ip[W_THD], ip[W_NOISE]
    for i in range(nj):
        w[oe + i] = w[oth + i] - z[i] - w[on + i]
    _affine(fp, ip[F_CK], ip[F_DK], z, 2 * nd, nk, w, oe, nj, w, otau, nj)


@_rhs_kernel
def _rhs(t, z, fp, ip, w, friction, continuous, oh, out):
    """Closed-loop right-hand side F(t, z) into out; False if M lost definiteness.

    A discrete controller's torque is the one held at ``w[oh:]``; the Jacobian's forward
    differences also evaluate the robot at a fixed torque this way.
    """
    nd, nj, nk = ip[ND], ip[NJ], ip[NK]
    nr = 2 * nd
    _torque(t, z, fp, ip, w, continuous, False, oh)
    ok = _chain_accel(z, fp, ip, w, ip[W_TAU], friction, out, nd)
    for i in range(nd):
        out[i] = z[nd + i]
    if continuous:
        _affine(fp, ip[F_AK], ip[F_BK], z, nr, nk, w, ip[W_E], nj, out, nr, nk)
    return ok


@_inline
def _jacobian(t, z, f0, fp, ip, w, friction, continuous, J, ft, ju, zp, fv):
    """Closed-loop Jacobian J (robot block by forward differences) and dF/dt (exact)."""
    nd, nj = ip[ND], ip[NJ]
    nr = 2 * nd
    n = z.shape[0]
    nk = ip[NK] if continuous else 0
    oak, obk, ock, odk = ip[F_AK], ip[F_BK], ip[F_CK], ip[F_DK]
    oL, otau, ot0, ode = ip[W_L], ip[W_TAU], ip[W_TAU0], ip[W_DE]
    # base point: torque and Cholesky factor (for d acc / d tau = M^-1 [I; 0]), and the
    # reference's rate (for dF/dt)
    _rhs(t, z, fp, ip, w, friction, continuous, ip[W_TAUH], fv)
    _reference(t, fp, ip, w, True)
    for j in range(nj):
        for i in range(nd):
            fv[i] = 1.0 if i == j else 0.0
        _cholesky_solve(w, oL, nd, fv, 0)
        for i in range(nd):
            ju[i, j] = fv[i]
    for i in range(nj):
        w[ot0 + i] = w[otau + i]  # the base torque
    for i in range(n):
        for j in range(n):
            J[i, j] = 0.0
    for i in range(nd):
        J[i, nd + i] = 1.0
    for i in range(nk):
        for j in range(nk):
            J[nr + i, nr + j] = fp[oak + i * nk + j]
        for j in range(nj):
            J[nr + i, j] = -fp[obk + i * nj + j]
    for i in range(n):
        ft[i] = 0.0
    # d acc / d x at fixed torque: forward differences of the compiled chain
    sq = math.sqrt(2.220446049250313e-16)
    for i in range(n):
        zp[i] = z[i]
    for j in range(nr):
        h = sq * max(1.0, abs(z[j]))
        zp[j] = z[j] + h
        _rhs(t, zp, fp, ip, w, friction, False, ot0, fv)
        zp[j] = z[j]
        for i in range(nd):
            J[nd + i, j] = (fv[nd + i] - f0[nd + i]) / h
    # tau = Ck xk + Dk (theta_d - theta - n): d tau / d theta = -Dk
    for i in range(nd if continuous else 0):
        for j in range(nj):
            s = 0.0
            for k in range(nj):
                s += ju[i, k] * fp[odk + k * nj + j]
            J[nd + i, j] -= s
    # d tau / d xk = Ck, d tau / dt = Dk dtheta_d / dt
    for i in range(nd):
        for j in range(nk):
            s = 0.0
            for k in range(nj):
                s += ju[i, k] * fp[ock + k * nk + j]
            J[nd + i, nr + j] = s
    if continuous:
        for i in range(nd):
            s = 0.0
            for k in range(nj):
                sk = 0.0
                for m in range(nj):
                    sk += fp[odk + k * nj + m] * w[ode + m]
                s += ju[i, k] * sk
            ft[nd + i] = s
        for i in range(nk):
            s = 0.0
            for k in range(nj):
                s += fp[obk + i * nj + k] * w[ode + k]
            ft[nr + i] = s


# -- dense LU -------------------------------------------------------------------------
@_inline
def _lu(A, piv):
    """LU with partial pivoting in place; False if singular."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            lik = A[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= lik * A[k, j]
    return True


@_inline
def _lu_solve(A, piv, b):
    n = A.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * b[k]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= A[i, k] * b[k]
        b[i] = s / A[i, i]


@_inline
def _reduced_matrix(J, hg, nd, R):
    """``R = I / hg - J22 - hg J21`` over the rates and controller states.

    The first ``nd`` rows of J are exactly ``[0, I, 0]`` (dc/dt = r), so ``W = I / hg - J``
    is solved by eliminating the position block: with ``W u = b``,
    ``u_c = hg (b_c + u_r)`` and ``R u_y = b_y + hg J21 b_c`` (y: rates and controller
    states) -- an LU of order ``n - nd`` instead of ``n``.
    """
    m = R.shape[0]
    inv_hg = 1.0 / hg
    for i in range(m):
        for j in range(m):
            R[i, j] = -J[nd + i, nd + j]
        R[i, i] += inv_hg
        for j in range(nd):
            R[i, j] -= hg * J[nd + i, j]


@_inline
def _reduced_solve(R, piv, J, hg, nd, b, y):
    """Solve ``(I / hg - J) u = b`` in place in b, with R from :func:`_reduced_matrix`."""
    m = R.shape[0]
    for i in range(m):
        s = b[nd + i]
        for j in range(nd):
            s += hg * J[nd + i, j] * b[j]
        y[i] = s
    _lu_solve(R, piv, y)
    for i in range(nd):
        b[i] = hg * (b[i] + y[i])
    for i in range(m):
        b[nd + i] = y[i]


# -- the integration ------------------------------------------------------------------
@njit(cache=True, fastmath=_FAST, nogil=True)
def integrate(z0, xk0, tau_held0, bounds, seg_noise, seg_ctrl_sample, seg_out_end, t_grid, fp, ip, coef, friction,
              continuous, rtol, atol_z, max_state, max_step, h0, jac_age, X_out, tau_out, counts):
    """Integrate the closed loop over all segments ``[bounds[s], bounds[s + 1]]``.

    Parameters
    ----------
    z0 : (n,) float array
        Initial integrated state ([x; xk] continuous, x discrete); overwritten with the
        final one.
    xk0, tau_held0 : float arrays
        Discrete controller state and held torque (unused for a continuous controller);
        overwritten with the final ones.
    bounds : (S + 1,) float array
        Segment ends.
    seg_noise : (S, n_joints) float array
        Noise value on each segment.
    seg_ctrl_sample : (S,) bool array
        Whether a discrete controller samples at the segment start.
    seg_out_end : (S,) int array
        One past the last output index of each segment (output i belongs to the first
        segment with ``i < seg_out_end[s]``).
    t_grid : (N,) float array
        Output times.
    fp, ip : float and int64 arrays
        The chain, the reference and the controller, packed (see :data:`HEADER_SLOTS`).
    coef : tuple
        :data:`ROS34PW2`.
    rtol : float
        Relative tolerance.
    atol_z : (n,) float array
        Absolute tolerance of each component of ``z``.
    X_out, tau_out : (N, 2 ndof), (N, n_joints) float arrays
        Filled with the robot state and torque at the output times.
    counts : (6,) int64 array
        Incremented by [nfev, njev, nlu, steps, rejected, outputs written].

    Returns
    -------
    status : int
        OK, DIVERGED or STEP_UNDERFLOW.
    t_fail : float
        Time of the divergence or failure (t_final when OK).
    h : float
        The last proposed step size.
    """
    a_c, c_c, m_c, mh_c, al_c, ga_c, gamma, err_exp = coef
    n_st = a_c.shape[0]
    n = z0.shape[0]
    nd, nj, nk = ip[ND], ip[NJ], ip[NK]
    nr = 2 * nd
    otau, oh, on, oe, oth = ip[W_TAU], ip[W_TAUH], ip[W_NOISE], ip[W_E], ip[W_THD]
    w = np.zeros(ip[W_SIZE])
    J = np.empty((n, n))
    W = np.empty((n - nd, n - nd))
    piv = np.empty(n - nd, np.int64)
    ytmp = np.empty(n - nd)
    ft = np.empty(n)
    ju = np.empty((nd, nj))
    zp = np.empty(n)
    fv = np.empty(n)
    f0 = np.empty(n)
    fs = np.empty(n)
    zs = np.empty(n)
    z1 = np.empty(n)
    U = np.empty((n_st, n))
    z = z0.copy()
    xk = xk0.copy()
    xn = np.empty(nk)
    for i in range(nj):
        w[oh + i] = tau_held0[i]
    h = h0
    i_out = 0
    n_seg = bounds.shape[0] - 1
    status = OK
    t = bounds[0]
    for s in range(n_seg):
        a = bounds[s]
        b = bounds[s + 1]
        for i in range(nj):
            w[on + i] = seg_noise[s, i]
        if not continuous and seg_ctrl_sample[s]:
            # discrete controller sample: tau_k = Ck xk + Dk e_k, xk <- Ak xk + Bk e_k
            _reference(a, fp, ip, w, False)
            for i in range(nj):
                w[oe + i] = w[oth + i] - z[i] - w[on + i]
            _affine(fp, ip[F_CK], ip[F_DK], xk, 0, nk, w, oe, nj, w, oh, nj)
            _affine(fp, ip[F_AK], ip[F_BK], xk, 0, nk, w, oe, nj, xn, 0, nk)
            for i in range(nk):
                xk[i] = xn[i]
        t = a
        f_ok = _rhs(t, z, fp, ip, w, friction, continuous, oh, f0)
        counts[0] += 1
        # output at the segment start
        if i_out < seg_out_end[s] and abs(t_grid[i_out] - t) <= 1e-12 * max(1.0, t):
            _record(X_out, tau_out, i_out, z, w, otau)
            i_out += 1
        need_jac = True
        h_acc = 0.0
        err_acc = 0.0
        age = 0
        n_rej = 0
        reject_prev = False
        while t < b and status == OK:
            stop = b
            if i_out < seg_out_end[s] and t_grid[i_out] < b:
                stop = t_grid[i_out]
            hh = min(h, max_step)
            hit = False
            if t + hh >= stop - 1e-12 * max(1.0, stop):
                hh = stop - t
                hit = True
            elif t + 2.0 * hh > stop:  # avoid a sliver step before the stop: split evenly
                hh = 0.5 * (stop - t)
            if hh < 1e-14 * max(1.0, abs(t)) * 10.0 and not hit:
                status = STEP_UNDERFLOW
                break
            if need_jac:
                _jacobian(t, z, f0, fp, ip, w, friction, continuous, J, ft, ju, zp, fv)
                counts[0] += nr
                counts[1] += 1
                need_jac = False
                age = 0
            hg = hh * gamma
            _reduced_matrix(J, hg, nd, W)
            lu_ok = _lu(W, piv)
            counts[2] += 1
            good = lu_ok and f_ok
            if good:
                for st in range(n_st):
                    if st == 0:
                        for i in range(n):
                            fs[i] = f0[i]
                    else:
                        for i in range(n):
                            v = z[i]
                            for j in range(st):
                                v += a_c[st, j] * U[j, i]
                            zs[i] = v
                        if not _rhs(t + al_c[st] * hh, zs, fp, ip, w, friction, continuous, oh, fs):
                            good = False
                        counts[0] += 1
                    for i in range(n):
                        v = fs[i] + ga_c[st] * hh * ft[i]
                        for j in range(st):
                            v += c_c[st, j] / hh * U[j, i]
                        U[st, i] = v
                    _reduced_solve(W, piv, J, hg, nd, U[st], ytmp)
            err = 0.0
            if good:
                for i in range(n):
                    v = z[i]
                    d = 0.0
                    for j in range(n_st):
                        v += m_c[j] * U[j, i]
                        d += (m_c[j] - mh_c[j]) * U[j, i]
                    z1[i] = v
                    sc = atol_z[i] + rtol * max(abs(z[i]), abs(v))
                    err += (d / sc) ** 2
                err = math.sqrt(err / n)
            if not (good and err <= 1.0):
                # rejected: a smaller step
                counts[4] += 1
                if good and err == err:
                    fac = max(0.2, 0.9 * err ** (-err_exp))
                else:
                    fac = 0.25
                h = hh * fac
                # a W-method keeps its order with any W: a stale J is refreshed only from
                # the second rejection in a row on (the first is usually the nonlinearity)
                n_rej += 1
                if n_rej >= _REFRESH_AFTER and age > 0:
                    need_jac = True
                reject_prev = True
                if h < 1e-14 * max(1.0, abs(t)) * 10.0:
                    status = STEP_UNDERFLOW
                continue
            # accepted
            counts[3] += 1
            n_rej = 0
            t_new = stop if hit else t + hh
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** (-err_exp)))
            if _PREDICTIVE and err_acc > 0.0 and err > 0.0:
                # Gustafsson's predictive controller (as in Hairer's RODAS): the smaller of
                # the two proposals, from the last two accepted errors and step sizes
                fac_g = (hh / h_acc) * 0.9 * (err_acc / err ** 2) ** err_exp
                fac = min(fac, min(5.0, max(0.2, fac_g)))
            h_acc = hh
            err_acc = max(err, 1e-4)
            if reject_prev:
                fac = min(1.0, fac)
            reject_prev = False
            h_prop = hh * fac
            # a step shortened to hit a stop does not shrink the proposal
            h = max(h_prop, h) if hit else h_prop
            t = t_new
            big = 0.0
            finite = True
            for i in range(n):
                z[i] = z1[i]
                if not math.isfinite(z1[i]):
                    finite = False
                if i < nr and abs(z1[i]) > big:
                    big = abs(z1[i])
            if not finite or big > max_state:
                status = DIVERGED
                break
            f_ok = _rhs(t, z, fp, ip, w, friction, continuous, oh, f0)
            counts[0] += 1
            age += 1
            if age >= jac_age:
                need_jac = True
            if hit and i_out < seg_out_end[s] and abs(t_grid[i_out] - t) <= 1e-12 * max(1.0, t):
                _record(X_out, tau_out, i_out, z, w, otau)
                i_out += 1
        if status != OK:
            break
    counts[5] += i_out
    # the final state, for a caller that integrates the horizon in chunks (element by
    # element: a slice assignment compiles numba's shape-mismatch error path, ~10 % of
    # the whole compile time)
    for i in range(n):
        z0[i] = z[i]
    for i in range(xk.shape[0]):
        xk0[i] = xk[i]
    for i in range(nj):
        tau_held0[i] = w[oh + i]
    return status, t, h
