"""The LMI method in diagonally rescaled realizations (an independent review, 2026-12-18).

``diag(1e-3 .. 1e3)`` (not powers of 2) leaves every transfer function as it is; before the
fixes the LMI method skipped its Riccati polish on regular plants (a rank test relative to
``||[C2, D21]||``, which scales with the states: sp211's S/KS plant with W1^2 got gamma_opt
11.94 for 2.044) and solved discrete plants without their bilinear image (cond(A + I) of the
unbalanced A: sb10dd 1e-4 high). The reference is the Riccati optimum of the unscaled plant,
itself checked against 50 digits in tests/test_hp_optimum.py.
"""

from __future__ import annotations

import numpy as np
import pytest

import lmihinf
from lmihinf import examples


def _similar(P, T):
    Ti = np.linalg.inv(T)
    return P.replace(A=Ti @ P.A @ T, B1=Ti @ P.B1, B2=Ti @ P.B2, C1=P.C1 @ T, C2=P.C2 @ T)


CASES = {
    "sp211_sks_w1sq": lambda: examples.sp211_augw("SKS", squared=True),
    "sp211_sksT": lambda: examples.sp211_augw("SKST"),
    "sb10dd": lambda: examples.EXAMPLES["sb10dd"].plant(),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_lmi_gamma_opt_in_a_rescaled_realization(name):
    P = CASES[name]()
    ref = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    Pd = _similar(P, np.diag(np.logspace(-3, 3, P.nx)))
    res = lmihinf.hinfsyn(Pd, method="lmi")
    np.testing.assert_allclose(res.gamma_opt, ref, rtol=1e-6, atol=0)
    assert res.verification.passed
    assert res.stats.get("polish") == "converged" or Pd.dt
    if Pd.dt:   # designed on the bilinear image, not by the discrete LMIs
        assert res.stats.get("bilinear") in ("standard", "flipped")


def test_requested_gamma_far_above_the_optimum_is_designed_at_a_finite_multiple():
    # gamma = 1e100 had made the center and change-of-variables SDPs unbounded (Clarabel
    # panicked on stderr) before the Glover-Doyle fallback; any controller below the
    # request meets it
    P = examples.EXAMPLES["sp211"].plant()
    res = lmihinf.hinfsyn(P, method="lmi", gamma=1e100)
    assert res.verification.passed and res.gamma < 1e100
    assert res.gamma_design <= 1e3 * res.gamma_opt * (1 + 1e-12)
    assert res.stats["controller_source"] != "riccati"


@pytest.mark.parametrize("method", ["lmi", "riccati"])
def test_gamma_beyond_the_representable_range_is_named(method):
    P = examples.EXAMPLES["sp211"].plant()
    with pytest.raises(lmihinf.DimensionError, match="gamma"):
        lmihinf.hinfsyn(P, method=method, gamma=1e200)


def test_singular_plant_gamma_opt_not_above_a_peers_verified_controller():
    # singular D12: the elimination SDP ended 'optimal' at 0.590954 where a controller
    # achieves 0.586959 (review, 2026-12-18). A peer's (SLICOT SB10AD) controller for the
    # regularized plant, closed on the true plant, is an achievable level the reported
    # infimum must not exceed
    control = pytest.importorskip("control")
    pytest.importorskip("slycot")
    from lmihinf.lmi._regularized import regularized

    P = examples.singular_d12_plant()
    Preg = regularized(P, 1e-6 * P.scale())
    K, _, _, _ = control.hinfsyn(Preg.to_statespace(), Preg.ny, Preg.nu)
    cl = np.linalg.eigvals(np.asarray(P.lft(K).A))
    assert cl.real.max() < 0
    achieved = lmihinf.hinfnorm(P.lft(K))[0]
    res = lmihinf.hinfsyn(P, method="lmi")
    assert res.gamma_opt <= achieved * (1 + 1e-9)
    assert res.gamma_lower is None or res.gamma_lower <= res.gamma_opt
    assert res.verification.passed and res.gamma_opt <= res.gamma


def test_requested_gamma_on_a_plant_whose_w_reaches_nothing():
    # B1 = 0, D21 = 0: every controller gives T_zw = 0, gamma* = 0 and the data's unit
    # level is 0; the request cap (1e3 gamma_opt) had become 0 and the design failed, and
    # the SDP's value -1.5e-9 was reported as gamma_opt (review, 2026-12-18)
    A = np.array([[-1.0, 0.5], [0.0, -2.0]])
    P = lmihinf.GeneralizedPlant(A, np.zeros((2, 1)), np.ones((2, 1)), np.ones((1, 2)), np.ones((1, 2)),
                                 np.zeros((1, 1)), np.ones((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))
    for gamma in (None, 1.0):
        res = lmihinf.hinfsyn(P, method="lmi", gamma=gamma)
        assert res.verification.passed and res.gamma_opt >= 0.0
        assert res.gamma == 0.0
