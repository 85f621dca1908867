"""The frequency-wise Parrott bound (lmihinf._lower_bound): a certified gamma_lower.

References independent of the code under test: Parrott's closed form for a plant whose
states cannot help (numpy's QR and SVD), the same bound at the returned frequency at 50
digits (mpmath), a similarity transform of the plant, and (tests/test_hp_optimum.py) the
50-digit Glover-Doyle optimum, which the bound must never exceed.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

import lmihinf
from lmihinf import GeneralizedPlant, examples
from lmihinf._lower_bound import parrott_lower_bound


def _decoupled(rng):
    D11 = rng.standard_normal((3, 3))
    D12 = rng.standard_normal((3, 1))
    D21 = rng.standard_normal((1, 3))
    P = GeneralizedPlant(A=[[-1.0]], B1=np.zeros((1, 3)), B2=np.zeros((1, 1)), C1=np.zeros((3, 1)),
                         C2=np.zeros((1, 1)), D11=D11, D12=D12, D21=D21, D22=np.zeros((1, 1)))
    Q12 = np.linalg.qr(D12, mode="complete")[0][:, 1:]
    Q21 = np.linalg.qr(D21.T, mode="complete")[0][:, 1:]
    return P, max(np.linalg.norm(Q12.T @ D11, 2), np.linalg.norm(D11 @ Q21, 2))


def test_closed_form_when_the_states_cannot_help():
    P, g = _decoupled(np.random.default_rng(3))
    b, _ = parrott_lower_bound(P)
    assert g * (1 - 1e-10) <= b <= g


def _mp_parrott(P, omega, dps=50):
    """The Parrott bound at s = j omega (z = e^{j omega dt}) at ``dps`` digits."""
    with mp.workdps(dps):
        cv = lambda M: mp.matrix(np.asarray(M, float).tolist()) if np.size(M) else mp.zeros(*np.shape(M))  # noqa: E731
        A, B1, B2, C1, C2, D11, D12, D21 = (cv(getattr(P, k)) for k in ("A", "B1", "B2", "C1", "C2", "D11",
                                                                          "D12", "D21"))
        p = mp.mpc(0, omega) if P.dt == 0 else mp.exp(mp.mpc(0, omega * P.dt))
        Mi = (p * mp.eye(P.nx) - A) ** -1
        P11, P12, P21 = C1 * Mi * B1 + D11, C1 * Mi * B2 + D12, C2 * Mi * B1 + D21

        def unreachable(M, N):  # ||(I - N (N^H N)^-1 N^H) M||
            Pi = N * (N.H * N) ** -1 * N.H
            R = (mp.eye(N.rows) - Pi) * M
            return mp.sqrt(max(mp.eighe(R.H * R, eigvals_only=True)))

        return max(unreachable(P11, P12), unreachable(P11.H, P21.H))


@pytest.mark.parametrize("name", ["sb10fd", "dc_motor", "sks_sampled", "paper"])
def test_bound_is_the_50_digit_value_at_its_frequency(name):
    if name == "paper":
        from lmihinf.models import paper_plant
        from lmihinf.study.design import PAPER_WEIGHTS, THETA_STAR, check_weights, manipulator_model
        P = paper_plant(manipulator_model(2), theta0=THETA_STAR, weights=check_weights(PAPER_WEIGHTS))
    else:
        P = {"sb10fd": examples.sb10fd_example, "dc_motor": examples.dc_motor_mixsyn,
             "sks_sampled": lambda: examples.sp211_augw("SKS", dt=0.1)}[name]()
    b, w = parrott_lower_bound(P)
    ref = float(_mp_parrott(P, w))
    assert b > 0
    # certified: never above the exact value; below it by the round-off bound subtracted
    # (2.3e-5 relative on the paper plant, whose rigid-body poles make p I - A
    # ill-conditioned near the best frequency)
    assert ref * (1 - 1e-4) <= b <= ref


def test_same_bound_in_a_similar_realization():
    rng = np.random.default_rng(5)
    P = examples.sb10fd_example()
    T = rng.standard_normal((P.nx, P.nx)) + 4 * np.eye(P.nx)
    Ti = np.linalg.inv(T)
    Q = GeneralizedPlant(A=Ti @ P.A @ T, B1=Ti @ P.B1, B2=Ti @ P.B2, C1=P.C1 @ T, C2=P.C2 @ T,
                         D11=P.D11, D12=P.D12, D21=P.D21, D22=P.D22)
    np.testing.assert_allclose(parrott_lower_bound(Q)[0], parrott_lower_bound(P)[0], rtol=1e-6, atol=0)


def test_lmi_result_carries_a_bracket_where_the_dual_check_fails():
    # SB10FD's dual point fails its floating-point check (benchmarks/results/lmi_vs_plain.json)
    r = lmihinf.hinfsyn(examples.sb10fd_example(), method="lmi")
    assert r.stats["gamma_lower_source"] in ("dual", "parrott")
    assert r.gamma_lower is not None and r.gamma_lower <= r.gamma_opt <= r.gamma
