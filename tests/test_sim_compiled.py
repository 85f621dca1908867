"""Tests of the compiled (numba) simulator: its chain dynamics against the chain's own,
its integration against exact solutions (a linear chain) and tight LSODA (the manipulator
with friction and noise), and the fallback rules of ``simulate(method="auto")``."""

import sys

import control
import numpy as np
import pytest
from test_sim import LinearArm, exact_continuous, pd_controller

from lmihinf.job import _robot
from lmihinf.sim import (PAPER_REFERENCE, SimulationError, SinusoidalReference, band_limited_noise,
                         paper_initial_state, paper_reference, simulate)
from lmihinf.sim import _compiled_setup


class LinearChainArm(LinearArm):
    """The linear stand-in robot of test_sim, also exposing chain data: one monomial (the
    constant 1), so the compiled kernels run it and the loop without friction has an exact
    solution. No viscous damping: a chain's ``friction=False`` drops all dissipation, the
    stand-in's only the Coulomb part; without D the two agree."""

    def __init__(self):
        super().__init__()
        self.D = np.zeros((4, 4))

    def dynamics_data(self):
        n = self.ndof
        return dict(lang=np.zeros((0, n)), qgen=np.zeros(0, np.int64), picks=np.zeros((1, 1), np.int64),
                    m_flat=np.arange(n * n, dtype=np.int64), m_col=np.zeros(n * n, np.int64),
                    m_val=self.M.ravel().copy(), Kq=self.K[3:, 3:].copy(), Kt=np.diag(self.D)[:3].copy(),
                    Fc=self.Fc.copy(), Dq=np.diag(self.D)[3:].copy(), eps=1e-3, n_joints=3, ndof=n)


@pytest.fixture(scope="module")
def numba():
    return pytest.importorskip("numba")


@pytest.fixture(scope="module")
def arm():
    return LinearChainArm()


@pytest.fixture(scope="module")
def robot2():
    return _robot(2)


def test_paper_reference_as_sinusoids():
    t = np.linspace(0.0, 100.0, 1001)
    # equal to the round-off of the sine arguments (|a| |w t| eps <= 0.3 * 20 * 2.2e-16)
    np.testing.assert_allclose(PAPER_REFERENCE(t), paper_reference(t), rtol=0, atol=8 * 0.3 * 20 * 2.2e-16)
    np.testing.assert_allclose(PAPER_REFERENCE(3.0), paper_reference(3.0), rtol=0, atol=1e-15)
    off, joint, amp, omega, phase = PAPER_REFERENCE.arrays()
    assert off.shape == (3,) and joint.dtype == np.int64 and amp.shape == omega.shape == phase.shape == (3,)
    with pytest.raises(ValueError, match=r"terms\[0\]: joint index"):
        SinusoidalReference((0.0, 0.0), ((2, 1.0, 1.0, 0.0),))
    with pytest.raises(ValueError, match=r"terms\[0\]: expected \(joint"):
        SinusoidalReference((0.0,), ((0, 1.0),))
    with pytest.raises(ValueError, match="offset"):
        SinusoidalReference((np.nan,))


@pytest.fixture(scope="module")
def chain_accel(numba):
    """``accel(x, tau, friction, fp, ip) -> (ok, acc)``: the compiled chain at a state."""
    from lmihinf.sim import _compiled as C

    @numba.njit
    def accel(x, tau, friction, fp, ip):
        w = np.zeros(ip[C.W_SIZE])
        w[ip[C.W_TAU]:ip[C.W_TAU] + tau.size] = tau
        acc = np.zeros(ip[C.ND])
        ok = C._chain_accel(x, fp, ip, w, ip[C.W_TAU], friction, acc, 0)
        return ok, acc
    return accel


@pytest.mark.parametrize("n_modes", [2, 4])
@pytest.mark.parametrize("friction", [True, False])
def test_compiled_forward_dynamics_equals_chain(chain_accel, rng, n_modes, friction):
    from lmihinf.sim import _compiled

    robot = _robot(n_modes)
    zero = np.zeros((0, 0))
    fp, ip = _compiled_setup.pack(_compiled_setup._chain(robot.dynamics_data()), PAPER_REFERENCE.arrays(),
                                  (zero, np.zeros((0, 3)), np.zeros((3, 0)), np.zeros((3, 3))),
                                  _compiled.HEADER_SLOTS)
    nd = robot.ndof
    for _ in range(25):
        # configurations over the full circle, rates from inside the friction layer to fast
        x = np.concatenate([rng.uniform(-np.pi, np.pi, 3), rng.uniform(-0.5, 0.5, n_modes),
                            rng.uniform(-2, 2, 3) * rng.choice([1e-3, 1.0, 50.0]), rng.uniform(-3, 3, n_modes)])
        tau = rng.standard_normal(3)
        ok, acc = chain_accel(x, tau, friction, fp, ip)
        assert ok
        ref = robot.forward_dynamics(x, tau, friction=friction)[nd:]
        np.testing.assert_allclose(acc, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_compiled_matches_exact_linear_solution(numba, arm):
    K = pd_controller()
    noise = band_limited_noise(2.0, seed=1)
    x0 = paper_initial_state(1)
    sim = simulate(arm, K, t_final=2.0, x0=x0, noise=noise, friction=False, method="compiled", rtol=1e-9,
                   atol=1e-11)
    t_s = np.arange(21) * 0.1
    ref = exact_continuous(arm, K, x0, t_s, noise)
    idx = np.round(t_s / 0.01).astype(int)
    np.testing.assert_allclose(sim.t[idx], t_s, atol=1e-12)
    # local errors <= ~atol per step over ~1e3 steps
    np.testing.assert_allclose(sim.theta[idx], ref[:, :3], rtol=0, atol=1e-8)
    np.testing.assert_allclose(sim.q[idx, 0], ref[:, 3], rtol=0, atol=1e-8)
    st = sim.stats
    assert st["method"] == "compiled" and st["integrator"] == "ROS34PW2" and st["segments"] == 20
    assert st["steps"] > 0 and st["nfev"] >= 4 * st["steps"] and st["compile_time"] >= 0.0
    # the recorded torque is the controller's output for the recorded states
    assert sim.tau.shape == (201, 3) and np.all(np.isfinite(sim.tau))


def test_compiled_discrete_controller_is_exact_and_held(numba, arm):
    Ts = 0.05
    Kd = pd_controller(Ts)
    kw = dict(t_final=1.0, x0=paper_initial_state(1), noise=band_limited_noise(1.0, seed=2), friction=False)
    ref = simulate(arm, Kd, method="LSODA", rtol=1e-10, atol=1e-12, **kw)
    sim = simulate(arm, Kd, method="compiled", rtol=1e-9, atol=1e-11, **kw)
    assert sim.stats["method"] == "compiled" and "discrete" in sim.stats["controller"]
    np.testing.assert_allclose(sim.theta, ref.theta, rtol=0, atol=1e-8)
    np.testing.assert_allclose(sim.tau, ref.tau, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(sim.tau[:5], np.tile(sim.tau[0], (5, 1)))


def test_compiled_matches_tight_lsoda_with_friction_and_noise(numba, robot2):
    # the manipulator (2 modes) under a PD loop, friction and noise; the first second holds
    # the large initial deflection and several micro-joint velocity reversals
    K = pd_controller()
    kw = dict(t_final=1.0, noise=band_limited_noise(1.0, seed=4), friction=True)
    ref = simulate(robot2, K, method="LSODA", rtol=1e-10, atol=1e-12, **kw)
    tight = simulate(robot2, K, method="compiled", rtol=1e-10, atol=1e-12, **kw)
    # both tight: they agree to the tolerance level (a wrong term in the kernels would not)
    np.testing.assert_allclose(tight.theta, ref.theta, rtol=0, atol=1e-7)
    np.testing.assert_allclose(tight.q, ref.q, rtol=0, atol=1e-7)
    comp = simulate(robot2, K, method="compiled", **kw)
    lsoda = simulate(robot2, K, method="LSODA", **kw)
    err_comp = np.abs(comp.theta - ref.theta).max()
    err_lsoda = np.abs(lsoda.theta - ref.theta).max()
    # same tolerances, error of the same order as LSODA's (measured ratios 1.4 for theta, 2.1 for q)
    assert err_comp < 5 * err_lsoda + 1e-9, (err_comp, err_lsoda)
    assert np.abs(comp.q - ref.q).max() < 5 * np.abs(lsoda.q - ref.q).max() + 1e-9


def test_compiled_handles_a_fast_controller(numba, arm):
    # filtered PD with its pole at -1e5 rad/s, friction on: stiff beyond any explicit method
    Kp, Kd, T = np.array([8.0, 0.4, 0.2]), np.array([3.0, 0.05, 0.03]), 1e-5
    K = control.ss(-np.eye(3) / T, np.eye(3), np.diag(-Kd / T ** 2), np.diag(Kp + Kd / T))
    kw = dict(t_final=0.3, x0=paper_initial_state(1), noise=band_limited_noise(1.0, seed=6), friction=True)
    ref = simulate(arm, K, method="LSODA", rtol=1e-10, atol=1e-12, **kw)
    comp = simulate(arm, K, method="compiled", **kw)
    lsoda = simulate(arm, K, method="LSODA", **kw)
    assert not comp.diverged
    err_comp = np.abs(comp.theta - ref.theta).max()
    assert err_comp < 5 * np.abs(lsoda.theta - ref.theta).max() + 1e-9, err_comp


def test_compiled_divergence_stops_the_run(numba, arm):
    bad = control.ss(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0)), -50.0 * np.eye(3))
    sim = simulate(arm, bad, t_final=30.0, x0=paper_initial_state(1), friction=False, method="compiled",
                   max_state=1e3)
    assert sim.diverged and sim.t[-1] < 30.0
    assert np.abs(np.hstack([sim.theta, sim.q, sim.dtheta, sim.dq])).max() <= 1e3
    assert sim.stats["simulated_time"] == sim.t[-1]


def test_compiled_bad_arguments_name_the_argument(numba, arm):
    K = pd_controller()
    with pytest.raises(SimulationError, match="method: expected one of"):
        simulate(arm, K, t_final=0.1, method="compiled-fast")
    with pytest.raises(SimulationError, match="'compiled' cannot run this simulation: reference"):
        simulate(arm, K, t_final=0.1, method="compiled", reference=lambda t: paper_reference(t))
    with pytest.raises(SimulationError, match="jacobian='mechanical'"):
        simulate(arm, K, t_final=0.1, method="compiled", jacobian="mechanical")
    with pytest.raises(SimulationError, match="does not expose dynamics_data"):
        simulate(LinearArm(), K, t_final=0.1, method="compiled")
    # a reference of the wrong size is refused by every method, before one is chosen
    with pytest.raises(SimulationError, match=r"reference: expected reference\(t\) to give 3 finite values"):
        simulate(arm, K, t_final=0.1, method="compiled", reference=SinusoidalReference((0.0, 0.0)))


def test_auto_runs_compiled_with_a_sinusoidal_reference(numba, arm):
    ref = SinusoidalReference((0.1, 0.0, -0.2), ((1, 0.05, 2.0, 0.3),))
    kw = dict(t_final=0.5, x0=paper_initial_state(1), noise=band_limited_noise(0.5, seed=3), friction=True)
    sim = simulate(arm, pd_controller(), reference=ref, **kw)
    assert sim.stats["method"] == "compiled"
    np.testing.assert_allclose(sim.theta_ref, ref(sim.t).T, rtol=0, atol=0)
    lsoda = simulate(arm, pd_controller(), reference=ref, method="LSODA", rtol=1e-10, atol=1e-12, **kw)
    np.testing.assert_allclose(sim.theta, lsoda.theta, rtol=0, atol=1e-4)


def test_auto_falls_back_to_lsoda_for_an_arbitrary_reference(arm):
    sim = simulate(arm, pd_controller(), t_final=0.2, x0=paper_initial_state(1),
                   reference=lambda t: paper_reference(t))
    assert sim.stats["method"] == "LSODA"
    assert "reference is an arbitrary callable" in sim.stats["fallback_reason"]


def test_auto_falls_back_to_lsoda_without_numba(arm, monkeypatch):
    # make "import numba" fail, and forget any imported compiled module
    monkeypatch.setitem(sys.modules, "numba", None)
    monkeypatch.delitem(sys.modules, "lmihinf.sim._compiled", raising=False)
    assert _compiled_setup.load() is None
    sim = simulate(arm, pd_controller(), t_final=0.2, x0=paper_initial_state(1))
    assert sim.stats["method"] == "LSODA" and "numba" in sim.stats["fallback_reason"]
    with pytest.raises(SimulationError, match="numba is not importable"):
        simulate(arm, pd_controller(), t_final=0.2, x0=paper_initial_state(1), method="compiled")


@pytest.mark.parametrize("discrete", [False, True])
def test_compiled_chunks_do_not_change_the_result_and_report_progress(numba, robot2, monkeypatch, discrete):
    K = pd_controller(0.05 if discrete else 0.0)
    kw = dict(t_final=0.6, noise=band_limited_noise(1.0, seed=5), method="compiled")
    monkeypatch.setattr(_compiled_setup, "_CHUNKS", 1)
    one = simulate(robot2, K, **kw)
    monkeypatch.setattr(_compiled_setup, "_CHUNKS", 100)
    seen = []

    class Recorder:
        def update(self, t, total, unit):
            seen.append(t)

    many = simulate(robot2, K, progress=Recorder(), **kw)
    np.testing.assert_array_equal(many.theta, one.theta)
    np.testing.assert_array_equal(many.tau, one.tau)
    for k in ("nfev", "steps", "rejected", "njev"):
        assert many.stats[k] == one.stats[k]
    # one report per segment here (fewer than 100 of them), increasing, then the final one
    n_seg = 12 if discrete else 6
    assert many.stats["segments"] == n_seg and len(seen) == n_seg + 1 and np.all(np.diff(seen[:-1]) > 0)
    np.testing.assert_allclose(seen[-2:], 0.6, rtol=1e-12)


def test_rate_atol_is_the_rates_absolute_tolerance_in_both_integrators(numba, robot2):
    # the job's split tolerances (lmihinf.job.SIM_TOLERANCES): a larger absolute tolerance
    # on the rates only; both integrators read it the same way, and it changes the run
    K = pd_controller()
    kw = dict(t_final=0.5, noise=band_limited_noise(1.0, seed=4), friction=True, rtol=1e-5, atol=3e-7)
    ref = simulate(robot2, K, method="LSODA", **dict(kw, rtol=1e-10, atol=1e-12))
    same = simulate(robot2, K, method="compiled", **kw)
    assert simulate(robot2, K, method="compiled", rate_atol=3e-7, **kw).stats["steps"] == same.stats["steps"]
    split = simulate(robot2, K, method="compiled", rate_atol=9e-6, **kw)
    lsoda = simulate(robot2, K, method="LSODA", rate_atol=9e-6, **kw)
    assert split.stats["rate_atol"] == 9e-6 and same.stats["rate_atol"] == 3e-7
    assert split.stats["steps"] < same.stats["steps"]
    err_split, err_lsoda = (np.abs(s.theta - ref.theta).max() for s in (split, lsoda))
    assert err_split < 5 * err_lsoda + 1e-9, (err_split, err_lsoda)
    assert lsoda.stats["nfev"] != simulate(robot2, K, method="LSODA", **kw).stats["nfev"]
    with pytest.raises(SimulationError, match="rate_atol"):
        simulate(robot2, K, method="compiled", rate_atol=0.0, **kw)


def test_rate_atol_per_generalized_coordinate(numba, robot2):
    # one rate tolerance per coordinate (joints, then modes): all equal is the scalar's run
    # bit for bit in both integrators; a looser one on the joint rates alone changes it
    K = pd_controller()
    kw = dict(t_final=0.3, noise=band_limited_noise(1.0, seed=4), friction=True, rtol=1e-5, atol=3e-7)
    nd = robot2.n_joints + robot2.n_modes
    runs = {}
    for method in ("compiled", "LSODA"):
        scalar = runs[method] = simulate(robot2, K, method=method, rate_atol=9e-6, **kw)
        vector = simulate(robot2, K, method=method, rate_atol=np.full(nd, 9e-6), **kw)
        np.testing.assert_array_equal(vector.theta, scalar.theta)
        np.testing.assert_array_equal(vector.q, scalar.q)
        assert vector.stats["nfev"] == scalar.stats["nfev"] and vector.stats["rate_atol"] == [9e-6] * nd
    joints = np.r_[np.full(robot2.n_joints, 9e-4), np.full(robot2.n_modes, 9e-6)]
    loose = simulate(robot2, K, method="compiled", rate_atol=joints, **kw)
    assert loose.stats["steps"] < runs["compiled"].stats["steps"]
    for bad, what in ((np.full(nd + 1, 1e-6), "shape"), (np.r_[np.full(nd - 1, 1e-6), -1.0], "> 0"),
                      ("x", "number"), (True, "number"), ([True] * nd, "number"), (["1e-6"] * nd, "number"),
                      ([None] * nd, "number"), (np.nan, "> 0")):
        with pytest.raises(SimulationError, match=f"rate_atol: .*{what}"):
            simulate(robot2, K, method="compiled", rate_atol=bad, **kw)
    # numpy scalars and 0-d arrays are numbers like any
    for same in (np.float32(9e-6), np.array(9e-6)):
        run = simulate(robot2, K, method="compiled", rate_atol=same, **kw)
        assert run.stats["rate_atol"] == float(np.float64(same)) and isinstance(run.stats["rate_atol"], float)
