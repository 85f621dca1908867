"""The integrators of a :class:`lmihinf.sim._loop.Scenario`: compiled and ``solve_ivp``.

Both follow the :class:`Integrator` protocol: ``run(scenario, rtol=, atol=, rate_atol=,
max_step=, progress=)`` returns a :class:`Trajectory` on the scenario's output grid. They integrate
segment by segment (``scenario.bounds``), restarting at each segment start because the
right-hand side jumps there; the noise value, the discrete controller's samples and the
output rows of each segment come from the scenario.

:class:`CompiledIntegrator` -- ROS34PW2 in numba (:mod:`lmihinf.sim._compiled`), for
chain robots and sinusoidal references (:func:`compiled_unsupported_reason`).
:class:`SolveIvpIntegrator` -- ``scipy.integrate.solve_ivp`` per segment (LSODA by
default), any robot and reference: the reference implementation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from scipy.integrate import solve_ivp

from . import _compiled_setup
from ._loop import SimulationError, reference_values

__all__ = ["Integrator", "Trajectory", "CompiledIntegrator", "SolveIvpIntegrator", "SOLVE_IVP_METHODS"]

SOLVE_IVP_METHODS = ("LSODA", "BDF", "Radau", "RK45", "RK23", "DOP853")
_FIRST_STEP = 1e-3  # first trial step of the compiled integrator (s); later segments start from the last proposal
_JAC_AGE = 30       # compiled: accepted steps between Jacobians (measured, see _compiled)


@dataclass(frozen=True)
class Trajectory:
    """Robot states and torques on the first ``X.shape[0]`` output times, and the counts."""

    X: np.ndarray
    tau: np.ndarray
    diverged: bool
    stats: dict = field(default_factory=dict)


class Integrator(Protocol):
    """What :func:`lmihinf.sim.simulate` needs of an integrator."""

    name: str

    def run(self, scenario, *, rtol, atol, rate_atol, max_step, progress):
        """Integrate ``scenario``; a :class:`Trajectory` (SimulationError on failure).

        ``atol`` applies to the positions and the controller states, ``rate_atol`` (a
        number, or one per generalized coordinate) to the rates; the error scale of a
        component is ``atol_i + rtol |z_i|`` (as ``solve_ivp``).
        """


def absolute_tolerances(sc, atol, rate_atol):
    """The absolute tolerance of each component of the integrated state ``sc.z0``.

    ``atol`` on the positions and the controller states; ``rate_atol`` (a number, or an
    array with one entry per generalized coordinate: joints, then modes) on the rates.
    """
    nr = sc.x0.size
    atol_z = np.full(sc.z0.size, float(atol))
    atol_z[nr // 2:nr] = rate_atol
    return atol_z


class CompiledIntegrator:
    """The compiled Rosenbrock-W integrator (numba); see :mod:`lmihinf.sim._compiled`."""

    name = "compiled"

    def run(self, sc, *, rtol, atol, rate_atol, max_step, progress):
        nk = sc.Ak.shape[0]
        ticker = _CompileTicker(progress, sc.t_final)

        def on_chunk(t):
            ticker.stop()
            progress.update(t, sc.t_final, " s")

        try:
            X_out, tau_out, info = _compiled_setup.run(
                sc.robot, sc.reference, z0=sc.z0, xk0=np.zeros(nk), ctrl=(sc.Ak, sc.Bk, sc.Ck, sc.Dk),
                continuous=sc.continuous, bounds=sc.bounds, seg_noise=sc.seg_noise, seg_ctrl_sample=sc.seg_sample,
                seg_out_end=sc.seg_out_end, t_grid=sc.t_grid, friction=sc.friction, rtol=rtol,
                atol_z=absolute_tolerances(sc, atol, rate_atol), max_state=sc.max_state, max_step=max_step,
                h0=min(_FIRST_STEP, max_step, sc.t_final), jac_age=_JAC_AGE, on_chunk=on_chunk)
        finally:
            ticker.stop()
        if info["status"] == "step_underflow":
            raise SimulationError(f"the integrator (compiled ROS34PW2) failed at t = {info['t_end']:g} s: step size "
                                  f"underflow")
        n_done = info["n_written"]
        progress.update(sc.t_grid[n_done - 1] if n_done else 0.0, sc.t_final, " s")
        stats = dict(nfev=info["nfev"], njev=info["njev"], nlu=info["nlu"], steps=info["steps"],
                     rejected=info["rejected"],
                     segments=int(np.searchsorted(sc.bounds, info["t_end"], side="left")), method="compiled",
                     integrator="ROS34PW2", jacobian="fd", jac_age=_JAC_AGE, compile_time=info["compile_time"])
        return Trajectory(X_out[:n_done], tau_out[:n_done], info["status"] == "diverged", stats)


class _CompileTicker:
    """Keeps the progress line alive while numba compiles (or loads) the kernels.

    The compilation is one blocking call of up to tens of seconds on a first run; this
    thread redraws the line every half second from 1 s on, saying what is happening,
    and is stopped (joined) before the integration's own progress takes the line over.
    """

    def __init__(self, progress, t_final, delay=1.0):
        import threading

        self._progress, self._t_final = progress, t_final
        self._stop = threading.Event()
        self._thread = None
        if getattr(progress, "enabled", False):
            self._thread = threading.Thread(target=self._tick, args=(delay,), daemon=True)
            self._thread.start()

    def _tick(self, delay):
        if self._stop.wait(delay):
            return
        while not self._stop.is_set():
            self._progress.update(0.0, self._t_final, " s, compiling the simulator (numba; first run only)")
            self._stop.wait(0.5)

    def stop(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None


class SolveIvpIntegrator:
    """``solve_ivp(method=...)`` per segment; the Jacobian steers only its Newton iteration.

    Parameters
    ----------
    method : str
        One of :data:`SOLVE_IVP_METHODS`.
    jacobian : {"mechanical", "exact", "fd"}
        See :func:`lmihinf.sim.simulate`.
    """

    def __init__(self, method="LSODA", jacobian="mechanical"):
        self.name = method
        self.jacobian = jacobian

    def run(self, sc, *, rtol, atol, rate_atol, max_step, progress):
        robot, reference, friction = sc.robot, sc.reference, sc.friction
        Ak, Bk, Ck, Dk = sc.Ak, sc.Bk, sc.Ck, sc.Dk
        nj, nr, nk = sc.n_joints, sc.x0.size, sc.Ak.shape[0]
        fd = robot.forward_dynamics
        robot_jacobian = _robot_jacobian(robot, self.jacobian, friction, sc.x0)
        n_out = sc.t_grid.size
        X_out = np.empty((n_out, nr))
        tau_out = np.empty((n_out, nj))
        continuous = sc.continuous
        s = sc.z0
        xk = np.zeros(nk)
        tau_held = np.zeros(nj)
        counts = dict(nfev=0, njev=0, segments=0, nlu=0)
        diverged = False
        i_out = 0
        # per-component only when it differs (a scalar keeps the recorded outputs bit for bit)
        atol_z = atol
        if np.any(np.asarray(rate_atol) != atol):
            atol_z = absolute_tolerances(sc, atol, rate_atol)
        def leaves(t, z):
            """Zero where the robot state reaches the bounded region's edge (a terminal event:
            a blow-up inside a segment stops the solver at once)."""
            return sc.max_state - np.max(np.abs(z[:nr]), initial=0.0)

        leaves.terminal, leaves.direction = True, -1.0
        for k, (a, b) in enumerate(zip(sc.bounds[:-1], sc.bounds[1:])):
            n_now = sc.seg_noise[k]
            if continuous:
                def rhs(t, z, n_now=n_now):
                    x, xc = z[:nr], z[nr:]
                    e = reference(t) - x[:nj] - n_now
                    tau = Ck @ xc + Dk @ e
                    return np.concatenate([fd(x, tau, friction=friction), Ak @ xc + Bk @ e])

                def jac(t, z, n_now=n_now):
                    x, xc = z[:nr], z[nr:]
                    e = reference(t) - x[:nj] - n_now
                    Jx, Ju = robot_jacobian(x, Ck @ xc + Dk @ e)
                    Fe = np.vstack([Ju @ Dk, Bk])
                    J = np.zeros((nr + nk, nr + nk))
                    J[:nr, :nr] = Jx
                    J[:, :nj] -= Fe                  # d e / d theta = -I
                    J[:nr, nr:] = Ju @ Ck
                    J[nr:, nr:] = Ak
                    return J
            else:
                if sc.seg_sample[k]:
                    e = reference(a) - s[:nj] - n_now
                    tau_held = Ck @ xk + Dk @ e
                    xk = Ak @ xk + Bk @ e

                def rhs(t, z, tau=tau_held):
                    return fd(z, tau, friction=friction)

                def jac(t, z, tau=tau_held):
                    return robot_jacobian(z, tau)[0]

            j0, j1 = i_out, int(sc.seg_out_end[k])
            t_pts = sc.t_grid[j0:j1]
            # the segment's end state is needed for the next one, so b is always evaluated
            t_eval = t_pts if (t_pts.size and abs(t_pts[-1] - b) <= 1e-12 * max(1.0, b)) else np.append(t_pts, b)
            t_eval = np.clip(t_eval, a, b)
            sol = solve_ivp(rhs, (a, b), s, method=self.name, t_eval=t_eval, jac=jac, rtol=rtol, atol=atol_z,
                            max_step=max_step, events=leaves)
            counts["nlu"] += sol.nlu
            counts["segments"] += 1
            counts["nfev"] += sol.nfev
            counts["njev"] += sol.njev
            inside = np.all(np.isfinite(sol.y), axis=0) & (np.max(np.abs(sol.y[:nr]), axis=0, initial=0.0)
                                                           <= sc.max_state)
            inside[sol.t <= a] = True   # the segment's start: the state already reached (or x0)
            # the state left the bounded region (the event, inside a segment, or the solver
            # gave up on the blow-up): stop, keep the points computed before
            diverged = sol.status == 1 or not np.all(inside)
            if not diverged and (sol.status < 0 or sol.y.shape[1] != t_eval.size):
                raise SimulationError(f"the integrator ({self.name}) failed on [{a:g}, {b:g}] s: {sol.message}")
            n_ok = int(np.argmin(inside)) if not np.all(inside) else sol.y.shape[1]
            n_rows = min(t_pts.size, n_ok) if diverged else t_pts.size
            Z = sol.y[:, :n_rows].T
            X_out[j0:j0 + n_rows] = Z[:, :nr]
            if continuous:
                E = reference_values(reference, t_pts[:n_rows], nj).T - Z[:, :nj] - n_now
                tau_out[j0:j0 + n_rows] = Z[:, nr:] @ Ck.T + E @ Dk.T
            else:
                tau_out[j0:j0 + n_rows] = tau_held
            i_out = j0 + n_rows
            if diverged:
                break
            s = sol.y[:, -1].copy()
            progress.update(b, sc.t_final, " s")
        stats = dict(counts, method=self.name, jacobian=self.jacobian)
        return Trajectory(X_out[:i_out], tau_out[:i_out], diverged, stats)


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
