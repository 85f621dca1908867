"""Tests of the LMI synthesis method (lmihinf.lmi): issue 3 and the LMI half of issue 8.

References are independent of the LMI code: the closed-loop norm by lmihinf.hinfnorm
(inside the verification), and the optimal gamma by the Riccati method
(lmihinf.riccati, Glover-Doyle with a bisection to 1e-10).
"""

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import lmihinf
from lmihinf import examples
from lmihinf.analysis import hinfnorm

BACKOFF = lmihinf.DEFAULT_SETTINGS.lmi_backoff


def riccati_gamma(P):
    from lmihinf.riccati import synthesize

    return synthesize(P).gamma_opt


def assert_verified(res, P):
    """Stable closed loop, independent norm <= design level, within (1 + 2 backoff) gamma_opt."""
    assert res.verification.passed, res.verification.summary()
    assert res.K.dt == P.dt
    norm, _ = hinfnorm(P.lft(res.K))
    np.testing.assert_allclose(norm, res.gamma, rtol=1e-8)
    assert res.gamma <= res.gamma_design * (1 + 1e-7)
    assert res.gamma <= (1 + 2 * BACKOFF) * res.gamma_opt


# --- bad input and infeasibility -----------------------------------------------------
def test_bad_gamma_names_argument():
    P = examples.sb10fd_example()
    with pytest.raises(lmihinf.DimensionError, match="gamma"):
        lmihinf.hinfsyn(P, gamma=-1.0)


def test_unknown_option_is_named():
    P = examples.sb10fd_example()
    with pytest.raises(lmihinf.DimensionError, match="bogus"):
        lmihinf.lmi.synthesize(P, bogus=1)


def test_bad_settings_type():
    with pytest.raises(lmihinf.DimensionError, match="settings"):
        lmihinf.hinfsyn(examples.sb10fd_example(), settings={"lmi_eps": 1e-8})


def test_not_a_plant():
    with pytest.raises(lmihinf.DimensionError, match="P"):
        lmihinf.hinfsyn(np.eye(2))


@pytest.mark.parametrize("factory, cause", [(examples.unstabilizable_plant, "stabilizable"),
                                            (examples.undetectable_plant, "detectable")])
@pytest.mark.parametrize("dt", [0.0, 1.0])
def test_no_stabilizing_controller_raises(factory, cause, dt):
    with pytest.raises(lmihinf.InfeasibleError, match=cause):
        lmihinf.hinfsyn(factory(dt=dt), method="lmi")


# --- regular continuous plants ------------------------------------------------------
def test_sb10fd_example_d11_d22_loop_shift():
    P = examples.sb10fd_example()
    assert np.any(P.D22)
    res = lmihinf.hinfsyn(P, method="lmi")
    assert_verified(res, P)
    K, CL, gamma, info = res
    assert gamma == res.gamma and info["gamma_opt"] == res.gamma_opt
    # the LMI optimum is not below the true optimum by more than the documented accuracy
    assert res.gamma_opt >= riccati_gamma(P) * (1 - 1e-3)


def test_two_block_random_plant_gamma_opt_close_to_riccati():
    P = examples.random_plant(6, 3, 2, 3, 2, rng=0)
    res = lmihinf.hinfsyn(P, method="lmi")
    assert_verified(res, P)
    np.testing.assert_allclose(res.gamma_opt, riccati_gamma(P), rtol=1e-6)
    assert res.stats["polish"] == "converged"


@pytest.mark.parametrize("name", ["sb10fd", "random6", "random6_d11", "random4_one_block"])
def test_gamma_opt_within_1e6_of_riccati(name):
    P = {"sb10fd": lambda: examples.sb10fd_example(),
         "random6": lambda: examples.random_plant(6, 3, 2, 3, 2, rng=0),
         "random6_d11": lambda: examples.random_plant(6, 3, 2, 3, 2, rng=1, d11=True),
         "random4_one_block": lambda: examples.random_plant(4, 2, 1, 2, 2, rng=2)}[name]()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmihinf.NumericalWarning)
        res = lmihinf.hinfsyn(P, method="lmi")
    assert res.verification.passed, res.verification.summary()
    np.testing.assert_allclose(res.gamma_opt, riccati_gamma(P), rtol=1e-6)
    assert res.stats["polish"] == "converged"
    # the raw SDP value is kept for inspection and the polish stayed in its window
    sdp = res.stats["gamma_opt_sdp"]
    assert sdp * (1 - 5e-2) <= res.gamma_opt <= sdp * (1 + 1e-3)


def test_stiff_mixed_sensitivity_gamma_opt():
    """Ex. 2.11 (the plain SDP ends 'optimal_inaccurate' 0.9 % above): gamma_opt polished
    to the Riccati optimum."""
    P = examples.mixed_sensitivity_sp211()
    res = lmihinf.hinfsyn(P, method="lmi")
    np.testing.assert_allclose(res.gamma_opt, riccati_gamma(P), rtol=1e-6)
    assert res.stats["polish"] == "converged"


def test_stiff_mixed_sensitivity_controller_verified():
    P = examples.mixed_sensitivity_sp211()
    res = lmihinf.hinfsyn(P, method="lmi")
    assert res.verification.passed, res.verification.summary()
    assert res.gamma <= res.gamma_design * (1 + 1e-7)


@pytest.mark.parametrize("name", [
    "sb10fd",
    "random8",
    "sp211",
])
def test_first_controller_solve_within_two_backoffs(name):
    """One controller construction at the first backoff, no recovery, within
    (1 + 2 backoff) gamma_opt."""
    P = {"sb10fd": examples.sb10fd_example,
         "random8": lambda: examples.random_plant(8, 3, 2, 3, 2, rng=np.random.default_rng(1)),
         "sp211": examples.mixed_sensitivity_sp211}[name]()
    with warnings.catch_warnings():
        warnings.simplefilter("error", lmihinf.NumericalWarning)  # a recovery would warn
        res = lmihinf.hinfsyn(P, method="lmi")
    ctrl = [s for s in res.stats["solves"] if s["phase"] == "controller"]
    assert len(ctrl) == 1 and "recoveries" not in res.stats
    assert_verified(res, P)


def test_requested_gamma_met_or_infeasible():
    P = examples.random_plant(6, 3, 2, 3, 2, rng=0)
    g = riccati_gamma(P)
    res = lmihinf.hinfsyn(P, method="lmi", gamma=1.2 * g)
    assert res.verification.passed
    assert res.gamma < 1.2 * g
    assert res.gamma_design == 1.2 * g
    with pytest.raises(lmihinf.InfeasibleError, match="gamma"):
        lmihinf.hinfsyn(P, method="lmi", gamma=0.9 * g)


def test_certificates_satisfy_coupling():
    P = examples.random_plant(6, 3, 2, 3, 2, rng=0)
    res = lmihinf.hinfsyn(P, method="lmi")
    n = P.nx
    for a, b in (("R", "S"), ("Y", "X")):
        A, B = res.certificate[a], res.certificate[b]
        assert A.shape == B.shape == (n, n)
        np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-9 * np.abs(A).max())
        # [[R, I], [I, S]] >= 0 up to the solver tolerance, relative to its size
        M = np.block([[A, np.eye(n)], [np.eye(n), B]])
        assert np.linalg.eigvalsh(M)[0] >= -1e-6 * np.linalg.norm(M, 2)


# --- singular plants (python-control issues 152, 367, 973) ---------------------------
@pytest.mark.parametrize("factory", [examples.pc_issue367_plant, examples.singular_d12_plant,
                                     examples.singular_d21_plant])
def test_singular_plants_verified(factory):
    P = factory()
    assert not lmihinf.check_assumptions(P).regular
    res = lmihinf.hinfsyn(P, method="lmi")
    assert_verified(res, P)


# --- discrete time (issue 8) ----------------------------------------------------------
def test_discrete_random_plant_matches_riccati():
    P = examples.random_plant(4, 2, 1, 2, 1, rng=0, dt=1.0)
    res = lmihinf.hinfsyn(P, method="lmi")
    assert_verified(res, P)
    np.testing.assert_allclose(res.gamma_opt, riccati_gamma(P), rtol=1e-6)


def test_sb10dd_example_verified():
    P = examples.sb10dd_example()
    res = lmihinf.hinfsyn(P, method="lmi")
    assert res.K.dt == P.dt == 1.0
    assert res.verification.passed, res.verification.summary()
    assert res.gamma <= res.gamma_design * (1 + 1e-7)
    np.testing.assert_allclose(res.gamma_opt, riccati_gamma(P), rtol=1e-6)
    assert res.stats["polish"] == "converged"


# --- the polish (lmihinf.lmi._polish) ---------------------------------------------------
def test_singular_plant_skips_polish():
    P = examples.singular_d12_plant()
    res = lmihinf.hinfsyn(P, method="lmi")
    assert res.stats["polish"] == "skipped"
    assert not any(s["phase"] == "polish" for s in res.stats["solves"])
    assert res.gamma_opt <= res.stats["gamma_opt_sdp"]


def test_polish_brackets_from_either_side():
    """From a value below the optimum the polish fails ('infeasible'); from any value
    above it, it widens its bracket downwards and converges to the Riccati optimum."""
    from lmihinf.lmi._polish import polish_gamma

    P = examples.sb10fd_example()
    b = P.blocks
    g = riccati_gamma(P)
    s = lmihinf.DEFAULT_SETTINGS
    low = polish_gamma(b, 0.0, 0.9 * g, s)      # infeasible even at 0.9 g (1 + 1e-3)
    assert low.status == "failed" and low.gamma is None and "infeasible" in low.reason
    for start in (1.2 * g, 3.0 * g, g * (1 + 3e-3)):
        r = polish_gamma(b, 0.0, start, s)
        assert r.status == "converged"
        np.testing.assert_allclose(r.gamma, g, rtol=1e-9)
        assert r.lower < r.gamma


def test_polish_is_the_riccati_iteration_then_the_bisection_then_the_sdp_value(monkeypatch):
    """On a regular plant gamma_opt is the Riccati method's gamma-iteration; when that
    method refuses the plant, the bisection of lmi/_polish.py; when that fails too, the
    best SDP value."""
    from lmihinf import riccati
    from lmihinf.lmi import _gamma_opt, _polish

    P = examples.sb10fd_example()
    res = lmihinf.hinfsyn(P, method="lmi")
    assert res.stats["polish"] == "converged"
    assert [s.get("source") for s in res.stats["solves"] if s["phase"] == "polish"] == ["riccati_method"]
    np.testing.assert_allclose(res.gamma_opt, riccati_gamma(P), rtol=1e-12)

    def refuse(*a, **k):
        raise lmihinf.AssumptionError("forced")

    monkeypatch.setattr(riccati, "optimum", refuse)
    res = lmihinf.hinfsyn(P, method="lmi")
    assert res.stats["polish"] == "converged"
    assert any(s["phase"] == "polish" and s.get("tests") for s in res.stats["solves"])
    np.testing.assert_allclose(res.gamma_opt, riccati_gamma(P), rtol=1e-6)

    monkeypatch.setattr(_gamma_opt, "polish_gamma",
                        lambda b, dt, g, s: _polish.PolishResult("failed", None, "forced", 2))
    res = lmihinf.hinfsyn(P, method="lmi")
    assert res.stats["polish"] == "failed"
    assert res.gamma_opt == min(res.stats["gamma_opt_sdp"], res.gamma)
    assert res.verification.passed


def test_sampled_pole_near_integrator_gamma_opt_matches_riccati():
    # trust.json: the polish's first test fails on this sampled plant and the discrete
    # SDP value is 12 % above the optimum; the Riccati method's iteration is taken
    import stress_synthesis as ss
    from test_stress_synthesis import _K as ss_controller
    from test_stress_synthesis import _plant

    m = next(m for m in ss.members() if m.key == "pole1e-5/A=0.0001/W1/W2=const/SKS/dt=0.001/augw")
    pl, P = _plant(m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmihinf.NumericalWarning)
        res = lmihinf.hinfsyn(P, method="lmi")
    assert res.verification.passed
    # independent of both methods: the verified bisection reference (a level at which a
    # controller checked by the 30-digit norm exists) and the 30-digit norm of the loop
    ref = ss.reference_gamma(pl)
    assert res.gamma_opt <= ref.gamma * (1.0 + 1e-8)  # the SDP value was 12 % above it
    assert res.gamma >= ss.hp_norm(pl, ss_controller(res)) * (1.0 - 1e-8)
    np.testing.assert_allclose(res.gamma_opt, riccati_gamma(P), rtol=1e-9)


def test_sampled_two_mass_designed_on_the_bilinear_image():
    # trust.json: the discrete elimination SDP gave gamma_opt 1.3641 on the similar
    # realization, 25 % above the verified reference 1.0905 (the Riccati method refuses
    # the plant); the pipeline on the bilinear image gives the same optimum in both
    import stress_synthesis as ss
    from test_stress_synthesis import _K as ss_controller
    from test_stress_synthesis import _plant

    gammas = []
    for realization in ("augw", "similar"):
        key = f"twomass/A=1e-06/W1/W2=lead/SKS/dt=0.001/{realization}"
        pl, P = _plant(next(m for m in ss.members() if m.key == key))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", lmihinf.NumericalWarning)
            res = lmihinf.hinfsyn(P, method="lmi")
        assert res.stats["bilinear"] == "standard" and res.K.dt == P.dt
        assert res.verification.passed
        ref = ss.reference_gamma(pl)   # verified bisection: an achievable level (upper bound)
        assert res.gamma_opt <= ref.gamma * (1.0 + 1e-8), realization
        assert res.gamma >= ss.hp_norm(pl, ss_controller(res)) * (1.0 - 1e-8), realization
        gammas.append(res.gamma_opt)
    np.testing.assert_allclose(gammas[1], gammas[0], rtol=1e-6)


def test_polish_discrete_bilinear_image_matches_riccati():
    from lmihinf.lmi._polish import polish_gamma

    P = examples.random_plant(5, 2, 1, 2, 1, rng=4, dt=0.5)
    g = riccati_gamma(P)
    r = polish_gamma(P.blocks, P.dt, g * (1 + 2e-2), lmihinf.DEFAULT_SETTINGS)
    assert r.status == "converged"
    np.testing.assert_allclose(r.gamma, g, rtol=1e-9)


# --- bounded-real-lemma analysis LMI ---------------------------------------------------
def test_hinfnorm_lmi_discrete_matches_hinfnorm_and_certificate_holds():
    P = examples.random_plant(4, 2, 1, 2, 1, rng=0, dt=1.0)
    CL = lmihinf.hinfsyn(P, method="lmi").closed_loop
    g, Pc = lmihinf.hinfnorm_lmi(CL)
    np.testing.assert_allclose(g, hinfnorm(CL)[0], rtol=1e-6)
    A, B, C, D = (np.asarray(M) for M in (CL.A, CL.B, CL.C, CL.D))
    M = np.block([[A.T @ Pc @ A - Pc, A.T @ Pc @ B, C.T],
                  [B.T @ Pc @ A, B.T @ Pc @ B - g * np.eye(B.shape[1]), D.T],
                  [C, D, -g * np.eye(C.shape[0])]])
    assert np.linalg.eigvalsh(M)[-1] <= 1e-8 * np.abs(M).max()


def test_hinfnorm_lmi_unstable_is_inf():
    g, Pc = lmihinf.hinfnorm_lmi((np.array([[1.0]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1))))
    assert g == float("inf") and Pc is None


def random_stable_system(n, m, p, rng, dt=0.0):
    """A random stable (A, B, C, D[, dt]) with well-separated poles."""
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    ev = np.linalg.eigvals(A)
    if dt > 0:
        A = A * (0.9 / max(np.abs(ev).max(), 1e-12))
    else:
        A = A - (ev.real.max() + 0.5) * np.eye(n)
    return (A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m)), dt)


@pytest.mark.parametrize("dt", [0.0, 0.1])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hinfnorm_lmi_matches_hinfnorm(seed, dt):
    sys = random_stable_system(5, 2, 2, np.random.default_rng(seed), dt)
    g, Pc = lmihinf.hinfnorm_lmi(sys)
    np.testing.assert_allclose(g, hinfnorm(sys)[0], rtol=1e-6)
    assert np.linalg.eigvalsh(Pc)[0] > 0


# --- gamma* = 0 ------------------------------------------------------------------------
def test_zero_optimum_plant_gets_small_verified_gamma():
    P = examples.python_control_hinfsyn_plant()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmihinf.NumericalWarning)
        res = lmihinf.hinfsyn(P, method="lmi")
    assert res.verification.passed, res.verification.summary()
    assert abs(res.gamma_opt) <= 1e-6
    assert res.gamma <= 1e-3  # the data are of unit size; gamma* = 0 exactly


# --- state feedback ----------------------------------------------------------------------
@pytest.mark.parametrize("dt", [0.0, 1.0])
def test_state_feedback_static_gain_verified_and_optimal(dt):
    P = examples.random_plant(4, 2, 1, 2, 1, rng=3, dt=dt)
    res = lmihinf.hinfsyn_state_feedback(P)
    assert res.K.nstates == 0 and res.K.D.shape == (P.nu, P.nx)
    assert res.verification.passed, res.verification.summary()
    assert res.gamma <= (1 + 2 * BACKOFF) * res.gamma_opt
    # static state feedback is optimal among all full-state controllers: the
    # output-feedback LMI on the full-state plant gives the same optimum
    full = lmihinf.hinfsyn(res.plant, method="lmi")
    np.testing.assert_allclose(res.gamma_opt, full.gamma_opt, rtol=1e-3)
    # closed loop by hand: A + B2 F, B1, C1 + D12 F, D11
    F = res.K.D
    cl = (P.A + P.B2 @ F, P.B1, P.C1 + P.D12 @ F, P.D11, dt)
    np.testing.assert_allclose(hinfnorm(cl)[0], res.gamma, rtol=1e-8)


def test_state_feedback_unstabilizable_raises():
    with pytest.raises(lmihinf.InfeasibleError, match="stabiliz"):
        lmihinf.hinfsyn_state_feedback(examples.unstabilizable_plant())


# --- property tests ------------------------------------------------------------------------
@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 8), nw=st.integers(1, 3), nu=st.integers(1, 2), seed=st.integers(0, 10**6),
       discrete=st.booleans())
def test_property_returned_controllers_are_verified(n, nw, nu, seed, discrete):
    ny = min(nw, 2)
    nz = nu + 1
    P = examples.random_plant(n, nw, nu, nz, ny, rng=seed, dt=1.0 if discrete else 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmihinf.NumericalWarning)
        try:
            res = lmihinf.hinfsyn(P, method="lmi")
        except lmihinf.SolverError as exc:  # allowed outcome: a named solver status, never a bad K
            assert exc.status is not None
            return
    assert res.verification.passed and res.K.dt == P.dt
    assert res.gamma <= res.gamma_design * (1 + 1e-7)
    # no controller beats the optimum (Riccati reference, independent code)
    assert res.gamma >= riccati_gamma(P) * (1 - 1e-7)


@pytest.mark.parametrize("sparse", [False, True])
@pytest.mark.parametrize("shape, rank", [((2, 9), 2), ((3, 7), 2), ((1, 5), 1), ((4, 4), 4), ((3, 6), 0)])
def test_null_basis_spans_the_null_space(shape, rank, sparse):
    from lmihinf.lmi._linalg import null_basis

    rng = np.random.default_rng(7)
    rows, cols = shape
    M = rng.standard_normal((rows, rank)) @ rng.standard_normal((rank, cols)) if rank else np.zeros(shape)
    N = null_basis(M, 1e-10, sparse=sparse)
    assert N.shape == (cols, cols - rank)
    np.testing.assert_allclose(M @ N, 0.0, atol=1e-12 * max(1.0, np.abs(M).max()))
    if not N.shape[1]:
        return
    assert np.linalg.matrix_rank(N) == cols - rank
    if sparse:
        # all but `rank` rows are unit vectors: the sparsity the SDP's KKT system relies on
        unit = [i for i in range(cols) if np.count_nonzero(N[i]) == 1 and np.abs(N[i]).max() == 1.0]
        assert len(unit) >= cols - rank
    else:
        np.testing.assert_allclose(N.T @ N, np.eye(cols - rank), atol=1e-12)


@pytest.mark.parametrize("method", ["lmi", "riccati"])
def test_static_plant_is_refused_with_a_named_error(method):
    P = lmihinf.GeneralizedPlant(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((0, 1)), np.zeros((1, 0)),
                                 np.zeros((1, 0)), [[0.5]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(lmihinf.DimensionError, match="A: synthesis needs at least one state"):
        lmihinf.hinfsyn(P, method=method)
