"""Adaptive exponential Rosenbrock integrator (exprb32) for stiff, mildly nonlinear ODEs.

Used by :func:`lmihinf.sim.simulate` on each segment between noise samples, where the
right-hand side is smooth.

Notes
-----
For ``z' = F(t, z)`` one step from ``(t_n, z_n)`` of size ``h`` linearizes at the step's
start, ``J = dF/dz(t_n, z_n)``, ``v = dF/dt(t_n, z_n)``, writes
``F(t, z) = J z + v t + g(t, z)`` and integrates the linear part exactly (the
exponential Rosenbrock method ``exprb32`` of Hochbruck, Ostermann and Schweitzer 2009,
order 3 with an embedded order-2 solution; Hochbruck and Ostermann 2010, Sect. 2.4)::

    U   = z_n + h phi_1(hJ) F(t_n, z_n) + h^2 phi_2(hJ) v          (exponential Rosenbrock-Euler, order 2)
    D   = F(t_n + h, U) - F(t_n, z_n) - J (U - z_n) - h v          (= g(t_n + h, U) - g(t_n, z_n))
    z_{n+1} = U + 2 h phi_3(hJ) D                                  (order 3)

with ``phi_0(x) = e^x``, ``phi_{k+1}(x) = (phi_k(x) - 1/k!) / x``. The difference of the
two solutions, ``2 h phi_3(hJ) D``, is the local error estimate: a step is accepted when
its RMS norm scaled by ``atol + rtol max(|z_n|, |z_{n+1}|)`` is at most 1, and the next
step size is ``h * clip(0.9 err^(-1/3), 0.2, 5)`` (``err`` of order ``h^3``; after a
rejection the step does not grow).

Each ``phi``-combination is one matrix exponential of an augmented matrix (Al-Mohy and
Higham 2011, Thm. 2.1; Saad 1992): with ``W = [w_p, ..., w_1]`` and ``S_p`` the
``p x p`` upper shift matrix,

    expm([[hJ, W], [0, S_p]])[:n, -1] = sum_{k=1..p} phi_k(hJ) w_k

so a step costs two exponentials of size ``n + 2`` and ``n + 3``, one Jacobian and two
right-hand-side evaluations. The stiff linear dynamics (fast controller poles, lightly
damped flexible modes) are propagated exactly, so the step size is set by how fast the
linearization changes (friction around zero velocity, configuration-dependent inertia),
not by the fastest eigenvalue.

References
----------
M. Hochbruck, A. Ostermann, J. Schweitzer, "Exponential Rosenbrock-type methods", SIAM
J. Numer. Anal. 47(1):786-803, 2009, doi:10.1137/080717717.

M. Hochbruck, A. Ostermann, "Exponential integrators", Acta Numerica 19:209-286, 2010,
doi:10.1017/S0962492910000048.

A. H. Al-Mohy, N. J. Higham, "Computing the action of the matrix exponential, with an
application to exponential integrators", SIAM J. Sci. Comput. 33(2):488-511, 2011,
doi:10.1137/100788860.

Y. Saad, "Analysis of some Krylov subspace approximations to the matrix exponential
operator", SIAM J. Numer. Anal. 29(1):209-228, 1992, doi:10.1137/0729014.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

__all__ = ["phi_combination", "exprb32", "ExprbSolution"]

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 5.0


def phi_combination(hJ, W):
    """``sum_k phi_k(hJ) W[:, k-1]`` by one matrix exponential of an augmented matrix.

    Parameters
    ----------
    hJ : (n, n) ndarray
        The step size times the Jacobian.
    W : (n, p) ndarray
        Column ``k - 1`` multiplies ``phi_k(hJ)``, ``k = 1..p``.

    Returns
    -------
    (n,) ndarray
    """
    n, p = W.shape
    A = np.zeros((n + p, n + p))
    A[:n, :n] = hJ
    A[:n, n:] = W[:, ::-1]
    A[np.arange(n, n + p - 1), np.arange(n + 1, n + p)] = 1.0
    return expm(A)[:n, -1]


@dataclass
class ExprbSolution:
    """Result of :func:`exprb32` on one interval.

    Attributes
    ----------
    y : (n, m) ndarray
        States at the first ``m`` requested times (``m`` is less than requested when the
        integration stopped early).
    status : int
        0: reached the end; -1: step size underflow (non-finite or too large error).
    message : str
    h_next : float
        Step size proposed for a continuation.
    nfev, njev, nexpm, steps, rejected : int
        Right-hand-side and Jacobian evaluations, matrix exponentials, accepted and
        rejected steps.
    """

    y: np.ndarray
    status: int
    message: str
    h_next: float
    nfev: int = 0
    njev: int = 0
    nexpm: int = 0
    steps: int = 0
    rejected: int = 0


def exprb32(fun, jac, t_span, z0, t_eval, *, rtol, atol, h0, h_max=np.inf):
    """Integrate ``z' = fun(t, z)`` over ``t_span`` by the adaptive exprb32 scheme.

    Parameters
    ----------
    fun : callable
        ``fun(t, z) -> (n,)``, smooth on the interval.
    jac : callable
        ``jac(t, z) -> (J, v)``: ``dfun/dz`` (n, n) and ``dfun/dt`` (n,) at ``(t, z)``.
    t_span : (float, float)
        ``(a, b)``, ``a < b``.
    z0 : (n,) ndarray
        State at ``a``.
    t_eval : (m,) ndarray
        Increasing output times in ``[a, b]``; the steps end exactly on them (no
        interpolation).
    rtol, atol : float
        Local error tolerances (see the module Notes).
    h0 : float
        First trial step size.
    h_max : float
        Largest step size.

    Returns
    -------
    ExprbSolution
    """
    a, b = float(t_span[0]), float(t_span[1])
    z = np.array(z0, float)
    n = z.size
    ys = np.empty((n, len(t_eval)))
    sol = ExprbSolution(y=ys, status=0, message="reached the end of the interval", h_next=h0)
    h = min(max(h0, 0.0), h_max, b - a)
    h_min = 1e-12 * max(1.0, abs(b))
    t = a
    k = 0
    while k < len(t_eval) and t_eval[k] <= t:
        ys[:, k] = z
        k += 1
    W1 = np.zeros((n, 2))
    W3 = np.zeros((n, 3))
    while t < b:
        f0 = fun(t, z)
        J, v = jac(t, z)
        sol.nfev += 1
        sol.njev += 1
        rejected = False
        while True:
            t_stop = t_eval[k] if k < len(t_eval) else b
            t_new = t + h
            last = t_new >= t_stop - 1e-12 * max(1.0, abs(t_stop))  # snap onto the output time
            if last:
                t_new = t_stop
            h_try = t_new - t
            hJ = h_try * J
            W1[:, 0] = h_try * f0
            W1[:, 1] = h_try * h_try * v
            U = z + phi_combination(hJ, W1)
            D = fun(t_new, U) - f0 - J @ (U - z) - h_try * v
            W3[:, 2] = 2.0 * h_try * D
            E = phi_combination(hJ, W3)
            sol.nfev += 1
            sol.nexpm += 2
            z_new = U + E
            scale = atol + rtol * np.maximum(np.abs(z), np.abs(z_new))
            err = np.sqrt(np.mean((E / scale) ** 2))
            if np.isfinite(err) and err <= 1.0:
                factor = _MAX_FACTOR if err == 0 else min(_MAX_FACTOR, _SAFETY * err ** (-1 / 3))
                if not last or h_try >= h:  # a step cut short by an output time keeps h
                    h = min(h_max, h_try * (min(1.0, factor) if rejected else factor))
                break
            sol.rejected += 1
            rejected = True
            h = h_try * (max(_MIN_FACTOR, _SAFETY * err ** (-1 / 3)) if np.isfinite(err) else _MIN_FACTOR)
            if h < h_min:
                sol.status, sol.message = -1, f"step size underflow at t = {t:g} (error norm {err:.3g})"
                sol.y, sol.h_next = ys[:, :k], h
                return sol
        sol.steps += 1
        t, z = t_new, z_new
        if last and k < len(t_eval):
            ys[:, k] = z
            k += 1
    sol.y, sol.h_next = ys[:, :k], h
    return sol
