r"""Compiled (numba) closed-loop simulation: chain dynamics and a Rosenbrock-W integrator.

This module needs numba (a dependency of lmihinf); :mod:`lmihinf.sim._compiled_setup`
imports it only when the compiled path is chosen, so the package also works without numba
(``simulate`` then falls back to LSODA). Every kernel is ``@njit(cache=True,
fastmath=_FAST)``: the first call in a fresh environment compiles (``compile_cold`` of
``benchmarks/results/manipulator.json``), later processes load the compiled code from
numba's cache in the user cache directory (:mod:`lmihinf.sim._jit_cache`;
``compile_warm``); ``simulate`` reports this as ``stats["compile_time"]``, inside
``stats["wall_time"]``. The main job compiles in a background process while it designs
(:mod:`lmihinf.sim._warmup`). Where the compile time goes (numba's per-pass timers and a
profile of one cold compile, issue 17): about half in LLVM -- the optimization and machine
code of every kernel, and again of each caller's module, which links its callees'
code (``integrate``'s holds all of them) -- about a quarter in numba's inlining of the
``inline="always"`` kernels (a deep copy of the callee's IR at every call site), the rest
in numba's typing and lowering. Two changes cut the code numba and LLVM process: the
Jacobian calls one compiled copy of the chain (:func:`_accel`) instead of inlining it at
two call sites (its inlining and lowering passes took a third of the time before), and
the kernels only ``integrate`` calls get no Python or C entry point (``_internal``); on
the loaded shared machine, paired cold compiles put the gain at 0-20 %, inside the noise
(the current cold compile: ``benchmarks/results/sim_speed.json``, ``compile``; the
simulation's arithmetic is that of the regression cases to round-off). What did not pay:
``NUMBA_OPT`` 1 or 2 changed the cold compile by less than the machine's noise, and 0
makes the kernels uncacheable (numba: "dynamic globals") and the simulation 15 times
slower (numba's cache index does not include the optimization level: a cache filled at
one level is loaded at any); calling the small kernels (monomials, Cholesky, reference,
torque) instead of inlining them saved little and slowed the right-hand side. The
kernels the right-hand side evaluates per call (monomials, Cholesky, reference, torque,
the chain itself) are inlined into it: a call between numba functions passes every
array as a struct with reference counting, and inlining took the closed-loop
right-hand side from 2.03 to 1.55 us (same process, alternating runs); inlining the
right-hand side and the linear solves too gained another 7 % but cost 10 s more compile
time.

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
compiled chain (``2 ndof`` evaluations). It is recomputed at every segment start (the
right-hand side jumps there), after ``jac_age`` accepted steps and from the second
consecutive rejection of a step on. Because ``dc/dt = r`` exactly, the position block of
``W`` is eliminated and only a system of order ``n - ndof`` (13 for the default loop
instead of 20) is LU-factored, at every step.

The error norm is that of ``scipy.integrate.solve_ivp``, so rtol and atol mean the same
as for "LSODA": the RMS over all components of ``err / (atol + rtol max(|z0|, |z1|))``.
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

# LLVM may contract to FMAs and reassociate (measured 8 % less wall time on the default
# job); not "nnan"/"ninf": the divergence test needs math.isfinite to see NaN and inf
_FAST = {"contract", "reassoc", "nsz", "arcp"}

__all__ = ["chain_accel", "make_work", "integrate", "ROS34PW2"]

# the kernels only integrate() calls: without the Python and C entry points numba would
# otherwise generate, optimize and compile for each of them (unboxing every argument
# array: ~20 % of their optimized LLVM code, measured by inspect_llvm)
_internal = njit(cache=True, fastmath=_FAST, no_cpython_wrapper=True, no_cfunc_wrapper=True)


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
@njit(cache=True, fastmath=_FAST, inline="always")
def _monomials(c, r, chain, work):
    """Monomials of the generators at c, their time derivatives along r, and the generators.

    ``g = [cos b; sin b; q; 1]`` with ``b = L_ang c``; ``gd = dg/dt = [-sin b bd; cos b bd;
    dq; 0]`` with ``bd = L_ang r``; ``basis_j = prod_d g[picks[d, j]]`` and ``basisd_j`` its
    derivative by the product rule.
    """
    lang, qgen, picks = chain[0], chain[1], chain[2]
    g, gd, basis, basisd = work[0], work[1], work[2], work[3]
    na = lang.shape[0]
    nd = c.shape[0]
    for a in range(na):
        s = 0.0
        sd = 0.0
        for k in range(nd):
            s += lang[a, k] * c[k]
            sd += lang[a, k] * r[k]
        cs = math.cos(s)
        sn = math.sin(s)
        g[a] = cs
        g[na + a] = sn
        gd[a] = -sn * sd
        gd[na + a] = cs * sd
    for i in range(qgen.shape[0]):
        g[2 * na + i] = c[qgen[i]]
        gd[2 * na + i] = r[qgen[i]]
    g[g.shape[0] - 1] = 1.0
    gd[g.shape[0] - 1] = 0.0
    deg = picks.shape[0]
    for j in range(picks.shape[1]):
        p = 1.0
        pd = 0.0
        for d in range(deg):
            gj = g[picks[d, j]]
            pd = pd * gj + p * gd[picks[d, j]]
            p *= gj
        basis[j] = p
        basisd[j] = pd


@njit(cache=True, fastmath=_FAST, inline="always")
def _cholesky_solve(L, b):
    """Solve L L^T x = b in place (b overwritten by x)."""
    n = L.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * b[k]
        b[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= L[k, i] * b[k]
        b[i] = s / L[i, i]


@njit(cache=True, fastmath=_FAST, inline="always")
def _cholesky(L):
    """Cholesky factor of the symmetric matrix whose lower triangle is in L, in place."""
    nd = L.shape[0]
    for j in range(nd):
        s = L[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, nd):
            s = L[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    return True


@njit(cache=True, fastmath=_FAST, inline="always")
def chain_accel(x, tau, friction, chain, work, acc, L):
    """Accelerations ``acc`` of the chain at state x and torques tau; L: Cholesky of M.

    One pass over the nonzeros of ``Cm`` (lower triangle, compressed by monomial) gives
    ``M``, ``dM/dt = Cm basisd`` and ``s_j = r^T (Cm)_j r`` (the quadratic form of each
    monomial's coefficient matrix); the Coriolis vector is then
    ``h = dM/dt r - 1/2 grad_c(r^T M r)`` with the gradient ``sum_j s_j grad basis_j``
    taken by reverse-mode differentiation through the monomials and generators. Returns
    False when M is not numerically positive definite.
    """
    lang, qgen, picks = chain[0], chain[1], chain[2]
    m_ptr, m_row, m_val, low_i, low_j = chain[3], chain[4], chain[5], chain[6], chain[7]
    Kq, Kt, Fc, Dq, eps = chain[8], chain[9], chain[10], chain[11], chain[12]
    g, basis, basisd, md, w, sq, gg = work[0], work[2], work[3], work[4], work[5], work[6], work[7]
    nd = L.shape[0]
    nj = tau.shape[0]
    c = x[:nd]
    r = x[nd:]
    _monomials(c, r, chain, work)
    n_low = low_i.shape[0]
    for q in range(n_low):
        i = low_i[q]
        j = low_j[q]
        w[q] = r[i] * r[j] * (1.0 if i == j else 2.0)  # r^T E_ij r of the symmetric pair
        md[q] = 0.0
        md[n_low + q] = 0.0
    for col in range(m_ptr.shape[0] - 1):
        b = basis[col]
        bd = basisd[col]
        s = 0.0
        for e in range(m_ptr[col], m_ptr[col + 1]):
            q = m_row[e]
            v = m_val[e]
            md[q] += v * b
            md[n_low + q] += v * bd
            s += v * w[q]
        sq[col] = s
    # reverse mode: gg[m] = sum_j s_j d basis_j / d g_m
    for m in range(gg.shape[0]):
        gg[m] = 0.0
    deg = picks.shape[0]
    for j in range(picks.shape[1]):
        sj = sq[j]
        if sj == 0.0:
            continue
        for d in range(deg):
            p = sj
            for e2 in range(deg):
                if e2 != d:
                    p *= g[picks[e2, j]]
            gg[picks[d, j]] += p
    for i in range(nd):
        for j in range(nd):
            L[i, j] = 0.0
        acc[i] = 0.0
    for q in range(n_low):
        i = low_i[q]
        j = low_j[q]
        L[i, j] = md[q]
        mdq = md[n_low + q]
        acc[i] -= mdq * r[j]          # -(dM/dt r), symmetric dM/dt from its lower triangle
        if i != j:
            acc[j] -= mdq * r[i]
    # + 1/2 grad_c(r^T M r) through g = [cos b; sin b; q]
    na = lang.shape[0]
    for a in range(na):
        coef = 0.5 * (-g[na + a] * gg[a] + g[a] * gg[na + a])
        for k in range(nd):
            acc[k] += coef * lang[a, k]
    for i in range(qgen.shape[0]):
        acc[qgen[i]] += 0.5 * gg[2 * na + i]
    for i in range(nj):
        acc[i] += tau[i]
    nm = nd - nj
    for i in range(nm):
        s = 0.0
        for k in range(nm):
            s += Kq[i, k] * c[nj + k]
        acc[nj + i] -= s
    if friction:
        for i in range(nj):
            acc[i] -= Kt[i] * r[i] + Fc[i] * math.tanh(r[i] / eps)
        for i in range(nm):
            acc[nj + i] -= Dq[i] * r[nj + i]
    ok = _cholesky(L)
    if ok:
        _cholesky_solve(L, acc)
    return ok


def _make_work(chain):
    """Scratch arrays of chain_accel: g, gd, basis, basisd, [M; dM/dt] lower, w, s, gg."""
    nb = chain[2].shape[1]
    ng = chain[0].shape[0] * 2 + chain[1].shape[0] + 1
    n_low = chain[6].shape[0]
    return (np.empty(ng), np.empty(ng), np.empty(nb), np.empty(nb), np.empty(2 * n_low), np.empty(n_low),
            np.empty(nb), np.empty(ng))


make_work = njit(cache=True, fastmath=_FAST)(_make_work)


# -- closed loop ----------------------------------------------------------------------
@njit(cache=True, fastmath=_FAST, inline="always")
def _reference(t, ref, out, dout, derivative):
    """theta_d(t) (and its derivative if asked) from (offset, joint, amplitude, omega, phase)."""
    off, ch, amp, om, ph = ref
    for i in range(off.shape[0]):
        out[i] = off[i]
        dout[i] = 0.0
    for k in range(amp.shape[0]):
        arg = om[k] * t + ph[k]
        out[ch[k]] += amp[k] * math.sin(arg)
        if derivative:
            dout[ch[k]] += amp[k] * om[k] * math.cos(arg)


@njit(cache=True, fastmath=_FAST, inline="always")
def _affine(M, x, N, e, out):
    """``out = M x + N e``: the controller's output and state equations."""
    for i in range(out.shape[0]):
        s = 0.0
        for k in range(x.shape[0]):
            s += M[i, k] * x[k]
        for k in range(e.shape[0]):
            s += N[i, k] * e[k]
        out[i] = s


@njit(cache=True, fastmath=_FAST, inline="always")
def _record(X_out, tau_out, i_out, z, tau):
    """Write the robot state and the torque as output row ``i_out``."""
    for i in range(X_out.shape[1]):
        X_out[i_out, i] = z[i]
    for i in range(tau.shape[0]):
        tau_out[i_out, i] = tau[i]


@njit(cache=True, fastmath=_FAST, inline="always")
def _torque(t, z, nr, ctrl, continuous, noise_now, tau_held, ref, cl_work, tau, derivative=False):
    """tau = Ck xk + Dk e for a continuous controller (e from z), the held torque otherwise."""
    Ak, Bk, Ck, Dk = ctrl
    e, de, th_d = cl_work
    nj = tau.shape[0]
    if not continuous:
        for i in range(nj):
            tau[i] = tau_held[i]
        return
    _reference(t, ref, th_d, de, derivative)
    for i in range(nj):
        e[i] = th_d[i] - z[i] - noise_now[i]
    _affine(Ck, z[nr:], Dk, e, tau)


@_internal
def _rhs(t, z, friction, chain, ctrl, continuous, noise_now, tau_held, ref, work, cl_work, tau, acc, L, out):
    """Closed-loop right-hand side F(t, z) into out; False if M lost definiteness."""
    Ak, Bk, Ck, Dk = ctrl
    e = cl_work[0]
    nd = L.shape[0]
    nr = 2 * nd
    _torque(t, z, nr, ctrl, continuous, noise_now, tau_held, ref, cl_work, tau)
    ok = chain_accel(z[:nr], tau, friction, chain, work, acc, L)
    for i in range(nd):
        out[i] = z[nd + i]
        out[nd + i] = acc[i]
    if continuous:
        _affine(Ak, z[nr:], Bk, e, out[nr:])
    return ok


@_internal
def _accel(x, tau, friction, chain, work, acc, L):
    """:func:`chain_accel` as a called (not inlined) kernel, for the Jacobian's evaluations.

    ``_jacobian`` evaluates the chain ``2 ndof + 1`` times per Jacobian, a small share of
    the run, so it calls this one compiled copy instead of inlining the largest kernel
    at its two call sites: each inlined copy is copied, typed, lowered and optimized
    again (see the module docstring).
    """
    return chain_accel(x, tau, friction, chain, work, acc, L)


@_internal
def _jacobian(t, z, f0, friction, chain, ctrl, continuous, noise_now, tau_held, ref, work, cl_work, tau, acc, L,
              J, ft, ju, zp, fp):
    """Closed-loop Jacobian J (robot block by forward differences) and dF/dt (exact)."""
    Ak, Bk, Ck, Dk = ctrl
    de = cl_work[1]
    nd = L.shape[0]
    nr = 2 * nd
    nj = tau.shape[0]
    n = z.shape[0]
    nk = Ak.shape[0] if continuous else 0
    # base point: torque and Cholesky factor (for d acc / d tau = M^-1 [I; 0])
    _torque(t, z, nr, ctrl, continuous, noise_now, tau_held, ref, cl_work, tau, True)
    _accel(z[:nr], tau, friction, chain, work, acc, L)
    for j in range(nj):
        for i in range(nd):
            fp[i] = 1.0 if i == j else 0.0
        _cholesky_solve(L, fp)
        for i in range(nd):
            ju[i, j] = fp[i]
    for i in range(nj):
        cl_work[2][i] = tau[i]  # the base torque (cl_work[2] is free after _torque)
    tau0 = cl_work[2]
    for i in range(n):
        for j in range(n):
            J[i, j] = 0.0
    for i in range(nd):
        J[i, nd + i] = 1.0
    for i in range(nk):
        for j in range(nk):
            J[nr + i, nr + j] = Ak[i, j]
        for j in range(nj):
            J[nr + i, j] = -Bk[i, j]
    for i in range(n):
        ft[i] = 0.0
    # d acc / d x at fixed torque: forward differences of the compiled chain
    sq = math.sqrt(2.220446049250313e-16)
    for i in range(nr):
        zp[i] = z[i]
    for j in range(nr):
        h = sq * max(1.0, abs(z[j]))
        zp[j] = z[j] + h
        _accel(zp[:nr], tau0, friction, chain, work, fp, L)
        zp[j] = z[j]
        for i in range(nd):
            J[nd + i, j] = (fp[i] - f0[nd + i]) / h
    # tau = Ck xk + Dk (theta_d - theta - n): d tau / d theta = -Dk
    for i in range(nd if continuous else 0):
        for j in range(nj):
            s = 0.0
            for k in range(nj):
                s += ju[i, k] * Dk[k, j]
            J[nd + i, j] -= s
    # d tau / d xk = Ck, d tau / dt = Dk dtheta_d / dt
    for i in range(nd):
        for j in range(nk):
            s = 0.0
            for k in range(nj):
                s += ju[i, k] * Ck[k, j]
            J[nd + i, nr + j] = s
    if continuous:
        for i in range(nd):
            s = 0.0
            for k in range(nj):
                sk = 0.0
                for m in range(nj):
                    sk += Dk[k, m] * de[m]
                s += ju[i, k] * sk
            ft[nd + i] = s
        for i in range(nk):
            s = 0.0
            for k in range(nj):
                s += Bk[i, k] * de[k]
            ft[nr + i] = s


# -- dense LU -------------------------------------------------------------------------
@_internal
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


@_internal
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


@_internal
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


@_internal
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
@njit(cache=True, fastmath=_FAST)
def integrate(z0, xk0, tau_held0, bounds, seg_noise, seg_ctrl_sample, seg_out_end, t_grid, friction, chain, ctrl,
              continuous, ref, coef, rtol, atol, max_state, max_step, h0, jac_age, X_out, tau_out, counts):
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
    Ak, Bk, Ck, Dk = ctrl
    n = z0.shape[0]
    nj = seg_noise.shape[1]
    nr = X_out.shape[1]
    nd = nr // 2
    work = make_work(chain)
    cl_work = (np.empty(nj), np.empty(nj), np.empty(nj))
    tau = np.empty(nj)
    acc = np.empty(nd)
    L = np.empty((nd, nd))
    J = np.empty((n, n))
    W = np.empty((n - nd, n - nd))
    piv = np.empty(n - nd, np.int64)
    ytmp = np.empty(n - nd)
    ft = np.empty(n)
    ju = np.empty((nd, nj))
    zp = np.empty(n)
    fp = np.empty(nd)
    f0 = np.empty(n)
    fs = np.empty(n)
    zs = np.empty(n)
    z1 = np.empty(n)
    U = np.empty((n_st, n))
    z = z0.copy()
    xk = xk0.copy()
    tau_held = tau_held0.copy()
    e = np.empty(nj)
    th_d = np.empty(nj)
    de = np.empty(nj)
    h = h0
    i_out = 0
    n_seg = bounds.shape[0] - 1
    status = OK
    t = bounds[0]
    for s in range(n_seg):
        a = bounds[s]
        b = bounds[s + 1]
        noise_now = seg_noise[s]
        if not continuous and seg_ctrl_sample[s]:
            # discrete controller sample: tau_k = Ck xk + Dk e_k, xk <- Ak xk + Bk e_k
            _reference(a, ref, th_d, de, False)
            for i in range(nj):
                e[i] = th_d[i] - z[i] - noise_now[i]
            xn = np.empty(Ak.shape[0])
            _affine(Ck, xk, Dk, e, tau_held)
            _affine(Ak, xk, Bk, e, xn)
            xk[:] = xn
        t = a
        f_ok = _rhs(t, z, friction, chain, ctrl, continuous, noise_now, tau_held, ref, work, cl_work, tau, acc, L, f0)
        counts[0] += 1
        # output at the segment start
        if i_out < seg_out_end[s] and abs(t_grid[i_out] - t) <= 1e-12 * max(1.0, t):
            _record(X_out, tau_out, i_out, z, tau)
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
                _jacobian(t, z, f0, friction, chain, ctrl, continuous, noise_now, tau_held, ref, work, cl_work, tau,
                          acc, L, J, ft, ju, zp, fp)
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
                        if not _rhs(t + al_c[st] * hh, zs, friction, chain, ctrl, continuous, noise_now, tau_held,
                                    ref, work, cl_work, tau, acc, L, fs):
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
                    sc = atol + rtol * max(abs(z[i]), abs(v))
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
            f_ok = _rhs(t, z, friction, chain, ctrl, continuous, noise_now, tau_held, ref, work, cl_work, tau, acc, L,
                        f0)
            counts[0] += 1
            age += 1
            if age >= jac_age:
                need_jac = True
            if hit and i_out < seg_out_end[s] and abs(t_grid[i_out] - t) <= 1e-12 * max(1.0, t):
                _record(X_out, tau_out, i_out, z, tau)
                i_out += 1
        if status != OK:
            break
    counts[5] += i_out
    # the final state, for a caller that integrates the horizon in chunks
    z0[:] = z
    xk0[:] = xk
    tau_held0[:] = tau_held
    return status, t, h
