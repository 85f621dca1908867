"""The main job on a short horizon: the report's numbers, the files, the sampled design.

One run of :func:`lmihinf.job.run_manipulator` (module fixture) is shared by the
assertions; the bounds are physical (noise level, initial errors), not numbers recorded
from earlier runs.
"""

import json

import numpy as np
import pytest

import lmihinf
from lmihinf.job import (DEFAULT_WEIGHTS, PAPER_WEIGHTS, WEIGHT_GROUPS, design, robot_loop_matrix,
                         run_manipulator, sampling_study)
from lmihinf.sim import PAPER_NOISE_POWER, PAPER_NOISE_SAMPLE_TIME

T_SHORT = 6.0
NOISE_STD = np.sqrt(PAPER_NOISE_POWER / PAPER_NOISE_SAMPLE_TIME)  # 0.01 rad


@pytest.fixture(scope="module")
def quick_job(tmp_path_factory):
    """The pipeline with the Riccati method only (seconds): files, simulation, metrics."""
    out = tmp_path_factory.mktemp("quick")
    report = run_manipulator(out, method="riccati", crosscheck=False, t_final=4.0, sim_modes=3, seed=0,
                             progress=False)
    return out, report


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    """The default pipeline (LMI, cross-checked by Riccati) on a short horizon."""
    out = tmp_path_factory.mktemp("manipulator")
    report = run_manipulator(out, t_final=T_SHORT, sim_modes=4, seed=0, progress=False)
    return out, report


def test_quick_pipeline_writes_everything(quick_job):
    out, r = quick_job
    assert r["gamma_lmi"] is None and r["gap"] is None and r["gamma_riccati"] > 1
    # numba is a core dependency: the compiled integrator ran, its kernels compiled by the
    # background warm-up (the job waited for it in its own phase)
    assert r["simulation"]["stats"]["method"] == "compiled"
    for phase in ("derivation_simulation_model", "derivation_design_model", "design_default",
                  "design_paper_weights", "compile_wait", "simulation", "figures_designs", "figures", "total"):
        assert r["times"][phase] >= 0.0, phase
    assert r["default_design"]["robot_loop_simulation_model"]["stable"]
    assert not r["simulation"]["diverged"]
    for f in r["files"]:
        assert (out / f).is_file(), f
    sim = np.load(out / "simulation.npz")
    assert {"q1", "q2", "q3"} <= set(sim.files) and "q4" not in sim.files
    # the report's metrics are those of the saved trajectories
    half = sim["t"] >= sim["t"][-1] / 2
    e1 = sim["theta1_ref"][half] - sim["theta1"][half]
    np.testing.assert_allclose(r["simulation"]["rms_error"][0], np.sqrt(np.mean(e1 ** 2)), rtol=1e-12)
    np.testing.assert_allclose(r["simulation"]["peak_torque"][2], np.abs(sim["tau3"]).max(), rtol=1e-12)
    assert "| joint | RMS error" in (out / "report.md").read_text()


@pytest.mark.slow
def test_report_json_has_the_contract_keys(job):
    out, report = job
    data = json.loads((out / "report.json").read_text())
    for key in ("gamma_lmi", "gamma_riccati", "gamma_achieved", "gap", "default_design", "paper_weights_design",
                "simulation", "times"):
        assert key in data
    assert data["gamma_lmi"] == pytest.approx(report["gamma_lmi"], rel=1e-15)
    assert set(data["default_design"]["weights"]) == set(WEIGHT_GROUPS)
    assert (out / "report.md").read_text().startswith("# H-infinity control of the macro-micro manipulator")


@pytest.mark.slow
def test_lmi_and_riccati_agree_and_gamma_is_verified(job):
    _, r = job
    g_l, g_r, g_a = r["gamma_lmi"], r["gamma_riccati"], r["gamma_achieved"]
    # issue 3 accuracy target on regular plants
    assert r["gap"] == pytest.approx(abs(g_l - g_r) / max(g_l, g_r), rel=1e-12)
    assert r["gap"] <= 1e-6
    # the achieved (verified) gamma cannot beat the optimum
    assert g_a >= min(g_l, g_r) * (1 - 1e-9)
    assert all(d["verified"] for d in r["default_design"]["designs"].values())


@pytest.mark.slow
def test_paper_weights_reproduce_a_huge_gamma(job):
    _, r = job
    p = r["paper_weights_design"]
    assert p["weights"] == PAPER_WEIGHTS
    # the paper's unit weights: gamma* in the thousands (issue 6), far above the default design's
    assert p["gamma_riccati"] > 1e3 and p["gamma_lmi"] > 1e3
    assert p["gamma_riccati"] > 10 * r["gamma_riccati"]


@pytest.mark.slow
def test_closed_loops_are_stable_and_flexible_modes_damped(job):
    _, r = job
    d = r["default_design"]
    assert d["closed_loop"]["stable"]
    for key in ("robot_loop_design_model", "robot_loop_simulation_model"):
        loop = d[key]
        assert loop["stable"], key
        # every closed-loop pole better damped than the beam's own 1 % modal damping
        assert loop["min_damping"] > 0.01, key


@pytest.mark.slow
def test_simulation_tracks_with_small_error_and_damps_modes(job):
    out, r = job
    s = r["simulation"]
    assert not s["diverged"]
    assert s["simulated_time"] == pytest.approx(T_SHORT, abs=1e-9)
    # the initial errors (1.6, 0.5, 0.9 rad) decay at least as fast as the slowest pole of
    # the linearized loop; on top of that the noise (the controller cannot tell it from
    # error) -- a bound derived from the report's own loop analysis, not from a past run
    tau_slow = r["default_design"]["robot_loop_simulation_model"]["slowest"]["time_constant"]
    e0 = np.abs(np.array([1.6, 0.5, 1.2]) - np.array([0.0, 0.0, 0.3]))
    bound = e0 * np.exp(-s["t_transient"] / tau_slow) + 3 * NOISE_STD
    assert np.all(np.array(s["peak_error_after_transient"]) < bound)
    assert np.all(np.array(s["rms_error"]) < bound)
    # modes damped: the envelope of every q_i decays at least at half the rate of the
    # slowest linearized closed-loop pole (allowing for nonlinearity and the noise floor)
    decay = np.exp(-s["rms_window_start"] / (2 * tau_slow))
    assert np.all(np.array(s["max_abs_q_second_half"]) < decay * np.array(s["max_abs_q"]))
    # torques after the transient stay small compared with their initial peaks
    assert all(a < p for a, p in zip(s["peak_torque_after_transient"], s["peak_torque"]))


@pytest.mark.slow
def test_output_files(job):
    out, r = job
    P = np.load(out / "plant.npz")
    assert {"A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22"} <= set(P.files)
    assert P["A"].shape == (6, 6) and P["B1"].shape == (6, 16) and P["C1"].shape == (16, 6)
    plant = lmihinf.GeneralizedPlant(*(P[k] for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")))
    K = np.load(out / "controller.npz")
    norm, _ = lmihinf.hinfnorm(plant.lft((K["A"], K["B"], K["C"], K["D"])))
    np.testing.assert_allclose(norm, r["gamma_achieved"], rtol=1e-7)
    sim = np.load(out / "simulation.npz")
    for k in ("t", "theta1", "theta2", "theta3", "theta1_ref", "theta3_ref", "q1", "q4", "tau1", "tau3"):
        assert k in sim.files
    np.testing.assert_allclose(sim["theta1"][0], 1.6, rtol=1e-12)
    for png in ("fig5_joints.png", "fig6_modes.png", "fig7_torques.png", "sigma.png"):
        assert (out / png).stat().st_size > 10_000


def test_bad_arguments_are_rejected_before_any_work(tmp_path):
    with pytest.raises(lmihinf.DimensionError, match="method"):
        run_manipulator(tmp_path, method="newton")
    with pytest.raises(lmihinf.DimensionError, match="sim_modes"):
        run_manipulator(tmp_path, sim_modes=0)
    with pytest.raises(lmihinf.DimensionError, match=r"weights\['u'\]"):
        run_manipulator(tmp_path, weights={"u": [1.0, -2.0, 1.0]})
    with pytest.raises(lmihinf.DimensionError, match="sample_time"):
        run_manipulator(tmp_path, sample_time=-0.01)


@pytest.mark.slow
def test_sampled_design_short_horizon(tmp_path):
    Ts = 0.01
    r = run_manipulator(tmp_path, t_final=3.0, sim_modes=2, sample_time=Ts, progress=False, figures=False)
    s = r["sampled_design"]
    assert s["plant"]["dt"] == Ts
    assert s["gap"] <= 1e-6
    assert s["closed_loop"]["stable"] and s["robot_loop_simulation_model"]["stable"]
    # sampling can only lose performance against the continuous optimum of the same weights
    assert s["gamma_riccati"] >= r["gamma_riccati"] * (1 - 1e-6)
    assert not r["simulation_sampled"]["diverged"]
    K = np.load(tmp_path / "controller_sampled.npz")
    assert float(K["dt"]) == Ts
    deg = r["sampling_degradation"]
    assert len(deg["rms_ratio"]) == 3 and all(np.isfinite(deg["rms_ratio"]))


def test_sampling_study_gamma_grows_with_sample_time():
    rows = sampling_study([0.005, 0.02], method="riccati", simulate=False, crosscheck=False, sim_modes=2)
    assert [row["sample_time"] for row in rows] == [0.0, 0.005, 0.02]
    g = [row["gamma_achieved"] for row in rows]
    assert g[0] <= g[1] * (1 + 1e-6) <= g[2] * (1 + 1e-6)
    assert rows[0]["robot_loop_stable"] is True  # the continuous default design
    assert all(isinstance(row["robot_loop_stable"], bool) for row in rows)


def test_job_module_keeps_its_names():
    """lmihinf.job is a re-export of lmihinf.study: the same objects under the old names."""
    from lmihinf import job
    from lmihinf.study import design as d
    from lmihinf.study import manipulator as m
    from lmihinf.study import report as rp

    assert job.design is d.design and job.robot_loop_matrix is d.robot_loop_matrix
    assert job.run_manipulator is m.run_manipulator and job.sampling_study is m.sampling_study
    assert job.render_markdown is rp.render_markdown
    assert job._poles_table is d.poles_table and job._discrete_poles_table is d.discrete_poles_table
    assert job._result_dict is d.result_summary and job._write_json is rp.write_json
    assert set(job.__all__) >= {"run_manipulator", "sampling_study", "design", "robot_loop_matrix",
                                "render_markdown", "DEFAULT_WEIGHTS", "PAPER_WEIGHTS", "THETA_STAR", "WEIGHT_GROUPS"}


@pytest.mark.slow  # one LMI design (~15 s with the LMI engine of this commit)
def test_design_gap_is_the_crosscheck_gap():
    """design() cross-checks through lmihinf.crosscheck: its gap is that report's, and it
    equals the textbook relative gap of the two optima."""
    d = design(DEFAULT_WEIGHTS, method="riccati", crosscheck=True)
    assert d.crosscheck is not None and d.gap == d.crosscheck.gap
    g_l, g_r = d.gamma_lmi, d.gamma_riccati
    assert d.gap == pytest.approx(abs(g_l - g_r) / max(g_l, g_r), rel=1e-12)
    rep = d["report"]
    assert rep["gap"] == d.gap and list(rep["designs"]) == ["riccati", "lmi"]
    assert d["result"] is d.result and d.result is d.results["riccati"]


def test_robot_loop_matrix_matches_a_feedback_interconnection():
    """robot_loop_matrix (the linearized robot with all its modes, u = K(theta_d - theta))
    against python-control's feedback of the same two systems: same poles."""
    import control

    from lmihinf.job import _robot

    K = design(DEFAULT_WEIGHTS, method="riccati", crosscheck=False)["result"].K
    robot = _robot(2)
    A_L, B_L, C_L, _ = robot.linearize((0.0, 0.0, 0.3), damping=True)
    mine = np.linalg.eigvals(robot_loop_matrix(robot, K))
    loop = control.feedback(control.series(K, control.ss(A_L, B_L, C_L, 0)), np.eye(3), sign=-1)
    theirs = loop.poles()
    assert mine.size == theirs.size
    scale = np.max(np.abs(theirs))
    dist = np.abs(mine[:, None] - theirs[None, :]).min(axis=1)
    assert np.all(dist <= 1e-7 * scale)


def test_sampled_design_quick(tmp_path):
    """--sample-time with the Riccati method only: a discrete controller held between samples."""
    Ts = 0.02
    r = run_manipulator(tmp_path, method="riccati", crosscheck=False, t_final=2.0, sim_modes=2, sample_time=Ts,
                        progress=False, figures=False)
    s = r["sampled_design"]
    assert s["plant"]["dt"] == Ts and s["closed_loop"]["stable"]
    assert s["gamma_riccati"] >= r["gamma_riccati"] * (1 - 1e-6)
    assert r["simulation_sampled"]["controller"].startswith("discrete")
    assert not r["simulation_sampled"]["diverged"]
    sim = np.load(tmp_path / "simulation_sampled.npz")
    # the torque is held: constant on each [k Ts, (k+1) Ts) (output grid 0.01 s = Ts / 2)
    np.testing.assert_array_equal(sim["tau1"][0:-1:2], sim["tau1"][1::2])


def test_per_joint_weights_and_no_sim(tmp_path):
    """--weights with a diagonal (per-joint) group and --no-sim: the plant carries the weights."""
    r = run_manipulator(tmp_path, method="riccati", crosscheck=False, simulate=False, figures=False,
                        weights={"u": [10.0, 100.0, 100.0]}, progress=False)
    assert r["default_design"]["weights"]["u"] == [10.0, 100.0, 100.0]
    assert r["default_design"]["weights"]["e"] == DEFAULT_WEIGHTS["e"]
    assert "simulation" not in r and not (tmp_path / "simulation.npz").exists()
    P = np.load(tmp_path / "plant.npz")
    # z_u = W_u u: the last three rows of D12 are diag(W_u)
    np.testing.assert_allclose(P["D12"][-3:], np.diag([10.0, 100.0, 100.0]), rtol=1e-15)


def test_without_matplotlib_the_figures_are_skipped_with_advice(tmp_path, monkeypatch):
    """A plain `pip install lmihinf` has no matplotlib: the job still writes its report and
    data, and the warning says how to get the figures."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "matplotlib" else real(name, *a))
    with pytest.warns(UserWarning, match=r"pip install \"lmihinf\[plots\]\""):
        r = run_manipulator(tmp_path, method="riccati", crosscheck=False, simulate=False, progress=False)
    assert "figures" not in r["times"] and not list(tmp_path.glob("*.png"))
    assert (tmp_path / "report.json").is_file() and (tmp_path / "report.md").is_file()


@pytest.mark.slow
def test_min_damping_design_is_certified_on_the_design_model(tmp_path):
    # issue 15: --min-damping / --max-pole-speed through the job; the damping of the
    # 2-mode robot loop is recomputed here from the written controller (eigenvalues of an
    # independent construction), not read from the report
    import control

    from lmihinf.study.design import manipulator_model

    r = run_manipulator(tmp_path, simulate=False, progress=False, figures=False, min_damping=0.1,
                        max_pole_speed=2000.0)
    d = r["damped_design"]
    assert d["verified"] and d["requested_feasible"] and d["min_damping_used"] == 0.1
    k = np.load(tmp_path / "controller_damped.npz")
    K = control.ss(k["A"], k["B"], k["C"], k["D"])
    ev = np.linalg.eigvals(robot_loop_matrix(manipulator_model(2), K))
    zeta = -ev.real / np.abs(ev)
    assert zeta.min() >= 0.1 - 1e-9 and np.abs(ev).max() < 2000.0
    np.testing.assert_allclose(zeta.min(), d["loops"]["damped"]["robot_design_model"]["min_damping"], rtol=1e-9)
    assert "### Damped design" in (tmp_path / "report.md").read_text()
    assert r["simulated_design"] == "damped"


def test_spillover_backoff_stabilizes_the_unit_weight_design():
    """The paper's unit weights: the controller 0.1 % above gamma_opt (the Riccati method's
    backoff) destabilizes the robot with 4 modes; the job's design rebuilds it 2 % above."""
    from lmihinf.study.design import manipulator_model

    rd, rs = manipulator_model(2), manipulator_model(4)
    d = design(PAPER_WEIGHTS, method="riccati", robot=rd, crosscheck=False, robot_check=rs)
    sp = d.spillover
    assert sp is not None and sp["robot_modes"] == 4
    assert [t["stable"] for t in sp["tried"]] == [False, True] and sp["backoff"] == 0.02
    # the premise, checked here: the optimal design's loop with the 4-mode robot is unstable
    first = lmihinf.hinfsyn(d.plant, method="riccati")
    assert np.linalg.eigvals(robot_loop_matrix(rs, first.K)).real.max() > 0
    # the returned controller: stable with both robots, verified on the design plant
    for robot in (rd, rs):
        assert np.linalg.eigvals(robot_loop_matrix(robot, d.result.K)).real.max() < 0
    assert d.result.verification.passed
    np.testing.assert_allclose(d.result.gamma_design, 1.02 * first.gamma_opt, rtol=1e-9)
    assert d.to_dict()["spillover"] == sp
    # a controller that stabilizes the 4-mode robot is left as it is
    d2 = design(DEFAULT_WEIGHTS, method="riccati", robot=rd, crosscheck=False, robot_check=rs)
    assert d2.spillover is None
    np.testing.assert_allclose(d2.result.gamma_design, (1 + lmihinf.DEFAULT_SETTINGS.riccati_backoff)
                               * d2.result.gamma_opt, rtol=1e-12)
