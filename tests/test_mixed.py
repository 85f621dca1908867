"""mixed_syn: single objectives against Riccati optima, the mixed trade-off, pole regions.

References (independent of the code under test):
* H-infinity: the Riccati gamma-iteration (lmihinf.hinfsyn(method="riccati"), itself
  checked against published values in tests/test_riccati.py);
* H2: the two-Riccati H2-optimal controller written out below with scipy's ARE solvers
  (Zhou, Doyle and Glover 1996, Thm 14.7), whose cost on SGC97 Ex. 7's H2 channel is the
  7.748350599 python-control's h2syn (SLICOT SB10HD) gives;
* regions: the closed-loop eigenvalues against each set's plain definition (|s - c| < r,
  damping ratio, ...), not the region's characteristic function.

Tolerance logic: the SDP's optimum ``bound_opt`` is an infimum estimate (the LMI is
degenerate there); it must agree with the Riccati optimum to 1e-6 relative. The
controller is built at a backed-off level ``bound`` (>= the optimum), and its verified
norm ``value`` must lie in [optimum (1 - 1e-9), bound (1 + verify_rtol)]: no controller
can beat the true optimum.
"""

import numpy as np
import pytest
import scipy.linalg as sla

import lmihinf
from lmihinf import DimensionError, InfeasibleError, examples
from lmihinf import regions as R
from lmihinf.lmi._mixed import mixed_syn

pytestmark = pytest.mark.filterwarnings("ignore::lmihinf.NumericalWarning")

HINF, H2 = ([0, 1], None), ([2, 3, 4], None)


def h2_optimum(P):
    """Optimal H2 cost by two AREs (D11 = 0, D22 = 0, D12'D12 > 0, D21 D21' > 0)."""
    A, B1, B2, C1, C2, _, D12, D21, _ = P
    R1, R2 = D12.T @ D12, D21 @ D21.T
    X = sla.solve_continuous_are(A, B2, C1.T @ C1, R1, s=C1.T @ D12)
    Y = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, R2, s=B1 @ D21.T)
    F = -np.linalg.solve(R1, B2.T @ X + D12.T @ C1)
    # nu^2 = trace(B1' X B1) + trace(R1 F Y F')
    return float(np.sqrt(np.trace(B1.T @ X @ B1) + np.trace(R1 @ F @ Y @ F.T)))


def h2_channel(P):
    return P.replace(C1=P.C1[2:], D12=P.D12[2:], D11=P.D11[2:], z_names=None)


def test_h2_reference_reproduces_the_published_value():
    nu = h2_optimum(h2_channel(examples.scherer_gahinet_chilali_ex7_mixed()))
    np.testing.assert_allclose(nu, 7.748350599, rtol=1e-9)


def test_hinf_only_matches_riccati_sgc97_ex7():
    P = examples.scherer_gahinet_chilali_ex7()
    ref = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    r = mixed_syn(P)
    h = r.objectives["hinf"]
    np.testing.assert_allclose(h["bound_opt"], ref, rtol=1e-6)
    assert ref * (1 - 1e-9) <= h["value"] <= h["bound"] * (1 + 1e-7)
    assert r.passed and r.K.nstates == P.nx
    # the same through hinfsyn's region option (route) with the stability region only
    hr = lmihinf.hinfsyn(P, method="lmi", region=R.HalfPlane(0.0))
    assert isinstance(hr, lmihinf.HinfResult) and hr.verification.passed
    np.testing.assert_allclose(hr.gamma_opt, ref, rtol=1e-6)


# The H-infinity objective alone goes to the single-objective engine (its change of
# variables had left the optimum 9.9e-6, 1.2e-4 and 1.9e-2 above the Riccati optimum on
# these three); with a region or an H2 channel the mixed LMIs are solved.
@pytest.mark.parametrize("name", ["sb10fd", "sb10dd", "sp211"])
def test_hinf_only_matches_riccati_regular_examples(name):
    P = examples.EXAMPLES[name].plant()
    ref = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    h = mixed_syn(P).objectives["hinf"]
    np.testing.assert_allclose(h["bound_opt"], ref, rtol=1e-6)
    assert ref * (1 - 1e-9) <= h["value"] <= h["bound"] * (1 + 1e-7)


def test_hinf_only_cap_is_met_or_infeasible():
    P = examples.EXAMPLES["sb10fd"].plant()
    ref = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    # a cap between the optimum and the default design level: the controller is built at it
    cap = ref * (1 + 0.2 * lmihinf.DEFAULT_SETTINGS.lmi_backoff)
    r = mixed_syn(P, hinf_max=cap)
    h = r.objectives["hinf"]
    assert h["bound"] == cap and h["ok"] and h["value"] <= cap
    np.testing.assert_allclose(lmihinf.hinfnorm(P.lft(r.K))[0], h["value"], rtol=1e-9)
    with pytest.raises(lmihinf.InfeasibleError, match="hinf_max"):
        mixed_syn(P, hinf_max=0.999 * ref)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["sb10fd", "sb10dd", "sp211"])
def test_hinf_only_bracket_on_regular_examples(name):
    """Whatever the SDP's accuracy: the verified norm is above the true optimum and within
    the certified bound, and the SDP's optimum (an infimum over the same controllers) is
    not above the verified norm."""
    P = examples.EXAMPLES[name].plant()
    ref = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    h = mixed_syn(P).objectives["hinf"]
    assert ref * (1 - 1e-9) <= h["value"] <= h["bound"] * (1 + 1e-7)
    assert h["bound_opt"] <= h["value"] * (1 + 1e-6)


def test_h2_only_matches_two_riccati_optimum():
    P = examples.scherer_gahinet_chilali_ex7_mixed()
    ref = h2_optimum(h2_channel(P))
    r = mixed_syn(P, h2=H2)
    h = r.objectives["h2"]
    np.testing.assert_allclose(h["bound_opt"], ref, rtol=1e-6)
    assert ref * (1 - 1e-9) <= h["value"] <= h["bound"] * (1 + 1e-7)
    # continuous H2 needs D_cl = 0: here D12 has full column rank, so D_K = 0 exactly
    np.testing.assert_array_equal(r.K.D, 0.0)
    np.testing.assert_allclose(lmihinf.h2norm(h2_channel(P).lft(r.K)), h["value"], rtol=1e-12)


def _rescaled(P, k):
    """P with its states scaled by diag(1, 2^(k/2), 2^k): exact, the same transfer functions."""
    s = 2.0 ** np.round(np.array([0, k / 2, k]))
    return P.replace(A=P.A * s[None, :] / s[:, None], B1=P.B1 / s[:, None], B2=P.B2 / s[:, None],
                     C1=P.C1 * s[None, :], C2=P.C2 * s[None, :])


@pytest.mark.parametrize("k", [8, 20, 40])
def test_mixed_design_does_not_depend_on_exact_state_scalings(k):
    # the independent review of 2026-12-18: from k = 20 (h2) and 30 (mixed) the designs
    # raised SolverError; xGEBAL balanced the rescaled data into different data, now the
    # canonical balancing (lmihinf._balance.io_scaling) gives the same scaled problem
    P = examples.scherer_gahinet_chilali_ex7_mixed()
    for kw in (dict(h2=H2), dict(hinf=HINF, h2=H2)):
        ref = mixed_syn(P, **kw).objectives
        got = mixed_syn(_rescaled(P, k), **kw).objectives
        for c in ("hinf", "h2"):
            if c in kw:
                np.testing.assert_allclose(got[c]["value"], ref[c]["value"], rtol=1e-9, atol=0)
                np.testing.assert_allclose(got[c]["bound_opt"], ref[c]["bound_opt"], rtol=1e-9, atol=0)


@pytest.mark.slow
def test_mixed_tradeoff_monotone_and_bracketed():
    P = examples.scherer_gahinet_chilali_ex7_mixed()
    g_opt = lmihinf.hinfsyn(P.replace(C1=P.C1[:2], D12=P.D12[:2], D11=P.D11[:2], z_names=None),
                            method="riccati").gamma_opt
    nu_opt = h2_optimum(h2_channel(P))
    rows = []
    for a in (10.0, 1.0, 0.01):
        r = mixed_syn(P, hinf=HINF, h2=H2, objective=(a, 1.0))
        h, q = r.objectives["hinf"], r.objectives["h2"]
        assert r.passed
        assert h["value"] <= h["bound"] * (1 + 1e-7) and q["value"] <= q["bound"] * (1 + 1e-7)
        assert h["value"] >= g_opt * (1 - 1e-9) and q["value"] >= nu_opt * (1 - 1e-9)
        rows.append((h["bound_opt"], q["bound_opt"]))
    g, nu = np.array(rows).T
    # less weight on gamma: gamma grows, nu falls (weighted-sum optima of a convex problem)
    assert np.all(np.diff(g) > 0) and np.all(np.diff(nu) < 0)
    assert np.all(g >= g_opt * (1 - 1e-6)) and np.all(nu >= nu_opt * (1 - 1e-6))


@pytest.mark.slow
def test_bounds_are_respected():
    P = examples.scherer_gahinet_chilali_ex7_mixed()
    r = mixed_syn(P, hinf=HINF, h2=H2, objective=(0.0, 1.0), hinf_max=15.0)
    assert r.passed and r.objectives["hinf"]["value"] <= 15.0


def _poles(r):
    return np.linalg.eigvals(np.asarray(r.closed_loop.A, float))


CONTINUOUS = [
    (R.HalfPlane(1.0) & R.Sector(0.5), lambda p: np.all(p.real < -1.0) and np.all(-p.real / np.abs(p) > 0.5)),
    (R.Disk(-3.0, 2.5) & R.Strip(1.0), lambda p: np.all(np.abs(p + 3.0) < 2.5) and np.all(np.abs(p.imag) < 1.0)),
    (R.Ellipse(-2.0, 1.5, 0.5), lambda p: np.all(((p.real + 2.0) / 1.5) ** 2 + (p.imag / 0.5) ** 2 < 1.0)),
    (([[4.0]], [[1.0]]), lambda p: np.all(p.real < -2.0)),   # raw (L, M): Re s < -2
]
DISCRETE = [
    (R.Disk(0.0, 0.6), lambda p: np.all(np.abs(p) < 0.6)),
    (R.MappedSector(0.3), lambda p: np.all(-np.log(p).real / np.abs(np.log(p)) >= 0.3)),
    (R.Disk(0.3, 0.5) & R.Ellipse(0.3, 0.5, 0.3), lambda p: np.all(np.abs(p - 0.3) < 0.5)
     and np.all(((p.real - 0.3) / 0.5) ** 2 + (p.imag / 0.3) ** 2 < 1.0)),
]


# CI runs the cheaper cases; the others (10-45 s each on the shared machine) are slow
@pytest.mark.parametrize("k", [pytest.param(0, marks=pytest.mark.slow), 1, 2, 3])
def test_regions_continuous_random_plant(k):
    region, inside = CONTINUOUS[k]
    P = examples.random_plant(3, 2, 1, 2, 1, rng=10 + k)
    r = mixed_syn(P, region=region)
    p = _poles(r)
    assert inside(p), p
    assert r.objectives["region"]["ok"] and r.passed


@pytest.mark.parametrize("k", [0, pytest.param(1, marks=pytest.mark.slow), pytest.param(2, marks=pytest.mark.slow)])
def test_regions_discrete_random_plant(k):
    region, inside = DISCRETE[k]
    P = examples.random_plant(3, 2, 1, 2, 1, rng=20 + k, dt=0.1)
    r = mixed_syn(P, hinf=(None, None), region=region)
    p = _poles(r)
    assert inside(p), p
    assert r.objectives["region"]["ok"] and r.passed


def _paper_plant():
    from lmihinf.job import DEFAULT_WEIGHTS, _robot
    from lmihinf.models import paper_plant

    return paper_plant(_robot(2), weights=DEFAULT_WEIGHTS)


def test_region_design_on_the_paper_plant_is_one_sdp_and_verified():
    """benchmarks/mixed.py's design: the controller of one SDP, every objective checked
    here by the closed loop's own norm and eigenvalues against the plain set definitions
    (damping >= 0.1, |p| < 2000), the level bracketed by the Riccati optimum."""
    P = _paper_plant()
    ref = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    r = mixed_syn(P, hinf=(None, None), region=R.Sector(0.1) & R.Disk(0.0, 2e3))
    sdps = [s["phase"] for s in r.stats["solves"] if s.get("iterations") is not None]
    assert sdps == ["strict"], r.stats["solves"]
    h = r.objectives["hinf"]
    np.testing.assert_allclose(h["bound_opt"], ref, rtol=1e-6)
    gamma = lmihinf.hinfnorm(P.lft(r.K))[0]
    np.testing.assert_allclose(gamma, h["value"], rtol=1e-9)
    assert ref * (1 - 1e-9) <= gamma <= h["bound"] * (1 + 1e-7)
    # the quality of the design before the one-SDP path: 17.5951 (benchmarks/results/mixed.json at 22a487d)
    assert gamma <= 17.5951 * (1 + 1e-4)
    p = _poles(r)
    assert np.all(-p.real / np.abs(p) >= 0.1) and np.all(np.abs(p) < 2e3), p
    assert r.passed and not r.stats["notes"]


def test_riccati_certificates_are_those_of_the_elimination_sdp():
    """R = gamma X_inf^-1, S = gamma Y_inf^-1 (the normalization of the region design),
    against the elimination SDP's certificates at the optimum (an independent solve)."""
    from lmihinf import riccati
    from lmihinf.lmi._gamma_opt import gamma_optimal
    from lmihinf.lmi._prepare import prepare

    P = _paper_plant()
    settings = lmihinf.DEFAULT_SETTINGS
    gopt = gamma_optimal(prepare(P, settings), settings, dict(solves=[]))
    gamma, X, Y = riccati.optimum_certificates(P, settings)
    # the gamma-iteration's bracket is closed to riccati_gamma_atol; gamma_opt is the dual bound here
    np.testing.assert_allclose(gamma, gopt.gamma_opt, rtol=1e-5)
    for M, ref in ((gamma * np.linalg.inv(X), gopt.R), (gamma * np.linalg.inv(Y), gopt.S)):
        assert np.linalg.norm(M - ref) <= 1e-2 * np.linalg.norm(ref)
    with pytest.raises(DimensionError, match="continuous"):
        riccati.optimum_certificates(P.sample(0.01), settings)


def test_region_design_falls_back_when_the_strict_sdp_has_no_point(monkeypatch):
    """A strict margin no point has (every LMI 10 inside a normalization of trace 1e3 n):
    the controller comes from the optimum and most-interior-point SDPs, still verified;
    the one-SDP design is as good (its verified norm) and certifies about as much (its
    bound; lmi/_tuning.py, STRICT_MARGIN)."""
    import lmihinf.lmi._mixed as mixed

    region, inside = CONTINUOUS[1]
    P = examples.random_plant(3, 2, 1, 2, 1, rng=11)
    one = mixed_syn(P, hinf=(None, None), region=region)
    monkeypatch.setattr(mixed, "STRICT_MARGIN", 10.0)
    r = mixed_syn(P, hinf=(None, None), region=region)
    phases = [s["phase"] for s in r.stats["solves"]]
    assert "strict" in phases and "optimum" in phases and "margin" in phases
    assert any(n.startswith("the strict SDP ended") for n in r.stats["notes"]), r.stats["notes"]
    assert [s["phase"] for s in one.stats["solves"]][-1] == "strict"
    for res in (one, r):
        h = res.objectives["hinf"]
        assert inside(_poles(res)) and res.passed
        assert lmihinf.hinfnorm(P.lft(res.K))[0] <= h["bound"] * (1 + 1e-7)
    a, b = one.objectives["hinf"], r.objectives["hinf"]
    assert a["value"] <= b["value"] * (1 + 5e-4) and a["bound"] <= b["bound"] * 1.03


def test_region_design_restarts_from_the_engine_certificates(monkeypatch):
    """When the strict SDP from the Riccati start gives no point, the strict SDP is solved
    again from the engine's SDP certificates (the modal damping plant needs it) before
    the two-SDP path: one more 'strict' solve, a verified design, the switch in the stats."""
    import lmihinf.lmi._mixed as mixed

    region, inside = CONTINUOUS[1]
    P = examples.random_plant(3, 2, 1, 2, 1, rng=11)
    real = mixed._strict_design
    calls = []

    def first_fails(P_, spec, sc, weights, gamma_opt, *rest):
        calls.append(len(calls))
        if len(calls) == 1:
            return None, "the strict SDP ended 'solver_error' without a point"
        return real(P_, spec, sc, weights, gamma_opt, *rest)

    monkeypatch.setattr(mixed, "_strict_design", first_fails)
    r = mixed_syn(P, hinf=(None, None), region=region)
    assert len(calls) == 2 and r.stats["start"] == "engine"
    assert r.stats["start_fallback"].startswith("the strict SDP ended")
    assert "gamma_opt" in [s["phase"] for s in r.stats["solves"]]   # the engine's SDP ran
    assert inside(_poles(r)) and r.passed
    assert lmihinf.hinfnorm(P.lft(r.K))[0] <= r.objectives["hinf"]["bound"] * (1 + 1e-7)


@pytest.mark.parametrize("dt, h2", [(0.0, None), (0.1, None), (0.0, ([1], None))])
def test_affine_lmis_reproduce_the_lmis_at_a_random_point(dt, h2):
    """The LMIs as affine maps of one vector (evaluated on unit vectors, stacked) equal
    the LMIs evaluated directly at a random point of the unknowns."""
    import lmihinf.lmi._mixed as mixed
    from lmihinf.lmi._channel import channel_blocks

    P = examples.random_plant(3, 2, 2, 2, 1, rng=50, dt=dt)
    P = P.replace(D11=np.zeros_like(P.D11)) if h2 else P
    rng = np.random.default_rng(51)
    settings = lmihinf.DEFAULT_SETTINGS
    spec = mixed._check(P, (None, None), h2, (1.0, 1.0), None, None, R.Disk(0.0, 0.9) if dt else R.Sector(0.3),
                        None, settings)
    bs, n = P.blocks, P.nx
    blocks = spec["region"].blocks
    weights = tuple(np.eye(n) + 0.1 * rng.standard_normal((n, n)) for _ in range(2))
    Dh, _ = mixed._feedthrough(bs, spec, dt, settings.rank_rtol)
    v = mixed._variables(n, Dh, weights)
    channels = {k: None if spec[k] is None else channel_blocks(bs, *spec[k], settings.rank_rtol)
                for k in ("hinf", "h2")}
    if channels["h2"] is not None:
        v["q"] = mixed.cp.Variable((1, 1), symmetric=True)
    Tc = sla.block_diag(*[np.linalg.inv(L) for L in weights])
    exprs = mixed._affine_lmis(bs, dt, channels, blocks, v, weights, Tc)
    for var in {id(x): x for e, _ in exprs for x in e.variables()}.values():
        val = rng.standard_normal(var.shape)
        var.value = 0.5 * (val + val.T) if var.is_symmetric() else val
    num = {k: (None if v[k] is None else float(v[k].value) if k == "g" else np.asarray(v[k].value))
           for k in mixed._UNKNOWNS}
    num.update(mixed._denormalized(num, weights))
    direct = mixed._lmis(bs, dt, channels, blocks, num)
    assert len(direct) == len(exprs) >= 3
    for (E, s, layout), (expr, s2) in zip(direct, exprs):
        E = mixed._congruence(E, layout, Tc)
        assert s == s2
        np.testing.assert_allclose(expr.value, 0.5 * (E + E.T), rtol=1e-10, atol=1e-10 * np.abs(E).max())


def test_infeasible_region_names_the_region():
    # a stable mode at s = -1 that no controller moves (uncontrollable and unobservable)
    P0 = examples.random_plant(2, 1, 1, 1, 1, rng=3)
    A = sla.block_diag(P0.A, [[-1.0]])
    P = P0.replace(A=A, B1=np.vstack([P0.B1, [[0.0]]]), B2=np.vstack([P0.B2, [[0.0]]]),
                   C1=np.hstack([P0.C1, [[0.0]]]), C2=np.hstack([P0.C2, [[0.0]]]))
    with pytest.raises(InfeasibleError, match="HalfPlane"):
        mixed_syn(P, region=R.HalfPlane(2.0))


def test_h2_infinite_is_refused():
    P = examples.random_plant(2, 1, 1, 1, 1, rng=4)
    P = P.replace(D11=[[1.0]], D12=[[0.0]])
    with pytest.raises(InfeasibleError, match="H2 norm cannot be finite"):
        mixed_syn(P, h2=(None, None))


@pytest.mark.parametrize("kw", [dict(hinf=([7], None)), dict(hinf=(["nope"], None)), dict(objective=(1.0,)),
                                dict(h2_max=1.0), dict(hinf=(None, None), objective=(0.0, 1.0)),
                                dict(region="disk"), dict(dk_max=-1.0)])
def test_bad_arguments_name_themselves(kw):
    P = examples.scherer_gahinet_chilali_ex7_mixed()
    with pytest.raises(DimensionError):
        mixed_syn(P, **kw)


# ------------------------------------------------------------------ state feedback with regions
def test_state_feedback_region_places_poles():
    P = examples.random_plant(4, 2, 2, 3, 1, rng=30)
    free = lmihinf.hinfsyn_state_feedback(P)
    res = lmihinf.hinfsyn_state_feedback(P, region=R.Sector(0.6) & R.HalfPlane(0.5))
    p = np.linalg.eigvals(np.asarray(res.closed_loop.A, float))
    assert np.all(-p.real / np.abs(p) > 0.6) and np.all(p.real < -0.5)
    assert res.verification.passed and res.stats["region"]["ok"]
    # the constrained optimum cannot beat the unconstrained one
    assert res.gamma_opt >= free.gamma_opt * (1 - 1e-6)


def test_multi_model_state_feedback_one_gain_for_all():
    rng = np.random.default_rng(32)
    P0 = examples.random_plant(3, 2, 1, 2, 1, rng=rng, n_unstable=1)
    plants = [P0.replace(A=P0.A + 0.1 * rng.standard_normal(P0.A.shape)) for _ in range(3)]
    region = R.HalfPlane(0.2) & R.Sector(0.3)
    res = lmihinf.msfsyn(plants, region=region)
    for P, g in zip(plants, res.gammas):
        Psf = P.replace(C2=np.eye(3), D21=np.zeros((3, 2)), D22=np.zeros((3, 1)))
        p = np.linalg.eigvals(np.asarray(Psf.lft(res.K).A, float))
        assert np.all(p.real < -0.2) and np.all(-p.real / np.abs(p) > 0.3)
        np.testing.assert_allclose(lmihinf.hinfnorm(Psf.lft(res.K))[0], g, rtol=1e-8)
        assert g <= res.gamma_design * (1 + 1e-7)
    # a common gain is no better than each model's own optimum (a lower bound)
    own = max(lmihinf.hinfsyn_state_feedback(P).gamma_opt for P in plants)
    assert res.gamma_opt >= own * (1 - 1e-6)


def test_multi_model_rejects_mismatched_plants():
    P = examples.random_plant(3, 2, 1, 2, 1, rng=32)
    Q = examples.random_plant(2, 2, 1, 2, 1, rng=33)
    with pytest.raises(DimensionError, match=r"plants\[1\]"):
        lmihinf.msfsyn([P, Q])


# ------------------------------------------------------------------ the manipulator
def test_modal_design_plant_closed_loop_is_the_robot_loop():
    """Its closed loop with any K has the poles of the independently built robot loop."""
    import control

    from lmihinf.job import _robot, robot_loop_matrix
    from lmihinf.study.damping import modal_design_plant

    robot = _robot(2)
    Pm = modal_design_plant(robot)
    rng = np.random.default_rng(40)
    K = control.ss(-3.0 * np.eye(4), rng.standard_normal((4, 3)), rng.standard_normal((3, 4)),
                   rng.standard_normal((3, 3)))
    a = np.sort_complex(np.linalg.eigvals(np.asarray(Pm.lft(K).A, float)))
    b = np.sort_complex(np.linalg.eigvals(robot_loop_matrix(robot, K)))
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.max(np.abs(b)))


@pytest.mark.slow
def test_manipulator_min_damping_verified_on_design_model():
    from lmihinf.job import _robot, robot_loop_matrix
    from lmihinf.study.damping import damped_design

    d = damped_design(min_damping=0.1, max_pole_speed=2e3, sim_modes=None)
    zeta = d["min_damping_used"]
    # 0.1 is feasible (designed and verified at gamma 272 by the two-SDP path before the
    # one-SDP design; the Riccati start alone had lost it: benchmarks/results/damping.json)
    assert d["requested_feasible"] and zeta == 0.1
    p = np.linalg.eigvals(robot_loop_matrix(_robot(2), d["damped"].K))
    assert np.all(-p.real / np.abs(p) >= zeta) and np.all(np.abs(p) < 2e3)
    assert d["damped"].passed


def test_h2_discrete_below_a_two_dare_controller():
    """Discrete H2: the LMI optimum is at most the cost of the predictor-form LQG
    controller from two DAREs (a stabilizing controller: an upper bound of the optimum),
    and the verified controller is within its own bound."""
    P = h2_channel(examples.scherer_gahinet_chilali_ex7_mixed()).sample(0.1)
    A, B1, B2, C1, C2, _, D12, D21, _ = P
    X = sla.solve_discrete_are(A, B2, C1.T @ C1, D12.T @ D12, s=C1.T @ D12)
    Y = sla.solve_discrete_are(A.T, C2.T, B1 @ B1.T, D21 @ D21.T, s=B1 @ D21.T)
    F = -np.linalg.solve(D12.T @ D12 + B2.T @ X @ B2, B2.T @ X @ A + D12.T @ C1)
    L = -(A @ Y @ C2.T + B1 @ D21.T) @ np.linalg.inv(D21 @ D21.T + C2 @ Y @ C2.T)
    nu_lqg = lmihinf.h2norm(P.lft((A + B2 @ F + L @ C2, -L, F, np.zeros((1, 1)))))
    assert np.isfinite(nu_lqg)
    h = mixed_syn(P, h2=(None, None)).objectives["h2"]
    assert h["bound_opt"] <= nu_lqg * (1 + 1e-6)
    assert h["value"] <= h["bound"] * (1 + 1e-7) and h["value"] >= h["bound_opt"] * (1 - 1e-6)


def test_discrete_state_feedback_in_a_disk_accepts_an_inaccurate_interior_point():
    # the margin SDP of this plant ends 'optimal_inaccurate' (review, 2026-12-18): a point
    # with Y > 0 is an interior point all the same, and the gain is verified on its own
    P = examples.random_plant(4, 2, 1, 2, 1, rng=5, dt=0.1)
    reg = R.Disk(0.1, 0.5)
    r = lmihinf.hinfsyn_state_feedback(P, region=reg)
    F = np.asarray(r.K.D)
    lam = np.linalg.eigvals(P.A + P.B2 @ F)
    assert np.all(np.abs(lam - 0.1) < 0.5)
    cl = (P.A + P.B2 @ F, P.B1, P.C1 + P.D12 @ F, P.D11, 0.1)
    np.testing.assert_allclose(lmihinf.hinfnorm(cl)[0], r.gamma, rtol=1e-9, atol=0)
    assert r.gamma <= r.gamma_design * (1 + 1e-9)


def _fixed_mode_plant():
    # the mode at -0.1 is uncontrollable from u: no controller moves it into Re s < -1
    A = np.diag([-0.1, 1.0])
    return lmihinf.GeneralizedPlant(A, np.array([[1.0], [1.0]]), np.array([[0.0], [1.0]]),
                                    np.array([[1.0, 1.0], [0.0, 0.0]]), np.array([[1.0, 1.0]]), None,
                                    np.array([[0.0], [1.0]]), np.array([[1.0]]), None)


@pytest.mark.parametrize("kw", [dict(), dict(h2=(None, None))])
def test_fixed_mode_outside_the_region_is_infeasible_not_a_solver_error(kw):
    # Clarabel ended 'solver_error' on these (review, 2026-12-18); the PBH test proves them
    with pytest.raises(InfeasibleError, match=r"-0\.1.*uncontrollable from u.*outside region"):
        mixed_syn(_fixed_mode_plant(), region=R.HalfPlane(1.0), **kw)


def test_hinf_cap_below_the_optimum_with_an_h2_channel_is_infeasible():
    P = examples.scherer_gahinet_chilali_ex7_mixed()
    with pytest.raises(InfeasibleError, match="hinf_max=5"):
        mixed_syn(P, hinf=HINF, h2=H2, hinf_max=5.0)
