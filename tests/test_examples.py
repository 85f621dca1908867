"""lmihinf.examples: the literature data are consistent with their sources."""

import warnings

import control
import numpy as np
import pytest

import lmihinf
from lmihinf import DimensionError, GeneralizedPlant, examples
from lmihinf.analysis import check_assumptions, hinfnorm

slycot = pytest.importorskip("slycot")

SIZES = {  # (nx, nw, nu, nz, ny, dt)
    "sb10fd": (6, 3, 2, 3, 2, 0.0),
    "sb10dd": (6, 3, 2, 3, 2, 1.0),
    "sp211": (4, 1, 1, 2, 1, 0.0),
    "sgc97_ex7": (3, 1, 1, 2, 1, 0.0),
    "pc_hinfsyn": (1, 1, 1, 1, 1, 0.0),
    "pc_issue367": (3, 1, 1, 2, 1, 0.0),
}


def test_registry_covers_the_documented_examples():
    assert set(examples.EXAMPLES) == set(SIZES)


@pytest.mark.parametrize("name", sorted(SIZES))
def test_example_sizes_regularity_and_source(name):
    ex = examples.EXAMPLES[name]
    P = ex.plant()
    assert isinstance(P, GeneralizedPlant)
    assert (P.nx, P.nw, P.nu, P.nz, P.ny, P.dt) == SIZES[name]
    assert check_assumptions(P).regular is ex.regular
    assert ex.reference and ex.factory.__doc__ and "References" in ex.factory.__doc__
    if ex.gamma_published is not None:
        assert ex.gamma_atol is not None and ex.gamma_atol > 0


def _controller_closed_loop(P, Ak, Bk, Ck, Dk):
    K = control.ss(Ak, Bk, Ck, Dk, P.dt)
    return P.lft(K)


def test_sb10fd_data_admit_the_documented_gamma():
    """SB10FD at the documentation's GAMMA = 15 succeeds and the loop meets the bound."""
    P = examples.sb10fd_example()
    s = P.to_statespace()
    Ak, Bk, Ck, Dk, _ = slycot.sb10fd(6, 5, 5, 2, 2, examples.EXAMPLES["sb10fd"].gamma_upper,
                                      s.A, s.B, s.C, s.D, 1e-8)
    cl = _controller_closed_loop(P, Ak, Bk, Ck, Dk)
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    assert hinfnorm(cl)[0] < 15.0


def test_sb10dd_data_admit_the_documented_gamma():
    P = examples.sb10dd_example()
    s = P.to_statespace()
    _, Ak, Bk, Ck, Dk, _, _, _ = slycot.sb10dd(6, 5, 5, 2, 2, examples.EXAMPLES["sb10dd"].gamma_upper,
                                         s.A, s.B, s.C, s.D, 1e-8)
    cl = _controller_closed_loop(P, Ak, Bk, Ck, Dk)
    assert np.max(np.abs(np.linalg.eigvals(cl.A))) < 1
    assert hinfnorm(cl)[0] < 111.294


def test_sb10dd_sampling_time_argument():
    assert examples.sb10dd_example(dt=0.1).dt == 0.1
    with pytest.raises(DimensionError, match="^dt:"):
        examples.sb10dd_example(dt=0)


def test_sp211_matches_python_control_augw():
    """Same transfer function as augw(G, W1, W2 = 1) built from the book's formulas."""
    s = control.tf("s")
    G = 200 / ((10 * s + 1) * (0.05 * s + 1) ** 2)
    W1 = (s / 1.5 + 10) / (s + 10 * 1e-4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = control.augw(G, W1, control.tf(1, 1))
    P = examples.mixed_sensitivity_sp211()
    diff = P.to_statespace() - control.ss(ref)
    assert hinfnorm(diff)[0] <= 1e-12 * hinfnorm(ref)[0] * 1e3  # tf -> ss round-off of augw


def test_sp211_published_gamma_brackets_slycot_central_controllers():
    """SB10FD's central controller meets gamma_published + atol and fails gamma_published - atol.

    (SB10AD's gamma iteration, python-control's hinfsyn, takes seconds on this stiff plant;
    two SB10FD calls bracket the optimum just as well.)
    """
    ex = examples.EXAMPLES["sp211"]
    P = ex.plant()
    s = P.to_statespace()

    def central(gamma):
        Ak, Bk, Ck, Dk, _ = slycot.sb10fd(4, 2, 3, 1, 1, gamma, s.A, s.B, s.C, s.D, 1e-10)
        cl = _controller_closed_loop(P, Ak, Bk, Ck, Dk)
        stable = np.max(np.linalg.eigvals(cl.A).real) < 0
        return stable and hinfnorm(cl)[0] < gamma

    assert central(ex.gamma_published + ex.gamma_atol)
    assert not central(ex.gamma_published - ex.gamma_atol)


def test_sp211_weight_pole_moves_with_a():
    P = examples.mixed_sensitivity_sp211(A=1e-6)
    np.testing.assert_allclose(np.min(np.abs(np.linalg.eigvals(P.A))), 1e-5, rtol=1e-12)
    with pytest.raises(DimensionError, match="^A:"):
        examples.mixed_sensitivity_sp211(A=-1.0)


def test_python_control_plant_optimum_zero_is_attained():
    """K = -1/(s+3) (the closed form of the docstring) gives Tzw = 0 with a stable loop."""
    P = examples.python_control_hinfsyn_plant()
    cl = P.lft(control.ss(-3.0, 1.0, -1.0, 0.0))
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    assert hinfnorm(cl)[0] <= 1e-12
    assert examples.EXAMPLES["pc_hinfsyn"].gamma_exact == 0.0


def test_sgc97_ex7_open_loop_unstable_and_stabilizable():
    P = examples.scherer_gahinet_chilali_ex7()
    assert np.max(np.linalg.eigvals(P.A).real) > 0
    assert check_assumptions(P).stabilizable_detectable


def test_issue367_plant_fails_only_d21_rank():
    rep = check_assumptions(examples.pc_issue367_plant())
    assert [it.key for it in rep.failures()] == ["d21_rank"]


# -- random plants ------------------------------------------------------------------------
@pytest.mark.parametrize("dt", [0.0, 0.1])
def test_random_plant_regular(dt):
    P = examples.random_plant(8, 3, 2, 3, 2, rng=3, dt=dt, d11=True, d22=True)
    assert (P.nx, P.nw, P.nu, P.nz, P.ny, P.dt) == (8, 3, 2, 3, 2, dt)
    assert check_assumptions(P).regular
    assert np.any(P.D11) and np.any(P.D22)
    lam = np.linalg.eigvals(P.A)
    unstable = np.abs(lam) > 1 if dt else lam.real > 0
    assert unstable.any() and not unstable.all()


@pytest.mark.parametrize("singular,failing", [("both", ["d12_rank", "d21_rank"]),
                                              ("d12", ["d12_rank"]), ("d21", ["d21_rank"])])
def test_random_plant_irregular(singular, failing):
    P = examples.random_plant(5, 2, 1, 2, 1, rng=4, regular=False, singular=singular)
    rep = check_assumptions(P)
    assert rep.stabilizable_detectable
    assert [it.key for it in rep.failures()] == failing


def test_random_plant_is_reproducible():
    assert examples.random_plant(4, 2, 1, 2, 1, rng=9) == examples.random_plant(4, 2, 1, 2, 1, rng=9)
    assert examples.random_plant(4, 2, 1, 2, 1, rng=9) != examples.random_plant(4, 2, 1, 2, 1, rng=10)


@pytest.mark.parametrize("kw,arg", [(dict(n=0), "n"), (dict(nu=1.5), "nu"), (dict(nz=1, nu=2), "nz"),
                                    (dict(nw=1, ny=2), "nw"), (dict(singular="x", regular=False), "singular")])
def test_random_plant_argument_errors(kw, arg):
    args = dict(n=3, nw=2, nu=1, nz=2, ny=1)
    args.update(kw)
    with pytest.raises(DimensionError, match=f"^{arg}:"):
        examples.random_plant(**args)


def test_imaginary_zero_plant_rejects_unknown_channel():
    with pytest.raises(DimensionError, match="^channel:"):
        examples.imaginary_zero_plant(channel="d11")


def test_examples_module_is_reachable_from_the_package():
    import lmihinf.examples as mod

    assert mod is examples and "EXAMPLES" in mod.__all__
    assert lmihinf.GeneralizedPlant is GeneralizedPlant


@pytest.mark.parametrize("n, k", [(6, 0), (12, 2), (24, 5)])
def test_random_plant_n_unstable_counts_unstable_modes(n, k):
    P = examples.random_plant(n, 3, 2, 3, 2, rng=np.random.default_rng(3), n_unstable=k)
    lam = np.linalg.eigvals(P.A)
    assert int(np.sum(lam.real > 0)) == k
    assert np.min(np.abs(lam.real)) >= 1e-2


def test_random_plant_n_unstable_rejects_discrete_time_and_bad_counts():
    with pytest.raises(lmihinf.DimensionError, match="n_unstable"):
        examples.random_plant(4, 2, 1, 2, 1, dt=0.1, n_unstable=1)
    with pytest.raises(lmihinf.DimensionError, match="n_unstable"):
        examples.random_plant(4, 2, 1, 2, 1, n_unstable=5)
