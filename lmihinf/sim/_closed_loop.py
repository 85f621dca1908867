"""Nonlinear closed-loop simulation of the manipulator with a linear H-infinity controller.

The loop is the paper's Fig. 2 with the controller convention of :mod:`lmihinf.plant`
(``u = +K y``)::

    y   = theta_d(t) - theta(t) - n(t)            (tracking error the controller sees)
    tau = Ck xk + Dk y,   dxk/dt = Ak xk + Bk y   (continuous controller), or
    tau_k = Ck xk + Dk y_k, xk <- Ak xk + Bk y_k  (discrete controller, tau held on [t_k, t_k + Ts))
    robot: d/dt [theta; q; dtheta; dq] = forward_dynamics(x, tau)   (nonlinear, with friction)

The measurement noise is piecewise constant (a zero-order-held Gaussian sequence) and a
discrete controller's torque is piecewise constant too, so the right-hand side jumps at
the noise and controller sample instants. The integration is therefore done segment by
segment between those instants, each segment by an implicit-capable, error-controlled
method restarted at the segment start: the closed loop is stiff (beam modes up to about
1300 rad/s, controller poles up to ~1e5 rad/s, the steep smoothed Coulomb friction around
zero velocity), and a smooth right-hand side inside each segment keeps the step-size
control honest. The cost is set by the physics, not by the tolerances (relaxing rtol
from 1e-5 to 1e-3 saved < 30 % for LSODA): the noise steps excite lightly damped
closed-loop beam modes and the micro joints oscillate at ~90 rad/s, reversing about 100
times per second -- about 1e4 accepted steps per simulated second in the default job
whatever the method.

Methods (``method=``):

``"compiled"`` -- :mod:`lmihinf.sim._compiled`: the chain dynamics, the closed loop and a
Rosenbrock-W integrator (ROS34PW2, order 3, L-stable, Jacobian by forward differences of
the compiled dynamics, reused over 30 steps) in numba, the segments in at most 100
compiled calls (the progress display reports in between).
The per-step cost of Python (~50 us per right-hand side all-in, of which the chain's
``forward_dynamics`` 26 us) is what made the simulation slow, not the step count: the
compiled right-hand side costs ~1.5 us. Measured on the default job (4 modes, default
controller, noise seed 0; ``benchmarks/sim_speed.py``, the methods in one run on the
shared 2-core machine, ``benchmarks/results/sim_speed.json``): at rtol 1e-5, atol 1e-7,
100 s simulated in 12.1 s of integration plus 0.28 s loading numba's cache (about 20 s of
JIT compilation the first time) against 1.08 s per simulated second for LSODA (8.8x);
1.02e6 accepted steps, 4.8e6 right-hand sides; at the main job's rtol 3e-5, atol 3e-7
(:data:`lmihinf.job.SIM_RTOL`), 8.2 s and 7.5e5 steps. On the first 5 s
its error against a rtol-1e-10 LSODA solution is 8.3e-6 rad (theta) and 5.8e-7 (q) at
rtol 1e-5 (LSODA's at the same tolerances 6.6e-6 and 4.6e-7), 2.4e-5 and 1.8e-6 at 3e-5.
It needs numba (the
``sim`` extra) and a robot that exposes its chain arrays (``robot.dynamics_data()``, as
:class:`lmihinf.models.SerialChain`), and runs only references it represents exactly:
:class:`SinusoidalReference` and :func:`paper_reference`.

``"auto"`` (default) -- "compiled" when those conditions hold, else "LSODA"
(``stats["fallback_reason"]`` says why); an arbitrary reference callable is never
approximated.

``"LSODA"`` -- ``solve_ivp(method="LSODA")`` (ODEPACK: non-stiff Adams / stiff BDF,
switched automatically; Petzold 1983) per segment, any robot and reference: on 5 s of
this loop (4 modes) it needed 34 500 right-hand-side evaluations against 39 000 for
"BDF" and 79 000 for "Radau" (IIA), with trajectories equal to 1e-6 rad.

The Jacobian given to a ``solve_ivp`` method only steers its Newton iteration (the accuracy
is set by the error control): by default the "mechanical" one, exact in the linear
controller, the stiffness, the input matrix and the friction slopes, with the mass matrix
frozen at the current configuration -- one mass-matrix evaluation instead of ``2 ndof + 3``
right-hand-side evaluations for finite differences (which remain available).

``"exprb32"`` integrates each segment by the adaptive exponential Rosenbrock scheme
of :mod:`lmihinf.sim._exponential` (Hochbruck, Ostermann and Schweitzer 2009): the loop is
linearized at every step with the exact Jacobian and its linear part -- the fast controller
poles and the beam modes -- propagated by matrix exponentials, so stiffness costs nothing.
On this loop the step size is not set by the stiffness but by the nonlinearity (measured,
4 modes, rtol 1e-5, atol 1e-7): about 5000 steps per simulated second, two thirds of them
with a micro joint inside the ``|dtheta| < 5 eps`` band of the smoothed Coulomb law, the
rest resolving the quadratic velocity terms of the ~800 rad/s micro-joint oscillation; at
~0.35 ms per step (one exact Jacobian, two exponentials of order ~n, two right-hand sides)
that is 2.5x LSODA's wall time at 8x smaller error against a rtol-1e-10 reference.

References
----------
M. Hochbruck, A. Ostermann, J. Schweitzer, "Exponential Rosenbrock-type methods", SIAM
J. Numer. Anal. 47(1):786-803, 2009, doi:10.1137/080717717.

J. Rang, L. Angermann, "New Rosenbrock W-methods of order 3 for partial differential
algebraic equations of index 1", BIT Numer. Math. 45:761-787, 2005,
doi:10.1007/s10543-005-0035-y.

L. Petzold, "Automatic selection of methods for solving stiff and nonstiff systems of
ordinary differential equations", SIAM J. Sci. Stat. Comput. 4(1):136-148, 1983,
doi:10.1137/0904010.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .._errors import LmihinfError
from . import _compiled_setup
from ._exponential import exprb32
from ._progress import Progress
from ._scenario import paper_initial_state, paper_reference

__all__ = ["simulate", "SimulationResult", "SimulationError"]

_MAX_SEGMENT = 0.1
_FIRST_STEP = 1e-3    # first trial step of "exprb32" (s); later segments start from the last proposal
_EXPRB_MAX_STEP = 1e-3  # see simulate's max_step
_JAC_AGE = 30  # "compiled": accepted steps between Jacobians (measured, see _compiled)
_SOLVE_IVP = ("LSODA", "BDF", "Radau", "RK45", "RK23", "DOP853")
_METHODS = ("auto", "compiled", "exprb32") + _SOLVE_IVP


class SimulationError(LmihinfError, RuntimeError):
    """The integrator failed (step size underflow, non-finite state) or the input is bad."""


@dataclass(frozen=True)
class SimulationResult:
    """Closed-loop trajectories on a uniform output grid.

    Attributes
    ----------
    t : (N,) ndarray
        Output times (s).
    theta, dtheta : (N, n_joints) ndarray
        Joint angles (rad) and rates (rad/s).
    q, dq : (N, n_modes) ndarray
        Modal coordinates of the flexible link and their rates.
    theta_ref : (N, n_joints) ndarray
        References (rad).
    noise : (N, n_joints) ndarray
        Measurement noise added to theta (rad).
    tau : (N, n_joints) ndarray
        Joint torques applied (N m).
    diverged : bool
        True when the state left the bounded region and the run was stopped early (then
        ``t[-1] < t_final``).
    stats : dict
        Wall time, number of segments, right-hand-side and Jacobian evaluations, method
        (the one that ran), Jacobian kind; for "exprb32" also accepted and rejected steps
        and matrix exponentials (``steps``, ``rejected``, ``nexpm``), for ``solve_ivp`` LU
        decompositions (``nlu``); for "compiled" ``steps``, ``rejected``, ``nlu``,
        ``integrator``, ``jac_age`` and ``compile_time`` (the JIT compilation or the load
        from numba's disk cache, part of ``wall_time``); ``fallback_reason`` when "auto"
        could not run "compiled".
    """

    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    theta_ref: np.ndarray
    noise: np.ndarray
    tau: np.ndarray
    diverged: bool = False
    stats: dict = field(default_factory=dict)

    @property
    def error(self):
        """(N, n_joints) tracking error ``theta_ref - theta`` (rad, without the noise)."""
        return self.theta_ref - self.theta

    def _window(self, t_from):
        mask = self.t >= t_from
        if not np.any(mask):
            raise ValueError(f"t_from: no output time >= {t_from} (last time {self.t[-1]:g})")
        return mask

    def rms_error(self, t_from=None):
        """Per-joint RMS tracking error over ``t >= t_from`` (default: the second half)."""
        t_from = self.t[-1] / 2 if t_from is None else t_from
        e = self.error[self._window(t_from)]
        return np.sqrt(np.mean(e ** 2, axis=0))

    def peak_error(self, t_from=0.0):
        """Per-joint max |tracking error| over ``t >= t_from``."""
        return np.max(np.abs(self.error[self._window(t_from)]), axis=0)

    def max_abs_q(self, t_from=0.0):
        """Per-mode max |q| over ``t >= t_from``."""
        if self.q.shape[1] == 0:
            return np.zeros(0)
        return np.max(np.abs(self.q[self._window(t_from)]), axis=0)

    def peak_torque(self, t_from=0.0):
        """Per-joint max |tau| over ``t >= t_from``."""
        return np.max(np.abs(self.tau[self._window(t_from)]), axis=0)

    def rms_torque(self, t_from=None):
        """Per-joint RMS torque over ``t >= t_from`` (default: the second half)."""
        t_from = self.t[-1] / 2 if t_from is None else t_from
        return np.sqrt(np.mean(self.tau[self._window(t_from)] ** 2, axis=0))

    def to_arrays(self):
        """dict of 1-D arrays ``t, theta1.., theta1_ref.., q1.., tau1..`` (for ``np.savez``)."""
        out = {"t": self.t}
        nj, nm = self.theta.shape[1], self.q.shape[1]
        for i in range(nj):
            out[f"theta{i + 1}"] = self.theta[:, i]
        for i in range(nj):
            out[f"theta{i + 1}_ref"] = self.theta_ref[:, i]
        for i in range(nm):
            out[f"q{i + 1}"] = self.q[:, i]
        for i in range(nj):
            out[f"tau{i + 1}"] = self.tau[:, i]
        for i in range(nj):
            out[f"dtheta{i + 1}"] = self.dtheta[:, i]
        for i in range(nm):
            out[f"dq{i + 1}"] = self.dq[:, i]
        for i in range(nj):
            out[f"noise{i + 1}"] = self.noise[:, i]
        return out


def _controller_data(controller, n_joints):
    """(Ak, Bk, Ck, Dk, dt) of a control.StateSpace or an (A, B, C, D[, dt]) tuple."""
    if isinstance(controller, (tuple, list)):
        if len(controller) not in (4, 5):
            raise SimulationError("controller: expected a control.StateSpace or an (A, B, C, D[, dt]) tuple")
        Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(M, float)) for M in controller[:4])
        dt = float(controller[4]) if len(controller) == 5 and controller[4] else 0.0
    else:
        try:
            Ak, Bk, Ck, Dk = (np.asarray(M, float) for M in (controller.A, controller.B, controller.C, controller.D))
        except AttributeError:
            raise SimulationError(
                f"controller: expected a control.StateSpace or an (A, B, C, D) tuple, found "
                f"{type(controller).__name__}") from None
        dt = controller.dt
        dt = 0.0 if dt in (None, 0, False) else (1.0 if dt is True else float(dt))
    nk = Ak.shape[0]
    if Ak.shape != (nk, nk) or Bk.shape != (nk, n_joints) or Ck.shape != (n_joints, nk) \
            or Dk.shape != (n_joints, n_joints):
        raise SimulationError(
            f"controller: expected {n_joints} inputs and {n_joints} outputs with a square A; found "
            f"A {Ak.shape}, B {Bk.shape}, C {Ck.shape}, D {Dk.shape}")
    return Ak.copy(), Bk.copy(), Ck.copy(), Dk.copy(), dt


def _boundaries(t_final, *periods):
    """Sorted union of the multiples of each period in (0, t_final), plus 0 and t_final."""
    pts = [0.0, float(t_final)]
    for T in periods:
        if T is None or T <= 0:
            continue
        k = np.arange(1, int(math.floor(t_final / T + 1e-9)) + 1)
        pts.extend((k * T).tolist())
    pts = np.unique(np.round(np.asarray(pts), 12))
    pts = pts[(pts >= 0) & (pts <= t_final)]
    # merge instants closer than round-off (e.g. 0.3 vs 3 * 0.1)
    keep = np.concatenate([[True], np.diff(pts) > 1e-9 * max(1.0, t_final)])
    pts = pts[keep]
    pts[-1] = t_final
    return pts


def simulate(robot, controller, *, t_final=100.0, x0=None, reference=paper_reference, noise=None,
             friction=True, dt_out=0.01, method="auto", rtol=1e-5, atol=1e-7, max_state=1e3,
             jacobian=None, max_step=None, progress=None):
    """Simulate the nonlinear manipulator in closed loop with a linear controller.

    Parameters
    ----------
    robot : object
        The simulated robot ("truth" model): must have ``n_joints``, ``n_modes``,
        ``ndof = n_joints + n_modes`` and ``forward_dynamics(x, tau, friction=True)``
        returning ``dx/dt`` for ``x = [theta; q; dtheta; dq]`` (e.g.
        :class:`lmihinf.models.MacroMicroManipulator`). Its number of modes may differ
        from the design model's: that is the point of the test.
    controller : control.StateSpace or (A, B, C, D[, dt]) tuple
        ``n_joints`` inputs (``y = theta_d - theta - n``) and outputs (``tau``), connected
        as ``tau = +K y``. ``dt = 0``: continuous, integrated with the robot. ``dt > 0``:
        discrete, updated at ``t_k = k dt`` and its output held between samples. Its
        initial state is zero.
    t_final : float
        Horizon (s).
    x0 : (2 ndof,) array_like, optional
        Initial robot state; default :func:`paper_initial_state` for the robot's modes.
    reference : callable
        ``reference(t) -> (n_joints,)`` desired joint angles (rad); default the paper's.
        The "compiled" method runs only a :class:`SinusoidalReference` or
        :func:`paper_reference` (anything else: "auto" uses LSODA).
    noise : BandLimitedNoise or None
        Measurement noise on each joint angle; None for noise-free.
    friction : bool
        Include the robot's viscous and Coulomb friction.
    dt_out : float
        Spacing of the output grid (s).
    method : str
        "auto" (default): "compiled" when numba is importable, the robot has
        ``dynamics_data()`` and the reference is representable, else "LSODA".
        "compiled": the numba ROS34PW2 integrator of :mod:`lmihinf.sim._compiled`
        (raises SimulationError naming the missing condition). "LSODA", "Radau", "BDF"
        (or another ``solve_ivp`` method): per segment by ``solve_ivp``. "exprb32": the
        exponential Rosenbrock integrator of :mod:`lmihinf.sim._exponential` (the stiff
        linear part propagated exactly; needs an exact Jacobian). ``stats["method"]``
        is the method that ran.
    rtol, atol : float
        Integrator tolerances (absolute in rad, rad/s and controller units).
    max_state : float
        The run stops, with ``diverged=True``, when ``max |x|`` (rad, rad/s) exceeds this
        at an output point (checked per segment; segments are at most 0.1 s long).
    jacobian : {None, "exact", "mechanical", "fd"}
        The robot's Jacobian. "compiled" takes forward differences of its own compiled
        dynamics (None or "fd"; "auto" with another choice uses LSODA). For the
        ``solve_ivp`` methods it only steers the Newton
        iteration (the accuracy is set by the error control); default "mechanical"
        (cheap: one mass-matrix evaluation): the mass matrix frozen at the current
        configuration, exact stiffness, input and friction slopes (needs the robot's
        ``mass_matrix``, ``stiffness_matrix`` and a separable ``friction``). For
        "exprb32" it is part of the scheme and its error estimate, so it must be exact:
        default "exact" (``robot.jacobian(x, tau, friction=...)``) when the robot has it,
        else "fd" (forward differences of ``forward_dynamics``, batched when the robot
        supports it); "mechanical" is refused.
    max_step : float, optional
        Largest step (s). Default: none for "compiled" and the ``solve_ivp`` methods, 1e-3 s for
        "exprb32", whose error estimate samples the right-hand side only at the step's
        ends and can miss a joint velocity crossing zero and back inside a longer step
        (measured on the 4-mode manipulator: 1e-4 rad error instead of 1e-6 at rtol 1e-5).
    progress : Progress, optional
        A progress display (``Progress(enabled=False)`` or None: silent). "compiled"
        reports between its compiled calls (at most 100 per simulation).

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        Bad controller or state shapes, or the integrator failed.
    """
    t_wall = time.perf_counter()
    nj, nm = int(robot.n_joints), int(robot.n_modes)
    ndof = nj + nm
    nr = 2 * ndof
    if not (np.isfinite(t_final) and t_final > 0):
        raise SimulationError(f"t_final: expected a finite number > 0, found {t_final!r}")
    if not (np.isfinite(dt_out) and 0 < dt_out <= t_final):
        raise SimulationError(f"dt_out: expected 0 < dt_out <= t_final, found {dt_out!r}")
    Ak, Bk, Ck, Dk, kdt = _controller_data(controller, nj)
    nk = Ak.shape[0]
    x0 = paper_initial_state(nm) if x0 is None else np.asarray(x0, float).ravel()
    if x0.shape != (nr,):
        raise SimulationError(f"x0: expected shape ({nr},) for {nj} joints and {nm} modes, found {x0.shape}")
    if noise is not None and noise.values.shape[1] != nj:
        raise SimulationError(f"noise: expected {nj} channels, found {noise.values.shape[1]}")
    progress = progress if progress is not None else Progress(enabled=False)
    if method not in _METHODS:
        raise SimulationError(f"method: expected one of {', '.join(map(repr, _METHODS))}, found {method!r}")
    fallback = None
    if method in ("auto", "compiled"):
        reason = _compiled_setup.unsupported_reason(robot, reference, jacobian, nj)
        if method == "compiled" and reason is not None:
            raise SimulationError(f"method: 'compiled' cannot run this simulation: {reason}")
        method, fallback = ("compiled", None) if reason is None else ("LSODA", reason)
    exponential = method == "exprb32"
    if jacobian is None:
        jacobian = ("exact" if callable(getattr(robot, "jacobian", None)) else "fd") if exponential \
            else ("fd" if method == "compiled" else "mechanical")
    if jacobian not in ("exact", "mechanical", "fd"):
        raise SimulationError(f"jacobian: expected 'exact', 'mechanical' or 'fd', found {jacobian!r}")
    if exponential and jacobian == "mechanical":
        raise SimulationError("jacobian: 'mechanical' is approximate; method 'exprb32' needs 'exact' or 'fd'")
    if max_step is None:
        max_step = _EXPRB_MAX_STEP if exponential else np.inf
    if not max_step > 0:
        raise SimulationError(f"max_step: expected a number > 0, found {max_step!r}")

    n_sample = noise.sample_time if noise is not None else None
    # segments end at the noise and controller samples, and at least every 0.1 s: the
    # divergence check runs at segment ends (cheaper than a solver event at every step)
    bounds = _boundaries(t_final, n_sample, kdt if kdt > 0 else None, _MAX_SEGMENT)
    n_out = int(math.floor(t_final / dt_out + 1e-9)) + 1
    t_grid = np.arange(n_out) * dt_out
    if method == "compiled":
        return _simulate_compiled(robot, reference, noise, (Ak, Bk, Ck, Dk, kdt), x0, bounds, t_grid, dt_out,
                                  friction=friction, rtol=rtol, atol=atol, max_state=max_state, max_step=max_step,
                                  progress=progress, t_wall=t_wall)
    fd = robot.forward_dynamics
    robot_jacobian = _robot_jacobian(robot, jacobian, friction, x0)
    X_out = np.empty((n_out, nr))
    tau_out = np.empty((n_out, nj))
    zero_noise = np.zeros(nj)

    continuous = kdt == 0.0
    s = np.concatenate([x0, np.zeros(nk)]) if continuous else x0.copy()
    xk = np.zeros(nk)
    tau_held = np.zeros(nj)
    counts = dict(nfev=0, njev=0, segments=0)
    counts.update(dict(steps=0, rejected=0, nexpm=0) if exponential else dict(nlu=0))
    h_next = min(_FIRST_STEP, max_step, t_final)
    diverged = False
    i_out = 0

    for a, b in zip(bounds[:-1], bounds[1:]):
        n_now = noise(a) if noise is not None else zero_noise
        if continuous:
            def rhs(t, z, n_now=n_now):
                x, xc = z[:nr], z[nr:]
                e = reference(t) - x[:nj] - n_now
                tau = Ck @ xc + Dk @ e
                return np.concatenate([fd(x, tau, friction=friction), Ak @ xc + Bk @ e])

            def jac_parts(t, z, n_now=n_now):
                """(J, dF/de) of the closed loop (dF/de: the input through y = e)."""
                x, xc = z[:nr], z[nr:]
                e = reference(t) - x[:nj] - n_now
                Jx, Ju = robot_jacobian(x, Ck @ xc + Dk @ e)
                Fe = np.vstack([Ju @ Dk, Bk])
                J = np.zeros((nr + nk, nr + nk))
                J[:nr, :nr] = Jx
                J[:, :nj] -= Fe                  # d e / d theta = -I
                J[:nr, nr:] = Ju @ Ck
                J[nr:, nr:] = Ak
                return J, Fe

            def jac(t, z):
                return jac_parts(t, z)[0]

            def jac_tv(t, z):
                J, Fe = jac_parts(t, z)
                dt_ref = 1e-6 * max(1.0, abs(t))
                return J, Fe @ ((reference(t + dt_ref) - reference(t - dt_ref)) / (2 * dt_ref))
        else:
            if abs(a / kdt - round(a / kdt)) < 1e-6:  # a controller sample instant
                e = reference(a) - s[:nj] - n_now
                tau_held = Ck @ xk + Dk @ e
                xk = Ak @ xk + Bk @ e

            def rhs(t, z, tau=tau_held):
                return fd(z, tau, friction=friction)

            def jac(t, z, tau=tau_held):
                return robot_jacobian(z, tau)[0]

            def jac_tv(t, z):
                return jac(t, z), np.zeros(nr)

        last = b >= t_final
        j0 = i_out
        j1 = n_out if last else min(n_out, int(math.ceil(b / dt_out - 1e-9)))
        t_pts = t_grid[j0:j1]
        # the segment's end state is needed for the next one, so b is always evaluated
        t_eval = t_pts if (t_pts.size and abs(t_pts[-1] - b) <= 1e-12 * max(1.0, b)) \
            else np.append(t_pts, b)
        t_eval = np.clip(t_eval, a, b)
        if exponential:
            sol = exprb32(rhs, jac_tv, (a, b), s, t_eval, rtol=rtol, atol=atol, h0=h_next,
                          h_max=max_step)
            h_next = sol.h_next
            for k in ("steps", "rejected", "nexpm"):
                counts[k] += getattr(sol, k)
        else:
            sol = solve_ivp(rhs, (a, b), s, method=method, t_eval=t_eval, jac=jac, rtol=rtol, atol=atol,
                            max_step=max_step)
            counts["nlu"] += sol.nlu
        counts["segments"] += 1
        counts["nfev"] += sol.nfev
        counts["njev"] += sol.njev
        inside = np.all(np.isfinite(sol.y), axis=0) & (np.max(np.abs(sol.y[:nr]), axis=0, initial=0.0) <= max_state)
        # the state left the bounded region (the solver may also have given up on the
        # blow-up): stop, keep the points computed before
        diverged = not np.all(inside)
        if not diverged and (sol.status < 0 or sol.y.shape[1] != t_eval.size):
            raise SimulationError(f"the integrator ({method}) failed on [{a:g}, {b:g}] s: {sol.message}")
        n_rows = min(t_pts.size, int(np.argmin(inside))) if diverged else t_pts.size
        Z = sol.y[:, :n_rows].T
        X_out[j0:j0 + n_rows] = Z[:, :nr]
        if continuous:
            E = reference(t_pts[:n_rows]).T - Z[:, :nj] - n_now
            tau_out[j0:j0 + n_rows] = Z[:, nr:] @ Ck.T + E @ Dk.T
        else:
            tau_out[j0:j0 + n_rows] = tau_held
        i_out = j0 + n_rows
        if diverged:
            break
        s = sol.y[:, -1].copy()
        progress.update(b, t_final, " s")

    n_done = i_out
    t = t_grid[:n_done]
    if fallback is not None:
        counts["fallback_reason"] = fallback
    stats = dict(counts, method=method, jacobian=jacobian, rtol=rtol, atol=atol, wall_time=time.perf_counter() - t_wall,
                 simulated_time=float(t[-1]) if n_done else 0.0, n_modes=nm,
                 controller="continuous" if continuous else f"discrete, dt={kdt:g}")
    return _result(t_grid[:n_done], X_out[:n_done], tau_out[:n_done], reference, noise, nj, ndof, diverged, stats)


def _result(t, X, tau, reference, noise, nj, ndof, diverged, stats):
    """The SimulationResult of states X and torques tau on the output times t."""
    n_done = t.size
    ref = reference(t).T if n_done else np.zeros((0, nj))
    nz = noise(t).T if (noise is not None and n_done) else np.zeros((n_done, nj))
    return SimulationResult(t=t, theta=X[:, :nj], q=X[:, nj:ndof], dtheta=X[:, ndof:ndof + nj],
                            dq=X[:, ndof + nj:], theta_ref=ref, noise=nz, tau=tau, diverged=diverged, stats=stats)


def _simulate_compiled(robot, reference, noise, controller, x0, bounds, t_grid, dt_out, *, friction, rtol, atol,
                       max_state, max_step, progress, t_wall):
    """``simulate(method="compiled")``: all segments in one call of :func:`_compiled.integrate`."""
    Ak, Bk, Ck, Dk, kdt = controller
    nj, nk = Ck.shape[0], Ak.shape[0]
    ndof = x0.size // 2
    n_out = t_grid.size
    continuous = kdt == 0.0
    starts = bounds[:-1]
    seg_noise = np.array([noise(a) for a in starts]) if noise is not None else np.zeros((starts.size, nj))
    # the same sample rule as the segment loop of simulate
    seg_sample = np.zeros(starts.size, bool) if continuous else np.abs(starts / kdt - np.round(starts / kdt)) < 1e-6
    seg_end = np.minimum(n_out, np.ceil(bounds[1:] / dt_out - 1e-9).astype(np.int64))
    seg_end[-1] = n_out
    z0 = np.concatenate([x0, np.zeros(nk)]) if continuous else x0
    X_out, tau_out, info = _compiled_setup.run(
        robot, reference, z0=z0, xk0=np.zeros(nk), ctrl=(Ak, Bk, Ck, Dk), continuous=continuous, bounds=bounds,
        seg_noise=seg_noise, seg_ctrl_sample=seg_sample, seg_out_end=seg_end, t_grid=t_grid, friction=friction,
        rtol=rtol, atol=atol, max_state=max_state, max_step=max_step, h0=min(_FIRST_STEP, max_step, bounds[-1]),
        jac_age=_JAC_AGE, on_chunk=lambda t: progress.update(t, bounds[-1], " s"))
    if info["status"] == "step_underflow":
        raise SimulationError(f"the integrator (compiled ROS34PW2) failed at t = {info['t_end']:g} s: step size "
                              f"underflow")
    diverged = info["status"] == "diverged"
    n_done = info["n_written"]
    progress.update(t_grid[n_done - 1] if n_done else 0.0, bounds[-1], " s")
    stats = dict(nfev=info["nfev"], njev=info["njev"], nlu=info["nlu"], steps=info["steps"],
                 rejected=info["rejected"], segments=int(np.searchsorted(bounds, info["t_end"], side="left")),
                 method="compiled", integrator="ROS34PW2", jacobian="fd", jac_age=_JAC_AGE, rtol=rtol, atol=atol,
                 compile_time=info["compile_time"], wall_time=time.perf_counter() - t_wall,
                 simulated_time=float(t_grid[n_done - 1]) if n_done else 0.0, n_modes=ndof - nj,
                 controller="continuous" if continuous else f"discrete, dt={kdt:g}")
    return _result(t_grid[:n_done], X_out[:n_done], tau_out[:n_done], reference, noise, nj, ndof, diverged, stats)


def _robot_jacobian(robot, kind, friction, x0):
    """``jacobian(x, tau) -> (Jx, Ju)`` of ``robot.forward_dynamics`` (see :func:`simulate`)."""
    nj, ndof = int(robot.n_joints), int(robot.n_joints) + int(robot.n_modes)
    nr = 2 * ndof
    fd = robot.forward_dynamics
    fd_h = math.sqrt(np.finfo(float).eps)
    if kind == "exact":
        return lambda x, tau: robot.jacobian(x, tau, friction=friction)
    if kind == "mechanical":
        K_stiff = np.asarray(robot.stiffness_matrix(), float)
        fr = robot.friction

        def mechanical(x, tau):
            # d/dx of M^-1 (S tau - K c - F(r)) with M frozen: exact in the stiffness, the
            # input and the friction slopes, without the dM/dc and Coriolis terms
            c, r = x[:ndof], x[ndof:]
            Minv = np.linalg.inv(robot.mass_matrix(c[:nj], c[nj:]))
            Jx = np.zeros((nr, nr))
            Jx[:ndof, ndof:] = np.eye(ndof)
            Jx[ndof:, :ndof] = -Minv @ K_stiff
            if friction:
                h = fd_h * np.maximum(1.0, np.abs(r))
                slope = (fr(r[:nj] + h[:nj], r[nj:] + h[nj:]) - fr(r[:nj], r[nj:])) / h
                Jx[ndof:, ndof:] = -Minv * slope
            Ju = np.zeros((nr, nj))
            Ju[ndof:] = Minv[:, :nj]
            return Jx, Ju
        return mechanical
    if _supports_batch(robot, x0, friction):
        def batched(x, tau):  # one vectorized call for the nominal and all nr + nj perturbed points
            hx = fd_h * np.maximum(1.0, np.abs(x))
            hu = fd_h * np.maximum(1.0, np.abs(tau))
            X = np.repeat(x[:, None], nr + nj + 1, axis=1)
            U = np.repeat(tau[:, None], nr + nj + 1, axis=1)
            X[np.arange(nr), np.arange(nr)] += hx
            U[np.arange(nj), nr + np.arange(nj)] += hu
            F = fd(X, U, friction=friction)
            F = (F[:, :-1] - F[:, -1:]) / np.concatenate([hx, hu])
            return F[:, :nr], F[:, nr:]
        return batched

    def columns(f, v, f0):
        """Forward differences of f at v, one column per entry of v."""
        J = np.empty((f0.size, v.size))
        for j in range(v.size):
            h = fd_h * max(1.0, abs(v[j]))
            vp = v.copy()
            vp[j] += h
            J[:, j] = (f(vp) - f0) / h
        return J

    def forward_differences(x, tau):
        f0 = fd(x, tau, friction=friction)
        return (columns(lambda xp: fd(xp, tau, friction=friction), x, f0),
                columns(lambda tp: fd(x, tp, friction=friction), tau, f0))
    return forward_differences


def _supports_batch(robot, x, friction):
    """Whether forward_dynamics evaluates a batch of states (shape (2 ndof, k)) correctly."""
    nj = int(robot.n_joints)
    X = np.stack([x, x * 0.9], axis=1)
    U = np.stack([np.zeros(nj), np.ones(nj) * 1e-3], axis=1)
    try:
        F = np.asarray(robot.forward_dynamics(X, U, friction=friction), float)
    except Exception:  # a robot without batch support may raise anything on 2-D input
        return False
    if F.shape != X.shape:
        return False
    ref = np.stack([robot.forward_dynamics(X[:, j], U[:, j], friction=friction) for j in range(2)], axis=1)
    return bool(np.allclose(F, ref, rtol=1e-10, atol=1e-12 * max(1.0, float(np.max(np.abs(ref))))))
