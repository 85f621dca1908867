"""Tests of the redesigned LMI engine (issue 14): the recovery policy, the stats schema,
the certified bracket, never worse than the plain formulation, realization independence.

References: the plain Gahinet-Apkarian elimination SDP written independently in
``tests/plain_elimination.py`` (shares no code with lmihinf.lmi), the Riccati method
(Glover-Doyle, lmihinf.riccati), and the closed-loop norm by lmihinf.hinfnorm.
"""

import warnings

import numpy as np
import pytest

import lmihinf
from lmihinf import examples
from lmihinf._result import is_stable
from lmihinf._stabilizability import stabilizable
from lmihinf.lmi import _policy
from lmihinf.lmi._policy import Attempt, after

import lmi_plants
from plain_elimination import plain_gamma_plant


def _lmi(P, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmihinf.NumericalWarning)
        return lmihinf.hinfsyn(P, method="lmi", **kw)


# --- the recovery policy: a table ----------------------------------------------------
LAST = len(lmihinf.lmi._tuning.BACKOFF_FACTORS) - 1


@pytest.mark.parametrize("attempt, failure, fixed, expected", [
    (Attempt(), "solver", False, (Attempt(level=1),)),
    (Attempt(), "verification", False, (Attempt(level=1),)),
    (Attempt(level=LAST), "solver", False, (Attempt(level=0, weights=False),)),
    (Attempt(level=LAST, weights=False), "solver", False, ()),
    (Attempt(level=2, weights=False), "verification", False, (Attempt(level=3, weights=False),)),
    (Attempt(), "solver", True, (Attempt(weights=False),)),
    (Attempt(weights=False), "solver", True, ()),
    (Attempt(), "ill_posed", False, (Attempt(strictly_proper=True),)),
    (Attempt(strictly_proper=True), "ill_posed", False, ()),
])
def test_recovery_policy_table(attempt, failure, fixed, expected):
    assert after(attempt, failure, fixed) == expected


RIC = Attempt(source="riccati")


@pytest.mark.parametrize("attempt, failure, fixed, expected", [
    # a regular plant: the Riccati central controller at the same level, first
    (Attempt(), "solver", False, (RIC,)),
    (Attempt(), "verification", True, (RIC,)),
    (Attempt(), "ill_posed", False, (Attempt(strictly_proper=True),)),
    # then the ladder continues as after the change of variables
    (RIC, "solver", False, (Attempt(level=1),)),
    (RIC, "verification", True, (Attempt(weights=False),)),
    # at every backoff level of the normalized ladder (a central controller 0.5 % above
    # the optimum of a near-integrator plant failed its verification, 1 % passed)
    (Attempt(level=1), "solver", False, (Attempt(level=1, source="riccati"),)),
    (Attempt(level=1, source="riccati"), "verification", False, (Attempt(level=2),)),
    # not in the ladder without the normalization
    (Attempt(level=1, weights=False), "solver", False, (Attempt(level=2, weights=False),)),
])
def test_recovery_policy_table_regular_plant(attempt, failure, fixed, expected):
    assert after(attempt, failure, fixed, regular=True) == expected


EXPLICIT = Attempt(source="explicit")
SHORTCUT = Attempt(source="explicit", center=False)


@pytest.mark.parametrize("attempt, failure, fixed, regular, expected", [
    # the scaled gamma-optimal certificates, then the center, whatever the failure
    (SHORTCUT, "solver", False, False, (EXPLICIT,)),
    (SHORTCUT, "verification", True, True, (EXPLICIT,)),
    (SHORTCUT, "ill_posed", False, True, (EXPLICIT,)),
    # balanced coordinates, then the user's, then the change of variables
    (EXPLICIT, "solver", False, False, (Attempt(source="explicit", weights=False),)),
    (EXPLICIT, "verification", True, True, (Attempt(source="explicit", weights=False),)),
    (Attempt(source="explicit", weights=False), "solver", False, True, (Attempt(),)),
    (Attempt(source="explicit", weights=False), "ill_posed", True, False, (Attempt(),)),
])
def test_recovery_policy_table_explicit_first(attempt, failure, fixed, regular, expected):
    assert after(attempt, failure, fixed, regular) == expected


def test_first_attempt_is_explicit_in_continuous_time_only():
    assert _policy.first_attempt(0.0) == SHORTCUT
    assert _policy.first_attempt(0.1) == Attempt()
    assert _policy.is_shortcut(SHORTCUT) and not _policy.is_shortcut(EXPLICIT)


def test_recovery_policy_terminates_and_rejects_unknown_failures():
    seen, queue = [], [_policy.first_attempt(0.1)]
    while queue:
        a = queue.pop(0)
        assert a not in seen
        seen.append(a)
        queue = list(after(a, "solver")) + queue
    assert len(seen) == 2 * (LAST + 1)
    seen, queue = [], [_policy.first_attempt(0.0)]
    while queue:
        a = queue.pop(0)
        assert a not in seen
        seen.append(a)
        queue = list(after(a, "verification", regular=True)) + queue
    assert len(seen) == 3 + 3 * (LAST + 1)
    with pytest.raises(ValueError, match="failure"):
        after(Attempt(), "bogus")


# --- the stats schema -----------------------------------------------------------------
@pytest.mark.parametrize("method", ["lmi", "riccati"])
def test_stats_schema_is_common(method):
    res = lmihinf.hinfsyn(examples.sb10fd_example(), method=method)
    st = res.stats
    assert st["method"] == method and st["status"] == "verified"
    assert isinstance(st["times"], dict) and st["times"]["total"] > 0
    assert all(isinstance(v, float) and v >= 0 for v in st["times"].values())
    assert st["solves"] and all({"phase", "status"} <= set(s) for s in st["solves"])
    assert st["times"]["total"] >= max(v for k, v in st["times"].items() if k != "total")


@pytest.mark.parametrize("method", ["lmi", "riccati"])
def test_phases_are_announced_to_an_observer(method):
    from lmihinf import _stats

    seen, outer = [], []
    with _stats.observe(lambda what, info: outer.append(what)):
        with _stats.observe(lambda what, info: seen.append((what, info))):
            res = lmihinf.hinfsyn(examples.sb10fd_example(), method=method)
        _stats.announce("after")     # the outer observer is back
    lmihinf.hinfsyn(examples.sb10fd_example(), method=method)   # no observer: nothing recorded
    assert outer == ["after"]
    top = [w for w, info in seen if info["path"][:1] == (w,) or not info["path"]]
    # every timed phase of the result was announced, in the order of the pipeline
    assert set(res.stats["times"]) - {"total"} <= {w for w, _ in seen}
    order = ["prepare", "gamma_opt", "controller", "verify"] if method == "lmi" else \
        ["assumptions", "normalize", "gamma_search", "controller", "verify"]
    assert [w for w in dict.fromkeys(top)] == order
    sdps = [info for w, info in seen if w == "sdp"]
    if method == "lmi":
        assert sdps and sdps[0]["path"] == ("gamma_opt",) and sdps[0]["variables"] > 0
        assert all(isinstance(c, int) and c > 0 for c in sdps[0]["psd_cones"])
    else:
        assert not sdps


# --- boundary validation (issue 18 item 9) ----------------------------------------------
def test_settings_replace_unknown_field_is_a_lmihinf_error():
    with pytest.raises(lmihinf.DimensionError, match="bogus"):
        lmihinf.DEFAULT_SETTINGS.replace(bogus=1.0)
    with pytest.raises(lmihinf.DimensionError, match="lmi_eps"):
        lmihinf.DEFAULT_SETTINGS.replace(lmi_eps=-1.0)


@pytest.mark.parametrize("method", ["lmi", "riccati"])
def test_gamma_true_is_refused_by_both_methods(method):
    with pytest.raises(lmihinf.DimensionError, match="gamma"):
        lmihinf.hinfsyn(examples.sb10fd_example(), method=method, gamma=True)


# --- scale-aware stability and the cheap stabilizability test ----------------------------
def test_slow_plant_pole_beside_fast_controller_is_stable():
    # a weight pole at -1e-3 next to controller poles at -1e5: stable by any measure
    A_cl = np.diag([-1e-3, -1e5, -2e5])
    A_cl[0, 1] = 1e5
    assert is_stable(A_cl, 0.0)
    assert not is_stable(np.diag([1e-9, -1e5]), 0.0)


@pytest.mark.parametrize("dt", [0.0, 0.1])
def test_fast_stabilizability_agrees_with_pbh(dt):
    P = examples.unstabilizable_plant(dt)
    assert not stabilizable(P.A, P.B2, P.dt)
    assert stabilizable(P.A.T, P.C2.T, P.dt)
    rng = np.random.default_rng(4)
    A = rng.standard_normal((8, 8))
    B = rng.standard_normal((8, 2))
    assert stabilizable(A, B, dt)
    # an uncontrollable unstable mode
    A2 = np.block([[A, np.zeros((8, 1))], [np.zeros((1, 8)), np.array([[1.5 if dt else 0.5]])]])
    assert not stabilizable(A2, np.vstack([B, np.zeros((1, 2))]), dt)


# --- never worse than the plain formulation; the bracket --------------------------------
PLANTS = {
    "sb10fd": examples.sb10fd_example,
    "sgc97_ex7": examples.scherer_gahinet_chilali_ex7,
    "sp211": examples.mixed_sensitivity_sp211,
    "sp211_similar": lambda: lmi_plants.continuous_mixed_sensitivity("similar"),
    "sks_sampled": lambda: lmi_plants.sampled_mixed_sensitivity("S/KS"),
    # the change of variables fails here (Clarabel: margin < 0 at gamma_design); the
    # policy's Riccati construction at the same level must be taken and verified
    "sksT_sampled": lambda: lmi_plants.sampled_mixed_sensitivity("S/KS/T"),
    "random6": lambda: examples.random_plant(6, 2, 2, 2, 2, rng=np.random.default_rng(6)),
    "random6_dt": lambda: examples.random_plant(6, 2, 2, 2, 2, rng=np.random.default_rng(7), dt=0.1),
    "job_default": lambda: lmi_plants.paper("default"),
}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n == "job_default" else n
                                  for n in sorted(PLANTS)])
def test_gamma_opt_never_worse_than_plain_and_bracket_holds(name):
    P = PLANTS[name]()
    g_plain, status = plain_gamma_plant(P)
    res = _lmi(P)
    assert res.verification.passed
    if status == "optimal":
        assert res.gamma_opt <= g_plain * (1 + 1e-6)
    assert res.gamma_opt <= res.gamma_upper * (1 + 1e-12)
    np.testing.assert_allclose(lmihinf.hinfnorm(P.lft(res.K))[0], res.gamma_upper, rtol=1e-8)
    if res.gamma_lower is not None:
        assert res.gamma_lower <= res.gamma_opt
        if status == "optimal":
            # weak duality: below the independent plain primal value (its own tolerance)
            assert res.gamma_lower <= g_plain * (1 + 1e-6)
    try:
        g_ric = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    except lmihinf.AssumptionError:
        return
    np.testing.assert_allclose(res.gamma_opt, g_ric, rtol=1e-6)
    if res.gamma_lower is not None:
        assert res.gamma_lower <= g_ric * (1 + 1e-9)


def test_dc_motor_verified_at_the_backed_off_optimum():
    # near-integrators (poles at -1e-5, -2e-7): the center in the balanced coordinates and
    # the change of variables end with negative margins; a recovery of the policy (the
    # center in the user's coordinates, or the Riccati construction) must give a verified
    # controller at the first backoff level, not far above it
    P = lmi_plants.dc_motor()
    g_plain, status = plain_gamma_plant(P)
    res = _lmi(P)
    assert res.verification.passed
    assert status == "optimal" and res.gamma_opt <= g_plain * (1 + 1e-6)
    assert res.gamma_upper <= res.gamma_opt * (1 + 2 * lmihinf.DEFAULT_SETTINGS.lmi_backoff)
    np.testing.assert_allclose(lmihinf.hinfnorm(P.lft(res.K))[0], res.gamma_upper, rtol=1e-8)


@pytest.mark.parametrize("kind", ["S/KS", "S/KS/T"])
def test_sampled_mixed_sensitivity_same_optimum_in_two_realizations(kind):
    res = [_lmi(lmi_plants.sampled_mixed_sensitivity(kind, realization=r)) for r in ("augw", "similar")]
    np.testing.assert_allclose(res[0].gamma_opt, res[1].gamma_opt, rtol=1e-6)
    # both controllers verified, at the backed-off optimum (not at a level far above it)
    for r in res:
        assert r.verification.passed
        assert r.gamma_upper <= r.gamma_opt * (1 + 2 * lmihinf.DEFAULT_SETTINGS.lmi_backoff)


def test_singular_sb10fd_square_partition_gamma_one():
    P = lmi_plants.sb10fd_square()
    res = _lmi(P, gamma=1.0)
    assert res.verification.passed and res.gamma < 1.0
    np.testing.assert_allclose(lmihinf.hinfnorm(P.lft(res.K))[0], res.gamma, rtol=1e-8)


# --- the explicit controller formulas ----------------------------------------------------
@pytest.mark.parametrize("rank_h", [3, 1, 0])
def test_quadratic_gain_makes_the_inequality_strict(rank_h):
    from lmihinf.lmi._explicit import quadratic_gain

    rng = np.random.default_rng(11 + rank_h)
    n, m = 5, 3
    J = rng.standard_normal((m, n))
    F = rng.standard_normal((rank_h, m))
    H = F.T @ F
    # Q0 negative on the null space of J's high-gain part: a solvable instance
    Z0 = rng.standard_normal((m, n))
    W = rng.standard_normal((n, n))
    Q0 = -(W @ W.T + 0.1 * np.eye(n)) - (Z0.T @ J + J.T @ Z0) - Z0.T @ H @ Z0
    Z = quadratic_gain(Q0, J, H)
    assert Z is not None
    Q = Q0 + Z.T @ J + J.T @ Z + Z.T @ H @ Z
    assert np.linalg.eigvalsh(0.5 * (Q + Q.T))[-1] < 0


def test_quadratic_gain_reports_an_unsolvable_instance():
    from lmihinf.lmi._explicit import quadratic_gain

    # J = 0, H = 0: Q0 + He(Z^T J) = Q0 for every Z, and Q0 is not negative
    assert quadratic_gain(np.diag([-1.0, 1.0]), np.zeros((1, 2)), np.zeros((1, 1))) is None


@pytest.mark.parametrize("name", ["sb10fd", "tf1", "random6"])
def test_explicit_variables_satisfy_the_change_of_variables_lmi(name):
    from lmihinf.lmi._change_of_variables import cov_lmis
    from lmihinf.lmi._elimination import solve_center
    from lmihinf.lmi._explicit import explicit_variables

    P = dict(sb10fd=examples.sb10fd_example, tf1=lambda: lmi_plants.compleib("TF1"),
             random6=PLANTS["random6"])[name]()
    b = P.blocks
    g_plain, _ = plain_gamma_plant(P)
    gamma = 1.05 * g_plain
    R, S, margins, _ = solve_center(b, 0.0, gamma, 0.05 * gamma, lmihinf.DEFAULT_SETTINGS)
    assert min(margins.values()) > 0
    main, coupling = cov_lmis(b, 0.0, gamma, S, R, *explicit_variables(b, R, S, gamma), np.block, np.eye,
                              np.zeros)
    assert np.linalg.eigvalsh(0.5 * (main + main.T))[-1] < 0
    assert np.linalg.eigvalsh(coupling)[0] > 0


def test_singular_tf1_gets_a_verified_controller_from_the_explicit_formulas():
    # COMPleib TF1 (D12 rank deficient): every change-of-variables attempt used to fail
    P = lmi_plants.compleib("TF1")
    g_plain, status = plain_gamma_plant(P)
    res = _lmi(P)
    assert res.verification.passed and res.stats["controller_source"] == "explicit"
    assert status == "optimal" and res.gamma_opt <= g_plain * (1 + 1e-6)
    np.testing.assert_allclose(lmihinf.hinfnorm(P.lft(res.K))[0], res.gamma_upper, rtol=1e-8)


def test_controller_from_the_scaled_optimal_certificates_needs_no_sdp():
    # sb10fd (regular, continuous): (c R, c S) with c = gamma_design / gamma_sdp is strictly
    # feasible at the design level, so the explicit controller needs no controller SDP
    res = _lmi(examples.sb10fd_example())
    ctrl = [s for s in res.stats["solves"] if s["phase"] == "controller"]
    assert len(ctrl) == 1 and ctrl[0]["center"] is False and ctrl[0]["iterations"] == 0
    assert ctrl[0]["margin"] > 0
    assert res.stats["controller_source"] == "explicit" and res.verification.passed
    assert res.gamma <= res.gamma_design
    # and the optimum is that of the Riccati method (a regular plant)
    ref = lmihinf.hinfsyn(examples.sb10fd_example(), method="riccati").gamma_opt
    np.testing.assert_allclose(res.gamma_opt, ref, rtol=1e-6)
