"""The closed-loop scenario: what is simulated, validated and laid out once.

A :class:`Scenario` holds the robot, the controller's matrices, the initial state, the
reference, the noise and the output grid, and derives from them the segments the
integrators work on: the right-hand side jumps at the noise samples and at a discrete
controller's samples, so the horizon is cut there (and at least every 0.1 s, where the
divergence check runs). Per segment ``s`` = ``[bounds[s], bounds[s + 1]]`` it fixes the
noise value ``seg_noise[s]``, whether a discrete controller samples at its start
(``seg_sample[s]``, the one place the sample rule is written) and the end of its output
rows ``seg_out_end[s]``. Both integrators (:mod:`lmihinf.sim._integrators`) read these;
neither recomputes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._errors import LmihinfError
from ._scenario import paper_initial_state, paper_reference

__all__ = ["Scenario", "SimulationError", "reference_values"]

#: Longest segment (s): the divergence check runs at segment ends (cheaper than a solver
#: event at every step).
MAX_SEGMENT = 0.1


class SimulationError(LmihinfError, RuntimeError):
    """The integrator failed (step size underflow, non-finite state) or the input is bad."""


def _controller_data(controller, n_joints):
    """(Ak, Bk, Ck, Dk, dt) of a control.StateSpace or an (A, B, C, D[, dt]) tuple."""
    if isinstance(controller, (tuple, list)):
        if len(controller) not in (4, 5):
            raise SimulationError("controller: expected a control.StateSpace or an (A, B, C, D[, dt]) tuple")
        Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(M, float)) for M in controller[:4])
        if Ak.size == 0:   # a static gain: no states, whatever the empty arrays' shapes
            Ak, Bk, Ck = np.zeros((0, 0)), np.zeros((0, Dk.shape[1])), np.zeros((Dk.shape[0], 0))
        dt = controller[4] if len(controller) == 5 and controller[4] is not None else 0.0
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise SimulationError(f"controller: the sample time dt must be a number >= 0, found {dt!r}") from None
    else:
        try:
            Ak, Bk, Ck, Dk = (np.asarray(M, float) for M in (controller.A, controller.B, controller.C, controller.D))
        except AttributeError:
            raise SimulationError(
                f"controller: expected a control.StateSpace or an (A, B, C, D) tuple, found "
                f"{type(controller).__name__}") from None
        dt = controller.dt
        dt = 0.0 if dt in (None, 0, False) else (1.0 if dt is True else float(dt))
    if not (math.isfinite(dt) and dt >= 0):
        raise SimulationError(f"controller: the sample time dt must be a finite number >= 0 (0: continuous), "
                              f"found {dt!r}")
    for name, M in (("A", Ak), ("B", Bk), ("C", Ck), ("D", Dk)):
        if not np.all(np.isfinite(M)):
            raise SimulationError(f"controller: {name} has non-finite entries")
    nk = Ak.shape[0]
    if Ak.shape != (nk, nk) or Bk.shape != (nk, n_joints) or Ck.shape != (n_joints, nk) \
            or Dk.shape != (n_joints, n_joints):
        raise SimulationError(
            f"controller: expected {n_joints} inputs and {n_joints} outputs with a square A; found "
            f"A {Ak.shape}, B {Bk.shape}, C {Ck.shape}, D {Dk.shape}")
    return Ak.copy(), Bk.copy(), Ck.copy(), Dk.copy(), dt


def reference_values(reference, t, n_joints):
    """``reference`` at the times ``t`` (N,): an (n_joints, N) array, from one vectorized
    call when the reference supports it, else one call per time (the documented contract
    is ``reference(t) -> (n_joints,)`` for a scalar ``t``)."""
    t = np.asarray(t, float)
    try:
        vals = np.asarray(reference(t), float)
    except Exception:  # noqa: BLE001 - a scalar-only reference: evaluated point by point below
        vals = None
    if vals is None or vals.shape != (n_joints, t.size):
        vals = np.array([_reference_at(reference, ti, n_joints) for ti in t], float).reshape(t.size, n_joints).T
    return vals


def _reference_at(reference, t, n_joints):
    try:
        v = np.asarray(reference(float(t)), float)
    except Exception as exc:  # noqa: BLE001 - the user's callable: its error, named
        raise SimulationError(f"reference: calling it at t = {t:g} failed: {type(exc).__name__}: {exc}") from exc
    if v.shape != (n_joints,) or not np.all(np.isfinite(v)):
        raise SimulationError(f"reference: expected reference(t) to give {n_joints} finite values, found "
                              f"{v!r} at t = {t:g}")
    return v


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


@dataclass(frozen=True, eq=False)
class Scenario:
    """One closed-loop simulation, validated: build it with :meth:`build`.

    Attributes
    ----------
    robot : object
        The simulated robot (see :func:`lmihinf.sim.simulate`).
    Ak, Bk, Ck, Dk : ndarray
        Controller matrices, ``tau = +K y``.
    dt : float
        Controller sample time (0: continuous).
    x0 : (2 ndof,) ndarray
        Initial robot state ``[theta; q; dtheta; dq]``.
    reference : callable
        ``theta_d(t)``.
    noise : BandLimitedNoise or None
    friction : bool
    t_final, dt_out, max_state : float
    t_grid : (N,) ndarray
        Output times ``k dt_out``.
    bounds : (S + 1,) ndarray
        Segment ends.
    seg_noise : (S, n_joints) ndarray
        Noise held on each segment.
    seg_sample : (S,) bool ndarray
        A discrete controller samples at the segment's start.
    seg_out_end : (S,) int ndarray
        One past the last output row of each segment (the last one: N).
    """

    robot: object
    Ak: np.ndarray
    Bk: np.ndarray
    Ck: np.ndarray
    Dk: np.ndarray
    dt: float
    x0: np.ndarray
    reference: object
    noise: object
    friction: bool
    t_final: float
    dt_out: float
    max_state: float
    t_grid: np.ndarray
    bounds: np.ndarray
    seg_noise: np.ndarray
    seg_sample: np.ndarray
    seg_out_end: np.ndarray

    @classmethod
    def build(cls, robot, controller, *, t_final=100.0, x0=None, reference=paper_reference, noise=None,
              friction=True, dt_out=0.01, max_state=1e3):
        """Validate the inputs (:class:`SimulationError` naming the argument) and lay out the segments."""
        nj, nm = int(robot.n_joints), int(robot.n_modes)
        nr = 2 * (nj + nm)
        if not (np.isfinite(t_final) and t_final > 0):
            raise SimulationError(f"t_final: expected a finite number > 0, found {t_final!r}")
        if not (np.isfinite(dt_out) and 0 < dt_out <= t_final):
            raise SimulationError(f"dt_out: expected 0 < dt_out <= t_final, found {dt_out!r}")
        Ak, Bk, Ck, Dk, kdt = _controller_data(controller, nj)
        x0 = paper_initial_state(nm) if x0 is None else np.asarray(x0, float).ravel()
        if x0.shape != (nr,):
            raise SimulationError(f"x0: expected shape ({nr},) for {nj} joints and {nm} modes, found {x0.shape}")
        if not np.all(np.isfinite(x0)):
            raise SimulationError(f"x0: expected finite values, found {x0!r}")
        if not (np.isfinite(max_state) and max_state > 0):
            raise SimulationError(f"max_state: expected a finite number > 0, found {max_state!r}")
        # (a BandLimitedNoise has checked its own hold time and values)
        if noise is not None and noise.values.shape[1] != nj:
            raise SimulationError(f"noise: expected {nj} channels, found values of shape {noise.values.shape}")
        _reference_at(reference, 0.0, nj)
        n_sample = noise.sample_time if noise is not None else None
        bounds = _boundaries(t_final, n_sample, kdt if kdt > 0 else None, MAX_SEGMENT)
        n_out = int(math.floor(t_final / dt_out + 1e-9)) + 1
        t_grid = np.arange(n_out) * dt_out
        starts = bounds[:-1]
        seg_noise = np.array([noise(a) for a in starts]) if noise is not None else np.zeros((starts.size, nj))
        # a discrete controller samples at the segment starts that are multiples of its
        # sample time (to round-off); the segments were cut there
        seg_sample = (np.zeros(starts.size, bool) if kdt == 0.0
                      else np.abs(starts / kdt - np.round(starts / kdt)) < 1e-6)
        seg_out_end = np.minimum(n_out, np.ceil(bounds[1:] / dt_out - 1e-9).astype(np.int64))
        seg_out_end[-1] = n_out
        return cls(robot=robot, Ak=Ak, Bk=Bk, Ck=Ck, Dk=Dk, dt=kdt, x0=x0, reference=reference, noise=noise,
                   friction=bool(friction), t_final=float(t_final), dt_out=float(dt_out),
                   max_state=float(max_state), t_grid=t_grid, bounds=bounds, seg_noise=seg_noise,
                   seg_sample=seg_sample, seg_out_end=seg_out_end)

    @property
    def continuous(self):
        return self.dt == 0.0

    @property
    def n_joints(self):
        return self.Ck.shape[0]

    @property
    def z0(self):
        """Initial integrated state: ``[x0; 0]`` (continuous controller) or ``x0``."""
        return np.concatenate([self.x0, np.zeros(self.Ak.shape[0])]) if self.continuous else self.x0.copy()

    @property
    def controller_label(self):
        return "continuous" if self.continuous else f"discrete, dt={self.dt:g}"
