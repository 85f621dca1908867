"""The main job: the paper's manipulator study end to end, as a list of named phases.

:func:`run_manipulator` derives the robot models (cached on disk), designs at
theta* = (0, 0, 0.3) by the LMI method cross-checked by the Riccati method
(:mod:`lmihinf.study.design`), simulates the nonlinear closed loop of the paper's
Section IV (:mod:`lmihinf.sim`) and writes the report, the data and the figures
(:mod:`lmihinf.study.report`, :mod:`lmihinf.plots`). The ``lmihinf manipulator`` command
is a thin wrapper around it.

Every phase is timed and reported on the progress line in one place (:class:`_Pipeline`);
``report["times"]`` has one entry per phase that ran. The compiled simulator's kernels are
compiled by a background process (:class:`lmihinf.sim._warmup.Warmup`) started at the
job's start, so that on a first run the compilation overlaps the designs. Each
simulation runs in a background thread (:mod:`lmihinf.study._sim_worker`) from the moment
its controller is designed, so the default job's simulation overlaps the paper-weights
design and the design figure (``figures_designs``, drawn by the main thread while it
waits); ``compile_wait`` is how long that thread waited for the compilation (~0 on a warm
cache) and ``simulation`` its own wall time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._errors import DimensionError
from .design import PAPER_WEIGHTS, THETA_STAR, check_weights, design, manipulator_model, robot_loop_table
from .report import render_markdown, sim_metrics, summary, write_json

__all__ = ["run_manipulator", "sampling_study", "simulate_job", "SIM_RTOL", "SIM_ATOL", "SIM_RATE_ATOL",
           "SIM_TOLERANCES"]

#: Integrator tolerances of the job's simulations (``simulate``'s own defaults are 1e-5,
#: 1e-7, the rates' atol equal to atol). The errors they give over the first 5 s of the
#: default job against LSODA at rtol 1e-10 are the ``accuracy`` block of
#: ``benchmarks/results/sim_speed.json`` (``compiled@job``); they must stay far below the
#: reported quantities (RMS errors ~1e-2 rad, max |q| 1e-4 .. 1e-2).
#: Why the rates have their own, larger absolute tolerance: with the positions' atol (rad)
#: on the rates (rad/s), the error scale of a micro joint's rate fell to atol at each of
#: its velocity reversals (the 285 rad/s loop mode makes them reverse ~90 times a second,
#: each through the steep friction law), and the step size with it: most steps were
#: limited by that one rate, near half of them at a reversal (an instrumented kernel,
#: see the commit that introduced SIM_RATE_ATOL). A rate error of 30 atol over the
#: 1/30 s of the loop's mid band is a position error of atol; with it the integration
#: takes fewer steps, and rtol 1e-5 instead of 3e-5 keeps the theta and q errors below
#: those of the former 3e-5 / 3e-7 (the measured alternatives:
#: ``benchmarks/results/sim_tolerances.json``). The candidates there that save more than
#: a few per cent of the right-hand sides -- a larger rate tolerance (with or without a
#: tighter rtol), or a larger one on the joint rates alone (per coordinate,
#: ``simulate(rate_atol=array)``) -- are less accurate in the second half of the run,
#: where the report's RMS figures are taken (``max_abs_theta_error_second_half`` against
#: the job's row), so they were not taken.
SIM_RTOL, SIM_ATOL = 1e-5, 3e-7
SIM_RATE_ATOL = 30 * SIM_ATOL
#: ``simulate`` keywords of the job's tolerances.
SIM_TOLERANCES = dict(rtol=SIM_RTOL, atol=SIM_ATOL, rate_atol=SIM_RATE_ATOL)


def simulate_job(robot, K, *, t_final, seed, progress, label):
    """The job's simulation: the paper's scenario (noise of ``seed``) at the job's tolerances."""
    from ..sim import band_limited_noise, simulate

    noise = band_limited_noise(t_final, seed=seed, n_channels=robot.n_joints)
    progress.start(label)
    sim = simulate(robot, K, t_final=t_final, noise=noise, method="auto", progress=progress,
                   **SIM_TOLERANCES)
    return sim


def _sim_message(sim):
    st = sim.stats
    return (f"{st['method']}, {st['segments']} segments, {st['nfev']} evaluations"
            + (", DIVERGED" if sim.diverged else ""))


class _Pipeline:
    """Runs the phases: progress line, wall time into ``times`` under the phase's name."""

    def __init__(self, progress):
        self.progress = progress
        self.times = {}

    def run(self, name, label, fn, message=None, own_progress=False):
        """``fn()`` timed as phase ``name``; ``message(result)`` ends its progress line."""
        t0 = time.perf_counter()
        if label and not own_progress:
            self.progress.start(label)
        out = fn()
        self.times[name] = time.perf_counter() - t0
        if label:
            self.progress.done(message(out) if message is not None else "")
        return out


@dataclass
class _Job:
    """Inputs and products of one run (filled phase by phase)."""

    out: Path
    method: str
    t_final: float
    sim_modes: int
    seed: int
    weights: dict
    paper_weights: bool
    simulate: bool
    sample_time: float | None
    figures: bool
    t_transient: float
    crosscheck: bool
    min_damping: float | None = None
    max_pole_speed: float | None = None
    robot_d: object = None
    robot_s: object = None
    warmup: object = None
    designs: dict = field(default_factory=dict)
    damped: dict | None = None
    sims: dict = field(default_factory=dict)
    files: list = field(default_factory=list)

    @property
    def simulated(self):
        return self.designs["paper_weights" if self.paper_weights else "default"]

    @property
    def region_requested(self):
        return self.min_damping is not None or self.max_pole_speed is not None

    @property
    def simulated_label(self):
        return "damped" if self.damped else "paper_weights" if self.paper_weights else "default"

    @property
    def simulated_K(self):
        """The continuous controller that is simulated (the damped one when requested)."""
        return self.damped["damped"].K if self.damped else self.simulated.result.K


def _save_plant(path, P):
    np.savez(path, **{k: np.asarray(v) for k, v in P.blocks.items()}, dt=np.asarray(P.dt))


def _save_designs(job):
    from .._io import write_controller

    names = dict(default=("plant.npz", "controller.npz"), paper_weights=("plant_paper.npz", "controller_paper.npz"),
                 sampled=("plant_sampled.npz", "controller_sampled.npz"))
    for key, d in job.designs.items():
        plant_file, k_file = names[key]
        _save_plant(job.out / plant_file, d.plant)
        write_controller(job.out / k_file, d.result.K)
        job.files += [plant_file, k_file]
    if job.damped:
        write_controller(job.out / "controller_damped.npz", job.damped["damped"].K)
        job.files.append("controller_damped.npz")


def _design_reports(job):
    """The design sections of the report, with the loops around the linearized robot."""
    out = {}
    for key, d in job.designs.items():
        rep = d.to_dict()
        if key != "sampled":
            rep["robot_loop_design_model"] = robot_loop_table(job.robot_d, d.result.K)
        if job.robot_s is not None:
            rep["robot_loop_simulation_model"] = robot_loop_table(job.robot_s, d.result.K)
        out[key] = rep
    return out


def _assemble(job, times):
    """The report dict (the layout of ``report.json``)."""
    reps = _design_reports(job)
    dd = reps["default"]
    report = dict(gamma_lmi=dd["gamma_lmi"], gamma_riccati=dd["gamma_riccati"], gamma_achieved=dd["gamma_achieved"],
                  gap=dd["gap"], method=job.method, theta_star=list(THETA_STAR),
                  simulated_design=job.simulated_label,
                  default_design=dd, paper_weights_design=reps["paper_weights"])
    if "sampled" in reps:
        report["sampled_design"] = reps["sampled"]
    if job.damped:
        from .damping import damped_report

        report["damped_design"] = damped_report(job.damped)
    for key, sim in job.sims.items():
        ctrl = "continuous" if key == "simulation" else f"discrete, Ts = {job.sample_time:g} s, held (ZOH)"
        report[key] = dict(sim_metrics(sim, job.t_transient), sim_modes=job.sim_modes, seed=job.seed, controller=ctrl)
        if key == "simulation":
            report[key]["design"] = report["simulated_design"]
    if "simulation_sampled" in report:
        rc, rs = np.array(report["simulation"]["rms_error"]), np.array(report["simulation_sampled"]["rms_error"])
        report["sampling_degradation"] = dict(
            sample_time=job.sample_time, gamma_continuous=float(job.simulated.result.gamma),
            gamma_sampled=float(job.designs["sampled"].result.gamma), rms_error_continuous=rc.tolist(),
            rms_error_sampled=rs.tolist(), rms_ratio=(rs / np.where(rc > 0, rc, np.nan)).tolist())
    report["times"] = times
    report["files"] = job.files + ["report.json", "report.md"]
    return report


def _validate(method, t_final, sim_modes, sample_time, min_damping=None, max_pole_speed=None):
    if method not in ("lmi", "riccati"):
        raise DimensionError(f"method: expected 'lmi' or 'riccati', found {method!r}")
    if not (isinstance(t_final, (int, float)) and np.isfinite(t_final) and t_final > 0):
        raise DimensionError(f"t_final: expected a finite number > 0, found {t_final!r}")
    if not isinstance(sim_modes, (int, np.integer)) or not 1 <= sim_modes <= 8:
        raise DimensionError(f"sim_modes: expected an integer in 1..8, found {sim_modes!r}")
    if sample_time is not None and not (np.isfinite(sample_time) and 0 < sample_time < t_final):
        raise DimensionError(f"sample_time: expected 0 < sample_time < t_final, found {sample_time!r}")
    if min_damping is not None and not (isinstance(min_damping, (int, float)) and 0 <= min_damping < 1):
        raise DimensionError(f"min_damping: expected a damping ratio in [0, 1), found {min_damping!r}")
    if max_pole_speed is not None and not (isinstance(max_pole_speed, (int, float)) and np.isfinite(max_pole_speed)
                                           and max_pole_speed > 0):
        raise DimensionError(f"max_pole_speed: expected a finite number > 0 (rad/s), found {max_pole_speed!r}")


def run_manipulator(out_dir, *, method="lmi", t_final=100.0, sim_modes=4, seed=0, weights=None,
                    paper_weights=False, simulate=True, sample_time=None, progress=True, figures=True,
                    t_transient=20.0, crosscheck=True, min_damping=None, max_pole_speed=None):
    """Run the paper's study and write its results into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Created if missing. Receives ``report.md``, ``report.json``, ``plant.npz``,
        ``controller.npz``, ``simulation.npz``, the figures (``fig5_joints.png``,
        ``fig6_modes.png``, ``fig7_torques.png``, ``sigma.png``) and the paper-weights
        design's ``plant_paper.npz``, ``controller_paper.npz``.
    method : {"lmi", "riccati"}
        Method of the simulated controller; the other one cross-checks it.
    t_final : float
        Simulated time (s).
    sim_modes : int
        Assumed modes of the simulated robot (the design model has 2).
    seed : int
        Seed of the measurement noise.
    weights : dict, optional
        Per-group weights merged over :data:`DEFAULT_WEIGHTS`.
    paper_weights : bool
        Simulate the paper's unit-weight design instead (it is designed and reported
        in every run anyway).
    simulate : bool
        False: design and cross-check only (no simulation, no Figs. 5-7).
    sample_time : float, optional
        Also design a discrete controller on the ZOH-sampled plant and simulate it held
        between samples; the report compares it with the continuous design.
    progress : bool
        One-line progress display on stderr for the long steps.
    figures : bool
        Write the PNG figures.
    t_transient : float
        Start of the "after the transient" window of the metrics (s; capped at half the
        horizon).
    crosscheck : bool
        Run the other method on every plant too (default). False leaves ``gamma_*`` of the
        other method and ``gap`` as None (for quick runs).
    min_damping, max_pole_speed : float, optional
        Either given: also design with the closed-loop poles of the design model in
        ``Sector(min_damping) & Disk(0, max_pole_speed)``
        (:func:`lmihinf.study.damping.damped_design`; the largest feasible damping when
        the requested one is not) and simulate that controller; ``report["damped_design"]``
        compares its loops (design LFT, 2-mode and simulation-mode robot) with the
        unconstrained design's, and ``pole_map.png`` draws them with the region.

    Returns
    -------
    dict
        The report (also written as ``report.json``); top-level ``gamma_lmi``,
        ``gamma_riccati``, ``gamma_achieved`` and ``gap`` refer to the default design.
    """
    from ..sim import Progress
    from ..sim._warmup import Warmup

    t_all = time.perf_counter()
    _validate(method, t_final, sim_modes, sample_time, min_damping, max_pole_speed)
    job = _Job(out=Path(out_dir), method=method, t_final=t_final, sim_modes=sim_modes, seed=seed,
               weights=check_weights(weights), paper_weights=paper_weights, simulate=simulate,
               sample_time=sample_time, figures=figures, t_transient=t_transient, crosscheck=crosscheck,
               min_damping=min_damping, max_pole_speed=max_pole_speed)
    job.out.mkdir(parents=True, exist_ok=True)
    pipe = _Pipeline(Progress(enabled=progress))
    both = "LMI and Riccati" if crosscheck else method
    gamma_msg = lambda d: f"gamma = {float(d.result.gamma):.6g}"  # noqa: E731

    if simulate:
        # compiles the simulator on the other core while the designs run
        job.warmup = Warmup()
    job.robot_d = pipe.run("derivation_design_model", "deriving the 2-mode design model", lambda: manipulator_model(2))
    if simulate or sim_modes != 2:
        # before the designs: each controller is checked against the robot with all the
        # simulated modes (and backed off when it destabilizes it, design.spillover_backoff)
        job.robot_s = pipe.run("derivation_simulation_model", f"deriving the {sim_modes}-mode simulation model",
                               lambda: manipulator_model(sim_modes))
    # each simulation starts in the background as soon as its controller is designed
    sims = _Simulations(job, pipe.progress) if simulate else None
    check = job.robot_s if sim_modes != 2 else None
    job.designs["default"] = pipe.run(
        "design_default", f"designing with the default weights ({both})",
        lambda: design(job.weights, method=method, robot=job.robot_d, crosscheck=crosscheck, robot_check=check),
        gamma_msg)
    if sims:
        sims.submit_ready()
    job.designs["paper_weights"] = pipe.run(
        "design_paper_weights", f"designing with the paper's unit weights ({both})",
        lambda: design(PAPER_WEIGHTS, method=method, robot=job.robot_d, crosscheck=crosscheck, robot_check=check),
        gamma_msg)
    if sims:
        sims.submit_ready()
    if sample_time is not None:
        job.designs["sampled"] = pipe.run(
            "design_sampled", f"designing the sampled controller (Ts = {sample_time:g} s)",
            lambda: design(job.simulated.weights, method=method, robot=job.robot_d, sample_time=sample_time,
                           crosscheck=crosscheck, robot_check=check), gamma_msg)
    if job.region_requested:
        job.damped = pipe.run("design_damped", "designing with the pole region (LMI, H-infinity channel)",
                              lambda: _damped(job), _damped_message)
    pipe.run("save_designs", "", lambda: _save_designs(job))
    if sims:
        sims.submit_ready()
    if figures and _no_matplotlib(job):
        figures = False
    if figures:
        # while the simulations run on the other core (the integrator releases the GIL)
        job.files += pipe.run("figures_designs", "writing the design figure", lambda: _design_figures(job))
    if sims:
        job.sims = sims.collect(pipe.times)
        for key, sim in job.sims.items():
            np.savez(job.out / f"{key}.npz", **sim.to_arrays())
            job.files.append(f"{key}.npz")
    if figures:
        job.files += pipe.run("figures", "writing the figures", lambda: _figures(job))
    report = _assemble(job, pipe.times)
    pipe.times["total"] = time.perf_counter() - t_all
    report["summary"] = summary(report)
    write_json(job.out / "report.json", report)
    (job.out / "report.md").write_text(render_markdown(report), encoding="utf-8")
    return report


class _Simulations:
    """The job's simulations, each submitted to a :class:`SimulationWorker` once its controller exists."""

    def __init__(self, job, progress):
        from ._sim_worker import SimulationWorker

        self.job, self.progress = job, progress
        self.worker = SimulationWorker(job.warmup)
        self.submitted = set()

    def _ready(self):
        """``(key, K, what)`` of every run whose controller is designed, in the report's order."""
        job = self.job
        runs = []
        if job.region_requested:
            simulated = job.damped is not None
        else:
            simulated = ("paper_weights" if job.paper_weights else "default") in job.designs
        if simulated:
            runs.append(("simulation", job.simulated_K,
                         f"{job.sim_modes} modes, continuous " + ("damped controller" if job.damped else "controller")))
        if job.sample_time is not None and "sampled" in job.designs:
            runs.append(("simulation_sampled", job.designs["sampled"].result.K,
                         f"discrete controller, Ts = {job.sample_time:g} s"))
        return runs

    def submit_ready(self):
        job = self.job
        for key, K, what in self._ready():
            if key in self.submitted:
                continue
            self.submitted.add(key)
            label = f"simulating {job.t_final:g} s ({what})"
            self.worker.submit(key, label, lambda progress, K=K, label=label: simulate_job(
                job.robot_s, K, t_final=job.t_final, seed=job.seed, progress=progress, label=label))

    def collect(self, times):
        """The simulations (``{key: SimulationResult}``); their wall times and the compile wait into ``times``."""
        sims = self.worker.collect(self.progress, _sim_message)
        wait = self.worker.compile_wait
        times["compile_wait"] = wait["seconds"] if wait else 0.0
        times.update(self.worker.times)
        return {key: sims[key] for key in ("simulation", "simulation_sampled") if key in sims}


def _damped(job):
    from .damping import damped_design

    return damped_design(0.0 if job.min_damping is None else job.min_damping, job.max_pole_speed,
                         weights=job.weights, robot=job.robot_d, robot_sim=job.robot_s, sim_modes=None)


def _damped_message(d):
    h = d["damped"].objectives["hinf"]
    extra = "" if d["requested_feasible"] else f" (requested {d['min_damping_requested']:g} infeasible)"
    return f"min damping {d['min_damping_used']:.3g}{extra}, gamma = {h['value']:.6g}"


def _no_matplotlib(job):
    """True (with a warning saying what to do) when matplotlib is missing: the figures are skipped."""
    import importlib.util
    import warnings

    if importlib.util.find_spec("matplotlib") is not None:
        return False
    warnings.warn("matplotlib is not installed: the figures are skipped (the report and the data are written); "
                  "install it with `pip install \"lmihinf[plots]\"` (or `pip install matplotlib`) to get them",
                  UserWarning, stacklevel=3)
    return True


def _design_figures(job):
    """``sigma.png``: the designs' closed-loop singular values (no simulation needed)."""
    from .. import plots

    labels = dict(default="default weights", paper_weights="paper's unit weights",
                  sampled=f"sampled, Ts = {job.sample_time:g} s" if job.sample_time else "")
    designs = [(f"{labels[k]} ({job.method})", d.result.closed_loop, d.result.gamma) for k, d in job.designs.items()]
    return plots.save_figures(job.out, None, designs)


def _figures(job):
    """The simulation's figures (Figs. 5-7) and, for a damped design, its pole map."""
    from .. import plots

    files = plots.save_figures(job.out, job.sims.get("simulation"), None, t_zoom=min(job.t_transient, job.t_final / 2))
    if job.damped:
        import matplotlib.pyplot as plt

        from .damping import plot_pole_map, region_for

        d = job.damped
        loops = d["loops"]
        poles = {"unconstrained, 2-mode robot": loops["unconstrained"]["robot_design_model"]["poles"],
                 "damped, 2-mode robot": loops["damped"]["robot_design_model"]["poles"]}
        if "robot_simulation_model" in loops["damped"]:
            poles[f"damped, {job.sim_modes}-mode robot"] = loops["damped"]["robot_simulation_model"]["poles"]
        fig = plot_pole_map(poles, region_for(d["min_damping_used"], d["max_pole_speed"]), job.out / "pole_map.png")
        plt.close(fig)
        files = list(files) + ["pole_map.png"]
    return files


def sampling_study(sample_times=(0.005, 0.01, 0.02, 0.05), *, weights=None, method="lmi", t_final=20.0,
                   sim_modes=4, seed=0, simulate=True, crosscheck=True):
    """How the sampled-data design degrades as the sample time grows.

    For each Ts the ZOH-sampled plant is designed by ``method`` (and cross-checked), and
    the discrete controller, held between samples, is simulated on the nonlinear robot;
    the continuous design is the first row (``sample_time = 0``).

    Parameters
    ----------
    sample_times : sequence of float
        Sample times in seconds (> 0).
    weights : dict, optional
        Channel weights (default :data:`DEFAULT_WEIGHTS`).
    method : {"lmi", "riccati"}
    t_final : float
        Simulated time of each run (s).
    sim_modes : int
        Modes of the simulated robot.
    seed : int
        Noise seed (the same noise for every row).
    simulate : bool
        False: gammas and loop poles only.
    crosscheck : bool
        Run the other method too (its gamma and the gap in each row).

    Returns
    -------
    list of dict
        Per row: ``sample_time``, ``gamma_lmi``, ``gamma_riccati``, ``gap``,
        ``gamma_achieved``, ``robot_loop_stable``, and with ``simulate``: ``rms_error``
        (per joint, second half), ``peak_torque``, ``diverged``, ``rms_ratio`` against the
        continuous row.
    """
    for Ts in sample_times:
        if not (isinstance(Ts, (int, float)) and np.isfinite(Ts) and 0 < Ts < t_final):
            raise DimensionError(f"sample_times: expected numbers in (0, t_final), found {Ts!r}")
    w = check_weights(weights)
    robot_s = manipulator_model(sim_modes)
    rows = []
    for Ts in (None,) + tuple(sample_times):
        d = design(w, method=method, sample_time=Ts, crosscheck=crosscheck)
        K = d["result"].K
        stable = bool(robot_loop_table(robot_s, K)["stable"])
        row = dict(sample_time=0.0 if Ts is None else float(Ts), gamma_lmi=d.gamma_lmi,
                   gamma_riccati=d.gamma_riccati, gap=d.gap,
                   gamma_achieved=float(d.result.gamma), robot_loop_stable=stable)
        if simulate:
            from ..sim import Progress

            sim = simulate_job(robot_s, K, t_final=t_final, seed=seed, progress=Progress(enabled=False), label="")
            row.update(rms_error=sim.rms_error().tolist(), peak_torque=sim.peak_torque().tolist(),
                       diverged=bool(sim.diverged), sim_wall_time=sim.stats["wall_time"])
        rows.append(row)
    if simulate:
        base = np.array(rows[0]["rms_error"])
        for row in rows:
            row["rms_ratio"] = (np.array(row["rms_error"]) / base).tolist()
    return rows
