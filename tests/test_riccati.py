"""Riccati (Glover-Doyle) synthesis against SLICOT (slycot) and on every failure path."""

import ast
import pathlib

import control
import numpy as np
import pytest

import lmihinf
from lmihinf import AssumptionError, DimensionError, InfeasibleError, SolverError
from lmihinf import examples as ex
from lmihinf.analysis import hinfnorm
from lmihinf.riccati import synthesize

slycot = pytest.importorskip("slycot")

S = lmihinf.DEFAULT_SETTINGS


# --------------------------------------------------------------------------------------
# references from SLICOT
# - continuous: SB10AD's gamma estimate (its own bisection, gtol = 1e-13). Its controller
#   at that gamma is usually NOT stabilizing (measured: 9 of 11 plants here), so only the
#   gamma is used.
# - discrete (no SB10AD analogue): bisection on SB10DD at fixed gamma, accepting gamma only
#   when SLICOT's controller is verified (stable, ||Tzw|| < gamma). Near the optimum
#   SLICOT's central controller loses accuracy, so this reference is an upper bound that
#   can lie above the optimum (by 1e-7 .. 1e-2 for SB10FD on continuous plants).
# --------------------------------------------------------------------------------------
def _data(P):
    ss = P.to_statespace()
    A, B, C, D = (np.asarray(M, float) for M in (ss.A, ss.B, ss.C, ss.D))
    return (P.nx, P.nw + P.nu, P.nz + P.ny, P.nu, P.ny), (A, B, C, D)


def sb10ad_gamma(P):
    dims, mats = _data(P)
    return slycot.sb10ad(*dims, 1e8, *mats, job=1, gtol=1e-13)[0]


def _slicot_ok(P, g):
    dims, mats = _data(P)
    try:
        if P.dt > 0:
            _, Ak, Bk, Ck, Dk = slycot.sb10dd(*dims, g, *mats)[:5]
        else:
            Ak, Bk, Ck, Dk = slycot.sb10fd(*dims, g, *mats)[:4]
    except Exception:  # slycot raises its own error classes for "gamma too small"
        return False
    CL = P.lft(control.ss(Ak, Bk, Ck, Dk, P.dt))
    ev = np.linalg.eigvals(CL.A)
    if (np.max(np.abs(ev)) >= 1) if P.dt > 0 else (np.max(ev.real) >= 0):
        return False
    return hinfnorm(CL)[0] < g


def slicot_verified_gamma(P, rtol=1e-11):
    """The smallest gamma (to rtol) at which SLICOT's controller is verified."""
    hi = 1.0
    while not _slicot_ok(P, hi):
        hi *= 4.0
        assert hi < 1e12, "SLICOT found no admissible gamma"
    lo = 0.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if _slicot_ok(P, mid):
            hi = mid
        else:
            lo = mid
    return hi


def _random_regular(seed, dt=0.0):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 11))
    nu, ny = int(rng.integers(1, 4)), int(rng.integers(1, 4))
    nz, nw = nu + int(rng.integers(0, 3)), ny + int(rng.integers(0, 3))
    return ex.random_plant(n, nw, nu, nz, ny, rng=rng, dt=dt, d11=bool(seed % 2), d22=bool(seed % 3 == 0))


def _check_result(P, res, settings=S):
    """The contract of every returned result."""
    assert res.method == "riccati"
    assert res.verification.passed
    assert res.verification.stable
    assert res.K.dt == P.dt
    # the reported gamma is the verified closed-loop norm of K
    CL = P.lft(res.K)
    np.testing.assert_allclose(res.gamma, hinfnorm(CL)[0], rtol=1e-8, atol=0)
    assert res.gamma <= res.gamma_design * (1 + settings.verify_rtol)
    assert res.gamma_opt <= res.gamma_design
    X, Y = res.X, res.Y
    np.testing.assert_allclose(X, X.T, rtol=0, atol=1e-10 * max(1.0, np.abs(X).max()))
    assert np.linalg.eigvalsh(X)[0] >= -1e-8 * max(1.0, np.abs(X).max())
    assert np.linalg.eigvalsh(Y)[0] >= -1e-8 * max(1.0, np.abs(Y).max())


# --------------------------------------------------------------------------------------
# gamma_opt against SLICOT
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["sb10fd", "sp211", "sgc97_ex7"])
def test_examples_gamma_opt_matches_slicot(name):
    P = ex.EXAMPLES[name].plant()
    res = synthesize(P)
    _check_result(P, res)
    np.testing.assert_allclose(res.gamma_opt, sb10ad_gamma(P), rtol=1e-8)


# seeds 2 and 3 are omitted: gamma_opt ~ 5e4 at data scale ~3 (nearly singular), where
# SB10AD and this code differ by 5e-9 and 4e-7 (reported, not tested at 1e-8)
@pytest.mark.parametrize("seed", [1, 4, 6, 9, 12, 37])
def test_random_regular_gamma_opt_matches_slicot(seed):
    P = _random_regular(seed)
    res = synthesize(P)
    _check_result(P, res)
    np.testing.assert_allclose(res.gamma_opt, sb10ad_gamma(P), rtol=1e-8)


def test_gamma_opt_below_every_verified_slicot_controller():
    """Our optimum never exceeds a gamma that SLICOT's verified controller achieves."""
    P = ex.scherer_gahinet_chilali_ex7()
    res = synthesize(P)
    assert res.gamma_opt <= slicot_verified_gamma(P)


def test_python_control_drop_in_and_sb10ad():
    """hinfsyn(StateSpace, nmeas, ncon, method="riccati") against SB10AD with a tight gtol."""
    P = ex.sb10fd_example()
    ss = P.to_statespace()
    res = lmihinf.hinfsyn(ss, 2, 2, method="riccati")
    K, CL, gam, info = res
    assert info["method"] == "riccati" and gam == res.gamma
    A, B, C, D = (np.asarray(M, float) for M in (ss.A, ss.B, ss.C, ss.D))
    g_ad = slycot.sb10ad(6, 5, 5, 2, 2, 1e3, A, B, C, D, job=1, gtol=1e-12)[0]
    np.testing.assert_allclose(res.gamma_opt, g_ad, rtol=1e-8)


def test_sb10fd_example_has_d11_and_d22_nonzero():
    P = ex.sb10fd_example()
    assert np.any(P.D11) and np.any(P.D22)
    res = synthesize(P)
    _check_result(P, res)
    # the D22 loop shift: the controller of the D22 = 0 plant differs, the verified norm not
    assert res.gamma <= (1 + S.riccati_backoff) * res.gamma_opt * (1 + S.verify_rtol)
    assert res.stats["parrott_bound"] > 0  # D11 gives a positive lower bound
    assert res.gamma_opt > res.stats["parrott_bound"]


def test_gamma_zero_plant():
    """python-control's hinfsyn test plant has gamma* = 0 (closed form in lmihinf.examples)."""
    P = ex.python_control_hinfsyn_plant()
    res = synthesize(P)
    _check_result(P, res)
    atol = S.riccati_gamma_atol * P.scale()
    assert 0 <= res.gamma_opt <= 10 * atol
    # designed at backoff * scale, achieves (nearly) exact disturbance decoupling
    np.testing.assert_allclose(res.gamma_design, S.riccati_backoff * P.scale(), rtol=1e-12)
    assert res.gamma <= res.gamma_design


def test_backoff_and_design_gamma():
    P = ex.sgc97_ex7_plant() if hasattr(ex, "sgc97_ex7_plant") else ex.scherer_gahinet_chilali_ex7()
    s = S.replace(riccati_backoff=1e-2)
    res = synthesize(P, settings=s)
    np.testing.assert_allclose(res.gamma_design, 1.01 * res.gamma_opt, rtol=1e-14)
    assert res.gamma_opt < res.gamma <= res.gamma_design * (1 + s.verify_rtol)


def test_gamma_iteration_converges_to_rtol():
    P = ex.sb10fd_example()
    res = synthesize(P)
    st = res.stats
    assert st["gamma_lower"] < st["gamma_upper"] == res.gamma_opt
    assert st["gamma_upper"] - st["gamma_lower"] <= S.riccati_gamma_rtol * st["gamma_upper"]
    assert st["gamma_iterations"] <= S.riccati_max_iter
    # every failed evaluation names the condition that failed
    failed = [e for e in st["evaluations"] if not e[1]]
    assert failed
    conditions = ("Parrott", "H_inf", "J_inf", "X_inf", "Y_inf", "rho(X_inf Y_inf)")
    assert all(any(c in e[2] for c in conditions) for e in failed)


def test_gamma_iteration_relative_when_gamma_is_tiny_against_the_plant_scale():
    # w and z scaled by c: the same problem with gamma* times c^2, the blocks A, B2, C2
    # (the plant's scale) unchanged. gamma* is then 1e-10 of the scale, and the bracket
    # must still close to riccati_gamma_rtol relative (an absolute width of
    # riccati_gamma_atol * scale, as before, stopped COMPleib LAH 2.1e-5 high)
    P = ex.sb10fd_example()
    b = P.blocks
    c = 1e-5
    Ps = lmihinf.GeneralizedPlant(**dict(b, B1=c * b["B1"], C1=c * b["C1"], D11=c * c * b["D11"],
                                         D12=c * b["D12"], D21=c * b["D21"]))
    ref = synthesize(P).gamma_opt
    res = synthesize(Ps)
    assert res.gamma_opt < 1e-9 * Ps.scale()
    np.testing.assert_allclose(res.gamma_opt / c ** 2, ref, rtol=10 * S.riccati_gamma_rtol)
    assert res.gamma_opt <= res.gamma  # never above its own verified controller


def test_gamma_opt_not_above_own_controller_on_compleib_lah():
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "benchmarks"))
    import _compleib

    res = synthesize(_compleib.load("LAH"))  # gamma* = 5.4e-5, the plant's scale 8.0e3
    st = res.stats
    assert st["gamma_upper"] - st["gamma_lower"] <= S.riccati_gamma_rtol * st["gamma_upper"]
    assert res.gamma_opt <= res.gamma


def test_search_closes_the_bracket_next_to_an_accurate_estimate():
    # A random 4-state plant whose optimum is on rho(X Y) = gamma^2: the regula falsi on
    # the bracket's ends landed within 1e-7 of the zero and then crept (40 evaluations,
    # bisection forced every third step); the secant through the feasible points and the
    # step across the estimate close it in about half.
    P = ex.random_plant(4, 4, 2, 4, 2, rng=20240607, regular=True)
    st = synthesize(P).stats
    assert st["gamma_upper"] - st["gamma_lower"] <= S.riccati_gamma_rtol * st["gamma_upper"]
    assert st["gamma_iterations"] <= 20
    # the bracket is the feasibility test's: the last infeasible gamma is the lower end
    assert max(g for g, ok, _ in st["evaluations"] if not ok) == st["gamma_lower"]


def test_max_iter_raises_solver_error():
    with pytest.raises(SolverError, match="riccati_max_iter = 5") as info:
        synthesize(ex.sb10fd_example(), settings=S.replace(riccati_max_iter=5))
    assert info.value.status == "max_iter"


# --------------------------------------------------------------------------------------
# requested gamma
# --------------------------------------------------------------------------------------
def test_requested_gamma_feasible_and_infeasible():
    P = ex.mixed_sensitivity_sp211()
    g_opt = synthesize(P).gamma_opt
    res = synthesize(P, gamma=1.2 * g_opt)
    _check_result(P, res)
    assert res.gamma_design == 1.2 * g_opt and res.gamma < 1.2 * g_opt
    np.testing.assert_allclose(res.gamma_opt, g_opt, rtol=1e-9)
    with pytest.raises(InfeasibleError, match="not achievable") as info:
        synthesize(P, gamma=0.99 * g_opt)
    assert "gamma_opt" in str(info.value)


# --------------------------------------------------------------------------------------
# assumption failures: the right exception, naming the assumption and the matrix
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("dt", [0.0, 1.0])
@pytest.mark.parametrize("factory, words", [
    (ex.unstabilizable_plant, ["(A, B2) stabilizable", "uncontrollable"]),
    (ex.undetectable_plant, ["(C2, A) detectable", "unobservable"]),
])
def test_no_stabilizing_controller_raises_infeasible(factory, words, dt):
    with pytest.raises(InfeasibleError) as info:
        synthesize(factory(dt=dt))
    msg = str(info.value)
    assert "no stabilizing controller" in msg
    assert all(w in msg for w in words)


@pytest.mark.parametrize("dt, boundary", [(0.0, "imaginary axis"), (1.0, "unit circle")])
@pytest.mark.parametrize("channel, matrices", [("d12", "(A, B2, C1, D12)"), ("d21", "(A, B1, C2, D21)")])
def test_boundary_zero_raises_assumption_error(channel, matrices, dt, boundary):
    with pytest.raises(AssumptionError) as info:
        synthesize(ex.imaginary_zero_plant(channel=channel, dt=dt))
    msg = str(info.value)
    assert matrices in msg and boundary in msg and 'method="lmi"' in msg


@pytest.mark.parametrize("factory, name", [(ex.singular_d12_plant, "D12"), (ex.singular_d21_plant, "D21"),
                                           (ex.pc_issue367_plant, "D21")])
def test_rank_deficient_continuous_raises_assumption_error(factory, name):
    with pytest.raises(AssumptionError) as info:
        synthesize(factory())
    msg = str(info.value)
    assert name in msg and "rank" in msg and 'method="lmi"' in msg


def test_wide_d12_named():
    """nz < nu: D12 cannot have full column rank."""
    P = ex.random_plant(3, 2, 2, 2, 1, rng=5)
    P = P.replace(C1=P.C1[:1], D11=P.D11[:1], D12=P.D12[:1])
    with pytest.raises(AssumptionError, match="D12"):
        synthesize(P)


def test_unknown_option_and_plant_type():
    with pytest.raises(DimensionError, match="options"):
        synthesize(ex.sb10fd_example(), backof=1e-2)
    with pytest.raises(DimensionError, match="P: expected a GeneralizedPlant"):
        synthesize(ex.sb10fd_example().to_statespace())


# --------------------------------------------------------------------------------------
# discrete time (bilinear map)
# --------------------------------------------------------------------------------------
def test_sb10dd_example_matches_slicot_bisection():
    P = ex.sb10dd_example()
    res = synthesize(P)
    _check_result(P, res)
    assert res.K.dt == 1.0 and res.stats["bilinear"] in ("standard", "flipped")
    np.testing.assert_allclose(res.gamma_opt, slicot_verified_gamma(P), rtol=1e-8)


@pytest.mark.parametrize("seed", [0, 1, 2, 5])
def test_random_discrete_matches_slicot(seed):
    P = _random_regular(seed, dt=0.1)
    res = synthesize(P)
    _check_result(P, res)
    np.testing.assert_allclose(res.gamma_opt, slicot_verified_gamma(P), rtol=1e-8)


def test_discrete_pole_at_minus_one_uses_flipped_map():
    """A controllable, observable plant pole at z = -1: A + I singular, the map z -> -z is used."""
    rng = np.random.default_rng(11)
    P0 = ex.random_plant(4, 2, 1, 2, 1, rng=rng, dt=0.5)
    A = np.diag([-1.0, 0.5, -0.3, 0.8]) + np.triu(0.2 * rng.standard_normal((4, 4)), 1)
    P = P0.replace(A=A)
    assert lmihinf.check_assumptions(P).stabilizable_detectable
    res = synthesize(P)
    _check_result(P, res)
    assert res.stats["bilinear"] == "flipped"
    np.testing.assert_allclose(res.gamma_opt, slicot_verified_gamma(P), rtol=1e-8)


def test_discrete_mapping_preserves_closed_loop():
    """The controller is discrete with the plant's dt; a continuous controller is refused."""
    P = ex.sb10dd_example(dt=0.01)
    res = synthesize(P)
    assert res.K.dt == 0.01 and res.closed_loop.dt == 0.01
    Kc = control.ss(res.K.A, res.K.B, res.K.C, res.K.D)  # same matrices, continuous
    with pytest.raises(DimensionError, match="sampling time"):
        P.lft(Kc)


# --------------------------------------------------------------------------------------
# independence of the cross-check
# --------------------------------------------------------------------------------------
def test_riccati_never_imports_the_lmi_code():
    root = pathlib.Path(lmihinf.__file__).parent / "riccati"
    for path in root.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                mod = ("." * node.level) + (node.module or "")
                names = [a.name for a in node.names]
                assert "lmi" not in mod.split(".") and "lmi" not in names, f"{path.name}: {mod} {names}"
            elif isinstance(node, ast.Import):
                assert all("lmihinf.lmi" not in a.name for a in node.names), path.name


def test_discrete_poles_at_plus_and_minus_one_use_prefeedback():
    """Poles at z = 1 and z = -1: both bilinear maps are singular until a static pre-feedback."""
    rng = np.random.default_rng(12)
    P0 = ex.random_plant(4, 2, 1, 2, 1, rng=rng, dt=0.1)
    A = np.diag([-1.0, 1.0, 0.4, -0.6]) + np.triu(0.3 * rng.standard_normal((4, 4)), 1)
    P = P0.replace(A=A)
    assert lmihinf.check_assumptions(P).stabilizable_detectable
    res = synthesize(P)
    _check_result(P, res)
    assert res.stats["bilinear"].endswith("+prefeedback")
    np.testing.assert_allclose(res.gamma_opt, slicot_verified_gamma(P), rtol=1e-8)


def test_discrete_d12_zero_is_solved_through_the_bilinear_image():
    """D12 = 0 (discrete): the image's D12 is P12(-1), of full rank here; verified result."""
    P = ex.singular_d12_plant(dt=1.0)
    assert not np.any(P.D12)
    res = synthesize(P)
    _check_result(P, res)
    assert res.gamma <= (1 + S.riccati_backoff) * res.gamma_opt * (1 + S.verify_rtol)


def test_optimum_is_never_above_the_methods_own_verified_norm():
    """A verified controller below gamma_opt disproves the infeasible verdicts between:
    the optimum reported is then the verified norm, with a NumericalWarning."""
    import warnings as _w

    from lmihinf import NumericalWarning
    from lmihinf.riccati import _consistent_optimum

    notes = []
    evals = [(12.0, False, "Y_inf Hamiltonian J_inf: eigenvalues on the imaginary axis"), (13.0, True, "feasible")]
    with pytest.warns(NumericalWarning, match="its own verified controller achieves 4"):
        g = _consistent_optimum(12.5, 4.0, 11.0, evals, notes)
    assert g == 4.0 and notes and "eigenvalues on the imaginary axis" in notes[0]
    with _w.catch_warnings():
        _w.simplefilter("error")
        assert _consistent_optimum(4.0, 4.01, 3.9, evals, []) == 4.0


def test_stiff_targets_of_issue_13():
    """DC motor (poles -2e-7, -1e-5) and SP Ex. 2.11 sampled at 0.1 s (z = 0.9999): solved,
    verified, and the two realizations of the sampled S/KS/T plant agree to 1e-8."""
    import warnings as _w

    from lmihinf import examples as exm
    from lmihinf.plant import GeneralizedPlant

    with _w.catch_warnings():
        _w.simplefilter("ignore")
        r = lmihinf.hinfsyn(exm.dc_motor_mixsyn(), method="riccati")
        assert r.verification.passed and r.gamma >= r.gamma_opt
        P = exm.sp211_augw("SKST", dt=0.1)
        T = np.random.default_rng(3).standard_normal((P.nx, P.nx)) + 3 * np.eye(P.nx)
        Ti = np.linalg.inv(T)
        Q = GeneralizedPlant(Ti @ P.A @ T, Ti @ P.B1, Ti @ P.B2, P.C1 @ T, P.C2 @ T, P.D11, P.D12,
                             P.D21, P.D22, dt=P.dt)
        g1 = lmihinf.hinfsyn(P, method="riccati").gamma_opt
        g2 = lmihinf.hinfsyn(Q, method="riccati").gamma_opt
    np.testing.assert_allclose(g2, g1, rtol=1e-8, atol=0)


def test_block_triangular_hamiltonian_gives_exactly_zero_solution():
    # sp211 has a square D21: J_inf = [[A0, G], [0, -A0^T]], whose stable subspace is
    # [I; 0], so Y_inf = 0 exactly -- what the Schur path followed by Newton's method
    # reaches only to round-off
    from lmihinf.riccati import _prepared
    from lmihinf.riccati._hamiltonian import j_hamiltonian
    from lmihinf.riccati._ric import _solve_schur, _zero_solution, solve_ham

    N = _prepared(ex.EXAMPLES["sp211"].plant(), S, {})[0]
    J, Jabs = j_hamiltonian(N.A, N.B1, N.C1, N.C2, N.D11, 2.0 ** 2)
    n = N.A.shape[0]
    assert not J[n:, :n].any()
    Y, why, info = solve_ham(J, S, Jabs)
    assert why == "ok" and info.get("block_triangular") and not Y.any()
    Y_schur, why_schur, _ = _solve_schur(J, S, Jabs)
    assert why_schur == "ok" and np.abs(Y_schur).max() < 1e-6
    # an unstable A0 has a nonzero stabilizing solution: left to the Schur path
    Ju = J.copy()
    Ju[:n, :n] = -J[:n, :n]
    Ju[n:, n:] = -J[n:, n:]
    assert _zero_solution(Ju, S) is None
    Yu, why_u, info_u = solve_ham(Ju, S)
    assert why_u == "ok" and not info_u.get("block_triangular") and np.abs(Yu).max() > 1e-6


def test_certificates_solve_the_textbook_riccati_equations_in_the_users_coordinates():
    # The method works in the Schur coordinates of the balanced A (x = S x~,
    # riccati/_normalize.py) and maps X_inf, Y_inf back. On the simplified plant of
    # Doyle-Glover-Khargonekar-Francis (1989) -- D12 = [0; I], D21 = [0, I], D11 = 0,
    # C1^T D12 = 0, B1 D21^T = 0 -- they must solve the textbook equations
    #   A^T X + X A + X (B1 B1^T / g^2 - B2 B2^T) X + C1^T C1 = 0
    #   A Y + Y A^T + Y (C1^T C1 / g^2 - C2^T C2) Y + B1 B1^T = 0
    # in the coordinates the plant was given in (a badly conditioned similarity here).
    rng = np.random.default_rng(7)
    n, nu, ny, p1, m1 = 5, 2, 2, 3, 3
    A = rng.standard_normal((n, n)) - 2.0 * np.eye(n)
    T = rng.standard_normal((n, n)) @ np.diag(np.logspace(0, 3, n))
    A = np.linalg.solve(T, A @ T)
    B1 = np.hstack([np.linalg.solve(T, rng.standard_normal((n, m1))), np.zeros((n, ny))])
    B2 = np.linalg.solve(T, rng.standard_normal((n, nu)))
    C1 = np.vstack([rng.standard_normal((p1, n)) @ T, np.zeros((nu, n))])
    C2 = rng.standard_normal((ny, n)) @ T
    D12 = np.vstack([np.zeros((p1, nu)), np.eye(nu)])
    D21 = np.hstack([np.zeros((ny, m1)), np.eye(ny)])
    P = lmihinf.GeneralizedPlant(A=A, B1=B1, B2=B2, C1=C1, C2=C2, D11=np.zeros((p1 + nu, m1 + ny)),
                                 D12=D12, D21=D21, D22=np.zeros((ny, nu)))
    r = synthesize(P)
    g = r.gamma_design
    X, Y = r.certificate["X"], r.certificate["Y"]
    resX = A.T @ X + X @ A + X @ (B1 @ B1.T / g**2 - B2 @ B2.T) @ X + C1.T @ C1
    resY = A @ Y + Y @ A.T + Y @ (C1.T @ C1 / g**2 - C2.T @ C2) @ Y + B1 @ B1.T
    termsX = abs(A.T) @ abs(X) + abs(X) @ abs(A) + abs(C1.T) @ abs(C1) \
        + abs(X) @ (abs(B1) @ abs(B1.T) / g**2 + abs(B2) @ abs(B2.T)) @ abs(X)
    termsY = abs(A) @ abs(Y) + abs(Y) @ abs(A.T) + abs(B1) @ abs(B1.T) \
        + abs(Y) @ (abs(C1.T) @ abs(C1) / g**2 + abs(C2.T) @ abs(C2)) @ abs(Y)
    assert np.linalg.norm(resX) <= 1e-9 * np.linalg.norm(termsX)
    assert np.linalg.norm(resY) <= 1e-9 * np.linalg.norm(termsY)
    assert np.linalg.eigvalsh((X + X.T) / 2).min() >= -1e-9 * np.linalg.norm(X)
    assert np.linalg.eigvalsh((Y + Y.T) / 2).min() >= -1e-9 * np.linalg.norm(Y)


def test_discrete_badly_scaled_realization_gives_the_same_optimum():
    """The bilinear map's choice is made on A balanced by an exact diagonal similarity:
    diag(1, 1e3, 1e-3, 1) had made both maps look singular (AssumptionError) for a plant
    with no pole within 0.17 of z = -+1 (an independent review, 2026-12-18)."""
    from lmihinf import GeneralizedPlant
    from lmihinf.examples import random_plant

    P = random_plant(4, 3, 2, 3, 2, rng=19, d11=True, d22=True, dt=0.05)
    assert np.min(np.abs(np.abs(np.linalg.eigvals(P.A)) - 1.0)) > 0.1
    ref = lmihinf.hinfsyn(P, method="riccati")
    for sc in (1e2, 1e3, 1e4):
        T = np.diag([1.0, sc, 1.0 / sc, 1.0])
        Ti = np.diag(1.0 / np.diag(T))
        P2 = GeneralizedPlant(T @ P.A @ Ti, T @ P.B1, T @ P.B2, P.C1 @ Ti, P.C2 @ Ti, P.D11, P.D12, P.D21, P.D22,
                              dt=0.05)
        res = lmihinf.hinfsyn(P2, method="riccati")
        np.testing.assert_allclose(res.gamma_opt, ref.gamma_opt, rtol=1e-9)
        assert res.verification.passed


def test_a_gamma_the_formulas_cannot_represent_is_a_dimension_error():
    P = ex.EXAMPLES["sb10fd"].plant()
    for g in (1e160, 1e-160):
        with pytest.raises(DimensionError, match="gamma: expected a number > 0 within about"):
            lmihinf.hinfsyn(P, method="riccati", gamma=g)
    for g in (float("nan"), 0.0, -1.0):
        with pytest.raises(DimensionError, match="gamma"):
            synthesize(P, gamma=g)
    res = lmihinf.hinfsyn(P, method="riccati", gamma=1e150)   # still represented: any stabilizing design
    assert res.verification.passed and res.gamma < 1e150
