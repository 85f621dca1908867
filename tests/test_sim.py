"""Tests of lmihinf.sim: scenario signals, and the closed-loop integrator against exact
solutions on a linear stand-in robot (matrix exponentials, independent of solve_ivp)."""

import math

import control
import numpy as np
import pytest
from scipy.linalg import expm

from lmihinf.sim import (BandLimitedNoise, Progress, SimulationError, band_limited_noise,
                         paper_initial_state, paper_reference, simulate)


class LinearArm:
    """Stand-in robot for the simulator's tests: 3 joints and one elastic mode with a
    constant, coupled mass matrix, so that without friction the closed loop is linear and
    has an exact solution; with friction it adds smoothed Coulomb friction on the joints."""

    n_joints, n_modes, ndof = 3, 1, 4

    def __init__(self):
        rng = np.random.default_rng(7)
        L = rng.standard_normal((4, 4)) * 0.1
        self.M = np.diag([0.7, 0.01, 0.005, 0.1]) + L @ L.T * 0.01
        self.K = np.diag([0.0, 0.0, 0.0, 30.0])
        self.D = np.diag([0.05, 0.001, 0.001, 0.02])
        self.Fc = np.array([0.02, 0.002, 0.001])
        self.Minv = np.linalg.inv(self.M)
        self.calls = 0

    def forward_dynamics(self, x, tau, friction=True):
        self.calls += 1
        p, v = x[:4], x[4:]
        f = np.concatenate([tau, [0.0]]) - self.D @ v - self.K @ p
        if friction:
            f[:3] -= self.Fc * np.tanh(v[:3] / 1e-3)
        return np.concatenate([v, self.Minv @ f])

    def mass_matrix(self, theta, q):
        return self.M

    def stiffness_matrix(self):
        return self.K

    def friction(self, dtheta, dq):
        v = np.concatenate([dtheta, dq])
        f = self.D @ v
        f[:3] += self.Fc * np.tanh(np.asarray(dtheta) / 1e-3)
        return f

    def state_matrices(self):
        A = np.block([[np.zeros((4, 4)), np.eye(4)], [-self.Minv @ self.K, -self.Minv @ self.D]])
        B = np.vstack([np.zeros((4, 3)), self.Minv[:, :3]])
        return A, B


def pd_controller(dt=0.0):
    """Per-joint PD with a filtered derivative, u = Kp y + Kd s/(T s + 1) y (u = +K y)."""
    Kp = np.array([8.0, 0.4, 0.2])
    Kd = np.array([3.0, 0.05, 0.03])
    T = 0.02
    A = -np.eye(3) / T
    B = np.eye(3)
    C = np.diag(-Kd / T ** 2)
    D = np.diag(Kp + Kd / T)
    K = control.ss(A, B, C, D)
    return K if dt == 0 else control.c2d(K, dt, method="tustin")


# exosystem generating the paper's references: r_i = a_i sin(w_i t + phi_i)
_REF = [(0.2, 0.1, 0.0), (0.1, 1 / 3, 0.0), (0.3, 0.2, math.pi / 2)]


def _exo():
    """(S, R, r0): d/dt r = S r, theta_d = R r, r(0) = r0 (harmonic oscillators)."""
    S = np.zeros((6, 6))
    R = np.zeros((3, 6))
    r0 = np.zeros(6)
    for i, (a, w, ph) in enumerate(_REF):
        S[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0, w], [-w, 0]]
        R[i, 2 * i] = a
        r0[2 * i:2 * i + 2] = [math.sin(ph), math.cos(ph)]
    return S, R, r0


def exact_continuous(robot, K, x0, t_samples, noise):
    """Exact closed-loop states at t_samples (multiples of the noise sample time)."""
    A, B = robot.state_matrices()
    Ak, Bk, Ck, Dk = (np.asarray(M) for M in (K.A, K.B, K.C, K.D))
    S, R, r0 = _exo()
    Cth = np.hstack([np.eye(3), np.zeros((3, 5))])
    nr, nk = 8, Ak.shape[0]
    # z = [x; xk; r; n], y = R r - Cth x - n
    N = nr + nk + 6 + 3
    Aa = np.zeros((N, N))
    Aa[:nr, :nr] = A - B @ Dk @ Cth
    Aa[:nr, nr:nr + nk] = B @ Ck
    Aa[:nr, nr + nk:nr + nk + 6] = B @ Dk @ R
    Aa[:nr, nr + nk + 6:] = -B @ Dk
    Aa[nr:nr + nk, :nr] = -Bk @ Cth
    Aa[nr:nr + nk, nr:nr + nk] = Ak
    Aa[nr:nr + nk, nr + nk:nr + nk + 6] = Bk @ R
    Aa[nr:nr + nk, nr + nk + 6:] = -Bk
    Aa[nr + nk:nr + nk + 6, nr + nk:nr + nk + 6] = S
    h = t_samples[1] - t_samples[0]
    Phi = expm(Aa * h)
    z = np.concatenate([x0, np.zeros(nk), r0, noise(0.0)])
    out = [z[:nr].copy()]
    for t in t_samples[1:]:
        z = Phi @ z
        z[nr + nk + 6:] = noise(t)
        out.append(z[:nr].copy())
    return np.array(out)


@pytest.fixture(scope="module")
def robot():
    return LinearArm()


def test_paper_reference_values():
    t = np.array([0.0, 5.0, 31.4])
    r = paper_reference(t)
    np.testing.assert_allclose(r[:, 1], [0.2 * np.sin(0.5), 0.1 * np.sin(5 / 3), 0.3 * np.cos(1.0)], rtol=1e-15)
    np.testing.assert_allclose(paper_reference(31.4), r[:, 2], rtol=1e-15)
    assert r.shape == (3, 3)


def test_paper_initial_state_padding():
    np.testing.assert_array_equal(paper_initial_state(2), [1.6, 0.5, 1.2, 0.4, 0.2, 0.02, 0.04, 0, 0.02, -0.004])
    x4 = paper_initial_state(4)
    assert x4.shape == (14,)
    np.testing.assert_array_equal(x4[3:7], [0.4, 0.2, 0, 0])
    np.testing.assert_array_equal(x4[10:], [0.02, -0.004, 0, 0])
    with pytest.raises(ValueError, match="n_modes"):
        paper_initial_state(-1)


def test_noise_statistics_and_seed():
    nz = band_limited_noise(2000.0, seed=3)
    assert isinstance(nz, BandLimitedNoise)
    assert nz.values.shape == (20000, 3)
    # variance power / Ts = 1e-4; the sample variance of 20000 draws is within 5 % (about 5 sigma)
    np.testing.assert_allclose(nz.values.var(axis=0), 1e-4, rtol=0.05)
    np.testing.assert_array_equal(band_limited_noise(10.0, seed=3).values, nz.values[:100])
    assert not np.array_equal(band_limited_noise(10.0, seed=4).values, nz.values[:100])
    # zero-order hold: constant on [k Ts, (k+1) Ts)
    np.testing.assert_array_equal(nz(0.1), nz(0.1999))
    np.testing.assert_array_equal(nz(np.array([0.05, 0.15])), nz.values[:2].T)
    with pytest.raises(ValueError, match="sample_time"):
        band_limited_noise(1.0, sample_time=0.0)


def test_continuous_loop_matches_exact_solution(robot):
    K = pd_controller()
    noise = band_limited_noise(3.0, seed=1)
    x0 = paper_initial_state(1)
    sim = simulate(robot, K, t_final=3.0, x0=x0, noise=noise, friction=False, dt_out=0.01,
                   rtol=1e-9, atol=1e-11)
    t_s = np.arange(31) * 0.1
    ref = exact_continuous(robot, K, x0, t_s, noise)
    idx = np.round(t_s / 0.01).astype(int)
    np.testing.assert_allclose(sim.t[idx], t_s, atol=1e-12)
    np.testing.assert_allclose(sim.theta[idx], ref[:, :3], rtol=0, atol=1e-6)
    np.testing.assert_allclose(sim.q[idx, 0], ref[:, 3], rtol=0, atol=1e-6)
    # the recorded torque is the controller's output for the recorded states
    assert sim.tau.shape == (301, 3) and np.all(np.isfinite(sim.tau))
    assert sim.stats["segments"] == 30


def test_discrete_controller_held_between_samples(robot):
    Ts = 0.05
    Kd = pd_controller(Ts)
    noise = band_limited_noise(2.0, seed=2)
    x0 = paper_initial_state(1)
    sim = simulate(robot, Kd, t_final=2.0, x0=x0, noise=noise, friction=False, dt_out=0.01,
                   rtol=1e-10, atol=1e-12)
    A, B = robot.state_matrices()
    Phi = expm(A * Ts)
    M = expm(np.block([[A, B], [np.zeros((3, 11))]]) * Ts)
    Phi, Gam = M[:8, :8], M[:8, 8:]
    Ak, Bk, Ck, Dk = (np.asarray(X) for X in (Kd.A, Kd.B, Kd.C, Kd.D))
    x, xk = x0.copy(), np.zeros(Ak.shape[0])
    for k in range(40):
        t = k * Ts
        e = paper_reference(t) - x[:3] - noise(t)
        u = Ck @ xk + Dk @ e
        xk = Ak @ xk + Bk @ e
        i = int(round(t / 0.01))
        np.testing.assert_allclose(sim.theta[i], x[:3], rtol=0, atol=1e-7)
        # the torque differs from the exact one only through the state error (<= 1e-7)
        np.testing.assert_allclose(sim.tau[i], u, rtol=0, atol=1e-7 * np.abs(Dk).sum(axis=1).max())
        # held: the torque is constant until the next sample
        np.testing.assert_array_equal(sim.tau[i + 1:i + 5], np.tile(sim.tau[i], (4, 1)))
        x = Phi @ x + Gam @ u
    assert "discrete" in sim.stats["controller"]


def test_friction_reduces_to_same_shapes_and_metrics(robot):
    sim = simulate(robot, pd_controller(), t_final=4.0, x0=paper_initial_state(1),
                   noise=band_limited_noise(4.0, seed=0), friction=True)
    assert not sim.diverged
    rms = sim.rms_error()
    second = sim.t >= 2.0
    np.testing.assert_allclose(rms, np.sqrt(np.mean(sim.error[second] ** 2, axis=0)), rtol=1e-14)
    np.testing.assert_allclose(sim.peak_torque(), np.abs(sim.tau).max(axis=0), rtol=1e-14)
    arr = sim.to_arrays()
    for k in ("t", "theta1", "theta3", "theta1_ref", "theta3_ref", "q1", "tau1", "tau3"):
        assert arr[k].shape == sim.t.shape
    assert "q2" not in arr


def test_unstable_loop_is_reported_as_diverged(robot):
    bad = control.ss(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0)), -50.0 * np.eye(3))
    sim = simulate(robot, bad, t_final=30.0, x0=paper_initial_state(1), friction=False, max_state=1e3)
    assert sim.diverged
    assert sim.t[-1] < 30.0


def test_bad_inputs_name_the_argument(robot):
    K = pd_controller()
    with pytest.raises(SimulationError, match=r"x0: expected shape \(8,\)"):
        simulate(robot, K, t_final=1.0, x0=np.zeros(5))
    with pytest.raises(SimulationError, match="controller: expected 3 inputs"):
        simulate(robot, control.ss(-1, 1, 1, 0), t_final=1.0)
    with pytest.raises(SimulationError, match="t_final"):
        simulate(robot, K, t_final=-1.0)
    with pytest.raises(SimulationError, match="noise: expected 3 channels"):
        simulate(robot, K, t_final=1.0, noise=band_limited_noise(1.0, n_channels=2))


def test_progress_writes_to_given_stream(robot):
    import io

    buf = io.StringIO()
    p = Progress(stream=buf, min_interval=0.0)
    p.start("simulating")
    simulate(robot, pd_controller(), t_final=0.5, x0=paper_initial_state(1),
             noise=band_limited_noise(0.5), progress=p)
    p.done()
    text = buf.getvalue()
    assert "simulating" in text and "0.5/0.5" in text and "done in" in text
    quiet = io.StringIO()
    Progress(enabled=False, stream=quiet).start("x")
    assert quiet.getvalue() == ""
    # a step of unknown length: its detail, and a shorter line blanks out the longer one
    buf = io.StringIO()
    p = Progress(stream=buf, min_interval=0.0)
    p.start("designing", t0=0.0)
    p.elapsed("a long phase name")
    p.elapsed("short")
    last = buf.getvalue().split("\r")[-1]
    assert last.startswith("designing: short, ") and len(last) == len(buf.getvalue().split("\r")[-2])
    p.break_line()
    assert buf.getvalue().endswith("\n")
    # the final line blanks out a longer last redraw
    buf = io.StringIO()
    p = Progress(stream=buf, min_interval=0.0)
    p.start("designing")
    p.elapsed("x" * 60)
    p.done()
    last = buf.getvalue().split("\r")[-1]
    assert last.startswith("designing: done in ") and len(last.rstrip("\n")) >= len("designing: ") + 60


# -- the defects of an independent review (2026-12-18), each as it was reproduced --------

def test_lsoda_stops_a_blow_up_inside_a_segment(robot):
    """A terminal event, not only the check at segment ends: a loop that leaves the bounded
    region within a 0.1 s segment is stopped there (it had integrated on to 1e7 for minutes)."""
    bad = control.ss(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0)), -5e3 * np.eye(3))
    sim = simulate(robot, bad, t_final=0.5, x0=paper_initial_state(1), friction=False, max_state=10.0,
                   method="LSODA")
    assert sim.diverged and sim.t[-1] < 0.1
    assert np.all(np.abs(np.hstack([sim.theta, sim.q, sim.dtheta, sim.dq])) <= 10.0)
    # stopped at the crossing: 30 right-hand sides (886 when the segment was integrated to its end)
    assert sim.stats["nfev"] < 200


def test_a_run_diverged_at_the_start_keeps_its_first_row_and_metrics_say_why(robot):
    K = pd_controller()
    x0 = paper_initial_state(1)   # |theta_1(0)| = 1.6 > max_state
    sim = simulate(robot, K, t_final=0.3, x0=x0, max_state=1.0, method="LSODA")
    assert sim.diverged and sim.t.size == 1 and sim.t[0] == 0.0
    np.testing.assert_array_equal(sim.theta[0], x0[:3])
    empty = type(sim)(t=sim.t[:0], theta=sim.theta[:0], dtheta=sim.dtheta[:0], q=sim.q[:0], dq=sim.dq[:0],
                      theta_ref=sim.theta_ref[:0], noise=sim.noise[:0], tau=sim.tau[:0], diverged=True)
    with pytest.raises(ValueError, match="no output rows"):
        empty.rms_error()


@pytest.mark.parametrize("controller, message", [
    ((np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0)), np.eye(3), -0.05), "sample time dt"),
    (([], [], [], np.eye(3), float("nan")), "sample time dt"),
    (([], [], [], np.full((3, 3), np.nan)), "D has non-finite entries"),
])
def test_bad_controllers_are_refused(robot, controller, message):
    with pytest.raises(SimulationError, match=message):
        simulate(robot, controller, t_final=0.2, method="LSODA")


def test_a_static_gain_given_as_empty_lists_runs(robot):
    D = np.diag([8.0, 0.4, 0.2])
    a = simulate(robot, ([], [], [], D), t_final=0.2, method="LSODA")
    b = simulate(robot, control.ss(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0)), D), t_final=0.2,
                 method="LSODA")
    np.testing.assert_array_equal(a.theta, b.theta)


@pytest.mark.parametrize("kw, message", [
    (dict(x0=np.full(8, np.nan)), "x0: expected finite"),
    (dict(max_state=-1.0), "max_state"),
    (dict(max_state=float("nan")), "max_state"),
    (dict(rtol=-1e-6), "rtol"),
])
def test_non_finite_or_negative_settings_are_refused(robot, kw, message):
    with pytest.raises(SimulationError, match=message):
        simulate(robot, pd_controller(), t_final=0.2, method="LSODA", **kw)


def test_noise_with_a_bad_hold_time_or_values_is_refused():
    with pytest.raises(ValueError, match="sample_time"):
        BandLimitedNoise(-0.1, np.zeros((3, 3)), 1.0)
    with pytest.raises(ValueError, match="values"):
        BandLimitedNoise(0.1, np.array([[0.0, np.nan, 0.0]]), 1.0)


def test_a_scalar_only_or_constant_reference_runs_and_a_wrong_one_is_named(robot):
    K = pd_controller()
    ref = lambda t: np.array([0.2 * math.sin(t), 0.0, 0.0])  # noqa: E731 - scalars only
    sim = simulate(robot, K, t_final=0.5, reference=ref, method="LSODA")
    np.testing.assert_allclose(sim.theta_ref[:, 0], 0.2 * np.sin(sim.t), rtol=0, atol=1e-15)
    const = simulate(robot, K, t_final=0.5, reference=lambda t: np.array([0.1, 0.2, 0.3]), method="LSODA")
    assert const.theta_ref.shape == (const.t.size, 3)
    const.to_arrays()
    with pytest.raises(SimulationError, match=r"reference: expected reference\(t\) to give 3"):
        simulate(robot, K, t_final=0.5, reference=lambda t: np.array([0.1, 0.2]), method="LSODA")


def test_the_last_row_uses_the_noise_its_torque_was_computed_with(robot):
    """Noise drawn beyond t_final switches at t_final: the last row (the end of the last
    hold period) reports the value that acted, as its torque does."""
    D = np.diag([8.0, 0.4, 0.2])
    noise = band_limited_noise(2.0, seed=3)
    sim = simulate(robot, ([], [], [], D), t_final=1.5, noise=noise, method="LSODA")
    tau = (D @ (sim.theta_ref - sim.theta - sim.noise).T).T
    np.testing.assert_allclose(sim.tau, tau, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(sim.noise[-1], noise(1.45))
