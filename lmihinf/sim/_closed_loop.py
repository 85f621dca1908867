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
100 s simulated in 12.1 s of integration plus 0.28 s loading numba's cache (the JIT compilation the
first time: ``compile`` of that file) against 1.08 s per simulated second for LSODA (8.8x);
1.02e6 accepted steps, 4.8e6 right-hand sides. On the first 5 s
its error against a rtol-1e-10 LSODA solution is 8.3e-6 rad (theta) and 5.8e-7 (q) at
rtol 1e-5 (LSODA's at the same tolerances 6.6e-6 and 4.6e-7). The main job's tolerances
(:data:`lmihinf.job.SIM_TOLERANCES`, with a larger absolute tolerance on the rates) and
their run: ``compiled@job`` of that file.
It needs numba (a
dependency of lmihinf) and a robot that exposes its chain arrays (``robot.dynamics_data()``, as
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

The integration itself is an :class:`lmihinf.sim._integrators.Integrator` run on a
validated :class:`lmihinf.sim._loop.Scenario` (segments, noise and sample instants laid
out once).

References
----------
J. Rang, L. Angermann, "New Rosenbrock W-methods of order 3 for partial differential
algebraic equations of index 1", BIT Numer. Math. 45:761-787, 2005,
doi:10.1007/s10543-005-0035-y.

L. Petzold, "Automatic selection of methods for solving stiff and nonstiff systems of
ordinary differential equations", SIAM J. Sci. Stat. Comput. 4(1):136-148, 1983,
doi:10.1137/0904010.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import _compiled_setup
from ._integrators import SOLVE_IVP_METHODS, CompiledIntegrator, SolveIvpIntegrator
from ._loop import Scenario, SimulationError, reference_values
from .._progress import Progress
from ._scenario import paper_reference

__all__ = ["simulate", "SimulationResult", "SimulationError"]

_METHODS = ("auto", "compiled") + SOLVE_IVP_METHODS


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
        (the one that ran), Jacobian kind; for ``solve_ivp`` LU decompositions (``nlu``); for "compiled" ``steps``, ``rejected``, ``nlu``,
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
        """Rows with ``t >= t_from`` (None: the second half of the output times)."""
        if not self.t.size:
            raise ValueError("the simulation has no output rows (it diverged before its first output time)")
        if t_from is None:
            t_from = self.t[-1] / 2
        mask = self.t >= t_from
        if not np.any(mask):
            raise ValueError(f"t_from: no output time >= {t_from} (last time {self.t[-1]:g})")
        return mask

    def rms_error(self, t_from=None):
        """Per-joint RMS tracking error over ``t >= t_from`` (default: the second half)."""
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


def simulate(robot, controller, *, t_final=100.0, x0=None, reference=paper_reference, noise=None,
             friction=True, dt_out=0.01, method="auto", rtol=1e-5, atol=1e-7, rate_atol=None,
             max_state=1e3, jacobian=None, max_step=None, progress=None):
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
        initial state is zero. The output row at ``t_final`` ends the last hold period: no
        sample is taken there, and its torque and noise are those of the period before.
    t_final : float
        Horizon (s).
    x0 : (2 ndof,) array_like, optional
        Initial robot state; default :func:`paper_initial_state` for the robot's modes.
    reference : callable
        ``reference(t) -> (n_joints,)`` desired joint angles (rad) at a time ``t`` (s);
        default the paper's. A reference that also takes an array of N times and returns
        (n_joints, N) is evaluated in one call where the output grid is filled.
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
        (or another ``solve_ivp`` method): per segment by ``solve_ivp``.
        ``stats["method"]`` is the method that ran.
    rtol, atol : float
        Integrator tolerances (``atol`` absolute in rad and controller units).
    rate_atol : float or array_like, shape (ndof,), optional
        Absolute tolerance of the rates (rad/s, the modal rates), one for all or one per
        generalized coordinate (the joints, then the modes); default ``atol``. The error
        scale of every component is its absolute tolerance plus ``rtol`` times its
        magnitude (as ``solve_ivp``).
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
        ``mass_matrix``, ``stiffness_matrix`` and a separable ``friction``); "exact"
        (``robot.jacobian(x, tau, friction=...)``) or "fd" (forward differences of
        ``forward_dynamics``, batched when the robot supports it).
    max_step : float, optional
        Largest step (s). Default: none.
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
    scenario = Scenario.build(robot, controller, t_final=t_final, x0=x0, reference=reference, noise=noise,
                              friction=friction, dt_out=dt_out, max_state=max_state)
    progress = progress if progress is not None else Progress(enabled=False)
    integrator, fallback = _choose(method, robot, reference, jacobian, scenario.n_joints)
    if max_step is None:
        max_step = np.inf
    if not max_step > 0:
        raise SimulationError(f"max_step: expected a number > 0, found {max_step!r}")
    if not (isinstance(rtol, (int, float, np.floating, np.integer)) and np.isfinite(rtol) and rtol > 0):
        raise SimulationError(f"rtol: expected a finite number > 0, found {rtol!r}")
    rate_atol = _rate_atol(atol if rate_atol is None else rate_atol, scenario.x0.size // 2)
    traj = integrator.run(scenario, rtol=rtol, atol=atol, rate_atol=rate_atol, max_step=max_step, progress=progress)
    n_done = traj.X.shape[0]
    stats = dict(traj.stats)
    if fallback is not None:
        stats["fallback_reason"] = fallback
    stats.update(rtol=rtol, atol=atol, rate_atol=rate_atol if isinstance(rate_atol, float) else rate_atol.tolist(),
                 wall_time=time.perf_counter() - t_wall,
                 simulated_time=float(scenario.t_grid[n_done - 1]) if n_done else 0.0, n_modes=int(robot.n_modes),
                 controller=scenario.controller_label)
    return _result(scenario, traj, stats)


def _choose(method, robot, reference, jacobian, n_joints):
    """The integrator of ``method`` and, for "auto" falling back to LSODA, the reason."""
    if method not in _METHODS:
        raise SimulationError(f"method: expected one of {', '.join(map(repr, _METHODS))}, found {method!r}")
    fallback = None
    if method in ("auto", "compiled"):
        reason = _compiled_setup.unsupported_reason(robot, reference, jacobian, n_joints)
        if method == "compiled" and reason is not None:
            raise SimulationError(f"method: 'compiled' cannot run this simulation: {reason}")
        if reason is None:
            return CompiledIntegrator(), None
        method, fallback = "LSODA", reason
    jacobian = "mechanical" if jacobian is None else jacobian
    if jacobian not in ("exact", "mechanical", "fd"):
        raise SimulationError(f"jacobian: expected 'exact', 'mechanical' or 'fd', found {jacobian!r}")
    return SolveIvpIntegrator(method, jacobian), fallback


def _result(sc, traj, stats):
    """The SimulationResult of a trajectory on the scenario's first output times."""
    nj, ndof = sc.n_joints, sc.x0.size // 2
    n_done = traj.X.shape[0]
    t = sc.t_grid[:n_done]
    ref = reference_values(sc.reference, t, nj).T if n_done else np.zeros((0, nj))
    nz = sc.noise(t).T if (sc.noise is not None and n_done) else np.zeros((n_done, nj))
    if n_done and sc.noise is not None and t[-1] >= sc.bounds[-2]:
        # the last row belongs to the last segment even at t_final, a segment end where the
        # noise may switch: its noise is the one its torque was computed with
        nz[-1] = sc.seg_noise[-1]
    X = traj.X
    return SimulationResult(t=t, theta=X[:, :nj], q=X[:, nj:ndof], dtheta=X[:, ndof:ndof + nj],
                            dq=X[:, ndof + nj:], theta_ref=ref, noise=nz, tau=traj.tau, diverged=traj.diverged,
                            stats=stats)


def _rate_atol(rate_atol, ndof):
    """``rate_atol`` validated: a float, or a float array of shape (ndof,).

    Numbers only (integers or floats, numpy's too): no booleans, strings or objects."""
    values = None if isinstance(rate_atol, (str, bytes)) else np.asarray(rate_atol)
    if values is None or values.dtype.kind not in "iuf":
        raise SimulationError(f"rate_atol: expected a number or {ndof} numbers > 0, found {rate_atol!r}")
    values = values.astype(float)
    if values.ndim and values.shape != (ndof,):
        raise SimulationError(f"rate_atol: expected a number or shape ({ndof},) (one per generalized coordinate), "
                              f"found shape {values.shape}")
    if not (np.all(values > 0) and np.all(np.isfinite(values))):
        raise SimulationError(f"rate_atol: expected numbers > 0, found {rate_atol!r}")
    return float(values) if values.ndim == 0 else values
