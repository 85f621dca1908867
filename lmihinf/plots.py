"""Figures of the manipulator study (the paper's Figs. 5-7 and a singular-value plot).

matplotlib is imported only inside these functions, through the object-oriented
``Figure`` API with the Agg canvas, so that no display or pyplot state is needed and the
core library never imports matplotlib.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_joints", "plot_modes", "plot_torques", "plot_singular_values", "sigma_response",
           "save_figures"]

_REF_STYLE = dict(color="k", ls="--", lw=1.0)


def _new_figure(width, height):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _fixed_margins(fig, hspace=0.35, wspace=0.22, top=0.5):
    """Margins fixed in inches (label, tick and title room) instead of a layout engine.

    matplotlib's constrained layout measured every tick label's extent on every draw:
    about half of the figures' wall time (``benchmarks/results/manipulator.json``,
    phase ``figures``).
    """
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=0.95 / w, right=1 - 0.2 / w, bottom=0.5 / h, top=1 - top / h, hspace=hspace,
                        wspace=wspace)


def _figure(nrows, height_per_row=1.9, width=8.0, hspace=0.25, top=0.5):
    fig = _new_figure(width, 0.8 + height_per_row * nrows)
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    _fixed_margins(fig, hspace=hspace, top=top)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig, axes


def _transient_limits(t, y, t_from):
    """y-limits that show the signal after t_from in full (the transient is clipped)."""
    tail = y[t >= t_from] if np.any(t >= t_from) else y
    lo, hi = float(np.min(tail)), float(np.max(tail))
    pad = 0.15 * max(hi - lo, 1e-12)
    return lo - pad, hi + pad


def plot_joints(sim, title="Joint angles and references (paper Fig. 5)"):
    """Fig. 5: each joint angle against its reference.

    Parameters
    ----------
    sim : lmihinf.sim.SimulationResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    nj = sim.theta.shape[1]
    fig, axes = _figure(nj)
    for i, ax in enumerate(axes):
        ax.plot(sim.t, sim.theta[:, i], color=f"C{i}", lw=1.4, label=fr"$\theta_{i + 1}$")
        ax.plot(sim.t, sim.theta_ref[:, i], label=fr"$\theta_{{{i + 1}d}}$", **_REF_STYLE)
        ax.set_ylabel(fr"$\theta_{i + 1}$ [rad]")
        ax.legend(loc="upper right", fontsize=8, ncol=2)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    return fig


def plot_modes(sim, t_zoom=None, title="Flexible modes of link 1 (paper Fig. 6)"):
    """Fig. 6: the modal coordinates q_i(t), with an inset-free zoom on the tail.

    Parameters
    ----------
    sim : lmihinf.sim.SimulationResult
    t_zoom : float, optional
        When given, a second column shows ``t >= t_zoom`` on its own scale (the decayed
        modes and the noise-driven residual).
    """
    nm = sim.q.shape[1]
    if nm == 0:
        fig, axes = _figure(1)
        axes[0].text(0.5, 0.5, "rigid model: no flexible modes", ha="center", transform=axes[0].transAxes)
        return fig
    ncols = 1 if t_zoom is None else 2
    fig = _new_figure(8.0 if ncols == 1 else 11.0, 0.8 + 1.7 * nm)
    axes = fig.subplots(nm, ncols, squeeze=False, sharex="col")
    _fixed_margins(fig, hspace=0.25)
    for i in range(nm):
        ax = axes[i, 0]
        ax.plot(sim.t, sim.q[:, i], color=f"C{i}", lw=1.2)
        ax.set_ylabel(fr"$q_{i + 1}$")
        ax.grid(True, alpha=0.3)
        if ncols == 2:
            m = sim.t >= t_zoom
            az = axes[i, 1]
            az.plot(sim.t[m], sim.q[m, i], color=f"C{i}", lw=0.9)
            az.grid(True, alpha=0.3)
            az.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    axes[-1, 0].set_xlabel("time [s]")
    if ncols == 2:
        axes[0, 1].set_title(f"zoom: t >= {t_zoom:g} s", fontsize=9)
        axes[-1, 1].set_xlabel("time [s]")
    fig.suptitle(title)
    return fig


def plot_torques(sim, t_zoom=None, title="Joint torques (paper Fig. 7)"):
    """Fig. 7: the joint torques; with ``t_zoom`` the y-range shows ``t >= t_zoom`` in full
    and the initial transient's peak is written in the legend."""
    nj = sim.tau.shape[1]
    fig, axes = _figure(nj)
    for i, ax in enumerate(axes):
        peak = float(np.max(np.abs(sim.tau[:, i]))) if sim.tau.size else 0.0
        ax.plot(sim.t, sim.tau[:, i], color=f"C{i}", lw=0.9, label=fr"$\tau_{i + 1}$ (peak |$\tau$| = {peak:.3g} N m)")
        if t_zoom is not None and np.any(sim.t >= t_zoom) and peak > 0:
            ax.set_ylim(*_transient_limits(sim.t, sim.tau[:, i], t_zoom))
        ax.set_ylabel(fr"$\tau_{i + 1}$ [N m]")
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    if t_zoom is not None:
        title += f"  (y-range of t >= {t_zoom:g} s; the initial transient is clipped)"
    fig.suptitle(title, fontsize=10 if t_zoom is not None else 12)
    return fig


def sigma_response(sys, omega):
    """Singular values of ``sys(j omega)`` (continuous) or ``sys(exp(j omega dt))`` (discrete).

    Parameters
    ----------
    sys : control.StateSpace
    omega : (N,) ndarray
        Frequencies in rad/s.

    Returns
    -------
    (N, min(p, m)) ndarray
        Singular values, largest first.
    """
    A, B, C, D = (np.asarray(M, float) for M in (sys.A, sys.B, sys.C, sys.D))
    dt = sys.dt if sys.dt not in (None, True) else 0.0
    n = A.shape[0]
    # Hessenberg form makes each frequency point an O(n^2) solve (Laub 1981)
    from scipy.linalg import hessenberg

    H, Q = hessenberg(A, calc_q=True)
    Bh, Ch = Q.T @ B, C @ Q
    out = np.empty((omega.size, min(C.shape[0], B.shape[1])))
    for k, w in enumerate(omega):
        s = np.exp(1j * w * dt) if dt else 1j * w
        G = D + Ch @ np.linalg.solve(s * np.eye(n) - H, Bh)
        out[k] = np.linalg.svd(G, compute_uv=False)
    return out


def plot_singular_values(designs, omega=None, title="Closed-loop singular values against gamma"):
    """Singular values of each closed loop ``T_zw`` with its achieved gamma as a line.

    Parameters
    ----------
    designs : list of (label, closed_loop, gamma)
        ``closed_loop`` a control.StateSpace from w to z.
    omega : (N,) ndarray, optional
        Frequencies (rad/s); default 1e-3 ... 1e4 rad/s (up to Nyquist for discrete).
    """
    from matplotlib.ticker import NullFormatter

    fig, axes = _figure(len(designs), height_per_row=3.0, hspace=0.35, top=0.7)
    for ax, (label, cl, gamma) in zip(axes, designs):
        dt = cl.dt if cl.dt not in (None, True) else 0.0
        w = omega if omega is not None else np.logspace(-3, 4 if not dt else np.log10(np.pi / dt), 600)
        sv = sigma_response(cl, w)
        for j in range(sv.shape[1]):
            ax.loglog(w, sv[:, j], color="C0" if j == 0 else "0.7", lw=1.4 if j == 0 else 0.6,
                      label=r"$\bar\sigma(T_{zw})$" if j == 0 else None)
        ax.axhline(gamma, color="C3", ls="--", lw=1.2, label=fr"achieved $\gamma$ = {gamma:.6g}")
        ax.set_ylabel("singular value")
        ax.set_title(label, fontsize=10)
        ax.legend(loc="lower left", fontsize=8)
        lo = max(np.min(sv[:, 0]) / 10, 1e-6 * gamma)
        ax.set_ylim(lo, gamma * 3)
        # no labels on the minor ticks: their mathtext took most of this figure's time
        ax.yaxis.set_minor_formatter(NullFormatter())
    axes[-1].set_xlabel(r"$\omega$ [rad/s]")
    fig.suptitle(title)
    return fig


def save_figures(out_dir, sim=None, designs=None, *, t_zoom=None, prefix=""):
    """Write the study's PNGs into ``out_dir`` and return their file names.

    Parameters
    ----------
    out_dir : path-like
    sim : lmihinf.sim.SimulationResult, optional
        For ``fig5_joints.png``, ``fig6_modes.png``, ``fig7_torques.png``.
    designs : list of (label, closed_loop, gamma), optional
        For ``sigma.png``.
    t_zoom : float, optional
        Start of the post-transient window shown in the zooms.
    """
    from pathlib import Path

    out_dir = Path(out_dir)
    names = []
    figs = []
    if sim is not None:
        figs += [("fig5_joints.png", plot_joints(sim)), ("fig6_modes.png", plot_modes(sim, t_zoom=t_zoom)),
                 ("fig7_torques.png", plot_torques(sim, t_zoom=t_zoom))]
    if designs:
        figs.append(("sigma.png", plot_singular_values(designs)))
    for name, fig in figs:
        fig.savefig(out_dir / (prefix + name))
        names.append(prefix + name)
    return names
