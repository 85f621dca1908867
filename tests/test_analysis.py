"""hinfnorm, h2norm and check_assumptions against SLICOT (slycot) and closed forms."""

import control
import numpy as np
import pytest
from hypothesis import example, given, settings as hsettings, strategies as st

import lmihinf
from lmihinf import DEFAULT_SETTINGS, GeneralizedPlant, examples
from lmihinf.analysis import AssumptionReport, check_assumptions, h2norm, hinfnorm

slycot = pytest.importorskip("slycot")


def _ab13dd(A, B, C, D, dt):
    """SLICOT AB13DD (reference peer), tol 1e-10."""
    n, m = B.shape
    p = C.shape[0]
    jobd = "D" if np.any(D) else "Z"
    g, _ = slycot.ab13dd("D" if dt else "C", "I", "N", jobd, n, m, p, A, np.eye(n), B, C, D, 1e-10)
    return float(g)


def _sigma_independent(A, B, C, D, omega, dt):
    """sigma_max of G at omega from python-control's frequency response (independent code)."""
    if np.isinf(omega):
        return float(np.linalg.norm(D, 2))
    sys = control.ss(A, B, C, D, dt if dt else 0)
    resp = sys(np.exp(1j * omega * dt) if dt else 1j * omega)
    return float(np.linalg.norm(np.atleast_2d(resp), 2))


def _random_stable(rng, n, m, p, dt, with_d):
    A = rng.standard_normal((n, n))
    if dt:
        A = A / (np.max(np.abs(np.linalg.eigvals(A))) * rng.uniform(1.05, 2.0))
    else:
        A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.05, 1.0)) * np.eye(n)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if with_d else np.zeros((p, m))
    return A, B, C, D


# -- hinfnorm against AB13DD -------------------------------------------------------------
@pytest.mark.parametrize("dt", [0.0, 1.0, 0.01])
@pytest.mark.parametrize("with_d", [False, True])
def test_hinfnorm_matches_ab13dd_on_random_systems(dt, with_d):
    rng = np.random.default_rng(1000 + int(with_d) + int(100 * dt))
    misses = 0
    for _ in range(12):
        n, m, p = (int(v) for v in rng.integers(1, [13, 4, 4]))
        A, B, C, D = _random_stable(rng, n, m, p, dt, with_d)
        g, w = hinfnorm((A, B, C, D, dt))
        ref = _ab13dd(A, B, C, D, dt)
        # The returned value is attained at omega_peak (checked with independent code) ...
        np.testing.assert_allclose(_sigma_independent(A, B, C, D, w, dt), g, rtol=1e-12)
        if g > ref * (1 + 1e-10):
            # ... so a larger value than AB13DD's means AB13DD stopped at a local peak.
            misses += 1
            continue
        np.testing.assert_allclose(g, ref, rtol=1e-10)
    assert misses <= 1


def test_hinfnorm_beats_ab13dd_local_peak():
    """A seeded system on which AB13DD (tol 1e-10) returns a local maximum, 3 % low."""
    rng = np.random.default_rng(0)
    for trial in range(65):
        n, m, p = rng.integers(1, 15), rng.integers(1, 4), rng.integers(1, 4)
        A = rng.standard_normal((n, n))
        A -= (max(np.linalg.eigvals(A).real) + rng.uniform(0.01, 1)) * np.eye(n)
        B, C = rng.standard_normal((n, m)), rng.standard_normal((p, n))
        D = rng.standard_normal((p, m)) * rng.integers(0, 2)
        if trial % 2:
            rng.uniform(1.01, 2)  # keep the stream as in the exploration script
    g, w = hinfnorm((A, B, C, D))
    ref = _ab13dd(A, B, C, D, 0.0)
    np.testing.assert_allclose(_sigma_independent(A, B, C, D, w, 0.0), g, rtol=1e-12)
    # a dense frequency sweep (independent code) confirms the larger peak
    sweep = max(_sigma_independent(A, B, C, D, x, 0.0) for x in np.linspace(0, 20, 2001))
    assert sweep > ref * 1.01
    assert g >= sweep * (1 - 1e-12)


# -- closed forms ----------------------------------------------------------------------
@pytest.mark.parametrize("zeta", [1e-2, 1e-3, 1e-4, 1e-5, 1e-6])
@pytest.mark.parametrize("wn", [1.0, 1e3])
def test_hinfnorm_lightly_damped_resonance(zeta, wn):
    """w_n^2 / (s^2 + 2 zeta w_n s + w_n^2): peak 1/(2 zeta sqrt(1-zeta^2)) at w_n sqrt(1-2 zeta^2)."""
    A = np.array([[0.0, 1.0], [-wn ** 2, -2 * zeta * wn]])
    B = np.array([[0.0], [wn ** 2]])
    C = np.array([[1.0, 0.0]])
    g, w = hinfnorm((A, B, C, np.zeros((1, 1))))
    np.testing.assert_allclose(g, 1 / (2 * zeta * np.sqrt(1 - zeta ** 2)), rtol=1e-10)
    # a peak of relative width ~zeta: an error of rtol in the value allows
    # zeta * w_n * sqrt(2 rtol) in the frequency
    assert abs(w - wn * np.sqrt(1 - 2 * zeta ** 2)) <= 2 * zeta * wn * np.sqrt(2e-10)


def test_hinfnorm_lightly_damped_mode_among_others():
    """A 1e-5-damped mode hidden between well-damped ones in a modal MIMO realization."""
    rng = np.random.default_rng(5)
    blocks, B, C = [], [], []
    for zeta, wn in ((0.3, 0.5), (1e-5, 7.0), (0.5, 40.0)):
        blocks.append(np.array([[-zeta * wn, wn * np.sqrt(1 - zeta ** 2)],
                                [-wn * np.sqrt(1 - zeta ** 2), -zeta * wn]]))
    from scipy.linalg import block_diag

    A = block_diag(*blocks)
    B = rng.standard_normal((6, 2))
    C = rng.standard_normal((2, 6))
    D = rng.standard_normal((2, 2))
    g, w = hinfnorm((A, B, C, D))
    np.testing.assert_allclose(g, _ab13dd(A, B, C, D, 0.0), rtol=1e-10)
    np.testing.assert_allclose(w, 7.0, rtol=1e-4)


@pytest.mark.parametrize("a,b", [(3.0, 1.0), (0.5, 2.0)])
def test_hinfnorm_first_order_with_feedthrough(a, b):
    """(s + a)/(s + b): peak a/b at omega = 0 if a > b, else 1 at omega = inf (D = 1)."""
    g, w = hinfnorm(control.tf([1.0, a], [1.0, b]))
    if a > b:
        np.testing.assert_allclose(g, a / b, rtol=1e-12)
        assert w == 0.0
    else:
        np.testing.assert_allclose(g, 1.0, rtol=1e-12)
        assert w == np.inf


def test_hinfnorm_all_pass_is_flat():
    g, _ = hinfnorm(control.tf([2.0, -2.0], [1.0, 1.0]))  # 2 (s - 1)/(s + 1)
    np.testing.assert_allclose(g, 2.0, rtol=1e-12)


def test_hinfnorm_static_and_empty():
    D = np.array([[1.0, 2.0], [3.0, 4.0]])
    g, w = hinfnorm((np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), D))
    np.testing.assert_allclose(g, np.linalg.norm(D, 2), rtol=1e-14)
    assert w == 0.0


@pytest.mark.parametrize("a", [0.5, -0.9, -0.999999])
def test_hinfnorm_discrete_first_order(a):
    """1/(z - a): peak 1/(1 - |a|) at z = 1 (a > 0) or z = -1 (a < 0, omega = pi/dt)."""
    dt = 0.1
    g, w = hinfnorm(([[a]], [[1.0]], [[1.0]], [[0.0]], dt))
    np.testing.assert_allclose(g, 1 / (1 - abs(a)), rtol=1e-10)
    np.testing.assert_allclose(w, 0.0 if a > 0 else np.pi / dt, rtol=1e-10, atol=1e-12)


def test_hinfnorm_discrete_lightly_damped_near_nyquist():
    """Poles r exp(+-j theta) with r = 1 - 1e-6, theta near pi: a sharp peak near z = -1."""
    r, th = 1 - 1e-6, np.pi - 1e-3
    A = np.array([[r * np.cos(th), -r * np.sin(th)], [r * np.sin(th), r * np.cos(th)]])
    B = np.array([[1.0], [0.0]])
    C = np.array([[1.0, 0.5]])
    D = np.array([[0.1]])
    g, w = hinfnorm((A, B, C, D, 1.0))
    np.testing.assert_allclose(g, _ab13dd(A, B, C, D, 1.0), rtol=1e-10)
    np.testing.assert_allclose(w, th, rtol=1e-5)


@pytest.mark.parametrize("sys", [
    control.tf([1.0], [1.0, -1.0]),                        # unstable pole s = 1
    control.tf([1.0], [1.0, 0.0]),                         # integrator
    control.tf([1.0], [1.0, 0.0, 4.0]),                    # undamped oscillator, +-2j
    control.ss([[1.0, 0.0], [0.0, -1.0]], [[0.0], [1.0]], [[0.0, 1.0]], [[0.0]]),  # hidden
    control.tf([1.0], [1.0, -1.0], 0.1),                   # discrete pole z = 1
    control.tf([1.0], [1.0, 1.5], 0.1),                    # discrete pole z = -1.5
])
def test_hinfnorm_unstable_is_inf(sys):
    g, _ = hinfnorm(sys)
    assert g == np.inf


def test_hinfnorm_unstable_reports_pole_frequency():
    _, w = hinfnorm(control.tf([1.0], [1.0, 0.0, 4.0]))
    np.testing.assert_allclose(w, 2.0, rtol=1e-12)


def test_hinfnorm_accepts_all_input_types():
    tf = control.tf([1.0], [1.0, 2.0, 1.0])
    ss = control.ss(tf)
    ref = hinfnorm(ss)[0]
    np.testing.assert_allclose(ref, 1.0, rtol=1e-12)
    for s in (tf, (ss.A, ss.B, ss.C, ss.D), [ss.A, ss.B, ss.C, ss.D, 0]):
        np.testing.assert_allclose(hinfnorm(s)[0], ref, rtol=1e-14)
    P = examples.python_control_hinfsyn_plant()
    np.testing.assert_allclose(hinfnorm(P)[0], hinfnorm(P.to_statespace())[0], rtol=1e-14)


@pytest.mark.parametrize("rtol", [0, -1e-3, 1.5, "tight"])
def test_hinfnorm_rejects_bad_rtol(rtol):
    with pytest.raises(ValueError, match="rtol"):
        hinfnorm(control.tf([1.0], [1.0, 1.0]), rtol=rtol)


@hsettings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(1, 8), dt=st.sampled_from([0.0, 0.5]),
       k=st.floats(1e-3, 1e3))
def test_hinfnorm_properties(seed, n, dt, k):
    """Scaling, state-coordinate invariance, and the lower-bound property on a grid."""
    rng = np.random.default_rng(seed)
    A, B, C, D = _random_stable(rng, n, 2, 2, dt, True)
    g, _ = hinfnorm((A, B, C, D, dt))
    gk, _ = hinfnorm((A, k * B, C, k * D, dt))
    np.testing.assert_allclose(gk, k * g, rtol=1e-9)
    T = rng.standard_normal((n, n)) + 3 * np.eye(n)
    Ti = np.linalg.inv(T)
    gt, _ = hinfnorm((Ti @ A @ T, Ti @ B, C @ T, D, dt))
    np.testing.assert_allclose(gt, g, rtol=1e-8)
    grid = np.linspace(0, np.pi / dt, 50) if dt else np.logspace(-2, 2, 50)
    assert max(_sigma_independent(A, B, C, D, x, dt) for x in grid) <= g * (1 + 1e-12)


# -- h2norm ----------------------------------------------------------------------------
def test_h2norm_closed_forms():
    a = 3.0
    np.testing.assert_allclose(h2norm(control.tf([1.0], [1.0, a])), np.sqrt(1 / (2 * a)), rtol=1e-13)
    # discrete 1/(z - a) + d: sum_k a^(2k) + d^2
    a, d = 0.6, 0.5
    np.testing.assert_allclose(h2norm(([[a]], [[1.0]], [[1.0]], [[d]], 1.0)),
                               np.sqrt(1 / (1 - a * a) + d * d), rtol=1e-13)


def test_h2norm_matches_ab13bd(rng):
    for dt in (0.0, 1.0):
        A, B, C, D = _random_stable(rng, 6, 2, 3, dt, dt > 0)
        ref = slycot.ab13bd("D" if dt else "C", "H", 6, 2, 3, A, B, C, D, 0.0)
        np.testing.assert_allclose(h2norm((A, B, C, D, dt)), ref, rtol=1e-10)


@pytest.mark.parametrize("sys", [control.tf([1.0, 0.0], [1.0, 1.0]),   # D != 0, continuous
                                 control.tf([1.0], [1.0, -1.0]),         # unstable
                                 control.tf([1.0], [1.0, -1.0], 1.0)])   # unstable discrete
def test_h2norm_inf_cases(sys):
    assert h2norm(sys) == np.inf


# -- check_assumptions -----------------------------------------------------------------
ITEM_KEYS = ["stabilizable", "detectable", "d12_rank", "d21_rank", "zeros_12", "zeros_21"]


@pytest.mark.parametrize("dt", [0.0, 0.1])
@pytest.mark.parametrize("factory,failing,exists", [
    (examples.unstabilizable_plant, "stabilizable", False),
    (examples.undetectable_plant, "detectable", False),
    (examples.singular_d12_plant, "d12_rank", True),
    (examples.singular_d21_plant, "d21_rank", True),
    (lambda dt: examples.imaginary_zero_plant(channel="d12", dt=dt), "zeros_12", True),
    (lambda dt: examples.imaginary_zero_plant(channel="d21", dt=dt), "zeros_21", True),
])
def test_each_violating_plant_fails_exactly_its_assumption(factory, failing, exists, dt):
    rep = check_assumptions(factory(dt=dt))
    assert [it.key for it in rep.items] == ITEM_KEYS
    assert [it.key for it in rep.failures()] == [failing]
    assert rep.regular is False
    assert rep.stabilizable_detectable is exists
    assert f"[FAIL] {rep[failing].name}" in repr(rep)


@pytest.mark.parametrize("factory,key,mode", [
    (examples.unstabilizable_plant, "stabilizable", 1.0),
    (examples.undetectable_plant, "detectable", 1.0),
])
def test_failing_modes_are_named(factory, key, mode):
    item = check_assumptions(factory())[key]
    np.testing.assert_allclose(item.data["failing_modes"], [mode], rtol=1e-12)
    assert "lambda = 1" in item.details


def test_failing_discrete_mode_is_named():
    item = check_assumptions(examples.unstabilizable_plant(dt=0.1))["stabilizable"]
    np.testing.assert_allclose(item.data["failing_modes"], [1.5], rtol=1e-12)
    assert "|z| >= 1" in item.details


@pytest.mark.parametrize("omega", [0.0, 1.0, 25.0])
@pytest.mark.parametrize("dt", [0.0, 0.01])
def test_boundary_zeros_are_located(omega, dt):
    item = check_assumptions(examples.imaginary_zero_plant(omega=omega, dt=dt))["zeros_12"]
    z = item.data["boundary_zeros"]
    expected = np.exp(1j * omega * dt) if dt else 1j * omega
    assert z.size == 2
    np.testing.assert_allclose(np.max(np.abs(z.imag)), abs(expected.imag), atol=1e-6)
    np.testing.assert_allclose(z.real, [expected.real] * 2, atol=1e-6)


def test_boundary_zero_found_through_tall_pencil_compression():
    """Append a zero row to C1/D12 (nz = 2 > nu = 1): the zeros at +-j stay."""
    P = examples.imaginary_zero_plant(omega=1.0)
    Q = P.replace(C1=np.vstack([P.C1, np.zeros((1, 2))]), D11=np.zeros((2, 1)),
                  D12=np.vstack([P.D12, [[0.0]]]))
    item = check_assumptions(Q)["zeros_12"]
    assert not item.passed
    np.testing.assert_allclose(np.sort(item.data["boundary_zeros"].imag), [-1.0, 1.0], atol=1e-8)


def test_tall_pencil_without_zeros_passes():
    P = examples.imaginary_zero_plant(omega=1.0)
    Q = P.replace(C1=np.vstack([P.C1, [[1.0, 0.0]]]), D11=np.zeros((2, 1)),
                  D12=np.vstack([P.D12, [[0.0]]]))
    assert check_assumptions(Q)["zeros_12"].passed


def test_normal_rank_deficient_pencil_fails():
    P = examples.singular_d12_plant().replace(C1=np.zeros((2, 2)))
    item = check_assumptions(P)["zeros_12"]
    assert not item.passed and item.data["normal_rank_deficient"]
    assert "every s" in item.details


def test_repeated_uncontrollable_mode():
    """A = I (double eigenvalue 1), one input: one copy of the mode is uncontrollable."""
    P = GeneralizedPlant(np.eye(2), [[1.0], [1.0]], [[1.0], [0.0]], [[1.0, 1.0]], [[1.0, 1.0]],
                         D12=[[1.0]], D21=[[1.0]])
    item = check_assumptions(P)["stabilizable"]
    assert not item.passed
    np.testing.assert_allclose(item.data["failing_modes"], [1.0], rtol=1e-12)


def test_tolerances_are_scale_aware():
    """Scaling all data by 1e-6 (or A's time scale by 1e4) changes no decision."""
    for factory in (examples.unstabilizable_plant, examples.singular_d12_plant,
                    lambda: examples.imaginary_zero_plant(omega=2.0), examples.sb10fd_example):
        P = factory()
        ref = [it.passed for it in check_assumptions(P)]
        small = GeneralizedPlant(*(1e-6 * M for M in P))
        assert [it.passed for it in check_assumptions(small)] == ref
        fast = P.replace(A=1e4 * P.A, B1=1e4 * P.B1, B2=1e4 * P.B2)
        assert [it.passed for it in check_assumptions(fast)] == ref


def test_axis_tolerance_comes_from_settings():
    """A zero at distance 1e-6 from the axis is on it only with a looser axis_rtol."""
    # (s^2 + 2e-6 s + 1 + 1e-12)/(s + 1)^2 has zeros at -1e-6 +- j
    A = [[0.0, 1.0], [-1.0, -2.0]]
    P = GeneralizedPlant(A, [[1.0], [0.0]], [[0.0], [1.0]], [[1e-12, 2e-6 - 2.0]], [[1.0, 0.0]],
                         D12=[[1.0]], D21=[[1.0]])
    assert check_assumptions(P)["zeros_12"].passed
    loose = DEFAULT_SETTINGS.replace(axis_rtol=1e-4)
    assert not check_assumptions(P, settings=loose)["zeros_12"].passed


def test_report_interfaces():
    rep = check_assumptions(examples.singular_d21_plant())
    assert isinstance(rep, AssumptionReport) and len(rep) == 6
    assert rep["d21_rank"].data["rank"] == 0 and rep["d21_rank"].data["required"] == 1
    md = rep.to_markdown()
    assert md.count("\n|") >= 7 and "**no**" in md and "D21 full row rank" in md
    for it in rep:
        assert it.meaning.strip() and it.details.strip()
    with pytest.raises(KeyError, match="d12_rank"):
        rep["nonexistent"]


def test_check_assumptions_rejects_non_plants():
    with pytest.raises(lmihinf.DimensionError, match="^P: expected a GeneralizedPlant"):
        check_assumptions(control.tf([1.0], [1.0, 1.0]))


# -- invariant zeros against AB08ND ------------------------------------------------------
def _ab08nd_zeros(A, B, C, D):
    import scipy.linalg as sla

    n, m = B.shape
    out = slycot.ab08nd(n, m, C.shape[0], A, B, C, D)
    nu, Af, Bf = out[0], out[-2], out[-1]
    return sla.eigvals(Af[:nu, :nu], Bf[:nu, :nu]) if nu else np.zeros(0, complex)


def _match_sorted(z, ref):
    assert z.size == ref.size
    for r in ref:  # greedy nearest matching (the sets are small and well separated)
        k = int(np.argmin(np.abs(z - r)))
        np.testing.assert_allclose(z[k], r, rtol=1e-7, atol=1e-9)
        z = np.delete(z, k)


@pytest.mark.parametrize("with_d", [False, True])
def test_invariant_zeros_square_match_ab08nd(rng, with_d):
    from lmihinf._assumptions import invariant_zeros

    for n, m in ((5, 1), (5, 2), (7, 3)):
        A, B, C = rng.standard_normal((n, n)), rng.standard_normal((n, m)), rng.standard_normal((m, n))
        D = rng.standard_normal((m, m)) if with_d else np.zeros((m, m))
        z, deficient = invariant_zeros(A, B, C, D)
        assert not deficient
        _match_sorted(z, _ab08nd_zeros(A, B, C, D))


@pytest.mark.parametrize("transpose", [False, True])
def test_invariant_zeros_of_tall_and_wide_pencils(rng, transpose):
    """Extra outputs that are combinations of the others keep the square system's zeros."""
    from lmihinf._assumptions import invariant_zeros

    n, m = 6, 2
    A, B, C = rng.standard_normal((n, n)), rng.standard_normal((n, m)), rng.standard_normal((m, n))
    D = rng.standard_normal((m, m))
    K = rng.standard_normal((2, m))
    Ct, Dt = np.vstack([C, K @ C]), np.vstack([D, K @ D])
    ref = _ab08nd_zeros(A, B, C, D)
    if transpose:
        z, _ = invariant_zeros(A.T, Ct.T, B.T, Dt.T)
    else:
        z, _ = invariant_zeros(A, B, Ct, Dt)
    _match_sorted(z, ref)
    _match_sorted(z, _ab08nd_zeros(A, B, Ct, Dt))


# -- badly scaled systems: 30-digit evaluation as the referee ----------------------------
def _sigma_mp(A, B, C, D, omega):
    """sigma_max(G(j omega)) in 30-digit arithmetic (mpmath; independent of numpy/LAPACK)."""
    import mpmath as mp

    with mp.workdps(30):
        n, m = B.shape
        M = mp.matrix(n, n)
        for i in range(n):
            for j in range(n):
                M[i, j] = (1j * mp.mpf(omega) if i == j else 0) - mp.mpf(A[i, j])
        X = mp.matrix(n, m)
        for k in range(m):
            xk = mp.lu_solve(M, mp.matrix([mp.mpf(v) for v in B[:, k]]))
            for i in range(n):
                X[i, k] = xk[i]
        G = mp.matrix(C.tolist()) * X + mp.matrix(D.tolist())
        ev = mp.eig(G.H * G, left=False, right=False)
        return float(mp.sqrt(max(mp.re(e) for e in ev)))


def test_hinfnorm_on_badly_scaled_systems_against_30_digit_evaluation():
    """States scaled over 6 decades, poles down to 1e-6 from the axis, D up to 1e3.

    Our value must be attained (30-digit evaluation at omega_peak), and at least the true
    value at AB13DD's peak frequency (AB13DD's own number is not used: on such data its
    evaluation error reaches 1e-3 relative).
    """
    rng = np.random.default_rng(11)
    for _ in range(8):
        n = int(rng.integers(2, 12))
        A = rng.standard_normal((n, n))
        A -= (np.max(np.linalg.eigvals(A).real) + 10 ** rng.uniform(-6, 0)) * np.eye(n)
        T = np.diag(10 ** rng.uniform(-3, 3, n))
        A = np.linalg.solve(T, A @ T) * 10 ** rng.uniform(-3, 4)
        B = np.linalg.solve(T, rng.standard_normal((n, 2))) * 10 ** rng.uniform(-3, 3)
        C = rng.standard_normal((3, n)) @ T
        D = rng.standard_normal((3, 2)) * rng.integers(0, 2) * 10 ** rng.uniform(-3, 3)
        g, w = hinfnorm((A, B, C, D))
        if np.isfinite(w):
            np.testing.assert_allclose(_sigma_mp(A, B, C, D, w), g, rtol=1e-8)
        _, w_ref = slycot.ab13dd("C", "I", "N", "D" if np.any(D) else "Z", n, 2, 3, A, np.eye(n),
                                 B, C, D, 1e-10)
        if np.isfinite(w_ref) and w_ref < 1e300:
            assert g >= _sigma_mp(A, B, C, D, float(w_ref)) * (1 - 1e-8)


@hsettings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(1, 7), lam=st.floats(0.05, 20.0),
       dual=st.booleans())
# found by hypothesis: a similarity of condition 7e3; the staircase alone reported 1.5000049
@example(seed=47658, n=6, lam=1.5, dual=True)
def test_hidden_uncontrollable_unstable_mode_is_found(seed, n, lam, dual):
    """An unstable mode lam decoupled from u (or y), hidden by a random similarity."""
    rng = np.random.default_rng(seed)
    A0 = rng.standard_normal((n, n)) - 3 * np.eye(n)
    A = np.block([[A0, rng.standard_normal((n, 1))], [np.zeros((1, n)), np.array([[lam]])]])
    B2 = np.vstack([rng.standard_normal((n, 1)), [[0.0]]])
    C2 = rng.standard_normal((1, n + 1))
    if dual:  # (C2, A) undetectable instead: transpose the structure
        A, B2, C2 = A.T, C2.T, B2.T
    T = rng.standard_normal((n + 1, n + 1)) + 4 * np.eye(n + 1)
    Ti = np.linalg.inv(T)
    P = GeneralizedPlant(Ti @ A @ T, Ti @ rng.standard_normal((n + 1, 2)), Ti @ B2,
                         rng.standard_normal((2, n + 1)) @ T, C2 @ T,
                         D12=[[0.0], [1.0]], D21=[[0.0, 1.0]])
    rep = check_assumptions(P)
    key = "detectable" if dual else "stabilizable"
    other = "stabilizable" if dual else "detectable"
    assert not rep[key].passed and not rep.stabilizable_detectable
    np.testing.assert_allclose(rep[key].data["failing_modes"].real, [lam], rtol=1e-6)
    assert rep[other].passed


def test_hinfnorm_feedthrough_dominated_mimo():
    """sigma_max(D) close to the norm: D^T D - gamma^2 I is nearly singular at every level
    tried, so the extended pencil (not the 2n Hamiltonian) decides the crossings."""
    rng = np.random.default_rng(8)
    for scale in (1e-2, 1e-4, 1e-6):
        A, B, C, _ = _random_stable(rng, 5, 2, 2, 0.0, False)
        D = np.diag([5.0, 0.01])
        g, w = hinfnorm((A, scale * B, C, D))
        # attained (so g <= the norm) ...
        np.testing.assert_allclose(_sigma_independent(A, scale * B, C, D, w, 0.0), g, rtol=1e-12)
        # ... and not below AB13DD nor a dense sweep (on the 1e-6 case AB13DD is low by 8e-9)
        sweep = max(_sigma_independent(A, scale * B, C, D, x, 0.0) for x in np.logspace(-3, 3, 600))
        assert g >= max(sweep, _ab13dd(A, scale * B, C, D, 0.0)) * (1 - 1e-10)
