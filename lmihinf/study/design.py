"""The manipulator design: the weights policy, one design cross-checked, the robot loop.

:func:`design` builds the paper's generalized plant (eqs. (5)-(14),
:func:`lmihinf.models.paper_plant`) at theta* with the channel weights of
:data:`DEFAULT_WEIGHTS` (or the user's), designs by the LMI or the Riccati method and --
by default -- cross-checks it by the other one through :func:`lmihinf.crosscheck` (the
library's one gap formula); :func:`robot_loop_matrix` closes the loop around the
linearized robot with all its modes.

The weights
-----------
The paper's unit weights give gamma* in the thousands (see the report): the flexible-mode
channel w_q enters the joint accelerations through A12, whose entries include the beam
stiffness EI K_e / M (~1e3), and the rigid plant integrates it twice before it reaches the
tracking error e, so ||T_{e w_q}|| dominates everything else and the optimal controller
merely trades it off. :data:`DEFAULT_WEIGHTS` (a design of our own, documented in its
docstring) scale the channel groups so that gamma measures what matters; they are passed
to :func:`lmihinf.models.paper_plant` as ``weights=``.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field

import numpy as np

from .._errors import DimensionError, LmihinfError

__all__ = ["design", "Design", "robot_loop_matrix", "poles_table", "discrete_poles_table", "result_summary",
           "check_weights", "manipulator_model", "robot_loop_table", "spillover_backoff", "SPILLOVER_BACKOFFS",
           "DEFAULT_WEIGHTS", "PAPER_WEIGHTS", "THETA_STAR", "WEIGHT_GROUPS"]

#: Linearization point of the paper (the references at t = 0).
THETA_STAR = (0.0, 0.0, 0.3)

#: The exogenous (w) and regulated (z) channel groups of :func:`lmihinf.models.paper_plant`.
WEIGHT_GROUPS = ("w_v", "w_c", "w_q", "n", "theta_d", "z_v", "z_c", "z_q", "e", "u")

#: The paper's weights: every channel group with weight 1.
PAPER_WEIGHTS = {g: 1.0 for g in WEIGHT_GROUPS}

DEFAULT_WEIGHTS = dict(PAPER_WEIGHTS, w_q=1e-3, n=1e-2, theta_d=0.1, z_q=1e-2, e=10.0, u=10.0)
"""Channel weights of the default design (``w = W_w w~``, ``z~ = W_z z`` in ``paper_plant``).

Chosen by experiment (Riccati designs on a grid of ~500 weight sets, each judged by the
closed loop of the *linearized 4-mode robot* -- the flexible modes put back -- and a
linear simulation of the paper's scenario with noise, then nonlinear simulations of the
best few); measured with this model (Table I, friction of ``ManipulatorParams``):

* ``w_q = 1e-3``: the flexible "disturbance" w_q = [q; dq] enters the rigid accelerations
  through A12 (beam stiffness / inertia, entries ~1e3). With weight 1 it alone makes
  gamma* = 8438 and the controller useless; 1e-3 is the size of q after the transient.
* ``z_q = 1e-2``: what drives the modes (A21 x + B_q u) is penalized lightly; with 1 the
  controllers destabilized modes 3-4 of the 4-mode robot (not in the design model).
* ``n = 1e-2``: the noise's own scale (sigma = 0.01 rad); ``theta_d = 0.1``: the
  references' scale (0.1-0.3 rad).
* ``e = 10``, ``u = 10``: tracking error against torque. Larger e/u ratios gave faster
  joints but 5-40x larger torques and a tracking error still at the noise floor (the
  controller cannot tell noise from error: y = theta_d - theta - n), smaller ones a
  lightly damped (zeta < 0.005) 4-mode loop.

Result of the default job (100 s, 4 modes, seed 0): gamma* = 17.43 (LMI and Riccati agree
to 2e-8; the paper's unit weights give 8438); the loop with the linearized 2-mode (4-mode)
robot has minimum damping 0.080 (0.045), against the beam's own 0.01; RMS tracking error
in the second half 0.0089, 0.0100, 0.0101 rad, i.e. at the noise level (sigma = 0.01 rad);
max |q1| after 20 s 0.0097 (from 0.4); RMS torques 0.15, 0.021, 0.022 N m after a peak of
24 N m on the hub caused by the 1.6 rad initial error.
"""



@functools.lru_cache(maxsize=4)
def manipulator_model(n_modes):
    """The manipulator model with n_modes assumed modes (derivation cached on disk by models)."""
    from ..models import MacroMicroManipulator

    return MacroMicroManipulator(n_modes=n_modes)


def check_weights(weights):
    """Merge user weights over the defaults; every group name and value is validated."""
    if weights is None:
        return dict(DEFAULT_WEIGHTS)
    if not isinstance(weights, dict):
        raise DimensionError(f"weights: expected a dict of per-group weights, found {type(weights).__name__}")
    unknown = sorted(set(weights) - set(WEIGHT_GROUPS))
    if unknown:
        raise DimensionError(f"weights: unknown group(s) {', '.join(map(repr, unknown))}; "
                             f"expected some of {', '.join(WEIGHT_GROUPS)}")
    out = dict(DEFAULT_WEIGHTS)
    for g, v in weights.items():
        arr = np.asarray(v, dtype=float) if not isinstance(v, (str, bytes, dict)) else None
        if arr is None or arr.ndim > 1 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise DimensionError(f"weights[{g!r}]: expected a number > 0 or a list of numbers > 0, found {v!r}")
        out[g] = float(arr) if arr.ndim == 0 else [float(x) for x in arr]
    return out


def poles_table(A):
    """Poles sorted by natural frequency with damping ratios, as JSON-able dicts."""
    ev = np.linalg.eigvals(np.asarray(A, float))
    wn = np.abs(ev)
    zeta = np.where(wn > 0, -ev.real / np.where(wn > 0, wn, 1.0), 1.0)
    order = np.argsort(wn)
    rows = [dict(real=float(ev[i].real), imag=float(ev[i].imag), wn=float(wn[i]), zeta=float(zeta[i]))
            for i in order if ev[i].imag >= 0]
    stable = bool(np.all(ev.real < 0))
    return dict(
        n=int(ev.size), stable=stable, spectral_abscissa=float(np.max(ev.real)),
        min_damping=float(np.min(zeta)) if ev.size else float("nan"),
        slowest=dict(real=float(ev[np.argmax(ev.real)].real), imag=abs(float(ev[np.argmax(ev.real)].imag)),
                     time_constant=float(-1.0 / np.max(ev.real)) if np.max(ev.real) < 0 else float("inf")),
        fastest=dict(wn=float(np.max(wn)), real=float(ev[np.argmax(wn)].real)),
        poles=rows)


def discrete_poles_table(A, dt):
    """Poles of a discrete closed loop, also mapped to s = log(z)/dt for damping ratios."""
    ev = np.linalg.eigvals(np.asarray(A, float))
    s = np.log(ev.astype(complex)) / dt
    wn = np.abs(s)
    zeta = np.where(wn > 0, -s.real / np.where(wn > 0, wn, 1.0), 1.0)
    order = np.argsort(wn)
    return dict(n=int(ev.size), stable=bool(np.all(np.abs(ev) < 1)), spectral_radius=float(np.max(np.abs(ev))),
                min_damping=float(np.min(zeta)), slowest_time_constant=float(-1 / np.max(s.real)) if np.max(s.real) < 0
                else float("inf"),
                poles_z=[dict(real=float(ev[i].real), imag=float(ev[i].imag), wn=float(wn[i]), zeta=float(zeta[i]))
                         for i in order if ev[i].imag >= 0])


def robot_loop_matrix(robot, K, theta0=THETA_STAR):
    """State matrix of the linearized robot (all its modes) in closed loop with K.

    The generalized plant treats the flexible modes as exogenous signals; this loop puts
    them back: ``dx_L = A_L x_L + B_L tau``, ``tau = K (theta_d - theta)`` with K
    continuous, or for a discrete K the ZOH-sampled robot at K's sample time. ``A_L``
    includes the viscous joint friction and the modal damping (``linearize(theta0,
    damping=True)``), i.e. the linear part of the simulated robot.

    Returns
    -------
    (n, n) ndarray
        State ``[x_L; x_K]``.
    """
    # with the viscous joint friction and the modal damping: the linear part of the
    # simulated robot (stability of lightly damped modes depends on them)
    A_L, B_L, C_L, _ = (np.asarray(M, float) for M in robot.linearize(theta0, damping=True))
    Ak, Bk, Ck, Dk = (np.asarray(M, float) for M in (K.A, K.B, K.C, K.D))
    dt = K.dt if K.dt not in (None, True) else 0.0
    if dt:
        from scipy.linalg import expm

        n, m = B_L.shape
        E = expm(np.block([[A_L, B_L], [np.zeros((m, n + m))]]) * dt)
        A_L, B_L = E[:n, :n], E[:n, n:]
    # y = -C_L x (theta_d = 0), u = Ck xk + Dk y
    return np.block([[A_L - B_L @ Dk @ C_L, B_L @ Ck], [-Bk @ C_L, Ak]])


#: Design backoffs (relative to gamma_opt) tried in turn when the controller at the
#: method's own backoff destabilizes the robot with all its modes. A near-optimal
#: controller has high gain at the flexible modes the design model leaves out; on the
#: paper's unit weights the controllers at 0.1 % (Riccati) and 0.5 % (LMI) above
#: gamma_opt give loops with the 4-mode robot that are unstable, those at 2 % stable.
SPILLOVER_BACKOFFS = (0.02, 0.1, 0.5)


def robot_loop_table(robot, K, theta0=THETA_STAR):
    """Pole table (:func:`poles_table`, discrete: :func:`discrete_poles_table`) of the
    loop of K with the linearized ``robot`` (:func:`robot_loop_matrix`)."""
    A = robot_loop_matrix(robot, K, theta0)
    dt = K.dt if K.dt not in (None, True) else 0.0
    return discrete_poles_table(A, dt) if dt else poles_table(A)


def _loop_measure(t):
    return t["spectral_radius"] if "spectral_radius" in t else t["spectral_abscissa"]


def spillover_backoff(P, res, robot, theta0=THETA_STAR, backoffs=SPILLOVER_BACKOFFS):
    """The controller of ``res``'s method at the smallest backoff whose loop with ``robot``
    (all its modes) is stable.

    Parameters
    ----------
    P : GeneralizedPlant
        The design plant of ``res``.
    res : HinfResult
        The optimal design (at the method's own backoff).
    robot : MacroMicroManipulator
        The robot the controller must stabilize (more modes than the design model).
    backoffs : sequence of float
        Relative backoffs above ``res.gamma_opt`` tried in turn.

    Returns
    -------
    (HinfResult, dict or None)
        ``res`` itself and None when its loop is stable; otherwise the first redesign
        whose loop is stable (or ``res`` when none is) and a record: ``tried`` (backoff,
        gamma_design, stable, measure: spectral abscissa or radius, for each controller
        tried, ``res``'s first), ``backoff`` (the one used, None when none stabilized).
    """
    import lmihinf

    t = robot_loop_table(robot, res.K, theta0)
    if t["stable"]:
        return res, None
    g_opt = float(res.gamma_opt)
    tried = [dict(backoff=float(res.gamma_design) / g_opt - 1.0, gamma_design=float(res.gamma_design),
                  stable=False, measure=_loop_measure(t))]
    for b in backoffs:
        r = lmihinf.hinfsyn(P, method=res.method, gamma=(1.0 + b) * g_opt)
        t = robot_loop_table(robot, r.K, theta0)
        tried.append(dict(backoff=float(b), gamma_design=float(r.gamma_design), stable=bool(t["stable"]),
                          measure=_loop_measure(t)))
        if t["stable"]:
            return r, dict(tried=tried, backoff=float(b), robot_modes=int(robot.n_modes))
    return res, dict(tried=tried, backoff=None, robot_modes=int(robot.n_modes))


def result_summary(res):
    """The JSON-able summary of one HinfResult (method, gammas, order, verification, times)."""
    st = dict(res.stats) if res.stats else {}
    times = st.get("times") if isinstance(st.get("times"), dict) else {}
    times = {str(k): float(v) for k, v in times.items() if isinstance(v, (int, float, np.floating))}
    return dict(method=res.method, gamma_opt=float(res.gamma_opt), gamma_achieved=float(res.gamma),
                gamma_design=float(res.gamma_design), controller_order=int(res.K.nstates),
                verification=res.verification.summary(), verified=bool(res.verification.passed),
                status=str(st.get("status", st.get("solver_status", ""))), times=times)



@dataclass(frozen=True)
class Design:
    """One design of the paper's plant, with its cross-check.

    Attributes
    ----------
    plant : GeneralizedPlant
        The weighted plant (sampled when ``sample_time`` was given).
    result : HinfResult
        The controller of ``method``.
    results : dict
        HinfResult by method (both when cross-checked and both succeeded).
    crosscheck : CrosscheckReport or None
        :func:`lmihinf.crosscheck` on the plant (None without cross-check).
    weights : dict
        The merged channel weights.
    method : str
    sample_time : float or None
    theta0 : tuple
    times : dict
        Seconds: ``plant``, ``synthesis_<method>``, ``spillover``.
    spillover : dict or None
        The record of :func:`spillover_backoff` when the controller at the method's own
        backoff destabilized ``robot_check`` (None otherwise).

    Notes
    -----
    ``d["plant"]``, ``d["result"]``, ``d["results"]`` and ``d["report"]`` (the JSON-able
    :meth:`to_dict`) give the mapping access of the earlier dict return value.
    """

    plant: object
    result: object
    results: dict
    crosscheck: object
    weights: dict
    method: str
    sample_time: float | None
    theta0: tuple
    times: dict = field(default_factory=dict)
    spillover: dict | None = None

    @property
    def gamma_lmi(self):
        return float(self.results["lmi"].gamma_opt) if "lmi" in self.results else None

    @property
    def gamma_riccati(self):
        return float(self.results["riccati"].gamma_opt) if "riccati" in self.results else None

    @property
    def gap(self):
        """Relative gap of the two optima (:attr:`CrosscheckReport.gap`), None without both."""
        return None if self.crosscheck is None else self.crosscheck.gap

    @property
    def errors(self):
        """Message of the cross-checking method when it failed, by method."""
        if self.crosscheck is None:
            return {}
        return {o.method: f"{o.error}: {o.message}" for o in self.crosscheck.outcomes if o.result is None}

    def closed_loop_table(self):
        cl = self.result.closed_loop
        return poles_table(cl.A) if not self.plant.dt else discrete_poles_table(cl.A, self.plant.dt)

    def to_dict(self):
        """The JSON-able design report (the layout of ``report.json``'s design sections)."""
        P = self.plant
        return dict(weights=self.weights, sample_time=self.sample_time, method=self.method,
                    theta0=list(self.theta0), plant=dict(nx=P.nx, nw=P.nw, nu=P.nu, nz=P.nz, ny=P.ny, dt=P.dt),
                    designs={m: result_summary(r) for m, r in self.results.items()}, errors=self.errors,
                    times=dict(self.times), gamma_lmi=self.gamma_lmi, gamma_riccati=self.gamma_riccati,
                    gamma_achieved=float(self.result.gamma), gap=self.gap, closed_loop=self.closed_loop_table(),
                    spillover=self.spillover)

    def __getitem__(self, key):
        if key == "report":
            return self.to_dict()
        if key in ("plant", "result", "results"):
            return getattr(self, key)
        raise KeyError(key)


def design(weights=None, *, method="lmi", sample_time=None, crosscheck=True, robot=None, theta0=THETA_STAR,
           robot_check=None):
    """Design (and cross-check) one controller for the paper's plant.

    Parameters
    ----------
    weights : dict, optional
        Per-group weights (see :data:`WEIGHT_GROUPS`) merged over :data:`DEFAULT_WEIGHTS`;
        pass :data:`PAPER_WEIGHTS` for the paper's unit weights.
    method : {"lmi", "riccati"}
        Method of the returned controller.
    sample_time : float, optional
        Design on the ZOH-sampled plant ``P.sample(sample_time)`` (a discrete controller).
    crosscheck : bool
        Also run the other method (:func:`lmihinf.crosscheck`) and report both gammas and
        their gap.
    robot : MacroMicroManipulator, optional
        Design model (default: 2 modes, cached).
    theta0 : (3,) tuple
        Linearization point.
    robot_check : MacroMicroManipulator, optional
        A robot with more modes (the simulation model): when the controller's loop with
        it is unstable, the controller is rebuilt at the backoffs of
        :data:`SPILLOVER_BACKOFFS` (:func:`spillover_backoff`; ``Design.spillover``).

    Returns
    -------
    Design
        Also indexable as the earlier dict: ``d["result"].K``, ``d["report"]``.

    Raises
    ------
    LmihinfError
        The method of the returned controller failed (the cross-checking method's failure
        is recorded in ``errors`` instead).
    """
    import lmihinf
    from ..models import paper_plant

    if method not in ("lmi", "riccati"):
        raise DimensionError(f"method: expected 'lmi' or 'riccati', found {method!r}")
    w = check_weights(weights)
    model = robot if robot is not None else manipulator_model(2)
    t0 = time.perf_counter()
    P = paper_plant(model, theta0=theta0, weights=w)
    if sample_time is not None:
        P = P.sample(sample_time)
    times = dict(plant=time.perf_counter() - t0)
    report = None
    if crosscheck:
        report = lmihinf.crosscheck(P)
        # the returned method first (the order of the report's tables)
        outcomes = sorted(report.outcomes, key=lambda o: o.method != method)
        results = {o.method: o.result for o in outcomes if o.result is not None}
        times.update({f"synthesis_{o.method}": o.seconds for o in report.outcomes})
        if method not in results:
            o = report.lmi if method == "lmi" else report.riccati
            raise LmihinfError(f"design by the {method} method failed: {o.error}: {o.message}")
    else:
        t1 = time.perf_counter()
        results = {method: lmihinf.hinfsyn(P, method=method)}
        times[f"synthesis_{method}"] = time.perf_counter() - t1
    spill = None
    if robot_check is not None:
        t1 = time.perf_counter()
        res, spill = spillover_backoff(P, results[method], robot_check, theta0)
        results = dict(results, **{method: res})
        times["spillover"] = time.perf_counter() - t1
    return Design(plant=P, result=results[method], results=results, crosscheck=report, weights=w, method=method,
                  sample_time=sample_time, theta0=tuple(theta0), times=times, spillover=spill)
