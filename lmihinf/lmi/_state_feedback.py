r"""State-feedback H-infinity synthesis by one LMI: a static gain ``u = F x``.

Continuous time (Boyd, El Ghaoui, Feron and Balakrishnan 1994, Sec. 7.5.1; the
bounded-real lemma with ``Y = P^{-1}``, ``W = F Y``):

.. math::

    \begin{bmatrix} A Y + Y A^T + B_2 W + W^T B_2^T & B_1 & (C_1 Y + D_{12} W)^T \\
      B_1^T & -\gamma I & D_{11}^T \\ C_1 Y + D_{12} W & D_{11} & -\gamma I \end{bmatrix}
    < 0, \qquad Y > 0;

discrete time (congruence ``diag(Y, Y, I, I)`` of the discrete bounded-real lemma):

.. math::

    \begin{bmatrix} Y & A Y + B_2 W & B_1 & 0 \\ * & Y & 0 & (C_1 Y + D_{12} W)^T \\
      * & * & \gamma I & D_{11}^T \\ * & * & * & \gamma I \end{bmatrix} > 0.

``min gamma`` is one SDP; the gain is taken at ``(1 + lmi_backoff) gamma_opt`` from
the most interior point (largest margin, bounded variables), ``F = W Y^{-1}`` by a
linear solve, and verified like every controller.
"""

from __future__ import annotations

import time
import warnings

import cvxpy as cp
import numpy as np

from .._errors import DimensionError, InfeasibleError, NumericalWarning, SolverError, VerificationError
from .._result import HinfResult, verify_controller
from .._settings import DEFAULT_SETTINGS, Settings
from ..regions import as_region
from ._linalg import min_eig
from ._scaling import initial_scaling
from ._solve import solve

__all__ = ["hinfsyn_state_feedback"]

_BACKOFF_ESCALATION = (1.0, 4.0, 16.0, 64.0)


def _lmi(b, dt, Y, W, g, bmat, eye, zeros):
    A, B1, B2, C1, D11, D12 = b["A"], b["B1"], b["B2"], b["C1"], b["D11"], b["D12"]
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    CY = C1 @ Y + D12 @ W
    if dt > 0:
        AY = A @ Y + B2 @ W
        return bmat([[Y, AY, B1, zeros((n, nz))],
                     [AY.T, Y, zeros((n, nw)), CY.T],
                     [B1.T, zeros((nw, n)), g * eye(nw), D11.T],
                     [zeros((nz, n)), CY, D11, g * eye(nz)]])
    AY = A @ Y + B2 @ W
    return bmat([[AY + AY.T, B1, CY.T], [B1.T, -g * eye(nw), D11.T], [CY, D11, -g * eye(nz)]])


def _region_lmis(b, Y, W, blocks):
    """Chilali-Gahinet 1996, Thm 2.2 with ``P = Y``, ``A P = A Y + B2 W``: each ``< 0``."""
    AY = b["A"] @ Y + b["B2"] @ W
    return [cp.kron(L, Y) + cp.kron(M, AY) + cp.kron(M.T, AY.T) for L, M in blocks]


def _solve(b, dt, settings, gamma=None, rho=None, region_blocks=()):
    """min gamma (gamma None) or the max-margin point at gamma, on scaled blocks."""
    t0 = time.perf_counter()
    n, nu = b["A"].shape[0], b["B2"].shape[1]
    Y = cp.Variable((n, n), symmetric=True)
    W = cp.Variable((nu, n))
    sym = lambda E: 0.5 * (E + E.T)  # noqa: E731
    if gamma is None:
        g = cp.Variable()
        M = _lmi(b, dt, Y, W, g, cp.bmat, np.eye, np.zeros)
        cons = [M >> 0 if dt > 0 else M << 0, Y >> 0]
        cons += [sym(E) << 0 for E in _region_lmis(b, Y, W, region_blocks)]
        prob = cp.Problem(cp.Minimize(g), cons)
    else:
        g = gamma
        t = cp.Variable()
        M = _lmi(b, dt, Y, W, g, cp.bmat, np.eye, np.zeros)
        d = M.shape[0]
        cons = [M >> t * np.eye(d) if dt > 0 else M << -t * np.eye(d), Y >> t * np.eye(n),
                cp.trace(Y) <= rho, cp.norm(cp.vec(W, order="F"), 2) <= 10.0 * rho]
        cons += [sym(E) << -t * np.eye(E.shape[0]) for E in _region_lmis(b, Y, W, region_blocks)]
        prob = cp.Problem(cp.Maximize(t), cons)
    info = solve(prob, settings, build_time=time.perf_counter() - t0)
    if Y.value is None:
        return None, None, None, info
    gv = float(g.value) if gamma is None else float(gamma)
    return gv, 0.5 * (Y.value + Y.value.T), W.value, info


def hinfsyn_state_feedback(P, gamma=None, settings=DEFAULT_SETTINGS, *, region=None):
    """H-infinity state feedback ``u = F x`` by the bounded-real-lemma LMI.

    Parameters
    ----------
    P : GeneralizedPlant
        Its ``C2, D21, D22`` are ignored: the controller measures the full state.
    gamma : float, optional
        None: optimal design (gain at ``(1 + lmi_backoff) gamma_opt``); a number: a gain
        with ``||Tzw||_inf < gamma`` or :class:`InfeasibleError`.
    settings : Settings
    region : lmihinf.regions.Region or (L, M), optional
        The poles of ``A + B2 F`` in this region (Chilali-Gahinet 1996, Thm 2.2 with
        the same ``Y``: gamma is then an upper bound of the constrained optimum); the
        eigenvalues are checked after the design.

    Returns
    -------
    HinfResult
        ``K`` is a static gain: a ``control.StateSpace`` with no states, ``nx`` inputs
        (the plant state) and ``nu`` outputs, ``D = F``. ``plant`` and ``closed_loop``
        refer to the full-state plant ``P.replace(C2=I, D21=0, D22=0)`` the gain was
        verified on (``closed_loop`` is ``A + B2 F, B1, C1 + D12 F, D11``).
        ``certificate`` holds ``Y`` (the LMI variable, ``P_lyap = Y^{-1}`` up to the
        gamma scaling) and ``F``.

    Raises
    ------
    DimensionError, InfeasibleError, SolverError, VerificationError
    """
    from ..plant import GeneralizedPlant

    if not isinstance(P, GeneralizedPlant):
        raise DimensionError(f"P: expected a lmihinf.GeneralizedPlant, found {type(P).__name__}")
    if not isinstance(settings, Settings):
        raise DimensionError(f"settings: expected a lmihinf.Settings, found {type(settings).__name__}")
    if gamma is not None and (isinstance(gamma, bool) or not np.isfinite(gamma) or not gamma > 0):
        raise DimensionError(f"gamma: expected None or a finite number > 0, found {gamma!r}")
    import control

    from ..analysis import check_assumptions

    t_start = time.perf_counter()
    n = P.nx
    Psf = P.replace(C2=np.eye(n), D21=np.zeros((n, P.nw)), D22=np.zeros((n, P.nu)), y_names=None)
    rep = check_assumptions(Psf, settings=settings)
    if not rep["stabilizable"].passed:
        raise InfeasibleError(f"no stabilizing state feedback exists: {rep['stabilizable'].name} fails: "
                              f"{rep['stabilizable'].details}")
    sc = initial_scaling(Psf.blocks, P.dt)
    bs = sc.apply(Psf.blocks)
    reg = None if region is None else as_region(region)
    blocks = () if reg is None else reg.scaled(sc.alpha).blocks
    stats = dict(solves=[], method="lmi_state_feedback")
    gs, Ys, Ws, info = _solve(bs, P.dt, settings, region_blocks=blocks)
    stats["solves"].append(dict(phase="min_gamma", status=info.status, iterations=info.iterations,
                                build=info.build_time, solve=info.solve_time))
    if gs is None:
        if info.infeasible:
            where = "" if reg is None else f" with region {reg.name}"
            raise InfeasibleError(f"the state-feedback LMI is infeasible{where} (status {info.status!r})")
        raise SolverError(f"the state-feedback SDP returned no solution (status {info.status!r})",
                          status=info.status)
    gamma_opt = gs / sc.gamma_factor
    stats["gamma_opt_status"] = info.status
    if gamma is not None and not gamma > gamma_opt:
        raise InfeasibleError(f"gamma={gamma:.10g} is not above the optimum gamma_opt={gamma_opt:.10g} "
                              "of the state-feedback LMI")
    notes = [] if info.ok else [f"gamma_opt is an estimate: the SDP ended {info.status!r}"]
    rho = 10.0 * np.trace(Ys) + n
    last = None
    for f in _BACKOFF_ESCALATION if gamma is None else (None,):
        gd = float(gamma) if f is None else (1.0 + f * settings.lmi_backoff) * gamma_opt
        _, Yd, Wd, info = _solve(bs, P.dt, settings, gamma=gd * sc.gamma_factor, rho=rho, region_blocks=blocks)
        stats["solves"].append(dict(phase="margin", status=info.status, iterations=info.iterations,
                                    build=info.build_time, solve=info.solve_time, gamma=gd))
        # an interior point only: the gain is verified independently below, so an
        # 'optimal_inaccurate' point with Y > 0 is tried (a discrete design in a disk
        # raised SolverError on one, which msfsyn designed; tests/test_mixed.py)
        if info.status not in ("optimal", "optimal_inaccurate") or Yd is None or not min_eig(Yd) > 0:
            last = SolverError(f"the state-feedback margin SDP at gamma={gd:.10g} ended {info.status!r}",
                               status=info.status)
            notes.append(f"margin SDP failed at gamma {gd:.10g} ({info.status})")
            continue
        Fs = np.linalg.solve(Yd.T, Wd.T).T  # F = W Y^{-1}
        F = sc.controller_back(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((P.nu, 0)), Fs)[3]
        K = control.ss(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((P.nu, 0)), F, P.dt)
        CL, ver, t_ver = verify_controller(Psf, K, gd, settings, notes=tuple(notes))
        stats["verify"] = stats.get("verify", 0.0) + t_ver
        if reg is not None:
            worst = reg.worst(np.linalg.eigvals(np.asarray(CL.A, float)))
            stats["region"] = dict(name=reg.name, worst_pole=worst["pole"], value=worst["value"], ok=worst["inside"])
        if ver.passed and (reg is None or stats["region"]["ok"]):
            stats["build"] = sum(s["build"] for s in stats["solves"])
            stats["solve"] = sum(s["solve"] for s in stats["solves"])
            stats["total"] = time.perf_counter() - t_start
            if notes:
                warnings.warn("state-feedback LMI recovered: " + "; ".join(notes), NumericalWarning,
                              stacklevel=2)
            Y = sc.certificate_back(Yd, "R")
            return HinfResult(K=K, gamma=float(ver.hinf_norm), gamma_opt=float(gamma_opt), closed_loop=CL,
                              method="lmi", certificate=dict(Y=Y, F=F), verification=ver, stats=stats,
                              plant=Psf, gamma_design=gd)
        last = VerificationError(f"the state-feedback gain failed verification: {ver.summary()}"
                                 + (f"; region {stats['region']}" if reg is not None else ""), ver)
        notes.append(f"verification failed at gamma {gd:.10g}")
    raise last
