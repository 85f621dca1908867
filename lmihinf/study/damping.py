"""Certified damping of the manipulator: H-infinity design with a pole region.

:func:`damped_design` designs the paper's controller (:func:`lmihinf.models.paper_plant`,
:data:`lmihinf.job.DEFAULT_WEIGHTS`) with the closed-loop poles of the design model in
``Sector(min_damping) & Disk(0, max_pole_speed)`` (:func:`lmihinf.mixed_syn`, the
H-infinity objective only). The paper plant treats the flexible modes as exogenous
signals, so a region on ``F_l(P, K)`` says nothing about them; the design is made on
:func:`modal_design_plant` (the same channels, the design model's modes as states), whose
closed loop is the 2-mode robot loop. It reports, next to the unconstrained design, the
minimum damping and the fastest pole of

* the paper plant's closed loop ``F_l(P, K)``,
* the linearized 2-mode robot in loop with K (:func:`lmihinf.job.robot_loop_matrix`, an
  independent construction: certified by the region when ``modal=True``),
* the 4-mode simulation model in loop with K (not certified: modes 3-4 are unmodelled).

If ``min_damping`` is infeasible, :func:`largest_feasible_damping` bisects for the
largest feasible value. :func:`tradeoff_sweep` gives gamma against the damping bound and
against the pole-speed bound; :func:`plot_tradeoff` and :func:`plot_pole_map` draw them
(matplotlib imported lazily).
"""

from __future__ import annotations

import numpy as np

from .._errors import InfeasibleError, SolverError

__all__ = ["damped_design", "modal_design_plant", "largest_feasible_damping", "tradeoff_sweep", "plot_tradeoff", "plot_pole_map",
           "region_for", "damped_report"]


def region_for(min_damping, max_pole_speed=None):
    """``Sector(min_damping)`` intersected with ``Disk(0, max_pole_speed)`` when given."""
    from .. import regions as R

    reg = R.Sector(min_damping)
    return reg & R.Disk(0.0, max_pole_speed) if max_pole_speed is not None else reg


def modal_design_plant(robot, theta0=None, weights=None):
    """The paper's plant with the design model's flexible modes put back as states.

    :func:`lmihinf.models.paper_plant` treats the modes as exogenous (``w_q = [q; dq]``,
    weighted). Here the state is ``[x_r; x_f]`` with the linearization's blocks
    (``damping=True``: viscous joint friction and modal damping, as in
    :func:`lmihinf.job.robot_loop_matrix`): ``A = [[A11, A12], [A21, A22]]``,
    ``B2 = [B_theta; B_q]``; the exogenous and regulated channels are the paper plant's
    (``B1 = [B1_P; 0]``, ``C1 = [C1_P, 0]``, ``C2 = [C2_P, 0]``, encoders see theta
    only), so ``w_q`` stays an additive uncertainty channel on top of the nominal modes.
    Its closed loop with K is the robot loop of ``robot_loop_matrix(robot, K)``; a pole
    region on it certifies the damping of the flexible modes of the design model.
    """
    from ..job import THETA_STAR, _check_weights
    from ..models import paper_plant
    from ..models._paper_plant import paper_partition

    theta0 = THETA_STAR if theta0 is None else theta0
    P = paper_plant(robot, theta0=theta0, weights=_check_weights(weights))
    part = paper_partition(robot, np.asarray(theta0, float), damping=True)
    nf = part.A22.shape[0]
    A = np.block([[part.A11, part.A12], [part.A21, part.A22]])
    return P.replace(A=A, B1=np.vstack([P.B1, np.zeros((nf, P.nw))]), B2=np.vstack([part.B_theta, part.B_q]),
                     C1=np.hstack([P.C1, np.zeros((P.nz, nf))]), C2=np.hstack([P.C2, np.zeros((P.ny, nf))]))


def _pole_summary(A):
    ev = np.linalg.eigvals(np.asarray(A, float))
    wn = np.abs(ev)
    zeta = np.where(wn > 0, -ev.real / np.where(wn > 0, wn, 1.0), 1.0)
    return dict(min_damping=float(zeta.min()), fastest=float(wn.max()), stable=bool(np.all(ev.real < 0)),
                poles=ev)


def _loops(K, P, robot_d, robot_s):
    from ..job import robot_loop_matrix

    out = dict(design_closed_loop=_pole_summary(P.lft(K).A),
               robot_design_model=_pole_summary(robot_loop_matrix(robot_d, K)))
    if robot_s is not None:
        out["robot_simulation_model"] = _pole_summary(robot_loop_matrix(robot_s, K))
    return out


def _design(P, min_damping, max_pole_speed, settings):
    from ..lmi._mixed import mixed_syn

    return mixed_syn(P, hinf=(None, None), region=region_for(min_damping, max_pole_speed), settings=settings)


def largest_feasible_damping(P, lo=0.0, hi=0.1, *, max_pole_speed=None, tol=5e-3, settings=None):
    """Bisect for the largest min damping (in [lo, hi]) with a verified design.

    Returns
    -------
    (float, MixedResult or None)
        The largest feasible value found (``lo`` if none above it) and its design.
    """
    best = None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        try:
            best, lo = _design(P, mid, max_pole_speed, settings), mid
        except (InfeasibleError, SolverError):
            hi = mid
    return lo, best


def damped_design(min_damping=0.1, max_pole_speed=None, *, weights=None, robot=None, sim_modes=4, modal=True,
                  settings=None, robot_sim=None):
    """Design with the damping region, and compare with the unconstrained design.

    Parameters
    ----------
    min_damping : float
        Required damping ratio of every closed-loop pole of the design model.
    max_pole_speed : float, optional
        Bound on |s| of the closed-loop poles (rad/s).
    weights : dict, optional
        Channel weights over :data:`lmihinf.job.DEFAULT_WEIGHTS`.
    robot : MacroMicroManipulator, optional
        Design model (default 2 modes).
    sim_modes : int or None
        Modes of the simulation model for the comparison (None: skip).
    robot_sim : MacroMicroManipulator, optional
        The simulation model itself, already derived (then ``sim_modes`` is ignored).
    modal : bool
        True (default): design on :func:`modal_design_plant` (the region then certifies
        the robot loop of the design model, flexible modes included); False: on the
        paper plant (the region constrains ``F_l(P, K)`` only).

    Returns
    -------
    dict
        ``plant`` (paper plant), ``design_plant`` (the plant designed on),
        ``unconstrained`` (HinfResult of ``hinfsyn(P, method="lmi")`` on the paper plant),
        ``damped`` (MixedResult), ``min_damping_used`` (the requested value, or the
        largest feasible one when it was infeasible), ``requested_feasible``, and
        ``loops`` (per design, per model: min damping, fastest pole, stability).
    """
    import lmihinf

    from ..job import _check_weights, _robot
    from ..models import paper_plant

    robot_d = robot if robot is not None else _robot(2)
    robot_s = robot_sim if robot_sim is not None else (_robot(sim_modes) if sim_modes else None)
    P = paper_plant(robot_d, weights=_check_weights(weights))
    Pm = modal_design_plant(robot_d, weights=weights) if modal else P
    free = lmihinf.hinfsyn(P, method="lmi")
    used, feasible = float(min_damping), True
    try:
        res = _design(Pm, min_damping, max_pole_speed, settings)
    except (InfeasibleError, SolverError):
        feasible = False
        used, res = largest_feasible_damping(Pm, 0.0, min_damping, max_pole_speed=max_pole_speed, settings=settings)
        if res is None:
            raise
    return dict(plant=P, design_plant=Pm, unconstrained=free, damped=res, min_damping_used=used,
                min_damping_requested=float(min_damping),
                requested_feasible=feasible, max_pole_speed=max_pole_speed,
                loops=dict(unconstrained=_loops(free.K, P, robot_d, robot_s), damped=_loops(res.K, P, robot_d, robot_s)))


def damped_report(d):
    """The JSON-ready summary of a :func:`damped_design` result (the job's ``damped_design``)."""
    h = d["damped"].objectives["hinf"]
    reg = d["damped"].objectives.get("region", {})
    loops = {which: {model: dict(min_damping=v["min_damping"], fastest=v["fastest"], stable=v["stable"])
                     for model, v in models.items()} for which, models in d["loops"].items()}
    return dict(region=str(region_for(d["min_damping_used"], d["max_pole_speed"])),
                min_damping_requested=d.get("min_damping_requested", d["min_damping_used"]),
                min_damping_used=d["min_damping_used"], requested_feasible=d["requested_feasible"],
                max_pole_speed=d["max_pole_speed"], gamma=h["value"], gamma_bound=h["bound"],
                gamma_unconstrained=float(d["unconstrained"].gamma), region_value=reg.get("value"),
                verified=bool(d["damped"].passed), controller_order=int(d["damped"].K.nstates), loops=loops)


def tradeoff_sweep(P, dampings=(0.0, 0.05, 0.1, 0.2, 0.3), speeds=(None,), settings=None):
    """gamma of designs on a grid of (min damping, pole-speed bound); infeasible -> nan.

    Returns
    -------
    list of dict
        ``min_damping``, ``max_pole_speed``, ``gamma`` (verified), ``gamma_bound``, ``feasible``.
    """
    rows = []
    for r in speeds:
        for z in dampings:
            try:
                res = _design(P, z, r, settings)
                h = res.objectives["hinf"]
                rows.append(dict(min_damping=z, max_pole_speed=r, gamma=h["value"], gamma_bound=h["bound"],
                                 feasible=True))
            except (InfeasibleError, SolverError):
                rows.append(dict(min_damping=z, max_pole_speed=r, gamma=float("nan"), gamma_bound=float("nan"),
                                 feasible=False))
    return rows


def plot_tradeoff(rows, path=None):
    """gamma against the damping bound, one line per pole-speed bound. Returns the figure."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    for r in sorted({row["max_pole_speed"] for row in rows}, key=lambda v: np.inf if v is None else v):
        sel = [row for row in rows if row["max_pole_speed"] == r]
        ax.plot([s["min_damping"] for s in sel], [s["gamma"] for s in sel], "o-",
                label="no speed bound" if r is None else f"|s| < {r:g} rad/s")
    ax.set_xlabel("enforced minimum damping")
    ax.set_ylabel("verified gamma (H-infinity)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_pole_map(poles, region=None, path=None, *, extent=None):
    """Closed-loop poles (dict label -> array) with the region's boundary drawn."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4))
    allp = np.concatenate([np.asarray(p) for p in poles.values()])
    lim = extent or 1.1 * float(np.max(np.abs(allp)))
    if region is not None:
        x, y = np.meshgrid(np.linspace(-lim, 0.1 * lim, 300), np.linspace(-lim, lim, 300))
        v = region.value((x + 1j * y).ravel()).reshape(x.shape)
        ax.contourf(x, y, v, levels=[-np.inf, 0.0], colors=["#cde"], alpha=0.7)
        ax.contour(x, y, v, levels=[0.0], colors="k", linewidths=0.8)
    for (label, p), m in zip(poles.items(), "xo+^"):
        ax.plot(np.real(p), np.imag(p), m, label=label, mfc="none")
    ax.set_xlim(-lim, 0.1 * lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("Re s")
    ax.set_ylabel("Im s")
    ax.set_title(region.name if region is not None else "closed-loop poles", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
