"""The Riccati method on cheap control / cheap sensing: the extended-pencil path.

With D12 and D21 small against the rest of the data, the normalized Hamiltonians carry
terms of 1e14 (D = 1e-7) and the Hamiltonian path put gamma_opt 1 % high (1e-7) or
3.6e-6 high (1e-5) and refused gamma = 1.8, which a verified controller achieves
(README, limitations, before lmihinf/riccati/_pencil.py). The reference is the 50-digit
Glover-Doyle test of tests/hp_riccati.py on the unnormalized data.
"""

from __future__ import annotations

import numpy as np
import pytest

import stress_synthesis as ss
import lmihinf
from hp_riccati import hp_feasible
from lmihinf import DEFAULT_SETTINGS, GeneralizedPlant, examples
from lmihinf.riccati._normalize import normalize
from lmihinf.riccati._pencil import STRETCH_LIMIT, x_pencil
from lmihinf.riccati._hamiltonian import j_hamiltonian
from lmihinf.riccati._ric import solve_ham


def _cheap(eps, T=None):
    b = dict(examples.random_plant(3, 2, 1, 2, 1, rng=3).blocks)
    b["D12"] = np.array([[0.0], [eps]])
    b["D21"] = np.array([[0.0, eps]])
    if T is not None:
        Ti = np.linalg.inv(T)
        b["A"], b["B1"], b["B2"] = Ti @ b["A"] @ T, Ti @ b["B1"], Ti @ b["B2"]
        b["C1"], b["C2"] = b["C1"] @ T, b["C2"] @ T
    return GeneralizedPlant(**b)


def _hp(P, gamma):
    return hp_feasible(dict(P.blocks, dt=0.0), gamma)


@pytest.mark.parametrize("eps", [1e-3, 1e-4, 1e-5, 1e-7, 1e-9])
def test_cheap_plant_gamma_opt_brackets_the_50_digit_optimum(eps):
    # 1e-3: both solutions from the Hamiltonians; 1e-4: X_inf from the Hamiltonian (stretch
    # 6e3), Y_inf from the pencil (3e4); below, both from the pencil
    P = _cheap(eps)
    assert (max(normalize(P, DEFAULT_SETTINGS).stretch) > STRETCH_LIMIT) == (eps < 1e-3)
    res = lmihinf.hinfsyn(P, method="riccati")
    g = res.gamma_opt
    # the 50-digit test: feasible just above gamma_opt, infeasible just below
    assert _hp(P, g * (1 + 1e-9))
    assert not _hp(P, g * (1 - 1e-9))
    assert res.verification.passed
    assert res.gamma <= g * (1 + 1e-2)


def test_cheap_plant_requested_gamma_is_achieved():
    P = _cheap(1e-7)
    res = lmihinf.hinfsyn(P, method="riccati", gamma=1.8)
    assert res.verification.passed
    cl = np.linalg.eigvals(np.asarray(P.lft(res.K).A))
    assert cl.real.max() < 0
    assert lmihinf.hinfnorm(P.lft(res.K))[0] < 1.8


def test_cheap_plant_gamma_opt_is_realization_invariant():
    rng = np.random.default_rng(7)
    Q1, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    T = Q1 @ np.diag([1e-2, 1.0, 1e2])
    g0 = lmihinf.hinfsyn(_cheap(1e-7), method="riccati").gamma_opt
    g1 = lmihinf.hinfsyn(_cheap(1e-7, T), method="riccati").gamma_opt
    np.testing.assert_allclose(g1, g0, rtol=1e-9, atol=0)


def _random_normalized(rng, n=5, nw=3, nu=2, nz=4):
    A = rng.standard_normal((n, n)) - 3 * np.eye(n)
    B1, B2 = rng.standard_normal((n, nw)), rng.standard_normal((n, nu))
    C1 = rng.standard_normal((nz, n))
    D11 = 0.1 * rng.standard_normal((nz, nw))
    D11[nz - nu:, :] = 0.0   # rows of D12 = [0; I]: keep the Parrott bound low
    return A, B1, B2, C1, D11


@pytest.mark.parametrize("seed", range(4))
def test_pencil_and_hamiltonian_agree_where_both_are_accurate(seed):
    A, B1, B2, C1, D11 = _random_normalized(np.random.default_rng(seed))
    g2 = 40.0 ** 2
    Hm, Habs = j_hamiltonian(A.T, C1.T, B1.T, B2.T, D11.T, g2)
    X_h, why_h, _ = solve_ham(Hm, DEFAULT_SETTINGS, Habs)
    X_p, why_p, info = x_pencil(A, B1, B2, C1, D11, g2, DEFAULT_SETTINGS)
    assert (why_h, why_p) == ("ok", "ok")
    assert info["pencil"]
    np.testing.assert_allclose(X_p, X_h, rtol=0, atol=1e-10 * np.linalg.norm(X_h, 2))
    # and it solves the Riccati equation of ZDG Thm 17.1 (a plain residual)
    nz, nu, nw = C1.shape[0], B2.shape[1], B1.shape[1]
    D = np.hstack([D11, np.vstack([np.zeros((nz - nu, nu)), np.eye(nu)])])
    B = np.hstack([B1, B2])
    R = D.T @ D - np.diag(np.r_[np.full(nw, g2), np.zeros(nu)])
    Sx = X_p @ B + C1.T @ D
    res = A.T @ X_p + X_p @ A + C1.T @ C1 - Sx @ np.linalg.solve(R, Sx.T)
    assert np.linalg.norm(res, 2) < 1e-10 * max(1.0, np.linalg.norm(X_p, 2)) * np.linalg.norm(A, 2)


@pytest.mark.parametrize("name", ["sb10fd", "sp211", "sgc97_ex7"])
def test_pencil_path_gives_the_hamiltonian_paths_optimum(name, monkeypatch):
    """Every sign, axis and coupling test through the pencil (forced for an unstretched
    plant) decides as the Hamiltonian path does: the same gamma_opt to the bracket."""
    from lmihinf.riccati import _ric

    P = examples.EXAMPLES[name].plant()
    g_ham = lmihinf.riccati.optimum(P)[0]
    calls = []

    def spy(*args):
        calls.append(1)
        return x_pencil(*args)

    monkeypatch.setattr(_ric, "STRETCH_LIMIT", 0.0)
    monkeypatch.setattr(_ric, "x_pencil", spy)
    g_pen, _, evals = lmihinf.riccati.optimum(P)
    assert len(calls) >= len(evals)   # X_inf of every gamma tested, and Y_inf of most
    np.testing.assert_allclose(g_pen, g_ham, rtol=2e-10, atol=0)


def test_literature_and_stress_plants_stay_on_the_hamiltonian_path():
    """The pencil is only for stretched data: every regular continuous literature plant
    and member of the synthesis stress family is below the limit (max 85 measured)."""
    plants = [ex.plant() for ex in examples.EXAMPLES.values()]
    for m in ss.members():
        A, B, C, D, dt = ss.build_plant(m)
        if dt == 0:
            plants.append(GeneralizedPlant.from_statespace((A, B, C, D), nmeas=1, ncon=1))
    checked = 0
    for P in plants:
        if P.dt:
            continue
        try:
            N = normalize(P, DEFAULT_SETTINGS)
        except lmihinf.AssumptionError:
            continue
        checked += 1
        assert max(N.stretch) < STRETCH_LIMIT
    assert checked > 300
